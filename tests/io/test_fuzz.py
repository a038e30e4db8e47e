"""Fuzz tests of the readers: whatever the bytes, ``read_bytes`` must behave.

The contract (``threedmf.io.read_bytes``):

* it returns a Document whose findings each carry a severity, a message and a
  location, or raises :class:`ThreeDMFError` with a location;
* no other exception escapes, and the ``"internal reader error"`` safety net of
  ``io/files.py`` does not count as success (it hides a reader defect);
* no read takes more than 2 s, and peak memory allocated while reading stays
  below ``20 * len(data) + 2 MB`` (lying size and count fields must be caught by
  size checks before anything is allocated).

Inputs: mutations of a handful of small corpus files (binary, byte-swapped
binary, text), random bytes behind each magic, and deterministic files whose
size and count fields lie.  ``THREEDMF_FUZZ_SCALE`` (default 1) multiplies the
number of Hypothesis examples for a longer local run.
"""
from __future__ import annotations

import functools
import os
import re
import signal
import struct
import threading
import time
import tracemalloc
from contextlib import contextmanager
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import corpus_files, corpus_root
from threedmf.io import read_bytes, write_bytes
from threedmf.model import Document, ThreeDMFError, UnknownNode
from threedmf.model.findings import Location

# ---------------------------------------------------------------------------------------------
# limits

TIME_LIMIT_S = 2.0
HANG_GUARD_S = 20  # a read still running after this long is a hang: interrupt it
SEVERITIES = {"error", "warning", "info"}
SEED_LIMIT = 40_000  # larger seed files are cut (at an object / line boundary) to about this size
SCALE = max(float(os.environ.get("THREEDMF_FUZZ_SCALE", "1")), 0.01)


def _examples(n: int) -> int:
    return max(1, int(n * SCALE))


FUZZ = dict(deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def memory_limit(data: bytes, factor: int = 20) -> int:
    return factor * len(data) + 2 * 1024 * 1024


class _Hang(BaseException):
    """Raised by the watchdog; a BaseException so the reader's safety net cannot swallow it."""


@contextmanager
def _hang_guard(seconds: int):
    usable = hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if not usable:
        yield
        return

    def on_alarm(signum, frame):
        raise _Hang(f"read still running after {seconds} s (hang)")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _read_once(data: bytes, trace: bool):
    """(Document or ThreeDMFError, seconds, peak bytes or None).  Other exceptions propagate."""
    if trace:
        tracemalloc.start()
    t0 = time.perf_counter()
    try:
        with _hang_guard(HANG_GUARD_S):
            try:
                result = read_bytes(data)
            except ThreeDMFError as exc:
                result = exc
        elapsed = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1] if trace else None
    finally:
        if trace:
            tracemalloc.stop()
    return result, elapsed, peak


def _check_location(loc, data: bytes, what: str) -> None:
    assert isinstance(loc, Location), f"{what}: location is {loc!r}"
    assert loc.offset is not None or loc.line is not None, f"{what}: empty location"
    if loc.offset is not None:
        assert 0 <= loc.offset <= len(data), f"{what}: offset {loc.offset} outside the {len(data)}-byte input"
    if loc.line is not None:
        assert loc.line >= 1 and (loc.column is None or loc.column >= 1), f"{what}: bad line/column {loc}"


def check_read(data: bytes, mem_factor: int = 20):
    """Read ``data`` under the contract; returns the Document or the ThreeDMFError.

    ``mem_factor`` (bytes allocated per input byte, on top of 2 MB) is 20 everywhere except for
    the floods of tiny objects below, where one Node or Finding per 1-13 input bytes is by design.
    """
    data = bytes(data)
    result, elapsed, peak = _read_once(data, trace=True)
    if elapsed > TIME_LIMIT_S:  # tracemalloc slows Python down: time it again without
        _, elapsed, _ = _read_once(data, trace=False)
    assert elapsed <= TIME_LIMIT_S, f"read of {len(data)} bytes took {elapsed:.2f} s"
    limit = memory_limit(data, mem_factor)
    assert peak <= limit, f"read of {len(data)} bytes allocated {peak} bytes at peak (limit {limit})"
    if isinstance(result, ThreeDMFError):
        assert "internal reader error" not in result.message, f"reader defect behind the safety net: {result.message}"
        _check_location(result.location, data, f"ThreeDMFError {result.message!r}")
        return result
    assert isinstance(result, Document), f"read_bytes returned {type(result).__name__}"
    for f in result.findings:
        assert f.severity in SEVERITIES, f"finding with severity {f.severity!r}: {f.message}"
        assert isinstance(f.message, str) and f.message, f"finding without a message: {f!r}"
        _check_location(f.location, data, f"finding {f.message!r}")
    return result


def located(result) -> list[Location]:
    """Locations of what the read reported: the error's, or every finding's."""
    if isinstance(result, ThreeDMFError):
        return [result.location]
    return [f.location for f in result.findings]


# ---------------------------------------------------------------------------------------------
# seeds from the corpus

BINARY_SEEDS = [
    "jwwalker_Quesa__nurb.3DMF",
    "jwwalker_Quesa__Quesa_Logo.3dmf",
    "jwwalker_Quesa__Pod_Racer.3dmf",
    "jorio_Bugdom__Foot.3dmf",
    "jwwalker_Quesa__ndc-textured-background.3dmf",
]
TEXT_SEEDS = [
    "jwwalker_Quesa__references.3dmf",
    "jwwalker_Quesa__TriMesh-fancy.3dmf",
    "jwwalker_Quesa__quesa.3dmf",
    "jwwalker_Quesa__PixmapMarker.3dmf",
]


def _find_seed(name: str) -> Path | None:
    for p in corpus_files():
        if p.name == name:
            return p
    return None


def _object_spans(data: bytes, bo: str, start: int, end: int, depth: int = 0, out: list | None = None) -> list:
    """(offset, code, size) of every object in [start, end), descending into 'cntr' and 'bgng'."""
    out = [] if out is None else out
    hdr = struct.Struct(bo + "II")
    pos = start
    while end - pos >= 8 and len(out) < 20_000:
        code, size = hdr.unpack_from(data, pos)
        body = pos + 8
        if body + size > end:
            break
        out.append((pos, code, size))
        if code in (CNTR, BGNG) and depth < 64:
            _object_spans(data, bo, body, body + size, depth + 1, out)
        pos = body + size
    return out


# textures too big for a seed keep their first rows: tag -> (header bytes, index of height, of rowBytes)
_PIXMAPS = {"txpm": (28, 1, 2), "txmm": (32, 5, 6)}


def _prune(data: bytes, bo: str, start: int, end: int, budget: int, depth: int = 0) -> bytes:
    """The objects of [start, end) that fit in ``budget`` bytes, descending into containers to fill it."""
    hdr = struct.Struct(bo + "II")
    out = bytearray()
    pos = start
    while end - pos >= 8:
        code, size = hdr.unpack_from(data, pos)
        body = pos + 8
        if body + size > end:
            break
        room = budget - len(out) - 8
        tag = code.to_bytes(4, "big").decode("latin-1")
        if size <= room:
            out += data[pos:body + size]
        elif code in (CNTR, BGNG) and depth < 64 and room > 8:
            inner = _prune(data, bo, body, body + size, room, depth + 1)
            if inner:
                out += hdr.pack(code, len(inner)) + inner
            break
        elif tag in _PIXMAPS and room > _PIXMAPS[tag][0]:
            head_len, hi, ri = _PIXMAPS[tag]
            head = bytearray(data[body:body + head_len])
            row_bytes = struct.unpack_from(bo + "I", head, 4 * ri)[0]
            rows = (room - head_len) // row_bytes if row_bytes else 0
            if rows:
                struct.pack_into(bo + "I", head, 4 * hi, rows)
                new = bytes(head) + data[body + head_len:body + head_len + rows * row_bytes]
                out += hdr.pack(code, len(new)) + new
            break
        else:
            break
        pos = body + size
    return bytes(out)


def _cut_binary(data: bytes, limit: int) -> bytes:
    """At most ``limit`` bytes of whole objects (enclosing sizes patched, big textures cut to their first rows)."""
    if len(data) <= limit:
        return data
    bo = ">" if data[:4] == b"3DMF" else "<"
    return data[:24] + _prune(data, bo, 24, len(data), limit - 24)


def _cut_text(data: bytes, limit: int) -> bytes:
    if len(data) <= limit:
        return data
    nl = data.rfind(b"\n", 0, limit)
    return data[: nl + 1 if nl > 0 else limit]


def _load_seeds() -> dict[str, list[bytes]]:
    found: dict[str, list[bytes]] = {"binary": [], "little": [], "text": []}
    for name in BINARY_SEEDS:
        p = _find_seed(name)
        if p is None:
            continue
        raw = p.read_bytes()
        found["binary"].append(_cut_binary(raw, SEED_LIMIT))
        try:
            doc = read_bytes(raw)
            little = write_bytes(doc, "binary", "little")
        except Exception:  # noqa: BLE001 - a broken writer must not hide the reader fuzzing; its own tests catch it
            continue
        if little[:4] == b"FMD3":
            found["little"].append(_cut_binary(little, SEED_LIMIT))
    for name in TEXT_SEEDS:
        p = _find_seed(name)
        if p is not None:
            found["text"].append(_cut_text(p.read_bytes(), SEED_LIMIT))
    return found


def _fourcc(tag: str) -> int:
    return int.from_bytes(tag.encode("latin-1"), "big")


CNTR, BGNG = _fourcc("cntr"), _fourcc("bgng")
_WARMED = False


@functools.lru_cache(maxsize=None)
def seeds() -> dict[str, list[bytes]]:
    return _load_seeds()


def _warm_up() -> None:
    """Read every seed once, so lazy imports and codec caches do not count as a read's memory."""
    global _WARMED
    if not _WARMED:
        for group in seeds().values():
            for data in group:
                try:
                    read_bytes(data)
                except ThreeDMFError:
                    pass
        for head in (b"3DMF", b"FMD3", b"3DMetafile ( 1 6 Normal toc> )\n"):
            try:
                read_bytes(head + bytes(40))
            except ThreeDMFError:
                pass
        _WARMED = True


def _need(kind: str) -> list[bytes]:
    if not corpus_root().is_dir():
        pytest.skip(f"3DMF corpus not found at {corpus_root()} (set THREEDMF_CORPUS)")
    if not seeds()[kind]:
        pytest.skip(f"none of the {kind} seed files is in the corpus at {corpus_root()}")
    _warm_up()
    return seeds()[kind]


# ---------------------------------------------------------------------------------------------
# mutation strategies

LIES = [0, 1, 2, 3, 4, 7, 8, 12, 16, 0x7F, 0xFF, 0x100, 0xFFFF, 0x10000, 0x7FFFFFFF, 0x80000000,
        0xFFFFFFF8, 0xFFFFFFFC, 0xFFFFFFFE, 0xFFFFFFFF, 0x40000000, 0x10000000, 0x55555555]
TAGS = ["cntr", "bgng", "endg", "rfrn", "toc ", "type", "tmsh", "atar", "mesh", "txpm", "txmm", "mrkp", "mrkr",
        "attr", "kdif", "dspg", "nrbc", "nrbp", "gpgn", "plyg", "trig", "crnr", "edge", "vasl", "fasl", "ukbn",
        "uktx", "shdr", "txsu", "3DMF", "\0\0\0\0", "\xff\xff\xff\xff"]


def _u32(draw, size: int | None = None) -> int:
    choices = list(LIES)
    if size is not None:
        choices += [max(size + d, 0) & 0xFFFFFFFF for d in (-4, -3, -2, -1, 1, 2, 3, 4)]
    return draw(st.one_of(st.sampled_from(choices), st.integers(0, 0xFFFFFFFF)))


def _pos(draw, n: int, lo: int = 0) -> int:
    """A position in [lo, n] (``lo`` spares the magic: damaging it only tests "not a 3DMF file")."""
    lo = min(lo, n)
    return lo + draw(st.integers(0, 2**32 - 1)) % (n - lo + 1)


def _pick(draw, seq):
    return seq[_pos(draw, len(seq) - 1)]


def _byte_mutation(draw, data: bytearray, lo: int) -> None:
    n = len(data)
    op = draw(st.sampled_from(["flip", "overwrite", "truncate", "insert", "delete", "duplicate"]))
    pos = _pos(draw, max(n - 1, 0), lo)
    if op == "flip" and n:
        data[pos] ^= 1 << draw(st.integers(0, 7))
    elif op == "overwrite" and n:
        chunk = draw(st.binary(min_size=1, max_size=8))
        data[pos:pos + len(chunk)] = chunk
    elif op == "truncate":
        del data[pos:]
    elif op == "insert":
        data[pos:pos] = draw(st.binary(min_size=1, max_size=16))
    elif op == "delete":
        del data[pos:pos + draw(st.integers(1, 16))]
    elif op == "duplicate":
        length = draw(st.integers(1, 64))
        data[pos:pos] = data[pos:pos + length]


def _binary_mutation(draw, data: bytearray, bo: str) -> None:
    op = draw(st.sampled_from(["bytes", "size", "word", "word", "tag", "toc"]))
    objs = _object_spans(bytes(data), bo, 24, len(data)) if op in ("size", "word", "tag") else []
    if op == "bytes" or (op != "toc" and not objs) or len(data) < 24:
        _byte_mutation(draw, data, 4)
        return
    if op == "toc":  # the header's tocLocation (Uns64 at 16)
        value = draw(st.one_of(st.sampled_from([0, 1, 16, 24, len(data), len(data) - 8, 2**63, 2**64 - 1]),
                               st.integers(0, len(data) + 64)))
        struct.pack_into(bo + "Q", data, 16, value)
        return
    pos, code, size = _pick(draw, objs)
    if op == "size":
        struct.pack_into(bo + "I", data, pos + 4, _u32(draw, size))
    elif op == "tag":
        tag = draw(st.sampled_from(TAGS)).encode("latin-1")
        struct.pack_into(bo + "I", data, pos, int.from_bytes(tag, "big"))
    else:  # one of the first words of the data: counts, sizes, offsets
        nwords = min(size // 4, 16)
        if nwords == 0:
            struct.pack_into(bo + "I", data, pos + 4, _u32(draw, size))
            return
        k = draw(st.integers(0, nwords - 1))
        struct.pack_into(bo + "I", data, pos + 8 + 4 * k, _u32(draw))


@st.composite
def binary_inputs(draw, seeds: list[bytes]):
    data = bytearray(draw(st.sampled_from(seeds)))
    bo = ">" if data[:4] == b"3DMF" else "<"
    for _ in range(draw(st.integers(1, 4))):
        _binary_mutation(draw, data, bo)
    return bytes(data)


NUMBER_JUNK = ["4294967296", "4294967295", "-1", "-2147483649", "18446744073709551616", "99999999999999999999999999",
               "1e999", "-1e999", "1e-999", "nan", "inf", "-inf", "NaN", "0x", "0xFFFFFFFF", "0xFFFFFFFFFFFFFFFFFF",
               "0xZZ", "1.2.3", "-", "+", ".", "e5", "1e", "--1", "0", "65536", "2147483648", "1" * 400]
TOKENS = ["(", ")", "((", "))", "Container (", "BeginGroup (", "EndGroup ( )", "Reference ( 1 )", "Reference ( 99 )",
          "TriMesh (", "Mesh (", "AttributeArray (", "PixmapTexture (", "TableOfContents (", "3DMetafile ( 1 6 Normal toc> )",
          "lbl:", "toc>", ">", "|", "| |", '"', '"\\', "\\", "#", ",", ":", "0x0", "0x123", "True", "False",
          "DisplayGroup ( )", "Type ( -1 \"x\" )", "UnknownBinary ( -1 4 BigEndian 0x00 )", "\0", "\xff", "\r", "\n\r"]


TEXT_MAGIC_LEN = len(b"3DMetafile")
NUMBER_AT = re.compile(rb"(?<![0-9A-Za-z])[0-9][0-9A-Za-z.+\-]*")  # a number token (and what sticks to it)


def _text_mutation(draw, data: bytearray) -> None:
    op = draw(st.sampled_from(["bytes", "paren", "paren", "number", "number", "string", "hash", "token", "newline"]))
    text = bytes(data)
    if op == "paren":
        where = [m.start() for m in re.finditer(rb"[()]", text)]
        if where:
            i = _pick(draw, where)
            if draw(st.booleans()):
                del data[i]
            else:
                data[i:i] = data[i:i + 1] * draw(st.sampled_from([1, 2, 50]))
            return
    elif op == "number":
        where = [m.span() for m in NUMBER_AT.finditer(text, TEXT_MAGIC_LEN)]
        if where:
            i, j = _pick(draw, where)
            data[i:j] = draw(st.one_of(st.sampled_from(NUMBER_JUNK), st.integers(-2**70, 2**70).map(str),
                                       st.floats().map(repr))).encode("latin-1")
            return
    elif op == "string":
        where = [m.start() for m in re.finditer(rb'"', text)]
        if where:
            i = _pick(draw, where)
            del data[i + draw(st.integers(0, 3)):i + draw(st.integers(1, 40))]
            return
    elif op == "hash":
        data.insert(_pos(draw, len(data), TEXT_MAGIC_LEN), ord("#"))
        return
    elif op == "token":
        tok = draw(st.sampled_from(TOKENS)).encode("latin-1")
        pos = _pos(draw, len(data), TEXT_MAGIC_LEN)
        data[pos:pos] = b" " + tok + b" "
        return
    elif op == "newline":
        new = draw(st.sampled_from([b"\r", b"\r\n", b"\n\r", b"\n\n"]))
        lo = _pos(draw, len(data))
        hi = lo + draw(st.integers(0, 4000))
        data[lo:hi] = bytes(data[lo:hi]).replace(b"\n", new)
        return
    _byte_mutation(draw, data, TEXT_MAGIC_LEN)


@st.composite
def text_inputs(draw, seeds: list[bytes]):
    data = bytearray(draw(st.sampled_from(seeds)))
    for _ in range(draw(st.integers(1, 5))):
        _text_mutation(draw, data)
    return bytes(data)


# ---------------------------------------------------------------------------------------------
# 1-2. mutations of corpus files

@settings(max_examples=_examples(800), **FUZZ)
@given(data=st.data())
def test_mutated_binary_corpus_files(data):
    seeds = _need("binary")
    check_read(data.draw(binary_inputs(seeds), label="input"))


@settings(max_examples=_examples(500), **FUZZ)
@given(data=st.data())
def test_mutated_little_endian_corpus_files(data):
    seeds = _need("little")
    check_read(data.draw(binary_inputs(seeds), label="input"))


@settings(max_examples=_examples(500), **FUZZ)
@given(data=st.data())
def test_mutated_text_corpus_files(data):
    seeds = _need("text")
    check_read(data.draw(text_inputs(seeds), label="input"))


@pytest.mark.parametrize("kind", ["binary", "little", "text"])
def test_seeds_read_cleanly(kind):
    """The seeds (cut where large, byte-swapped for "little") are sound files, so mutations start from real structure."""
    for seed in _need(kind):
        doc = check_read(seed)
        assert isinstance(doc, Document), doc
        assert not doc.errors, [str(f) for f in doc.errors]
        if kind != "text":
            assert doc.byteorder == ("little" if kind == "little" else "big")


def _runs_seed(bo: str) -> bytes:
    """Runs of identical fixed-size objects (the binary reader decodes 16 or more in one numpy pass)."""
    tri = obj("trng", floats(0, 0, 0, 1, 0, 0, 0, 1, 0, bo=bo), bo=bo)
    kdif = obj("kdif", floats(1, 0, 0, bo=bo), bo=bo)
    pnt = obj("pnt ", floats(1, 2, 3, bo=bo), bo=bo)
    group = obj("bgng", obj("dspg", bo=bo), bo=bo) + tri * 20 + obj("endg", bo=bo)
    return binfile(tri * 40, obj("cntr", tri + kdif * 30 + pnt * 17, bo=bo), obj("dspg", bo=bo) * 20, group,
                   obj("pnt ", bo=bo) * 18, kdif * 16, bo=bo)


def test_runs_seed_reads_cleanly(warm):
    for bo in (">", "<"):
        doc = check_read(_runs_seed(bo))
        assert isinstance(doc, Document) and not doc.errors, [str(f) for f in doc.errors]
        assert doc.type_counts().get("Triangle") == 61


@settings(max_examples=_examples(300), **FUZZ)
@given(data=st.data())
def test_mutated_runs_of_identical_objects(data):
    """Lying sizes and codes inside, at the start and at the end of runs of identical objects (no corpus needed)."""
    _warm_up()
    check_read(data.draw(binary_inputs([_runs_seed(">"), _runs_seed("<")]), label="input"))


# ---------------------------------------------------------------------------------------------
# 3. random bytes behind each magic

@settings(max_examples=_examples(600), **FUZZ)
@given(magic=st.sampled_from([b"3DMF", b"FMD3", b"3DMetafile (", b"3DMetafile ( 1 6 Normal toc> )\n"]),
       tail=st.one_of(st.binary(max_size=600),
                      st.lists(st.sampled_from(TOKENS + NUMBER_JUNK + [" ", "\n"]), max_size=80).map(
                          lambda ts: " ".join(ts).encode("latin-1"))))
def test_random_bytes_after_magic(magic, tail):
    _warm_up()
    check_read(magic + tail)


@settings(max_examples=_examples(400), **FUZZ)
@given(magic=st.sampled_from([b"3DMF", b"FMD3"]),
       words=st.lists(st.one_of(st.sampled_from(LIES), st.sampled_from(TAGS).map(lambda t: int.from_bytes(t.encode("latin-1"), "big")),
                                st.integers(0, 0xFFFFFFFF)), max_size=60))
def test_random_words_after_binary_magic(magic, words):
    """Random 32-bit words (tags and lying sizes) after a valid 24-byte header."""
    _warm_up()
    bo = ">" if magic == b"3DMF" else "<"
    header = struct.pack(bo + "IHHIQ", 16, 1, 6, 0, 0)
    check_read(magic + header + b"".join(struct.pack(bo + "I", w) for w in words))


# ---------------------------------------------------------------------------------------------
# 4. deterministic lying fields

def obj(tag: str, body: bytes = b"", bo: str = ">", size: int | None = None) -> bytes:
    return struct.pack(bo + "II", _fourcc(tag), len(body) if size is None else size) + body


def binfile(*objects: bytes, toc: int = 0, bo: str = ">") -> bytes:
    magic = b"3DMF" if bo == ">" else b"FMD3"
    return magic + struct.pack(bo + "IHHIQ", 16, 1, 6, 0, toc) + b"".join(objects)


def words(*values: int, bo: str = ">") -> bytes:
    return b"".join(struct.pack(bo + "I", v & 0xFFFFFFFF) for v in values)


def floats(*values: float, bo: str = ">") -> bytes:
    return struct.pack(bo + f"{len(values)}f", *values)


def trimesh_body(n_tri=1, n_edges=0, n_points=3, pad: int = 0, bo: str = ">") -> bytes:
    """A TriMesh with the given (possibly lying) counts and data for one triangle over three points."""
    body = words(n_tri, 0, n_edges, 0, n_points, 0, bo=bo)
    body += bytes([0, 1, 2])  # 8-bit indices (numPoints <= 255)
    body += floats(0, 0, 0, 1, 0, 0, 0, 1, 0, bo=bo)
    body += floats(0, 0, 0, 1, 1, 0, bo=bo) + words(0, bo=bo)
    return body + bytes(pad)


TEXT_HEAD = "3DMetafile ( 1 6 Normal tableofcontents0> )\n"


def txt(body: str) -> bytes:
    return (TEXT_HEAD + body).encode("latin-1")


def assert_reported(result, *, offset: int | None = None, min_line: int | None = None) -> None:
    """The read said something, and (when given) at the object's offset or from the given line on."""
    locs = located(result)
    assert locs, "a lying field was accepted without any finding"
    if offset is not None:
        assert any(loc.offset == offset for loc in locs), f"nothing reported at offset {offset}: {locs}"
    if min_line is not None:
        assert any(loc.line is not None and loc.line >= min_line for loc in locs), f"nothing reported from line {min_line}: {locs}"


def assert_verbatim(result, *steps: int) -> None:
    """The object at roots[steps[0]].children[steps[1]]... was not decoded (kept verbatim) because of the lie."""
    assert isinstance(result, Document), result
    node = result.roots[steps[0]]
    for i in steps[1:]:
        node = node.children[i]
    assert isinstance(node, UnknownNode) or node.raw is not None, f"{node!r} was decoded despite its lying field"


@pytest.fixture
def warm():
    _warm_up()


@pytest.mark.parametrize("bo", [">", "<"], ids=["big", "little"])
def test_valid_handmade_trimesh_reads_cleanly(warm, bo):
    """Sanity check of the builders used below: the honest TriMesh is accepted."""
    doc = check_read(binfile(obj("tmsh", trimesh_body(bo=bo), bo=bo), bo=bo))
    assert isinstance(doc, Document)
    assert [n.type_name for n in doc.roots] == ["TriMesh"]
    assert not doc.findings, [str(f) for f in doc.findings]


@pytest.mark.parametrize("bo", [">", "<"], ids=["big", "little"])
@pytest.mark.parametrize("counts", [dict(n_points=0xFFFFFFFF), dict(n_tri=0xFFFFFFFF), dict(n_edges=0xFFFFFFFF),
                                    dict(n_tri=0x55555556, n_points=0x10000), dict(n_points=0x80000000)],
                         ids=["numPoints", "numTriangles", "numEdges", "tri-times-3-wraps", "numPoints-2^31"])
def test_trimesh_lying_counts(warm, bo, counts):
    data = binfile(obj("tmsh", trimesh_body(bo=bo, **counts), bo=bo), bo=bo)
    assert len(data) < 150
    result = check_read(data)
    assert_reported(result, offset=24)
    assert_verbatim(result, 0)


@pytest.mark.parametrize("field,value", [("positionOfArray", 0xFFFFFFFF), ("positionOfArray", 3), ("attributeType", 0x7FFFFFFF),
                                         ("attributeType", -0x80000000), ("useArrayFlag", 0xFFFFFFFF)])
def test_attribute_array_lying_fields(warm, field, value):
    fields = dict(attributeType=1, reserved=0, positionOfArray=2, positionInArray=0, useArrayFlag=0)
    fields[field] = value
    atar = obj("atar", words(*fields.values()) + floats(0, 0, 1, 0, 1, 1))  # 3 points x UV
    data = binfile(obj("cntr", obj("tmsh", trimesh_body()) + atar))
    result = check_read(data)
    if field == "useArrayFlag":  # a use array of 3 bytes is missing: the array cannot be decoded
        assert_reported(result)
        assert_verbatim(result, 0, 0)
    else:
        assert_reported(result, offset=24 + 8 + 8 + len(trimesh_body()))
        assert_verbatim(result, 0, 0)


def test_attribute_array_sized_by_huge_trimesh(warm):
    """An AttributeArray whose TriMesh (the one before it) failed on a lying count."""
    atar = obj("atar", words(1, 0, 2, 0, 0) + floats(0, 0, 1, 0, 1, 1))
    result = check_read(binfile(obj("cntr", obj("tmsh", trimesh_body(n_points=0xFFFFFFFF)) + atar)))
    assert_reported(result)


TEXT_TRIMESH = "TriMesh ( {tri} 0 {edges} 0 {points} {vattr}  0 1 2  0 0 0 1 0 0 0 1 0  0 0 0 1 1 0 False )"


def test_valid_handmade_text_trimesh_reads_cleanly(warm):
    doc = check_read(txt(TEXT_TRIMESH.format(tri=1, edges=0, points=3, vattr=0)))
    assert [n.type_name for n in doc.roots] == ["TriMesh"] and not doc.findings, [str(f) for f in doc.findings]
    trimesh = TEXT_TRIMESH.format(tri=1, edges=0, points=3, vattr=1)
    doc = check_read(txt(f"Container ( {trimesh} AttributeArray ( 1 0 2 0 0  0 0 1 0 1 1 ) )"))
    assert [c.type_name for c in doc.roots[0].children] == ["AttributeArray"] and not doc.findings, [str(f) for f in doc.findings]


@pytest.mark.parametrize("counts", [dict(points="4294967295"), dict(tri="4294967295"), dict(edges="4294967295"),
                                    dict(points="1e999"), dict(tri="nan"), dict(points="100000000")],
                         ids=["numPoints", "numTriangles", "numEdges", "numPoints-inf", "numTriangles-nan", "numPoints-1e8"])
def test_trimesh_lying_counts_text(warm, counts):
    fields = dict(tri="1", edges="0", points="3", vattr="0") | counts
    result = check_read(txt(TEXT_TRIMESH.format(**fields) + "\n"))
    assert_reported(result, min_line=2)
    assert_verbatim(result, 0)


@pytest.mark.parametrize("position", ["4294967295", "3", "1e999", "-1"])
def test_attribute_array_lying_position_text(warm, position):
    trimesh = TEXT_TRIMESH.format(tri="1", edges="0", points="3", vattr="1")
    result = check_read(txt(f"Container (\n {trimesh}\n AttributeArray ( 1 0 {position} 0 0  0 0 1 0 1 1 )\n)\n"))
    assert_reported(result, min_line=3)
    assert_verbatim(result, 0, 0)


@pytest.mark.parametrize("n_faces,n_contours", [(0xFFFFFFFF, 0), (0xFFFFFFFF, 0xFFFFFFFF), (0x40000000, 0), (2, 0xFFFFFFFE)])
def test_mesh_lying_face_counts_binary(warm, n_faces, n_contours):
    body = words(3) + floats(0, 0, 0, 1, 0, 0, 0, 1, 0) + words(n_faces, n_contours, 3, 0, 1, 2)
    result = check_read(binfile(obj("mesh", body)))
    assert_reported(result, offset=24)
    assert_verbatim(result, 0)


@pytest.mark.parametrize("n_faces,n_contours", [("4294967295", "0"), ("4294967295", "4294967295"), ("100000000", "0"),
                                                ("1e9", "0"), ("1e999", "0"), ("nan", "0")])
def test_mesh_lying_face_counts_text(warm, n_faces, n_contours):
    result = check_read(txt(f"Mesh (\n 3 0 0 0 1 0 0 0 1 0\n {n_faces} {n_contours}\n 3 0 1 2\n)\n"))
    assert_reported(result, min_line=2)
    assert_verbatim(result, 0)


@pytest.mark.parametrize("n", ["4294967295", "100000000"])
def test_mesh_corners_lying_count_text(warm, n):
    mesh = "Mesh ( 3 0 0 0 1 0 0 0 1 0 1 0 3 0 1 2 )"
    result = check_read(txt(f"Container (\n {mesh}\n MeshCorners ( {n} 0 1 0 )\n)\n"))
    assert_reported(result, min_line=2)
    assert_verbatim(result, 0, 0)


@pytest.mark.parametrize("tag", ["txpm", "txmm", "mrkp"])
@pytest.mark.parametrize("row_bytes,height", [(0xFFFFFFFF, 0xFFFFFFFF), (0x10000, 0x10000), (4, 0xFFFFFFFF)])
def test_pixmap_lying_image_size_binary(warm, tag, row_bytes, height):
    if tag == "txpm":  # width height rowBytes pixelSize pixelType bitOrder byteOrder image
        head = words(1, height, row_bytes, 32, 0, 0, 0)
    elif tag == "txmm":  # useMipmapping pixelType bitOrder byteOrder width height rowBytes offset image
        head = words(0, 0, 0, 0, 1, height, row_bytes, 0)
    else:  # position xOffset yOffset width height rowBytes pixelSize pixelType bitOrder byteOrder image
        head = floats(0, 0, 0) + words(0, 0, 1, height, row_bytes, 32, 0, 0, 0)
    result = check_read(binfile(obj(tag, head + bytes(16))))
    assert_reported(result, offset=24)
    assert_verbatim(result, 0)


@pytest.mark.parametrize("row_bytes,height", [("4294967295", "4294967295"), ("65536", "65536"), ("1e12", "1"), ("-4", "1")])
def test_pixmap_lying_image_size_text(warm, row_bytes, height):
    result = check_read(txt(f"PixmapTexture (\n 1 {height} {row_bytes} 32 RGB32 BigEndian BigEndian\n 0x00000000\n)\n"))
    assert_reported(result, min_line=2)
    assert_verbatim(result, 0)


def _toc(entries: list[tuple[int, int, int]], n: int | None = None, size: int | None = None, next_toc: int = 0,
         entry_type: int = 1, entry_size: int = 16) -> bytes:
    body = struct.pack(">QIiIII", next_toc, 10, -1, entry_type, entry_size, len(entries) if n is None else n)
    for ref_id, where, code in entries:
        body += struct.pack(">IQI", ref_id, where, code) if entry_type == 1 else struct.pack(">IQ", ref_id, where)
    return obj("toc ", body, size=size)


KDIF = obj("kdif", floats(1, 0, 0))
REF1 = obj("rfrn", words(1))


def _toc_file(toc_obj_of) -> bytes:
    """Header, DiffuseColor at 24, Reference(1) at 44, TOC at 56 (built by ``toc_obj_of(toc_offset, file_len_without_toc)``)."""
    prefix_len = 24 + len(KDIF) + len(REF1)
    toc_at = prefix_len
    return binfile(KDIF, REF1, toc_obj_of(toc_at, prefix_len), toc=toc_at)


def test_handmade_toc_resolves_reference(warm):
    doc = check_read(_toc_file(lambda at, n: _toc([(1, 24, _fourcc("kdif"))])))
    assert isinstance(doc, Document) and not doc.errors
    ref = doc.roots[1]
    assert getattr(ref, "target", None) is doc.roots[0], [str(f) for f in doc.findings]


@pytest.mark.parametrize("case", [
    "nEntries-huge", "nEntries-wraps-size", "entry-size-lies", "entry-type-lies", "offset-outside", "offset-mid-object",
    "offset-at-toc", "offset-huge", "toc-location-outside", "toc-location-mid-object", "toc-location-huge",
    "toc-chain-loops", "toc-chain-outside", "toc-size-huge",
])
def test_toc_lies(warm, case):
    kd = _fourcc("kdif")
    builders = {
        "nEntries-huge": lambda at, n: _toc([(1, 24, kd)], n=0xFFFFFFFF, size=44),
        # 28 + 0x10000000 * 16 wraps to 28 in 32 bits
        "nEntries-wraps-size": lambda at, n: _toc([], n=0x10000000, size=28),
        "entry-size-lies": lambda at, n: _toc([(1, 24, kd)], entry_size=0xFFFFFFFF),
        "entry-type-lies": lambda at, n: _toc([(1, 24, kd)], entry_type=7),
        "offset-outside": lambda at, n: _toc([(1, 10_000, kd)]),
        "offset-mid-object": lambda at, n: _toc([(1, 28, kd)]),
        "offset-at-toc": lambda at, n: _toc([(1, at, kd)]),
        "offset-huge": lambda at, n: _toc([(1, 2**64 - 1, kd)]),
        "toc-chain-loops": lambda at, n: _toc([(1, 24, kd)], next_toc=at),
        "toc-chain-outside": lambda at, n: _toc([(1, 24, kd)], next_toc=2**40),
        "toc-size-huge": lambda at, n: _toc([(1, 24, kd)], size=0xFFFFFFF0),
    }
    if case.startswith("toc-location"):
        where = {"toc-location-outside": 5000, "toc-location-mid-object": 28, "toc-location-huge": 2**64 - 9}[case]
        data = bytearray(_toc_file(lambda at, n: _toc([(1, 24, kd)])))
        struct.pack_into(">Q", data, 16, where)
        data = bytes(data)
    else:
        data = _toc_file(builders[case])
    result = check_read(data)
    assert_reported(result)
    if case in ("offset-outside", "offset-mid-object", "offset-huge", "offset-at-toc"):
        assert isinstance(result, Document)
        assert getattr(result.roots[1], "target", None) is None
        assert any(loc.offset == 44 for loc in located(result)), "the unresolved Reference is not reported at its offset"


def test_reference_to_missing_ref_id_binary(warm):
    data = _toc_file(lambda at, n: _toc([(1, 24, _fourcc("kdif"))]))
    data = data.replace(REF1, obj("rfrn", words(77)))
    result = check_read(data)
    assert isinstance(result, Document)
    assert getattr(result.roots[1], "target", None) is None
    assert_reported(result, offset=44)


def test_reference_without_toc_binary(warm):
    result = check_read(binfile(KDIF, obj("rfrn", words(1)), obj("rfrn", words(1), size=3)))
    assert_reported(result, offset=44)


def test_reference_to_missing_ref_id_text(warm):
    body = ("red: DiffuseColor ( 1 0 0 )\n"
            "Reference ( 7 )\n"
            "tableofcontents0: TableOfContents ( nextTOC> 2 -1 0 12 1 1 red> )\n")
    result = check_read(txt(body))
    assert isinstance(result, Document)
    assert_reported(result, min_line=3)


@pytest.mark.parametrize("n", ["4294967295", "1e999", "inf", "nan", "-1"])
def test_text_toc_lying_entry_count(warm, n):
    body = ("red: DiffuseColor ( 1 0 0 )\n"
            "Reference ( 1 )\n"
            f"tableofcontents0: TableOfContents ( nextTOC> 2 -1 0 12 {n} 1 red> )\n")
    result = check_read(txt(body))
    assert_reported(result)


@pytest.mark.parametrize("type_name", ["Zz0 E", "E", "Acme - 3", "x 1e"])
def test_text_toc_entry_type_names_that_look_like_numbers(warm, type_name):
    """An entry's type name is free text: a word like 'E' or '-' is not a bad number (it was an internal error)."""
    body = ("Reference ( 1 )\n"
            f"obj1: {type_name} ( )\n"
            f"tableofcontents0: TableOfContents ( nextTOC> 2 -1 1 16 1 1 obj1> {type_name} )\n")
    doc = check_read(txt(body))
    assert isinstance(doc, Document)
    assert getattr(doc.roots[0], "target", None) is doc.roots[1], [str(f) for f in doc.findings]


@pytest.mark.parametrize("value", ["1e999", "nan", "inf", "4294967296", "-1", "0x", "1.5"])
def test_text_reference_and_header_junk_numbers(warm, value):
    check_read(txt(f"Reference ( {value} )\n"))
    check_read(f"3DMetafile ( {value} 6 Normal toc> )\nDiffuseColor ( 1 0 0 )\n".encode())
    check_read(f"3DMetafile ( 1 6 {value} toc> )\nDiffuseColor ( 1 0 0 )\n".encode())


DEEP = 10_000
FLOOD = 3_000  # tiny objects cost ~150 us each to read: 3000 keep a flood well under the time limit


def _nest(tag: str, depth: int, inner: bytes, bo: str = ">") -> bytes:
    """``depth`` objects of type ``tag``, each holding the next (built inside out, linear time)."""
    head = struct.Struct(bo + "II")
    parts = []
    size = len(inner)
    code = _fourcc(tag)
    for _ in range(depth):
        parts.append(head.pack(code, size))
        size += 8
    return b"".join(reversed(parts)) + inner


@pytest.mark.parametrize("bo", [">", "<"], ids=["big", "little"])
@pytest.mark.parametrize("tag", ["cntr", "bgng"])
def test_binary_nesting_10000_deep(warm, bo, tag):
    inner = obj("kdif", floats(1, 0, 0, bo=bo), bo=bo)
    if tag == "bgng":
        inner = obj("dspg", bo=bo) + inner
    result = check_read(binfile(_nest(tag, DEEP, inner, bo), bo=bo))
    assert_reported(result)


def test_binary_nesting_alternating_10000_deep(warm):
    inner = obj("dspg") + obj("kdif", floats(1, 0, 0))
    for i in range(DEEP):
        inner = obj("cntr" if i % 2 else "bgng", inner)
    result = check_read(binfile(inner))
    assert_reported(result)


def test_binary_nesting_10000_deep_with_lying_sizes(warm):
    """Every container claims the whole rest of the file (and more)."""
    data = binfile(b"".join(obj("cntr", size=0xFFFFFFFF) for _ in range(DEEP)))
    assert_reported(check_read(data))


@pytest.mark.parametrize("body", [
    "(" * DEEP + ")" * DEEP,
    "(" * DEEP,
    "Container ( " * DEEP + "DiffuseColor ( 1 0 0 ) " + ") " * DEEP,
    "Container ( " * DEEP,
    "BeginGroup ( " * DEEP + "DisplayGroup ( ) " + ") " * DEEP,
    "BeginGroup ( DisplayGroup ( ) ) " * DEEP,  # never closed: 10000 nested groups
    "BeginGroup ( DisplayGroup ( ) ) Container ( " * DEEP,
    "Container ( DiffuseColor ( 1 0 0 ) ( " * DEEP,
    "DiffuseColor ( " * DEEP,
    "\"" * DEEP,
], ids=["parens", "open-parens", "containers", "unclosed-containers", "groups-in-groups", "open-groups",
        "open-groups-and-containers", "containers-and-parens", "unclosed-leaves", "quotes"])
def test_text_nesting_10000_deep(warm, body):
    result = check_read(txt(body))
    assert_reported(result)


@pytest.mark.parametrize("body,reported", [
    (")" * FLOOD, True),
    ("EndGroup ( ) " * FLOOD, True),
    ("foo ( ) " * FLOOD, True),
    ("x: " * FLOOD + "DiffuseColor ( 1 0 0 )", False),
    ("DisplayGroup ( ) " * FLOOD, False),
], ids=["close-parens", "endgroups", "unknown-objects", "labels", "groups"])
def test_text_floods_of_tiny_objects(warm, body, reported):
    """Thousands of tiny objects or stray tokens: linear time and memory (a Node or Finding each, ~1 KB, is by design)."""
    result = check_read(txt(body), mem_factor=400)
    if reported:
        assert_reported(result)


@pytest.mark.parametrize("body", [
    "# (\n" * DEEP + "DiffuseColor ( 1 0 0 )",
    "\n" * DEEP + "\r" * DEEP + "DiffuseColor ( 1 0 0 )",
    'Type ( -1 "' + "a" * 100_000 + '" )',
    'UnknownText ( "x" "' + "a ( ) # " * 20_000 + '" )',
    'DiffuseColor ( "' + "a" * 100_000 + " )",
    'DiffuseColor ( 1 0 0 ) "' + "a" * 100_000,
], ids=["comment-lines", "blank-lines", "long-string", "long-unknown-text", "unterminated-string", "stray-quote"])
def test_text_long_comments_and_strings(warm, body):
    """Regular expressions over comments and strings must not keep per-character state (they did: ~130 bytes a char)."""
    check_read(txt(body))


def test_binary_begin_groups_never_closed(warm):
    """10000 sibling BeginGroups without EndGroup nest 10000 deep (quadratic paths before the depth limit)."""
    result = check_read(binfile(obj("bgng", obj("dspg")) * DEEP))
    assert_reported(result)


def test_binary_begin_groups_never_closed_in_containers(warm):
    level = obj("bgng", obj("dspg")) * 200
    inner = KDIF
    for _ in range(50):
        inner = obj("cntr", KDIF + level + inner)
    assert_reported(check_read(binfile(inner)))


def test_text_nesting_without_header_content(warm):
    assert_reported(check_read(b"3DMetafile " + b"(" * DEEP))
    assert_reported(check_read(b"3DMetafile ( 1 6 Normal toc> " + b"(" * DEEP + b")" * DEEP))


@pytest.mark.parametrize("data", [b"", b"3", b"3DM", b"3DMF", b"3DMF\0\0\0\x10", b"FMD3" + bytes(19), b"3DMF" + bytes(20),
                                  b"3DMetafile", b"3DMetafile (", b"3DMetafile ( 1 6", b"\xef\xbb\xbf3DMetafile ( 1 6 Normal x> )",
                                  b"# c\r3DMetafile ( 1 6 Normal x> )", b"#" * 5000, b"\0" * 100, b"3dmetafile()"])
def test_tiny_and_truncated_inputs(warm, data):
    check_read(data)


def test_truncation_at_every_offset_of_a_small_binary_file(warm):
    tri = binfile(obj("cntr", obj("tmsh", trimesh_body()) + obj("atar", words(1, 0, 2, 0, 0) + floats(0, 0, 1, 0, 1, 1))),
                  _nest("bgng", 2, obj("dspg") + KDIF), obj("endg"), obj("endg"))
    for n in range(len(tri) + 1):
        check_read(tri[:n])


def test_fractional_mesh_face_count_in_text_does_not_hang(warm):
    """Regression: a count of 2.7 made the run splitter take zero records per step, forever."""
    data = b"3DMetafile ( 1 6 Normal toc> )\nMesh ( 3  0 0 0 1 0 0 0 1 0  1 0  2.7 0 1 2 )\n"
    check_read(data)
    doc = read_bytes(data)
    assert doc.roots[0].category == "unknown"

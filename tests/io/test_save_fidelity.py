"""Saving never loses or changes what was read (issue 9, point 7), and reads stay bounded (point 8).

The rule: every document that reads, whatever its findings, saves as text, as big-endian binary
and as little-endian binary to a file that our reader accepts and that reads back equal
(``first_difference`` is None).  The only exceptions are the documented limits of the text
encoding, and each must be reported as a finding of the save when it applies:

* float payloads text cannot spell (NaN payloads other than the one ``nan`` reads back as);
* trailing bytes after the last object (a binary-only artefact; not part of the document tree).

Inputs are mutations of real corpus files, made by :func:`mutate`: bit flips, byte overwrites,
truncations, junk insertions, size and count fields that lie, changed type tags, and for text
deleted or inserted tokens and parentheses, and numbers replaced by junk.  The mutations are driven
by a ``pick(n)`` function, so the same generator serves Hypothesis (``derandomize=True``, shrinking)
and a plain ``random.Random`` for measurement runs (``python -m tests.io.test_save_fidelity``).
``THREEDMF_FUZZ_SCALE`` multiplies the number of examples.
"""
from __future__ import annotations

import functools
import os
import random
import re
import struct
import sys
import time
import tracemalloc
from collections import Counter
from typing import Callable

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import corpus_files, corpus_root
from threedmf.io import read_bytes, write_bytes
from threedmf.io.files import encode
from threedmf.model import ThreeDMFError, UnknownNode, first_difference
from tests.io.test_fuzz import KDIF, _fourcc, binfile, floats, obj, txt

SCALE = max(float(os.environ.get("THREEDMF_FUZZ_SCALE", "1")), 0.01)
SEED_LIMIT = 24_000  # seeds are cut at an object (or line) boundary to about this size: a save test reads 4 times
ENCODINGS = (("binary", "big"), ("binary", "little"), ("text", "big"))  # text last: its NaN check edits the document
Pick = Callable[[int], int]  # pick(n) -> an integer in [0, n)

LIES = (0, 1, 2, 3, 4, 7, 8, 12, 16, 0x7F, 0xFF, 0x100, 0xFFFF, 0x10000, 0x7FFFFFFF, 0x80000000, 0xFFFFFFF8,
        0xFFFFFFFC, 0xFFFFFFFF, 0x40000000, 0x10000000)
TAGS = ("cntr", "bgng", "endg", "rfrn", "toc ", "type", "tmsh", "atar", "mesh", "txpm", "attr", "kdif", "dspg",
        "ukbn", "uktx", "shdr", "trng", "\0\0\0\0", "\xff\xff\xff\xff", "zzzz")
TEXT_TOKENS = ("(", ")", "Container (", "BeginGroup (", "EndGroup ( )", "Reference ( 1 )", "TriMesh (",
               "AttributeArray (", "lbl:", ">", "|", '"', "#", "0x0", "True", "DisplayGroup ( )", "nan", "-1",
               "4294967295", "\0", "\xff", "Foo Bar ( 1 )", 'UnknownText ( "a\0b" "x" )')
NUMBER_JUNK = ("4294967296", "4294967295", "-1", "1e999", "nan", "inf", "0x", "0xFFFFFFFF", "65536", "1.5", "0",
               "2147483648", "-0")
NUMBER_AT = re.compile(rb"(?<![0-9A-Za-z])-?[0-9][0-9A-Za-z.+\-]*")
TOKEN_AT = re.compile(rb"[^\s()]+|[()]")


# ---------------------------------------------------------------------------------------------
# the mutation generator

def object_spans(data: bytes, bo: str, start: int, end: int, depth: int = 0, out: list | None = None) -> list:
    """(offset, code, size) of every binary object in [start, end), descending into containers and groups."""
    out = [] if out is None else out
    hdr = struct.Struct(bo + "II")
    pos = start
    while end - pos >= 8 and len(out) < 5000:
        code, size = hdr.unpack_from(data, pos)
        body = pos + 8
        if body + size > end:
            break
        out.append((pos, code, size))
        if code in (_CNTR, _BGNG) and depth < 32:
            object_spans(data, bo, body, body + size, depth + 1, out)
        pos = body + size
    return out


_CNTR = int.from_bytes(b"cntr", "big")
_BGNG = int.from_bytes(b"bgng", "big")

BINARY_OPS = ("flip", "overwrite", "truncate", "insert", "delete", "size", "size", "count", "count", "tag", "toc")
TEXT_OPS = ("flip", "overwrite", "truncate", "insert", "delete", "token-", "token-", "token+", "token+", "paren",
            "number", "number")


def mutate(data: bytes, pick: Pick, steps: int) -> tuple[bytes, list[str]]:
    """``data`` with ``steps`` mutations chosen by ``pick``; also the names of the mutations made."""
    buf = bytearray(data)
    binary = data[:4] in (b"3DMF", b"FMD3")
    bo = ">" if data[:4] == b"3DMF" else "<"
    done = []
    for _ in range(steps):
        ops = BINARY_OPS if binary else TEXT_OPS
        op = ops[pick(len(ops))]
        done.append(op)
        (_binary_op if binary else _text_op)(buf, op, pick, bo)
    return bytes(buf), done


def _choice(pick: Pick, seq):
    return seq[pick(len(seq))]


def _at(pick: Pick, n: int, lo: int) -> int:
    lo = min(lo, n)
    return lo + pick(n - lo + 1)


def _byte_op(buf: bytearray, op: str, pick: Pick, lo: int) -> None:
    n = len(buf)
    pos = _at(pick, max(n - 1, 0), lo)
    if op == "flip" and n:
        buf[pos] ^= 1 << pick(8)
    elif op == "overwrite" and n:
        buf[pos:pos + 1 + pick(8)] = bytes(pick(256) for _ in range(1 + pick(8)))
    elif op == "truncate":
        del buf[pos:]
    elif op == "insert":
        buf[pos:pos] = bytes(pick(256) for _ in range(1 + pick(16)))
    elif op == "delete":
        del buf[pos:pos + 1 + pick(16)]


def _lie(pick: Pick, size: int | None = None) -> int:
    choices = list(LIES) + ([max(size + d, 0) & 0xFFFFFFFF for d in (-8, -4, -2, -1, 1, 2, 4, 8)] if size is not None else [])
    if pick(4) == 0:
        return pick(1 << 16) * (1 << 16) + pick(1 << 16)
    return _choice(pick, choices)


def _binary_op(buf: bytearray, op: str, pick: Pick, bo: str) -> None:
    if op in ("flip", "overwrite", "truncate", "insert", "delete") or len(buf) < 24:
        _byte_op(buf, op if op in ("flip", "overwrite", "truncate", "insert", "delete") else "flip", pick, 4)
        return
    if op == "toc":
        struct.pack_into(bo + "Q", buf, 16, _choice(pick, (0, 1, 16, 24, len(buf), len(buf) - 8, pick(len(buf) + 64),
                                                           2**64 - 1)))
        return
    spans = object_spans(bytes(buf), bo, 24, len(buf))
    if not spans:
        _byte_op(buf, "flip", pick, 4)
        return
    pos, code, size = _choice(pick, spans)
    if op == "size":
        struct.pack_into(bo + "I", buf, pos + 4, _lie(pick, size))
    elif op == "tag":
        struct.pack_into(bo + "I", buf, pos, int.from_bytes(_choice(pick, TAGS).encode("latin-1"), "big"))
    else:  # a count, size or index among the first words of the data
        words = min(size // 4, 24)
        if words == 0:
            struct.pack_into(bo + "I", buf, pos + 4, _lie(pick, size))
        else:
            struct.pack_into(bo + "I", buf, pos + 8 + 4 * pick(words), _lie(pick))


def _text_op(buf: bytearray, op: str, pick: Pick, bo: str) -> None:
    lo = len(b"3DMetafile")
    text = bytes(buf)
    if op in ("flip", "overwrite", "truncate", "insert", "delete"):
        _byte_op(buf, op, pick, lo)
        return
    if op == "token+":
        at = _at(pick, len(buf), lo)
        buf[at:at] = b" " + _choice(pick, TEXT_TOKENS).encode("latin-1") + b" "
        return
    pattern = {"token-": TOKEN_AT, "paren": re.compile(rb"[()]"), "number": NUMBER_AT}[op]
    spans = [m.span() for m in pattern.finditer(text, lo)]
    if not spans:
        _byte_op(buf, "flip", pick, lo)
        return
    i, j = _choice(pick, spans)
    if op == "number":
        buf[i:j] = _choice(pick, NUMBER_JUNK).encode("latin-1")
    elif op == "paren" and pick(2):
        buf[i:i] = buf[i:j]
    else:
        del buf[i:j]


# ---------------------------------------------------------------------------------------------
# seeds

def _cut_binary(data: bytes, limit: int) -> bytes:
    """Whole top-level objects up to about ``limit`` bytes (a mutation seed needs structure, not bulk)."""
    if len(data) <= limit:
        return data
    bo = ">" if data[:4] == b"3DMF" else "<"
    hdr = struct.Struct(bo + "II")
    pos = 24
    while len(data) - pos >= 8:
        size = hdr.unpack_from(data, pos)[1]
        if pos + 8 + size > limit and pos > 24:
            break
        pos += 8 + size
    return data[:min(pos, len(data))] if pos <= 4 * limit else data[:24]


def _cut_text(data: bytes, limit: int) -> bytes:
    if len(data) <= limit:
        return data
    nl = data.rfind(b"\n", 0, limit)
    return data[:nl + 1 if nl > 0 else limit]


@functools.lru_cache(maxsize=None)
def seed_files(limit: int = SEED_LIMIT) -> tuple[tuple[str, bytes], ...]:
    """(name, bytes) of every corpus file that reads after cutting to ``limit``, plus a little-endian copy of some."""
    seeds = []
    for p in corpus_files():
        raw = p.read_bytes()
        data = _cut_binary(raw, limit) if raw[:4] in (b"3DMF", b"FMD3") else _cut_text(raw, limit)
        try:
            doc = read_bytes(data)
        except ThreeDMFError:
            continue
        seeds.append((p.name, data))
        if data[:4] == b"3DMF" and len(seeds) % 3 == 0:
            try:
                seeds.append((p.name + "@le", write_bytes(doc, "binary", "little")))
            except Exception:  # noqa: BLE001 - the save property below reports a writer that fails
                pass
    return tuple(seeds)


def _need_seeds():
    if not corpus_root().is_dir():
        pytest.skip(f"3DMF corpus not found at {corpus_root()} (set THREEDMF_CORPUS)")
    seeds = seed_files()
    if not seeds:
        pytest.skip("no corpus file reads")
    return seeds


# ---------------------------------------------------------------------------------------------
# the property

def expected_trailing(doc, byteorder: str) -> bytes:
    """The trailing bytes a binary save in ``byteorder`` must keep: their object header follows the byte order."""
    data = doc.trailing
    if len(data) < 8 or doc.byteorder == byteorder or doc.encoding != "binary":
        return data
    return data[3::-1] + data[7:3:-1] + data[8:]


def save_failures(doc) -> list[tuple[str, str]]:
    """(encoding/byte order, what went wrong) for every save of ``doc`` that does not read back equal."""
    failures = []
    for encoding, byteorder in ENCODINGS:
        where = f"{encoding}/{byteorder}"
        try:
            chunks, findings = encode(doc, encoding, byteorder)
        except Exception as exc:  # noqa: BLE001 - any refusal breaks the rule; the class is what we report
            failures.append((where, f"save raised {type(exc).__name__}: {exc}"))
            continue
        data = b"".join(chunks)
        try:
            again = read_bytes(data)
        except ThreeDMFError as exc:
            failures.append((where, f"saved file does not read: {exc}"))
            continue
        diff = first_difference(doc, again)
        if diff is None and encoding == "binary" and again.trailing != expected_trailing(doc, byteorder):
            diff = "trailing bytes differ"
        if diff is None:
            continue
        if encoding == "text" and any("NaN payload" in f.message for f in findings):
            # the documented text limit, reported by the save: equal once every NaN is the plain one
            _plain_nans(doc)
            _plain_nans(again)
            diff = first_difference(doc, again)
            if diff is None:
                continue
        failures.append((where, diff))
    return failures


def _plain_nans(doc) -> None:
    """Replace every NaN in the document's float fields by the one ``nan`` reads as (in place)."""
    for node in doc.nodes():
        for name, value in list(node.fields.items()):
            if isinstance(value, np.ndarray) and value.dtype.kind == "f" and np.isnan(value).any():
                node.fields[name] = np.where(np.isnan(value), np.array(np.nan, value.dtype), value)
            elif isinstance(value, float) and value != value:
                node.fields[name] = float("nan")
            elif isinstance(value, tuple) and any(isinstance(x, float) and x != x for x in value):
                node.fields[name] = tuple(float("nan") if isinstance(x, float) and x != x else x for x in value)


def bounded_read(data: bytes) -> tuple[object, float, int]:
    """(Document or ThreeDMFError, seconds, peak bytes) of one read."""
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        try:
            result = read_bytes(data)
        except ThreeDMFError as exc:
            result = exc
        elapsed = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return result, elapsed, peak


TIME_LIMIT_S = 2.0


def memory_limit(data: bytes) -> int:
    return 20 * len(data) + 50 * 1024 * 1024


FUZZ = dict(deadline=None, database=None, derandomize=True,
            suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])


def _examples(n: int) -> int:
    return max(1, int(n * SCALE))


def _draw_input(data, seeds=None) -> bytes:
    seeds = seeds or _need_seeds()
    name, seed = data.draw(st.sampled_from(seeds), label="seed")
    pick = lambda n: data.draw(st.integers(0, max(n - 1, 0))) if n > 1 else 0  # noqa: E731
    mutated, ops = mutate(seed, pick, 1 + pick(4))
    data.draw(st.just((name, ops)), label="mutations")
    return mutated


@settings(max_examples=_examples(150), **FUZZ)
@given(data=st.data())
def test_every_readable_mutation_saves_faithfully(data):
    mutated = _draw_input(data)
    try:
        doc = read_bytes(mutated)
    except ThreeDMFError:
        return
    failures = save_failures(doc)
    assert not failures, failures


@settings(max_examples=_examples(150), **FUZZ)
@given(data=st.data())
def test_every_read_is_bounded(data):
    mutated = _draw_input(data)
    _, elapsed, peak = bounded_read(mutated)
    assert min(elapsed, _timed_read(mutated)) <= TIME_LIMIT_S, f"read took {elapsed:.2f} s"
    assert peak <= memory_limit(mutated), f"read of {len(mutated)} bytes peaked at {peak} bytes"


@functools.lru_cache(maxsize=None)
def whole_files() -> tuple[tuple[str, bytes], ...]:
    """The corpus files too large to be cut seeds, whole: lying counts in big files allocate the most."""
    return tuple((name, data) for name, data in seed_files(1 << 30) if len(data) > SEED_LIMIT)


@settings(max_examples=_examples(25), **FUZZ)
@given(data=st.data())
def test_every_read_of_a_whole_mutated_file_is_bounded(data):
    _need_seeds()
    if not whole_files():
        pytest.skip("no corpus file larger than a seed")
    mutated = _draw_input(data, whole_files())
    _, elapsed, peak = bounded_read(mutated)
    assert min(elapsed, _timed_read(mutated)) <= TIME_LIMIT_S, f"read took {elapsed:.2f} s"
    assert peak <= memory_limit(mutated), f"read of {len(mutated)} bytes peaked at {peak} bytes"


def test_every_seed_saves_faithfully():
    for name, seed in _need_seeds():
        failures = save_failures(read_bytes(seed))
        assert not failures, (name, failures)


def _timed_read(data: bytes) -> float:
    t0 = time.perf_counter()
    try:
        read_bytes(data)
    except ThreeDMFError:
        pass
    return time.perf_counter() - t0


_TRI = obj("trng", floats(0, 0, 0, 1, 0, 0, 0, 1, 0))
_SHORT_TRI = obj("trng", floats(0, 0, 0, 1, 0, 0, 0, 1))  # one float short: kept verbatim


FLOODS = {
    "alternating-runs": lambda: binfile((_TRI + _SHORT_TRI) * 12_000),
    "stray-endgroups": lambda: binfile(obj("endg") * 125_000),
    "unknown-objects": lambda: binfile(obj("zzzz") * 125_000),
    "empty-containers": lambda: binfile(obj("cntr") * 125_000),
    "short-references": lambda: binfile(obj("rfrn") * 125_000),
    "quotes-in-leaves": lambda: txt('DiffuseColor ( 1 0 " 0 )\n' * 30_000),
    "unbalanced-strings": lambda: txt('Type ( -1 "a )\n' * 40_000),
    "text-unknown-objects": lambda: txt("f ( ) " * 100_000),
    "stray-parens": lambda: txt(")" * 1_000_000),
}


@pytest.mark.parametrize("case", sorted(FLOODS))
def test_floods_of_small_damaged_objects_read_within_the_bounds(case):
    """About 1 MB of objects that each need the slow path (a run broken at every object, a finding each)."""
    data = FLOODS[case]()
    _, elapsed, peak = bounded_read(data)
    assert peak <= memory_limit(data), f"read of {len(data)} bytes peaked at {peak} bytes"
    assert min(elapsed, _timed_read(data)) <= TIME_LIMIT_S, f"read of {len(data)} bytes took {elapsed:.2f} s"


def test_findings_of_one_kind_are_listed_up_to_a_limit_then_counted():
    from threedmf.io.finding_log import PER_KIND

    doc = read_bytes(binfile(*(obj("zzzz") + obj("cntr") for _ in range(3 * PER_KIND))))
    unknown = [f for f in doc.findings if "'zzzz'" in f.message]
    assert len(unknown) == PER_KIND + 1, len(unknown)
    summary = unknown[-1]
    assert f"{2 * PER_KIND} more finding(s)" in summary.message and summary.location.offset == 24 + 16 * PER_KIND
    assert sum("empty Container" in f.message for f in doc.findings) == PER_KIND + 1
    few = read_bytes(txt(") ) DiffuseColor ( 1 0 0 ) )"))
    assert [f.message for f in few.findings] == ["2 unmatched ')' at top level (ignored)", "unmatched ')' at top level (ignored)"]


# ---------------------------------------------------------------------------------------------
# one hand-made file per class of the mutation run (no corpus needed)

def _saves_faithfully(data: bytes):
    doc = read_bytes(data)
    failures = save_failures(doc)
    assert not failures, failures
    return doc


def test_truncated_known_object_in_a_container_stays_verbatim():
    """Class "damaged object parsed as a real one after the save normalises its size"."""
    kdif = obj("kdif", floats(1, 0, 0), size=40)  # claims more than its container holds
    doc = _saves_faithfully(binfile(obj("cntr", obj("attr") + kdif)))
    kept = doc.roots[0].children[0]
    assert isinstance(kept, UnknownNode) and kept.code == _fourcc("kdif")
    assert b"ukbn" in write_bytes(doc, "binary"), "written in an UnknownBinary carrier"


def test_malformed_known_object_keeps_its_bytes_when_they_still_do_not_decode():
    data = binfile(obj("kdif", floats(1, 1)))
    assert write_bytes(_saves_faithfully(data)) == data


def test_empty_container_and_short_reference_stay_verbatim():
    data = binfile(obj("cntr"), obj("rfrn", b"\0\0"))
    assert write_bytes(_saves_faithfully(data)) == data


def test_unknown_text_object_holding_a_nul_keeps_its_name_and_text():
    """Class "an unknown text object whose name holds a NUL becomes uktx"."""
    doc = _saves_faithfully(txt("Foo Bar ( 1 \0 2 )\nBaz\0 ( x )\n"))
    assert [n.type_name for n in doc.roots][0] == "Foo Bar"


def test_trailing_junk_is_not_read_as_objects_after_a_byte_order_change():
    for bo in (">", "<"):
        junk = struct.pack(bo + "II", 0x6B646966, 12) + b"\0" * 8  # a DiffuseColor header claiming 12 of 8 bytes
        doc = _saves_faithfully(binfile(obj("kdif", floats(1, 0, 0, bo=bo), bo=bo), bo=bo) + junk)
        assert len(doc.roots) == 1 and doc.trailing == junk


def test_trailing_bytes_in_a_text_save_are_reported():
    doc = read_bytes(binfile(obj("kdif", floats(1, 0, 0))) + b"\0" * 12)
    assert doc.trailing
    _, findings = encode(doc, "text")
    assert any("trailing bytes" in f.message for f in findings)


def test_a_nan_payload_is_kept_in_binary_and_reported_in_text():
    payload = struct.pack(">I", 0x7FC00123)
    data = binfile(obj("kdif", payload + floats(0, 0)))
    _saves_faithfully(data)
    doc = read_bytes(data)  # the check above made the NaNs plain to compare the text save
    assert write_bytes(doc, "binary") == data
    _, findings = encode(doc, "text")
    assert any("NaN payload" in f.message for f in findings)
    _, plain = encode(read_bytes(binfile(obj("kdif", struct.pack(">I", 0x7FC00000) + floats(0, 0)))), "text")
    assert not plain, "a plain nan is no limit"


def test_an_open_group_that_is_a_containers_root_keeps_its_container():
    """Class "group structure changes": the container's end is what ends the open group."""
    inner = obj("bgng", obj("dspg")) + KDIF  # group never closed inside its container
    doc = _saves_faithfully(binfile(obj("bgng", obj("dspg")), obj("cntr", inner), KDIF, obj("endg")))
    assert doc.roots[0].members[0].closed is False and len(doc.roots[0].members) == 2


def test_a_stray_end_group_inside_a_container_inside_a_group():
    doc = _saves_faithfully(binfile(obj("bgng", obj("dspg")), obj("cntr", obj("endg") + KDIF), KDIF, obj("endg")))
    stray = doc.roots[0].members[0]
    assert isinstance(stray, UnknownNode) and stray.code == _fourcc("endg")
    _saves_faithfully(txt("BeginGroup ( DisplayGroup ( ) )\nEndGroup ( )\nEndGroup ( )\nDiffuseColor ( 1 0 0 )\n"))


def test_a_table_of_contents_outside_the_chain_is_kept_verbatim():
    toc = obj("toc ", struct.pack(">QIiIII", 0, 1, -1, 0, 12, 0))
    doc = _saves_faithfully(binfile(obj("cntr", KDIF + toc)))
    assert isinstance(doc.roots[0].children[0], UnknownNode)


def test_a_trimesh_index_wider_than_its_binary_field_is_kept_verbatim_in_text():
    """Class "an out-of-range index silently clamped": not decoded, so not cut on save."""
    mesh = "TriMesh ( 1 0 0 0 3 0  0 1 300  0 0 0 1 0 0 0 1 0  0 0 0 1 1 0 False )\n"
    doc = _saves_faithfully(txt(mesh))
    assert isinstance(doc.roots[0], UnknownNode) and doc.findings


@pytest.mark.parametrize("header", ["3DMetafile ( 65536 6 Normal toc> )", "3DMetafile ( 1 -1 Normal toc> )",
                                    "3DMetafile ( 1 6 4294967296 toc> )"])
def test_a_text_header_number_the_binary_header_cannot_hold_is_refused(header):
    with pytest.raises(ThreeDMFError, match="header"):
        read_bytes((header + "\nDiffuseColor ( 1 0 0 )\n").encode())


def test_an_unknown_text_object_left_open_at_the_end_of_the_file_is_refused():
    with pytest.raises(ThreeDMFError, match="missing"):
        read_bytes(txt('Foo ( 1 2 ( 3 )'))


# ---------------------------------------------------------------------------------------------
# measurement run: python -m tests.io.test_save_fidelity [count] [first seed]

def classify(failure: str) -> str:
    """A coarse class name for a failure message (numbers and paths dropped)."""
    return re.sub(r"\d+", "N", re.sub(r"\(.*", "", failure))[:90]


def measure(count: int, start: int = 0, limit: int = SEED_LIMIT, save: bool = True) -> None:
    seeds = seed_files(limit)
    read_ok = bad = 0
    classes: Counter = Counter()
    examples: dict = {}
    slow = []
    for i in range(start, start + count):
        rng = random.Random(i)
        name, seed = seeds[rng.randrange(len(seeds))]
        mutated, ops = mutate(seed, rng.randrange, 1 + rng.randrange(4))
        result, elapsed, peak = bounded_read(mutated)
        if elapsed > TIME_LIMIT_S or peak > memory_limit(mutated):
            slow.append((i, name, round(elapsed, 2), peak))
        if isinstance(result, ThreeDMFError):
            continue
        read_ok += 1
        failures = save_failures(result) if save else []
        if failures:
            bad += 1
            for where, msg in failures:
                key = (where, classify(msg))
                classes[key] += 1
                examples.setdefault(key, (i, name, ops, msg[:200]))
    print(f"{count} inputs, {read_ok} read, {bad} fail to save faithfully; {len(slow)} unbounded reads {slow[:10]}")
    for key, n in classes.most_common():
        print(f"{n:6d}  {key[0]:14s} {key[1]}\n        e.g. {examples[key]}")


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:]]
    measure(*(args or [500]))

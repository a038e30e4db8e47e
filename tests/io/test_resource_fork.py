"""Resource forks and their containers: synthetic forks in every wrapper, the real skeleton files, fuzzed input."""
from __future__ import annotations

import os
import struct
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from threedmf.io.resource_fork import ResourceForkError, locate_fork, parse_fork, read_resources, unwrap

FUZZ = int(os.environ.get("THREEDMF_FUZZ_SCALE", "1"))


def build_fork(resources: dict[str, dict[int, tuple[str | None, bytes]]]) -> bytes:
    """A resource fork as the Resource Manager lays it out (header, data, map with type list, refs, names)."""
    data = b""
    names = b""
    types = list(resources.items())
    type_list = struct.pack(">H", (len(types) - 1) & 0xFFFF)
    refs = b""
    ref_base = 2 + 8 * len(types)
    for code, table in types:
        type_list += code.encode("mac_roman") + struct.pack(">HH", len(table) - 1, ref_base + len(refs))
        for rid, (name, blob) in table.items():
            name_off = 0xFFFF
            if name is not None:
                name_off = len(names)
                names += bytes([len(name)]) + name.encode("mac_roman")
            refs += struct.pack(">hHII", rid, name_off, len(data) & 0xFFFFFF, 0)
            data += struct.pack(">I", len(blob)) + blob
    map_body = type_list + refs
    map_len = 28 + len(map_body) + len(names)
    data_off = 256
    map_off = data_off + len(data)
    header = struct.pack(">IIII", data_off, map_off, len(data), map_len)
    map_ = header + struct.pack(">IHH", 0, 0, 0) + struct.pack(">HH", 28, 28 + len(map_body)) + map_body + names
    return header + bytes(data_off - 16) + data + map_


SAMPLE = {"Hedr": {1000: ("Header", b"\x01\x10\x00\x01")}, "Bone": {1000: (None, b"abc"), 1001: ("Two", b"")},
          "KeyF": {-5: ("neg", b"\xff" * 7)}}


def apple(fork: bytes, magic: int) -> bytes:
    finder = bytes(32)
    head = struct.pack(">II", magic, 0x00020000) + bytes(16) + struct.pack(">H", 2)
    first = len(head) + 24
    entries = struct.pack(">III", 9, first, len(finder)) + struct.pack(">III", 2, first + len(finder), len(fork))
    return head + entries + finder + fork


def macbinary(fork: bytes, data: bytes = b"hello") -> bytes:
    h = bytearray(128)
    name = b"NAME.skeleton"
    h[1] = len(name)
    h[2:2 + len(name)] = name
    h[65:73] = b"rsrcRSED"
    struct.pack_into(">II", h, 83, len(data), len(fork))
    h[122] = 129  # MacBinary II
    pad = lambda b: b + bytes(-len(b) % 128)  # noqa: E731
    return bytes(h) + pad(data) + pad(fork)


def test_bare_fork_round_trip() -> None:
    assert parse_fork(build_fork(SAMPLE)) == SAMPLE


@pytest.mark.parametrize("wrap,kind", [(lambda f: apple(f, 0x00051607), "appledouble"),
                                       (lambda f: apple(f, 0x00051600), "applesingle"),
                                       (macbinary, "macbinary"), (lambda f: f, "raw")])
def test_containers(wrap, kind) -> None:
    fork = build_fork(SAMPLE)
    wrapped = wrap(fork)
    got_kind, got = unwrap(wrapped)
    assert (got_kind, got) == (kind, fork)
    assert read_resources(wrapped) == SAMPLE


def test_appledouble_without_resource_fork() -> None:
    buf = apple(b"", 0x00051607)
    buf = buf[:38] + struct.pack(">III", 1, 0, 0) + buf[50:]  # the fork entry (id 2) becomes a data fork (id 1)
    with pytest.raises(ResourceForkError, match="no resource-fork entry"):
        unwrap(buf)


def test_errors_carry_offsets_into_the_container() -> None:
    fork = bytearray(build_fork(SAMPLE))
    struct.pack_into(">I", fork, 4, 10 ** 6)  # map offset past the end
    wrapped = apple(bytes(fork), 0x00051607)
    start = locate_fork(wrapped)[1]
    with pytest.raises(ResourceForkError) as info:
        read_resources(wrapped)
    assert info.value.offset == start + 4
    assert str(info.value).startswith(f"@{start + 4}: ")


@pytest.mark.corpus
def test_real_skeleton_files(corpus_dir: Path) -> None:
    files = sorted((corpus_dir / "skeletons").glob("*.skeleton.rsrc"))
    assert len(files) == 8
    for f in files:
        buf = f.read_bytes()
        assert unwrap(buf)[0] == "appledouble"
        res = read_resources(buf)
        assert {"Hedr", "Bone", "BonP", "BonN", "RelP", "AnHd", "Evnt", "NumK", "KeyF"} <= set(res)
        assert res["Hedr"][1000][1][:2] == b"\x01\x10"  # SKELETON_FILE_VERS_NUM 0x0110


@settings(max_examples=150 * FUZZ, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_fuzz_never_crashes(data) -> None:
    """Truncated or overwritten containers raise ResourceForkError (with an offset) or parse; nothing else."""
    base = bytearray(data.draw(st.sampled_from([apple(build_fork(SAMPLE), 0x00051607), macbinary(build_fork(SAMPLE)),
                                                build_fork(SAMPLE)])))
    for _ in range(data.draw(st.integers(0, 6))):
        at = data.draw(st.integers(0, len(base) - 1))
        base[at] = data.draw(st.integers(0, 255))
    cut = data.draw(st.integers(0, len(base)))
    buf = bytes(base[:cut])
    try:
        res = read_resources(buf)
    except ResourceForkError as exc:
        assert exc.offset >= 0 and str(exc).startswith("@")
    else:
        assert all(isinstance(k, str) and len(k) == 4 for k in res)


@settings(max_examples=100 * FUZZ, deadline=None)
@given(st.binary(max_size=300))
def test_fuzz_random_bytes(buf: bytes) -> None:
    try:
        read_resources(buf)
    except ResourceForkError:
        pass

"""Saving never truncates or corrupts the user's file; reading never changes it."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from tests.conftest import REPO_ROOT
from threedmf import io as tio
from threedmf.io import files
from threedmf.model import ThreeDMFError, first_difference

SAMPLE = REPO_ROOT / "editor" / "samples" / "sample.3dmf"


def test_write_then_read_both_encodings(tmp_path: Path):
    doc = tio.read(SAMPLE)
    for encoding, order in (("text", "big"), ("binary", "big"), ("binary", "little")):
        target = tmp_path / f"out-{encoding}-{order}.3dmf"
        tio.write(doc, target, encoding=encoding, byteorder=order)
        again = tio.read(target)
        assert again.encoding == encoding and (encoding == "text" or again.byteorder == order)
        assert first_difference(doc, again) is None


def test_failure_during_rename_leaves_the_original_and_no_temp_file(tmp_path: Path, monkeypatch):
    target = tmp_path / "scene.3dmf"
    target.write_bytes(b"original bytes")
    doc = tio.read(SAMPLE)

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "replace", broken_replace)
    with pytest.raises(OSError):
        tio.write(doc, target)
    assert target.read_bytes() == b"original bytes"
    assert [p.name for p in tmp_path.iterdir()] == ["scene.3dmf"]


def test_failure_while_encoding_writes_nothing(tmp_path: Path):
    target = tmp_path / "scene.3dmf"
    target.write_bytes(b"original bytes")
    doc = tio.read(SAMPLE)
    tri = next(n for n in doc.nodes() if n.type_name == "TriMesh")
    tri["points"] = tri["points"][:2]  # now the triangles index missing points and numPoints disagrees with bbox use
    tri.children[0]["values"] = tri.children[0]["values"][:1]
    with pytest.raises(ValueError):
        tio.write(doc, target)
    assert target.read_bytes() == b"original bytes"
    assert [p.name for p in tmp_path.iterdir()] == ["scene.3dmf"]


def test_existing_file_mode_is_kept(tmp_path: Path):
    target = tmp_path / "scene.3dmf"
    target.write_bytes(b"x")
    os.chmod(target, 0o640)
    tio.write(tio.read(SAMPLE), target)
    assert (target.stat().st_mode & 0o777) == 0o640


def test_reading_does_not_modify_the_file(tmp_path: Path):
    copy = tmp_path / "s.3dmf"
    copy.write_bytes(SAMPLE.read_bytes())
    stat = copy.stat()
    doc = tio.read(copy)
    tio.write_bytes(doc, "binary")
    assert copy.read_bytes() == SAMPLE.read_bytes() and copy.stat().st_mtime_ns == stat.st_mtime_ns


@pytest.mark.parametrize("make", ["missing", "folder"])
def test_unreadable_paths_raise_the_one_exception(tmp_path: Path, make: str):
    path = tmp_path / "x.3dmf"
    if make == "folder":
        path.mkdir()
    with pytest.raises(ThreeDMFError):
        tio.read(path)


@pytest.mark.parametrize("encoding", ["binary", "text"])
def test_progress_is_reported_while_reading_and_can_stop_it(encoding):
    from threedmf.io import ReadCancelled, read_bytes, write_bytes
    from threedmf.model import Document, new

    kinds = ("Box", "Cone")  # alternating, so no run of equal objects is decoded in one pass
    data = write_bytes(Document(roots=[new(kinds[i % 2], origin=(float(i), 0.0, 0.0)) for i in range(8000)]), encoding)
    seen = []
    doc = read_bytes(data, progress=lambda done, total: seen.append((done, total)))
    assert len(doc.roots) == 8000
    assert len(seen) >= 3 and all(t == len(data) for _, t in seen), "total is the file's size"
    assert [d for d, _ in seen] == sorted(d for d, _ in seen) and seen[-1][0] < len(data)

    def stop(done, total):
        raise ReadCancelled()

    with pytest.raises(ReadCancelled):
        read_bytes(data, progress=stop)


def test_read_leaves_the_garbage_collector_alone(tmp_path: Path):
    """A library read neither freezes objects nor leaves the collector switched off (only the editor may freeze)."""
    import gc

    frozen = gc.get_freeze_count()
    for enabled in (True, False):
        (gc.enable if enabled else gc.disable)()
        try:
            tio.read(SAMPLE)
            tio.read_bytes(SAMPLE.read_bytes())
            assert gc.isenabled() is enabled
            assert gc.get_freeze_count() == frozen
        finally:
            gc.enable()
    gc.disable()
    try:
        tio.read_bytes(SAMPLE.read_bytes(), freeze_gc=True)
        assert gc.get_freeze_count() > frozen, "freeze_gc=True (the editor's loader) freezes the new tree"
        assert not gc.isenabled()
    finally:
        gc.unfreeze()
        gc.enable()


@pytest.mark.parametrize("encoding,order", [("text", "big"), ("binary", "big"), ("binary", "little")])
def test_write_defaults_to_the_documents_own_encoding_and_byte_order(tmp_path: Path, encoding: str, order: str):
    first = tmp_path / "first.3dmf"
    tio.write(tio.read(SAMPLE), first, encoding=encoding, byteorder=order)
    doc = tio.read(first)
    again = tmp_path / "again.3dmf"
    tio.write(doc, again)
    assert again.read_bytes() == first.read_bytes()
    tio.write(doc, again, encoding="binary")  # an explicit encoding keeps the document's byte order
    assert tio.read(again).byteorder == (order if encoding == "binary" else "big")


def test_write_error_is_exported_from_io():
    from threedmf.io import WriteError
    from threedmf.io import binary_writer, errors

    assert WriteError is errors.WriteError is binary_writer.WriteError
    assert issubclass(WriteError, ValueError)
    doc = tio.read(SAMPLE)
    mesh = next(n for n in doc.nodes() if n.type_name == "TriMesh")
    mesh.fields["triangles"] = mesh.fields["triangles"].astype("u4") + 100_000  # indices wider than the binary field
    with pytest.raises(WriteError, match="TriMesh"):
        tio.write_bytes(doc, "binary")


@pytest.mark.parametrize("encoding", ["text", "binary"])
def test_values_a_field_cannot_hold_are_refused_not_wrapped(encoding: str):
    """An edit that puts 300 into a byte-wide index (or -1 into an Uns32 array) is a WriteError naming the object."""
    from threedmf.io import WriteError

    doc = tio.read(SAMPLE)
    path, mesh = next((p, n) for p, n in doc.walk() if n.type_name == "TriMesh")
    mesh.fields["triangles"] = mesh.fields["triangles"].astype("i8")
    mesh.fields["triangles"][0, 0] = 300 if mesh.fields["numPoints"] <= 0xFF else 70_000
    with pytest.raises(WriteError, match="TriMesh"):
        tio.write_bytes(doc, encoding)


# -- inputs are checked before they are read -------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["fifo", "device", "socket", "folder"])
def test_non_regular_inputs_are_refused_at_once(tmp_path: Path, kind: str):
    import socket
    import time

    path = {"device": Path("/dev/zero"), "folder": tmp_path}.get(kind, tmp_path / kind)
    sock = None
    if kind == "fifo":
        os.mkfifo(path)  # no writer: opening it for reading the ordinary way would block forever
    elif kind == "socket":
        sock = socket.socket(socket.AF_UNIX)
        sock.bind(str(path))
    started = time.monotonic()
    try:
        with pytest.raises(ThreeDMFError, match={"fifo": "FIFO", "device": "device", "socket": "socket", "folder": "folder"}[kind]):
            tio.read(path)
    finally:
        if sock is not None:
            sock.close()
    assert time.monotonic() - started < 2


def test_a_file_that_does_not_start_as_3dmf_is_refused_from_its_first_bytes(tmp_path: Path, monkeypatch):
    path = tmp_path / "junk.3dmf"
    path.write_bytes(b"PK\x03\x04" + b"\0" * 100_000)
    read_sizes = []
    real_pread = os.pread
    monkeypatch.setattr(files.os, "pread", lambda fd, n, off: read_sizes.append(n) or real_pread(fd, n, off))
    with pytest.raises(ThreeDMFError, match="not a 3DMF file"):
        tio.read(path)
    assert read_sizes == [files.HEAD_SIZE], "only the head was read"


def test_a_symlink_to_a_regular_file_reads(tmp_path: Path):
    link = tmp_path / "link.3dmf"
    link.symlink_to(SAMPLE)
    assert first_difference(tio.read(link), tio.read(SAMPLE)) is None


def _binary_boxes(n: int, trailing: int) -> bytes:
    import struct

    box = struct.pack(">II", int.from_bytes(b"box ", "big"), 48) + struct.pack(">12f", 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1)
    return b"3DMF" + struct.pack(">IHHIQ", 16, 1, 6, 0, 0) + box * n + b"\0" * trailing


@pytest.mark.parametrize("boxes, trailing, refused", [(40, 10_000, True), (40, 100, False), (400, 10_000, False)])
def test_a_big_binary_file_must_be_mostly_objects(tmp_path: Path, monkeypatch, boxes: int, trailing: int, refused: bool):
    """Past LARGE_FILE (lowered here) more trailing bytes than object bytes is refused before the file is read."""
    monkeypatch.setattr(files, "LARGE_FILE", 1000)
    path = tmp_path / "big.3dmf"
    path.write_bytes(_binary_boxes(boxes, trailing))
    if refused:
        with pytest.raises(ThreeDMFError, match="follow the last object"):
            tio.read(path)
    else:
        doc = tio.read(path)
        assert len(doc.roots) == boxes and len(doc.trailing) == trailing


@pytest.mark.parametrize("text, refused", [(b"Box ( )\n" * 40 + b"\0" * 1000, True), (b"Box ( )\n" * 200 + b"\0" * 40, False)])
def test_a_big_text_file_turning_into_nul_bytes_early_is_refused(tmp_path: Path, monkeypatch, text: bytes, refused: bool):
    monkeypatch.setattr(files, "LARGE_FILE", 100)
    path = tmp_path / "big.3dmf"
    path.write_bytes(b"3DMetafile ( 1 6 Normal toc> )\n" + text)
    if refused:
        with pytest.raises(ThreeDMFError, match="NUL bytes"):
            tio.read(path)
    else:
        assert sum(1 for n in tio.read(path).roots if n.type_name == "Box") == 200


@pytest.mark.parametrize("header", ["binary", "text"])
def test_a_sparse_2_gb_file_after_a_valid_header_is_refused_without_memory(tmp_path: Path, header: str):
    import subprocess
    import sys

    path = tmp_path / "zeros.3dmf"
    with open(path, "wb") as fh:
        fh.write(_binary_boxes(1, 0) if header == "binary" else b"3DMetafile ( 1 6 Normal toc> )\nBox ( )\n")
        fh.truncate(2 << 30)  # sparse: no disk used
    # VmHWM (this process's peak RSS; ru_maxrss would also count the forked pytest process before the exec)
    code = ("import sys\nfrom threedmf import io\n"
            "def peak():\n    for line in open('/proc/self/status'):\n        if line.startswith('VmHWM:'):\n"
            "            return int(line.split()[1])\n    return 0\n"
            "try:\n    io.read(sys.argv[1])\nexcept io.ThreeDMFError as e:\n"
            "    print(e)\nprint(peak())\n")
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=60)
    message, peak_kib = out.stdout.strip().splitlines()
    assert ("follow the last object" if header == "binary" else "NUL bytes from offset 39") in message, message
    assert int(peak_kib) < 300_000, f"peak {peak_kib} KiB: the file was read into memory"


# -- the writers never emit what the readers refuse ------------------------------------------------------------

def _nested(levels: int):
    from threedmf.model import Document, new

    inner = new("Box")
    for _ in range(levels):
        inner = new("DisplayGroup", members=[inner])
    return Document(roots=[inner])


@pytest.mark.parametrize("encoding", ["binary", "text"])
def test_writer_and_reader_nesting_limits_agree(tmp_path: Path, encoding: str):
    from threedmf.io import WriteError

    deepest = _nested(files.MAX_NESTING)
    path = tmp_path / "deep.3dmf"
    tio.write(deepest, path, encoding=encoding)
    assert first_difference(deepest, tio.read(path)) is None
    for levels in (files.MAX_NESTING + 1, 5000):
        with pytest.raises(WriteError, match=f"nested {files.MAX_NESTING + 1} levels deep"):
            tio.write_bytes(_nested(levels), encoding)


def test_a_refused_output_costs_no_encoding(tmp_path: Path, monkeypatch):
    from threedmf.io import OutputRefused

    monkeypatch.setattr(files, "encode", lambda *a, **k: pytest.fail("encoded although the output is refused"))
    with pytest.raises(OutputRefused, match="folder"):
        tio.write(tio.read(SAMPLE), tmp_path)


def test_a_damaged_document_is_read_back_before_the_rename(tmp_path: Path, monkeypatch):
    """When the document holds damage the temp file is re-read and compared; a save that would read back
    differently is refused and the old file kept.  An undamaged document is not re-read."""
    from threedmf.io import WriteError

    damaged = tmp_path / "m.3dmf"
    damaged.write_bytes(b"3DMetafile ( 1 6 Normal toc> )\nReference ( abc )\nBox ( )\n")
    doc = tio.read(damaged)
    assert files.holds_damage(doc) and not files.holds_damage(tio.read(SAMPLE))
    target = tmp_path / "out.3dmf"
    target.write_bytes(b"original bytes")
    tio.write(doc, target, encoding="text")  # faithful: passes its own check
    assert first_difference(doc, tio.read(target)) is None
    real_encode = files.encode

    def lossy(d, encoding="binary", byteorder="big"):
        chunks, notes = real_encode(d, encoding, byteorder)
        return [b"".join(chunks).replace(b"Box ( )", b"")], notes  # an encoder defect that drops an object

    monkeypatch.setattr(files, "encode", lossy)
    target.write_bytes(b"original bytes")
    with pytest.raises(WriteError, match="read back differently"):
        tio.write(doc, target, encoding="text")
    assert target.read_bytes() == b"original bytes"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.3dmf", "out.3dmf"]
    monkeypatch.undo()
    clean = tio.read(SAMPLE)
    reads = []
    monkeypatch.setattr(files, "read_file_bytes", lambda p: reads.append(p))
    tio.write(clean, target, encoding="text")
    assert reads == [], "an undamaged document is not re-read"

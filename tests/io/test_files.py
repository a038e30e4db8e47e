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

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

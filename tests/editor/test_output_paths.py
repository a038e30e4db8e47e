"""Every output path of the ``3dmf`` command and the editor, under faults, plus the repro files of issue 13.

Most checks call ``cli.main`` in-process (fast); the ones about blocking, memory, tracebacks and kill -9 run the
command as a user does, in a subprocess.  Real full and read-only file systems are small tmpfs mounts, used
only where the tests may mount (root, mounting permitted); elsewhere the same fault is injected.
"""
from __future__ import annotations

import errno
import os
import random
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO_ROOT
from threedmf import io as tio
from threedmf.editor import cli
from threedmf.io import safe_write as sw
from threedmf.model import Document, first_difference, new

SAMPLE = REPO_ROOT / "editor" / "samples" / "sample.3dmf"
OLD = b"the old output, which must survive"


def run(*args, cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "threedmf.editor.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


def main(capsys, *args) -> tuple[int, str]:
    """``3dmf ARGS`` in this process: (exit code, stderr)."""
    code = cli.main([str(a) for a in args])
    return code, capsys.readouterr().err


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def temps(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if sw.TEMP_MARK in p.name)


def _mount(*args: str) -> bool:
    return os.geteuid() == 0 and subprocess.run(["mount", *args], capture_output=True).returncode == 0


@pytest.fixture
def tmpfs(tmp_path: Path):
    """A 256 KiB tmpfs, or a skip where mounting is not allowed."""
    where = tmp_path / "fs"
    where.mkdir()
    if not _mount("-t", "tmpfs", "-o", "size=256k", "none", str(where)):
        pytest.skip("cannot mount a tmpfs here (not root, or mounting is not permitted)")
    yield where
    subprocess.run(["umount", "-l", str(where)], capture_output=True)


def fill(folder: Path) -> None:
    """Use up every free byte of the file system holding ``folder``."""
    fd = os.open(folder / "filler", os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        while os.write(fd, b"\0" * 4096):
            pass
    except OSError as exc:
        assert exc.errno == errno.ENOSPC
    finally:
        os.close(fd)


# -- the input is never the output -----------------------------------------------------------------------------

@pytest.mark.parametrize("command", ["convert", "render"])
def test_the_input_spelled_any_way_is_refused_as_output(capsys, tmp_path: Path, monkeypatch, command: str):
    src = tmp_path / "in.3dmf"
    src.write_bytes(SAMPLE.read_bytes())
    (tmp_path / "link.3dmf").symlink_to(src)
    os.link(src, tmp_path / "hard.3dmf")
    (tmp_path / "sub").mkdir()
    monkeypatch.chdir(tmp_path)
    for out in ("in.3dmf", "./in.3dmf", str(src), "sub/../in.3dmf", "link.3dmf", "hard.3dmf"):
        for given in ("in.3dmf", str(tmp_path / "link.3dmf")):
            args = ("convert", given, out, "--binary") if command == "convert" else ("render", given, "-o", out)
            code, err = main(capsys, *args)
            assert code == 2 and "is the input file" in one_line(err), (out, given, err)
    assert src.read_bytes() == SAMPLE.read_bytes() and temps(tmp_path) == []


def test_render_onto_its_input_is_refused_as_a_user_runs_it(tmp_path: Path):
    src = tmp_path / "F.3dmf"
    src.write_bytes(SAMPLE.read_bytes())
    result = run("render", src, "-o", src)
    assert result.returncode == 2 and "is the input file" in one_line(result.stderr)
    assert src.read_bytes() == SAMPLE.read_bytes()


# -- devices, FIFOs, folders, links as outputs ------------------------------------------------------------------

@pytest.mark.parametrize("command", ["convert", "render"])
def test_devices_fifos_and_folders_are_refused_as_outputs(capsys, tmp_path: Path, command: str):
    fifo = tmp_path / "out.fifo"
    os.mkfifo(fifo)
    for out, words in ((Path("/dev/null"), "device"), (Path("/dev/zero"), "device"), (fifo, "FIFO"), (tmp_path, "folder")):
        args = ("convert", SAMPLE, out, "--text") if command == "convert" else ("render", SAMPLE, "-o", out)
        code, err = main(capsys, *args)
        assert code == 2 and words in one_line(err)
    assert fifo.is_fifo() and Path("/dev/null").is_char_device()


def test_convert_through_a_symlink_replaces_its_target_and_keeps_the_link(capsys, tmp_path: Path):
    real = tmp_path / "real" / "model.3dmf"
    real.parent.mkdir()
    real.write_bytes(OLD)
    link = tmp_path / "model.3dmf"
    link.symlink_to(real)
    code, err = main(capsys, "convert", SAMPLE, link, "--binary")
    assert code == 0, err
    assert link.is_symlink() and first_difference(tio.read(real), tio.read(SAMPLE)) is None
    assert temps(real.parent) == [] and temps(tmp_path) == []


def test_a_hard_linked_output_needs_force(capsys, tmp_path: Path):
    out = tmp_path / "out.3dmf"
    out.write_bytes(OLD)
    twin = tmp_path / "twin.3dmf"
    os.link(out, twin)
    code, err = main(capsys, "convert", SAMPLE, out, "--text")
    assert code == 2 and "hard link" in one_line(err) and "--force" in err
    assert out.read_bytes() == OLD
    code, err = main(capsys, "convert", SAMPLE, out, "--text", "--force")
    assert code == 0, err
    assert out.read_bytes().startswith(b"3DMetafile") and twin.read_bytes() == OLD


# -- full and read-only file systems ---------------------------------------------------------------------------

def test_convert_on_a_full_disk_fails_and_keeps_the_old_file(tmpfs: Path):
    out = tmpfs / "out.3dmf"
    out.write_bytes(OLD)
    fill(tmpfs)
    result = run("convert", SAMPLE, out, "--text")
    assert result.returncode == 1 and "No space left" in one_line(result.stderr)
    assert out.read_bytes() == OLD and temps(tmpfs) == []


def test_render_on_a_full_disk_fails_and_keeps_the_old_png(tmpfs: Path):
    png = tmpfs / "view.png"
    png.write_bytes(OLD)
    fill(tmpfs)
    result = run("render", SAMPLE, "-o", png, "--size", "64x48")
    assert result.returncode == 1 and "No space left" in one_line(result.stderr)
    assert png.read_bytes() == OLD and temps(tmpfs) == []


def test_render_with_an_injected_write_error_keeps_the_old_png(capsys, tmp_path: Path, monkeypatch):
    """The same fault without a mount: the PNG's bytes meet a full disk at their first write."""
    pytest.importorskip("vtk")
    png = tmp_path / "view.png"
    png.write_bytes(OLD)

    def full(fd, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(sw.os, "write", full)
    code, err = main(capsys, "render", SAMPLE, "-o", png, "--size", "64x48")
    monkeypatch.undo()
    assert code == 1 and "No space left" in one_line(err.splitlines()[-1]) and "unchanged" in err
    assert png.read_bytes() == OLD and temps(tmp_path) == []


@pytest.mark.parametrize("command", ["convert", "render"])
def test_a_read_only_file_system_is_one_line(tmpfs: Path, command: str):
    (tmpfs / "out").write_bytes(OLD)
    if not _mount("-o", "remount,ro", str(tmpfs)):
        pytest.skip("cannot remount the tmpfs read-only")
    args = ("convert", SAMPLE, tmpfs / "out", "--binary") if command == "convert" else \
        ("render", SAMPLE, "-o", tmpfs / "out", "--size", "32x24")
    result = run(*args)
    assert result.returncode == 1 and "Read-only file system" in one_line(result.stderr)
    assert (tmpfs / "out").read_bytes() == OLD


# -- inputs that are not regular files, or not 3DMF -------------------------------------------------------------

def test_dev_zero_is_refused_at_once(capsys):
    started = time.monotonic()
    code, err = main(capsys, "info", "/dev/zero")
    assert code == 1 and "device" in one_line(err) and time.monotonic() - started < 2


def test_a_fifo_with_no_writer_is_refused_without_blocking(tmp_path: Path):
    fifo = tmp_path / "in.fifo"
    os.mkfifo(fifo)
    for args in (("info", fifo), ("convert", fifo, tmp_path / "o.3dmf", "--text"), ("tree", fifo)):
        result = run(*args, timeout=30)
        assert result.returncode == 1 and "FIFO" in one_line(result.stderr)


@pytest.mark.parametrize("header", [b"", b"3DMF" + struct.pack(">IHHIQ", 16, 1, 6, 0, 0)], ids=["zeros", "header+zeros"])
def test_a_2_gb_file_of_zeros_is_refused_quickly_without_reading_it(tmp_path: Path, header: bytes):
    """A sparse file (no disk used).  Zeros: the magic fails at once.  A valid header and then 2 GB of zeros: the
    objects end at byte 24, so the file is refused before it is read (it used to take 2.1 GB of RAM)."""
    big = tmp_path / "zeros.3dmf"
    with open(big, "wb") as fh:
        fh.write(header)
        fh.truncate(2 << 30)
    started = time.monotonic()
    result = run("info", big)
    elapsed = time.monotonic() - started
    line = one_line(result.stderr)
    assert result.returncode == 1 and ("not a 3DMF file" in line if not header else "follow the last object" in line)
    assert elapsed < 20  # a whole read of 2 GB took far longer (and 2.1 GB of memory; see tests/io/test_files.py)


def test_folders_and_sockets_are_refused_as_inputs(capsys, tmp_path: Path):
    import socket

    sock_path = tmp_path / "s"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    try:
        for path, words in ((tmp_path, "folder"), (sock_path, "socket")):
            code, err = main(capsys, "info", path)
            assert code == 1 and words in one_line(err)
    finally:
        sock.close()


def test_a_symlink_to_a_regular_file_still_reads(capsys, tmp_path: Path):
    link = tmp_path / "link.3dmf"
    link.symlink_to(SAMPLE)
    code, err = main(capsys, "info", link)
    assert code == 0, err


# -- the repro files of issue 13 -------------------------------------------------------------------------------

def test_repro_malformed_reference_converts_and_reads_back(capsys, tmp_path: Path):
    src = tmp_path / "m.3dmf"
    src.write_bytes(b"3DMetafile ( 1 6 Normal toc> )\nReference ( abc )\n")
    for flag in ("--text", "--binary"):
        out = tmp_path / f"o{flag}.3dmf"
        code, err = main(capsys, "convert", src, out, flag)
        assert code == 0, err
        code, err = main(capsys, "info", out)
        assert code == 0, err
        again = tio.read(out)
        assert first_difference(tio.read(src), again) is None
    assert b"Reference ( abc )" in (tmp_path / "o--text.3dmf").read_bytes()
    assert b"Reference (Reference" not in (tmp_path / "o--text.3dmf").read_bytes()


def test_repro_reference_id_0xffffffff_converts_to_binary(capsys, tmp_path: Path):
    src = tmp_path / "r.3dmf"
    src.write_bytes(b"3DMetafile ( 1 6 Normal toc> )\nBox ( )\nReference ( 4294967295 )\n")
    out = tmp_path / "r.bin"
    code, err = main(capsys, "convert", src, out, "--binary")
    assert code == 0 and "Traceback" not in err and "struct" not in err
    assert tio.read(out).roots[1].ref_id == 0xFFFFFFFF
    shared = new("Box")
    shared.ref_id = 0xFFFFFFFF  # an edited ID the TOC cannot list with others: a fresh one is given
    from threedmf.model.node import Ref

    doc = Document(roots=[shared, Ref(shared, 0xFFFFFFFF)])
    tio.write(doc, out, encoding="binary")
    again = tio.read(out)
    assert again.roots[1].target is again.roots[0]


@pytest.mark.parametrize("encoding", ["binary", "text"])
def test_repro_an_index_past_the_points_is_refused_and_nothing_is_truncated(tmp_path: Path, encoding: str):
    out = tmp_path / "out.3dmf"
    out.write_bytes(OLD)
    mesh = new("TriMesh", numTriangles=1, numTriangleAttributeTypes=0, numEdges=0, numEdgeAttributeTypes=0, numPoints=3,
               numVertexAttributeTypes=0, triangles=np.array([[0, 1, 0xFFFFFFFF]], np.uint32),
               edges=np.zeros((0, 4), np.uint32), points=np.eye(3, dtype=np.float32),
               bBoxMin=(0.0, 0.0, 0.0), bBoxMax=(1.0, 1.0, 1.0), bBoxEmpty=0)
    with pytest.raises(tio.WriteError, match="TriMesh"):
        tio.write(Document(roots=[mesh]), out, encoding=encoding)
    assert out.read_bytes() == OLD and temps(tmp_path) == []


def test_repro_5000_levels_of_nesting(capsys, tmp_path: Path):
    inner = new("Box")
    for _ in range(5000):
        inner = new("DisplayGroup", members=[inner])
    out = tmp_path / "deep.3dmf"
    out.write_bytes(OLD)
    for encoding in ("binary", "text"):
        with pytest.raises(tio.WriteError, match="nested 257 levels deep"):
            tio.write(Document(roots=[inner]), out, encoding=encoding)
    assert out.read_bytes() == OLD
    deep = tmp_path / "deep-in.3dmf"
    deep.write_bytes(b"3DMetafile ( 1 6 Normal toc> )\n" + b"BeginGroup ( DisplayGroup ( ) )\n" * 5000 + b"Box ( )\n"
                     + b"EndGroup ( )\n" * 5000)
    code, err = main(capsys, "convert", deep, out, "--binary")
    assert code == 1 and "nested too deeply" in one_line(err) and out.read_bytes() == OLD


# -- kill -9 during a large convert ----------------------------------------------------------------------------

def _big_document(path: Path) -> None:
    """About 40 MB of binary 3DMF: four TriMeshes of 420,000 points and triangles (built with numpy, quickly)."""
    rng = np.random.default_rng(13)
    n = 420_000
    roots = [new("TriMesh", numTriangles=n, numTriangleAttributeTypes=0, numEdges=0, numEdgeAttributeTypes=0, numPoints=n,
                 numVertexAttributeTypes=0, triangles=rng.integers(0, n, (n, 3)).astype(np.uint32),
                 edges=np.zeros((0, 4), np.uint32), points=rng.random((n, 3), dtype=np.float32),
                 bBoxMin=(0.0, 0.0, 0.0), bBoxMax=(1.0, 1.0, 1.0), bBoxEmpty=0) for _ in range(4)]
    tio.write(Document(roots=roots), path, encoding="binary")


def test_kill_9_during_a_large_convert_leaves_the_old_or_the_new_file(tmp_path: Path):
    src = tmp_path / "big.3dmf"
    _big_document(src)
    assert src.stat().st_size > 35_000_000
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    out = out_dir / "big-le.3dmf"
    command = [sys.executable, "-m", "threedmf.editor.cli", "convert", str(src), str(out), "--binary", "--little-endian"]
    started = time.monotonic()
    subprocess.run(command, check=True, capture_output=True, timeout=120)
    full_run = time.monotonic() - started
    new_bytes = out.read_bytes()
    out.write_bytes(OLD)
    rng = random.Random(1313)
    seen_temp = 0
    for _ in range(4):
        proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.35, 0.95) * full_run)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        data = out.read_bytes()
        assert data == OLD or data == new_bytes, "the target is always the old or the complete new file"
        seen_temp += len(temps(out_dir))
        if data == new_bytes:
            out.write_bytes(OLD)
    # a kill before the rename leaves a temp file; the next run into the folder removes it
    subprocess.run(command, check=True, capture_output=True, timeout=120)
    assert out.read_bytes() == new_bytes
    assert temps(out_dir) == [], "stale temporary files are removed by the next write"
    print(f"full run {full_run:.2f}s, temp files left by kills: {seen_temp}")


def test_a_stale_temp_file_of_a_killed_convert_is_removed_by_the_next_one(capsys, tmp_path: Path):
    """The deterministic half of the kill test: a temp file whose writer is gone (pid and start time) is cleaned."""
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    start = sw._start_time(child.pid)
    child.kill()
    child.wait()
    stale = tmp_path / f".out.3dmf{sw.TEMP_MARK}{child.pid}.{start if start is not None else 'x'}.00c0ffee"
    stale.write_bytes(b"x" * 1000)
    code, err = main(capsys, "convert", SAMPLE, tmp_path / "out.3dmf", "--text")
    assert code == 0, err
    assert not stale.exists()


# -- the editor: Save, Save As and autosave go through the safe writer -----------------------------------------

@pytest.fixture
def window(request, tmp_path):
    pytest.importorskip("PySide6.QtWidgets")
    pytest.importorskip("pytestqt")
    pytest.importorskip("pyvistaqt")
    from tests.conftest import main_window

    request.getfixturevalue("qtbot")
    win = main_window(tmp_path)
    win.errors = []
    win.file_ops.show_error = lambda title, text: win.errors.append((title, text))
    win.file_ops.ask_save = lambda name: "discard"
    yield win
    win.close()
    win.deleteLater()


def _edit(window) -> None:
    from threedmf.model.commands import Insert

    window.session.push(Insert((), "roots", len(window.session.doc.roots), new("Torus")))


@pytest.mark.gui
def test_editor_save_through_a_symlink_keeps_the_link(qtbot, window, tmp_path: Path):
    from tests.conftest import open_and_wait

    real = tmp_path / "real" / "scene.3dmf"
    real.parent.mkdir()
    real.write_bytes(SAMPLE.read_bytes())
    link = tmp_path / "scene.3dmf"
    link.symlink_to(real)
    open_and_wait(qtbot, window, link)
    _edit(window)
    assert window.file_ops.save(), window.errors
    assert link.is_symlink() and tio.read(real).roots[-1].type_name == "Torus"
    assert temps(real.parent) == [] and temps(tmp_path) == []


@pytest.mark.gui
def test_editor_asks_before_saving_over_a_hard_linked_file(qtbot, window, tmp_path: Path):
    from tests.conftest import open_and_wait

    target = tmp_path / "scene.3dmf"
    target.write_bytes(SAMPLE.read_bytes())
    twin = tmp_path / "twin.3dmf"
    os.link(target, twin)
    open_and_wait(qtbot, window, target)
    _edit(window)
    asked = []
    window.file_ops.ask_split_links = lambda name, links: asked.append((name, links)) or False
    assert not window.file_ops.save()
    assert asked == [("scene.3dmf", 1)] and target.read_bytes() == SAMPLE.read_bytes() and window.isWindowModified()
    window.file_ops.ask_split_links = lambda name, links: True
    assert window.file_ops.save(), window.errors
    assert tio.read(target).roots[-1].type_name == "Torus" and twin.read_bytes() == SAMPLE.read_bytes()


@pytest.mark.gui
def test_editor_save_on_a_full_disk_keeps_the_file_and_says_why(qtbot, window, tmp_path: Path, monkeypatch):
    from tests.conftest import open_and_wait

    target = tmp_path / "scene.3dmf"
    target.write_bytes(SAMPLE.read_bytes())
    open_and_wait(qtbot, window, target)
    _edit(window)
    monkeypatch.setattr(sw.os, "write", lambda fd, data: (_ for _ in ()).throw(OSError(errno.ENOSPC, "No space left on device")))
    assert not window.file_ops.save()
    monkeypatch.undo()
    assert target.read_bytes() == SAMPLE.read_bytes() and temps(tmp_path) == []
    [(title, text)] = window.errors
    assert "No space left" in text and "not changed" in text


@pytest.mark.gui
def test_autosave_writes_the_copy_and_its_sidecar_through_the_safe_writer(qtbot, window, tmp_path: Path, monkeypatch):
    from tests.conftest import open_and_wait

    open_and_wait(qtbot, window, SAMPLE)
    _edit(window)
    autosave = window.file_ops.autosave
    written: list[str] = []
    real = sw.safe_write
    monkeypatch.setattr(sw, "safe_write", lambda path, data, **kw: written.append(Path(path).suffix) or real(path, data, **kw))
    import threedmf.editor.autosave as autosave_module

    monkeypatch.setattr(autosave_module, "safe_write", sw.safe_write)
    assert autosave.write_now()
    assert written == [".3dmf", ".json"]
    assert tio.read(autosave.data_path).roots[-1].type_name == "Torus"
    assert [p.name for p in autosave.folder.iterdir() if p.name.endswith(".tmp") or sw.TEMP_MARK in p.name] == []

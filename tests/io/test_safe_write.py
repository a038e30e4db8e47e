"""The one safe writer: refused outputs, symlinks and hard links kept honest, faults that leave the old file whole.

Fault injection uses the real thing where the tests may (a 64 KiB tmpfs for a full disk, a read-only tmpfs,
both only as root and only where mounting is allowed) and an injected ``os.write`` / ``os.open`` error
otherwise, so every path runs on every machine.
"""
from __future__ import annotations

import errno
import os
import socket
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from threedmf.io import safe_write as sw
from threedmf.io.safe_write import HardLinked, OutputRefused, check_output, other_links, remove_stale_temps, safe_write

OLD = b"old contents that must survive"


def temps(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if sw.TEMP_MARK in p.name)


@pytest.fixture
def target(tmp_path: Path) -> Path:
    path = tmp_path / "scene.3dmf"
    path.write_bytes(OLD)
    return path


# -- what is written -------------------------------------------------------------------------------------------

@pytest.mark.parametrize("form", ["bytes", "chunks", "callback", "memoryview"])
def test_every_form_of_data_is_written_whole(tmp_path: Path, form: str):
    parts = [b"a" * 1000, b"", b"b" * 70_000, bytearray(b"c" * 3)]
    whole = b"".join(parts)
    data = {"bytes": whole, "chunks": iter(parts), "memoryview": memoryview(whole),
            "callback": lambda write: [write(p) for p in parts]}[form]
    out = tmp_path / "out.bin"
    assert safe_write(out, data) == out.resolve()
    assert out.read_bytes() == whole
    assert temps(tmp_path) == []


def test_permission_bits_are_kept_and_new_files_follow_the_umask(tmp_path: Path, target: Path):
    os.chmod(target, 0o640)
    safe_write(target, b"new")
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    old = os.umask(0o027)
    try:
        fresh = tmp_path / "fresh.3dmf"
        safe_write(fresh, b"x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(fresh.stat().st_mode) == 0o640


def test_the_old_file_is_replaced_not_rewritten_in_place(target: Path):
    """A reader holding the old file keeps the old bytes: the new file is a new inode renamed over it."""
    with open(target, "rb") as held:
        before = os.fstat(held.fileno()).st_ino
        safe_write(target, b"new")
        assert held.read() == OLD
    assert target.read_bytes() == b"new" and target.stat().st_ino != before


# -- symlinks and hard links -----------------------------------------------------------------------------------

def test_a_symlink_stays_a_symlink_and_its_target_is_replaced(tmp_path: Path, target: Path):
    elsewhere = tmp_path / "sub"
    elsewhere.mkdir()
    link = elsewhere / "link.3dmf"
    link.symlink_to(target)
    chain = tmp_path / "chain.3dmf"
    chain.symlink_to(link)
    safe_write(chain, b"via a chain")
    assert chain.is_symlink() and link.is_symlink()
    assert target.read_bytes() == b"via a chain"
    assert temps(tmp_path) == [] and temps(elsewhere) == []


def test_a_dangling_symlink_creates_its_target(tmp_path: Path):
    link = tmp_path / "link.3dmf"
    link.symlink_to(tmp_path / "later.3dmf")
    safe_write(link, b"made")
    assert link.is_symlink() and (tmp_path / "later.3dmf").read_bytes() == b"made"


def test_a_hard_linked_target_is_refused_unless_forced(tmp_path: Path, target: Path):
    other = tmp_path / "other-name.3dmf"
    os.link(target, other)
    assert other_links(target) == 1 and other_links(tmp_path / "missing") == 0
    with pytest.raises(HardLinked) as info:
        safe_write(target, b"new")
    assert info.value.links == 2 and "hard link" in str(info.value)
    assert target.read_bytes() == OLD == other.read_bytes()
    safe_write(target, b"new", force=True)  # replaces this name; the other keeps the old contents
    assert target.read_bytes() == b"new" and other.read_bytes() == OLD


# -- refused outputs -------------------------------------------------------------------------------------------

def test_folders_devices_fifos_sockets_and_loops_are_refused(tmp_path: Path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    sock_path = tmp_path / "sock"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    loop = tmp_path / "loop"
    loop.symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(loop)
    blocker = tmp_path / "file"
    blocker.write_bytes(b"x")
    try:
        cases = {tmp_path: "folder", Path("/dev/null"): "device", fifo: "FIFO", sock_path: "socket", loop: "loop",
                 tmp_path / "no" / "x.3dmf": "does not exist", blocker / "x.3dmf": "not a folder", "": "no output"}
        for path, words in cases.items():
            with pytest.raises(OutputRefused, match=words) as info:
                safe_write(path, b"data")
            assert "\n" not in str(info.value)
    finally:
        sock.close()
    assert stat.S_ISFIFO(fifo.stat().st_mode) and Path("/dev/null").is_char_device()
    assert temps(tmp_path) == []


def test_the_input_is_refused_under_every_spelling(tmp_path: Path, target: Path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    link = tmp_path / "link.3dmf"
    link.symlink_to(target)
    hard = tmp_path / "hard.3dmf"
    os.link(target, hard)
    (tmp_path / "d").mkdir()
    for spelling in ("scene.3dmf", "./scene.3dmf", str(target), "d/../scene.3dmf", "link.3dmf", "hard.3dmf"):
        for given in ("scene.3dmf", str(link)):
            with pytest.raises(OutputRefused, match="input") as info:
                check_output(spelling, inputs=[given], force=True)
            assert info.value.usage
    assert target.read_bytes() == OLD
    check_output(tmp_path / "other.3dmf", inputs=[target])  # another name is fine


# -- faults ----------------------------------------------------------------------------------------------------

def _failing_write(after: int, error: int = errno.ENOSPC):
    """An os.write that writes ``after`` bytes in all, then fails as a full disk does."""
    real = os.write
    left = [after]

    def write(fd, data):
        if left[0] <= 0:
            raise OSError(error, os.strerror(error))
        n = real(fd, bytes(memoryview(data)[:left[0]]))
        left[0] -= n
        return n

    return write


@pytest.mark.parametrize("after", [0, 10, 5000])
def test_a_write_error_leaves_the_old_file_and_no_temp_file(target: Path, monkeypatch, after: int):
    monkeypatch.setattr(sw.os, "write", _failing_write(after))
    with pytest.raises(OSError) as info:
        safe_write(target, [b"x" * 4000, b"y" * 4000])
    assert info.value.errno == errno.ENOSPC
    assert target.read_bytes() == OLD and temps(target.parent) == []


def test_a_write_that_makes_no_progress_is_an_error(target: Path, monkeypatch):
    monkeypatch.setattr(sw.os, "write", lambda fd, data: 0)
    with pytest.raises(OSError, match="short write"):
        safe_write(target, b"new bytes")
    assert target.read_bytes() == OLD and temps(target.parent) == []


def test_a_partial_write_is_continued(target: Path, monkeypatch):
    real = os.write
    monkeypatch.setattr(sw.os, "write", lambda fd, data: real(fd, bytes(memoryview(data)[:3])))
    safe_write(target, b"0123456789")
    assert target.read_bytes() == b"0123456789"


@pytest.mark.parametrize("where", ["source", "fsync", "verify", "rename", "interrupt"])
def test_a_failure_at_any_step_leaves_the_old_file_and_no_temp_file(target: Path, monkeypatch, where: str):
    class Boom(Exception):
        pass

    def source(write):
        write(b"half of it")
        if where in ("source", "interrupt"):
            raise (KeyboardInterrupt if where == "interrupt" else Boom)()
        write(b" and the rest")

    def verify(tmp: Path):
        assert tmp.read_bytes() == b"half of it and the rest" and tmp.parent == target.parent
        if where == "verify":
            raise Boom()

    def fail(*args):
        raise OSError(errno.EIO, "Input/output error")

    if where in ("fsync", "rename"):
        monkeypatch.setattr(sw.os, {"fsync": "fsync", "rename": "replace"}[where], fail)
    with pytest.raises((Boom, KeyboardInterrupt, OSError)):
        safe_write(target, source, verify=verify)
    assert target.read_bytes() == OLD and temps(target.parent) == []


def _mount(args: list[str]) -> bool:
    if os.geteuid() != 0:
        return False
    return subprocess.run(["mount", *args], capture_output=True).returncode == 0


@pytest.fixture
def small_fs(tmp_path: Path):
    """A 64 KiB tmpfs (root only, where mounting is allowed): a really full disk."""
    where = tmp_path / "small"
    where.mkdir()
    if not _mount(["-t", "tmpfs", "-o", "size=64k", "none", str(where)]):
        pytest.skip("cannot mount a small tmpfs here (not root, or mounting is not permitted)")
    yield where
    subprocess.run(["umount", "-l", str(where)], capture_output=True)


def test_a_full_file_system_fails_cleanly(small_fs: Path):
    target = small_fs / "scene.3dmf"
    target.write_bytes(OLD)
    with pytest.raises(OSError) as info:
        safe_write(target, [b"z" * 16384] * 16)  # 256 KiB into 64 KiB
    assert info.value.errno == errno.ENOSPC
    assert target.read_bytes() == OLD and temps(small_fs) == []
    safe_write(target, b"fits")  # the space the failed write took is free again
    assert target.read_bytes() == b"fits"


def test_a_read_only_folder_fails_cleanly(tmp_path: Path, monkeypatch):
    """Root ignores permission bits, so: a read-only tmpfs where mounting is allowed, else an injected EROFS."""
    where = tmp_path / "ro"
    where.mkdir()
    mounted = _mount(["-t", "tmpfs", "-o", "size=64k", "none", str(where)])
    try:
        (where / "scene.3dmf").write_bytes(OLD)
        if mounted and _mount(["-o", "remount,ro", str(where)]):
            pass
        else:
            real_open = os.open

            def read_only_open(path, flags, mode=0o777, **kw):
                if flags & os.O_CREAT:
                    raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))
                return real_open(path, flags, mode, **kw)

            monkeypatch.setattr(sw.os, "open", read_only_open)
        with pytest.raises(OSError) as info:
            safe_write(where / "scene.3dmf", b"new")
        assert info.value.errno in (errno.EROFS, errno.EACCES)
        assert (where / "scene.3dmf").read_bytes() == OLD and temps(where) == []
    finally:
        if mounted:
            subprocess.run(["umount", "-l", str(where)], capture_output=True)


# -- stale temporary files -------------------------------------------------------------------------------------

def _dead_process() -> tuple[int, int]:
    """The pid and start time of a process that has ended."""
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        start = sw._start_time(child.pid)
    finally:
        child.kill()
        child.wait()
    return child.pid, start if start is not None else 1


def test_a_stale_temp_file_is_removed_by_the_next_write_and_a_live_one_is_kept(tmp_path: Path):
    pid, start = _dead_process()
    stale = tmp_path / f".scene.3dmf{sw.TEMP_MARK}{pid}.{start}.0123abcd"
    stale.write_bytes(b"left by a kill -9")
    mine = tmp_path / sw.temp_name("other.3dmf")  # this process: alive
    mine.write_bytes(b"being written")
    me = os.getpid()
    my_start = sw._start_time(me)
    reused = tmp_path / f".x.3dmf{sw.TEMP_MARK}{me}.{(my_start or 0) + 12345}.deadbeef"  # our pid, another start
    reused.write_bytes(b"an earlier process with our pid")
    unrelated = tmp_path / ".scene.3dmf.tmp"
    unrelated.write_bytes(b"not ours")
    safe_write(tmp_path / "scene.3dmf", b"new")
    assert not stale.exists() and mine.exists() and unrelated.exists()
    assert reused.exists() is (my_start is None)  # without /proc a pid is all that can be checked
    assert remove_stale_temps(tmp_path / "missing") == []


def test_temp_names_are_recognisable_and_short_enough(tmp_path: Path):
    name = sw.temp_name("n" * 250 + ".3dmf")
    assert name.startswith(".") and sw.TEMP_MARK in name and len(name.encode()) < 255
    assert sw._TEMP_RE.match(name)
    safe_write(tmp_path / ("n" * 250), b"long names work")

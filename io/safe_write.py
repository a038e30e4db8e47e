"""The one safe writer: every file the project writes goes through :func:`safe_write`.

A fault run found the output side unsafe: a full disk left 0-byte PNGs behind
with exit 0, saving through a symlink replaced the link and left the real file
unchanged, hard links were split, a device node given as output became a
regular file, ``render F.3dmf -o F.3dmf`` replaced the input, and a killed
``convert`` left 38-74 MB temporary files that nothing removed.  The contract
this module keeps, for Save, Save As, autosave, recovery, ``convert``,
``render`` and every future export:

* The output is checked before any work (:func:`check_output`): a folder, a
  device, a FIFO, a socket, a symlink loop, a missing folder or one of the
  inputs (compared by file identity, ``st_dev`` + ``st_ino``, so any spelling,
  symlink or hard link of the input is caught) is refused with
  :class:`OutputRefused`, one line.  A target with other hard links is refused
  with :class:`HardLinked` unless ``force=True`` (the CLI's ``--force``; the
  editor asks first, see :func:`other_links`).
* A symlink stays a symlink: its final target is replaced.
* The bytes go to a temporary file in the final target's folder, named
  ``.NAME.3dmf-tmp.PID.START.RANDOM`` (:data:`TEMP_MARK`).  Every write is
  checked (a write that makes no progress, or an error a caller's chunk
  source raises, fails the whole write), then the file is flushed, fsync'ed,
  given the old file's permission bits (and owner, where allowed), optionally
  verified, renamed over the target, and the folder is fsync'ed.
* On any failure (including KeyboardInterrupt) the temporary file is removed
  and the old file is untouched.  After a kill -9 the temporary file stays;
  the next write into that folder removes it, once its writer (pid and start
  time from ``/proc/PID/stat``, so a reused pid does not keep it alive) is gone.

Pure Python, no Qt/VTK: the CLI, the editor and the widgets all call it.
"""
from __future__ import annotations

import errno
import os
import re
import secrets
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Union

#: What every temporary file name holds; :func:`remove_stale_temps` looks for it.
TEMP_MARK = ".3dmf-tmp."
_TEMP_RE = re.compile(r"^\..*\.3dmf-tmp\.(\d+)\.(\d+|x)\.[0-9a-f]{8}$", re.S)
_NAME_KEEP = 120  # characters of the target's name kept in the temp name (a name limit is 255 bytes)
_CHUNK = 1 << 24  # at most 16 MiB per os.write (a single write over 2 GiB is short on Linux anyway)

Writer = Callable[[Union[bytes, bytearray, memoryview]], None]
Source = Union[bytes, bytearray, memoryview, Iterable[Union[bytes, bytearray, memoryview]], Callable[[Writer], None]]


class OutputRefused(OSError):
    """The output path is not a file this writer will replace (a folder, device, FIFO, the input...).

    The message is one line naming the path and the reason; nothing was written.  ``usage`` is True when the
    path itself is the wrong choice (a folder, device, FIFO, socket, the input, a hard-linked file: a command
    line exits 2), False when its surroundings are (a missing folder, a symlink loop: exit 1)."""

    def __init__(self, message: str, usage: bool = False):
        super().__init__(message)
        self.message = message
        self.usage = usage

    def __str__(self) -> str:
        return self.message


class HardLinked(OutputRefused):
    """The target has other hard links: replacing it would split them (the other names keep the old bytes).

    Raised unless ``force=True``; ``links`` is the target's link count."""

    def __init__(self, message: str, links: int):
        super().__init__(message, usage=True)
        self.links = links


@dataclass(frozen=True)
class Target:
    """Where the bytes go: ``final`` is ``path`` with symlinks resolved; ``existing`` its stat, or None."""

    path: Path
    final: Path
    existing: os.stat_result | None


# -- process identity (a stale temp file's writer is gone) -------------------------------------------------


def _start_time(pid: int) -> int | None:
    """Start time of ``pid`` in clock ticks since boot (field 22 of /proc/PID/stat), or None.

    The command name (field 2) may hold spaces and ')': fields are counted from the last ')'."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            text = fh.read()
    except OSError:
        return None
    try:
        return int(text[text.rfind(b")") + 1:].split()[19])
    except (IndexError, ValueError):
        return None


def _pid_exists(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return False
    return True


def writer_alive(pid: int, start: int | None) -> bool:
    """Whether the process that named a temp file is still running (same pid *and* same start time)."""
    if not _pid_exists(pid):
        return False
    if start is None:
        return True  # no /proc when it was written: the pid is all there is
    now = _start_time(pid)
    return now is None or now == start


def temp_name(target_name: str) -> str:
    """A temporary file name for ``target_name``: hidden, recognisable, naming this process and its start time."""
    pid = os.getpid()
    start = _start_time(pid)
    return f".{target_name[:_NAME_KEEP]}{TEMP_MARK}{pid}.{'x' if start is None else start}.{secrets.token_hex(4)}"


def remove_stale_temps(folder: str | os.PathLike) -> list[Path]:
    """Remove temp files of this writer in ``folder`` whose writer process is gone; return what was removed.

    Best effort: a folder that cannot be listed, or a file that cannot be removed, is skipped."""
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        m = _TEMP_RE.match(entry.name)
        if m is None:
            continue
        pid, start = int(m.group(1)), None if m.group(2) == "x" else int(m.group(2))
        if writer_alive(pid, start):
            continue
        try:
            if entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:
            pass
    return removed


# -- checking the output -------------------------------------------------------------------------------


def _kind(mode: int) -> str | None:
    """What a non-regular file is, in words; None for a regular file."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _identity(path: str | os.PathLike) -> tuple[int, int] | None:
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return st.st_dev, st.st_ino


def check_output(path: str | os.PathLike, inputs: Iterable[str | os.PathLike] = (), force: bool = False) -> Target:
    """Check that ``path`` may be replaced; return where the bytes go.  Raises :class:`OutputRefused` (one line).

    ``inputs``: files the output must not be (compared by identity, so ``./in``, an absolute path, a symlink
    or a hard link of an input are all caught).  ``force`` allows a target with other hard links."""
    p = Path(path)
    if not str(path):
        raise OutputRefused("no output file name given")
    try:
        final = Path(os.path.realpath(p))  # a symlink's final target (it need not exist yet)
    except (OSError, ValueError) as exc:
        raise OutputRefused(f"cannot write {p}: {exc}") from None
    try:
        st: os.stat_result | None = os.lstat(final)
    except FileNotFoundError:
        st = None
    except NotADirectoryError:
        raise OutputRefused(f"cannot write {p}: a part of its folder is not a folder") from None
    except OSError as exc:
        raise OutputRefused(f"cannot write {p}: {exc.strerror or exc}") from None
    if st is not None and stat.S_ISLNK(st.st_mode):
        raise OutputRefused(f"cannot write {p}: its symlinks loop")
    if st is not None:
        kind = _kind(st.st_mode)
        if kind is not None:
            raise OutputRefused(f"cannot write {p}: it is {kind}, not a regular file", usage=True)
        me = (st.st_dev, st.st_ino)
        for source in inputs:
            if _identity(source) == me:
                raise OutputRefused(f"cannot write {p}: it is the input file {source}; the input is never overwritten",
                                    usage=True)
        if st.st_nlink > 1 and not force:
            raise HardLinked(f"cannot write {p}: it has {st.st_nlink - 1} other hard link(s), which would keep the old "
                             "contents (--force replaces this name only)", st.st_nlink)
    folder = final.parent
    try:
        fst = os.stat(folder)
    except FileNotFoundError:
        raise OutputRefused(f"cannot write {p}: folder {folder} does not exist") from None
    except OSError as exc:
        raise OutputRefused(f"cannot write {p}: folder {folder}: {exc.strerror or exc}") from None
    if not stat.S_ISDIR(fst.st_mode):
        raise OutputRefused(f"cannot write {p}: {folder} is not a folder")
    return Target(p, final, st)


def other_links(path: str | os.PathLike) -> int:
    """How many other hard links the file ``path`` (through symlinks) has: 0 for none or no file.

    The editor asks before a Save when this is not 0, then saves with ``force=True``."""
    try:
        return max(os.stat(path).st_nlink - 1, 0)
    except OSError:
        return 0


# -- writing ---------------------------------------------------------------------------------------------


def _write_all(fd: int, chunk) -> int:
    """Write one chunk fully; a write that makes no progress is an error (a full disk, a broken device)."""
    view = memoryview(chunk).cast("B")
    total = len(view)
    while view:
        n = os.write(fd, view[:_CHUNK])
        if n <= 0:
            raise OSError(errno.ENOSPC, "short write (no space left on device?)")
        view = view[n:]
    return total


def _feed(fd: int, data: Source) -> int:
    if isinstance(data, (bytes, bytearray, memoryview)):
        return _write_all(fd, data)
    written = 0
    if callable(data):
        def write(chunk) -> None:
            nonlocal written
            written += _write_all(fd, chunk)

        data(write)
        return written
    for chunk in data:
        written += _write_all(fd, chunk)
    return written


def _new_mode(existing: os.stat_result | None) -> int:
    if existing is not None:
        return stat.S_IMODE(existing.st_mode)
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _sync_folder(folder: Path) -> None:
    """Make the rename durable; file systems that cannot sync a folder are left as they are."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def safe_write(path: str | os.PathLike, data: Source, *, inputs: Iterable[str | os.PathLike] = (), force: bool = False,
               verify: Callable[[Path], None] | None = None) -> Path:
    """Replace the file ``path`` with ``data`` safely (see the module docstring); return the file written.

    ``data``: bytes, an iterable of byte chunks, or a callable ``data(write)`` that calls ``write(chunk)``
    as it produces the file (big outputs need no single giant bytes object).  ``verify(tmp_path)`` runs on
    the complete temporary file before the rename; raising from it aborts the write (old file untouched).
    Raises :class:`OutputRefused` before any work, or the ``OSError`` / exception that stopped the write.
    """
    inputs = tuple(inputs)
    target = check_output(path, inputs, force)
    folder = target.final.parent
    remove_stale_temps(folder)
    tmp = folder / temp_name(target.final.name)
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o600)
    try:
        try:
            _feed(fd, data)
            os.fsync(fd)
        finally:
            os.close(fd)
        os.chmod(tmp, _new_mode(target.existing))
        if target.existing is not None and (target.existing.st_uid, target.existing.st_gid) != (os.getuid(), os.getgid()):
            try:
                os.chown(tmp, target.existing.st_uid, target.existing.st_gid)
            except OSError:
                pass  # not allowed: the file becomes ours (as any editor's save would make it)
        if verify is not None:
            verify(tmp)
        again = check_output(path, inputs, force)  # the target may have changed while we wrote
        if again.final != target.final:
            raise OutputRefused(f"cannot write {target.path}: it was moved or relinked while being written")
        os.replace(tmp, target.final)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    _sync_folder(folder)
    return target.final

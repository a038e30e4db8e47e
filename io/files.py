"""File-level entry points: detect the encoding, read (inputs checked first), and write (through the safe writer)."""
from __future__ import annotations

import gc
import mmap
import os
import stat
import struct
from contextlib import contextmanager
from io import FileIO
from pathlib import Path
from typing import Iterable

from threedmf.model.document import Document
from threedmf.model.findings import Finding, Location, ThreeDMFError

TEXT_MAGIC = b"3DMetafile"


def detect_encoding(data: bytes) -> str | None:
    """'binary', 'text' or None.  Text may start with whitespace or a comment (more tolerant than Quesa)."""
    if data[:4] in (b"3DMF", b"FMD3"):
        return "binary"
    head = data[:4096].lstrip(b" \t\r\n\f\v\xef\xbb\xbf")
    while head.startswith(b"#"):
        nl = min((i for i in (head.find(b"\n"), head.find(b"\r")) if i >= 0), default=-1)
        if nl < 0:
            return None
        head = head[nl:].lstrip(b" \t\r\n\f\v")
    if head[:10].lower() == TEXT_MAGIC.lower():
        return "text"
    return None


class ReadCancelled(Exception):
    """Raised through a read by a ``progress`` callback that wants it stopped (a cancelled load)."""


def read_bytes(data: bytes, name: str = "", progress=None, *, freeze_gc: bool = False) -> Document:
    """Parse a whole file held in memory. Raises only :class:`ThreeDMFError`.

    The cyclic garbage collector is paused while the tree is built and left as it was found.
    ``freeze_gc=True`` (the editor's loader) also moves the new objects out of its reach
    (``gc.freeze``), which only an application that owns the interpreter should ask for.
    """
    kind = detect_encoding(data)
    if kind is None:
        raise ThreeDMFError("not a 3DMF file (it starts with neither '3DMF' nor '3DMetafile')", Location(offset=0, line=1, column=1) if _looks_text(data) else Location(offset=0))
    with _no_gc(freeze=freeze_gc):
        return _read(kind, data, progress)


@contextmanager
def _no_gc(freeze: bool = False):
    """Pause the cyclic garbage collector while building a tree.

    A reader makes hundreds of thousands of nodes and no reference cycles;
    the collector would rescan them all at every generation threshold, which
    costs as much as the parsing itself.  With ``freeze`` the new objects are
    then moved out of the collector's reach (``gc.freeze``): otherwise its
    first pass after re-enabling scans them all at once, holding the GIL for
    over a second with 100k objects (the window of a background load stalls).
    They are still freed by reference counting when the document goes.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if freeze:
            gc.freeze()
        if was_enabled:
            gc.enable()


def _read(kind: str, data: bytes, progress=None) -> Document:
    try:
        if kind == "binary":
            from .binary_reader import read_binary

            return read_binary(data, progress)
        from .text_reader import read_text

        return read_text(data, progress)
    except (ThreeDMFError, ReadCancelled):
        raise
    except RecursionError:
        raise ThreeDMFError("objects nested too deeply to read") from None
    except MemoryError:
        raise ThreeDMFError("the file asks for more memory than is available (a size or count field is probably corrupt)") from None
    except Exception as exc:  # a reader defect must still surface as the one documented exception
        raise ThreeDMFError(f"internal reader error ({type(exc).__name__}: {exc}); please report this file") from exc


def _looks_text(data: bytes) -> bool:
    return bool(data) and all(b in b"\t\r\n" or 0x20 <= b < 0x7F for b in data[:64])


def read(path: str | os.PathLike, progress=None, *, freeze_gc: bool = False) -> Document:
    """Read a 3DMF file (text or binary, either byte order).  ``doc.findings`` lists what was noticed.

    ``progress(done, total)`` is called now and then while objects are read (bytes of a binary file,
    characters of a text one); raising :class:`ReadCancelled` from it stops the read.  The garbage
    collector is left as it was (see :func:`read_bytes` for ``freeze_gc``).

    The input is checked before it is read (:func:`read_file_bytes`): a folder, a device, a FIFO or a
    socket is refused at once, and so is a file whose first bytes are not a 3DMF header.
    """
    p = Path(path)
    data = read_file_bytes(p)
    doc = read_bytes(data, str(p), progress, freeze_gc=freeze_gc)
    doc.path = str(p)
    return doc


#: How much of a file is looked at before the rest is read: enough for the encoding (text may start with
#: whitespace and comments) and the binary header.
HEAD_SIZE = 4096
#: Binary files bigger than this are first walked object header by object header (through a memory map, so
#: nothing is committed) to see that their objects account for the file's size.
LARGE_FILE = 64 << 20


def read_file_bytes(path: str | os.PathLike) -> bytes:
    """The bytes of a 3DMF file, after the checks of :func:`open_input`.  Raises only :class:`ThreeDMFError`."""
    p = Path(path)
    with open_input(p) as fh:
        try:
            return fh.readall()
        except OSError as exc:
            raise ThreeDMFError(f"{p}: cannot read ({exc.strerror or exc})") from None


def open_input(path: str | os.PathLike) -> FileIO:
    """Open a 3DMF file for reading, after checks that need only ``os.stat`` and its first bytes.

    Why: ``info /dev/zero`` ran out of memory, a FIFO with no writer blocked forever, and a 2 GB file of
    zeros was read whole before its magic was looked at.  So: the path is stat'ed first (through symlinks)
    and anything but a regular file is refused; it is opened non-blocking (a FIFO swapped in after the
    stat cannot block) and the open file is checked to be a regular file; the first :data:`HEAD_SIZE`
    bytes must start a text or binary metafile; a binary file over :data:`LARGE_FILE` must be mostly
    objects (see :func:`_check_binary_extent`).  Returns the open file at offset 0 (the caller closes it,
    e.g. in a ``with``); raises only :class:`ThreeDMFError`, one line naming ``path``.
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except (FileNotFoundError, NotADirectoryError):
        raise ThreeDMFError(f"{p}: no such file") from None
    except PermissionError:
        raise ThreeDMFError(f"{p}: permission denied") from None
    except (OSError, ValueError) as exc:
        raise ThreeDMFError(f"{p}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    _refuse_special(p, st.st_mode)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except IsADirectoryError:
        raise ThreeDMFError(f"{p}: it is a folder, not a file") from None
    except FileNotFoundError:
        raise ThreeDMFError(f"{p}: no such file") from None
    except PermissionError:
        raise ThreeDMFError(f"{p}: permission denied") from None
    except OSError as exc:
        raise ThreeDMFError(f"{p}: cannot read ({exc.strerror or exc})") from None
    try:
        fst = os.fstat(fd)
        _refuse_special(p, fst.st_mode)
        head = os.pread(fd, HEAD_SIZE, 0)
        kind = detect_encoding(head)
        if kind is None:
            raise ThreeDMFError("not a 3DMF file (it starts with neither '3DMF' nor '3DMetafile')",
                                Location(offset=0, line=1, column=1) if _looks_text(head) else Location(offset=0))
        if kind == "binary" and fst.st_size > LARGE_FILE:
            _check_binary_extent(fd, fst.st_size, head)
        elif kind == "text" and fst.st_size > LARGE_FILE:
            _check_text_extent(fd, fst.st_size)
        return FileIO(fd, "rb", closefd=True)
    except BaseException as exc:
        os.close(fd)
        if isinstance(exc, OSError):
            raise ThreeDMFError(f"{p}: cannot read ({exc.strerror or exc})") from None
        raise


def _check_text_extent(fd: int, size: int) -> None:
    """Refuse a big text file that turns into NUL bytes before its middle (a text header, then gigabytes of zeros).

    A text metafile never holds a NUL byte (the writers put such strings in binary carriers), so past
    :data:`LARGE_FILE` a NUL in the first half means more damage than text.  The first half is read in
    16 MiB pieces with ``pread`` into memory that is dropped at once (no mapping, nothing kept)."""
    pos, half, step = 0, size // 2, 16 << 20
    while pos < half:
        piece = os.pread(fd, min(step, half - pos), pos)
        if not piece:
            return
        nul = piece.find(b"\0")
        if nul >= 0:
            raise ThreeDMFError(f"NUL bytes from offset {pos + nul:,} on, in a {size:,}-byte text file: more damage than "
                                "text; not read", Location(offset=pos + nul))
        pos += len(piece)


def _refuse_special(p: Path, mode: int) -> None:
    if stat.S_ISREG(mode):
        return
    if stat.S_ISDIR(mode):
        raise ThreeDMFError(f"{p}: it is a folder, not a file")
    what = ("a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a FIFO (named pipe)" if stat.S_ISFIFO(mode)
            else "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
    raise ThreeDMFError(f"{p}: it is {what}, not a regular file; only files are read")


def _check_binary_extent(fd: int, size: int, head: bytes) -> None:
    """Refuse a big binary file whose top-level objects end early and leave more trailing bytes than object bytes.

    The reader keeps bytes after the last object as trailing data (a copy); past :data:`LARGE_FILE` that copy
    would be a valid header followed by gigabytes of zeros or garbage, which no object justifies.  The walk
    looks at 8-byte object headers only, through a read-only memory map (pages are read, never committed),
    and stops as soon as the objects cover half the file.
    """
    if len(head) < 24:
        return  # the reader says what is wrong with the header
    hdr = struct.Struct((">" if head[:4] == b"3DMF" else "<") + "II")
    mm = mmap.mmap(fd, size, access=mmap.ACCESS_READ)
    try:
        pos, half = 24, size // 2
        unpack = hdr.unpack_from
        while pos < half and size - pos >= 8:
            code, length = unpack(mm, pos)
            if code == 0:
                break
            nxt = pos + 8 + length
            if nxt > size:
                break
            pos = nxt
    finally:
        mm.close()
    trailing = size - pos
    if trailing > max(LARGE_FILE, pos):
        raise ThreeDMFError(f"{trailing:,} bytes follow the last object at offset {pos:,}, more than all the objects "
                            "before them; not read (a damaged or padded file)", Location(offset=pos))


def encode(doc: Document, encoding: str = "binary", byteorder: str = "big") -> tuple[list[bytes], list[Finding]]:
    """The file's bytes as a list of chunks, plus findings about what could not be represented.

    Raises :class:`~threedmf.io.errors.WriteError` for a document nested deeper than the readers accept
    (:func:`check_nesting`), before any encoding."""
    if encoding not in ("binary", "text"):
        raise ValueError(f"encoding must be 'binary' or 'text', not {encoding!r}")
    check_nesting(doc)
    if encoding == "binary":
        from .binary_writer import encode_binary

        with _no_gc():
            return encode_binary(doc, byteorder)
    if encoding == "text":
        from .text_writer import encode_text

        with _no_gc():
            return encode_text(doc)


#: The deepest nesting both readers accept (their ``MAX_DEPTH``): a container or group may sit at most this
#: many levels below the top (a top-level container is level 0, so levels 0 .. MAX_NESTING - 1).
MAX_NESTING = 256


def check_nesting(doc: Document) -> None:
    """Refuse a document the readers would refuse for its nesting, naming the first too-deep object's path.

    Why: a model nested deeper than the readers' limit was written but could not be read back, and at
    5,000 levels the binary writer died of RecursionError.  The walk is iterative (any depth is fine) and
    visits containers and groups only; a Reference whose target lives outside the tree is counted where the
    writer puts the target, at the Reference."""
    from threedmf.model.node import Ref
    from threedmf.model.paths import CHILD_FMT, MEMBER_FMT, ROOT_FMT, format_path

    from .binary_reader import MAX_DEPTH as binary_limit
    from .errors import WriteError
    from .text_reader import MAX_DEPTH as text_limit

    limit = min(MAX_NESTING, binary_limit, text_limit)
    in_tree = {id(n) for n in doc.nodes() if not isinstance(n, Ref)} if not doc.is_stream else set()
    followed: set[int] = set()
    stack: list[tuple[object, int, tuple]] = [(n, 0, (ROOT_FMT % i,)) for i, n in enumerate(doc.roots)]
    while stack:
        node, level, where = stack.pop()
        if isinstance(node, Ref):
            target = node.target
            if target is None or id(target) in in_tree or id(target) in followed:
                continue
            followed.add(id(target))  # written in full at this Reference
            node = target
        if not node.children and node.members is None:
            continue
        if level >= limit:
            path = format_path(where) if len(where) <= 8 else f"{format_path(where[:3])}/.../{format_path(where[-2:])}"
            raise WriteError(f"{node.type_name} at {path} is nested {level + 1} levels deep; the readers accept at most "
                             f"{limit}, so the file could not be opened again (nothing was written)")
        steps = ([(c, CHILD_FMT % i) for i, c in enumerate(node.children)]
                 + [(m, MEMBER_FMT % i) for i, m in enumerate(node.members or ())])
        stack.extend((c, level + 1, where + (step,)) for c, step in steps if c.children or c.members is not None or isinstance(c, Ref))


def write_bytes(doc: Document, encoding: str = "binary", byteorder: str = "big") -> bytes:
    chunks, _ = encode(doc, encoding, byteorder)
    return b"".join(chunks)


def write(doc: Document, path: str | os.PathLike, encoding: str | None = None, byteorder: str | None = None, *,
          force: bool = False, inputs: Iterable[str | os.PathLike] = (), verify: bool | None = None) -> list[Finding]:
    """Write ``doc`` to ``path`` through the safe writer (:func:`threedmf.io.safe_write.safe_write`).

    ``encoding`` ("binary" or "text") and ``byteorder`` ("big" or "little", binary only) default to
    the document's own, the ones it was read in, so a read-and-write keeps the file's form.
    Returns findings about what the encoding could not represent (text: NaN payloads, trailing
    bytes); raises :class:`~threedmf.io.errors.WriteError` naming the object that cannot be
    written, or :class:`~threedmf.io.safe_write.OutputRefused` (an ``OSError``) when ``path`` is a
    folder, device, FIFO, one of ``inputs``, or has other hard links (unless ``force``), before any
    work.  A failure at any point leaves an existing file at ``path`` untouched.

    ``verify``: re-read the complete temporary file and compare it with ``doc`` before the rename; by
    default only when the document holds damage (:func:`holds_damage`), where a save is most likely to
    go wrong, so an ordinary save costs nothing extra.
    """
    from .safe_write import check_output, safe_write

    inputs = tuple(inputs)
    encoding = doc.encoding if encoding is None else encoding
    byteorder = (doc.byteorder or "big") if byteorder is None else byteorder
    check_output(path, inputs, force)  # refused outputs cost no encoding
    chunks, findings = encode(doc, encoding, byteorder)
    if verify is None:
        verify = holds_damage(doc)
    safe_write(path, chunks, inputs=inputs, force=force, verify=_reads_back_as(doc) if verify else None)
    return findings


def holds_damage(doc: Document) -> bool:
    """Whether ``doc`` was read with errors or warnings, or holds objects kept verbatim (unknown or damaged)."""
    from threedmf.model.findings import ERROR, WARNING
    from threedmf.model.node import UnknownNode

    if any(f.severity in (ERROR, WARNING) for f in doc.findings):
        return True
    return any(type(n) is UnknownNode for n in doc.nodes())


def _reads_back_as(doc: Document):
    """A ``verify`` check for the safe writer: the temporary file must read back as ``doc``'s structure."""
    from threedmf.model.compare import first_difference

    from .errors import WriteError

    def check(tmp: Path) -> None:
        try:
            again = read_bytes(read_file_bytes(tmp))
        except ThreeDMFError as exc:
            raise WriteError(f"the written file would not read back ({exc.message}); nothing was saved") from None
        diff = first_difference(doc, again)
        if diff is not None:
            raise WriteError(f"the written file would read back differently ({diff}); nothing was saved")

    return check


def atomic_write(path: str | os.PathLike, chunks: Iterable[bytes], *, force: bool = False) -> None:
    """Kept for callers of the earlier name: the safe writer, without input checks."""
    from .safe_write import safe_write

    safe_write(path, chunks, force=force)

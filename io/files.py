"""File-level entry points: detect the encoding, read, and write atomically."""
from __future__ import annotations

import gc
import os
import tempfile
from contextlib import contextmanager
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
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except IsADirectoryError:
        raise ThreeDMFError(f"{p} is a folder, not a file") from None
    except FileNotFoundError:
        raise ThreeDMFError(f"{p}: no such file") from None
    except PermissionError:
        raise ThreeDMFError(f"{p}: permission denied") from None
    except OSError as exc:
        raise ThreeDMFError(f"{p}: cannot read ({exc.strerror or exc})") from None
    doc = read_bytes(data, str(p), progress, freeze_gc=freeze_gc)
    doc.path = str(p)
    return doc


def encode(doc: Document, encoding: str = "binary", byteorder: str = "big") -> tuple[list[bytes], list[Finding]]:
    """The file's bytes as a list of chunks, plus findings about what could not be represented."""
    if encoding == "binary":
        from .binary_writer import encode_binary

        with _no_gc():
            return encode_binary(doc, byteorder)
    if encoding == "text":
        from .text_writer import encode_text

        with _no_gc():
            return encode_text(doc)
    raise ValueError(f"encoding must be 'binary' or 'text', not {encoding!r}")


def write_bytes(doc: Document, encoding: str = "binary", byteorder: str = "big") -> bytes:
    chunks, _ = encode(doc, encoding, byteorder)
    return b"".join(chunks)


def write(doc: Document, path: str | os.PathLike, encoding: str | None = None, byteorder: str | None = None) -> list[Finding]:
    """Write atomically: a temporary file in the same folder, flushed and synced, then renamed over ``path``.

    ``encoding`` ("binary" or "text") and ``byteorder`` ("big" or "little", binary only) default to
    the document's own, the ones it was read in, so a read-and-write keeps the file's form.
    Returns findings about what the encoding could not represent (text: NaN payloads, trailing
    bytes); raises :class:`~threedmf.io.errors.WriteError` naming the object that cannot be
    written.  A failure at any point leaves an existing file at ``path`` untouched.
    """
    encoding = doc.encoding if encoding is None else encoding
    byteorder = (doc.byteorder or "big") if byteorder is None else byteorder
    chunks, findings = encode(doc, encoding, byteorder)
    atomic_write(path, chunks)
    return findings


def atomic_write(path: str | os.PathLike, chunks: Iterable[bytes]) -> None:
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.writelines(chunks)
            fh.flush()
            os.fsync(fh.fileno())
        try:
            mode = target.stat().st_mode & 0o7777
        except FileNotFoundError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise

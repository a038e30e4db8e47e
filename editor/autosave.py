"""Crash recovery: a modified document is written to a recovery file every few minutes.

The recovery copy is binary 3DMF written atomically (temp file + rename, as
every save), beside a small JSON sidecar naming the original file and the
time.  A save, or closing without saving, removes both; files left behind
mean the editor did not end normally, and the next start offers to restore
them.

The sidecar names the writer (:mod:`.process_identity`: pid, process start
time, boot id, host) so a second editor running at the same time does not
mistake the first one's files for a crash, while a crashed editor's files are
still offered when its pid has since been given to another process (common
after a reboot).  A recovery file that cannot be read is offered once: the
attempt moves it (and its sidecar) into the ``broken/`` subfolder with a time
stamp in the name, and the message says where; it is not offered again.
"""
from __future__ import annotations

import json
import os
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from PySide6.QtCore import QObject, QStandardPaths, QTimer, Signal
from threedmf.io import read, write
from threedmf.io.safe_write import safe_write
from threedmf.model.document import Document

from . import process_identity
from .process_identity import Identity

BROKEN = "broken"  # subfolder for recovery files that could not be read (kept for inspection, never offered again)


def default_folder() -> Path:
    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation)
    return Path(base or Path.home() / ".3dmf-studio") / "recovery"


class RecoveryUnreadable(Exception):
    """A recovery file could not be read; it has been moved aside (the message says where)."""


@dataclass
class Recovery:
    """One recovery file left behind: the data file, its sidecar and what the sidecar says."""

    data: Path
    sidecar: Path
    original: str | None
    saved_at: float
    encoding: str = "binary"
    byteorder: str = "big"

    def load(self) -> Document:
        """The recovered document, remembering where it really belongs (so Save goes to the original).

        A file that cannot be read is moved aside first (see :meth:`set_aside`), so it is offered this once
        only; :class:`RecoveryUnreadable` then says why and where it went."""
        try:
            doc = read(self.data)
        except Exception as exc:  # ThreeDMFError, OSError, or a reader defect: all mean "cannot restore this"
            moved = self.set_aside()
            where = f"; it was moved to {moved}" if moved is not None else ""
            raise RecoveryUnreadable(f"the recovery file could not be read ({exc}){where}") from exc
        doc.path = self.original
        doc.encoding, doc.byteorder = self.encoding, self.byteorder
        return doc

    def discard(self) -> None:
        for p in (self.data, self.sidecar):
            try:
                p.unlink()
            except FileNotFoundError:
                pass

    def set_aside(self) -> Path | None:
        """Move the data file and its sidecar into ``broken/`` as NAME.unreadable-TIMESTAMP.EXT; the data file's new
        path (None when it could not be moved, then it is deleted so it is not offered at every start)."""
        broken = self.data.parent / BROKEN
        stamp = time.strftime("%Y%m%dT%H%M%S")
        moved = None
        for p in (self.data, self.sidecar):
            if not p.exists():
                continue
            target = broken / f"{p.stem}.unreadable-{stamp}{p.suffix}"
            try:
                broken.mkdir(parents=True, exist_ok=True)
                os.replace(p, target)
            except OSError:
                try:
                    p.unlink()
                except OSError:
                    pass
                continue
            if p == self.data:
                moved = target
        return moved


def owner(info: dict) -> Identity | None:
    """The editor a sidecar names (its ``pid``, ``start_time``, ``boot_id`` and ``host``; older sidecars: ``pid``)."""
    return Identity.from_json(info)


def _alive(info: dict) -> bool:
    return process_identity.is_running(owner(info))


def pending(folder: Path | None = None) -> list[Recovery]:
    """Recovery files from editors that are no longer running, newest first.

    A sidecar that cannot be parsed (sidecars are replaced atomically, so a running editor's is always whole)
    belongs to nobody: its data file is offered as an untitled document.  A sidecar whose data file is gone and
    whose editor has ended is removed."""
    folder = Path(folder) if folder is not None else default_folder()
    if not folder.is_dir():
        return []
    found = []
    for sidecar in folder.glob("*.json"):
        data = sidecar.with_suffix(".3dmf")
        try:
            info = json.loads(sidecar.read_text(encoding="utf-8"))
            if not isinstance(info, dict):
                raise ValueError("not a JSON object")
        except FileNotFoundError:
            continue  # its editor discarded it just now
        except (OSError, ValueError):
            info = {}
        if info and _alive(info):
            continue
        if not data.exists():
            Recovery(data, sidecar, None, 0).discard()  # left by an editor that ended between its two deletes
            continue
        try:
            saved_at = float(info.get("time", 0) or data.stat().st_mtime)
        except (OSError, TypeError, ValueError):
            saved_at = 0.0
        original = info.get("original")
        found.append(Recovery(data, sidecar, original if isinstance(original, str) else None, saved_at,
                              str(info.get("encoding", "binary")), str(info.get("byteorder", "big"))))
    return sorted(found, key=lambda r: -r.saved_at)


class Autosave(QObject):
    """Writes ``session.doc`` to its recovery file when modified, on a timer (``interval_ms``)."""

    written = Signal(str)  # recovery file path
    failed = Signal(str)  # why the recovery copy could not be written

    def __init__(self, session, folder: Path | None = None, interval_ms: int = 180_000, parent: QObject | None = None):
        super().__init__(parent)
        self.session = session
        self.folder = Path(folder) if folder is not None else default_folder()
        self.owner = process_identity.current()  # what the sidecar records, so pending() can tell us from a crash
        stem = f"recovery-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        self.data_path = self.folder / f"{stem}.3dmf"
        self.sidecar_path = self.folder / f"{stem}.json"
        self.timer = QTimer(self)
        self.timer.setInterval(interval_ms)
        self.timer.timeout.connect(self.write_now)
        self.timer.start()

    def set_interval(self, ms: int) -> None:
        self.timer.setInterval(ms)

    def write_now(self) -> bool:
        """Write the recovery copy if the document has unsaved changes; True when written."""
        if not self.session.modified:
            return False
        doc = self.session.doc
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            write(doc, self.data_path, encoding="binary", byteorder="big")
            info = {"original": doc.path, "time": time.time(), **self.owner.to_json(),  # pid, start_time, boot_id, host
                    "encoding": doc.encoding, "byteorder": doc.byteorder}
            safe_write(self.sidecar_path, json.dumps(info).encode("utf-8"))  # the one safe writer, as the copy
        except Exception as exc:  # recovery is best effort: say why, never interrupt the user's work
            self.failed.emit(f"autosave failed: {exc}")
            return False
        self.written.emit(str(self.data_path))
        return True

    def discard(self) -> None:
        """The document was saved or deliberately abandoned: no recovery needed."""
        Recovery(self.data_path, self.sidecar_path, None, 0).discard()

    def stop(self) -> None:
        self.timer.stop()

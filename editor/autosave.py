"""Crash recovery: a modified document is written to a recovery file every few minutes.

The recovery copy is binary 3DMF written atomically (temp file + rename, as
every save), beside a small JSON sidecar naming the original file and the
time.  A save, or closing without saving, removes both; files left behind
mean the editor did not end normally, and the next start offers to restore
them.  The sidecar carries the writer's process id so a second editor
running at the same time does not mistake the first one's files for a crash.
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
from threedmf.model.document import Document


def default_folder() -> Path:
    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation)
    return Path(base or Path.home() / ".3dmf-studio") / "recovery"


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
        """The recovered document, remembering where it really belongs (so Save goes to the original)."""
        doc = read(self.data)
        doc.path = self.original
        doc.encoding, doc.byteorder = self.encoding, self.byteorder
        return doc

    def discard(self) -> None:
        for p in (self.data, self.sidecar):
            try:
                p.unlink()
            except FileNotFoundError:
                pass


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return False
    return True


def pending(folder: Path | None = None) -> list[Recovery]:
    """Recovery files from editors that are no longer running, newest first."""
    folder = Path(folder) if folder is not None else default_folder()
    if not folder.is_dir():
        return []
    found = []
    for sidecar in folder.glob("*.json"):
        data = sidecar.with_suffix(".3dmf")
        try:
            info = json.loads(sidecar.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if not data.exists() or _alive(int(info.get("pid", -1))):
            continue
        found.append(Recovery(data, sidecar, info.get("original"), float(info.get("time", 0)),
                              info.get("encoding", "binary"), info.get("byteorder", "big")))
    return sorted(found, key=lambda r: -r.saved_at)


class Autosave(QObject):
    """Writes ``session.doc`` to its recovery file when modified, on a timer (``interval_ms``)."""

    written = Signal(str)  # recovery file path
    failed = Signal(str)  # why the recovery copy could not be written

    def __init__(self, session, folder: Path | None = None, interval_ms: int = 180_000, parent: QObject | None = None):
        super().__init__(parent)
        self.session = session
        self.folder = Path(folder) if folder is not None else default_folder()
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
            info = {"original": doc.path, "time": time.time(), "pid": os.getpid(),
                    "encoding": doc.encoding, "byteorder": doc.byteorder}
            tmp = self.sidecar_path.with_suffix(".json.tmp")
            tmp.write_text(json.dumps(info), encoding="utf-8")
            os.replace(tmp, self.sidecar_path)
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

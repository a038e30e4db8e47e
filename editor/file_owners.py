"""Which 3DMF Studio windows have a file open: one small JSON record per (file, window).

Two editors on one file used to find out only when the second Save wiped the
first one's edits.  Now each window that opens (or saves as) a file leaves a
record in a shared folder (beside the recovery folder), named after a hash of
the file's real path (symlinks resolved, so every spelling of one file meets
the same records) and holding the window's :class:`~.process_identity.Identity`.
A window opening the file reads the others' records and tells the user; opening
is still allowed.  Records whose editor is no longer running (compared by pid,
start time and boot id, so a reused pid does not keep a dead editor's record
alive) are ignored and removed.  Pure Python, no Qt.
"""
from __future__ import annotations

import hashlib
import json
import os
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from . import process_identity
from .process_identity import Identity


@dataclass(frozen=True)
class Owner:
    """Another window that has the file open."""

    identity: Identity
    opened_at: float
    record: Path

    @property
    def pid(self) -> int:
        return self.identity.pid


def real_path(path: str | os.PathLike) -> str:
    """The file's one name: absolute, symlinks resolved (the file need not exist)."""
    return os.path.realpath(os.path.abspath(path))


def _key(path: str | os.PathLike) -> str:
    return hashlib.sha256(real_path(path).encode("utf-8", "surrogateescape")).hexdigest()[:24]


class OpenFileRecords:
    """This window's claim on at most one file, and a look at who else has claimed it.

    ``folder`` is shared by every editor of the user; ``token`` tells this window's record from other windows
    of the same process."""

    def __init__(self, folder: str | os.PathLike):
        self.folder = Path(folder)
        self.token = uuid.uuid4().hex[:12]
        self.identity = process_identity.current()
        self._mine: Path | None = None
        self._path: str | None = None

    @property
    def claimed(self) -> str | None:
        """The real path this window has a record for."""
        return self._path

    def claim(self, path: str | os.PathLike) -> list[Owner]:
        """Record that this window has ``path`` open (dropping any earlier claim); the other live windows on it.

        Best effort: when the folder cannot be written the others are still reported and nothing is raised."""
        real = real_path(path)
        if real == self._path and self._mine is not None and self._mine.exists():
            return self.others(real)
        self.release()
        record = self.folder / f"{_key(real)}-{self.token}.json"
        info = {"path": real, "owner": self.identity.to_json(), "opened_at": time.time()}
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            from threedmf.io.safe_write import safe_write

            safe_write(record, json.dumps(info).encode("utf-8"))  # the one safe writer (a killed writer's temp is cleaned)
            self._mine, self._path = record, real
        except OSError:
            self._mine, self._path = None, real
        return self.others(real)

    def release(self) -> None:
        """This window no longer has its file open (closed, New, another file opened)."""
        if self._mine is not None:
            try:
                self._mine.unlink()
            except OSError:
                pass
        self._mine, self._path = None, None

    def others(self, path: str | os.PathLike) -> list[Owner]:
        """The other windows (of any editor still running) that have ``path`` open, oldest first; stale records go."""
        real = real_path(path)
        found = []
        try:
            records = sorted(self.folder.glob(f"{_key(real)}-*.json"))
        except OSError:
            return []
        for record in records:
            if record == self._mine:
                continue
            try:
                info = json.loads(record.read_text(encoding="utf-8"))
                who = Identity.from_json(info.get("owner")) if isinstance(info, dict) else None
            except FileNotFoundError:
                continue  # released just now
            except (OSError, ValueError):
                who = None  # damaged: written atomically, so not by a running editor
            if who is None or not process_identity.is_running(who):
                try:
                    record.unlink()
                except OSError:
                    pass
                continue
            if info.get("path") != real:
                continue  # a hash collision: another file
            opened = info.get("opened_at")
            found.append(Owner(who, float(opened) if isinstance(opened, (int, float)) else 0.0, record))
        return sorted(found, key=lambda o: o.opened_at)


def describe(name: str, owners: list[Owner]) -> str:
    """The sentence the editor shows: "NAME is also open in another 3DMF Studio window (pid N)"."""
    here = process_identity.host_name()
    parts = []
    for o in owners:
        where = f"pid {o.pid}" + (f" on {o.identity.host}" if o.identity.host and o.identity.host != here else "")
        if o.pid == os.getpid():
            where += ", this process"
        parts.append(where)
    windows = "another 3DMF Studio window" if len(owners) == 1 else f"{len(owners)} other 3DMF Studio windows"
    return f"{name} is also open in {windows} ({'; '.join(parts)})"

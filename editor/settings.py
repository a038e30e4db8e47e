"""What the editor remembers between runs: window layout, recent files, autosave interval.

One thin wrapper over QSettings so every key lives in one place and tests
can hand in a QSettings on a temporary INI file (never the user's own).
"""
from __future__ import annotations

import os

from PySide6.QtCore import QByteArray, QSettings

ORGANIZATION = "3DMF Studio"
APPLICATION = "3DMF Studio"
MAX_RECENT = 10
DEFAULT_AUTOSAVE_MS = 3 * 60 * 1000


class Settings:
    def __init__(self, qsettings: QSettings | None = None):
        self.q = qsettings if qsettings is not None else QSettings(ORGANIZATION, APPLICATION)

    # -- recent files ------------------------------------------------------------------
    def recent_files(self) -> list[str]:
        value = self.q.value("recentFiles", [])
        if isinstance(value, str):  # QSettings gives a lone string for a one-element list in INI files
            value = [value]
        return [str(v) for v in (value or [])]

    def add_recent(self, path: str) -> list[str]:
        path = os.path.abspath(path)
        files = [path] + [p for p in self.recent_files() if p != path]
        self.q.setValue("recentFiles", files[:MAX_RECENT])
        self.q.sync()
        return files[:MAX_RECENT]

    def remove_recent(self, path: str) -> None:
        self.q.setValue("recentFiles", [p for p in self.recent_files() if p != os.path.abspath(path)])
        self.q.sync()

    # -- window ---------------------------------------------------------------------------
    def save_window(self, window) -> None:
        self.q.setValue("window/geometry", window.saveGeometry())
        self.q.setValue("window/state", window.saveState())
        self.q.sync()

    def restore_window(self, window) -> bool:
        geometry, state = self.q.value("window/geometry"), self.q.value("window/state")
        done = False
        if isinstance(geometry, QByteArray) and not geometry.isEmpty():
            done = window.restoreGeometry(geometry)
        if isinstance(state, QByteArray) and not state.isEmpty():
            done = window.restoreState(state) and done
        return done

    # -- autosave ---------------------------------------------------------------------------
    @property
    def autosave_ms(self) -> int:
        try:
            return max(10_000, int(self.q.value("autosave/intervalMs", DEFAULT_AUTOSAVE_MS)))
        except (TypeError, ValueError):
            return DEFAULT_AUTOSAVE_MS

    @autosave_ms.setter
    def autosave_ms(self, ms: int) -> None:
        self.q.setValue("autosave/intervalMs", int(ms))

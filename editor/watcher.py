"""Noticing, while a file is open, that another program changed it: watch, debounce, prompt, compare.

:class:`DiskWatcher` watches the open file *and its folder* with a
QFileSystemWatcher: a program that saves atomically (a new file renamed over
the old one, as every careful editor and our own Save do) replaces the inode,
which silently drops a watch on the file alone; the folder's watch sees the
rename and the file's watch is put back.  Events come in bursts (create the
temporary file, write, rename, attribute change), so they only restart a
short timer; when it fires the file's :func:`~.file_ops.disk_stamp` is
compared with the stamp recorded at open or at our last save.  Our own saves
pause the watcher and record the new stamp, so they never look like someone
else's change.  A change is reported once per new state of the file.

:class:`DiskPrompt` decides what the user sees:

* the document has no unsaved changes: it is reloaded silently (through the
  normal loader) and the status bar says so — there is nothing of the user's
  to lose, and a stale view is worse (what VS Code does);
* it has unsaved changes: an info bar "NAME changed on disk" offers
  **Reload** (read the file again, dropping the edits), **Keep mine** (keep the
  edits; the document stays modified and Save still asks before it overwrites)
  and **Compare** (read the file in the background and list what differs:
  :func:`differences`);
* the file was deleted or moved away: an info bar and the status bar say so;
  the document is kept and marked modified, so closing asks to save it and
  Save writes the file again.
"""
from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from PySide6.QtCore import QFileSystemWatcher, QObject, QTimer, Signal
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QLabel, QListWidget, QPushButton, QVBoxLayout, QWidget
from threedmf.model.compare import first_difference, nodes_equal
from threedmf.model.document import Document


#: What identifies a file's content on disk without reading it: (mtime in ns, size, inode, device).
DiskStamp = tuple[int, int, int, int]


def disk_stamp(path: str | os.PathLike) -> DiskStamp | None:
    """The file's :data:`DiskStamp`, or None when there is no file there.

    The inode is part of it because editors and our own atomic save replace a file by renaming a new one over it,
    which can keep the size and (within a coarse clock) the modification time."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size, st.st_ino, st.st_dev)


DEBOUNCE_MS = 300  # quiet time after the last event of a burst before the file is looked at
MAX_WAIT_S = 2.0  # a folder that never goes quiet is still looked at this often
_GONE = "gone"

#: What the watcher compares against: (real path, stamp recorded at open / last save), or None (nothing to watch).
Known = Callable[[], "tuple[str, DiskStamp] | None"]


class DiskWatcher(QObject):
    """Reports changes to the file ``known()`` names, made by anyone but us."""

    changed = Signal(str)  # path: the file on disk now differs from the one the document came from
    deleted = Signal(str)  # path: the file is gone (deleted, or moved away)

    def __init__(self, known: Known, parent: QObject | None = None, debounce_ms: int = DEBOUNCE_MS):
        super().__init__(parent)
        self._known = known
        self._fs = QFileSystemWatcher(self)
        self._fs.fileChanged.connect(self._poke)
        self._fs.directoryChanged.connect(self._poke)
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(debounce_ms)
        self._timer.timeout.connect(self.check_now)
        self._burst_start = 0.0
        self._path: str | None = None
        self._reported: DiskStamp | str | None = None  # the state of the file last reported (or accepted)
        self._paused = 0

    @property
    def path(self) -> str | None:
        """The real path being watched."""
        return self._path

    def set_debounce(self, ms: int) -> None:
        self._timer.setInterval(ms)

    def follow(self, path: str | os.PathLike, accepted: DiskStamp | None = None) -> None:
        """Watch ``path`` from now on. ``accepted`` is the state the document matches (the stamp taken before it
        was read, or after our save); when the file is already different (changed while it loaded) that is
        reported after the usual short wait."""
        self._path = os.path.realpath(path)
        self._reported = accepted or disk_stamp(self._path) or _GONE
        self._timer.stop()
        self._rearm()
        if disk_stamp(self._path) != accepted and accepted is not None:
            self._poke()

    def stop(self) -> None:
        """Nothing to watch (New, a document from elsewhere)."""
        self._path, self._reported = None, None
        self._timer.stop()
        watched = self._fs.files() + self._fs.directories()
        if watched:
            self._fs.removePaths(watched)

    def accept_current(self) -> None:
        """The user has seen the file's present state (Keep mine): report only later changes."""
        if self._path is not None:
            self._reported = disk_stamp(self._path) or _GONE

    @contextmanager
    def paused(self) -> Iterator[None]:
        """Our own write is going on: events meanwhile are ours (the caller records the new stamp afterwards)."""
        self._paused += 1
        try:
            yield
        finally:
            self._paused -= 1

    def _rearm(self) -> None:
        """Watch the file (again: an atomic rename dropped the old inode's watch) and the folder it lives in."""
        if self._path is None:
            return
        wanted = [self._path, os.path.dirname(self._path)]
        present = set(self._fs.files()) | set(self._fs.directories())
        missing = [p for p in wanted if p not in present and os.path.exists(p)]
        if missing:
            self._fs.addPaths(missing)

    def _poke(self, _changed_path: str = "") -> None:
        if self._path is None:
            return
        now = time.monotonic()
        if not self._timer.isActive():
            self._burst_start = now
            self._timer.start()
        elif now - self._burst_start < MAX_WAIT_S:
            self._timer.start()  # restart: wait for the burst to end

    def check_now(self) -> None:
        """Look at the file now and report a change not reported yet (the debounce timer calls this)."""
        if self._path is None:
            return
        if self._paused:
            self._timer.start()  # our own write: look again when it is over
            return
        self._rearm()
        known = self._known()
        if known is None or known[0] != self._path:
            return
        now = disk_stamp(self._path)
        if now is None:
            if self._reported != _GONE:
                self._reported = _GONE
                self.deleted.emit(self._path)
            return
        if now == known[1]:
            self._reported = now  # as we left it (or back to it)
            return
        if now != self._reported:
            self._reported = now
            self.changed.emit(self._path)


# -- what differs ---------------------------------------------------------------------------------------------
def _content(doc: Document) -> list:
    return [n for n in doc.roots if n.type_name != "Type"]  # Type declarations are an encoding detail


def differences(mine: Document, theirs: Document, limit: int = 20) -> list[str]:
    """A short account of how the file on disk (``theirs``) differs from the open document (``mine``).

    The first difference anywhere (the model's :func:`~threedmf.model.compare.first_difference`), then the
    top-level objects that differ, position by position, at most ``limit`` lines of them."""
    first = first_difference(mine, theirs)
    if first is None:
        return ["No difference in the model: the file on disk holds what you have (its encoding or layout may differ)."]
    lines = [f"First difference: {first}"]
    a, b = _content(mine), _content(theirs)
    if len(a) != len(b):
        lines.append(f"Top-level objects: {len(a)} in yours, {len(b)} on disk")
    listed = 0
    hidden = 0
    for i in range(max(len(a), len(b))):
        if i >= len(b):
            line = f"/{i} {a[i].type_name}: only in yours"
        elif i >= len(a):
            line = f"/{i} {b[i].type_name}: only on disk"
        elif a[i].type_name != b[i].type_name:
            line = f"/{i}: {a[i].type_name} in yours, {b[i].type_name} on disk"
        elif not nodes_equal(a[i], b[i]):
            line = f"/{i} {a[i].type_name}: differs"
        else:
            continue
        if listed < limit:
            lines.append(line)
            listed += 1
        else:
            hidden += 1
    if hidden:
        lines.append(f"…and {hidden} more top-level object(s)")
    return lines


class CompareDialog(QDialog):
    """The differences, with the same choices as the info bar (non-modal: the document stays usable)."""

    def __init__(self, name: str, lines: list[str], reload: Callable[[], None], keep: Callable[[], None],
                 parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("compareWithDiskDialog")
        self.setWindowTitle(f"{name}: your version and the file on disk")
        layout = QVBoxLayout(self)
        layout.addWidget(QLabel(f"How {name} on disk differs from your unsaved version:"))
        self.list = QListWidget()
        self.list.setObjectName("differenceList")
        self.list.addItems(lines)
        layout.addWidget(self.list)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        for object_name, label, action in (("reloadButton", "Reload", reload), ("keepMineButton", "Keep mine", keep)):
            button = QPushButton(label)
            button.setObjectName(object_name)
            buttons.addButton(button, QDialogButtonBox.ButtonRole.ActionRole)
            button.clicked.connect(lambda _=False, act=action: (act(), self.accept()))
        buttons.rejected.connect(self.reject)
        layout.addWidget(buttons)
        self.resize(640, 360)

    def lines(self) -> list[str]:
        return [self.list.item(i).text() for i in range(self.list.count())]


class DiskPrompt(QObject):
    """What the window shows when its file changes or goes away on disk (see the module text)."""

    compared = Signal(object)  # the CompareDialog, once the file on disk was read and compared

    def __init__(self, window, file_ops, area, parent: QObject | None = None):
        super().__init__(parent or window)
        self.window = window
        self.file_ops = file_ops
        self.area = area
        self.dialog: CompareDialog | None = None
        self._compare_task = None
        watcher = file_ops.watcher
        watcher.changed.connect(self._changed)
        watcher.deleted.connect(self._deleted)
        file_ops.opened.connect(self._opened)
        file_ops.saved.connect(self._settled)
        file_ops.also_open.connect(self._also_open)
        file_ops.reload_failed.connect(self._reload_failed)

    @property
    def session(self):
        return self.file_ops.session

    def _name(self) -> str:
        return self.file_ops.display_name

    def _status(self, text: str) -> None:
        self.file_ops.message.emit(text)

    # -- reports ----------------------------------------------------------------------------------------
    def _changed(self, path: str) -> None:
        if self.file_ops.loader.busy:
            return  # a file is being read: what arrives replaces this document anyway
        self.area.close_bar("deletedOnDisk")
        if not self.session.modified:
            self._status(f"{self._name()} changed on disk and was reloaded (you had no unsaved changes)")
            self.reload(quiet=True)
            return
        self.area.show_bar("changedOnDisk", f"{self._name()} changed on disk. You have unsaved changes.", [
            ("reloadButton", "Reload", self.reload),
            ("keepMineButton", "Keep mine", self.keep_mine),
            ("compareButton", "Compare", self.compare),
        ])
        self._status(f"{self._name()} changed on disk")

    def _deleted(self, path: str) -> None:
        self.area.close_bar("changedOnDisk")
        self.session.undo_stack.resetClean()  # nothing on disk holds it now: closing asks, Save writes it again
        self.window.setWindowModified(True)
        text = f"{self._name()} was deleted or moved away on disk. Your document is kept; Save writes it again."
        self.area.show_bar("deletedOnDisk", text, [("saveButton", "Save", self.file_ops.save)])
        self._status(f"{path} was deleted on disk; the document is kept")

    def _also_open(self, text: str) -> None:
        self.area.show_bar("alsoOpen", text)
        self._status(text)

    def _reload_failed(self, path: str, message: str) -> None:
        """An automatic reload found the file unreadable (perhaps still being written): say so, keep the document.
        The watcher reports the file again when it changes once more."""
        self.area.show_bar("changedOnDisk", f"{self._name()} changed on disk but cannot be read now ({message}). "
                           "Your document is unchanged.", [("reloadButton", "Try again", self.reload)])

    def _opened(self, *_) -> None:
        """Another document (or this one again): no notice about the earlier one holds."""
        self.area.close_bar("alsoOpen")
        self._settled()

    def _settled(self, *_) -> None:
        """Opened or saved by us: earlier notices about the file on disk no longer hold."""
        for kind in ("changedOnDisk", "deletedOnDisk"):
            self.area.close_bar(kind)
        if self.dialog is not None:
            self.dialog.close()
            self.dialog = None

    # -- the choices ------------------------------------------------------------------------------------
    def reload(self, quiet: bool = False) -> None:
        """Read the file again through the normal loader; the unsaved edits go (the user chose this).
        ``quiet``: not asked for by the user, so a failure is an info bar, not an error box."""
        path = self.session.doc.path
        if path:
            self.file_ops.open_path(path, ask=False, quiet=quiet)

    def keep_mine(self) -> None:
        """Keep the edits: the document stays modified, and Save still asks before overwriting the other version."""
        self.file_ops.watcher.accept_current()
        self.session.undo_stack.resetClean()
        self.window.setWindowModified(True)
        self.area.close_bar("changedOnDisk")
        self._status(f"Kept your version of {self._name()}; Save asks before it overwrites the file on disk")

    def compare(self) -> bool:
        """Read the file on disk in the background and show how it differs (the bar stays until a choice)."""
        from threedmf.io import read
        from threedmf.widgets.background import run_in_background

        path = self.session.doc.path
        if not path:
            return False
        mine = self.session.doc
        self._status(f"Comparing with {path}…")

        def job(control):
            return read(path)  # the slow part; comparing happens on the UI thread, where the document is edited

        self._compare_task = run_in_background(job, f"compare {Path(path).name}",
                                               succeeded=lambda theirs: self._show_differences(mine, theirs),
                                               failed=self._compare_failed)
        return False  # the bar stays: the user still has to choose

    def _show_differences(self, mine: Document, theirs: Document) -> None:
        if mine is not self.session.doc:
            return  # another document arrived meanwhile
        lines = differences(mine, theirs)
        if self.dialog is not None:
            self.dialog.close()
        self.dialog = CompareDialog(self._name(), lines, self.reload, self.keep_mine, self.window)
        self.dialog.show()
        self._status(f"{len(lines)} difference line(s) with the file on disk")
        self.compared.emit(self.dialog)

    def _compare_failed(self, exc: BaseException) -> None:
        self._status(f"Could not read the file on disk to compare: {exc}")

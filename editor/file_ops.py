"""New, Open, Open Recent, Save, Save As, Revert, and the "save changes?" and "changed on disk" questions.

Every dialog is a thin wrapper around a method that takes the answer
(``open_path``, ``save_as(path, encoding, byteorder)``), and the questions
and error boxes are attributes (``ask_save``, ``ask_revert``, ``ask_overwrite``,
``show_error``) that tests replace, so no test ever waits on a modal dialog.
Saving goes through :func:`threedmf.io.write`, which writes a temporary file
in the same folder, syncs it and renames it over the target: a failed save
leaves the original file untouched.

Another program may rewrite the file while it is open here.  The file's
:func:`disk_stamp` is recorded when it is opened (before it is read) and when
it is saved; saving over it when the stamp on disk is different asks first
(Overwrite / Cancel), so someone else's changes are not lost silently.  While
the file is open a :class:`~.watcher.DiskWatcher` compares the file with that
stamp whenever the file or its folder changes (``watcher.changed`` /
``watcher.deleted``; :class:`~.watcher.DiskPrompt` shows the info bar), and our
own writes pause it.  Opening (or saving as) a file also leaves a record that
this window has it open (:mod:`.file_owners`); when other running editors have
it open too, ``also_open`` says so.

Every write of the document goes through :meth:`FileOps._write` (Save, Save
As; the recovery copy is in :mod:`.autosave`).
"""
from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import QObject, Signal
from PySide6.QtWidgets import QFileDialog, QMessageBox, QWidget
from threedmf.model.document import Document

from .file_owners import OpenFileRecords, describe
from .watcher import DiskStamp, DiskWatcher, disk_stamp

__all__ = ["FileOps", "DiskStamp", "disk_stamp", "SAVE", "DISCARD", "CANCEL", "SAVE_FILTERS", "OPEN_FILTER"]

SAVE, DISCARD, CANCEL = "save", "discard", "cancel"

#: Save As choices: dialog filter -> (encoding, byte order).
SAVE_FILTERS = {
    "3DMF binary, big-endian (*.3dmf *.3dm *.b3d)": ("binary", "big"),
    "3DMF binary, little-endian (*.3dmf *.3dm *.b3d)": ("binary", "little"),
    "3DMF text (*.3dmf *.3dm *.t3d *.txt)": ("text", "big"),
}
OPEN_FILTER = "3DMF files (*.3dmf *.3DMF *.3dm *.3DM *.b3d *.t3d *.qd3d);;All files (*)"


def _default_ask_save(parent: QWidget, name: str) -> str:
    box = QMessageBox(QMessageBox.Icon.Warning, "Unsaved changes", f"Save the changes to {name}?",
                      QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard | QMessageBox.StandardButton.Cancel,
                      parent)
    box.setInformativeText("Your changes will be lost if you don't save them.")
    box.setDefaultButton(QMessageBox.StandardButton.Save)
    answer = box.exec()
    return {QMessageBox.StandardButton.Save: SAVE, QMessageBox.StandardButton.Discard: DISCARD}.get(
        QMessageBox.StandardButton(answer), CANCEL)


def _default_ask_overwrite(parent: QWidget, name: str) -> bool:
    box = QMessageBox(QMessageBox.Icon.Warning, "File changed on disk",
                      f"{name} has been changed on disk since you opened it.", QMessageBox.StandardButton.Cancel, parent)
    box.setObjectName("changedOnDiskQuestion")
    box.setInformativeText("Overwrite it with your version? The changes made outside 3DMF Studio will be lost.")
    overwrite = box.addButton("Overwrite", QMessageBox.ButtonRole.DestructiveRole)
    overwrite.setObjectName("overwriteButton")
    box.setDefaultButton(QMessageBox.StandardButton.Cancel)
    box.exec()
    return box.clickedButton() is overwrite


class FileOps(QObject):
    opened = Signal(str)  # a document was opened (its path), or "" for New
    saved = Signal(str)  # path written
    message = Signal(str)  # for the status bar
    reload_failed = Signal(str, str)  # path, why: a quiet reload (see open_path) could not read the file
    also_open = Signal(str)  # "NAME is also open in another 3DMF Studio window (pid N)", at open / save as

    def __init__(self, window: QWidget, session, settings, loader, autosave=None,
                 records_folder: str | os.PathLike | None = None):
        super().__init__(window)
        self.window = window
        self.session = session
        self.settings = settings
        self.loader = loader
        self.autosave = autosave
        # Injectable questions (tests replace them; the defaults are modal dialogs).
        self.ask_save: Callable[[str], str] = lambda name: _default_ask_save(window, name)
        self.ask_revert: Callable[[str], bool] = lambda name: QMessageBox.question(
            window, "Revert", f"Discard your changes and reload {name} from disk?") == QMessageBox.StandardButton.Yes
        self.ask_overwrite: Callable[[str], bool] = lambda name: _default_ask_overwrite(window, name)
        # (name, other links) -> replace this name anyway? (the safe writer refuses a hard-linked file unless forced)
        self.ask_split_links: Callable[[str, int], bool] = lambda name, links: QMessageBox.question(
            window, "Save", f"{name} has {links} other hard link(s). Saving replaces this name only; the other names "
            "keep the old contents. Save anyway?") == QMessageBox.StandardButton.Yes
        self.show_error: Callable[[str, str], None] = lambda title, text: QMessageBox.critical(window, title, text)
        self._index_at_open = 0
        # The file the current document was read from or last saved to, as it was on disk then (None: no such file).
        self._on_disk: tuple[str, DiskStamp] | None = None
        self._opening: tuple[str, DiskStamp | None] | None = None  # stamp taken before the loader read the file
        self._quiet: str | None = None  # the path of a reload whose failure is not an error box
        self.watcher = DiskWatcher(lambda: self._on_disk, self)
        if records_folder is None:
            from .autosave import default_folder

            recovery = autosave.folder if autosave is not None else default_folder()
            records_folder = Path(recovery).parent / "open-files"  # beside the recovery folder, shared by all editors
        self.open_records = OpenFileRecords(records_folder)
        session.replaced.connect(self._forget_disk_state)  # also when a document arrives by other ways (recovery)
        loader.finished.connect(self._loaded)
        loader.failed.connect(self._failed)

    # -- names --------------------------------------------------------------------------
    @property
    def display_name(self) -> str:
        path = self.session.doc.path
        return Path(path).name if path else "Untitled"

    def start_folder(self) -> str:
        path = self.session.doc.path
        if path and Path(path).parent.is_dir():
            return str(Path(path).parent)
        recent = self.settings.recent_files()
        return str(Path(recent[0]).parent) if recent else str(Path.home())

    # -- the save question -----------------------------------------------------------------
    def maybe_save(self) -> bool:
        """Before the document goes away: True to go on (saved or discarded), False to stay (cancelled)."""
        if not self.session.modified:
            return True
        answer = self.ask_save(self.display_name)
        if answer == SAVE:
            return self.save()
        if answer == DISCARD:
            if self.autosave is not None:
                self.autosave.discard()
            return True
        return False

    # -- new / open --------------------------------------------------------------------------
    def new_document(self) -> bool:
        if not self.maybe_save():
            return False
        self._replace(Document())
        self.open_records.release()
        self.opened.emit("")
        return True

    def open_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self.window, "Open 3DMF File", self.start_folder(), OPEN_FILTER)
        if path:
            self.open_path(path)

    def open_path(self, path: str | os.PathLike, ask: bool = True, quiet: bool = False) -> bool:
        """Start reading ``path`` in the background (after the save question); False when the user cancelled.

        ``quiet``: a reload the user did not ask for (the file changed on disk): a failure (another program still
        writing it, say) is reported by ``reload_failed`` instead of an error box, and the document stays."""
        if ask and not self.maybe_save():
            return False
        self._quiet = str(path) if quiet else None
        self.message.emit(f"Opening {path}…")
        self._index_at_open = self.session.undo_stack.index()
        self._opening = (str(path), disk_stamp(path))  # before reading: a change while it loads is noticed too
        self.loader.load(str(path))
        return True

    def revert(self) -> bool:
        path = self.session.doc.path
        if not path:
            return False
        if self.session.modified and not self.ask_revert(self.display_name):
            return False
        return self.open_path(path, ask=False)

    def _loaded(self, doc: Document) -> None:
        self._quiet = None
        if self.session.undo_stack.index() != self._index_at_open and not self.maybe_save():
            self.message.emit(f"Did not open {doc.path}: the edits made while it was loading were kept")
            return  # edited while the file was loading, and the user keeps those edits
        self._replace(doc)
        if doc.path:
            opening, self._opening = self._opening, None
            stamp = opening[1] if opening is not None and opening[0] == doc.path else disk_stamp(doc.path)
            self._remember_disk_state(doc.path, stamp)
            self.settings.add_recent(doc.path)
        errors = len(doc.errors)
        self.message.emit(f"Opened {doc.path} ({len(doc.findings)} finding(s), {errors} error(s))")
        self.opened.emit(doc.path or "")
        if doc.path:
            self._claim(doc.path)

    def _failed(self, path: str, message: str) -> None:
        if self._quiet == path:
            self._quiet = None
            self.message.emit(f"Could not reload {path}: {message}")
            self.reload_failed.emit(path, message)
            return
        self.message.emit(f"Could not open {path}")
        self.show_error("Cannot open file", f"{path} could not be read:\n\n{message}")

    def _replace(self, doc: Document) -> None:
        if self.autosave is not None:
            self.autosave.discard()
        self.session.set_document(doc)

    # -- the file on disk --------------------------------------------------------------------------
    def _forget_disk_state(self) -> None:
        self._on_disk = None
        self.watcher.stop()

    def _remember_disk_state(self, path: str, stamp: DiskStamp | None) -> None:
        self._on_disk = (os.path.realpath(path), stamp) if stamp is not None else None
        if self._on_disk is None:
            self.watcher.stop()
        else:
            self.watcher.follow(path, stamp)

    def known_stamp(self) -> tuple[str, DiskStamp] | None:
        """(real path, stamp) of the file as it was when opened or last saved here; None when there is none."""
        return self._on_disk

    # -- other windows on the same file -----------------------------------------------------------
    def _claim(self, path: str) -> None:
        others = self.open_records.claim(path)
        if others:
            self.also_open.emit(describe(Path(path).name, others))

    def release(self) -> None:
        """The window closes: drop its open-file record and stop watching."""
        self.open_records.release()
        self.watcher.stop()

    def changed_on_disk(self, path: str | os.PathLike) -> bool:
        """True when ``path`` is the file the document came from (or was last saved to) and another program has
        rewritten it since. A file that is gone now counts as unchanged: saving recreates it and loses nothing."""
        if self._on_disk is None or os.path.realpath(path) != self._on_disk[0]:
            return False
        now = disk_stamp(path)
        return now is not None and now != self._on_disk[1]

    # -- save ------------------------------------------------------------------------------------
    def save(self) -> bool:
        doc = self.session.doc
        if not doc.path:
            return self.save_as_dialog()
        return self.save_as(doc.path, doc.encoding, doc.byteorder)

    def save_as_dialog(self) -> bool:
        doc = self.session.doc
        current = next((f for f, choice in SAVE_FILTERS.items() if choice == (doc.encoding, doc.byteorder)),
                       next(iter(SAVE_FILTERS)))
        start = doc.path or str(Path(self.start_folder()) / "Untitled.3dmf")
        path, chosen = QFileDialog.getSaveFileName(self.window, "Save As", start, ";;".join(SAVE_FILTERS), current)
        if not path:
            return False
        if not Path(path).suffix:
            path += ".3dmf"
        encoding, byteorder = SAVE_FILTERS.get(chosen, (doc.encoding, doc.byteorder))
        return self.save_as(path, encoding, byteorder)

    def save_as(self, path: str | os.PathLike, encoding: str = "binary", byteorder: str = "big") -> bool:
        """Write the document to ``path`` atomically; on failure say why and leave any existing file untouched."""
        doc = self.session.doc
        path = str(path)
        if self.changed_on_disk(path) and not self.ask_overwrite(Path(path).name):
            self.message.emit(f"Not saved: {path} was changed on disk since it was opened")
            return False
        from threedmf.io.safe_write import other_links

        links = other_links(path)
        if links and not self.ask_split_links(Path(path).name, links):
            self.message.emit(f"Not saved: {path} has {links} other hard link(s)")
            return False
        try:
            notes = self._write(doc, path, encoding, byteorder, force=bool(links))
        except OSError as exc:
            return self._save_failed(path, exc.strerror or str(exc))
        except Exception as exc:  # WriteError: an object that cannot be represented (names which one)
            return self._save_failed(path, str(exc))
        moved = doc.path is None or os.path.realpath(doc.path) != os.path.realpath(path)
        doc.path, doc.encoding, doc.byteorder = path, encoding, byteorder
        self._remember_disk_state(path, disk_stamp(path))  # our own write: the watcher compares with this stamp
        self.session.mark_saved()
        if self.autosave is not None:
            self.autosave.discard()
        self.settings.add_recent(path)
        extra = f"; {len(notes)} note(s): " + "; ".join(f.message for f in notes[:3]) if notes else ""
        self.message.emit(f"Saved {path} ({encoding}{', ' + byteorder + '-endian' if encoding == 'binary' else ''}){extra}")
        self.saved.emit(path)
        if moved:
            self._claim(path)
        return True

    def _write(self, doc: Document, path: str, encoding: str, byteorder: str, force: bool = False) -> list:
        """The one place the editor writes a document file (the safe writer of :mod:`threedmf.io`), with the
        watcher paused so our own write is never taken for another program's.  ``force``: the user agreed to
        replace a file with other hard links."""
        from threedmf.io import write

        with self.watcher.paused():
            return write(doc, path, encoding=encoding, byteorder=byteorder, force=force)

    def _save_failed(self, path: str, reason: str) -> bool:
        where = Path(path)
        kept = " The existing file was not changed." if where.exists() else ""
        self.message.emit(f"Save failed: {reason}")
        self.show_error("Save failed", f"Could not save {where.name} in {where.parent}:\n{reason}.{kept}")
        return False

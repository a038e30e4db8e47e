"""File ▸ Export… and File ▸ Import…: the editor's side of ``3dmf export`` / ``3dmf import``.

Export shows what would be lost before anything is written: the document is converted in memory first
(:func:`threedmf.io.interop.export_document`), its loss summary is shown with Save / Cancel, and only
Save writes the files, each through the safe writer.  The format comes from the chosen file name's
extension.

Import reads a glTF/GLB, OBJ, PLY or STL file (:func:`threedmf.io.interop.import_path`) and either opens
it as a new, unsaved document, or puts its objects into the current one where Paste would (into the
selected group, after the selection, or at the end) as one undoable Insert, judged by the rule book.

The questions are attributes (``ask_export``, ``ask_import_place``, ``choose_export_path``,
``choose_import_path``) so tests and scripts can answer them without dialogs.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

from PySide6.QtCore import QObject, Signal
from PySide6.QtWidgets import QFileDialog, QMessageBox, QWidget

EXPORT_FILTER = ("glTF binary (*.glb);;glTF (*.gltf);;Wavefront OBJ (*.obj);;Stanford PLY (*.ply);;STL (*.stl)")
IMPORT_FILTER = "Meshes (*.glb *.gltf *.obj *.ply *.stl);;All files (*)"

NEW_DOCUMENT, INTO_CURRENT = "new", "into"


def _ask_export(parent: QWidget, path: str, summary: str, losses: list[str]) -> bool:
    box = QMessageBox(QMessageBox.Icon.Information, "Export", f"Export to {os.path.basename(path)}?\n\n{summary}",
                      QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Cancel, parent)
    if losses:
        box.setDetailedText("\n".join(losses))
    box.setDefaultButton(QMessageBox.StandardButton.Save)
    return box.exec() == QMessageBox.StandardButton.Save


def _ask_import_place(parent: QWidget, name: str) -> str | None:
    box = QMessageBox(QMessageBox.Icon.Question, "Import", f"Import {name}:", QMessageBox.StandardButton.Cancel, parent)
    new = box.addButton("As a New Document", QMessageBox.ButtonRole.AcceptRole)
    into = box.addButton("Into This Document", QMessageBox.ButtonRole.AcceptRole)
    box.exec()
    clicked = box.clickedButton()
    return NEW_DOCUMENT if clicked is new else INTO_CURRENT if clicked is into else None


class InteropActions(QObject):
    """Export and import for one window (``window.interop``); ``message`` goes to the status bar."""

    message = Signal(str)

    def __init__(self, window, session, parent: QObject | None = None):
        super().__init__(parent or window)
        self.window = window
        self.session = session
        self.ask_export: Callable[[QWidget, str, str, list[str]], bool] = _ask_export
        self.ask_import_place: Callable[[QWidget, str], str | None] = _ask_import_place
        self.choose_export_path: Callable[[], str] = self._export_path_dialog
        self.choose_import_path: Callable[[], str] = self._import_path_dialog
        self.show_error: Callable[[str, str], None] = lambda title, text: QMessageBox.warning(self.window, title, text)

    # -- dialogs ---------------------------------------------------------------------------------
    def _folder(self) -> str:
        path = self.session.doc.path
        return str(Path(path).parent) if path else os.getcwd()

    def _export_path_dialog(self) -> str:
        stem = Path(self.session.doc.path).stem if self.session.doc.path else "untitled"
        path, chosen = QFileDialog.getSaveFileName(self.window, "Export", os.path.join(self._folder(), stem + ".glb"),
                                                   EXPORT_FILTER)
        if path and not os.path.splitext(path)[1] and chosen:  # the filter's extension when none was typed
            path += "." + chosen.split("*.")[1].rstrip(")")
        return path

    def _import_path_dialog(self) -> str:
        path, _ = QFileDialog.getOpenFileName(self.window, "Import", self._folder(), IMPORT_FILTER)
        return path

    # -- export ------------------------------------------------------------------------------------
    def export_dialog(self) -> bool:
        path = self.choose_export_path()
        return bool(path) and self.export_to(path)

    def export_to(self, path: str | os.PathLike, confirm: bool = True) -> bool:
        """Convert the document for ``path`` (format by extension), show the losses, write on Save."""
        from threedmf.editor.batch import format_of
        from threedmf.io.interop import InteropError, export_document
        from threedmf.io.safe_write import OutputRefused, check_output, safe_write

        path = os.fspath(path)
        fmt = format_of(path)
        if fmt is None:
            self.show_error("Export", f"{os.path.basename(path)}: choose a name ending in .glb, .gltf, .obj, .ply or .stl")
            return False
        try:
            check_output(path)
            result = export_document(self.session.doc, fmt, Path(path).stem)
        except (InteropError, OutputRefused) as exc:
            self.show_error("Export", str(exc))
            return False
        except Exception as exc:  # noqa: BLE001 - the editor never shows a traceback for a conversion
            self.show_error("Export", f"the document could not be exported ({type(exc).__name__}: {exc})")
            return False
        report = result.report
        report.input = self.session.doc.path or "untitled"
        report.output = path
        losses = [f"{loss.feature}: {loss.detail}" + (f" [{loss.path}]" if loss.path else "") for loss in report.losses]
        if confirm and not self.ask_export(self.window, path, report.summary(), losses):
            self.message.emit("Export cancelled")
            return False
        folder = Path(path).parent
        names = list(result.files)
        try:
            for side in names[1:]:  # side files first: the main file never names a missing one
                safe_write(folder / side, result.files[side])
            safe_write(path, result.files[names[0]])
        except OSError as exc:
            self.show_error("Export", f"{path} could not be written: {exc.strerror or exc}")
            return False
        self.message.emit(f"Exported {report.summary()}")
        return True

    # -- import ------------------------------------------------------------------------------------
    def import_dialog(self) -> bool:
        path = self.choose_import_path()
        if not path:
            return False
        place = self.ask_import_place(self.window, os.path.basename(path))
        return place is not None and self.import_from(path, place)

    def import_from(self, path: str | os.PathLike, place: str = NEW_DOCUMENT) -> bool:
        """Import ``path`` as a new document (``"new"``) or into the current one at the selection (``"into"``)."""
        from threedmf.io.interop import InteropError, import_path
        from threedmf.model import insertion
        from threedmf.model.commands import Insert

        path = os.fspath(path)
        try:
            doc, report = import_path(path)
        except (InteropError, OSError) as exc:
            self.show_error("Import", f"{os.path.basename(path)} could not be imported:\n\n{exc}")
            return False
        except Exception as exc:  # noqa: BLE001 - malformed input: a message, never a traceback
            self.show_error("Import", f"{os.path.basename(path)} could not be imported ({type(exc).__name__}: {exc})")
            return False
        nodes = list(doc.roots)
        if not nodes:
            self.show_error("Import", f"{os.path.basename(path)} holds nothing to import")
            return False
        text = f"Import {os.path.basename(path)}"
        if place == NEW_DOCUMENT:
            if not self.window.file_ops.new_document():  # asks to save the current one first
                return False
            command = Insert((), "roots", 0, nodes, text=text)  # modified and unsaved, like any new work
        else:
            parent, slot, index = insertion.paste_target(self.session.doc, self.session.selection.current)
            command = Insert(parent, slot, index, nodes, text=text)
        if not self.session.push(command):
            return False
        from .edit_actions import paths_of

        self.session.select(paths_of(self.session.doc, nodes))
        report.input = path
        report.output = self.session.doc.path or "this document"
        self.message.emit(f"Imported {report.summary()}")
        return True

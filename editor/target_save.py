"""File ▸ Save for Target…: the editor's side of ``3dmf convert --profile``.

The document is converted in memory (:func:`threedmf.model.target_convert.convert_for_target`); the
change summary is shown with Save / Cancel before anything is written, and Save writes the converted
document (not the open one, which stays as it is) through the safe writer.  A document the game
already loads is written byte-identical.

The questions are attributes (``ask``, ``choose_path``, ``show_error``) so tests answer them without dialogs.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

from PySide6.QtCore import QObject, Signal
from PySide6.QtWidgets import QFileDialog, QMessageBox, QWidget

DEFAULT_PROFILE = "pomme"


def _ask(parent: QWidget, path: str, summary: str, changes: list[str]) -> bool:
    box = QMessageBox(QMessageBox.Icon.Information, "Save for Target",
                      f"Save for the game as {os.path.basename(path)}?\n\n{summary}",
                      QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Cancel, parent)
    if changes:
        box.setDetailedText("\n".join(changes))
    box.setDefaultButton(QMessageBox.StandardButton.Save)
    return box.exec() == QMessageBox.StandardButton.Save


class TargetSave(QObject):
    """Save for Target for one window (``window.target_save``); ``message`` goes to the status bar."""

    message = Signal(str)

    def __init__(self, window, session, parent: QObject | None = None):
        super().__init__(parent or window)
        self.window, self.session = window, session
        self.ask: Callable[[QWidget, str, str, list[str]], bool] = _ask
        self.choose_path: Callable[[], str] = self._path_dialog
        self.show_error: Callable[[str, str], None] = lambda title, text: QMessageBox.warning(self.window, title, text)

    def _path_dialog(self) -> str:
        doc_path = self.session.doc.path
        folder = str(Path(doc_path).parent) if doc_path else os.getcwd()
        stem = Path(doc_path).stem if doc_path else "untitled"
        path, _ = QFileDialog.getSaveFileName(self.window, "Save for Target", os.path.join(folder, stem + ".pomme.3dmf"),
                                              "3DMF (*.3dmf);;All files (*)")
        return path

    def save_dialog(self) -> bool:
        path = self.choose_path()
        return bool(path) and self.save_to(path)

    def save_to(self, path: str | os.PathLike, profile: str = DEFAULT_PROFILE, confirm: bool = True) -> bool:
        """Convert for ``profile``, show the changes, and write ``path`` on Save; the open document is untouched."""
        from threedmf.io import WriteError, write
        from threedmf.io.safe_write import OutputRefused, check_output
        from threedmf.model.target_convert import TargetConversionError, convert_for_target
        from threedmf.model.targets import PROFILES

        path = os.fspath(path)
        doc = self.session.doc
        try:
            check_output(path, inputs=(doc.path,) if doc.path else ())
            out, report = convert_for_target(doc, PROFILES[profile], source=doc.path or "untitled")
        except (TargetConversionError, OutputRefused) as exc:
            self.show_error("Save for Target", str(exc))
            return False
        except Exception as exc:  # noqa: BLE001 - the editor never shows a traceback for a conversion
            self.show_error("Save for Target", f"the document could not be converted ({type(exc).__name__}: {exc})")
            return False
        report.output = path
        changes = [f"{c.kind}: {c.detail}" + (f" [{c.path}]" if c.path else "") for c in report.changes]
        if confirm and not self.ask(self.window, path, report.summary(), changes):
            self.message.emit("Save for target cancelled")
            return False
        try:
            write(out, path, encoding="binary", byteorder="big")
        except (WriteError, OSError) as exc:
            self.show_error("Save for Target", f"{path} could not be written: {getattr(exc, 'strerror', None) or exc}")
            return False
        self.message.emit(f"Saved for {profile}: {report.summary()}")
        return True

"""Starting the editor: ``python -m threedmf.editor [FILE]`` and ``3dmf edit [FILE]``.

Creates the application (organisation and application name "3DMF Studio",
which is where QSettings and the recovery folder live), offers to restore
documents an earlier run left in the recovery folder (it did not end
normally), then opens FILE, or the bundled sample when none is given.
"""
from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from .settings import APPLICATION, ORGANIZATION

SAMPLE = Path(__file__).resolve().parent / "samples" / "sample.3dmf"

_windows: list = []  # windows opened besides the first (restored documents), kept alive here


def _ask_restore(parent, entries) -> bool:
    from PySide6.QtWidgets import QMessageBox

    names = "\n".join(f"• {e.original or 'Untitled'}" for e in entries)
    answer = QMessageBox.question(
        parent, "Recover unsaved work?",
        f"3DMF Studio did not close normally last time. Unsaved changes were kept for:\n\n{names}\n\n"
        "Restore them? (No discards them.)",
        QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No, QMessageBox.StandardButton.Yes)
    return answer == QMessageBox.StandardButton.Yes


def restore_into(window, entry) -> None:
    """Put a recovered document into a window, modified (it was never saved), and retire the old recovery file."""
    doc = entry.load()
    window.session.set_document(doc)
    window.session.undo_stack.resetClean()  # unsaved work: the title shows the modified marker
    window.update_title()
    window.autosave.write_now()  # under this run's name before the old copy goes
    entry.discard()
    window.statusBar().showMessage(f"Restored unsaved changes to {doc.path or 'an untitled document'}", 10000)


def offer_recovery(window, folder=None, ask: Callable[[list], bool] | None = None) -> int:
    """Offer to restore what a crashed run left behind; returns the number of documents restored."""
    from .autosave import pending
    from .main_window import MainWindow

    entries = pending(folder if folder is not None else window.autosave.folder)
    if not entries:
        return 0
    if not (ask or (lambda e: _ask_restore(window, e)))(entries):
        for entry in entries:
            entry.discard()
        return 0
    restored = 0
    for i, entry in enumerate(entries):
        target = window if i == 0 else MainWindow(settings=window.settings, autosave_dir=window.autosave.folder)
        try:
            restore_into(target, entry)
        except Exception as exc:  # an unreadable recovery file is reported and kept for inspection
            window.statusBar().showMessage(f"Could not restore {entry.data}: {exc}", 10000)
            continue
        if target is not window:
            target.show()
            _windows.append(target)
        restored += 1
    return restored


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="3dmf edit", description="The 3DMF Studio editor.")
    parser.add_argument("file", nargs="?", help="file to open (default: the bundled sample)")
    args, qt_args = parser.parse_known_args(list(sys.argv[1:] if argv is None else argv))

    os.environ.setdefault("QT_API", "pyside6")
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance() or QApplication([sys.argv[0], *qt_args])
    app.setOrganizationName(ORGANIZATION)
    app.setApplicationName(APPLICATION)
    from .main_window import MainWindow

    window = MainWindow()
    window.show()
    restored = offer_recovery(window)
    path = args.file or (str(SAMPLE) if SAMPLE.exists() else None)
    if path:
        target = window
        if restored:
            target = MainWindow(settings=window.settings)
            target.show()
            _windows.append(target)
        target.file_ops.open_path(path, ask=False)
    return app.exec()

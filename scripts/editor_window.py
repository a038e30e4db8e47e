"""The editor window the README screenshot scripts share: temporary settings, one file opened.

    with editor_window(FILE) as (app, window):
        ...  # select, arrange docks
        window.screenshot().save(OUT)

Test mode keeps the user's own settings, recovery and cache folders out of it; leaving the block closes
the window without asking to save.
"""
from __future__ import annotations

import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator


@contextmanager
def editor_window(source: Path, size: tuple[int, int] = (1400, 860)) -> Iterator[tuple]:
    from PySide6.QtCore import QSettings, QStandardPaths
    from PySide6.QtWidgets import QApplication

    QStandardPaths.setTestModeEnabled(True)
    app = QApplication.instance() or QApplication([])
    from threedmf.editor.main_window import MainWindow
    from threedmf.editor.settings import Settings

    with tempfile.TemporaryDirectory() as tmp:
        settings = Settings(QSettings(str(Path(tmp) / "settings.ini"), QSettings.Format.IniFormat))
        window = MainWindow(settings=settings, autosave_dir=Path(tmp) / "recovery")
        window.resize(*size)
        window.show()
        done = []
        window.file_ops.opened.connect(done.append)
        window.file_ops.open_path(source, ask=False)
        while not done:
            app.processEvents()
        try:
            yield app, window
        finally:
            window.file_ops.ask_save = lambda name: "discard"
            window.close()

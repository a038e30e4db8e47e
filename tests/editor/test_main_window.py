"""The main window as a user meets it: docks, title and modified marker, close prompt, console, settings."""
from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QObject, QSettings
from PySide6.QtGui import QKeySequence
from threedmf.model import new
from threedmf.model.commands import Insert

from tests.conftest import REPO_ROOT, main_window, open_and_wait

pytestmark = pytest.mark.gui
SAMPLE = REPO_ROOT / "editor" / "samples" / "sample.3dmf"
CORPUS_FILE = "jorio_Nanosaur__Diloph.3dmf"


@pytest.fixture
def make_window(qtbot, tmp_path):
    """A MainWindow on temporary settings and recovery folder (never the user's own)."""
    made = []

    def make(ini: Path | None = None):
        window = main_window(tmp_path, ini)
        window.file_ops.ask_save = lambda name: pytest.fail(f"unexpected save question for {name}")
        window.file_ops.show_error = lambda title, text: pytest.fail(f"unexpected error box: {text}")
        made.append(window)
        return window

    yield make
    for window in made:  # closed here, not by qtbot (it closes before fixtures end, and would meet the question)
        window.file_ops.ask_save = lambda name: "discard"
        window.close()
        window.deleteLater()


def test_opens_a_corpus_file_with_every_dock(qtbot, make_window, corpus_dir):
    window = make_window()
    window.show()
    open_and_wait(qtbot, window, corpus_dir / CORPUS_FILE)
    assert window.session.doc.path == str(corpus_dir / CORPUS_FILE)
    for name in ("objectTree", "propertyPanel", "sceneView", "undoHistory", "findings", "console"):
        widget = window.findChild(QObject, name)
        assert widget is not None, name
    for name in ("objectTree", "propertyPanel", "undoHistory", "findings", "console"):
        assert window.dock(name) is not None and window.dock(name).objectName(), name
    assert window.centralWidget().objectName() == "sceneView"
    assert window.windowTitle().startswith(CORPUS_FILE)
    assert not window.isWindowModified()


def test_title_marker_follows_edits_and_undo(qtbot, make_window):
    window = make_window()
    open_and_wait(qtbot, window, SAMPLE)
    assert window.windowTitle() == "sample.3dmf[*] — 3DMF Studio"
    window.session.push(Insert((), "roots", 0, new("Box")))
    assert window.isWindowModified()
    window.actions_by_name["undo"].trigger()
    assert not window.isWindowModified()
    window.actions_by_name["redo"].trigger()
    assert window.isWindowModified()


def test_close_prompt_cancel_keeps_the_window_discard_closes(qtbot, make_window):
    window = make_window()
    window.show()
    open_and_wait(qtbot, window, SAMPLE)
    window.session.push(Insert((), "roots", 0, new("Box")))
    asked = []
    window.file_ops.ask_save = lambda name: asked.append(name) or "cancel"
    assert not window.close()
    assert window.isVisible() and asked == ["sample.3dmf"]
    window.file_ops.ask_save = lambda name: asked.append(name) or "discard"
    assert window.close()
    assert not window.isVisible() and len(asked) == 2


def test_an_unmodified_document_closes_without_a_question(qtbot, make_window):
    window = make_window()
    window.show()
    open_and_wait(qtbot, window, SAMPLE)
    assert window.close()  # ask_save would fail the test


def test_console_sees_the_current_document_and_selection(qtbot, make_window, corpus_dir):
    window = make_window()
    open_and_wait(qtbot, window, SAMPLE)
    console = window.findChild(type(window.console), "console")
    assert console is window.console
    assert console.execute("print(doc.path)").strip() == str(SAMPLE)
    open_and_wait(qtbot, window, corpus_dir / CORPUS_FILE)
    assert console.execute("doc.path").strip() == repr(str(corpus_dir / CORPUS_FILE))
    window.session.select([("0",)])
    assert console.execute("selection.paths").strip() == "(('0',),)"
    assert "ZeroDivisionError" in console.execute("1/0")
    assert "sceneView" in console.execute("window.centralWidget().objectName()")


def test_recent_files_persist_across_windows(qtbot, make_window, tmp_path, corpus_dir):
    window = make_window()
    open_and_wait(qtbot, window, SAMPLE)
    open_and_wait(qtbot, window, corpus_dir / CORPUS_FILE)
    window.close()
    again = make_window(tmp_path / "settings.ini")
    again.recent_menu.aboutToShow.emit()
    entries = [a.data() for a in again.recent_menu.actions()]
    assert entries == [str(corpus_dir / CORPUS_FILE), str(SAMPLE)]
    with qtbot.waitSignal(again.file_ops.opened, timeout=20000):
        again.recent_menu.actions()[1].trigger()
    assert again.session.doc.path == str(SAMPLE)


def test_layout_persists(qtbot, make_window, tmp_path):
    window = make_window()
    window.show()
    qtbot.waitExposed(window)
    window.dock("console").toggleViewAction().trigger()
    assert window.dock("console").isHidden()
    window.close()
    again = make_window(tmp_path / "settings.ini")
    again.show()
    assert again.dock("console").isHidden() and not again.dock("findings").isHidden()
    again.actions_by_name["reset_layout"].trigger()
    assert not again.dock("console").isHidden()


def test_standard_shortcuts_and_menus(qtbot, make_window):
    window = make_window()
    sk = QKeySequence.StandardKey
    for name, key in (("open", sk.Open), ("save", sk.Save), ("save_as", sk.SaveAs), ("undo", sk.Undo),
                      ("redo", sk.Redo), ("copy", sk.Copy), ("cut", sk.Cut), ("paste", sk.Paste),
                      ("delete", sk.Delete), ("find", sk.Find), ("new", sk.New), ("close", sk.Close), ("quit", sk.Quit)):
        action = window.actions_by_name[name]
        if QKeySequence.keyBindings(key):
            assert action.shortcut() == QKeySequence.keyBindings(key)[0], name
    titles = [a.text() for a in window.menuBar().actions()]
    assert titles == ["&File", "&Edit", "&View", "&Help"]
    edit_menu = window.menuBar().actions()[1].menu()
    texts = [a.text() for a in edit_menu.actions()]
    assert {"&Undo", "&Redo", "&Add", "&Delete", "D&uplicate", "Wrap in &Group", "Move &Up"} <= set(texts)


def test_find_focuses_the_tree_filter(qtbot, make_window):
    window = make_window()
    window.show()
    qtbot.waitExposed(window)
    window.activateWindow()
    field = window.object_tree.filter_edit
    window.actions_by_name["find"].trigger()
    qtbot.waitUntil(field.hasFocus, timeout=2000)


def test_refused_edits_reach_the_status_bar(qtbot, make_window):
    window = make_window()
    open_and_wait(qtbot, window, SAMPLE)
    window.session.select([("0",)])
    window.actions_by_name["move_up"].trigger()
    assert "top" in window.statusBar().currentMessage()


def test_app_main_opens_the_file_given(qtbot, tmp_path, monkeypatch, corpus_dir):
    from PySide6.QtCore import QCoreApplication, QTimer
    from PySide6.QtWidgets import QApplication
    from threedmf.editor import app as app_module
    from threedmf.editor import autosave
    from threedmf.editor.main_window import MainWindow

    QSettings.setDefaultFormat(QSettings.Format.IniFormat)  # QSettings() inside main() lands in tmp_path
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(tmp_path))
    monkeypatch.setattr(autosave, "default_folder", lambda: tmp_path / "recovery")
    names = QCoreApplication.organizationName(), QCoreApplication.applicationName()
    seen = {}

    def check():
        windows = [w for w in QApplication.topLevelWidgets() if isinstance(w, MainWindow) and w.isVisible()]
        if windows and windows[0].session.doc.path:
            seen["path"] = windows[0].session.doc.path
            seen["title"] = windows[0].windowTitle()
            seen["app"] = QCoreApplication.applicationName()
            for w in windows:
                w.close()
                w.deleteLater()
        else:
            QTimer.singleShot(50, check)

    QTimer.singleShot(50, check)
    try:
        assert app_module.main([str(corpus_dir / CORPUS_FILE)]) == 0
    finally:
        QCoreApplication.setOrganizationName(names[0])
        QCoreApplication.setApplicationName(names[1])
        QSettings.setDefaultFormat(QSettings.Format.NativeFormat)
    assert seen["path"] == str(corpus_dir / CORPUS_FILE)
    assert seen["title"].startswith(CORPUS_FILE) and seen["app"] == "3DMF Studio"


def test_cli_edit_subcommand(tmp_path):
    import os
    import subprocess
    import sys

    def run(*args, env=None):
        return subprocess.run([sys.executable, "-m", "threedmf.editor.cli", "edit", *args], capture_output=True,
                              text=True, timeout=60, env=env)

    result = run("--help")
    assert result.returncode == 0 and "FILE" in result.stdout.upper()
    headless = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    result = run(str(SAMPLE), env=headless)
    assert result.returncode == 1 and "needs a display" in result.stderr and "Traceback" not in result.stderr
    result = run(str(tmp_path / "missing.3dmf"))
    assert result.returncode == 1 and "no such file" in result.stderr


def test_tree_context_menu_and_delete_key_edit_the_document(qtbot, make_window):
    from PySide6.QtCore import Qt

    window = make_window()
    window.show()
    qtbot.waitExposed(window)
    open_and_wait(qtbot, window, SAMPLE)
    texts = [a.text() for a in window.object_tree.context_menu().actions() if not a.isSeparator()]
    assert {"&Add", "&Delete", "D&uplicate", "&Copy", "&Paste", "Wrap &In", "Move &Up"} <= set(texts)
    roots = len(window.session.doc.roots)
    window.session.select([("1",)])
    window.activateWindow()
    window.object_tree.view.setFocus()
    qtbot.waitUntil(window.object_tree.view.hasFocus, timeout=2000)
    qtbot.keyClick(window.object_tree.view, Qt.Key.Key_Delete)
    assert len(window.session.doc.roots) == roots - 1
    assert window.isWindowModified() and window.undo_view.stack().undoText() == "Delete"
    qtbot.keyClick(window.object_tree.view, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert len(window.session.doc.roots) == roots and not window.isWindowModified()

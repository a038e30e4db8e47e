"""Open, save, save as, failures, background loading with cancel, and drag-and-drop, in the real window."""
from __future__ import annotations

import os
import threading

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QMimeData, QPointF, Qt, QUrl
from PySide6.QtGui import QDragEnterEvent, QDropEvent
from PySide6.QtWidgets import QApplication
from threedmf.io import read, write
from threedmf.model import new
from threedmf.model.commands import Insert

from tests.conftest import REPO_ROOT, main_window, open_and_wait

pytestmark = pytest.mark.gui
SAMPLE = REPO_ROOT / "editor" / "samples" / "sample.3dmf"
CORPUS_FILE = "jorio_Nanosaur__Diloph.3dmf"


@pytest.fixture
def window(qtbot, tmp_path):
    win = main_window(tmp_path)
    win.errors = []
    win.file_ops.show_error = lambda title, text: win.errors.append((title, text))
    win.file_ops.ask_save = lambda name: pytest.fail("unexpected save question")
    yield win
    win.file_ops.ask_save = lambda name: "discard"
    win.close()
    win.deleteLater()


def edit(window) -> None:
    window.session.push(Insert((), "roots", len(window.session.doc.roots), new("Torus")))


@pytest.mark.parametrize("encoding,byteorder", [("text", "big"), ("binary", "big"), ("binary", "little")])
def test_save_as_and_reopen_gives_the_same_model(qtbot, window, tmp_path, corpus_dir, encoding, byteorder):
    open_and_wait(qtbot, window, corpus_dir / CORPUS_FILE)
    edit(window)
    target = tmp_path / f"copy-{encoding}-{byteorder}.3dmf"
    assert window.file_ops.save_as(target, encoding, byteorder)
    assert not window.isWindowModified() and window.windowTitle().startswith(target.name)
    head = target.read_bytes()[:10]
    assert head.startswith({"text": b"3DMetafile", "big": b"3DMF", "little": b"FMD3"}[byteorder if encoding == "binary" else "text"])
    saved = window.session.doc
    open_and_wait(qtbot, window, target)
    assert window.session.doc == saved
    assert (window.session.doc.encoding, window.session.doc.byteorder) == (encoding, byteorder)


def test_save_keeps_the_encoding_and_byte_order_it_was_read_in(qtbot, window, tmp_path):
    little = tmp_path / "little.3dmf"
    write(read(SAMPLE), little, encoding="binary", byteorder="little")
    open_and_wait(qtbot, window, little)
    edit(window)
    window.actions_by_name["save"].trigger()
    assert window.errors == []
    assert little.read_bytes()[:4] == b"FMD3"
    again = read(little)
    assert (again.encoding, again.byteorder) == ("binary", "little")
    assert again.roots[-1].type_name == "Torus"
    text = tmp_path / "text.3dmf"
    write(read(SAMPLE), text, encoding="text")
    open_and_wait(qtbot, window, text)
    edit(window)
    assert window.file_ops.save()
    assert text.read_bytes().startswith(b"3DMetafile")


def test_a_failed_save_leaves_the_original_and_says_why(qtbot, window, tmp_path, monkeypatch):
    folder = tmp_path / "locked"
    folder.mkdir()
    target = folder / "scene.3dmf"
    write(read(SAMPLE), target, encoding="text")
    before = target.read_bytes()
    open_and_wait(qtbot, window, target)
    edit(window)
    if os.geteuid() == 0:  # root writes into read-only folders: make the rename fail as it would for a user
        def refuse(*args, **kwargs):
            raise PermissionError(13, "Permission denied")
        monkeypatch.setattr(os, "replace", refuse)
    else:
        folder.chmod(0o555)
    try:
        assert not window.file_ops.save()
    finally:
        folder.chmod(0o755)
        monkeypatch.undo()
    assert target.read_bytes() == before
    assert [p.name for p in folder.iterdir()] == ["scene.3dmf"]  # no temporary file left behind
    [(title, text)] = window.errors
    assert title == "Save failed" and "Permission denied" in text and "not changed" in text
    assert window.isWindowModified()  # the changes are still unsaved
    assert "Save failed" in window.statusBar().currentMessage()


def test_saving_into_a_missing_folder_fails_cleanly(qtbot, window, tmp_path):
    open_and_wait(qtbot, window, SAMPLE)
    assert not window.file_ops.save_as(tmp_path / "nowhere" / "x.3dmf", "text")
    assert window.errors and ("No such file" in window.errors[0][1] or "does not exist" in window.errors[0][1])
    assert window.session.doc.path == str(SAMPLE)


@pytest.mark.parametrize("content,expected", [
    (b"3DMF\x00\x00\x00\x10\x00\x01\x00\x06\xff\xff", "@"),  # binary header cut short: a byte offset
    (b"3DMetafile ( 1 6 Normal toc> )\nBox ( 1 2 \n", ":"),  # text: line and column
    (b"hello, I am not a model", "not a 3DMF file"),
])
def test_a_corrupt_file_shows_its_error_and_the_window_stays_usable(qtbot, window, tmp_path, content, expected):
    open_and_wait(qtbot, window, SAMPLE)
    bad = tmp_path / "bad.3dmf"
    bad.write_bytes(content)
    with qtbot.waitSignal(window.loader.failed, timeout=10000):
        window.file_ops.open_path(bad, ask=False)
    [(title, text)] = window.errors
    assert title == "Cannot open file" and str(bad) in text and expected in text
    assert "Traceback" not in text
    assert window.session.doc.path == str(SAMPLE)  # the current document stays
    assert not window.progress.isVisible()
    edit(window)
    assert window.isWindowModified()


def test_background_load_can_be_cancelled(qtbot, window, corpus_dir):
    from threedmf.io import read_bytes

    open_and_wait(qtbot, window, SAMPLE)
    window.show()
    release = threading.Event()
    parsing = threading.Event()

    def slow_reader(data, name):
        parsing.set()
        release.wait(10)
        return read_bytes(data, name)

    window.loader.reader = slow_reader
    opened = []
    window.file_ops.opened.connect(opened.append)
    window.file_ops.open_path(corpus_dir / CORPUS_FILE, ask=False)
    assert parsing.wait(5)
    qtbot.waitUntil(lambda: window.progress.bar.maximum() == 0, timeout=3000)  # busy indicator while parsing
    assert window.progress.isVisible() and window.loader.busy
    edit(window)  # the window stays responsive during the load
    qtbot.mouseClick(window.progress.cancel_button, Qt.MouseButton.LeftButton)
    assert not window.loader.busy and not window.progress.isVisible()
    release.set()
    qtbot.waitUntil(lambda: window.loader.threads_running == 0, timeout=10000)
    QApplication.processEvents()
    assert opened == [] and window.session.doc.path == str(SAMPLE)
    assert window.session.doc.roots[-1].type_name == "Torus"


def test_progress_is_shown_while_reading_a_file(qtbot, window, corpus_dir):
    window.show()
    seen = []
    window.loader.progress.connect(lambda done, total, elapsed: seen.append((done, total)))
    big = max((p for p in corpus_dir.iterdir() if p.suffix == ".3dmf"), key=lambda p: p.stat().st_size)
    open_and_wait(qtbot, window, big)
    size = big.stat().st_size
    assert (size, size) in seen and seen[-1] == (0, 0)  # all bytes read, then the parse
    assert not window.progress.isVisible()


def test_dropping_a_file_onto_the_window_opens_it(qtbot, window, corpus_dir):
    window.show()
    qtbot.waitExposed(window)
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(corpus_dir / CORPUS_FILE))])
    enter = QDragEnterEvent(QPointF(50, 50), Qt.DropAction.CopyAction, mime, Qt.MouseButton.LeftButton,
                            Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(window, enter)
    assert enter.isAccepted()
    drop = QDropEvent(QPointF(50, 50), Qt.DropAction.CopyAction, mime, Qt.MouseButton.LeftButton,
                      Qt.KeyboardModifier.NoModifier)
    with qtbot.waitSignal(window.file_ops.opened, timeout=20000):
        QApplication.sendEvent(window, drop)
    assert window.session.doc.path == str(corpus_dir / CORPUS_FILE)
    text = QMimeData()
    text.setText("not a file")
    refused = QDragEnterEvent(QPointF(5, 5), Qt.DropAction.CopyAction, text, Qt.MouseButton.LeftButton,
                              Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(window, refused)
    assert not refused.isAccepted()


def test_new_and_revert(qtbot, window, tmp_path):
    target = tmp_path / "scene.3dmf"
    write(read(SAMPLE), target, encoding="text")
    open_and_wait(qtbot, window, target)
    edit(window)
    window.file_ops.ask_revert = lambda name: True
    with qtbot.waitSignal(window.file_ops.opened, timeout=20000):
        window.actions_by_name["revert"].trigger()
    assert window.session.doc == read(target) and not window.isWindowModified()
    edit(window)
    window.file_ops.ask_save = lambda name: "discard"
    window.actions_by_name["new"].trigger()
    assert window.session.doc.roots == [] and window.windowTitle().startswith("Untitled")


def test_a_modified_document_asks_before_open_and_save_saves(qtbot, window, tmp_path):
    target = tmp_path / "scene.3dmf"
    write(read(SAMPLE), target, encoding="text")
    open_and_wait(qtbot, window, target)
    edit(window)
    window.file_ops.ask_save = lambda name: "save"
    with qtbot.waitSignal(window.file_ops.opened, timeout=20000):
        assert window.file_ops.open_path(SAMPLE)
    assert read(target).roots[-1].type_name == "Torus"
    edit(window)
    window.file_ops.ask_save = lambda name: "cancel"
    assert not window.file_ops.open_path(target)
    assert window.session.doc.path == str(SAMPLE)


def test_a_long_parse_reports_progress_and_cancel_stops_it(qtbot, window, tmp_path):
    from threedmf.model import Document

    big = tmp_path / "many.3dmf"
    kinds = ("Box", "Cone")
    write(Document(roots=[new(kinds[i % 2], origin=(float(i), 0.0, 0.0)) for i in range(60000)]), big, encoding="text")
    open_and_wait(qtbot, window, SAMPLE)
    window.show()
    reports = []
    window.loader.parse_progress.connect(lambda done, total, elapsed: reports.append((done, total)))
    window.file_ops.open_path(big, ask=False)
    qtbot.waitUntil(lambda: len(reports) >= 1, timeout=20000)
    assert window.progress.label.text().startswith("Parsing many.3dmf:") and window.progress.bar.maximum() == 1000
    worker = window.loader._current
    qtbot.mouseClick(window.progress.cancel_button, Qt.MouseButton.LeftButton)
    assert worker.wait(3000), "the parser stopped within moments of the cancel, long before the file's end"
    assert reports[-1][0] < reports[-1][1]
    QApplication.processEvents()
    assert window.session.doc.path == str(SAMPLE) and not window.loader.busy


# -- saving over a file that another program changed since it was opened --------------------------------------------

def _rewrite_behind_the_editors_back(path) -> bytes:
    """Another program saves the file (a different content, as an editor does: new file renamed over it)."""
    other = read(SAMPLE)
    other.roots.append(new("Box"))
    write(other, path, encoding="text")
    return path.read_bytes()


def test_saving_over_a_file_changed_on_disk_asks_and_cancel_keeps_it(qtbot, window, tmp_path):
    target = tmp_path / "scene.3dmf"
    write(read(SAMPLE), target, encoding="text")
    open_and_wait(qtbot, window, target)
    edit(window)
    theirs = _rewrite_behind_the_editors_back(target)
    asked = []
    window.file_ops.ask_overwrite = lambda name: asked.append(name) or False
    assert window.file_ops.changed_on_disk(target)
    assert not window.file_ops.save()
    assert asked == ["scene.3dmf"]
    assert target.read_bytes() == theirs, "Cancel leaves the other program's file as it is"
    assert window.isWindowModified() and "changed on disk" in window.statusBar().currentMessage()
    # Overwrite: our version replaces theirs, and the next save does not ask again.
    window.file_ops.ask_overwrite = lambda name: asked.append(name) or True
    assert window.file_ops.save()
    assert len(asked) == 2 and read(target).roots[-1].type_name == "Torus"
    assert not window.isWindowModified()
    edit(window)
    assert window.file_ops.save() and len(asked) == 2


def test_saving_an_unchanged_file_does_not_ask(qtbot, window, tmp_path):
    target = tmp_path / "scene.3dmf"
    write(read(SAMPLE), target, encoding="binary")
    open_and_wait(qtbot, window, target)
    window.file_ops.ask_overwrite = lambda name: pytest.fail("unexpected overwrite question")
    for _ in range(2):  # our own save (a new file renamed over the old one) is not a change by someone else
        edit(window)
        assert window.file_ops.save()
    st = target.stat()  # touched only (a second later): the editor cannot tell that apart from a rewrite...
    os.utime(target, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))
    window.file_ops.ask_overwrite = lambda name: True
    assert window.file_ops.changed_on_disk(target)
    edit(window)
    assert window.file_ops.save()
    target.unlink()  # ...while a file that is gone loses nothing when the save recreates it
    edit(window)
    window.file_ops.ask_overwrite = lambda name: pytest.fail("unexpected overwrite question")
    assert window.file_ops.save() and read(target).roots[-1].type_name == "Torus"


def test_the_changed_on_disk_question_is_a_real_dialog(qtbot, window, tmp_path):
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QMessageBox, QPushButton

    from threedmf.editor import file_ops

    target = tmp_path / "scene.3dmf"
    write(read(SAMPLE), target, encoding="text")
    open_and_wait(qtbot, window, target)
    edit(window)
    theirs = _rewrite_behind_the_editors_back(target)
    window.file_ops.ask_overwrite = lambda name: file_ops._default_ask_overwrite(window, name)
    seen = []

    def answer(button: str) -> None:
        box = QApplication.activeModalWidget()
        if not isinstance(box, QMessageBox):  # not shown yet: look again
            QTimer.singleShot(20, lambda: answer(button))
            return
        seen.append((box.objectName(), box.text()))
        if button == "cancel":
            box.button(QMessageBox.StandardButton.Cancel).click()
        else:
            box.findChild(QPushButton, "overwriteButton").click()

    QTimer.singleShot(0, lambda: answer("cancel"))
    assert not window.file_ops.save()
    assert target.read_bytes() == theirs
    QTimer.singleShot(0, lambda: answer("overwrite"))
    assert window.file_ops.save()
    assert read(target).roots[-1].type_name == "Torus"
    assert [name for name, _ in seen] == ["changedOnDiskQuestion"] * 2
    assert "scene.3dmf has been changed on disk" in seen[0][1]


def test_a_change_while_the_file_loads_is_noticed(qtbot, window, tmp_path):
    target = tmp_path / "scene.3dmf"
    write(read(SAMPLE), target, encoding="text")
    release = threading.Event()

    def slow_reader(data, name):
        release.wait(10)
        from threedmf.io import read_bytes

        return read_bytes(data, name)

    window.loader.reader = slow_reader
    with qtbot.waitSignal(window.file_ops.opened, timeout=20000):
        window.file_ops.open_path(target, ask=False)
        _rewrite_behind_the_editors_back(target)  # after the stamp was taken, before the document arrives
        release.set()
    assert window.file_ops.changed_on_disk(target)

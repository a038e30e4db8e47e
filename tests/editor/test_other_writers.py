"""The editor notices other writers: the file watcher's info bar, our own saves, a second window on one file."""
from __future__ import annotations

import os

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QPushButton
from threedmf.io import read, write
from threedmf.model import new
from threedmf.model.commands import Insert
from threedmf.model.document import Document

from tests.conftest import main_window, open_and_wait

pytestmark = pytest.mark.gui
QUIET_MS = 30  # the watcher's debounce in these tests


def make_window(tmp_path, name: str = "settings.ini"):
    win = main_window(tmp_path, ini=tmp_path / name, autosave_dir=tmp_path / "recovery")
    win.file_ops.watcher.set_debounce(QUIET_MS)
    win.errors = []
    win.file_ops.show_error = lambda title, text: win.errors.append((title, text))
    win.file_ops.ask_overwrite = lambda name: pytest.fail("unexpected overwrite question")
    win.file_ops.ask_save = lambda name: "discard"
    return win


@pytest.fixture
def windows(qtbot, tmp_path):
    made = []

    def make(name: str = "settings.ini"):
        win = make_window(tmp_path, name)
        qtbot.addWidget(win)
        made.append(win)
        return win

    yield make
    for win in made:
        win.file_ops.ask_save = lambda name: "discard"
        win.close()


def scene(path, *types: str, encoding: str = "text") -> None:
    write(Document(roots=[new(t) for t in types]), path, encoding=encoding)


def rewrite_atomically(path, *types: str) -> None:
    """What careful programs do: write a new file beside it and rename it over the old one (a new inode)."""
    tmp = path.with_name(path.name + ".other-program-tmp")
    write(Document(roots=[new(t) for t in types]), tmp, encoding="text")
    os.replace(tmp, path)


def rewrite_in_place(path, *types: str) -> None:
    """What simple programs do: truncate the same file and write into it (same inode)."""
    other = path.with_name("other.3dmf")
    write(Document(roots=[new(t) for t in types]), other, encoding="text")
    data = other.read_bytes()
    other.unlink()
    inode = path.stat().st_ino
    with open(path, "r+b") as fh:
        fh.truncate(0)
        fh.write(data)
    assert path.stat().st_ino == inode


def tree_names(window) -> list[str]:
    model = window.object_tree.model
    return [str(model.index(row, 0).data(Qt.ItemDataRole.DisplayRole)) for row in range(model.rowCount())]


def edit(window) -> None:
    window.session.push(Insert((), "roots", len(window.session.doc.roots), new("Cone")))


def bar(window, kind: str):
    return window.info_area.bar(kind)


def settle(qtbot, ms: int = 10 * QUIET_MS) -> None:
    """Let file events arrive and the debounce run out."""
    qtbot.wait(ms)


@pytest.mark.parametrize("rewrite", [rewrite_atomically, rewrite_in_place], ids=["atomic-rename", "in-place"])
def test_another_program_rewrites_the_file_and_reload_shows_its_content(qtbot, windows, tmp_path, rewrite):
    target = tmp_path / "scene.3dmf"
    scene(target, "Box")
    window = windows()
    open_and_wait(qtbot, window, target)
    edit(window)
    rewrite(target, "Torus", "Ellipsoid")
    qtbot.waitUntil(lambda: bar(window, "changedOnDisk") is not None, timeout=5000)
    notice = bar(window, "changedOnDisk")
    assert window.info_area.isVisibleTo(window) and notice.isVisibleTo(window)
    assert notice.text.startswith("scene.3dmf changed on disk")
    assert window.session.doc.roots[-1].type_name == "Cone", "nothing changes before the user chooses"
    assert set(notice.buttons) == {"reloadButton", "keepMineButton", "compareButton"}
    with qtbot.waitSignal(window.file_ops.opened, timeout=10000):
        qtbot.mouseClick(notice.findChild(QPushButton, "reloadButton"), Qt.MouseButton.LeftButton)
    assert [n.type_name for n in window.session.doc.roots] == ["Torus", "Ellipsoid"]
    assert any("Torus" in n for n in tree_names(window)) and len(tree_names(window)) == 2
    assert not window.isWindowModified() and bar(window, "changedOnDisk") is None
    assert not window.info_area.isVisibleTo(window)
    rewrite(target, "Cylinder")  # watched again after the reload (an atomic rename dropped the old inode's watch)
    qtbot.waitUntil(lambda: [n.type_name for n in window.session.doc.roots] == ["Cylinder"], timeout=5000)


@pytest.mark.parametrize("rewrite", [rewrite_atomically, rewrite_in_place], ids=["atomic-rename", "in-place"])
def test_keep_mine_keeps_the_edits_and_save_still_asks(qtbot, windows, tmp_path, rewrite):
    target = tmp_path / "scene.3dmf"
    scene(target, "Box")
    window = windows()
    open_and_wait(qtbot, window, target)
    edit(window)
    rewrite(target, "Torus")
    qtbot.waitUntil(lambda: bar(window, "changedOnDisk") is not None, timeout=5000)
    bar(window, "changedOnDisk").buttons["keepMineButton"].click()
    assert [n.type_name for n in window.session.doc.roots] == ["Box", "Cone"]
    assert window.isWindowModified() and window.session.modified
    assert bar(window, "changedOnDisk") is None
    settle(qtbot)
    assert bar(window, "changedOnDisk") is None, "the same change is not reported twice"
    asked = []
    window.file_ops.ask_overwrite = lambda name: asked.append(name) or True
    assert window.file_ops.save()
    assert asked == ["scene.3dmf"]
    assert [n.type_name for n in read(target).roots] == ["Box", "Cone"]
    settle(qtbot)
    assert window.info_area.bars() == [], "our own save is not a change by someone else"


def test_keep_mine_with_an_unmodified_looking_document_still_marks_it_modified(qtbot, windows, tmp_path):
    target = tmp_path / "scene.3dmf"
    scene(target, "Box")
    window = windows()
    open_and_wait(qtbot, window, target)
    edit(window)
    window.session.undo()  # back to the state on disk, yet the prompt must come (there was history)
    window.session.redo()
    rewrite_atomically(target, "Torus")
    qtbot.waitUntil(lambda: bar(window, "changedOnDisk") is not None, timeout=5000)
    window.disk_prompt.keep_mine()
    window.session.undo()  # undoing to the opened state is still not the file on disk now
    assert window.session.modified and window.isWindowModified()


def test_our_own_saves_trigger_no_prompt(qtbot, windows, tmp_path):
    target = tmp_path / "scene.3dmf"
    scene(target, "Box", encoding="binary")
    window = windows()
    open_and_wait(qtbot, window, target)
    reports = []
    window.file_ops.watcher.changed.connect(reports.append)
    window.file_ops.watcher.deleted.connect(reports.append)
    for _ in range(3):
        edit(window)
        assert window.file_ops.save()
        settle(qtbot)
    assert window.file_ops.save_as(tmp_path / "copy.3dmf", "text")  # Save As: watch the new file, quietly
    edit(window)
    assert window.file_ops.save()
    settle(qtbot)
    assert reports == [] and window.info_area.bars() == []
    assert window.file_ops.watcher.path == os.path.realpath(tmp_path / "copy.3dmf")
    rewrite_atomically(target, "Torus")  # the old file is no longer ours to watch
    settle(qtbot)
    assert reports == []
    rewrite_atomically(tmp_path / "copy.3dmf", "Torus")  # the new one is
    qtbot.waitUntil(lambda: reports == [os.path.realpath(tmp_path / "copy.3dmf")], timeout=5000)


def test_an_unmodified_document_is_reloaded_silently(qtbot, windows, tmp_path):
    target = tmp_path / "scene.3dmf"
    scene(target, "Box")
    window = windows()
    open_and_wait(qtbot, window, target)
    with qtbot.waitSignal(window.file_ops.opened, timeout=10000):
        rewrite_atomically(target, "Torus", "Cone")
    assert [n.type_name for n in window.session.doc.roots] == ["Torus", "Cone"] and len(tree_names(window)) == 2
    assert window.info_area.bars() == []
    assert not window.isWindowModified()


def test_a_burst_of_events_gives_one_prompt(qtbot, windows, tmp_path):
    target = tmp_path / "scene.3dmf"
    scene(target, "Box")
    window = windows()
    window.file_ops.watcher.set_debounce(600)  # wide: a loaded machine may pause between the writes below
    open_and_wait(qtbot, window, target)
    edit(window)
    reports = []
    window.file_ops.watcher.changed.connect(reports.append)
    for i in range(5):  # one program saving several times in quick succession
        rewrite_atomically(target, "Torus", *["Box"] * i)
        qtbot.wait(20)
    qtbot.waitUntil(lambda: bool(reports), timeout=5000)
    settle(qtbot, 1200)
    assert len(reports) == 1


def test_compare_lists_what_differs(qtbot, windows, tmp_path):
    target = tmp_path / "scene.3dmf"
    scene(target, "Box", "Torus")
    window = windows()
    open_and_wait(qtbot, window, target)
    edit(window)  # yours: Box Torus Cone
    rewrite_atomically(target, "Box", "Ellipsoid")  # theirs: Box Ellipsoid
    qtbot.waitUntil(lambda: bar(window, "changedOnDisk") is not None, timeout=5000)
    with qtbot.waitSignal(window.disk_prompt.compared, timeout=10000) as got:
        bar(window, "changedOnDisk").buttons["compareButton"].click()
    dialog = got.args[0]
    assert dialog.objectName() == "compareWithDiskDialog" and dialog.isVisible() and not dialog.isModal()
    lines = dialog.lines()
    assert lines[0].startswith("First difference: ")
    assert "Top-level objects: 3 in yours, 2 on disk" in lines
    assert "/1: Torus in yours, Ellipsoid on disk" in lines and "/2 Cone: only in yours" in lines
    assert "/0 Box: differs" not in " ".join(lines)
    assert bar(window, "changedOnDisk") is not None, "comparing is not a choice: the bar stays"
    dialog.findChild(QPushButton, "keepMineButton").click()
    assert bar(window, "changedOnDisk") is None and window.session.modified
    assert [n.type_name for n in window.session.doc.roots] == ["Box", "Torus", "Cone"]


def test_differences_of_equal_models_say_so():
    from threedmf.editor.watcher import differences

    doc = Document(roots=[new("Box")])
    assert differences(doc, Document(roots=[new("Box")]))[0].startswith("No difference in the model")
    many = differences(Document(roots=[new("Box")] * 30), Document(roots=[new("Torus")] * 30), limit=5)
    assert len(many) == 1 + 5 + 1 and many[-1] == "…and 25 more top-level object(s)"


def test_a_deleted_file_is_reported_and_the_document_kept(qtbot, windows, tmp_path):
    target = tmp_path / "scene.3dmf"
    scene(target, "Box", "Torus")
    window = windows()
    open_and_wait(qtbot, window, target)
    assert not window.isWindowModified()
    target.unlink()
    qtbot.waitUntil(lambda: bar(window, "deletedOnDisk") is not None, timeout=5000)
    assert "deleted or moved away" in bar(window, "deletedOnDisk").text
    assert "deleted on disk" in window.statusBar().currentMessage()
    assert [n.type_name for n in window.session.doc.roots] == ["Box", "Torus"]
    assert window.isWindowModified(), "closing must ask: nothing on disk holds this document any more"
    bar(window, "deletedOnDisk").buttons["saveButton"].click()  # Save writes it again, without asking
    assert [n.type_name for n in read(target).roots] == ["Box", "Torus"]
    assert window.info_area.bars() == [] and not window.isWindowModified()


def test_a_change_while_the_file_loads_is_prompted_after_it_opens(qtbot, windows, tmp_path):
    import threading

    target = tmp_path / "scene.3dmf"
    scene(target, "Box")
    window = windows()
    release = threading.Event()

    def slow_reader(data, name):
        release.wait(10)
        from threedmf.io import read_bytes

        return read_bytes(data, name)

    window.loader.reader = slow_reader
    with qtbot.waitSignal(window.file_ops.opened, timeout=20000):
        window.file_ops.open_path(target, ask=False)
        rewrite_in_place(target, "Torus")
        release.set()
    window.loader.reader = __import__("threedmf.editor.loader", fromlist=["_default_reader"])._default_reader
    # unmodified: the newer file is read again by itself
    qtbot.waitUntil(lambda: [n.type_name for n in window.session.doc.roots] == ["Torus"], timeout=5000)


# -- two editors on one file -------------------------------------------------------------------------------
def test_a_second_window_on_the_same_file_is_told_and_the_first_sees_its_save(qtbot, windows, tmp_path):
    target = tmp_path / "scene.3dmf"
    scene(target, "Box")
    link = tmp_path / "link.3dmf"
    link.symlink_to(target)
    first, second = windows("one.ini"), windows("two.ini")
    open_and_wait(qtbot, first, link)
    assert first.info_area.bars() == []
    with qtbot.waitSignal(second.file_ops.also_open, timeout=5000) as told:
        open_and_wait(qtbot, second, target)  # another spelling of the same file
    text = told.args[0]
    assert text.startswith(f"scene.3dmf is also open in another 3DMF Studio window (pid {os.getpid()}")
    assert bar(second, "alsoOpen").text == text and second.info_area.isVisibleTo(second)
    assert second.session.doc.path == str(target), "opening is still allowed"
    # Both edit; the second saves: the first is told at once instead of overwriting it silently later.
    edit(first)
    second.session.push(Insert((), "roots", 1, new("Torus")))
    assert second.file_ops.save()
    qtbot.waitUntil(lambda: bar(first, "changedOnDisk") is not None, timeout=5000)
    asked = []
    first.file_ops.ask_overwrite = lambda name: asked.append(name) or False
    assert not first.file_ops.save() and asked == ["link.3dmf"]
    assert [n.type_name for n in read(target).roots] == ["Box", "Torus"]
    # Once the first window is closed, a third one is not told about it any more.
    first.close()
    third = windows("three.ini")
    reports = []
    third.file_ops.also_open.connect(reports.append)
    open_and_wait(qtbot, third, target)
    assert len(reports) == 1 and "pid" in reports[0]  # the second window still has it open
    second.close()
    open_and_wait(qtbot, third, tmp_path / "link.3dmf")
    assert len(reports) == 1
    records = list((tmp_path / "open-files").iterdir())
    assert len(records) == 1 and third.file_ops.open_records.token in records[0].name


def test_a_file_deleted_then_written_again_by_another_program_is_noticed(qtbot, windows, tmp_path):
    target = tmp_path / "scene.3dmf"
    scene(target, "Box")
    window = windows()
    open_and_wait(qtbot, window, target)
    target.unlink()
    qtbot.waitUntil(lambda: bar(window, "deletedOnDisk") is not None, timeout=5000)
    assert window.file_ops.watcher.path == os.path.realpath(target)
    scene(target, "Torus")  # only the folder's watch can see this: the file's watch went with the old file
    qtbot.waitUntil(lambda: bar(window, "changedOnDisk") is not None, timeout=5000)
    assert bar(window, "deletedOnDisk") is None
    with qtbot.waitSignal(window.file_ops.opened, timeout=10000):
        bar(window, "changedOnDisk").buttons["reloadButton"].click()
    assert [n.type_name for n in window.session.doc.roots] == ["Torus"]


def test_a_file_caught_half_written_is_no_error_box_and_is_read_when_complete(qtbot, windows, tmp_path):
    target = tmp_path / "scene.3dmf"
    scene(target, "Box")
    window = windows()
    open_and_wait(qtbot, window, target)
    with qtbot.waitSignal(window.file_ops.reload_failed, timeout=10000):
        target.write_bytes(b"3DMetafile ( 1 6 Normal toc> )\nBox ( 1 2 ")  # another program, not done yet
    assert window.errors == [], "a reload the user did not ask for shows no error box"
    assert "cannot be read now" in bar(window, "changedOnDisk").text
    assert [n.type_name for n in window.session.doc.roots] == ["Box"]
    with qtbot.waitSignal(window.file_ops.opened, timeout=10000):
        rewrite_in_place(target, "Torus")  # ...and now it is
    assert [n.type_name for n in window.session.doc.roots] == ["Torus"] and window.info_area.bars() == []

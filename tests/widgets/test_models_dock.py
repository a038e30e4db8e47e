"""The Models dock: a bank file's models as the game numbers them, with thumbnails made in the background."""
from __future__ import annotations

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")

from threedmf.io import read  # noqa: E402
from threedmf.model import new  # noqa: E402
from threedmf.model.commands import Insert  # noqa: E402
from threedmf.model.document import Document  # noqa: E402
from threedmf.model.targets import models  # noqa: E402

pytestmark = pytest.mark.gui
BANK = "jorio_Bugdom__AntHill_Models.3dmf"


def _session(doc):
    from threedmf.editor.session import Session

    return Session(doc)


def _dock(qtbot, session, tmp_path, **kw):
    from threedmf.widgets.models_dock import ModelsDock

    dock = ModelsDock(session, cache_dir=tmp_path / "cache", size=48, **kw)
    qtbot.addWidget(dock)
    return dock


def _wait_for_pictures(qtbot, dock) -> None:
    qtbot.waitUntil(lambda: dock.models and dock.pending() == 0, timeout=20000)


def synthetic_bank(n: int = 3) -> Document:
    """One outer group of ``n`` models (boxes and cones), as a game's *_Models file is laid out."""
    return Document(roots=[new("DisplayGroup", members=[
        new("DisplayGroup", members=[new("Box") if i % 2 == 0 else new("Cone")]) for i in range(n)])])


def test_a_bugdom_bank_lists_the_games_models_with_pictures(qtbot, tmp_path, corpus_dir):
    path = corpus_dir / BANK
    if not path.exists():
        pytest.skip(f"{BANK} is not in the corpus")
    doc = read(path)
    dock = _dock(qtbot, _session(doc), tmp_path)
    expected = models(doc)
    assert len(expected) == 7 and dock.list.count() == len(expected)
    assert [dock.list.item(r).text().split()[0] for r in range(dock.list.count())] == [str(m.index) for m in expected]
    assert f"{expected[0].triangles:,} triangles" in dock.list.item(0).text()
    _wait_for_pictures(qtbot, dock)
    image = dock.thumbnail(0)
    assert image.width() == 48 and image.height() == 48
    assert len({image.pixel(x, y) for x in range(0, 48, 4) for y in range(0, 48, 4)}) > 3  # a model, not a blank
    assert not dock.list.item(0).icon().isNull()


def test_thumbnails_are_cached_on_disk_by_file_stamp(qtbot, tmp_path):
    from threedmf.widgets import models_dock

    stamp = "bank.3dmf@1"
    dock = _dock(qtbot, _session(synthetic_bank()), tmp_path, stamp=lambda: stamp)
    _wait_for_pictures(qtbot, dock)
    files = sorted((tmp_path / "cache").glob("*.png"))
    assert len(files) == 3
    models_dock._MEMORY.clear()  # a new run: only the disk cache is left
    again = _dock(qtbot, _session(synthetic_bank()), tmp_path, stamp=lambda: stamp)
    assert again.pending() == 0 and again._task is None  # shown from the disk, nothing rendered
    assert again.thumbnail(1).size() == dock.thumbnail(1).size()


def test_a_file_that_is_no_bank_says_so_and_an_edit_relists(qtbot, tmp_path):
    session = _session(Document(roots=[new("Box")]))
    dock = _dock(qtbot, session, tmp_path)
    assert dock.models == [] and dock.list.count() == 0 and not dock.note.isHidden()
    with qtbot.waitSignal(dock.available, timeout=5000):
        session.set_document(synthetic_bank(2))
    assert dock.list.count() == 2
    session.push(Insert(("0",), "members", 2, new("DisplayGroup", members=[new("Box")])))
    qtbot.waitUntil(lambda: dock.list.count() == 3, timeout=5000)
    _wait_for_pictures(qtbot, dock)


def test_click_selects_and_double_click_isolates_the_model(qtbot, tmp_path):
    from PySide6.QtCore import Qt

    session = _session(synthetic_bank(3))
    dock = _dock(qtbot, session, tmp_path)
    dock.show()
    rect = dock.list.visualItemRect(dock.list.item(1))
    qtbot.mouseClick(dock.list.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert session.selection.paths == (("0", "m1"),)
    with qtbot.waitSignal(dock.isolated, timeout=2000):
        qtbot.mouseDClick(dock.list.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert session.hidden == {("0", "m0"), ("0", "m2")}
    assert session.is_hidden(("0", "m2", "m0")) and not session.is_hidden(("0", "m1", "m0"))


def test_one_group_of_assorted_objects_is_a_scene_not_a_bank():
    from threedmf.widgets.models_dock import bank_models

    scene = Document(roots=[new("DisplayGroup", members=[new("Box"), new("Cone"), new("DisplayGroup", members=[new("Box")])])])
    assert bank_models(scene) == []
    assert bank_models(Document(roots=[new("DisplayGroup", members=[new("Box")])])) == []  # one model: no bank
    mixed = synthetic_bank(3)
    mixed.roots[0].members.append(new("TriMesh"))  # a bare TriMesh among the groups (as in Nanosaur banks)
    assert bank_models(mixed) == models(mixed) and len(models(mixed)) == 3  # numbered exactly as the game does

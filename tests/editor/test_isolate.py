"""Isolate (I), Hide (H) and Show All (Alt+H): what the 3D view draws changes, the document never does."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from PySide6.QtGui import QKeySequence  # noqa: E402
from threedmf.io import write, write_bytes  # noqa: E402
from threedmf.model import new  # noqa: E402
from threedmf.model.document import Document  # noqa: E402

from tests.conftest import main_window, open_and_wait  # noqa: E402

pytestmark = pytest.mark.gui


def bank(n: int = 3) -> Document:
    """A *_Models-style bank: one outer group of ``n`` models, each a Box moved 3 units along x from the last."""
    return Document(roots=[new("DisplayGroup", members=[
        new("DisplayGroup", members=[new("Translate", translate=(3.0 * i, 0.0, 0.0)), new("Box")]) for i in range(n)])])


@pytest.fixture
def window(qtbot, tmp_path):
    path = tmp_path / "bank.3dmf"
    write(bank(), path)
    win = main_window(tmp_path)
    win.file_ops.ask_save = lambda name: "discard"
    win.resize(1000, 700)
    win.show()
    qtbot.waitExposed(win)
    open_and_wait(qtbot, win, path)
    win.scene_view.wait_build(20)
    win.scene_view.render_now()
    win.file_path = path
    yield win
    win.close()
    win.deleteLater()


def drawn(win) -> set[tuple]:
    """The item paths the view's actors draw, after the pending visibility update is applied."""
    win.scene_view.render_now()
    return {tuple(p) for b in win.scene_view.builder.built for p in b.paths}


def model_of(path: tuple) -> tuple:
    return tuple(path[:2])


def test_isolate_draws_only_the_selection_and_frames_it(window):
    window.session.select([("0", "m2")])
    window.actions_by_name["isolate"].trigger()
    assert {model_of(p) for p in drawn(window)} == {("0", "m2")}
    view = window.scene_view
    centre = view.world_to_widget((6.5, 0.5, 0.5))  # the last box's centre (a Box spans 0..1, moved 6 along x)
    assert abs(centre.x() - view.width() / 2) < view.width() * 0.1
    assert abs(centre.y() - view.height() / 2) < view.height() * 0.15
    image = view.grab_array()
    assert (np.abs(image.astype(int) - image[0, 0].astype(int)).sum(axis=2) > 30).mean() > 0.05  # the box fills the frame


def test_hide_then_show_all_and_the_file_never_changes(window, tmp_path):
    before = window.file_path.read_bytes()
    everything = drawn(window)
    assert {model_of(p) for p in everything} == {("0", "m0"), ("0", "m1"), ("0", "m2")}
    window.session.select([("0", "m0")])
    window.actions_by_name["hide"].trigger()
    assert {model_of(p) for p in drawn(window)} == {("0", "m1"), ("0", "m2")}
    window.session.select([("0", "m2")])
    window.actions_by_name["isolate"].trigger()
    assert {model_of(p) for p in drawn(window)} == {("0", "m2")}
    assert window.session.is_hidden(("0", "m1", "m1"))
    window.actions_by_name["show_all"].trigger()
    assert drawn(window) == everything and window.session.hidden == set() and window.session.isolated is None
    # view only: no undo step, not modified, and saving writes the same bytes
    window.session.select([("0", "m1")])
    window.actions_by_name["isolate"].trigger()
    assert window.session.undo_stack.count() == 0 and not window.session.modified
    assert write_bytes(window.session.doc) == before
    out = tmp_path / "saved.3dmf"
    assert window.file_ops.save_as(out)
    assert out.read_bytes() == before


def test_the_view_menu_has_the_shortcuts(window):
    keys = {name: window.actions_by_name[name].shortcut() for name in ("isolate", "hide", "show_all")}
    assert keys == {"isolate": QKeySequence("I"), "hide": QKeySequence("H"), "show_all": QKeySequence("Alt+H")}
    view_menu = window.menuBar().findChild(type(window.menuBar().actions()[0].menu()), "viewMenu")
    assert {window.actions_by_name[n] for n in keys} <= set(view_menu.actions())


def test_the_models_dock_shows_for_a_bank_and_double_click_isolates(window, qtbot):
    dock = window.dock("modelsDock")
    assert dock is not None and dock.isVisible()
    assert window.models_dock.list.count() == 3
    item = window.models_dock.list.item(2)
    window.models_dock._double_clicked(item)
    assert {model_of(p) for p in drawn(window)} == {("0", "m2")}
    assert window.session.selection.paths == (("0", "m2"),)

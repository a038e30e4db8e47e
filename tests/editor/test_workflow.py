"""A modder's session in the real window: find a part in the tree or the view, recolour it, undo, edit the tree, save.

Every step goes through the widgets a user touches (tree rows clicked, the 3D
view clicked, the property panel's colour editor, the Edit menu's actions)
and is checked in the model, in the tree and in the rendered pixels.
"""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from PySide6.QtCore import Qt
from PySide6.QtGui import QColor

from tests.conftest import main_window, open_and_wait
from threedmf.io import read

pytestmark = pytest.mark.gui
POLYGON = "jwwalker_Quesa__Polygon.3dmf"  # one white Polygon: AttributeSet with DiffuseColor (1 1 1)


@pytest.fixture
def window(qtbot, tmp_path, corpus_dir):
    win = main_window(tmp_path)
    win.file_ops.show_error = lambda title, text: pytest.fail(f"unexpected error box: {text}")
    win.resize(1200, 800)
    win.show()
    qtbot.waitExposed(win)
    open_and_wait(qtbot, win, corpus_dir / POLYGON)
    yield win
    win.file_ops.ask_save = lambda name: "discard"
    win.close()
    win.deleteLater()


def polygon_centre(win):
    doc = win.session.doc
    return win.scene_view.world_to_widget(np.asarray(doc.node_at("0")["vertices"], float).mean(axis=0))


def pixel(win, point):
    win.scene_view.render_now()
    return np.array(win.scene_view.pixel_at(point.x(), point.y()), int)


def click_row(qtbot, win, path):
    tree = win.object_tree
    index = tree.index_of(path)
    tree.view.scrollTo(index)
    rect = tree.view.visualRect(index)
    qtbot.mouseClick(tree.view.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())


def diffuse_path(doc):
    return next(p for p, n in doc.walk() if n.type_name == "DiffuseColor")


def test_tree_click_highlights_in_the_view_and_a_view_click_selects_in_the_tree(qtbot, window):
    centre = polygon_centre(window)
    before = window.scene_view.grab_array()
    click_row(qtbot, window, ("0",))
    assert window.session.selection.paths == (("0",),)
    assert window.scene_view.highlight.actors, "the polygon is highlighted"
    window.scene_view.render_now()
    changed = np.any(window.scene_view.grab_array() != before, axis=2)
    assert changed.sum() > 50, "highlight pixels drawn"

    click_row(qtbot, window, diffuse_path(window.session.doc))  # select something else first
    assert window.session.selection.paths != (("0",),)
    qtbot.mouseClick(window.scene_view.plotter, Qt.MouseButton.LeftButton, pos=centre)
    assert window.session.selection.paths == (("0",),)
    assert window.object_tree.selected_paths() == [("0",)], "the tree follows a click in the view"


def test_recolour_in_the_property_panel_then_undo_and_redo_restore_model_and_pixels(qtbot, window):
    centre = polygon_centre(window)
    white = pixel(window, centre)
    assert white.min() > 60, "the white polygon is drawn where we look"
    path = diffuse_path(window.session.doc)
    click_row(qtbot, window, path)
    editor = window.property_panel.editors["diffuseColor"]
    editor.apply_color(QColor(255, 0, 0))
    editor.end_gesture()
    assert window.session.doc.node_at(path)["diffuseColor"] == pytest.approx((1.0, 0.0, 0.0))
    red = pixel(window, centre)
    assert red[0] > 60 and red[1] < 30 and red[2] < 30, red
    assert window.isWindowModified()

    window.actions_by_name["undo"].trigger()
    assert window.session.doc.node_at(path)["diffuseColor"] == pytest.approx((1.0, 1.0, 1.0))
    assert np.abs(pixel(window, centre) - white).max() <= 2 and not window.isWindowModified()
    window.actions_by_name["redo"].trigger()
    assert np.abs(pixel(window, centre) - red).max() <= 2


def test_tree_edits_through_the_edit_menu_and_save_in_both_encodings(qtbot, window, tmp_path):
    doc = window.session.doc
    before = read(doc.path)
    click_row(qtbot, window, ("0",))
    window.actions_by_name["duplicate"].trigger()
    assert len(window.session.doc.roots) == 2
    window.actions_by_name["copy"].trigger()
    window.actions_by_name["paste"].trigger()
    assert len(window.session.doc.roots) == 3
    window.session.select([("2",)])
    window.actions_by_name["delete"].trigger()
    assert len(window.session.doc.roots) == 2
    assert window.object_tree.model.rowCount() == 2, "the tree shows the edits"
    for _ in range(3):
        window.actions_by_name["undo"].trigger()
    assert window.session.doc == before, "undo brings back the file's model"
    window.actions_by_name["redo"].trigger()
    for encoding, byteorder in (("text", "big"), ("binary", "little")):
        out = tmp_path / f"copy-{encoding}.3dmf"
        assert window.file_ops.save_as(out, encoding, byteorder)
        again = read(out)
        assert again == window.session.doc and again.encoding == encoding and again.byteorder == byteorder
    assert not window.isWindowModified()

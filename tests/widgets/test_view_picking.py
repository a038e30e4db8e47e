"""Picking in the real 3D view with real mouse events: the file's PickIDStyle and PickPartsStyle, the toolbar's
forced modes and pick-ID filter, DoNotPick groups, hover preselection, box selection, the hit list and the
property panel's picked row."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QPoint, Qt

from tests.conftest import main_window, open_and_wait
from threedmf.io import read_bytes
from threedmf.widgets.view_picking import PRESELECT, SELECTED_PART

pytestmark = pytest.mark.gui

# An orthographic camera looking down -z over x in [-2, 2], y in [-1.25, 1.25]; a TriMesh square on the left
# (pick ID 7, faces reported), a Box on the right (pick ID 9), and in front of the square a big triangle in a
# DoNotPick group (drawn, never hit).
SCENE = b"""3DMetafile ( 1 6 Normal toc> )
Container ( ViewHints ( )
  Container ( OrthographicCamera ( -2 1.25 2 -1.25 ) CameraPlacement ( 0 0 10  0 0 0  0 1 0 ) CameraRange ( 1 100 ) ) )
PickIDStyle ( 7 )
PickPartsStyle ( Face )
TriMesh ( 2 0 0 0 4 0  0 1 2  0 2 3  -1.8 -0.8 0  -0.2 -0.8 0  -0.2 0.8 0  -1.8 0.8 0  -1.8 -0.8 0 -0.2 0.8 0 False )
PickIDStyle ( 9 )
Box ( 1 0 0  0 1 0  0 0 1  0.5 -0.5 1 )
BeginGroup ( DisplayGroup ( ) DisplayGroupState ( DoNotPick ) )
  Container ( Triangle ( -1.9 -0.9 3  -0.1 -0.9 3  -1 0.2 3 ) Container ( AttributeSet ( ) Transparency ( 0.8 0.8 0.8 ) ) )
EndGroup ( )
"""
MESH, BOX = ("3",), ("5",)


@pytest.fixture
def view(qtbot):
    from threedmf.editor.session import Session
    from threedmf.widgets.scene_view import SceneView

    view = SceneView(Session(read_bytes(SCENE)))
    qtbot.addWidget(view)
    view.resize(820, 560)
    view.show()
    qtbot.waitExposed(view)
    view.render_now()
    yield view
    view.shutdown()


def at(view, x, y, z=0.0) -> QPoint:
    return view.world_to_widget((x, y, z))


def click(qtbot, view, point, modifiers=Qt.KeyboardModifier.NoModifier):
    qtbot.mouseClick(view.plotter, Qt.MouseButton.LeftButton, modifiers, pos=point)


def test_a_click_through_a_do_not_pick_triangle_reports_the_files_face(qtbot, view):
    found = []
    view.picking.hits_changed.connect(lambda hits, where: found.append(hits))
    before = view.grab_array()
    click(qtbot, view, at(view, -1.4, 0.4))  # above the square's diagonal: face 1, behind the DoNotPick triangle
    hits = found[-1]
    assert [(h.path, h.pick_id, h.part, h.index, h.vertices) for h in hits] == [(MESH, 7, "face", 1, (0, 2, 3))]
    part = view.session.selection.part
    assert view.session.selection.paths == (MESH,) and (part.kind, part.index) == ("face", 1)
    view.render_now()
    after = view.grab_array()
    magenta = np.all(np.abs(after.astype(int) - np.array(SELECTED_PART) * 255) < 60, axis=2)
    assert magenta.sum() > 30 and not np.all(np.abs(before.astype(int) - np.array(SELECTED_PART) * 255) < 60, axis=2).any()


def test_forced_modes_and_the_pick_id_filter_from_the_toolbar(qtbot, view):
    view.picking.mode_box.setCurrentIndex(view.picking.mode_box.findData("vertex"))
    click(qtbot, view, at(view, -0.25, 0.75))
    assert view.session.selection.part.kind == "vertex" and view.session.selection.part.index == 2
    view.picking.mode_box.setCurrentIndex(view.picking.mode_box.findData("face"))
    click(qtbot, view, at(view, 1.0, 0.0, 2.0))  # the Box's front face, forced
    assert view.session.selection.paths == (BOX,) and view.session.selection.part.index == 2
    view.picking.mode_box.setCurrentIndex(view.picking.mode_box.findData("file"))
    click(qtbot, view, at(view, 1.0, 0.0, 2.0))
    assert view.session.selection.part is None, "the file asks for faces, but a Box is not a mesh"

    view.picking.id_box.setValue(9)
    click(qtbot, view, at(view, -1.4, 0.4))
    assert view.session.selection.paths == (), "pick ID 7 is filtered out: the click hit nothing"
    click(qtbot, view, at(view, 1.0, 0.0, 2.0))
    assert view.session.selection.paths == (BOX,)
    assert view.pick(at(view, -1.4, 0.4).x(), at(view, -1.4, 0.4).y(), pick_id=7)[0].path == MESH


def test_ctrl_click_toggles_parts_and_shift_click_adds_them(qtbot, view):
    click(qtbot, view, at(view, -1.4, 0.4))
    click(qtbot, view, at(view, -0.6, -0.4), Qt.KeyboardModifier.ControlModifier)  # below the diagonal: face 0
    assert sorted(p.index for p in view.session.selection.parts) == [0, 1]
    assert len(view.picking._part_actors) == 4, "both faces drawn (fill and outline each)"
    click(qtbot, view, at(view, -1.4, 0.4), Qt.KeyboardModifier.ControlModifier)
    assert [p.index for p in view.session.selection.parts] == [0] and view.session.selection.paths == (MESH,)
    click(qtbot, view, at(view, -1.4, 0.4), Qt.KeyboardModifier.ShiftModifier)
    click(qtbot, view, at(view, -1.4, 0.4), Qt.KeyboardModifier.ShiftModifier)
    assert sorted(p.index for p in view.session.selection.parts) == [0, 1], "shift adds once"


def test_hovering_preselects_with_its_own_colour(qtbot, view):
    before = view.grab_array()
    qtbot.mouseMove(view.plotter, at(view, 1.0, 0.0, 2.0))
    qtbot.waitUntil(lambda: view.picking.hovered is not None, timeout=3000)
    assert view.picking.hovered.path == BOX and view.session.selection.paths == (), "hover does not select"
    view.render_now()
    cyan = np.all(np.abs(view.grab_array().astype(int) - np.array(PRESELECT) * 255) < 50, axis=2)
    assert cyan.sum() > 20 and not np.all(np.abs(before.astype(int) - np.array(PRESELECT) * 255) < 50, axis=2).any()
    qtbot.mouseMove(view.plotter, QPoint(3, 3))
    qtbot.waitUntil(lambda: view.picking.hovered is None, timeout=3000)


def test_box_selection_of_objects_and_of_faces(qtbot, view):
    def drag(a: QPoint, b: QPoint):
        view.picking.box_action.trigger()
        qtbot.mousePress(view.plotter, Qt.MouseButton.LeftButton, pos=a)
        qtbot.mouseMove(view.plotter, b)
        qtbot.mouseRelease(view.plotter, Qt.MouseButton.LeftButton, pos=b)

    camera = view.renderer.GetActiveCamera().GetPosition()
    drag(QPoint(2, 2), QPoint(view.plotter.width() - 3, view.plotter.height() - 3))
    assert set(view.session.selection.paths) == {MESH, BOX}, "everything pickable; not the DoNotPick triangle"
    assert view.renderer.GetActiveCamera().GetPosition() == camera, "a box drag does not rotate the camera"
    assert not view.picking.box_select, "box selection is one drag"
    view.picking.set_mode("face")
    drag(at(view, -1.9, 0.9), at(view, -0.1, -0.9))
    parts = view.session.selection.parts
    assert view.session.selection.paths == (MESH,) and sorted(p.index for p in parts) == [0, 1]


@pytest.fixture
def window(qtbot, tmp_path):
    path = tmp_path / "scene.3dmf"
    path.write_bytes(SCENE)
    win = main_window(tmp_path)
    win.resize(1300, 850)
    win.show()
    qtbot.waitExposed(win)
    open_and_wait(qtbot, win, path)
    yield win
    win.file_ops.ask_save = lambda name: "discard"
    win.close()


def test_the_hit_list_dock_and_the_property_panel_follow_a_click(qtbot, window):
    view = window.scene_view
    view.render_now()
    view.picking.set_mode("face")
    point = at(view, 1.2, 0.3, 2.0)  # the Box's front face, the TriMesh is not behind it
    click(qtbot, view, point)
    hits = window.hit_list
    assert [h.path for h in hits.hits] == [BOX] and hits.model.index(0, 3).data() == "face"
    # the square under a click, then choosing a row of the list selects that hit
    click(qtbot, view, at(view, -1.4, 0.4))
    assert window.property_panel.editors["triangles"].table.selectionModel().selectedRows()[0].row() == 1
    assert "Picked face 1" in window.property_panel.picked_label.text()
    window.session.select([])
    hits.choose(0)
    assert window.session.selection.paths == (MESH,) and window.session.selection.part.index == 1
    assert window.dock("hitList") is not None
    assert window.console.execute("len(pick(%d, %d))" % (point.x(), point.y())).strip() == "1"

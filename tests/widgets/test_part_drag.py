"""Part editing and measuring in the real 3D view with real mouse events: dragging picked vertices (one merged
undo step), Delete on picked faces of a TriMesh and a Mesh, and Measure (M) with its status bar text."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from PySide6.QtCore import Qt

from threedmf.io import read_bytes, write_bytes
from threedmf.model import first_difference
from threedmf.model.validate import validate

pytestmark = pytest.mark.gui

# Orthographic camera down -z over x in [-2, 2], y in [-1.25, 1.25]: a TriMesh square (with per-triangle colours)
# on the left, a Mesh on the right (a square face with a hole, and a triangle, with a face set list).
SCENE = b"""3DMetafile ( 1 6 Normal toc> )
Container ( ViewHints ( )
  Container ( OrthographicCamera ( -2 1.25 2 -1.25 ) CameraPlacement ( 0 0 10  0 0 0  0 1 0 ) CameraRange ( 1 100 ) ) )
Container ( TriMesh ( 2 1 0 0 4 0  0 1 2  0 2 3  -1.8 -0.8 0  -0.2 -0.8 0  -0.2 0.8 0  -1.8 0.8 0  -1.8 -0.8 0 -0.2 0.8 0 False )
  AttributeArray ( 5 0 0 0 0  1 0 0  0 1 0 ) )
Container ( Mesh ( 11  0.2 -0.8 0  1.4 -0.8 0  1.4 0.4 0  0.2 0.4 0  0.5 -0.5 0  1.1 -0.5 0  1.1 0.1 0  0.5 0.1 0
                       1.5 -0.8 0  1.9 -0.8 0  1.7 0.8 0
                   2 1   4 0 1 2 3  -4 7 6 5 4  3 8 9 10 )
  Container ( FaceAttributeSetList ( 2 Include 1 1 ) Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) ) )
"""
TRIMESH, MESH = ("1",), ("2",)


@pytest.fixture
def window(qtbot):
    """The real view in a main window of its own (a status bar), with the editor's Edit actions on its session."""
    from PySide6.QtWidgets import QMainWindow

    from threedmf.editor.edit_actions import EditActions
    from threedmf.editor.session import Session
    from threedmf.widgets.scene_view import SceneView

    session = Session(read_bytes(SCENE))
    win = QMainWindow()
    view = SceneView(session)
    win.setCentralWidget(view)
    win.scene_view, win.session, win.edit = view, session, EditActions(session, win)
    qtbot.addWidget(win)
    win.resize(820, 600)
    win.show()
    qtbot.waitExposed(win)
    view.render_now()
    yield win
    view.shutdown()


def _click(qtbot, view, point, modifiers=Qt.KeyboardModifier.NoModifier):
    qtbot.mouseClick(view.plotter, Qt.MouseButton.LeftButton, modifiers, pos=point)


def test_dragging_picked_vertices_moves_them_together_in_one_undo_step(qtbot, window):
    view, session = window.scene_view, window.session
    view.picking.set_mode("vertex")
    _click(qtbot, view, view.world_to_widget((-0.22, 0.78, 0)))  # just inside the corner: the vertex is in reach
    _click(qtbot, view, view.world_to_widget((-0.22, -0.78, 0)), Qt.KeyboardModifier.ShiftModifier)
    assert sorted(p.index for p in session.selection.parts if p.kind == "vertex") == [1, 2]
    steps = len(session.history.done)
    start = view.world_to_widget((-0.22, 0.78, 0))
    qtbot.mousePress(view.plotter, Qt.MouseButton.LeftButton, pos=start)
    for k in (1, 2, 3):
        qtbot.mouseMove(view.plotter, view.world_to_widget((-0.2 + 0.1 * k, 0.8 - 0.05 * k, 0)))
        qtbot.wait(5)
    end = view.world_to_widget((0.1, 0.65, 0))
    qtbot.mouseRelease(view.plotter, Qt.MouseButton.LeftButton, pos=end)
    assert view.part_drag.steps >= 2 and len(session.history.done) == steps + 1, "one merged step per drag"
    points = session.doc.node_at(TRIMESH)["points"]
    step = np.asarray(points[2]) - (-0.2, 0.8, 0)
    assert np.allclose(step, (0.3, -0.15, 0), atol=0.02), "the grabbed vertex follows the mouse in the view plane"
    assert np.allclose(np.asarray(points[1]) - (-0.2, -0.8, 0), step), "every picked vertex moves together"
    mesh = session.doc.node_at(TRIMESH)
    assert np.allclose(mesh["bBoxMax"], np.asarray(points).max(axis=0)), "the stored box stays true"
    view.render_now()
    drawn = [i for i in view.builder.scene.items if i.path == TRIMESH][0]
    assert drawn.points[:, 0].max() == pytest.approx(float(points[2][0]), abs=1e-6), "the view shows it"
    marker = view.picking._part_actors[0].GetMapper().GetInput().GetBounds()
    assert marker[1] == pytest.approx(float(points[2][0]), abs=1e-3) or marker[1] == pytest.approx(float(points[1][0]),
                                                                                                   abs=1e-3)
    session.undo()
    assert first_difference(session.doc, read_bytes(SCENE)) is None
    view.render_now()
    qtbot.mousePress(view.plotter, Qt.MouseButton.LeftButton, pos=start)  # a drag cancelled with Escape
    qtbot.mouseMove(view.plotter, view.world_to_widget((0.3, 0.3, 0)))
    assert view.part_drag.dragging and session.doc.node_at(TRIMESH)["points"][2][0] > 0
    qtbot.keyPress(view.plotter, Qt.Key.Key_Escape)
    qtbot.mouseRelease(view.plotter, Qt.MouseButton.LeftButton, pos=view.world_to_widget((0.3, 0.3, 0)))
    assert not view.part_drag.dragging and first_difference(session.doc, read_bytes(SCENE)) is None


def test_delete_removes_picked_faces_of_a_trimesh_and_a_mesh(qtbot, window):
    view, session = window.scene_view, window.session
    view.picking.set_mode("face")
    _click(qtbot, view, view.world_to_widget((-1.4, 0.4, 0)))  # TriMesh face 1 (above the diagonal)
    _click(qtbot, view, view.world_to_widget((0.3, -0.7, 0)), Qt.KeyboardModifier.ShiftModifier)  # Mesh face 0
    assert {(p.path, p.index) for p in session.selection.parts} == {(TRIMESH, 1), (MESH, 0)}
    steps = len(session.history.done)
    assert window.edit.delete()
    assert len(session.history.done) == steps + 1
    tri = session.doc.node_at(TRIMESH)
    assert tri["triangles"].tolist() == [[0, 1, 2]] and np.asarray(tri.children[0]["values"]).reshape(-1).tolist() \
        == [1, 0, 0]
    mesh = session.doc.node_at(MESH)
    assert mesh["faces"].counts.tolist() == [3] and (mesh["nFaces"], mesh["nContours"]) == (1, 0)
    setlist = mesh.children[0]
    assert (setlist["nObjects"], setlist["indices"].tolist(), len(setlist.children)) == (1, [0], 1)
    assert [m for *_, m in validate(session.doc)] == []
    assert first_difference(session.doc, read_bytes(write_bytes(session.doc))) is None
    assert session.doc.node_at(TRIMESH) is not None and session.selection.parts == ()
    view.render_now()
    assert len([i for i in view.builder.scene.items if i.path == TRIMESH][0].cells) == 1
    session.undo()
    assert first_difference(session.doc, read_bytes(SCENE)) is None


def test_measure_distance_and_angle_in_the_view_and_the_status_bar(qtbot, window):
    view = window.scene_view
    view.picking.set_mode("vertex")
    view.setFocus()
    view.measure.action.trigger()  # M
    assert view.measure.active and window.statusBar().currentMessage() == "Measure: pick a point"
    for x, y in ((-1.77, -0.77), (-0.23, -0.77)):  # near vertices 0 and 1: they snap
        _click(qtbot, view, view.world_to_widget((x, y, 0)))
    assert window.statusBar().currentMessage() == "Measure: distance 1.6"
    _click(qtbot, view, view.world_to_widget((-0.22, 0.78, 0)))
    assert view.measure.measurement.angle == pytest.approx(90.0, abs=1e-4)
    assert window.statusBar().currentMessage().startswith("Measure: angle 90°")
    view.render_now()
    image = view.grab_array().astype(int)
    yellow = np.all(np.abs(image - np.array((255, 217, 26))) < 50, axis=2)
    assert yellow.sum() > 50, "the measure line is drawn"
    view.measure.action.trigger()
    assert not view.measure.active and view.measure.measurement.points == []

"""The 3D view: real SceneView widgets under Xvfb, checked by the pixels they render and what clicks select."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")
pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytestmark = pytest.mark.gui

from PySide6.QtCore import QPoint, Qt
from threedmf.editor.session import Session
from threedmf.io import read, read_bytes
from threedmf.model import CATALOGUE, Node, new
from threedmf.model.commands import Delete, SetField
from threedmf.widgets import highlight as highlight_module
from threedmf.widgets.highlight import HIGHLIGHT
from threedmf.widgets.scene_view import SceneView

from tests.conftest import corpus_root

HEADER = "3DMetafile ( 1 6 Normal toc> )\n"
# an orthographic camera 4 units high looking down -z; ambient light only, so colours come out flat
VIEW = """Container ( ViewHints ( )
  Container ( OrthographicCamera ( -2 2 2 -2 ) CameraPlacement ( 0 0 10  0 0 0  0 1 0 ) CameraRange ( 1 100 ) )
  Container ( AmbientLight ( ) Light ( True 1 1 1 1 ) )
  ImageClearColor ( 1 0 0 1 ) )
"""
BOX = "Container ( Box ( 0 0 1  0 1 0  1 0 0  0.5 -0.5 -0.5 ) Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) ) )\n"
TRIANGLE = "Container ( Triangle ( 0.5 1 0  1.5 1 0  1 1.8 0 ) Container ( AttributeSet ( ) DiffuseColor ( 1 0 1 ) ) )\n"
BLUE = (0, 0, 255)
BOX_COLOUR = ("1", "c0", "c0")  # Box -> its AttributeSet -> DiffuseColor
MESH_COLOUR = ("3", "c0", "c0")


def strip_mesh(side: int = 40) -> Node:
    """A red flat TriMesh left of the origin, x -1.8..-0.2, y -1..1: 3042 triangles, an actor of its own."""
    x, y = np.meshgrid(np.linspace(-1.8, -0.2, side), np.linspace(-1, 1, side), indexing="ij")
    pts = np.stack([x, y, np.zeros_like(x)], -1).reshape(-1, 3).astype(np.float32)
    r, c = np.meshgrid(np.arange(side - 1), np.arange(side - 1), indexing="ij")
    a = (r * side + c).reshape(-1)
    tris = np.concatenate([np.stack([a, a + side, a + 1], 1), np.stack([a + 1, a + side, a + side + 1], 1)])
    mesh = new("TriMesh", numTriangles=len(tris), numPoints=len(pts), triangles=tris.astype(np.uint32), points=pts,
               bBoxMin=(-1.8, -1.0, 0.0), bBoxMax=(-0.2, 1.0, 0.0))
    mesh.children.append(Node(CATALOGUE["AttributeSet"], {}, [new("DiffuseColor", diffuseColor=(1.0, 0.0, 0.0))]))
    return mesh


def make_doc():
    """0 ViewHints, 1 green Box (x 0.5..1.5), 2 magenta Triangle above it, 3 red TriMesh strip (x < 0)."""
    doc = read_bytes((HEADER + VIEW + BOX + TRIANGLE).encode())
    doc.roots.append(strip_mesh())
    return doc


@pytest.fixture
def view(qtbot):
    session = Session(make_doc())
    widget = SceneView(session)
    qtbot.addWidget(widget)
    widget.resize(480, 400)
    widget.show()
    qtbot.waitExposed(widget)
    widget.render_now()
    yield widget
    widget.shutdown()


def at(view, x, y=0.0, z=0.0) -> QPoint:
    return view.world_to_widget((x, y, z))


def colour(view, point: QPoint):
    view.render_now()
    return view.pixel_at(point.x(), point.y())


def near(a, b, tol=12):
    return all(abs(int(p) - int(q)) <= tol for p, q in zip(a, b))


MESH, BOX_AT, EMPTY = (-1.0, 0.0), (1.0, 0.0), (1.0, -1.5)


def test_corpus_file_is_drawn(qtbot):
    path = corpus_root() / "jorio_Bugdom__Ant.3dmf"
    if not path.exists():
        pytest.skip("corpus file jorio_Bugdom__Ant.3dmf not found")
    session = Session(read(path))
    view = SceneView(session)
    qtbot.addWidget(view)
    view.resize(400, 300)
    view.show()
    qtbot.waitExposed(view)
    view.render_now()
    img = view.grab_array()
    drawn = (img != img[0, 0]).any(axis=2)
    assert drawn.sum() > 0.02 * drawn.size, "the ant covers part of the view"
    assert view.objectName() == "sceneView"
    view.shutdown()


def test_file_camera_background_and_colours(view):
    assert view.cameras() and view.cameras()[0].kind == "orthographic"
    assert view.renderer.GetActiveCamera().GetParallelProjection(), "the file's orthographic camera is used"
    assert colour(view, at(view, *EMPTY)) == BLUE, "ImageClearColor is the background"
    assert near(colour(view, at(view, *MESH)), (255, 0, 0)), "red TriMesh"
    assert near(colour(view, at(view, *BOX_AT)), (0, 255, 0)), "green box"


def test_colour_edit_restyles_without_rebuilding_and_undo_restores(view):
    mesh_actor = next(b.actor for b in view.builder.built if b.paths == (("3",),))
    before = view.grab_array()
    assert view.session.push(SetField(MESH_COLOUR, "diffuseColor", (1.0, 1.0, 0.0), control="test"))
    assert near(colour(view, at(view, *MESH)), (255, 255, 0)), "the new colour is drawn"
    assert view.builder.last_rebuilt == 0 and view.builder.last_restyled == 1
    assert not view.builder.cache.last_full, "only the edited top-level object was evaluated again"
    assert next(b.actor for b in view.builder.built if b.paths == (("3",),)) is mesh_actor, "same actor, new property"
    view.session.undo()
    view.render_now()
    assert np.array_equal(view.grab_array(), before), "undo gives back the same pixels"


def test_colour_edit_in_a_merged_actor_updates_its_cell_colours(view):
    assert view.session.push(SetField(BOX_COLOUR, "diffuseColor", (1.0, 1.0, 1.0)))
    assert near(colour(view, at(view, *BOX_AT)), (255, 255, 255))
    assert view.builder.last_rebuilt == 0 and view.builder.last_restyled == 1
    assert near(colour(view, at(view, 1.0, 1.3)), (255, 0, 255)), "the triangle sharing the actor keeps its colour"


def test_only_affected_actors_are_rebuilt(view):
    mesh_actor = next(b.actor for b in view.builder.built if b.paths == (("3",),))
    n = len(view.builder.built)
    # the triangle moves: its merged actor is rebuilt, the TriMesh's actor is kept
    assert view.session.push(SetField(("2",), "vertices", np.array([[0.5, 1.0, 0], [1.5, 1.0, 0], [1.0, 0.6, 0]])))
    view.render_now()
    assert view.builder.last_rebuilt == 1 and view.builder.last_restyled == 0 and len(view.builder.built) == n
    assert next(b.actor for b in view.builder.built if b.paths == (("3",),)) is mesh_actor
    assert colour(view, at(view, 1.0, 1.3)) == BLUE, "the triangle is no longer drawn where it was"
    assert view.session.push(Delete(("2",)))  # later objects' paths change: their actors are rebuilt
    view.render_now()
    assert len(view.builder.built) == n and view.builder.last_rebuilt == 2


def test_select_highlights_and_deselect_restores(view):
    before = view.grab_array()
    view.session.select([("1",)])
    view.render_now()
    assert len(view.highlight.actors) == 1
    edge = view.grab_array()
    changed = (edge != before).any(axis=2)
    assert changed.sum() > 20, "highlight lines are drawn"
    assert near(edge[changed][0], np.array(HIGHLIGHT) * 255, 20), "in the highlight colour"
    _, xs = np.nonzero(changed)
    box_lo, box_hi = at(view, 0.5, -0.5), at(view, 1.5, 0.5)
    assert box_lo.x() - 3 <= xs.min() and xs.max() <= box_hi.x() + 3, "only the box is highlighted, not the triangle"
    view.session.select([])
    view.render_now()
    assert not view.highlight.actors and np.array_equal(view.grab_array(), before)


def test_huge_selection_gets_an_outline_drawn_over_the_saved_scene(view, monkeypatch):
    monkeypatch.setattr(highlight_module, "HUGE", 100)
    mesh_actor = next(b.actor for b in view.builder.built if b.paths == (("3",),))
    own = mesh_actor.GetProperty()
    mesh_before = colour(view, at(view, *MESH))
    before = view.grab_array()
    frames = view.frames
    view.session.select([("3",)])
    # the scene did not change: only the overlay was drawn, over the saved image, at once
    assert view.frames == frames + 1 and not view._timer.isActive()
    assert view.highlight.outlined == [("3",)] and mesh_actor.GetProperty() is own
    after = view.grab_array()
    changed = np.any(after != before, axis=2)
    assert changed.sum() > 20 and near(after[changed][0], np.array(HIGHLIGHT) * 255, 20), "an amber outline"
    assert view.pixel_at(at(view, *MESH).x(), at(view, *MESH).y()) == mesh_before, "the mesh keeps its look"
    view.session.select([])
    assert np.array_equal(view.grab_array(), before), "deselecting shows the saved scene again"


def test_click_selects_what_is_under_the_mouse(view, qtbot):
    viewport = view.plotter
    qtbot.mouseClick(viewport, Qt.MouseButton.LeftButton, pos=at(view, *BOX_AT))
    assert view.session.selection.paths == (("1",),)
    assert view.session.selection.part is None, "no PickPartsStyle in the file: the Box is hit as an object"
    qtbot.mouseClick(viewport, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.ControlModifier, pos=at(view, *MESH))
    assert view.session.selection.paths == (("1",), ("3",)), "ctrl-click adds"
    qtbot.mouseClick(viewport, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.ControlModifier, pos=at(view, *BOX_AT))
    assert view.session.selection.paths == (("3",),), "ctrl-click on a selected object removes it"
    qtbot.mouseClick(viewport, Qt.MouseButton.LeftButton, pos=at(view, *EMPTY))
    assert view.session.selection.paths == (), "a click on empty space clears"
    assert view.pick_path(at(view, 1.0, 1.3).x(), at(view, 1.0, 1.3).y()) == ("2",)


def test_a_drag_is_not_a_click(view, qtbot):
    viewport = view.plotter
    camera = view.renderer.GetActiveCamera().GetPosition()
    start, end = at(view, *BOX_AT), at(view, *BOX_AT) + QPoint(30, 0)
    qtbot.mousePress(viewport, Qt.MouseButton.LeftButton, pos=start)
    qtbot.mouseMove(viewport, start + QPoint(2, 0))
    assert view.renderer.GetActiveCamera().GetPosition() == camera, "within the click slop nothing moves"
    qtbot.mouseMove(viewport, end)
    qtbot.mouseRelease(viewport, Qt.MouseButton.LeftButton, pos=end)
    assert view.session.selection.paths == ()
    assert view.renderer.GetActiveCamera().GetPosition() != camera, "the drag rotated the camera"


def test_a_click_draws_only_the_overlay_frame(view, qtbot):
    view.render_now()
    frames = view.frames
    starts = []
    view.renderer.AddObserver("StartEvent", lambda *_: starts.append(1))
    qtbot.mouseClick(view.plotter, Qt.MouseButton.LeftButton, pos=at(view, *BOX_AT))
    qtbot.wait(50)
    assert view.session.selection.paths == (("1",),) and view.frames > frames
    assert starts == [], "the scene itself was not redrawn for a click"


def test_hidden_objects_disappear(view):
    view.session.set_hidden(("3",), True)
    assert colour(view, at(view, *MESH)) == BLUE
    assert near(colour(view, at(view, *BOX_AT)), (0, 255, 0))
    view.session.set_hidden(("3",), False)
    assert near(colour(view, at(view, *MESH)), (255, 0, 0))


def test_fill_override_draws_edges_then_as_in_file(view):
    centre = at(view, 0.8, 0.15)  # off the diagonal of the box's triangulated front face
    view.set_fill_override(1)
    assert colour(view, centre) == BLUE, "edges only: the box's face centre shows the background"
    assert view.fill_actions[1].isChecked()
    view.fill_actions[None].trigger()
    assert near(colour(view, centre), (0, 255, 0))


def test_views_projection_and_file_camera(view):
    cam = view.renderer.GetActiveCamera()
    assert view.ortho_action.isChecked(), "the file's camera is orthographic"
    view.view_actions["top"].trigger()
    direction = np.subtract(cam.GetPosition(), cam.GetFocalPoint())
    assert direction[1] > 0 and abs(direction[0]) < 1e-6 and abs(direction[2]) < 1e-6, "looking down -y"
    assert cam.GetParallelProjection(), "a view keeps the projection chosen"
    view.ortho_action.trigger()
    assert not cam.GetParallelProjection() and not view.ortho_action.isChecked()
    view.ortho_action.trigger()
    assert cam.GetParallelProjection()
    view.set_view("iso")
    direction = np.subtract(cam.GetPosition(), cam.GetFocalPoint())
    assert np.allclose(direction / np.linalg.norm(direction), np.ones(3) / np.sqrt(3))
    view.first_camera_action.trigger()
    assert np.allclose(cam.GetPosition(), (0, 0, 10)) and cam.GetParallelProjection()
    assert [a.text() for a in view.camera_menu.actions()] == ["1: orthographic camera at 0/c0"]


def test_view_shortcut_keys(view, qtbot):
    view.activateWindow()
    view.plotter.setFocus()
    qtbot.waitUntil(lambda: view.plotter.hasFocus(), timeout=2000)
    cam = view.renderer.GetActiveCamera()
    qtbot.keyClick(view.plotter, Qt.Key.Key_5)
    assert np.subtract(cam.GetPosition(), cam.GetFocalPoint())[1] > 0, "5 is the top view"
    qtbot.keyClick(view.plotter, Qt.Key.Key_Q)  # VTK's 'quit' key must not reach VTK
    assert view.plotter.render_window is not None and not getattr(view.plotter, "_closed", False)


def test_fit_selection_and_fit_all(view):
    view.set_view("front")
    cam = view.renderer.GetActiveCamera()
    view.session.select([("2",)])
    view.fit_selection()
    assert np.allclose(cam.GetFocalPoint()[:2], (1.0, 1.4), atol=0.05), "centred on the triangle"
    view.fit_all()
    assert abs(cam.GetFocalPoint()[0] - (-0.15)) < 0.05, "centred on everything (x -1.8..1.5)"


def test_headlight_and_axes(view):
    view.headlight_action.trigger()
    assert not view.builder.file_lights
    view.set_file_lights(True)
    assert view.builder.file_lights and not view.headlight_action.isChecked()
    view.axes_action.trigger()
    assert view.axes_visible()
    view.set_axes_visible(False)
    assert not view.axes_visible()


def test_replaced_document_rebuilds_and_resets_the_camera(view):
    view.session.set_document(read_bytes((HEADER + BOX).encode()))
    view.render_now()
    assert [b.paths for b in view.builder.built] == [(("0",),)]
    assert not view.cameras() and not view.renderer.GetActiveCamera().GetParallelProjection(), "no file camera: iso"
    img = view.grab_array()
    assert (img != img[0, 0]).any(axis=2).sum() > 100, "the box is in view"


def test_actions_are_listed_for_menus(view):
    names = [a.objectName() for a in view.actions_list()]
    assert {"view_fit_all", "view_fit_selection", "view_top", "view_orthographic", "view_cameras", "view_fill",
            "view_headlight", "view_axes"} <= set(names)
    assert view.toolbar.actions()


def test_after_an_orbit_the_next_selection_is_still_an_overlay_frame(view, qtbot):
    view.session.select([("1",)])
    start = at(view, *BOX_AT)
    qtbot.mousePress(view.plotter, Qt.MouseButton.LeftButton, pos=start)
    qtbot.mouseMove(view.plotter, start + QPoint(40, 10))
    qtbot.mouseRelease(view.plotter, Qt.MouseButton.LeftButton, pos=start + QPoint(40, 10))
    qtbot.waitUntil(lambda: view._backdrop_ready(), timeout=3000)
    draws = []
    view.renderer.AddObserver("StartEvent", lambda *_: draws.append(1))
    view.session.select([("3",)])
    assert draws == [], "the scene image saved after the orbit serves the new highlight"

"""Transform handles in the real 3D view with real mouse and key events: drag a move arrow, a move plane, a
rotate ring and a scale cube; check the document (through evaluation: the drawn bounds) and the pixels; Ctrl
snapping, a typed value, Escape, and undo/redo of each drag as one step."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QPoint, Qt

from threedmf.io import read_bytes
from threedmf.model.scene.evaluate import evaluate
from threedmf.widgets.handles import HANDLE_PX, Handle, grid_step

pytestmark = pytest.mark.gui

# An orthographic camera looking down -z over x in [-2, 2], y in [-1.25, 1.25]; a 2 x 1 x 1 Box from (0, -0.5, 0):
# its drawn box centre, the pivot, is (1, 0, 0.5).
SCENE = b"""3DMetafile ( 1 6 Normal toc> )
Container ( ViewHints ( )
  Container ( OrthographicCamera ( -2 1.25 2 -1.25 ) CameraPlacement ( 0 0 10  0 0 0  0 1 0 ) CameraRange ( 1 100 ) ) )
Box ( 2 0 0  0 1 0  0 0 1  0 -0.5 0 )
"""
BOX = ("1",)
LEFT = Qt.MouseButton.LeftButton
CTRL = Qt.KeyboardModifier.ControlModifier
NONE = Qt.KeyboardModifier.NoModifier


@pytest.fixture
def view(qtbot):
    from threedmf.editor.session import Session
    from threedmf.widgets.scene_view import SceneView

    view = SceneView(Session(read_bytes(SCENE)))
    qtbot.addWidget(view)
    view.resize(820, 560)
    view.show()
    qtbot.waitExposed(view)
    view.session.select([BOX])
    view.render_now()
    yield view
    view.shutdown()


def bounds(view) -> np.ndarray:
    """(2, 3) drawn bounds of the document as evaluated now (what the file says, not the preview)."""
    pts = np.concatenate([it.points for it in evaluate(view.session.doc).items])
    return np.array([pts.min(axis=0), pts.max(axis=0)])


def pivot_px(view) -> np.ndarray:
    p = view.world_to_widget((1.0, 0.0, 0.5))
    return np.array([p.x(), p.y()], float)


def per_px(view) -> float:
    """World units per widget pixel (the camera is orthographic)."""
    return 1.0 / (view.world_to_widget((1, 0, 0)).x() - view.world_to_widget((0, 0, 0)).x())


def pt(v) -> QPoint:
    return QPoint(round(v[0]), round(v[1]))


def is_background(view, x, y, z=1.0) -> bool:
    p = view.world_to_widget((x, y, z))
    bg = np.array(view.renderer.GetBackground()) * 255
    return bool(np.abs(np.array(view.pixel_at(p.x(), p.y())) - bg).sum() < 30)


def mode(qtbot, view, key: str) -> None:
    view.activateWindow()
    view.plotter.setFocus()
    qtbot.waitUntil(lambda: view.plotter.hasFocus(), timeout=2000)
    qtbot.keyClick(view.plotter, key)
    view.render_now()


def drag(qtbot, view, start, end, release=True, modifiers=NONE, steps=4):
    qtbot.mousePress(view.plotter, LEFT, NONE, pt(start))
    for k in range(1, steps + 1):
        qtbot.mouseMove(view.plotter, pt(start + (end - start) * k / steps))
    if release:
        qtbot.mouseRelease(view.plotter, LEFT, modifiers, pt(end))
        view.render_now()


def steps(view) -> int:
    return view.session.undo_stack.count()


def test_move_arrow_drag_moves_the_box_in_the_file_and_on_screen_one_undo_step(qtbot, view):
    mode(qtbot, view, "W")
    assert view.handles.mode == "move" and view.handles.mode_actions["move"].isChecked()
    c = pivot_px(view)
    assert view.handles.hit_test(*(c + (0.6 * HANDLE_PX, 0))) == Handle("axis", (0,))
    assert not is_background(view, 0.2, 0.0)
    drag(qtbot, view, c + (0.6 * HANDLE_PX, 0), c + (0.6 * HANDLE_PX + 100, 0))
    moved = bounds(view)
    dx = moved[0, 0]
    assert dx == pytest.approx(100 * per_px(view), abs=0.03)
    assert moved[0, 1:] == pytest.approx([-0.5, 0.0]) and moved[1, 0] == pytest.approx(2 + dx)
    assert steps(view) == 1 and view.session.undo_stack.undoText() == "Move"
    assert is_background(view, 0.2, 0.0) and not is_background(view, 2 + dx - 0.1, 0.0)
    # the moved box stays selected (now inside the group that holds its Translate); a second drag edits that Translate
    assert view.session.selection.paths and view.handles.hit_test(*(pivot_px(view) + (dx / per_px(view) + 54, 0)))
    drag(qtbot, view, pivot_px(view) + (dx / per_px(view) + 54, 0), pivot_px(view) + (dx / per_px(view) + 74, 0))
    assert bounds(view)[0, 0] == pytest.approx(dx + 20 * per_px(view), abs=0.03) and steps(view) == 2
    group = view.session.doc.roots[-1]  # wrapped once; the second drag edited the Translate in place
    assert group.type_name == "DisplayGroup" and [m.type_name for m in group.members] == ["Translate", "Box"]
    view.session.undo()
    view.session.undo()
    view.render_now()
    assert bounds(view) == pytest.approx(np.array([[0, -0.5, 0], [2, 0.5, 1]]))
    assert not is_background(view, 0.2, 0.0)
    view.session.redo()
    assert bounds(view)[0, 0] == pytest.approx(dx)


def test_move_plane_square_moves_in_two_axes(qtbot, view):
    mode(qtbot, view, "W")
    c = pivot_px(view)
    grab = c + (0.375 * HANDLE_PX, -0.375 * HANDLE_PX)  # the xy square (screen y runs down)
    assert view.handles.hit_test(*grab) == Handle("plane", (0, 1))
    drag(qtbot, view, grab, grab + (40, -30))
    lo = bounds(view)[0]
    assert lo[0] == pytest.approx(40 * per_px(view), abs=0.03)
    assert lo[1] == pytest.approx(-0.5 + 30 * per_px(view), abs=0.03)
    assert lo[2] == pytest.approx(0.0)
    assert steps(view) == 1
    view.session.undo()
    assert bounds(view)[0] == pytest.approx([0, -0.5, 0])


def test_rotate_ring_drag_turns_the_box_about_its_centre(qtbot, view):
    mode(qtbot, view, "E")
    c = pivot_px(view)
    r = HANDLE_PX
    grab = c + r * np.array([np.cos(np.pi / 4), -np.sin(np.pi / 4)])
    assert view.handles.hit_test(*grab) == Handle("ring", (2,))
    assert is_background(view, 1.0, 0.8)
    # a quarter turn counter-clockwise on screen, released with Ctrl: exactly 90 degrees about +z
    path = [c + r * np.array([np.cos(a), -np.sin(a)]) for a in np.radians([45, 70, 95, 120, 137])]
    qtbot.mousePress(view.plotter, LEFT, NONE, pt(path[0]))
    for p in path[1:]:
        qtbot.mouseMove(view.plotter, pt(p))
    qtbot.mouseRelease(view.plotter, LEFT, CTRL, pt(path[-1]))
    view.render_now()
    b = bounds(view)
    assert b == pytest.approx(np.array([[0.5, -1, 0], [1.5, 1, 1]]), abs=1e-9)
    assert not is_background(view, 1.0, 0.8) and is_background(view, 0.2, 0.0)
    assert steps(view) == 1 and view.session.undo_stack.undoText() == "Rotate"
    view.session.undo()
    assert bounds(view) == pytest.approx(np.array([[0, -0.5, 0], [2, 0.5, 1]]))
    view.session.redo()
    assert bounds(view) == pytest.approx(np.array([[0.5, -1, 0], [1.5, 1, 1]]), abs=1e-9)


def test_scale_cube_drag_stretches_along_x_about_the_pivot(qtbot, view):
    mode(qtbot, view, "R")
    c = pivot_px(view)
    assert view.handles.hit_test(*(c + (HANDLE_PX, 0))) == Handle("axis", (0,))
    drag(qtbot, view, c + (80, 0), c + (160, 0))
    b = bounds(view)
    assert b[:, 0] == pytest.approx([-1.0, 3.0], abs=0.06)
    assert b[:, 1:] == pytest.approx(np.array([[-0.5, 0], [0.5, 1]]))
    assert not is_background(view, -0.8, 0.0, 1.0)
    assert steps(view) == 1 and view.session.undo_stack.undoText() == "Scale"
    view.session.undo()
    view.render_now()
    assert bounds(view)[:, 0] == pytest.approx([0, 2]) and is_background(view, -0.8, 0.0)
    view.session.redo()
    assert bounds(view)[:, 0] == pytest.approx([-1.0, 3.0], abs=0.06)


def test_ctrl_snaps_a_move_to_the_grid(qtbot, view):
    mode(qtbot, view, "W")
    c = pivot_px(view)
    step = grid_step(2.5)  # the view shows 2.5 units vertically
    assert step == pytest.approx(0.1)
    drag(qtbot, view, c + (50, 0), c + (50 + 77, 0), modifiers=CTRL)
    dx = bounds(view)[0, 0]
    assert dx == pytest.approx(round(dx / step) * step, abs=1e-9) and dx > 0.2


def test_a_typed_value_sets_the_exact_distance(qtbot, view):
    mode(qtbot, view, "W")
    c = pivot_px(view)
    drag(qtbot, view, c + (50, 0), c + (90, 0), release=False)
    qtbot.keyClicks(view.plotter, "-0.75")  # '7' is also the iso-view key: the drag takes it
    assert "typed: -0.75" in view.handles.status_text
    qtbot.keyClick(view.plotter, Qt.Key.Key_Return)
    view.render_now()
    assert view.handles.drag is None
    assert bounds(view)[0, 0] == pytest.approx(-0.75, abs=1e-12)
    assert steps(view) == 1
    qtbot.mouseRelease(view.plotter, LEFT, NONE, pt(c + (90, 0)))  # the release after Enter changes nothing
    assert steps(view) == 1


def test_escape_cancels_the_preview_and_leaves_the_document(qtbot, view):
    mode(qtbot, view, "W")
    c = pivot_px(view)
    before = view.session.doc.roots[-1]
    drag(qtbot, view, c + (50, 0), c + (150, 0), release=False)
    view.render_now()
    assert is_background(view, 0.2, 0.0)  # the live preview moved the box, the file did not change
    assert bounds(view)[0, 0] == pytest.approx(0.0) and steps(view) == 0
    qtbot.waitUntil(lambda: view.handles.last_preview_ms > 0, timeout=2000)  # one coalesced preview frame drawn
    qtbot.keyClick(view.plotter, Qt.Key.Key_Escape)
    qtbot.mouseRelease(view.plotter, LEFT, NONE, pt(c + (150, 0)))
    view.render_now()
    assert view.handles.drag is None and steps(view) == 0 and view.session.doc.roots[-1] is before
    assert not is_background(view, 0.2, 0.0)
    assert "cancelled" in view.handles.status_text


def test_select_mode_shows_no_handles_and_clicks_still_pick(qtbot, view):
    mode(qtbot, view, "W")
    mode(qtbot, view, "Q")
    assert view.handles.mode == "select" and view.handles.hit_test(*pivot_px(view)) is None
    qtbot.mouseClick(view.plotter, LEFT, NONE, view.world_to_widget((-1.5, 1.0, 0)))
    assert view.session.selection.paths == ()


def test_local_axes_follow_the_objects_matrix_and_edit_it_in_place(qtbot):
    """A Matrix turning x into y in front of a Box: in local mode the x arrow points up the screen, and dragging
    it moves the box along world y by editing that Matrix (no new group)."""
    from threedmf.editor.session import Session
    from threedmf.widgets.scene_view import SceneView

    text = SCENE.replace(b"Box ( 2 0 0  0 1 0  0 0 1  0 -0.5 0 )",
                         b"Matrix ( 0 1 0 0  -1 0 0 0  0 0 1 0  0 0 0 1 )\nBox ( 1 0 0  0 1 0  0 0 1  0 -0.5 0 )")
    view = SceneView(Session(read_bytes(text)))
    qtbot.addWidget(view)
    view.resize(820, 560)
    view.show()
    qtbot.waitExposed(view)
    try:
        view.session.select([("2",)])
        view.handles.local_action.trigger()
        mode(qtbot, view, "W")
        assert view.handles.local
        c = view.world_to_widget((0.0, 0.5, 0.5))
        c = np.array([c.x(), c.y()], float)
        assert view.handles.hit_test(*(c + (0, -0.6 * HANDLE_PX))) == Handle("axis", (0,))
        drag(qtbot, view, c + (0, -0.6 * HANDLE_PX), c + (0, -0.6 * HANDLE_PX - 40))
        b = bounds(view)
        assert b[0, 1] == pytest.approx(40 * per_px(view), abs=0.03) and b[0, 0] == pytest.approx(-0.5)
        assert [r.type_name for r in view.session.doc.roots[1:]] == ["Matrix", "Box"]
        assert "(local)" in view.handles.status_text
    finally:
        view.shutdown()


def test_a_picked_vertex_moves_its_point_not_the_object(qtbot):
    from threedmf.editor.session import Session
    from threedmf.model.selection import PartRef
    from threedmf.widgets.scene_view import SceneView

    text = SCENE.replace(b"Box ( 2 0 0  0 1 0  0 0 1  0 -0.5 0 )",
                         b"TriMesh ( 2 0 0 0 4 0  0 1 2  0 2 3  -1 -0.5 0  1 -0.5 0  1 0.5 0  -1 0.5 0"
                         b"  -1 -0.5 0 1 0.5 0 False )")
    view = SceneView(Session(read_bytes(text)))
    qtbot.addWidget(view)
    view.resize(820, 560)
    view.show()
    qtbot.waitExposed(view)
    try:
        view.session.select([BOX], PartRef(BOX, "vertex", 2))  # the corner (1, 0.5, 0)
        mode(qtbot, view, "W")
        c = view.world_to_widget((1.0, 0.5, 0.0))
        c = np.array([c.x(), c.y()], float)
        assert view.handles.hit_test(*(c + (0.6 * HANDLE_PX, 0))) == Handle("axis", (0,))
        drag(qtbot, view, c + (0.6 * HANDLE_PX, 0), c + (0.6 * HANDLE_PX + 30, 0))
        points = np.asarray(view.session.doc.roots[-1].fields["points"], float).reshape(-1, 3)
        assert points[2, 0] == pytest.approx(1 + 30 * per_px(view), abs=0.03)
        assert np.allclose(np.delete(points, 2, axis=0), [[-1, -0.5, 0], [1, -0.5, 0], [-1, 0.5, 0]])
        assert steps(view) == 1 and view.session.doc.roots[-1].type_name == "TriMesh"
        view.session.undo()
        assert np.allclose(np.asarray(view.session.doc.roots[-1].fields["points"], float).reshape(-1, 3)[2], [1, 0.5, 0])
    finally:
        view.shutdown()


def test_the_main_window_has_the_modes_in_the_view_menu_and_the_drag_in_the_status_bar(qtbot, tmp_path):
    from tests.conftest import main_window, open_and_wait

    path = tmp_path / "scene.3dmf"
    path.write_bytes(SCENE)
    win = main_window(tmp_path)
    win.resize(1300, 850)
    win.show()
    qtbot.waitExposed(win)
    open_and_wait(qtbot, win, path)
    try:
        menu = win.findChild(type(win.menuBar().actions()[0].menu()), "viewMenu")
        names = {a.objectName() for a in menu.actions()}
        assert {"view_mode_select", "view_mode_move", "view_mode_rotate", "view_mode_scale", "view_local_axes"} <= names
        view = win.scene_view
        view.session.select([BOX])
        win.scene_view.handles.mode_actions["move"].trigger()
        view.render_now()
        c = pivot_px(view)
        drag(qtbot, view, c + (50, 0), c + (80, 0), release=False)
        assert win.statusBar().currentMessage().startswith("Move X (world): ")
        qtbot.keyClick(view.plotter, Qt.Key.Key_Escape)
        assert "cancelled" in win.statusBar().currentMessage() and view.session.undo_stack.count() == 0
        qtbot.mouseRelease(view.plotter, LEFT, NONE, pt(c + (80, 0)))
    finally:
        win.file_ops.ask_save = lambda name: "discard"
        win.close()

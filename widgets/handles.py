"""Transform handles in the 3D view: W move, E rotate, R scale, Q select.

The handles sit on the selection's pivot (the centre of its drawn bounding
box) as actors of the view's overlay layer, so showing or hovering them
redraws only that layer over the saved scene image.  They keep a constant
size on screen: their matrix is refitted to the camera whenever the overlay
layer draws.  Hit-testing is done in screen space by projecting the handle
geometry with the camera (no VTK picker: pickers and the hardware selector
disagree with the overlay layer, see the CI recipe).

A drag never touches the document until the mouse is released.  Meanwhile
the preview is a matrix: it goes on the selection's overlays (highlight,
picked parts, the handles) and, when the scene is cheap to draw and the
selected objects own their actors, on those actors' user matrix.  A big
scene keeps its saved image and only the overlays move, so a preview frame
costs an overlay frame whatever the triangle count.  Release pushes one
command of :mod:`threedmf.model.transform_edit` (one undo step); Escape or a
right click cancels.  Ctrl snaps (grid step ``10^floor(log10(view/20))``,
15 degrees, scale in tenths); digits typed while dragging set the exact value
(shown in the status bar, Enter applies it).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from .vtk_light import vtk
from PySide6.QtCore import QEvent, QObject, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QActionGroup, QKeySequence
from PySide6.QtWidgets import QMainWindow

from .highlight import overlay_actor, selection_test
from .picking import ray_at

MODES = ("select", "move", "rotate", "scale")
MODE_KEYS = {"select": "Q", "move": "W", "rotate": "E", "scale": "R"}
AXIS_COLORS = ((0.95, 0.2, 0.2), (0.3, 0.85, 0.25), (0.25, 0.45, 1.0))
CENTRE_COLOR = (0.9, 0.9, 0.9)
HOVER_COLOR = (1.0, 0.95, 0.2)
HANDLE_PX = 90.0  # arm length on screen, widget pixels
HIT_PX = 8.0  # how near (widget pixels) the mouse must be to grab a handle
FULL_PREVIEW_CELLS = 300_000  # scenes up to this size preview by moving the real actors (a full frame each)
ANGLE_SNAP = 15.0
SCALE_SNAP = 0.1
TYPED_KEYS = "0123456789.-,"


@dataclass(frozen=True)
class Handle:
    """One grabbable part: ``kind`` axis | plane | centre | ring; ``axes`` the frame axes it uses."""

    kind: str
    axes: tuple[int, ...] = ()


@dataclass
class Drag:
    """A drag in progress: the handle, where it began, and the preview it has reached."""

    handle: Handle
    mode: str
    pivot: np.ndarray
    frame: np.ndarray  # 3x3, columns are the handle axes (world)
    start_px: np.ndarray  # device pixels, top-left origin
    start_hit: np.ndarray | None
    paths: tuple
    actors: list = field(default_factory=list)  # real actors moved by the preview
    value: tuple = ()  # the drag's numbers: move distances, degrees, scale factors
    matrix: np.ndarray = field(default_factory=lambda: np.eye(4))  # column-vector world matrix of the preview
    typed: str = ""
    angle_prev: float = 0.0
    angle_sum: float = 0.0
    grid: float = 1.0


def grid_step(view_size: float) -> float:
    """The Ctrl snapping step for moves: a power of ten about a twentieth of what the view shows."""
    if not view_size > 0 or not math.isfinite(view_size):
        return 1.0
    return 10.0 ** math.floor(math.log10(view_size / 20.0))


def translation(v) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = v
    return m


def rotation(axis, degrees: float) -> np.ndarray:
    """Right-handed rotation about a unit world axis (column-vector convention)."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    x, y, z = a
    r = np.array([[c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
                  [y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s],
                  [z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)]])
    m = np.eye(4)
    m[:3, :3] = r
    return m


def about(pivot, m: np.ndarray) -> np.ndarray:
    return translation(pivot) @ m @ translation(-np.asarray(pivot, float))


def vtk_matrix(m: np.ndarray) -> vtk.vtkMatrix4x4:
    out = vtk.vtkMatrix4x4()
    out.DeepCopy(np.asarray(m, float).ravel().tolist())
    return out


def _circle(n: int = 64) -> np.ndarray:
    t = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return np.c_[np.zeros(n), np.cos(t), np.sin(t)]  # about +x; rotated per axis below


def _frame_points(points: np.ndarray, axis: int) -> np.ndarray:
    """Points built along +x (or in the yz plane) moved to axis ``axis``."""
    return np.roll(points, axis, axis=1)


def _lines_actor(points: np.ndarray, segments: np.ndarray, color, width: float) -> vtk.vtkActor:
    poly = vtk.vtkPolyData()
    pts = vtk.vtkPoints()
    for p in points:
        pts.InsertNextPoint(*map(float, p))
    lines = vtk.vtkCellArray()
    for a, b in segments:
        lines.InsertNextCell(2)
        lines.InsertCellPoint(int(a))
        lines.InsertCellPoint(int(b))
    poly.SetPoints(pts)
    poly.SetLines(lines)
    return overlay_actor(poly, color, width=width)


def _source_actor(source, color, opacity: float = 1.0) -> vtk.vtkActor:
    source.Update()
    return overlay_actor(source.GetOutput(), color, opacity=opacity)


def handle_parts(mode: str) -> list[tuple[Handle, vtk.vtkActor, tuple, np.ndarray]]:
    """(handle, actor, colour, hit geometry) of a mode's handles in a unit frame (arm length 1).

    Hit geometry: an axis's segment ends, a plane's quad corners, a ring's polyline, the centre's point.
    """
    parts = []
    for i in range(3):
        color = AXIS_COLORS[i]
        if mode == "move":
            parts.append((Handle("axis", (i,)), _lines_actor(_frame_points(np.array([[0.0, 0, 0], [1, 0, 0]]), i),
                                                            np.array([[0, 1]]), color, 3.0),
                          color, _frame_points(np.array([[0.15, 0, 0], [1.0, 0, 0]]), i)))
            cone = vtk.vtkConeSource()
            cone.SetCenter(*_frame_points(np.array([[1.05, 0, 0]]), i)[0])
            cone.SetDirection(*np.eye(3)[i])
            cone.SetHeight(0.2)
            cone.SetRadius(0.06)
            cone.SetResolution(16)
            parts.append((Handle("axis", (i,)), _source_actor(cone, color), color,
                          _frame_points(np.array([[1.0, 0, 0], [1.15, 0, 0]]), i)))
            j, k = (i + 1) % 3, (i + 2) % 3  # the plane square between axes j and k, coloured by its normal
            a, b = np.eye(3)[min(j, k)], np.eye(3)[max(j, k)]
            quad = np.array([0.25 * a + 0.25 * b, 0.5 * a + 0.25 * b, 0.5 * a + 0.5 * b, 0.25 * a + 0.5 * b])
            plane = vtk.vtkPlaneSource()
            plane.SetOrigin(*quad[0])
            plane.SetPoint1(*quad[1])
            plane.SetPoint2(*quad[3])
            parts.append((Handle("plane", (min(j, k), max(j, k))), _source_actor(plane, color, 0.5), color, quad))
        elif mode == "rotate":
            ring = _frame_points(_circle(), i)
            n = len(ring)
            parts.append((Handle("ring", (i,)), _lines_actor(ring, np.c_[np.arange(n), (np.arange(n) + 1) % n],
                                                            color, 3.0), color, np.vstack([ring, ring[:1]])))
        elif mode == "scale":
            parts.append((Handle("axis", (i,)), _lines_actor(_frame_points(np.array([[0.0, 0, 0], [1, 0, 0]]), i),
                                                            np.array([[0, 1]]), color, 3.0),
                          color, _frame_points(np.array([[0.15, 0, 0], [1.0, 0, 0]]), i)))
            cube = vtk.vtkCubeSource()
            cube.SetCenter(*np.eye(3)[i])
            cube.SetXLength(0.14)
            cube.SetYLength(0.14)
            cube.SetZLength(0.14)
            parts.append((Handle("axis", (i,)), _source_actor(cube, color), color,
                          _frame_points(np.array([[0.93, 0, 0], [1.07, 0, 0]]), i)))
    if mode in ("move", "scale"):
        cube = vtk.vtkCubeSource()
        for setter in (cube.SetXLength, cube.SetYLength, cube.SetZLength):
            setter(0.12)
        parts.append((Handle("centre"), _source_actor(cube, CENTRE_COLOR), CENTRE_COLOR, np.zeros((1, 3))))
    return parts


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from point p to each segment a[i]-b[i] (2D)."""
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0, 1)
    return np.linalg.norm(a + t[:, None] * ab - p, axis=1)


def _inside(p: np.ndarray, poly: np.ndarray) -> bool:
    """Whether 2D point p is inside the convex-or-not polygon ``poly`` (even-odd rule)."""
    inside = False
    n = len(poly)
    for i in range(n):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % n]
        if (y1 > p[1]) != (y2 > p[1]) and p[0] < (x2 - x1) * (p[1] - y1) / (y2 - y1) + x1:
            inside = not inside
    return inside


class TransformHandles(QObject):
    """The view's transform tool: mode actions, handle overlays, drags, and the command pushed on release."""

    status = Signal(str)  # what the drag is doing (also shown in the main window's status bar)
    mode_changed = Signal(str)

    def __init__(self, view):
        super().__init__(view)
        self.view = view
        self.session = view.session
        self.mode = "select"
        self.local = False
        self.drag: Drag | None = None
        self.hovered: Handle | None = None
        self.part_editor = None  # optional callable(doc, parts, matrix) -> Command for a picked part set
        self.status_text = ""
        self.last_preview_ms = 0.0  # the latest preview frame (transform + draw)
        self.preview_ms: list[float] = []  # every preview frame of the latest drag
        self.last_release_ms = 0.0  # release to undo entry (command made and pushed)
        self._parts: list = []  # (handle, actor, colour, hit geometry) of the shown mode
        self._pivot: np.ndarray | None = None
        self._frame = np.eye(3)
        self._scale = 1.0  # world length of an arm
        self._dirty = True
        self._preview_t0 = 0.0
        self._frame_timer = QTimer(self)  # one preview frame per event-loop turn
        self._frame_timer.setSingleShot(True)
        self._frame_timer.setInterval(0)
        self._frame_timer.timeout.connect(self._draw_preview)
        self._make_actions()
        view.plotter.installEventFilter(self)  # after the view's own filter: Qt asks this one first
        self.session.selection_changed.connect(lambda *_: self._mark())
        self.session.part_changed.connect(lambda *_: self._mark())
        self.session.changed.connect(lambda *_: self._mark())
        self.session.replaced.connect(self._on_replaced)
        view.overlay.AddObserver("StartEvent", lambda *_: self._fit())

    # -- actions ---------------------------------------------------------------------------
    def _make_actions(self) -> None:
        group = QActionGroup(self)
        self.mode_actions: dict[str, QAction] = {}
        tips = {"select": "Select (Q): clicks pick, drags orbit", "move": "Move (W): drag an arrow, a square or the centre",
                "rotate": "Rotate (E): drag a ring", "scale": "Scale (R): drag an axis cube or the centre"}
        for mode in MODES:
            action = QAction(mode.capitalize(), self.view)
            action.setObjectName(f"view_mode_{mode}")
            action.setCheckable(True)
            action.setChecked(mode == self.mode)
            action.setShortcut(QKeySequence(MODE_KEYS[mode]))
            action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
            action.setToolTip(tips[mode])
            action.triggered.connect(lambda _=False, m=mode: self.set_mode(m))
            group.addAction(action)
            self.view.addAction(action)
            self.mode_actions[mode] = action
        self.local_action = QAction("Local Axes", self.view)
        self.local_action.setObjectName("view_local_axes")
        self.local_action.setCheckable(True)
        self.local_action.setShortcut(QKeySequence("Shift+L"))
        self.local_action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        self.local_action.setToolTip("Handles along the selected object's own axes (Shift+L) instead of the world's")
        self.local_action.toggled.connect(self.set_local)
        self.view.addAction(self.local_action)
        bar = self.view.toolbar
        bar.addSeparator()
        for action in self.actions_list():
            bar.addAction(action)

    def actions_list(self) -> list[QAction]:
        """Q/W/E/R and the local-axes toggle, for the toolbar and the View menu."""
        return [*self.mode_actions.values(), self.local_action]

    def set_mode(self, mode: str) -> None:
        """Select (no handles), move, rotate or scale."""
        if mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}")
        if self.drag is not None:
            self.cancel()
        self.mode = mode
        self.mode_actions[mode].setChecked(True)
        self._mark()
        self.mode_changed.emit(mode)

    def set_local(self, on: bool) -> None:
        """World axes (False) or the first selected object's own axes (True)."""
        self.local = bool(on)
        if self.local_action.isChecked() != self.local:
            self.local_action.setChecked(self.local)
        self._mark()

    # -- handle placement --------------------------------------------------------------------
    def _on_replaced(self) -> None:
        if self.drag is not None:
            self.drag = None
        self._mark()

    def _mark(self) -> None:
        """The handles need placing again (selection, document or mode changed); shown at the next frame."""
        self._dirty = True
        self._rebuild_parts()
        self.view.request_overlay_frame()

    def _rebuild_parts(self) -> None:
        if self.drag is not None:
            return
        overlay = self.view.overlay
        for _, actor, _, _ in self._parts:
            overlay.RemoveViewProp(actor)
        self._parts = []
        if self.mode == "select" or not self.session.selection.paths:
            return
        self._parts = handle_parts(self.mode)
        for _, actor, _, _ in self._parts:
            actor.VisibilityOff()  # until placed
            overlay.AddViewProp(actor)

    def pivot(self) -> np.ndarray | None:
        """Centre of the selection's drawn bounding box (world), or None when nothing selected is drawn."""
        paths = self.session.selection.paths
        if not paths or self.view.builder.scene is None:
            return None
        vertices = self._vertex_points()
        if vertices is not None:
            return (vertices.min(axis=0) + vertices.max(axis=0)) / 2
        test = selection_test(paths)
        lows, highs = [], []
        for b in self.view.builder.built:
            chosen = [it for it in b.items if test(it.path) and len(it.points)]
            if not chosen:
                continue
            if len(chosen) == len(b.items) and isinstance(b.actor, vtk.vtkActor) and b.actor.GetUserMatrix() is None:
                bounds = np.asarray(b.actor.GetMapper().GetInput().GetBounds())  # cached by VTK
                lows.append(bounds[0::2])
                highs.append(bounds[1::2])
            else:
                lows.extend(it.points.min(axis=0) for it in chosen)
                highs.extend(it.points.max(axis=0) for it in chosen)
        if not lows:
            return None
        return (np.min(lows, axis=0) + np.max(highs, axis=0)) / 2

    def _vertex_parts(self) -> list:
        return [p for p in self.session.selection.parts if p.kind == "vertex"]

    def _vertex_points(self) -> np.ndarray | None:
        """World positions of the picked vertices (they move instead of whole objects), or None."""
        parts = self._vertex_parts()
        if not parts or self.view.builder.scene is None:
            return None
        found = []
        for item in self.view.builder.scene.items:
            wanted = [p.index for p in parts if tuple(p.path) == tuple(item.path)]
            if wanted and len(item.points):
                found.append(item.points[np.isin(item.point_parts, wanted)])
        points = np.concatenate(found) if found else np.zeros((0, 3))
        return points if len(points) else None

    def _local_frame(self) -> np.ndarray:
        """The first selected object's axes in world space (orthonormalised), identity for world axes."""
        if not self.local or not self.session.selection.paths:
            return np.eye(3)
        try:
            from threedmf.model import transform_edit
            world = getattr(transform_edit, "world_matrix", None)
            if world is None:
                return np.eye(3)
            path = tuple(self.session.selection.paths[0])
            m = np.asarray(next(iter(world(self.session.doc, [path]).values())), float)
        except Exception:  # noqa: BLE001 - a path the model cannot place: fall back to world axes
            return np.eye(3)
        linear = m[:3, :3].T  # 3DMF matrices are row-vector: rows are the transformed axes
        q, r = np.linalg.qr(linear)
        q = q * np.sign(np.diag(r))
        return q if np.all(np.isfinite(q)) else np.eye(3)

    def _world_per_pixel(self, point: np.ndarray) -> float:
        cam = self.view.renderer.GetActiveCamera()
        height = max(self.view.renderer.GetSize()[1], 1)
        if cam.GetParallelProjection():
            return 2.0 * cam.GetParallelScale() / height
        dop = np.asarray(cam.GetDirectionOfProjection())
        depth = max(float(np.dot(point - np.asarray(cam.GetPosition()), dop)), 1e-9)
        return 2.0 * depth * math.tan(math.radians(cam.GetViewAngle()) / 2) / height

    def _fit(self) -> None:
        """Place the handles at the pivot at a constant screen size (the overlay layer is about to draw)."""
        if not self._parts:
            return
        if self._dirty and self.drag is None and not self.view.updating and self.view._pending is None:
            self._pivot = self.pivot()
            self._frame = self._local_frame()
            self._dirty = False
        if self._pivot is None:
            for _, actor, _, _ in self._parts:
                actor.VisibilityOff()
            return
        dpr = self.view.plotter.devicePixelRatioF()
        self._scale = HANDLE_PX * dpr * self._world_per_pixel(self._pivot)
        base = self._handle_matrix()
        if self.drag is not None and self.drag.mode != "scale":
            base = self.drag.matrix @ base
        vm = vtk_matrix(base)
        for handle, actor, color, _ in self._parts:
            actor.SetUserMatrix(vm)
            actor.VisibilityOn()
            active = self.drag.handle if self.drag is not None else self.hovered
            actor.GetProperty().SetColor(*(HOVER_COLOR if handle == active else color))

    def _handle_matrix(self) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = self._frame * self._scale
        m[:3, 3] = self._pivot
        return m

    # -- screen space -----------------------------------------------------------------------
    def _projector(self):
        renderer = self.view.renderer
        width, height = renderer.GetSize()
        cam = renderer.GetActiveCamera()
        m = cam.GetCompositeProjectionTransformMatrix(width / max(height, 1), -1.0, 1.0)
        matrix = np.array([[m.GetElement(i, j) for j in range(4)] for i in range(4)])

        def project(points: np.ndarray) -> np.ndarray:
            h = np.c_[points, np.ones(len(points))] @ matrix.T
            w = np.where(np.abs(h[:, 3]) > 1e-12, h[:, 3], 1e-12)
            ndc = h[:, :2] / w[:, None]
            return np.c_[(ndc[:, 0] + 1) * 0.5 * width, (1 - ndc[:, 1]) * 0.5 * height]

        return project

    def _device(self, pos) -> np.ndarray:
        dpr = self.view.plotter.devicePixelRatioF()
        return np.array([pos.x() * dpr, pos.y() * dpr], float)

    def hit_test(self, x: float, y: float) -> Handle | None:
        """The handle under viewport widget point (x, y), or None (screen-space distance to its projection)."""
        if not self._parts or self._pivot is None:
            return None
        self._fit()
        dpr = self.view.plotter.devicePixelRatioF()
        p = np.array([x * dpr, y * dpr])
        project = self._projector()
        m = self._handle_matrix()
        best, best_d = None, HIT_PX * dpr
        for handle, _, _, geometry in self._parts:
            world = geometry @ m[:3, :3].T + m[:3, 3]
            px = project(world)
            if handle.kind == "plane":
                d = 0.0 if _inside(p, px) else float(_segment_distance(p, px, np.roll(px, -1, axis=0)).min())
                d += 0.5  # an arrow drawn over a square wins
            elif handle.kind == "centre":
                d = float(np.linalg.norm(px[0] - p)) - 0.5 * HIT_PX * dpr  # generous: the centre box is small
            else:
                d = float(_segment_distance(p, px[:-1], px[1:]).min())
            if d < best_d:
                best, best_d = handle, d
        return best

    # -- dragging ---------------------------------------------------------------------------
    def _ray(self, px: np.ndarray):
        origin, direction, _, _ = ray_at(self.view.renderer, float(px[0]), float(px[1]))
        return np.asarray(origin, float), np.asarray(direction, float)

    def _plane_hit(self, px, normal) -> np.ndarray | None:
        origin, direction = self._ray(px)
        denom = float(np.dot(direction, normal))
        if abs(denom) < 1e-9:
            return None
        s = float(np.dot(self._pivot - origin, normal)) / denom
        return origin + s * direction

    def _axis_param(self, px, axis) -> float | None:
        """Where along the axis line through the pivot the mouse ray passes closest."""
        origin, d = self._ray(px)
        w0 = self._pivot - origin
        b = float(np.dot(axis, d))
        denom = float(np.dot(d, d)) - b * b
        if denom < 1e-6:
            return None
        return (b * float(np.dot(d, w0)) - float(np.dot(d, d)) * float(np.dot(axis, w0))) / denom

    def _view_normal(self) -> np.ndarray:
        return np.asarray(self.view.renderer.GetActiveCamera().GetDirectionOfProjection(), float)

    def begin(self, handle: Handle, pos) -> None:
        """Start dragging ``handle`` from viewport widget point ``pos`` (a QPoint)."""
        px = self._device(pos)
        axes = self._frame
        if handle.kind == "axis" and self.mode == "move":
            t = self._axis_param(px, axes[:, handle.axes[0]])
            start = None if t is None else np.array([t])
        elif handle.kind == "plane":
            start = self._plane_hit(px, np.cross(axes[:, handle.axes[0]], axes[:, handle.axes[1]]))
        elif handle.kind == "centre" and self.mode == "move":
            start = self._plane_hit(px, self._view_normal())
        else:
            start = px
        paths = tuple(self.session.selection.paths)
        view_size = self._world_per_pixel(self._pivot) * self.view.renderer.GetSize()[1]
        self.drag = Drag(handle, self.mode, self._pivot.copy(), axes.copy(), px, start, paths, grid=grid_step(view_size))
        if self._cells() <= FULL_PREVIEW_CELLS and not self._vertex_parts():
            test = selection_test(paths)
            self.drag.actors = [b.actor for b in self.view.builder.built
                                if isinstance(b.actor, vtk.vtkActor) and all(test(it.path) for it in b.items)]
        self.preview_ms = []
        self._say()

    def _cells(self) -> int:
        return sum(len(it.cells) for b in self.view.builder.built for it in b.items)

    def update(self, pos, modifiers=Qt.KeyboardModifier.NoModifier) -> None:
        """The mouse moved to ``pos`` while dragging: new value, new preview (the document is untouched)."""
        drag = self.drag
        if drag is None or drag.typed:
            return
        snap = bool(modifiers & Qt.KeyboardModifier.ControlModifier)
        value = self._value_at(self._device(pos), snap)
        if value is not None:
            self._set_value(value)

    def _value_at(self, px: np.ndarray, snap: bool) -> tuple | None:
        drag, axes = self.drag, self.drag.frame
        kind = drag.handle.kind
        if drag.mode == "move":
            if kind == "axis":
                t = self._axis_param(px, axes[:, drag.handle.axes[0]])
                if t is None or drag.start_hit is None:
                    return None
                value = (t - float(drag.start_hit[0]),)
            else:
                normal = (np.cross(axes[:, drag.handle.axes[0]], axes[:, drag.handle.axes[1]]) if kind == "plane"
                          else self._view_normal())
                hit = self._plane_hit(px, normal)
                if hit is None or drag.start_hit is None:
                    return None
                delta = hit - drag.start_hit
                value = (tuple(float(np.dot(delta, axes[:, a])) for a in drag.handle.axes) if kind == "plane"
                         else tuple(float(v) for v in axes.T @ delta))
            if snap:
                value = tuple(round(v / drag.grid) * drag.grid for v in value)
            return value
        centre = self._projector()(drag.pivot[None])[0]
        if drag.mode == "rotate":
            v = px - centre
            angle = math.degrees(math.atan2(-v[1], v[0]))
            step = (angle - drag.angle_prev + 180.0) % 360.0 - 180.0 if drag.value else 0.0
            if not drag.value:
                v0 = drag.start_px - centre
                drag.angle_prev = math.degrees(math.atan2(-v0[1], v0[0]))
                step = (angle - drag.angle_prev + 180.0) % 360.0 - 180.0
            drag.angle_prev = angle
            drag.angle_sum += step
            axis = axes[:, drag.handle.axes[0]]
            facing = float(np.dot(axis, -self._view_normal())) >= 0
            degrees = drag.angle_sum if facing else -drag.angle_sum
            if snap:
                degrees = round(degrees / ANGLE_SNAP) * ANGLE_SNAP
            return (degrees,)
        # scale
        if kind == "axis":
            a = axes[:, drag.handle.axes[0]]
            tip = self._projector()((drag.pivot + a * self._scale)[None])[0] - centre
            d0 = float(np.dot(drag.start_px - centre, tip))
            if abs(d0) < 1e-6:
                return None
            s = float(np.dot(px - centre, tip)) / d0
        else:
            d0 = float(np.linalg.norm(drag.start_px - centre))
            if d0 < 1e-6:
                return None
            s = float(np.linalg.norm(px - centre)) / d0
        if snap:
            s = round(s / SCALE_SNAP) * SCALE_SNAP
        if abs(s) < 1e-3:
            s = math.copysign(1e-3, s if s else 1.0)
        return (s,)

    def _set_value(self, value: tuple) -> None:
        drag = self.drag
        drag.value = tuple(float(v) for v in value)
        drag.matrix = self._matrix(drag)
        self._preview()
        self._say()

    def _matrix(self, drag: Drag) -> np.ndarray:
        """The preview's world matrix (column vectors) for the drag's value."""
        axes, h = drag.frame, drag.handle
        if drag.mode == "move":
            if h.kind == "axis":
                return translation(axes[:, h.axes[0]] * drag.value[0])
            used = h.axes if h.kind == "plane" else (0, 1, 2)
            return translation(sum(axes[:, a] * v for a, v in zip(used, drag.value)))
        if drag.mode == "rotate":
            return about(drag.pivot, rotation(axes[:, h.axes[0]], drag.value[0]))
        factors = self._factors(drag)
        s = np.eye(4)
        s[:3, :3] = axes @ np.diag(factors) @ axes.T
        return about(drag.pivot, s)

    @staticmethod
    def _factors(drag: Drag) -> np.ndarray:
        factors = np.ones(3)
        if drag.handle.kind == "axis":
            factors[drag.handle.axes[0]] = drag.value[0]
        else:
            factors[:] = drag.value[0]
        return factors

    def _preview(self) -> None:
        """Show the drag's matrix: on the overlays always, on the real actors when the scene is cheap.

        The matrices are set at once (any frame drawn from now on shows them); the frame itself is drawn
        once per event-loop turn, so a burst of mouse moves costs one frame, not one each.
        """
        self._preview_t0 = time.perf_counter()
        vm = vtk_matrix(self.drag.matrix)
        for actor in self._followers():
            actor.SetUserMatrix(vm)
        for actor in self.drag.actors:
            actor.SetUserMatrix(vm)
        self._frame_timer.start()

    def _draw_preview(self) -> None:
        drag = self.drag
        if drag is None:
            return
        t0 = min(self._preview_t0, time.perf_counter())
        self._fit()
        if drag.actors:
            self.view._render()
        elif self.view._backdrop_ready():
            self.view._overlay_frame()
        else:
            self.view._render()
        self.last_preview_ms = (time.perf_counter() - t0) * 1000
        self.preview_ms.append(self.last_preview_ms)

    def _followers(self) -> list:
        """The selection's overlays (highlight wireframe or box, picked parts) that move with the preview."""
        return list(self.view.highlight.actors) + list(getattr(self.view.picking, "_part_actors", []))

    def _restore(self) -> None:
        drag = self.drag
        for actor in self._followers():
            actor.SetUserMatrix(None)
        if drag is not None:
            for actor in drag.actors:
                actor.SetUserMatrix(None)

    def cancel(self) -> None:
        """Escape: the preview goes, the document was never touched."""
        if self.drag is None:
            return
        moved = bool(self.drag.actors)
        self._frame_timer.stop()
        self._restore()
        self.drag = None
        self._fit()
        self._show_status("Transform cancelled")
        if moved:
            self.view._render()
        else:
            self.view.request_overlay_frame()

    def finish(self) -> bool:
        """Release: push the drag's command (one undo step); False when nothing changed or it was refused."""
        drag = self.drag
        if drag is None:
            return False
        t0 = time.perf_counter()
        self._frame_timer.stop()
        if drag.typed:
            typed = self._parse(drag.typed)
            if typed is not None:
                drag.value = typed
                drag.matrix = self._matrix(drag)
        self._restore()
        self.drag = None
        command = self._command(drag) if drag.value and not np.allclose(drag.matrix, np.eye(4)) else None
        ok = command is not None and self.session.push(command)
        after = getattr(command, "selection_after", None)
        if ok and after and not self.session.selection.parts:
            self.session.selection.set(after)  # the same objects, even once wrapped in a group
        self.last_release_ms = (time.perf_counter() - t0) * 1000
        self._mark()
        if not ok:
            if drag.actors:
                self.view._render()
            self._show_status("" if command is None else "Transform refused")
        else:
            self._show_status(f"{self._describe(drag)}  ({self.last_release_ms:.0f} ms)")
        return ok

    def _command(self, drag: Drag):
        """The model command for the drag: picked vertices move their points, else the objects move.

        Everything goes through :func:`transform_edit.transform` (or ``transform_parts``) with the very
        matrix the preview showed (3DMF's row-vector form is its transpose).
        """
        from threedmf.model import transform_edit as te

        doc = self.session.doc
        parts = list(self.session.selection.parts)
        if parts and self.part_editor is not None:
            return self.part_editor(doc, parts, drag.matrix)
        world = drag.matrix.T.copy()
        text = drag.mode.capitalize()
        vertices = self._vertex_parts()
        if vertices:
            return te.transform_parts(doc, vertices, world, text=f"{text} vertices")
        return te.transform(doc, list(drag.paths), world, text=text)

    # -- typed values and status -------------------------------------------------------------
    def _parse(self, text: str) -> tuple | None:
        """The typed numbers as the drag's value (comma separated for a plane or the centre)."""
        drag = self.drag
        try:
            numbers = tuple(float(v) for v in text.split(",") if v.strip() not in ("", "-", "."))
        except ValueError:
            return None
        if not numbers:
            return None
        width = 1
        if drag is not None and drag.mode == "move" and drag.handle.kind != "axis":
            width = len(drag.handle.axes) if drag.handle.kind == "plane" else 3
        return (numbers + (0.0,) * width)[:width]

    def type_key(self, text: str) -> None:
        """A key typed while dragging: digits build the exact value (Backspace removes one)."""
        drag = self.drag
        if drag is None:
            return
        drag.typed = drag.typed[:-1] if text == "\b" else drag.typed + text
        value = self._parse(drag.typed)
        if value is not None:
            drag.value = value
            drag.matrix = self._matrix(drag)
            self._preview()
        self._say()

    def _describe(self, drag: Drag) -> str:
        names = "XYZ"
        h = drag.handle
        where = "".join(names[a] for a in h.axes) if h.axes else ("view plane" if drag.mode == "move" else "uniform")
        frame = "local" if not np.allclose(drag.frame, np.eye(3)) else "world"
        numbers = ", ".join(f"{v:.4g}" for v in drag.value) if drag.value else "0"
        unit = "°" if drag.mode == "rotate" else ("×" if drag.mode == "scale" else "")
        return f"{drag.mode.capitalize()} {where} ({frame}): {numbers}{unit}"

    def _say(self) -> None:
        drag = self.drag
        text = self._describe(drag)
        if drag.typed:
            text += f"   typed: {drag.typed}_  (Enter applies, Esc cancels)"
        else:
            text += "   (Ctrl snaps, type a number, Esc cancels)"
        self._show_status(text)

    def _show_status(self, text: str) -> None:
        self.status_text = text
        self.status.emit(text)
        window = self.view.window()
        if isinstance(window, QMainWindow):
            if text:
                window.statusBar().showMessage(text, 0 if self.drag is not None else 5000)
            else:
                window.statusBar().clearMessage()

    # -- events ---------------------------------------------------------------------------------
    def eventFilter(self, obj: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt's name
        kind = event.type()
        drag = self.drag
        if drag is not None:
            if kind == QEvent.Type.ShortcutOverride:
                event.accept()  # digits, Escape and Enter belong to the drag, not to the view's shortcuts
                return True
            if kind == QEvent.Type.KeyPress:
                return self._key(event)
            if kind == QEvent.Type.MouseMove:
                self.update(event.position().toPoint(), event.modifiers())
                return True
            if kind == QEvent.Type.MouseButtonRelease and event.button() == Qt.MouseButton.LeftButton:
                self.update(event.position().toPoint(), event.modifiers())
                self.finish()
                return True
            if kind == QEvent.Type.MouseButtonPress and event.button() == Qt.MouseButton.RightButton:
                self.cancel()
                return True
            if kind in (QEvent.Type.MouseButtonPress, QEvent.Type.MouseButtonRelease, QEvent.Type.Wheel):
                return True
            return False
        if self.mode == "select" or not self._parts:
            return False
        if kind == QEvent.Type.MouseButtonPress and event.button() == Qt.MouseButton.LeftButton:
            pos = event.position().toPoint()
            handle = self.hit_test(pos.x(), pos.y())
            if handle is not None:
                self.begin(handle, pos)
                return True
        elif kind == QEvent.Type.MouseMove and not event.buttons():
            pos = event.position().toPoint()
            handle = self.hit_test(pos.x(), pos.y())
            if handle != self.hovered:
                self.hovered = handle
                self.view.request_overlay_frame()
        return False

    def _key(self, event) -> bool:
        key = event.key()
        if key == Qt.Key.Key_Escape:
            self.cancel()
        elif key in (Qt.Key.Key_Return, Qt.Key.Key_Enter):
            self.finish()
        elif key == Qt.Key.Key_Backspace:
            self.type_key("\b")
        elif event.text() and event.text() in TYPED_KEYS:
            self.type_key(event.text())
        return True

"""Picking in the 3D view: clicks, hover preselection, box selection, and the part highlights.

The hit test is the model's (``threedmf.model.pick``): the file's
PickPartsStyle and PickIDStyle decide what a click reports, unless the
toolbar forces a part kind or restricts the pick to one pick ID.  The view
contributes only the ray through the clicked pixel (``picking.ray_at``) and
the drawing: the selected part and the preselected (hovered) object or part
are overlays in the view's overlay layer, so showing them redraws only that
layer over the saved scene image.
"""
from __future__ import annotations

import numpy as np
import pyvista as pv
from .vtk_light import vtk
from PySide6.QtCore import QEvent, QObject, QPoint, QRect, QSize, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QComboBox, QLabel, QRubberBand, QSpinBox

from threedmf.model.pick import MODES, Hit, pick_index, pick_ray
from threedmf.model.selection import PartRef

from .background import Control, Task, run_in_background
from .highlight import outline_box, overlay_actor
from .picking import ray_at

SELECTED_PART = (1.0, 0.2, 0.9)  # magenta: apart from the amber object highlight
PRESELECT = (0.3, 0.9, 1.0)  # cyan
MODE_TEXT = {"file": "Pick: as in file", "object": "Objects", "face": "Faces", "edge": "Edges", "vertex": "Vertices"}
HOVER_DELAY_MS = 40
WARM_CELLS = 200_000  # items this large get their pick index built in the background after a (re)build


class PickController(QObject):
    """Owns the view's pick settings and overlays; ``hits_changed(hits, where)`` after every click."""

    hits_changed = Signal(object, str)
    hover_changed = Signal(object)  # the preselected Hit under the mouse, or None (the status bar shows it)

    def __init__(self, view):
        super().__init__(view)
        self.view = view
        self.session = view.session
        self.mode = "file"
        self.pick_id: int | None = None
        self.last_hits: list[Hit] = []
        self.hovered: Hit | None = None
        self.box_select = False
        self._band: QRubberBand | None = None
        self._band_start: QPoint | None = None
        self._hover_at: QPoint | None = None
        self._part_actors: list[vtk.vtkProp] = []
        self._hover_actors: list[vtk.vtkProp] = []
        self._warming: Task | None = None  # the pick-index warm-up of the current scene
        self._hover_timer = QTimer(self)
        self._hover_timer.setSingleShot(True)
        self._hover_timer.setInterval(HOVER_DELAY_MS)
        self._hover_timer.timeout.connect(self._hover_now)
        self._make_tools()
        view.plotter.setMouseTracking(True)
        view.plotter.installEventFilter(self)
        self.session.part_changed.connect(self._show_selected_parts)
        self.session.selection_changed.connect(lambda added, removed: self._show_selected_parts())
        self.session.replaced.connect(self._forget)

    # -- toolbar ---------------------------------------------------------------------------
    def _make_tools(self) -> None:
        bar = self.view.toolbar
        bar.addSeparator()
        self.mode_box = QComboBox()
        self.mode_box.setObjectName("pickMode")
        self.mode_box.setToolTip("What a click picks: as the file's PickPartsStyle says, or always objects, faces, "
                                 "edges or vertices")
        for mode in MODES:
            self.mode_box.addItem(MODE_TEXT[mode], mode)
        self.mode_box.currentIndexChanged.connect(lambda i: self.set_mode(self.mode_box.itemData(i)))
        bar.addWidget(self.mode_box)
        label = QLabel(" Pick ID ")
        bar.addWidget(label)
        self.id_box = QSpinBox()
        self.id_box.setObjectName("pickIdFilter")
        self.id_box.setRange(-1, 2_147_483_647)
        self.id_box.setSpecialValueText("any")
        self.id_box.setValue(-1)
        self.id_box.setToolTip("Only pick objects tagged with this PickIDStyle id")
        self.id_box.valueChanged.connect(lambda v: self.set_pick_id(None if v < 0 else v))
        bar.addWidget(self.id_box)
        self.box_action = QAction("Box Select", self.view)
        self.box_action.setObjectName("view_box_select")
        self.box_action.setCheckable(True)
        self.box_action.setShortcut(QKeySequence("B"))
        self.box_action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        self.box_action.setToolTip("Drag a rectangle to select the objects (or, in a part mode, the parts) inside it")
        self.box_action.toggled.connect(self._set_box_select)
        self.view.addAction(self.box_action)
        bar.addAction(self.box_action)

    def set_mode(self, mode: str) -> None:
        if mode not in MODES:
            raise ValueError(f"pick mode must be one of {', '.join(MODES)}")
        self.mode = mode
        self.mode_box.setCurrentIndex(MODES.index(mode))

    def set_pick_id(self, pick_id: int | None) -> None:
        self.pick_id = pick_id
        self.id_box.setValue(-1 if pick_id is None else int(pick_id))

    def _set_box_select(self, on: bool) -> None:
        self.box_select = on
        self.view.plotter.setCursor(Qt.CursorShape.CrossCursor if on else Qt.CursorShape.ArrowCursor)

    # -- picking ----------------------------------------------------------------------------
    def pick(self, x: float, y: float, pick_id: int | None = None, mode: str | None = None) -> list[Hit]:
        """Every hit under widget point (x, y) of the viewport, nearest first (``pick_id``: only that ID)."""
        scene = self.view.builder.scene
        if scene is None:
            return []
        dpr = self.view.plotter.devicePixelRatioF()
        origin, direction, tolerance, slope = ray_at(self.view.renderer, x * dpr, y * dpr)
        return self.pick_ray(origin, direction, pick_id, mode, tolerance, slope)

    def pick_ray(self, origin, direction, pick_id: int | None = None, mode: str | None = None,
                 tolerance: float = 0.0, slope: float = 0.0) -> list[Hit]:
        """Hits along a world ray, with the view's hidden objects left out and its pick settings applied."""
        scene = self.view.builder.scene
        if scene is None:
            return []
        pid = self.pick_id if pick_id is None else pick_id
        return pick_ray(scene, origin, direction, pid, mode or self.mode, tolerance, slope, skip=self.session.hidden)

    def click(self, x: float, y: float, modifiers=Qt.KeyboardModifier.NoModifier) -> list[Hit]:
        """A click: list the hits, select the nearest (Ctrl toggles, Shift adds), empty space clears."""
        hits = self.pick(x, y)
        self.last_hits = hits
        self.hits_changed.emit(hits, f"{int(x)}, {int(y)}")
        ctrl = bool(modifiers & Qt.KeyboardModifier.ControlModifier)
        shift = bool(modifiers & Qt.KeyboardModifier.ShiftModifier)
        hit = hits[0] if hits else None
        # the model's click rules (model.selection.click_result), reported as one selection change
        self.session.selection.click(None if hit is None else hit.path, None if hit is None else part_of(hit),
                                     toggle=ctrl, extend=shift)
        return hits

    # -- box selection ------------------------------------------------------------------------
    def select_box(self, rect: QRect, modifiers=Qt.KeyboardModifier.NoModifier) -> None:
        """Select what lies inside a widget rectangle: objects, or in a part mode the faces, edges or vertices."""
        scene = self.view.builder.scene
        if scene is None:
            return
        dpr = self.view.plotter.devicePixelRatioF()
        width, height = self.view.renderer.GetSize()
        to_pixels = _world_to_pixels(self.view.renderer, width, height)
        lo = np.array([rect.left(), rect.top()], float) * dpr
        hi = np.array([rect.right() + 1, rect.bottom() + 1], float) * dpr
        paths: list[tuple] = []
        parts: list[PartRef] = []
        kind = None if self.mode in ("file", "object") else self.mode
        hidden = self.session.hidden
        for item in scene.items:
            if not item.pickable or (self.pick_id is not None and item.pick_id != self.pick_id) or not len(item.points):
                continue
            if hidden and any(item.path[:k] in hidden for k in range(1, len(item.path) + 1)):
                continue
            found = _inside_box(item, kind, to_pixels, lo, hi)
            if found is None:
                continue
            paths.append(item.path)
            parts.extend(PartRef(item.path, kind, int(i)) for i in found)
        self.session.selection.select_box(paths, parts, extend=bool(modifiers & Qt.KeyboardModifier.ShiftModifier))

    # -- overlays -------------------------------------------------------------------------------
    def _show_selected_parts(self, *_) -> None:
        for actor in self._part_actors:
            self.view.overlay.RemoveViewProp(actor)
        self._part_actors = []
        scene = self.view.builder.scene
        if scene is not None:
            for part in self.session.selection.parts:
                item = next((it for it in scene.items if it.path == tuple(part.path)), None)
                if item is not None:
                    self._part_actors.extend(part_actors(item, part.kind, part.index, SELECTED_PART))
        for actor in self._part_actors:
            self.view.overlay.AddViewProp(actor)
        self.view.request_overlay_frame()

    def _show_hover(self, hit: Hit | None) -> None:
        same = (hit is None and self.hovered is None) or (
            hit is not None and self.hovered is not None and (hit.path, hit.part, hit.index) ==
            (self.hovered.path, self.hovered.part, self.hovered.index))
        if same:
            return
        self.hovered = hit
        self.hover_changed.emit(hit)
        for actor in self._hover_actors:
            self.view.overlay.RemoveViewProp(actor)
        self._hover_actors = []
        scene = self.view.builder.scene
        if hit is not None and scene is not None and 0 <= hit.item < len(scene.items):
            item = scene.items[hit.item]
            if hit.part == "object":
                self._hover_actors = [object_actor(item, PRESELECT)]
            else:
                self._hover_actors = part_actors(item, hit.part, hit.index, PRESELECT)
        for actor in self._hover_actors:
            self.view.overlay.AddViewProp(actor)
        self.view.request_overlay_frame()

    def _hover_now(self) -> None:
        if self._hover_at is None or self.view.building:
            return
        hits = self.pick(self._hover_at.x(), self._hover_at.y())
        self._show_hover(hits[0] if hits else None)

    def _forget(self) -> None:
        self.last_hits = []
        self.hovered = None
        for actor in self._hover_actors + self._part_actors:
            self.view.overlay.RemoveViewProp(actor)
        self._hover_actors, self._part_actors = [], []

    def scene_built(self) -> None:
        """Build big items' pick indexes in the background so the first click on them is quick."""
        self._forget()
        scene = self.view.builder.scene
        if scene is None:
            return
        if self._warming is not None:
            self._warming.cancel()  # the previous scene's items no longer matter
            self._warming = None
        big = [item for item in scene.items if item.kind == "triangles" and len(item.cells) >= WARM_CELLS]
        if big:
            self._warming = run_in_background(lambda control: _warm(big, control), name="pick-index")

    # -- mouse ------------------------------------------------------------------------------------
    def eventFilter(self, obj: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt's name
        kind = event.type()
        if kind == QEvent.Type.MouseMove and not event.buttons():
            self._hover_at = event.position().toPoint()
            self._hover_timer.start()
        elif kind == QEvent.Type.Leave:
            self._hover_at = None
            self._hover_timer.stop()
            self._show_hover(None)
        elif self.box_select and event.type() in (QEvent.Type.MouseButtonPress, QEvent.Type.MouseMove,
                                                  QEvent.Type.MouseButtonRelease):
            return self._box_event(event)
        return False

    def _box_event(self, event) -> bool:
        kind = event.type()
        point = event.position().toPoint()
        if kind == QEvent.Type.MouseButtonPress and event.button() == Qt.MouseButton.LeftButton:
            self._band_start = point
            if self._band is None:
                self._band = QRubberBand(QRubberBand.Shape.Rectangle, self.view.plotter)
            self._band.setGeometry(QRect(point, QSize()))
            self._band.show()
            return True
        if kind == QEvent.Type.MouseMove and self._band_start is not None:
            self._band.setGeometry(QRect(self._band_start, point).normalized())
            return True
        if kind == QEvent.Type.MouseButtonRelease and self._band_start is not None:
            rect = QRect(self._band_start, point).normalized()
            self._band.hide()
            self._band_start = None
            self.select_box(rect, event.modifiers())
            self.box_action.setChecked(False)
            return True
        return False


# -- helpers ------------------------------------------------------------------------------------------

def part_of(hit: Hit) -> PartRef | None:
    return None if hit.index is None or hit.part == "object" else PartRef(hit.path, hit.part, hit.index)


def _warm(items, control: Control | None = None) -> None:
    for item in items:
        if control is not None and control.cancelled:
            return
        index = pick_index(item)
        index.intersect(np.zeros(3), np.array([0.0, 0.0, 1.0]))  # builds the chunk boxes


def _world_to_pixels(renderer: vtk.vtkRenderer, width: int, height: int):
    """A function mapping (n, 3) world points to (n, 2) pixel positions (top-left origin) and a front mask."""
    cam = renderer.GetActiveCamera()
    m = cam.GetCompositeProjectionTransformMatrix(width / max(height, 1), -1.0, 1.0)
    matrix = np.array([[m.GetElement(i, j) for j in range(4)] for i in range(4)])

    def project(points: np.ndarray):
        h = np.c_[points, np.ones(len(points))] @ matrix.T
        w = h[:, 3]
        front = w > 1e-12
        ndc = h[:, :3] / np.where(front, w, 1.0)[:, None]
        px = np.c_[(ndc[:, 0] + 1) * 0.5 * width, (1 - ndc[:, 1]) * 0.5 * height]
        return px, front & (np.abs(ndc[:, 2]) <= 1)

    return project


def _inside_box(item, kind: str | None, project, lo, hi) -> list[int] | None:
    """None when nothing of ``item`` is in the box; else the part indices inside (empty list for objects)."""
    from threedmf.model.pick import part_mask

    px, front = project(item.points)
    inside = front & np.all((px >= lo) & (px <= hi), axis=1)
    if not inside.any():
        return None
    if kind is None or not part_mask(item, kind):
        return []
    index = pick_index(item)
    if kind == "vertex":
        return sorted(set(index.vertex_ids[inside].tolist()))
    cells = np.asarray(item.cells).reshape(len(item.cells), -1)
    if kind == "face":
        return sorted(set(np.asarray(item.cell_parts)[inside[cells].all(axis=1)].tolist())) or None
    ends = [(int(a), int(b)) for a, b in _cell_edges(cells) if inside[a] and inside[b]]
    found = {index.edge_number((int(index.vertex_ids[a]), int(index.vertex_ids[b]))) for a, b in ends}
    found.discard(-1)
    return sorted(found) or None


def _cell_edges(cells: np.ndarray) -> np.ndarray:
    if cells.shape[1] == 2:
        return cells
    return np.concatenate([cells[:, [0, 1]], cells[:, [1, 2]], cells[:, [2, 0]]])


def object_actor(item, color) -> vtk.vtkActor:
    """A thin wireframe of a whole item (or its outline box when it is huge)."""
    if len(item.cells) > 50_000:
        return overlay_actor(outline_box(item.points.min(axis=0), item.points.max(axis=0)), color, width=2.0)
    return overlay_actor(_polydata(item.points, np.asarray(item.cells).reshape(len(item.cells), -1)), color, wire=True)


def part_actors(item, kind: str, index: int, color) -> list[vtk.vtkActor]:
    """Overlay actors drawing one face, edge or vertex of ``item`` (3DMF numbering)."""
    pidx = pick_index(item)
    if kind == "face":
        cells = np.asarray(item.cells).reshape(len(item.cells), -1)
        chosen = cells[np.asarray(item.cell_parts) == index]
        if not len(chosen):
            return []
        fill = overlay_actor(_polydata(item.points, chosen), color, opacity=0.45)
        ring = pidx.face_ring(int(index)) if chosen.shape[1] == 3 else np.unique(chosen)
        outline = overlay_actor(_polydata(item.points, np.c_[ring, np.roll(ring, -1)]), color, width=3.0)
        return [fill, outline]
    if kind == "vertex":
        where = np.flatnonzero(pidx.vertex_ids == index)
        if not len(where):
            return []
        dot = _polydata(item.points[where[:1]], np.zeros((1, 1), np.int64))
        return [overlay_actor(dot, color, point=12.0, spheres=True)]
    if kind == "edge":
        cells = np.asarray(item.cells).reshape(len(item.cells), -1)
        if item.kind == "lines":
            chosen = cells[np.asarray(item.cell_parts) == index]
        else:
            edges = _cell_edges(cells)
            ids = pidx.vertex_ids[edges]
            keys = np.minimum(ids[:, 0], ids[:, 1]) << 32 | np.maximum(ids[:, 0], ids[:, 1])
            key = pidx.edge_key(int(index))
            if key is None:
                return []
            chosen = edges[keys == key][:1]
        if not len(chosen):
            return []
        return [overlay_actor(_polydata(item.points, chosen), color, width=4.0)]
    return []


def _polydata(points: np.ndarray, cells: np.ndarray) -> pv.PolyData:
    cells = np.asarray(cells, np.int64)
    poly = pv.PolyData()
    poly.points = np.ascontiguousarray(points, np.float64)
    array = pv.CellArray.from_regular_cells(np.ascontiguousarray(cells))
    if cells.shape[1] == 3:
        poly.SetPolys(array)
    elif cells.shape[1] == 2:
        poly.SetLines(array)
    else:
        poly.SetVerts(array)
    return poly

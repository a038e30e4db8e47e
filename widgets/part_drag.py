"""Dragging picked vertices in the 3D view (issue 12 point 2).

A left press on one of the selection's picked vertices (vertex parts) starts a
drag: every picked vertex follows the mouse together, in the plane through the
grabbed vertex facing the camera, or along ``axis`` when one is set (a handle's
axis).  Each mouse move pushes :func:`threedmf.model.part_edit.move_picked_vertices`
with the drag's own control key, so the history merges the drag into one undo
step and the view redraws each step as a live preview; Escape during the drag puts
the vertices back.
"""
from __future__ import annotations

import itertools

import numpy as np
from PySide6.QtCore import QEvent, QObject, Qt

from threedmf.model import part_edit
from threedmf.model.measure import point_of_hit

from .picking import ray_at

_SERIAL = itertools.count(1)


class PartDragController(QObject):
    """Event filter on the view's render widget; installed after the view's own so it sees presses first."""

    def __init__(self, view):
        super().__init__(view)
        self.view = view
        self.axis: np.ndarray | None = None  # a unit world axis to constrain drags to (None: the view plane)
        self.enabled = True
        self._plane: tuple[np.ndarray, np.ndarray] | None = None  # (point, normal) of the drag
        self._last: np.ndarray | None = None
        self._control: str | None = None
        self.steps = 0  # commands pushed by the current or last drag
        self._moved = False  # the picked vertices' markers must follow the next evaluation
        view.plotter.installEventFilter(self)
        view.evaluated.connect(self._follow)

    def _follow(self, *_) -> None:
        """Redraw the picked-part markers over the moved vertices once the view has re-evaluated them."""
        if self._moved:
            self._moved = False
            self.view.picking._show_selected_parts()

    @property
    def dragging(self) -> bool:
        return self._plane is not None

    def _vertex_parts(self):
        return [p for p in self.view.session.selection.parts if p.kind == "vertex"]

    def _world_at(self, x: float, y: float) -> np.ndarray | None:
        dpr = self.view.plotter.devicePixelRatioF()
        origin, direction, _, _ = ray_at(self.view.renderer, x * dpr, y * dpr)
        point, normal = self._plane
        denom = float(np.dot(direction, normal))
        if abs(denom) < 1e-12:
            return None
        return origin + direction * (float(np.dot(point - origin, normal)) / denom)

    def start(self, x: float, y: float) -> bool:
        """Begin a drag if (x, y) is on a picked vertex; True when it began."""
        picked = self._vertex_parts()
        if not self.enabled or not picked:
            return False
        hits = self.view.picking.pick(x, y, mode="vertex")
        hit = hits[0] if hits else None
        if hit is None or hit.part != "vertex" or not any(p.path == hit.path and p.index == hit.index for p in picked):
            return False
        anchor = point_of_hit(self.view.builder.scene, hit)
        normal = np.asarray(self.view.renderer.GetActiveCamera().GetDirectionOfProjection(), np.float64)
        self._plane = (anchor, normal / (np.linalg.norm(normal) or 1.0))
        self._last = anchor
        self._control = f"vertex-drag-{next(_SERIAL)}"
        self.steps = 0
        return True

    def move(self, x: float, y: float) -> None:
        """One mouse move of the drag: push the step since the last one (merged into the drag's undo step)."""
        if self._plane is None:
            return
        here = self._world_at(x, y)
        if here is None:
            return
        step = here - self._last
        if self.axis is not None:
            axis = np.asarray(self.axis, np.float64)
            axis = axis / (np.linalg.norm(axis) or 1.0)
            step = axis * float(np.dot(step, axis))
        if not np.any(step):
            return
        try:
            command = part_edit.move_picked_vertices(self.view.session.doc, self._vertex_parts(), step, self._control)
        except part_edit.CommandError as exc:
            self.view.session.refused.emit(str(exc))
            self.finish()
            return
        if command is not None and self.view.session.push(command):
            self._last = self._last + step
            self.steps += 1
            self._moved = True

    def finish(self) -> None:
        self._plane = self._last = None
        self._control = None

    def eventFilter(self, obj: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt's name
        kind = event.type()
        if kind == QEvent.Type.MouseButtonPress and event.button() == Qt.MouseButton.LeftButton \
                and not event.modifiers():
            p = event.position()
            return self.start(p.x(), p.y())
        if self._plane is None:
            return False
        if kind == QEvent.Type.MouseMove:
            p = event.position()
            self.move(p.x(), p.y())
            return True
        if kind == QEvent.Type.MouseButtonRelease and event.button() == Qt.MouseButton.LeftButton:
            self.finish()
            return True
        if kind == QEvent.Type.KeyPress and event.key() == Qt.Key.Key_Escape:
            self.cancel()
            return True
        return False

    def cancel(self) -> None:
        """Escape during a drag: the vertices go back where they were (the drag's one merged step is undone)."""
        if self._plane is not None and self.steps:
            self.view.session.undo()
        self.steps = 0
        self.finish()

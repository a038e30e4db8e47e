"""Measure (M) in the 3D view (issue 12 point 3): picks add points, the view shows the line and its value.

While measuring, every click's nearest hit adds a point (a picked vertex snaps
to the vertex; anything else adds the ray's hit position).  Two points show a
distance, three the angle at the middle one; a fourth starts again.  The line
and a label are overlays in the view's overlay layer; the same text goes to
``text_changed`` and the window's status bar.
"""
from __future__ import annotations

import numpy as np
from .vtk_light import vtk
from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMainWindow

from threedmf.model.measure import Measurement, point_of_hit

from .highlight import overlay_actor
from .view_picking import _polydata

MEASURE_COLOR = (1.0, 0.85, 0.1)  # yellow: apart from the selection's amber and the parts' magenta


class MeasureController(QObject):
    """The Measure action (M, checkable) and its overlay; points come from the view's clicks."""

    text_changed = Signal(str)

    def __init__(self, view):
        super().__init__(view)
        self.view = view
        self.measurement = Measurement()
        self._actors: list[vtk.vtkProp] = []
        self.action = QAction("Measure", view)
        self.action.setObjectName("view_measure")
        self.action.setCheckable(True)
        self.action.setShortcut(QKeySequence("M"))
        self.action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        self.action.setToolTip("click two points for their distance, three for the angle at the middle one")
        self.action.toggled.connect(self._toggled)
        view.addAction(self.action)
        view.toolbar.addAction(self.action)
        view.picking.hits_changed.connect(self._on_hits)
        view.session.replaced.connect(lambda *_: self.clear())

    @property
    def active(self) -> bool:
        return self.action.isChecked()

    def text(self) -> str:
        return self.measurement.text()

    def _toggled(self, on: bool) -> None:
        self.measurement.clear()
        self._show()
        self._say(self.text() if on else "")

    def clear(self) -> None:
        self.measurement.clear()
        self._show()

    def add_point(self, point) -> None:
        """Add a world point to the measurement (what a pick does while measuring)."""
        self.measurement.add(point)
        self._show()
        self._say(self.text())

    def _on_hits(self, hits, _where) -> None:
        if self.active and hits:
            self.add_point(point_of_hit(self.view.builder.scene, hits[0]))

    def _say(self, text: str) -> None:
        self.text_changed.emit(text)
        window = self.view.window()
        if isinstance(window, QMainWindow) and text:
            window.statusBar().showMessage(text)

    def _show(self) -> None:
        overlay = self.view.overlay
        for actor in self._actors:
            overlay.RemoveViewProp(actor)
        self._actors = []
        pts = self.measurement.points
        if pts:
            points = np.array(pts, np.float64)
            dots = overlay_actor(_polydata(points, np.arange(len(points)).reshape(-1, 1)), MEASURE_COLOR, point=9.0)
            self._actors.append(dots)
            if len(points) >= 2:
                segments = np.array([[i, i + 1] for i in range(len(points) - 1)], np.int64)
                self._actors.append(overlay_actor(_polydata(points, segments), MEASURE_COLOR, width=2.5))
                label = vtk.vtkBillboardTextActor3D()
                label.SetInput(self.text().removeprefix("Measure: "))
                label.SetPosition(*(points[1] if len(points) == 3 else points.mean(axis=0)))
                label.GetTextProperty().SetColor(*MEASURE_COLOR)
                label.GetTextProperty().SetFontSize(16)
                label.PickableOff()
                self._actors.append(label)
        for actor in self._actors:
            overlay.AddViewProp(actor)
        self.view.request_overlay_frame()

"""The 3D viewport widget: VTK's own Qt widget with one renderer, without ``pyvista.plotting``.

Why not ``pyvistaqt.QtInteractor``: it builds on ``pyvista.plotting``, whose import loads matplotlib
(``pyvista.plotting.colors`` imports ``matplotlib.pyplot`` at module level) and every VTK module, about
two seconds before the editor's first frame, for plotting helpers the view never calls.  This class keeps
the few names the view and its controllers use (``renderer``, ``render_window``, ``iren`` with
``interactor`` and ``add_observer``, ``render``, ``show_axes``/``hide_axes``, ``close``), so they run
unchanged on either widget.
"""
from __future__ import annotations

import vtkmodules.qt

vtkmodules.qt.PyQtImpl = "PySide6"  # before the widget module reads it: the editor is PySide6 only

import vtkmodules.vtkInteractionStyle  # noqa: E402,F401  (the interactor styles' object factory)
import vtkmodules.vtkRenderingOpenGL2  # noqa: E402,F401
from vtkmodules.qt.QVTKRenderWindowInteractor import QVTKRenderWindowInteractor  # noqa: E402

from .vtk_light import vtk  # noqa: E402


class _Interactor:
    """``iren`` as pyvista spells it: the vtkRenderWindowInteractor as ``interactor``, observers by name."""

    def __init__(self, interactor: vtk.vtkRenderWindowInteractor):
        self.interactor = interactor

    def add_observer(self, event: str, call) -> int:
        return self.interactor.AddObserver(event, call)

    def __getattr__(self, name: str):  # anything else: the VTK interactor's own method
        return getattr(self.interactor, name)


class ViewportWidget(QVTKRenderWindowInteractor):
    """A Qt widget drawing one vtkRenderer (more can be layered on ``render_window``), trackball orbit."""

    def __init__(self, parent=None, multi_samples: int = 0):
        super().__init__(parent)
        self.render_window = self.GetRenderWindow()
        self.render_window.SetMultiSamples(int(multi_samples))
        self.renderer = vtk.vtkRenderer()
        self.renderer.SetBackground(0.3, 0.3, 0.3)
        # no headlight of VTK's making before the scene's own lights arrive (a first paint would add one
        # that stays beside the file's lights); the scene builder switches it on for files without lights
        self.renderer.AutomaticLightCreationOff()
        self.render_window.AddRenderer(self.renderer)
        interactor = self.render_window.GetInteractor()
        style = vtk.vtkInteractorStyleTrackballCamera()
        style.SetDefaultRenderer(self.renderer)
        interactor.SetInteractorStyle(style)
        self.iren = _Interactor(interactor)
        self._axes = None
        self.Initialize()

    def render(self) -> None:
        self.render_window.Render()

    def show_axes(self) -> None:
        """A small orientation triad in the lower-left corner (widget made on first use)."""
        if self._axes is None:
            import vtkmodules.vtkInteractionWidgets as widgets
            import vtkmodules.vtkRenderingAnnotation as annotation

            self._axes = widgets.vtkOrientationMarkerWidget()
            self._axes.SetOrientationMarker(annotation.vtkAxesActor())
            self._axes.SetInteractor(self.iren.interactor)
            self._axes.SetViewport(0.0, 0.0, 0.2, 0.2)
            self.renderer.axes_widget = self._axes  # where pyvista keeps it (the view asks there)
        self._axes.SetEnabled(1)
        self._axes.InteractiveOff()

    def hide_axes(self) -> None:
        if self._axes is not None:
            self._axes.SetEnabled(0)

    def close(self) -> bool:
        """Release the OpenGL context before the widget goes (as pyvistaqt does), then close it."""
        if self._axes is not None:
            self._axes.SetEnabled(0)
            self._axes = None
        self.render_window.Finalize()
        return super().close()

"""Only the VTK modules the render, pick and view paths use, behind one ``vtk``-like namespace.

Why: ``import vtk`` loads every VTK module (about 0.8 s on the project's 2-core machine), while the
headless render needs a handful.  ``vtk.vtkActor`` and the like resolve here by looking through
:data:`MODULES` in order; ``vtkRenderingOpenGL2`` is always loaded because it registers the OpenGL
implementations (render window, mappers) behind the abstract classes of ``vtkRenderingCore``.
"""
from __future__ import annotations

import importlib
from types import ModuleType

import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (object factory overrides: windows, mappers)

MODULES = ("vtkCommonCore", "vtkCommonDataModel", "vtkCommonMath", "vtkCommonTransforms", "vtkCommonExecutionModel",
           "vtkRenderingCore", "vtkRenderingOpenGL2", "vtkFiltersCore", "vtkFiltersGeneral", "vtkIOImage",
           "vtkRenderingAnnotation", "vtkFiltersSources", "vtkInteractionStyle", "vtkRenderingFreeType",
           "vtkRenderingUI", "vtkFiltersExtraction", "vtkFiltersModeling", "vtkImagingCore")


class _LightVTK(ModuleType):
    """A module object resolving ``vtkSomething`` in the first of :data:`MODULES` that has it (then cached)."""

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        for module_name in MODULES:
            module = importlib.import_module(f"vtkmodules.{module_name}")
            if hasattr(module, name):
                value = getattr(module, name)
                setattr(self, name, value)
                return value
        raise AttributeError(f"{name} is in none of the VTK modules threedmf loads ({', '.join(MODULES)})")


vtk = _LightVTK("threedmf.widgets.vtk_light.vtk")

"""The selection drawn in the 3D view: bright overlays over the selected objects' cells.

Overlays are extra actors in the view's overlay renderer (a layer drawn over
the scene, without depth test), never touching the scene's own actors, so the
view can show a new selection by redrawing only the overlay over a saved
image of the scene: selecting costs milliseconds even when the scene takes a
fifth of a second to draw.  A single-object actor's overlay shares its
polydata (no copy); a merged actor's overlay takes the selected members'
cells out of it with one numpy mask over its ``item`` cell array.  Above
``HUGE`` cells a wireframe would cost more to draw than the object itself, so
a huge selection gets an outline box instead.
"""
from __future__ import annotations

import time
from collections.abc import Iterable

import numpy as np
import pyvista as pv
from .vtk_light import vtk
from vtkmodules.util.numpy_support import vtk_to_numpy

HIGHLIGHT = (1.0, 0.78, 0.0)  # amber: apart from QuickDraw 3D's default white and the grey background
HUGE = 50_000  # selected cells above which an outline box replaces the wireframe overlay (its first frame costs)
CACHED = 32  # wireframe overlays kept for reselection


def selection_test(paths: Iterable[tuple]):
    """A predicate on draw item paths: under a selected path, or holding one (its attribute set, say)."""
    selected = {tuple(p) for p in paths}
    inner = {p[:k] for p in selected for k in range(1, len(p))}

    def test(path: tuple) -> bool:
        if path in selected or path in inner:
            return True
        return any(path[:k] in selected for k in range(1, len(path)))

    return test


class SelectionHighlight:
    def __init__(self, renderer: vtk.vtkRenderer, builder, color=HIGHLIGHT):
        self.renderer = renderer
        self.builder = builder
        self.color = color
        self.paths: tuple = ()
        self.actors: list[vtk.vtkProp] = []  # the overlays now in the renderer
        self.outlined: list[tuple] = []  # paths of items shown by an outline box
        # wireframe overlays kept for reselection: their GPU buffers are what the first frame pays for
        self._cache: dict[tuple, tuple[vtk.vtkActor, int, vtk.vtkActor]] = {}
        self.last_ms = 0.0

    # -- public ----------------------------------------------------------------------------
    def show(self, paths: Iterable[tuple]) -> None:
        """Highlight the items selected by ``paths`` (replacing the previous highlight)."""
        t0 = time.perf_counter()
        self.clear()
        self.paths = tuple(tuple(p) for p in paths)
        live = {id(b.actor) for b in self.builder.built}
        self._cache = {key: entry for key, entry in self._cache.items() if key[0] in live}
        if self.paths:
            test = selection_test(self.paths)
            for b in self.builder.built:
                chosen = [k for k, item in enumerate(b.items) if test(item.path)]
                if chosen:
                    self._overlay(b, chosen)
        self.last_ms = (time.perf_counter() - t0) * 1000

    def refresh(self) -> None:
        """Rebuild the overlays after the scene's actors changed."""
        self.show(self.paths)

    def clear(self) -> None:
        for actor in self.actors:
            self.renderer.RemoveViewProp(actor)
        self.actors = []
        self.outlined = []

    def bounds(self) -> np.ndarray | None:
        """(2, 3) low and high corners of what is highlighted (for fit selection)."""
        test = selection_test(self.paths)
        pts = [(it.points.min(axis=0), it.points.max(axis=0)) for b in self.builder.built for it in b.items
               if len(it.points) and test(it.path)]
        if not pts:
            return None
        return np.array([np.min([p[0] for p in pts], axis=0), np.max([p[1] for p in pts], axis=0)])

    # -- overlays ------------------------------------------------------------------------
    def _overlay(self, b, chosen: list[int]) -> None:
        actor = b.actor
        items = [b.items[k] for k in chosen]
        if not isinstance(actor, vtk.vtkActor):  # a marker image: a box around its anchor point
            self._outline(items, pad=True)
            return
        poly = actor.GetMapper().GetInput()
        n_cells = sum(len(it.cells) for it in items)
        if n_cells > HUGE:
            # a whole actor's bounds are cached by VTK; numpy min/max over a million points costs ~30 ms
            self._outline(items, bounds=actor.GetBounds() if len(b.items) == 1 else None)
            return
        key = (id(actor), tuple(chosen) if len(chosen) < len(b.items) else None)
        cached = self._cache.get(key)
        if cached is not None and cached[0] is actor and cached[1] == poly.GetMTime():
            self._add(cached[2])
            return
        if len(chosen) < len(b.items):  # some members of a merged actor
            owner = vtk_to_numpy(poly.GetCellData().GetArray("item"))
            poly_mtime = poly.GetMTime()
            poly = _subset(poly, np.isin(owner, [b.indices[k] for k in chosen]), items[0].kind)
        else:
            poly_mtime = poly.GetMTime()
        over = self._wire(poly, items[0].kind)
        self._cache[key] = (actor, poly_mtime, over)
        while len(self._cache) > CACHED:
            self._cache.pop(next(iter(self._cache)))
        self._add(over)

    def _wire(self, poly: vtk.vtkPolyData, kind: str) -> vtk.vtkActor:
        if kind == "triangles":  # width 1: wider lines are drawn several times over in core GL
            return overlay_actor(poly, self.color, wire=True)
        if kind == "lines":
            return overlay_actor(poly, self.color, width=4.0)
        return overlay_actor(poly, self.color, point=8.0)

    def _outline(self, items, pad: bool = False, bounds=None) -> None:
        if bounds is not None:
            lo, hi = np.asarray(bounds[0::2]), np.asarray(bounds[1::2])
        else:
            lo = np.min([it.points.min(axis=0) for it in items], axis=0)
            hi = np.max([it.points.max(axis=0) for it in items], axis=0)
        if pad or np.any(hi - lo == 0):
            grow = max(float(np.max(hi - lo)) * 0.02, 1e-3)
            lo, hi = lo - grow, hi + grow
        self._add(overlay_actor(outline_box(lo, hi), self.color, width=3.0))
        self.outlined.extend(it.path for it in items)

    def _add(self, actor: vtk.vtkActor) -> None:
        self.renderer.AddViewProp(actor)
        self.actors.append(actor)


def _subset(poly: vtk.vtkPolyData, mask: np.ndarray, kind: str) -> vtk.vtkPolyData:
    """The cells of ``poly`` where ``mask`` holds, sharing its points (one numpy pass, no VTK filter)."""
    cells = {"triangles": poly.GetPolys(), "lines": poly.GetLines()}.get(kind, poly.GetVerts())
    width = {"triangles": 3, "lines": 2}.get(kind, 1)
    conn = vtk_to_numpy(cells.GetConnectivityArray()).reshape(-1, width)[mask]
    out = pv.PolyData()
    out.SetPoints(poly.GetPoints())
    array = pv.CellArray.from_regular_cells(np.ascontiguousarray(conn))
    if kind == "triangles":
        out.SetPolys(array)
    elif kind == "lines":
        out.SetLines(array)
    else:
        out.SetVerts(array)
    return out


def outline_box(lo, hi) -> vtk.vtkPolyData:
    """The twelve edges of the box from ``lo`` to ``hi``."""
    box = vtk.vtkOutlineSource()
    box.SetBounds(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])
    box.Update()
    return box.GetOutput()


def overlay_actor(poly, color, wire: bool = False, width: float = 1.0, opacity: float = 1.0, point: float = 0.0,
                  spheres: bool = False) -> vtk.vtkActor:
    """An unlit, unpickable actor in one colour for the overlay layer (selection, parts, preselection)."""
    mapper = vtk.vtkPolyDataMapper()
    mapper.SetInputData(poly)
    mapper.ScalarVisibilityOff()
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    actor.PickableOff()
    prop = actor.GetProperty()
    prop.SetColor(*color)
    prop.LightingOff()
    prop.SetLineWidth(width)
    prop.SetOpacity(opacity)
    if wire:
        prop.SetRepresentationToWireframe()
    if point:
        prop.SetRepresentationToPoints()
        prop.SetPointSize(point)
        prop.SetRenderPointsAsSpheres(spheres)
    return actor

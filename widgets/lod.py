"""Level of detail for orbiting big meshes: a decimated copy drawn while the mouse drags the camera.

Why: the CPU renderer draws a million triangles at about 6 frames a second, too slow to follow the
mouse.  After a build, each actor with more than :data:`MIN_CELLS` triangles gets a copy decimated by
vertex clustering (numpy, in a background thread: a 1M-triangle mesh takes a fraction of a second);
while the camera is being dragged (VTK's Start/EndInteractionEvent) the copy is drawn, and the full
mesh is back for the frame after release.  An edit changes the actor's polydata, which outdates its
copy: the edit is drawn at full detail at once and a new copy is made in the background.
"""
from __future__ import annotations

import threading

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

from .vtk_light import vtk

MIN_CELLS = 200_000  # actors with fewer triangles draw fast enough as they are
TARGET_CELLS = 25_000  # triangles in a decimated copy, about (a CPU renderer draws that at > 20 fps in 1280x800)


def cluster_decimate(points: np.ndarray, triangles: np.ndarray, target: int = TARGET_CELLS
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(kept point indices, new triangles over those points, indices of the kept source triangles).

    Vertex clustering: points are snapped to a grid, each occupied grid cell keeps its first point, and
    triangles whose corners fall into fewer than three cells vanish.  The grid is sized from a first try so
    that about ``target`` triangles stay.  Whole-array numpy throughout (no per-vertex Python)."""
    points = np.asarray(points, np.float64)
    triangles = np.asarray(triangles, np.int64).reshape(-1, 3)
    lo = points.min(axis=0)
    extent = float(np.max(points.max(axis=0) - lo)) or 1.0
    grid = max(4, int(np.sqrt(target) * 1.2))
    for _ in range(3):
        cell = np.floor((points - lo) / (extent / grid)).astype(np.int64)
        key = (cell[:, 0] * (grid + 1) + cell[:, 1]) * (grid + 1) + cell[:, 2]
        _, first, cluster = np.unique(key, return_index=True, return_inverse=True)
        mapped = cluster.reshape(-1)[triangles]
        keep = (mapped[:, 0] != mapped[:, 1]) & (mapped[:, 1] != mapped[:, 2]) & (mapped[:, 0] != mapped[:, 2])
        kept = int(keep.sum())
        if kept <= target * 1.5 or grid <= 4:
            break
        grid = max(4, int(grid * np.sqrt(target / kept)))
    return first, mapped[keep], np.flatnonzero(keep)


def decimated_polydata(poly: vtk.vtkPolyData, target: int = TARGET_CELLS) -> vtk.vtkPolyData | None:
    """A decimated copy of a triangle polydata with its point and cell arrays carried over (None: not triangles)."""
    polys = poly.GetPolys()
    n = poly.GetNumberOfCells()
    if polys is None or polys.GetNumberOfCells() != n or n == 0:
        return None
    offsets = vtk_to_numpy(polys.GetOffsetsArray())
    if not np.all(np.diff(offsets) == 3):
        return None
    triangles = vtk_to_numpy(polys.GetConnectivityArray()).reshape(-1, 3)
    points = vtk_to_numpy(poly.GetPoints().GetData())
    first, new_tris, kept_cells = cluster_decimate(points, triangles, target)
    out = vtk.vtkPolyData()
    pts = vtk.vtkPoints()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(points[first]), deep=True))
    out.SetPoints(pts)
    cells = vtk.vtkCellArray()
    conn = numpy_to_vtk(np.ascontiguousarray(new_tris.reshape(-1), np.int64), deep=True, array_type=vtk.VTK_ID_TYPE)
    offs = numpy_to_vtk(np.arange(0, 3 * len(new_tris) + 1, 3, dtype=np.int64), deep=True, array_type=vtk.VTK_ID_TYPE)
    cells.SetData(offs, conn)
    out.SetPolys(cells)
    for source, target_data, rows in ((poly.GetPointData(), out.GetPointData(), first),
                                      (poly.GetCellData(), out.GetCellData(), kept_cells)):
        for i in range(source.GetNumberOfArrays()):
            array = source.GetArray(i)
            if array is None:
                continue
            values = numpy_to_vtk(np.ascontiguousarray(vtk_to_numpy(array)[rows]), deep=True)
            values.SetName(array.GetName())
            target_data.AddArray(values)
        if source.GetNormals() is not None:
            target_data.SetActiveNormals(source.GetNormals().GetName())
        if source.GetTCoords() is not None:
            target_data.SetActiveTCoords(source.GetTCoords().GetName())
    return out


class LevelOfDetail:
    """Swaps decimated copies into a SceneView's big actors while the camera is dragged.

    ``copies`` maps an actor to (its full mapper, that mapper's input MTime when decimated, the copy's
    polydata); :meth:`wait` lets tests and benches wait for the background work."""

    def __init__(self, view, min_cells: int = MIN_CELLS, target: int = TARGET_CELLS):
        self.view = view
        self.min_cells = min_cells
        self.target = target
        self.copies: dict = {}
        self.swapped: list = []  # (actor, full mapper) while dragging
        self._pending: set = set()
        self._threads: list[threading.Thread] = []
        self._props_mtime = -1
        renderer = view.renderer
        renderer.AddObserver("EndEvent", lambda *_: self._scan())
        view.plotter.iren.add_observer("StartInteractionEvent", lambda *_: self.swap_in())
        view.plotter.iren.add_observer("EndInteractionEvent", lambda *_: self.restore())

    # -- building ----------------------------------------------------------------------------
    def _big_actors(self):
        actors = self.view.renderer.GetActors()
        actors.InitTraversal()
        for _ in range(actors.GetNumberOfItems()):
            actor = actors.GetNextActor()
            mapper = actor.GetMapper()
            poly = mapper.GetInput() if mapper is not None else None
            if poly is not None and poly.GetNumberOfCells() >= self.min_cells:
                yield actor, mapper, poly

    def _scan(self) -> None:
        """After a frame: start copies for big actors that have none or an outdated one (cheap when nothing changed)."""
        if self.swapped:
            return
        props = self.view.renderer.GetViewProps().GetMTime()
        stale = [a for a, (m, t, _) in self.copies.items() if a.GetMapper() is not m or m.GetInput() is None
                 or m.GetInput().GetMTime() != t]
        if props == self._props_mtime and not stale:
            return
        self._props_mtime = props
        for actor in stale:
            self.copies.pop(actor, None)
        for actor, mapper, poly in list(self._big_actors()):
            if actor in self.copies or actor in self._pending:
                continue
            self._pending.add(actor)
            thread = threading.Thread(target=self._build, args=(actor, mapper, poly, poly.GetMTime()), daemon=True)
            self._threads.append(thread)
            thread.start()

    def _build(self, actor, mapper, poly, mtime) -> None:
        try:
            copy = decimated_polydata(poly, self.target)
            if copy is not None:
                self.copies[actor] = (mapper, mtime, copy)
        finally:
            self._pending.discard(actor)

    def wait(self, timeout: float = 30.0) -> bool:
        """Copies for every big actor now in view (thresholds may have changed), waited for; True when done."""
        self._props_mtime = -1
        self._scan()
        for thread in list(self._threads):
            thread.join(timeout)
        self._threads = [t for t in self._threads if t.is_alive()]
        return not self._threads

    # -- swapping ----------------------------------------------------------------------------
    def swap_in(self) -> None:
        """The drag starts: draw each big actor's up-to-date copy instead of its full mesh."""
        if self.swapped:
            return
        for actor, (mapper, mtime, copy) in list(self.copies.items()):
            if actor.GetMapper() is not mapper or mapper.GetInput() is None or mapper.GetInput().GetMTime() != mtime:
                continue  # edited since: the full mesh stays (the next frame's scan makes a new copy)
            lod = vtk.vtkPolyDataMapper()
            lod.ShallowCopy(mapper)
            lod.SetInputData(copy)
            actor.SetMapper(lod)
            self.swapped.append((actor, mapper))

    def restore(self) -> None:
        """The drag ended: full meshes back, and one full-detail frame."""
        if not self.swapped:
            return
        for actor, mapper in self.swapped:
            actor.SetMapper(mapper)
        self.swapped = []
        self.view.plotter.render_window.Render()

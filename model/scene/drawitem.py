"""What scene evaluation produces: world-space geometry with its material and provenance.

One DrawItem is one geometry object at one place in the tree (a referenced
object drawn twice gives two items with different instance paths).  Every
cell and point carries the 3DMF part index the spec gives it, so a pick or a
highlight can name "face 12 of the TriMesh at 3/m5".

What evaluation could not show faithfully is in ``Scene.findings``
(:class:`~threedmf.model.findings.Finding` objects with the object's path).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..findings import Finding


@dataclass
class Material:
    diffuse: tuple[float, float, float] = (1.0, 1.0, 1.0)
    specular: tuple[float, float, float] = (0.5, 0.5, 0.5)
    specular_control: float = 4.0
    ambient: float = 1.0
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    opacity: float = 1.0
    illumination: str = "Phong"  # Phong | Lambert | NULL | Nondirectional


@dataclass
class DrawItem:
    path: tuple[str, ...]
    type_name: str
    kind: str  # "triangles" | "lines" | "points"
    points: np.ndarray  # (n, 3) float64, world space
    cells: np.ndarray  # (m, 3) triangles, (m, 2) segments or (m,) point indices, int64
    cell_parts: np.ndarray  # (m,) 3DMF face/segment index of each cell
    point_parts: np.ndarray  # (n,) 3DMF vertex index of each point (-1 for generated points)
    material: Material = field(default_factory=Material)
    point_colors: np.ndarray | None = None  # (n, 3)
    cell_colors: np.ndarray | None = None  # (m, 3)
    point_opacity: np.ndarray | None = None
    cell_opacity: np.ndarray | None = None
    normals: np.ndarray | None = None  # (n, 3) world-space point normals
    uvs: np.ndarray | None = None  # (n, 2)
    texture: object | None = None  # the texture node (PixmapTexture/MipmapTexture) in scope
    uv_transform: np.ndarray | None = None  # 3x3, from ShaderUVTransform
    wrap: tuple[int, int] = (0, 0)  # Shader u/v boundary (Wrap 0, Clamp 1)
    fill: int = 0  # FillStyle: Filled 0, Edges 1, Points 2
    backfacing: int = 0
    interpolation: int = 1
    highlighted: bool = False
    cast_shadows: bool = True
    receive_shadows: bool = True
    pick_id: int | None = None
    pick_parts: int = 0
    pickable: bool = True
    edge_list: np.ndarray | None = None  # (k, 2) vertex pairs: a TriMesh's own edges, which number its edges for picking
    member_cells: list[int] | None = None  # a merged item: how many cells each source item gave
    image: np.ndarray | None = None  # markers: RGBA (top row first) drawn at the projected point
    image_offset: tuple[int, int] = (0, 0)  # pixels from the projected point to the image's upper-left corner

    @property
    def n_cells(self) -> int:
        return len(self.cells)


@dataclass
class LightItem:
    kind: str  # ambient | directional | point | spot
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    on: bool = True
    direction: tuple[float, float, float] | None = None
    position: tuple[float, float, float] | None = None
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)
    outer_angle: float = 0.0
    falloff: int = 0
    path: tuple[str, ...] = ()


@dataclass
class CameraItem:
    kind: str  # perspective | orthographic | viewplane
    location: tuple[float, float, float] = (0.0, 0.0, 1.0)
    point_of_interest: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    hither: float = 0.1
    yon: float = 1000.0
    field_of_view: float = 0.7853982  # radians, vertical for VTK after aspect handling
    aspect: float = 1.0
    ortho: tuple[float, float, float, float] | None = None  # left, top, right, bottom
    viewport: tuple[float, float, float, float] = (-1.0, 1.0, 2.0, 2.0)  # CameraViewPort: origin x, y, width, height
    center: tuple[float, float] = (0.0, 0.0)  # ViewPlaneCamera: centre on the view plane, in units of its half sizes
    path: tuple[str, ...] = ()


@dataclass
class Scene:
    items: list[DrawItem] = field(default_factory=list)
    lights: list[LightItem] = field(default_factory=list)
    cameras: list[CameraItem] = field(default_factory=list)
    image_size: tuple[int, int] | None = None
    clear_color: tuple[float, float, float, float] | None = None  # a, r, g, b
    findings: list[Finding] = field(default_factory=list)  # what could not be shown faithfully, with paths

    @property
    def notes(self) -> list[str]:
        """The findings as one line each (``path: message``), for listings."""
        return [f"{f.path}: {f.message}" if f.path else f.message for f in self.findings]

    def bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(min, max) over every drawn point; points that are not finite are left out (evaluation reports them)."""
        return points_bounds([it.points for it in self.items])


def points_bounds(arrays: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray] | None:
    """(min, max) over the finite rows of (n, 3) arrays, in one pass; None when there are none."""
    arrays = [a for a in arrays if len(a)]
    if not arrays:
        return None
    allpts = np.concatenate(arrays) if len(arrays) > 1 else arrays[0]
    finite = np.isfinite(allpts).all(axis=1)
    if not finite.all():
        allpts = allpts[finite]
        if not len(allpts):
            return None
    return allpts.min(axis=0), allpts.max(axis=0)

"""Object-space tessellation of each geometry type, vectorised.

Every function returns :class:`Piece` objects whose cells carry the part
numbering of the 3DMF spec (faces of a Mesh, triangles of a TriMesh or TriGrid,
segments of a PolyLine, the six faces of a Box ...), so attribute set lists and
picking can address them.  Parametric objects are subdivided as the
SubdivisionStyle in scope asks (Constant c1 × c2; other methods use a density
suited to on-screen display).

Tessellation is bounded: a parametric object gets at most
:data:`TRIANGLE_BUDGET` triangles (or segments), whatever subdivision its
style asks for; non-finite subdivision values fall back to the display
density; polygons with holes are ear-clipped only up to
:data:`EAR_CLIP_VERTICES` vertices (larger ones are fanned without their
holes); NURBS above order :data:`MAX_NURB_ORDER` are not drawn.  Each such
decision is written to ``Subdivision.notes`` for the evaluator to report.
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..node import Node
from ..values import Ragged


TRIANGLE_BUDGET = 1 << 20  # generated triangles (or segments) per parametric object
EAR_CLIP_VERTICES = 512  # larger faces with holes are fanned (ear clipping is quadratic or worse)
EAR_CLIP_WORK = 1 << 18  # squared vertex counts ear-clipped per object before the rest is fanned
MAX_NURB_ORDER = 16  # QuickDraw 3D's limit on NURB order (degree + 1)


@dataclass
class Subdivision:
    """The SubdivisionStyle in scope plus the limits of one object's tessellation.

    ``notes`` collects what the tessellator had to decide (clipped subdivision,
    holes left out); the evaluator turns each into a finding.  Unpacks like the
    ``(method, c1, c2)`` tuple it replaces.
    """

    method: int = 2
    c1: float = 20.0
    c2: float = 0.0
    budget: int = TRIANGLE_BUDGET
    notes: list = field(default_factory=list)
    ear_work: int = EAR_CLIP_WORK

    def __iter__(self):
        return iter((self.method, self.c1, self.c2))

    def note(self, text: str) -> None:
        if text not in self.notes:
            self.notes.append(text)


def non_faceted(make: Callable) -> Callable:
    """Mark a tessellator whose cells are its own subdivision (quadrics, NURBS) or an image's anchor (markers).

    Such objects have no faces, edges or vertices of the file's: a forced pick
    mode reports them whole (:data:`FACETED` lists the others).
    """
    make.faceted = False
    return make


def as_subdivision(style) -> Subdivision:
    return style if isinstance(style, Subdivision) else Subdivision(*style)


@dataclass
class Piece:
    kind: str  # triangles | lines | points
    points: np.ndarray  # (n, 3) float64
    cells: np.ndarray  # int64
    cell_parts: np.ndarray  # part index per cell
    point_parts: np.ndarray  # vertex index per point (-1: generated)
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    role: str = "face"  # for quadrics: face | top | bottom | interior (cap attribute sets)


_RANGES: dict[int, np.ndarray] = {}


def _ar(n: int) -> np.ndarray:
    """0 .. n-1 (part numbers); big ones are shared read-only arrays, so re-evaluation yields the same object."""
    if n < 4096:
        return np.arange(n, dtype=np.int64)
    r = _RANGES.get(n)
    if r is None:
        if len(_RANGES) > 64:
            _RANGES.clear()
        r = _RANGES[n] = np.arange(n, dtype=np.int64)
        r.flags.writeable = False
    return r


def _f(v) -> np.ndarray:
    return np.asarray(v, np.float64)


_CONVERTED: dict[tuple[int, str], tuple] = {}  # (id of a field's array, dtype) -> (weak ref to it, converted copy)


def _big(v, dtype, shape: tuple | None = None) -> np.ndarray:
    """A field's bulk array as ``dtype`` (and ``shape``), converted once per array object and reused while it lives.

    Re-evaluating after an edit then hands back the very same arrays for
    geometry that did not change, so the view sees at once (by identity) that
    nothing needs rebuilding.  Edits replace arrays rather than writing into
    them (``SetArrayElements`` copies), so an array object's content never changes.
    """
    if not isinstance(v, np.ndarray) or v.size < 4096:
        out = np.asarray(v, dtype)
        return out if shape is None else out.reshape(shape)
    key = (id(v), np.dtype(dtype).str, shape)
    hit = _CONVERTED.get(key)
    if hit is not None and hit[0]() is v:
        return hit[1]
    out = np.asarray(v, dtype)
    out = out.reshape(shape) if shape is not None else out.view()
    out.flags.writeable = False
    _CONVERTED[key] = (weakref.ref(v, lambda _, k=key: _CONVERTED.pop(k, None)), out)
    return out


def subdivision(style, default: tuple[int, int] = (32, 16), extent: tuple[float, float] | None = None) -> tuple[int, int]:
    """Segments along u and v: Constant gives them; WorldSpace gives the longest edge, so the counts
    follow the object's size (``extent``: its lengths along u and v); ScreenSpace needs a camera and
    uses a density suited to display.  Never more than the budget's triangles (two per u-v cell)."""
    sub = as_subdivision(style)
    method, c1, c2 = sub.method, sub.c1, sub.c2
    nu, nv = default
    if method == 0:
        if math.isfinite(c1) and math.isfinite(c2):
            nu, nv = max(3, int(c1)), max(2, int(c2))
        else:
            sub.note(f"subdivision values {c1:g} {c2:g} are not finite; the display density is used")
    elif method == 1 and extent is not None and c1 and c1 > 0:
        if math.isfinite(c1) and all(math.isfinite(e) for e in extent):
            nu = _segments(extent[0] / float(c1), 3)
            nv = _segments(extent[1] / float(c1), 2)
        else:
            sub.note(f"subdivision length {c1:g} or the object's size is not finite; the display density is used")
    return _within_budget(sub, max(int(nu), 1), max(int(nv), 1))


def _segments(q: float, least: int) -> int:
    return int(min(512, max(least, math.ceil(q)))) if math.isfinite(q) else 512


def _within_budget(sub: Subdivision, nu: int, nv: int) -> tuple[int, int]:
    """(nu, nv) reduced until 2 * nu * nv fits the object's triangle budget: the larger count first, down to
    the smaller one (a 4294967295 x 30 request becomes about 17000 x 30), then both alike."""
    budget = max(int(sub.budget), 16)
    cells = budget // 2
    if nu * nv <= cells:
        return nu, nv
    small, large = sorted((nu, nv))
    if small * small <= cells:
        large = max(cells // small, small)
    else:
        small = large = max(math.isqrt(cells), 1)
    cu, cv = (large, small) if nu >= nv else (small, large)
    sub.note(f"subdivision {nu} x {nv} clipped to {cu} x {cv} (at most {budget} triangles for this object)")
    return cu, cv


def _len(v) -> float:
    return float(np.linalg.norm(v))


# -- polygonal geometry ----------------------------------------------------------------------

def trimesh(node: Node, sub) -> list[Piece]:
    f = node.fields
    pts = _big(f["points"], np.float64)
    tris = _big(f["triangles"], np.int64, (-1, 3))
    return [Piece("triangles", pts, tris, _ar(len(tris)), _ar(len(pts)))]


def trimesh_edges(node: Node) -> Piece:
    """A TriMesh's own edge list as segments, numbered as the edges are."""
    f = node.fields
    pts = _f(f["points"])
    edges = np.asarray(f["edges"], np.int64).reshape(-1, 4)[:, :2]
    ok = np.all((edges >= 0) & (edges < len(pts)), axis=1)
    return Piece("lines", pts, edges[ok], np.flatnonzero(ok), _ar(len(pts)))


def trigrid(node: Node, sub) -> list[Piece]:
    f = node.fields
    rows, cols = int(f["numRows"]), int(f["numColumns"])
    pts = _big(f["vertices"], np.float64, (-1, 3))
    if rows < 2 or cols < 2:
        return []
    if rows * cols != len(pts):
        raise ValueError(f"{rows} x {cols} grid but {len(pts)} vertices")
    r, c = np.meshgrid(np.arange(rows - 1), np.arange(cols - 1), indexing="ij")
    a = (r * cols + c).reshape(-1)
    b, d, e = a + 1, a + cols, a + cols + 1
    tris = np.empty((len(a) * 2, 3), np.int64)
    tris[0::2] = np.stack([a, d, b], 1)
    tris[1::2] = np.stack([b, d, e], 1)
    return [Piece("triangles", pts, tris, _ar(len(tris)), _ar(len(pts)))]


def fan(count: int, start: int = 0) -> np.ndarray:
    k = np.arange(1, count - 1)
    return np.stack([np.full(len(k), start), start + k, start + k + 1], 1)


def mesh(node: Node, sub) -> list[Piece]:
    """Mesh faces; holes are subtracted by ear clipping, other faces fan out (they are convex in practice)."""
    f = node.fields
    pts = _f(f["vertices"])
    faces: Ragged = f["faces"]
    counts = np.asarray(faces.counts, np.int64)
    idx = np.asarray(faces.values, np.int64)
    if len(counts) and np.all(counts == counts[0]) and counts[0] >= 3:
        k = int(counts[0])
        corners = idx.reshape(-1, k)
        local = fan(k)
        tris = corners[:, local].reshape(-1, 3)
        parts = np.repeat(_ar(len(corners)), k - 2)
        return [Piece("triangles", pts, tris, parts, _ar(len(pts)))]
    # faces (positive counts) get face numbers; a negative count is a hole of the face before it
    off = faces.offsets
    is_face = counts > 0
    face_no = np.cumsum(is_face) - 1
    has_hole = np.zeros(len(counts), bool)
    holes_of = np.flatnonzero(~is_face)
    owner = np.maximum.accumulate(np.where(is_face, np.arange(len(counts)), -1))
    if holes_of.size:
        has_hole[owner[holes_of][owner[holes_of] >= 0]] = True
    simple = np.flatnonzero(is_face & ~has_hole & (counts >= 3))
    # fans of all simple faces at once: triangle j of face f is (f0, f0 + j + 1, f0 + j + 2)
    n_tri = counts[simple] - 2
    face_of_tri = np.repeat(simple, n_tri)
    j = np.arange(int(n_tri.sum())) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri)
    start = off[face_of_tri]
    tris = np.stack([idx[start], idx[start + j + 1], idx[start + j + 2]], 1)
    parts = face_no[face_of_tri]
    extra_t, extra_p = [], []
    for f in np.flatnonzero(has_hole & (counts >= 3)):  # only faces with holes need ear clipping
        holes = []
        k = f + 1
        while k < len(counts) and counts[k] < 0:
            holes.append(idx[off[k]:off[k + 1]])
            k += 1
        tri = _clipped(pts, idx[off[f]:off[f + 1]], holes, as_subdivision(sub))
        extra_t.append(tri)
        extra_p.append(np.full(len(tri), face_no[f]))
    if extra_t:
        tris = np.concatenate([tris] + extra_t)
        parts = np.concatenate([parts] + extra_p)
    return [Piece("triangles", pts, tris.astype(np.int64), parts.astype(np.int64), _ar(len(pts)))]


def _clipped(points: np.ndarray, outer: np.ndarray, holes: list[np.ndarray], sub: Subdivision) -> np.ndarray:
    """A face with holes ear-clipped while the object's ear-clipping work lasts; otherwise fanned, holes left out."""
    outer = np.asarray(outer, np.int64)
    holes = [np.asarray(h, np.int64) for h in holes]
    n = len(outer) + sum(len(h) + 2 for h in holes)
    bad = (outer.min(initial=0) < 0 or outer.max(initial=0) >= len(points)
           or any(h.min(initial=0) < 0 or h.max(initial=0) >= len(points) for h in holes))
    if bad:
        raise IndexError("a face or hole names a vertex the object does not have")
    if n <= EAR_CLIP_VERTICES and n * n <= sub.ear_work and np.all(np.isfinite(points[outer])):
        sub.ear_work -= n * n
        return polygon_with_holes(points, outer, holes)
    sub.note(f"a face of {n} vertices with holes is too large to cut the holes out; drawn without them")
    return outer[fan(len(outer))] if len(outer) >= 3 else np.zeros((0, 3), np.int64)


def polygon_with_holes(points: np.ndarray, outer: np.ndarray, holes: list[np.ndarray]) -> np.ndarray:
    """Triangles (indices into ``points``) covering ``outer`` minus ``holes``: bridge each hole, then ear-clip."""
    normal = _newell(points[outer])
    axes = _plane_axes(normal)
    p2 = points @ axes.T
    ring = list(outer)
    if _signed_area(p2[ring]) < 0:
        ring.reverse()
    for hole in sorted(holes, key=lambda h: -p2[h][:, 0].max()):
        h = list(hole)
        if _signed_area(p2[h]) > 0:
            h.reverse()
        hi = max(range(len(h)), key=lambda k: p2[h[k]][0])
        hp = p2[h[hi]]
        best, best_d = 0, math.inf
        for k, v in enumerate(ring):  # nearest ring vertex to the right of the hole's rightmost point
            d = float(np.sum((p2[v] - hp) ** 2)) + (0 if p2[v][0] >= hp[0] else 1e9)
            if d < best_d:
                best, best_d = k, d
        h = h[hi:] + h[:hi]
        ring = ring[:best + 1] + h + [h[0], ring[best]] + ring[best + 1:]
    return np.array(_ear_clip(p2, ring), np.int64).reshape(-1, 3)


def _ear_clip(p2: np.ndarray, ring: list[int]) -> list[list[int]]:
    ring = ring[:]
    out = []
    guard = 0
    while len(ring) > 3 and guard < 10 * len(ring) ** 2 + 100:
        guard += 1
        n = len(ring)
        for k in range(n):
            a, b, c = ring[k - 1], ring[k], ring[(k + 1) % n]
            if _cross(p2[a], p2[b], p2[c]) <= 1e-15:
                continue
            if _any_inside(p2, ring, a, b, c):
                continue
            out.append([a, b, c])
            del ring[k]
            break
        else:  # no ear (degenerate input): fan the rest
            out.extend([ring[0], ring[m], ring[m + 1]] for m in range(1, len(ring) - 1))
            return out
    if len(ring) == 3:
        out.append(ring)
    return out


def _any_inside(p2: np.ndarray, ring: list[int], a: int, b: int, c: int) -> bool:
    """Whether a ring vertex other than a, b, c lies in triangle abc (one numpy pass over the ring)."""
    others = np.asarray([v for v in ring if v != a and v != b and v != c], np.int64)
    if not len(others):
        return False
    p = p2[others]
    pa, pb, pc = p2[a], p2[b], p2[c]

    def side(u, w):
        return (w[0] - u[0]) * (p[:, 1] - u[1]) - (w[1] - u[1]) * (p[:, 0] - u[0])

    return bool(np.any((side(pa, pb) >= 0) & (side(pb, pc) >= 0) & (side(pc, pa) >= 0)))


def _cross(a, b, c) -> float:
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def _signed_area(p2: np.ndarray) -> float:
    x, y = p2[:, 0], p2[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _newell(p: np.ndarray) -> np.ndarray:
    q = np.roll(p, -1, axis=0)
    return np.array([np.sum((p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2])),
                     np.sum((p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0])),
                     np.sum((p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1]))])


def _plane_axes(normal: np.ndarray) -> np.ndarray:
    n = normal / (np.linalg.norm(normal) or 1.0)
    helper = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return np.array([u, v])


def triangle(node: Node, sub) -> list[Piece]:
    pts = _f(node.fields["vertices"])
    return [Piece("triangles", pts, np.array([[0, 1, 2]]), np.zeros(1, np.int64), _ar(3))]


def polygon(node: Node, sub) -> list[Piece]:
    pts = _f(node.fields["vertices"])
    if len(pts) < 3:
        return []
    tris = fan(len(pts))
    return [Piece("triangles", pts, tris, np.zeros(len(tris), np.int64), _ar(len(pts)))]


def general_polygon(node: Node, sub) -> list[Piece]:
    contours: Ragged = node.fields["contours"]
    pts = _f(contours.values).reshape(-1, 3)
    off = contours.offsets
    rings = [np.arange(off[i], off[i + 1]) for i in range(len(contours)) if off[i + 1] - off[i] >= 3]
    if not rings:
        return []
    tris = _clipped(pts, rings[0], rings[1:], as_subdivision(sub)) if len(rings) > 1 else rings[0][fan(len(rings[0]))]
    return [Piece("triangles", pts, tris, np.zeros(len(tris), np.int64), _ar(len(pts)))]


def line(node: Node, sub) -> list[Piece]:
    pts = _f(node.fields["vertices"])
    return [Piece("lines", pts, np.array([[0, 1]]), np.zeros(1, np.int64), _ar(2))]


def polyline(node: Node, sub) -> list[Piece]:
    pts = _f(node.fields["vertices"])
    if len(pts) < 2:
        return []
    seg = np.stack([_ar(len(pts) - 1), _ar(len(pts) - 1) + 1], 1)
    return [Piece("lines", pts, seg, _ar(len(seg)), _ar(len(pts)))]


def point(node: Node, sub) -> list[Piece]:
    return [Piece("points", _f([node.fields["point"]]), np.zeros(1, np.int64), np.zeros(1, np.int64), np.zeros(1, np.int64))]


@non_faceted
def marker(node: Node, sub) -> list[Piece]:
    where = node.fields.get("location", node.fields.get("position"))
    return [Piece("points", _f([where]), np.zeros(1, np.int64), np.zeros(1, np.int64), np.zeros(1, np.int64))]


# corner coefficients (orientation, major, minor) of the four corners of each Box face, in face order
_BOX_FACES = np.array([
    [(0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)],  # 0 left (orientation = 0)
    [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)],  # 1 right
    [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)],  # 2 front (minor = 1)
    [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)],  # 3 back
    [(0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)],  # 4 top (major = 1)
    [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)],  # 5 bottom
], np.float64).reshape(24, 3)
_BOX_QUADS = np.arange(24).reshape(6, 4)
_BOX_TRIS = np.concatenate([_BOX_QUADS[:, [0, 1, 2]], _BOX_QUADS[:, [0, 2, 3]]]).reshape(2, 6, 3).transpose(1, 0, 2).reshape(12, 3)
_BOX_PARTS = np.repeat(np.arange(6), 2)
_BOX_UV = np.tile(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float64), (6, 1))


def box(node: Node, sub) -> list[Piece]:
    """Six quads, faces numbered as Quesa does: 0 left, 1 right, 2 front, 3 back, 4 top, 5 bottom."""
    f = node.fields
    axes = np.array([f["orientation"], f["majorAxis"], f["minorAxis"]], np.float64)
    pts = _BOX_FACES @ axes + np.asarray(f["origin"], np.float64)
    return [Piece("triangles", pts, _BOX_TRIS, _BOX_PARTS, np.full(24, -1), uvs=_BOX_UV)]


# -- quadrics ----------------------------------------------------------------------------------

def _grid(nu: int, nv: int, u0, u1, v0, v1):
    u = np.linspace(u0, u1, nu + 1)
    v = np.linspace(v0, v1, nv + 1)
    return np.meshgrid(u, v, indexing="ij")


def _grid_triangles(nu: int, nv: int) -> np.ndarray:
    r, c = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = (r * (nv + 1) + c).reshape(-1)
    b, d, e = a + 1, a + nv + 1, a + nv + 2
    return np.concatenate([np.stack([a, d, e], 1), np.stack([a, e, b], 1)])


def _surface(points: np.ndarray, nu: int, nv: int, uv: np.ndarray, role: str = "face") -> Piece:
    tris = _grid_triangles(nu, nv)
    return Piece("triangles", points.reshape(-1, 3), tris, np.zeros(len(tris), np.int64),
                 np.full(len(points.reshape(-1, 3)), -1), uvs=uv.reshape(-1, 2), role=role)


def _disk_piece(center, a, b, u0, u1, n, role, reverse=False) -> Piece:
    t = np.linspace(2 * math.pi * u0, 2 * math.pi * u1, n + 1)
    rim = center + np.outer(np.cos(t), a) + np.outer(np.sin(t), b)
    pts = np.vstack([center[None], rim])
    k = np.arange(1, n + 1)
    tris = np.stack([np.zeros(n, np.int64), k, k + 1], 1)
    if reverse:
        tris = tris[:, [0, 2, 1]]
    uv = np.vstack([[0.5, 0.5], 0.5 + 0.5 * np.stack([np.cos(t), np.sin(t)], 1)])
    return Piece("triangles", pts, tris, np.zeros(n, np.int64), np.full(len(pts), -1), uvs=uv, role=role)


def _uv(f) -> tuple[float, float, float, float]:
    """Parameter limits; a u range whose maximum is below its minimum wraps through u = 0 (uMin 0.85, uMax 0.15)."""
    u0, u1, v0, v1 = f.get("uMin", 0.0), f.get("uMax", 1.0), f.get("vMin", 0.0), f.get("vMax", 1.0)
    if u1 < u0:
        u1 += 1.0
    return u0, u1, v0, v1


@non_faceted
def ellipsoid(node: Node, sub) -> list[Piece]:
    f = node.fields
    o, ax, maj, mnr = _f(f["origin"]), _f(f["orientation"]), _f(f["majorRadius"]), _f(f["minorRadius"])
    r = max(_len(maj), _len(mnr), _len(ax))
    nu, nv = subdivision(sub, extent=(2 * math.pi * r, math.pi * r))
    u0, u1, v0, v1 = _uv(f)
    U, V = _grid(nu, nv, u0, u1, v0, v1)
    theta, phi = 2 * math.pi * U, math.pi * V  # v from the -orientation pole (0) to the +orientation pole (1)
    pts = (o + np.cos(theta)[..., None] * np.sin(phi)[..., None] * maj + np.sin(theta)[..., None] * np.sin(phi)[..., None] * mnr
           - np.cos(phi)[..., None] * ax)
    return [_surface(pts, nu, nv, np.stack([U, V], -1))]


def cylinder_like(node: Node, sub, cone: bool) -> list[Piece]:
    f = node.fields
    o, ax, maj, mnr = _f(f["origin"]), _f(f["orientation"]), _f(f["majorRadius"]), _f(f["minorRadius"])
    nu, nv = subdivision(sub, (32, 1), (2 * math.pi * max(_len(maj), _len(mnr)), _len(ax)))
    u0, u1, v0, v1 = _uv(f)
    U, V = _grid(nu, max(1, nv if nv > 1 else 1), u0, u1, v0, v1)
    theta = 2 * math.pi * U
    shrink = (1 - V) if cone else np.ones_like(V)
    pts = (o + V[..., None] * ax + shrink[..., None] * (np.cos(theta)[..., None] * maj + np.sin(theta)[..., None] * mnr))
    return [_surface(pts, nu, max(1, nv if nv > 1 else 1), np.stack([U, V], -1))]


def cap_pieces(node: Node, sub, caps: int, cone: bool) -> list[Piece]:
    """Caps ( Top | Bottom | Interior ) of a Cone or Cylinder.

    Bottom and Top are discs (pie slices for a partial u range) at vMin and
    vMax; a cone has no top, its cut-off top (vMax < 1) is interior.  Interior
    (a Quesa extension) also closes a partial u range with the two planes from
    the axis to the cut edges.
    """
    f = node.fields
    o, ax, maj, mnr = _f(f["origin"]), _f(f["orientation"]), _f(f["majorRadius"]), _f(f["minorRadius"])
    nu, _ = subdivision(sub, (32, 1), (2 * math.pi * max(_len(maj), _len(mnr)), _len(ax)))
    u0, u1, v0, v1 = _uv(f)
    scale = (lambda v: 1.0 - v) if cone else (lambda v: 1.0)  # noqa: E731
    out = []
    if caps & 2 and scale(v0) > 0:
        out.append(_disk_piece(o + v0 * ax, maj * scale(v0), mnr * scale(v0), u0, u1, nu, "bottom", reverse=True))
    if not cone and caps & 1:
        out.append(_disk_piece(o + v1 * ax, maj, mnr, u0, u1, nu, "top"))
    if caps & 4:
        if cone and v1 < 1.0:
            out.append(_disk_piece(o + v1 * ax, maj * scale(v1), mnr * scale(v1), u0, u1, nu, "interior"))
        if u1 - u0 < 1.0:
            for u, flip in ((u0, True), (u1, False)):
                theta = 2 * math.pi * u
                radial = math.cos(theta) * maj + math.sin(theta) * mnr
                quad = np.array([o + v0 * ax, o + v0 * ax + scale(v0) * radial, o + v1 * ax + scale(v1) * radial, o + v1 * ax])
                tris = np.array([[0, 1, 2], [0, 2, 3]])
                out.append(Piece("triangles", quad, tris[:, ::-1] if flip else tris, np.zeros(2, np.int64), np.full(4, -1),
                                 uvs=np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float64), role="interior"))
    return out


@non_faceted
def cone(node: Node, sub) -> list[Piece]:
    return cylinder_like(node, sub, True)


@non_faceted
def cylinder(node: Node, sub) -> list[Piece]:
    return cylinder_like(node, sub, False)


@non_faceted
def disk(node: Node, sub) -> list[Piece]:
    f = node.fields
    o, maj, mnr = _f(f["origin"]), _f(f["majorRadius"]), _f(f["minorRadius"])
    nu, nv = subdivision(sub, (32, 1))
    u0, u1, v0, v1 = _uv(f)
    U, V = _grid(nu, max(1, nv if nv > 1 else 1), u0, u1, v0, v1)
    theta = 2 * math.pi * U
    r = 1 - V  # v = 0 at the rim, 1 at the centre
    pts = o + r[..., None] * (np.cos(theta)[..., None] * maj + np.sin(theta)[..., None] * mnr)
    return [_surface(pts, nu, max(1, nv if nv > 1 else 1), np.stack([U, V], -1))]


@non_faceted
def torus(node: Node, sub) -> list[Piece]:
    f = node.fields
    o, ax, maj, mnr = _f(f["origin"]), _f(f["orientation"]), _f(f["majorRadius"]), _f(f["minorRadius"])
    ratio = float(f.get("ratio", 1.0))
    ring_r = max(_len(maj), _len(mnr))
    nu, nv = subdivision(sub, extent=(2 * math.pi * ring_r, 2 * math.pi * _len(ax) * max(ratio, 1.0)))
    u0, u1, v0, v1 = _uv(f)
    U, V = _grid(nu, nv, u0, u1, v0, v1)
    theta, phi = 2 * math.pi * U, 2 * math.pi * V
    ring = np.cos(theta)[..., None] * maj + np.sin(theta)[..., None] * mnr  # centre of the tube
    ring_len = np.linalg.norm(ring, axis=-1, keepdims=True)
    outward = ring / np.where(ring_len == 0, 1, ring_len)
    tube = np.linalg.norm(ax) * ratio
    pts = o + ring + np.cos(phi)[..., None] * outward * tube + np.sin(phi)[..., None] * ax
    return [_surface(pts, nu, nv, np.stack([U, V], -1))]


@non_faceted
def ellipse(node: Node, sub) -> list[Piece]:
    f = node.fields
    o, maj, mnr = _f(f["origin"]), _f(f["majorRadius"]), _f(f["minorRadius"])
    nu, _ = subdivision(sub, (64, 1))
    t = np.linspace(2 * math.pi * f.get("uMin", 0.0), 2 * math.pi * f.get("uMax", 1.0), nu + 1)
    pts = o + np.outer(np.cos(t), maj) + np.outer(np.sin(t), mnr)
    seg = np.stack([_ar(nu), _ar(nu) + 1], 1)
    return [Piece("lines", pts, seg, np.zeros(nu, np.int64), np.full(len(pts), -1))]


TESSELLATORS: dict[str, Callable[[Node, tuple], list[Piece]]] = {
    "TriMesh": trimesh, "TriGrid": trigrid, "Mesh": mesh, "Triangle": triangle, "Polygon": polygon,
    "GeneralPolygon": general_polygon, "Line": line, "PolyLine": polyline, "Point": point, "Box": box,
    "Ellipsoid": ellipsoid, "Cone": cone, "Cylinder": cylinder, "Disk": disk, "Torus": torus, "Ellipse": ellipse,
    "Marker": marker, "PixmapMarker": marker,
}


# -- NURBS ---------------------------------------------------------------------------------------

def nurbs_basis(knots: np.ndarray, order: int, n: int, t: np.ndarray) -> np.ndarray:
    """(len(t), n) B-spline basis values (dense; see :func:`nurbs_local_basis` for what tessellation uses)."""
    first, values = nurbs_local_basis(knots, order, n, t)
    out = np.zeros((len(t), n))
    rows = np.repeat(np.arange(len(t)), order)
    cols = (first[:, None] + np.arange(order)).reshape(-1)
    ok = (cols >= 0) & (cols < n)
    np.add.at(out, (rows[ok], cols[ok]), values.reshape(-1)[ok])
    return out


def nurbs_local_basis(knots: np.ndarray, order: int, n: int, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The ``order`` basis functions that are not zero at each sample: (first index (len(t),), values (len(t), order)).

    The Cox-de Boor recursion over the knot span of each sample, all samples at
    once: memory and time grow with samples x order, not with the number of
    control points.
    """
    knots = np.asarray(knots, np.float64)
    lo, hi = knots[order - 1], knots[n]
    t = np.clip(np.asarray(t, np.float64), lo, hi)
    # the span holding t (the last non-empty one for t == hi), among spans order-1 .. n-1
    span = np.searchsorted(knots, t, side="right") - 1
    nonempty = np.flatnonzero(knots[:-1] < knots[1:])
    nonempty = nonempty[(nonempty >= order - 1) & (nonempty <= n - 1)]
    last = int(nonempty.max()) if nonempty.size else n - 1
    span = np.clip(span, order - 1, last)
    values = np.zeros((len(t), order))
    values[:, order - 1] = 1.0  # degree 0: the function of the span itself (local position order - 1)
    for k in range(2, order + 1):  # raise the degree: local position j is basis function span - order + 1 + j
        nxt = np.zeros_like(values)
        for j in range(order - k, order):
            i = span - order + 1 + j  # global index of the function at local position j
            left = knots[np.clip(i, 0, len(knots) - 1)]
            d1 = knots[np.clip(i + k - 1, 0, len(knots) - 1)] - left
            right = knots[np.clip(i + k, 0, len(knots) - 1)]
            d2 = right - knots[np.clip(i + 1, 0, len(knots) - 1)]
            with np.errstate(all="ignore"):
                a = np.where(d1 > 0, (t - left) / np.where(d1 > 0, d1, 1.0), 0.0) * values[:, j]
                b = (np.where(d2 > 0, (right - t) / np.where(d2 > 0, d2, 1.0), 0.0) * values[:, j + 1]) if j + 1 < order else 0.0
            nxt[:, j] = a + b
        values = nxt
    return span - order + 1, values


def _nurb_ok(order: int, n: int, knots: np.ndarray, sub: Subdivision) -> bool:
    if order < 2 or n < order or len(knots) != order + n:
        return False
    if order > MAX_NURB_ORDER:
        sub.note(f"order {order} is above QuickDraw 3D's limit of {MAX_NURB_ORDER}; not drawn")
        return False
    if not np.all(np.isfinite(knots)) or np.any(np.diff(knots) < 0):
        sub.note("its knots are not finite and non-decreasing; not drawn")
        return False
    return True


def _dehomogenise(p: np.ndarray) -> np.ndarray:
    w = p[..., 3:4]
    return p[..., :3] / np.where(w == 0, 1.0, w)


def _weighted(first: np.ndarray, values: np.ndarray, control: np.ndarray) -> np.ndarray:
    """Sum of ``values[:, j] * control[first + j]`` over the local basis (control: (n, ...))."""
    out = np.zeros((len(first),) + control.shape[1:])
    for j in range(values.shape[1]):
        idx = np.clip(first + j, 0, len(control) - 1)
        out += values[:, j].reshape((-1,) + (1,) * (control.ndim - 1)) * control[idx]
    return out


@non_faceted
def nurb_curve(node: Node, sub) -> list[Piece]:
    sub = as_subdivision(sub)
    f = node.fields
    order, n = int(f["order"]), int(f["nPoints"])
    pts = _f(f["points"]).reshape(-1, 4)
    knots = _f(f["knots"]).reshape(-1)
    if len(pts) != n or not _nurb_ok(order, n, knots, sub):
        return []
    span = float(np.sum(np.linalg.norm(np.diff(_dehomogenise(pts), axis=0), axis=1)))  # control polygon length
    segments, _ = subdivision(sub, (min(16 * (n - order + 1), TRIANGLE_BUDGET), 1), (span, span))
    t = np.linspace(knots[order - 1], knots[n], segments + 1)
    curve = _dehomogenise(_weighted(*nurbs_local_basis(knots, order, n, t), pts))
    seg = np.stack([_ar(segments), _ar(segments) + 1], 1)
    return [Piece("lines", curve, seg, np.zeros(segments, np.int64), np.full(len(curve), -1))]


@non_faceted
def nurb_patch(node: Node, sub) -> list[Piece]:
    sub = as_subdivision(sub)
    f = node.fields
    uo, vo, rows, cols = int(f["uOrder"]), int(f["vOrder"]), int(f["numRows"]), int(f["numColumns"])
    pts = _f(f["points"]).reshape(-1, 4)
    if len(pts) != rows * cols:
        return []
    pts = pts.reshape(rows, cols, 4)
    uk, vk = _f(f["uKnots"]).reshape(-1), _f(f["vKnots"]).reshape(-1)
    if not _nurb_ok(uo, cols, uk, sub) or not _nurb_ok(vo, rows, vk, sub):
        return []
    nu, nv = subdivision(sub, (min(8 * (cols - uo + 1), 4096), min(8 * (rows - vo + 1), 4096)))
    u = np.linspace(uk[uo - 1], uk[cols], nu + 1)
    v = np.linspace(vk[vo - 1], vk[rows], nv + 1)
    # separable: first along u for every control row, then along v
    along_u = _weighted(*nurbs_local_basis(uk, uo, cols, u), np.transpose(pts, (1, 0, 2)))  # (nu+1, rows, 4)
    surface = _weighted(*nurbs_local_basis(vk, vo, rows, v), np.transpose(along_u, (1, 0, 2)))  # (nv+1, nu+1, 4)
    surface = np.transpose(surface, (1, 0, 2))  # u along columns, v along rows
    uu, vv = np.meshgrid((u - u[0]) / ((u[-1] - u[0]) or 1), (v - v[0]) / ((v[-1] - v[0]) or 1), indexing="ij")
    return [_surface(_dehomogenise(surface), nu, nv, np.stack([uu, vv], -1))]


TESSELLATORS.update({"NURBCurve": nurb_curve, "NURBPatch": nurb_patch})


def polyhedron(node: Node, sub) -> list[Piece]:
    """Triangles v0 v1 v2 (the fourth word of each is its edge flags); faces numbered in order."""
    pts = _f(node.fields["vertices"])
    tris = np.asarray(node.fields["triangles"], np.int64).reshape(-1, 4)[:, :3]
    if not len(tris) or (len(pts) and int(tris.max()) >= len(pts)):
        return []
    return [Piece("triangles", pts, tris, _ar(len(tris)), _ar(len(pts)))]


TESSELLATORS["Polyhedron"] = polyhedron

#: Geometry made of flat faces, edges and vertices of its own (what a forced pick mode can report parts of).
FACETED = frozenset(name for name, make in TESSELLATORS.items() if getattr(make, "faceted", True))

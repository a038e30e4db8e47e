"""Object-space tessellation of each geometry type, vectorised.

Every function returns :class:`Piece` objects whose cells carry the part
numbering of the 3DMF spec (faces of a Mesh, triangles of a TriMesh or TriGrid,
segments of a PolyLine, the six faces of a Box ...), so attribute set lists and
picking can address them.  Parametric objects are subdivided as the
SubdivisionStyle in scope asks (Constant c1 × c2; other methods use a density
suited to on-screen display).
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..node import Node
from ..values import Ragged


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


def subdivision(style: tuple, default: tuple[int, int] = (32, 16), extent: tuple[float, float] | None = None) -> tuple[int, int]:
    """Segments along u and v: Constant gives them; WorldSpace gives the longest edge, so the counts
    follow the object's size (``extent``: its lengths along u and v); ScreenSpace needs a camera and
    uses a density suited to display."""
    method, c1, c2 = style
    if method == 0:
        return max(3, int(c1)), max(2, int(c2))
    if method == 1 and extent is not None and c1 and c1 > 0:
        return (int(min(512, max(3, math.ceil(extent[0] / float(c1))))),
                int(min(512, max(2, math.ceil(extent[1] / float(c1))))))
    return default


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
        tri = polygon_with_holes(pts, idx[off[f]:off[f + 1]], holes)
        extra_t.append(tri)
        extra_p.append(np.full(len(tri), face_no[f]))
    if extra_t:
        tris = np.concatenate([tris] + extra_t)
        parts = np.concatenate([parts] + extra_p)
    return [Piece("triangles", pts, tris.astype(np.int64), parts.astype(np.int64), _ar(len(pts)))]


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
            if any(_inside(p2[v], p2[a], p2[b], p2[c]) for v in ring if v not in (a, b, c)):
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


def _cross(a, b, c) -> float:
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def _inside(p, a, b, c) -> bool:
    return _cross(a, b, p) >= 0 and _cross(b, c, p) >= 0 and _cross(c, a, p) >= 0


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
    tris = polygon_with_holes(pts, rings[0], rings[1:]) if len(rings) > 1 else rings[0][fan(len(rings[0]))]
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


def cone(node: Node, sub) -> list[Piece]:
    return cylinder_like(node, sub, True)


def cylinder(node: Node, sub) -> list[Piece]:
    return cylinder_like(node, sub, False)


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
    """(len(t), n) B-spline basis values by the Cox-de Boor recursion, all samples at once."""
    knots = np.asarray(knots, np.float64)
    lo, hi = knots[order - 1], knots[n]
    t = np.clip(t, lo, hi)
    # degree 0: the interval holding t (the last non-empty one for t == hi)
    span = np.searchsorted(knots, t, side="right") - 1
    last = np.flatnonzero(knots[:-1] < knots[1:])
    span = np.minimum(span, last.max() if last.size else len(knots) - 2)
    basis = np.zeros((len(t), len(knots) - 1))
    basis[np.arange(len(t)), np.clip(span, 0, len(knots) - 2)] = 1.0
    for k in range(2, order + 1):
        nxt = np.zeros((len(t), len(knots) - k))
        for i in range(len(knots) - k):
            d1 = knots[i + k - 1] - knots[i]
            d2 = knots[i + k] - knots[i + 1]
            if d1 > 0:
                nxt[:, i] += (t - knots[i]) / d1 * basis[:, i]
            if d2 > 0:
                nxt[:, i] += (knots[i + k] - t) / d2 * basis[:, i + 1]
        basis = nxt
    return basis[:, :n]


def _dehomogenise(p: np.ndarray) -> np.ndarray:
    w = p[..., 3:4]
    return p[..., :3] / np.where(w == 0, 1.0, w)


def nurb_curve(node: Node, sub) -> list[Piece]:
    f = node.fields
    order, n = int(f["order"]), int(f["nPoints"])
    pts = _f(f["points"]).reshape(-1, 4)
    knots = _f(f["knots"])
    if order < 2 or n < order or len(knots) != order + n:
        return []
    span = float(np.sum(np.linalg.norm(np.diff(_dehomogenise(pts), axis=0), axis=1)))  # control polygon length
    segments, _ = subdivision(sub, (16 * (n - order + 1), 1), (span, span))
    t = np.linspace(knots[order - 1], knots[n], segments + 1)
    curve = _dehomogenise(nurbs_basis(knots, order, n, t) @ pts)
    seg = np.stack([_ar(segments), _ar(segments) + 1], 1)
    return [Piece("lines", curve, seg, np.zeros(segments, np.int64), np.full(len(curve), -1))]


def nurb_patch(node: Node, sub) -> list[Piece]:
    f = node.fields
    uo, vo, rows, cols = int(f["uOrder"]), int(f["vOrder"]), int(f["numRows"]), int(f["numColumns"])
    pts = _f(f["points"]).reshape(rows, cols, 4)
    uk, vk = _f(f["uKnots"]), _f(f["vKnots"])
    if uo < 2 or vo < 2 or cols < uo or rows < vo or len(uk) != uo + cols or len(vk) != vo + rows:
        return []
    nu, nv = subdivision(sub, (8 * (cols - uo + 1), 8 * (rows - vo + 1)))
    u = np.linspace(uk[uo - 1], uk[cols], nu + 1)
    v = np.linspace(vk[vo - 1], vk[rows], nv + 1)
    bu = nurbs_basis(uk, uo, cols, u)  # (nu+1, cols)
    bv = nurbs_basis(vk, vo, rows, v)  # (nv+1, rows)
    surface = np.einsum("ur,vc,rcd->uvd", bu, bv, np.transpose(pts, (1, 0, 2)))  # u along columns, v along rows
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

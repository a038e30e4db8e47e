"""Picking: which objects, faces, edges or vertices a ray passes through, as the file's styles say.

The file decides what a pick reports.  A PickPartsStyle in scope (carried on
each DrawItem as ``pick_parts``) makes hits on meshes (Mesh, TriMesh, TriGrid)
report faces, edges or vertices; every other object is hit as a whole.  A
PickIDStyle in scope tags objects with a number a pick can be restricted to.
Objects under DoNotPick or DoNotDraw groups, and IOProxy representations that
are not drawn, never become DrawItems that are pickable, so they are never hit.

A forced mode (``mode="face"`` and so on, the editor's pick-mode toolbar)
reports that part kind on every faceted object (polygons, boxes, polyhedra,
meshes, lines and points); quadrics, NURBS and markers stay whole objects,
since their triangles are a tessellation, not parts of the file's.

Numbering follows the geometry's own: faces are the 3DMF face index each cell
carries (``cell_parts``); vertices are the object's vertex index
(``point_parts``; generated points such as a Box's corners are numbered by
first appearance of each distinct position); edges are the undirected
boundary edges of the faces, numbered by first appearance walking the faces in
order and each face's boundary in its own order (a TriMesh that stores an
edge list uses that list's numbering).

Intersection is vectorised numpy.  Large triangle sets get a cached
bounding-volume index: triangles sorted along a Morton curve, in chunks with
boxes, so a ray tests the few chunks it enters, nearest first.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable

import numpy as np

from .paths import CHILD_FMT, REF, format_path
from .scene.drawitem import DrawItem, Scene
from .scene.tessellate import FACETED  # noqa: F401 - geometry with faces, edges and vertices of its own (a forced part mode applies)

MESH_TYPES = frozenset({"Mesh", "TriMesh", "TriGrid"})
FACE, EDGE, VERTEX = 1, 2, 4
MODES = ("file", "object", "face", "edge", "vertex")
_FORCED = {"object": 0, "face": FACE, "edge": EDGE, "vertex": VERTEX}
CHUNK = 512
EDGE_SLACK = 1e-7  # barycentric slack at triangle edges
_CULL = {1: 1, 3: -1}  # BackfacingStyle Culled: back faces are not drawn, so not hit; CullFront the reverse


@dataclass
class Hit:
    path: tuple[str, ...]
    type_name: str
    pick_id: int | None
    part: str  # object | face | edge | vertex
    index: int | None  # part index (None for a whole object)
    vertices: tuple[int, ...]  # vertex indices of the part (both ends of an edge)
    position: tuple[float, float, float]
    distance: float
    item: int = field(default=-1, repr=False)  # index of the DrawItem in the scene
    face: int | None = field(default=None, repr=False)  # the face under the ray, whatever the part kind

    def as_dict(self) -> dict:
        """The JSON form ``3dmf pick --json`` prints."""
        return {"path": format_path(self.path), "type": self.type_name, "pick_id": self.pick_id, "part": self.part,
                "index": self.index, "vertices": list(self.vertices), "position": [float(v) for v in self.position],
                "distance": float(self.distance)}


def part_mask(item: DrawItem, mode: str = "file") -> int:
    """Which part kinds a hit on ``item`` reports: the file's PickPartsStyle on meshes, or a forced kind."""
    if mode not in MODES:
        raise ValueError(f"pick mode must be one of {', '.join(MODES)}, not {mode!r}")
    if mode != "file":
        if item.type_name not in FACETED:
            return 0
        if item.kind == "triangles" or (mode == "edge" and item.kind == "lines") or (mode == "vertex" and item.kind != "triangles"):
            return _FORCED[mode]
        return 0
    return int(item.pick_parts) & 7 if item.type_name in MESH_TYPES else 0


def pick_ray(scene: Scene, origin, direction, pick_id: int | None = None, mode: str = "file",
             tolerance: float = 0.0, slope: float = 0.0, skip: Iterable[tuple[str, ...]] = ()) -> list[Hit]:
    """Every object the ray hits, nearest first, one hit per object instance.

    ``tolerance + slope * distance`` is how far (world units) a line, point,
    vertex or edge may be from the ray and still count: a pixel's size at that
    depth when the ray comes from a click.  ``skip`` lists paths (and their
    subtrees) to ignore, such as objects hidden in the view.
    """
    o = np.asarray(origin, np.float64).reshape(3)
    d = np.asarray(direction, np.float64).reshape(3)
    norm = float(np.linalg.norm(d))
    if not norm or not np.isfinite(norm):
        raise ValueError("the pick direction must be a non-zero vector")
    d = d / norm
    hidden = {tuple(p) for p in skip}
    hits: list[Hit] = []
    for i, item in enumerate(scene.items):
        if not item.pickable or (pick_id is not None and item.pick_id != pick_id):
            continue
        if hidden and any(item.path[:k] in hidden for k in range(1, len(item.path) + 1)):
            continue
        hit = _pick_item(item, o, d, mode, tolerance, slope)
        if hit is not None:
            hit.item = i
            hits.append(hit)
    hits.sort(key=lambda h: h.distance)
    return hits


# -- one item ----------------------------------------------------------------------------------------

def _pick_item(item: DrawItem, o: np.ndarray, d: np.ndarray, mode: str, tol: float, slope: float) -> Hit | None:
    if len(item.points) == 0 or len(item.cells) == 0:
        return None
    mask = part_mask(item, mode)
    index = pick_index(item)
    if item.kind == "triangles" and item.fill == 0:
        found = index.intersect(o, d, _CULL.get(item.backfacing, 0))
        if found is None:
            return None
        tri, t = found
    elif item.kind == "triangles":  # drawn as edges or points: only what is drawn can be hit
        found = index.near_edges(o, d, tol, slope) if item.fill == 1 else index.near_points(o, d, tol, slope)
        if found is None:
            return None
        tri, t = found
    elif item.kind == "lines":
        found = index.near_segments(o, d, tol, slope)
        if found is None:
            return None
        seg, t = found
        position = o + t * d
        if mask & EDGE:
            a, b = index.vertex_ids[item.cells[seg]]
            return _hit(item, "edge", int(item.cell_parts[seg]), (int(a), int(b)), position, t)
        if mask & VERTEX:
            return _vertex_hit(item, index, item.cells[seg], position, t)
        return _hit(item, "object", None, (), position, t)
    else:  # points and markers
        found = index.near_point_cells(o, d, tol, slope)
        if found is None:
            return None
        cell, t = found
        position = o + t * d
        if mask & VERTEX:
            return _vertex_hit(item, index, np.atleast_1d(item.cells[cell]), position, t)
        return _hit(item, "object", None, (), position, t)
    position = o + t * d
    face = int(item.cell_parts[tri])
    hit = _face_part(item, index, face, mask, position, t, tol + slope * t)
    hit.face = face
    return hit


def _face_part(item, index: "PickIndex", face: int, mask: int, position, t: float, reach: float) -> Hit:
    """The part a hit on ``face`` reports: a vertex or edge within reach when asked for, else the face."""
    if not mask:
        return _hit(item, "object", None, (), position, t)
    ring = index.face_ring(face)  # point ids around the face, in order
    pts = item.points[ring]
    if mask & VERTEX:
        dist = np.linalg.norm(pts - position, axis=1)
        best = int(np.argmin(dist))
        if dist[best] <= reach or not mask & (FACE | EDGE):
            vid = int(index.vertex_ids[ring[best]])
            return _hit(item, "vertex", vid, (vid,), position, t)
    if mask & EDGE:
        a, b = pts, np.roll(pts, -1, axis=0)
        dist = _point_segment_distance(position, a, b)
        best = int(np.argmin(dist))
        if dist[best] <= reach or not mask & FACE:
            ends = (int(index.vertex_ids[ring[best]]), int(index.vertex_ids[ring[(best + 1) % len(ring)]]))
            return _hit(item, "edge", index.edge_number(ends), ends, position, t)
    vertices = tuple(int(v) for v in index.vertex_ids[ring])
    return _hit(item, "face", face, vertices, position, t)


def _vertex_hit(item, index: "PickIndex", candidates: np.ndarray, position, t: float) -> Hit:
    pts = item.points[candidates]
    best = int(candidates[int(np.argmin(np.linalg.norm(pts - position, axis=1)))])
    vid = int(index.vertex_ids[best])
    return _hit(item, "vertex", vid, (vid,), position, t)


def _hit(item: DrawItem, part: str, index: int | None, vertices: tuple, position, t: float) -> Hit:
    return Hit(item.path, item.type_name, item.pick_id, part, index, vertices,
               tuple(float(v) for v in position), float(t))


# -- per-item index (cached) ---------------------------------------------------------------------------

_CACHE: dict[tuple, "PickIndex"] = {}


def pick_index(item: DrawItem) -> "PickIndex":
    """The item's pick index, reused across re-evaluations while its geometry is unchanged."""
    key = (item.path, item.kind)
    cached = _CACHE.get(key)
    if cached is not None and cached.matches(item):
        return cached
    if len(_CACHE) > 4096:
        _CACHE.clear()
    index = _CACHE[key] = PickIndex(item)
    return index


def clear_cache() -> None:
    _CACHE.clear()


class PickIndex:
    """Per-item numbering (vertex ids, face rings, edge numbers) and the chunked triangle index, built lazily."""

    def __init__(self, item: DrawItem):
        self.points = item.points
        self.cells = item.cells
        self.parts = item.cell_parts
        self._vertex_ids: np.ndarray | None = None
        self._point_parts = item.point_parts
        self.edge_list = item.edge_list
        self._chunks: tuple | None = None
        self._edges: dict | None = None
        self._rings: dict[int, np.ndarray] = {}
        self._face_cells: tuple | None = None

    def matches(self, item: DrawItem) -> bool:
        pairs = ((self.points, item.points), (self.cells, item.cells), (self.parts, item.cell_parts),
                 (self._point_parts, item.point_parts), (self.edge_list, item.edge_list))
        for mine, theirs in pairs:
            if mine is theirs:
                continue
            if mine is None or theirs is None or mine.shape != theirs.shape or not np.array_equal(mine, theirs):
                return False
        return True

    # -- numbering ---------------------------------------------------------------------------
    @property
    def vertex_ids(self) -> np.ndarray:
        """The vertex index of every point: the object's own, or first appearance of a generated position."""
        if self._vertex_ids is None:
            ids = np.asarray(self._point_parts, np.int64).copy()
            generated = ids < 0
            if generated.any():
                _, first, inverse = np.unique(self.points[generated], axis=0, return_index=True, return_inverse=True)
                rank = np.empty(len(first), np.int64)  # number distinct positions by first appearance
                rank[np.argsort(first, kind="stable")] = np.arange(len(first))
                ids[generated] = rank[inverse.reshape(-1)]
            self._vertex_ids = ids
        return self._vertex_ids

    def face_ring(self, face: int) -> np.ndarray:
        """Point ids around one face: the boundary of its triangles, walked in the face's order."""
        ring = self._rings.get(face)
        if ring is None:
            ring = self._rings[face] = _boundary_ring(self.cells[self._cells_of(face)], self.vertex_ids)
        return ring

    def _cells_of(self, face: int) -> np.ndarray:
        if self._face_cells is None:
            parts = np.asarray(self.parts)
            if len(parts) > 1 and np.all(parts[1:] >= parts[:-1]):
                self._face_cells = ("sorted", parts)
            else:
                order = np.argsort(parts, kind="stable")
                self._face_cells = ("order", parts[order], order)
        if self._face_cells[0] == "sorted":
            parts = self._face_cells[1]
            lo, hi = np.searchsorted(parts, face), np.searchsorted(parts, face, side="right")
            return np.arange(lo, hi)
        _, sorted_parts, order = self._face_cells
        lo, hi = np.searchsorted(sorted_parts, face), np.searchsorted(sorted_parts, face, side="right")
        return np.sort(order[lo:hi])

    def edge_key(self, number: int) -> int | None:
        """The (min << 32 | max) vertex-id key of edge ``number`` (its numbering is built by edge_number)."""
        if self._edges is None:
            self.edge_number((0, 0))
        at = np.flatnonzero(self._edges["numbers"] == number)
        return int(self._edges["keys"][at[0]]) if len(at) else None

    def edge_number(self, ends: tuple[int, int]) -> int:
        """Index of an undirected edge (in vertex ids) among all faces' boundary edges, first appearance first."""
        if self._edges is None:
            if self.edge_list is not None:
                pairs = np.asarray(self.edge_list, np.int64)
                keys = np.minimum(pairs[:, 0], pairs[:, 1]) << 32 | np.maximum(pairs[:, 0], pairs[:, 1])
                unique, first = np.unique(keys, return_index=True)  # the first listed of duplicates
                self._edges = {"keys": unique, "numbers": first}
            else:
                self._edges = _number_edges(self.cells, self.parts, self.vertex_ids)
        a, b = ends
        key = (min(a, b) << 32) | max(a, b)
        keys, numbers = self._edges["keys"], self._edges["numbers"]
        at = int(np.searchsorted(keys, key))
        return int(numbers[at]) if at < len(keys) and keys[at] == key else -1

    # -- triangles -------------------------------------------------------------------------------
    def _build_chunks(self) -> tuple:
        cells = np.asarray(self.cells, np.int64)
        v0, v1, v2 = (self.points[cells[:, k]] for k in range(3))
        if len(cells) > CHUNK:
            centroid = v0 + v1 + v2
            order = np.argsort(_morton(centroid, centroid.min(axis=0), centroid.max(axis=0)))
            v0, v1, v2 = v0[order], v1[order], v2[order]
        else:
            order = np.arange(len(cells))
        starts = np.arange(0, len(cells), CHUNK)
        box_lo = np.minimum.reduceat(np.minimum(np.minimum(v0, v1), v2), starts, axis=0)
        box_hi = np.maximum.reduceat(np.maximum(np.maximum(v0, v1), v2), starts, axis=0)
        return order, starts, box_lo, box_hi, v0, v1 - v0, v2 - v0

    def intersect(self, o: np.ndarray, d: np.ndarray, cull: int = 0) -> tuple[int, float] | None:
        """Nearest triangle the ray enters, as (cell index, distance); ``cull`` as in :func:`_moller_trumbore`."""
        if self._chunks is None:
            self._chunks = self._build_chunks()
        order, starts, box_lo, box_hi, p0, e1, e2 = self._chunks
        t_enter, t_exit = _slab(o, d, box_lo, box_hi)
        candidates = np.flatnonzero((t_exit >= np.maximum(t_enter, 0.0)))
        if not len(candidates):
            return None
        candidates = candidates[np.argsort(t_enter[candidates], kind="stable")]
        best_t, best = np.inf, -1
        m = len(p0)
        step = 8
        for k in range(0, len(candidates), step):
            batch = candidates[k:k + step]
            if max(t_enter[batch[0]], 0.0) > best_t:
                break
            rows = np.concatenate([np.arange(starts[c], min(starts[c] + CHUNK, m)) for c in batch])
            t = _moller_trumbore(o, d, p0[rows], e1[rows], e2[rows], cull)
            j = int(np.argmin(t))
            if t[j] < best_t:
                best_t, best = float(t[j]), int(rows[j])
        if best < 0:
            return None
        return int(order[best]), best_t

    # -- lines, points and wireframe ---------------------------------------------------------------
    def near_segments(self, o, d, tol: float, slope: float, segments: np.ndarray | None = None):
        """Nearest segment passing within reach of the ray, as (segment index, distance)."""
        seg = self.cells if segments is None else segments
        t, gap = _ray_segment(o, d, self.points[seg[:, 0]], self.points[seg[:, 1]])
        return _nearest_within(t, gap, tol, slope)

    def near_point_cells(self, o, d, tol: float, slope: float):
        """Nearest point cell (a Point, a marker's anchor) within reach, as (cell index, distance)."""
        ids = np.asarray(self.cells).reshape(len(self.cells), -1)[:, 0]
        return _nearest_within(*_ray_points(o, d, self.points[ids]), tol, slope)

    def near_edges(self, o, d, tol: float, slope: float):
        """A wireframe-drawn triangle set: the triangle owning the nearest edge within reach."""
        edges = np.concatenate([self.cells[:, [0, 1]], self.cells[:, [1, 2]], self.cells[:, [2, 0]]])
        found = self.near_segments(o, d, tol, slope, edges)
        if found is None:
            return None
        j, t = found
        return j % len(self.cells), t

    def near_points(self, o, d, tol: float, slope: float):
        """A points-drawn triangle set: a triangle owning the nearest point within reach."""
        found = _nearest_within(*_ray_points(o, d, self.points), tol, slope)
        if found is None:
            return None
        p, t = found
        owner = int(np.flatnonzero((self.cells == p).any(axis=1))[0])
        return owner, t


def _ray_points(o, d, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance along the ray of each point's closest approach, and the gap there."""
    rel = points - o
    t = rel @ d
    return t, np.linalg.norm(rel - t[:, None] * d, axis=1)


def _nearest_within(t: np.ndarray, gap: np.ndarray, tol: float, slope: float) -> tuple[int, float] | None:
    """The nearest candidate in front of the ray whose gap is within ``tol + slope * t``."""
    ok = (t >= 0) & (gap <= tol + slope * np.maximum(t, 0))
    if not ok.any():
        return None
    cand = np.flatnonzero(ok)
    j = int(cand[np.argmin(t[cand])])
    return j, float(t[j])


# -- geometry helpers (vectorised) ---------------------------------------------------------------------

def _moller_trumbore(o, d, p0, e1, e2, cull: int = 0) -> np.ndarray:
    """Distance along the ray to each triangle (inf where missed).

    ``cull`` 1 ignores triangles seen from the back, -1 those seen from the
    front (BackfacingStyle Culled / CullFront: what is not drawn is not hit).
    """
    pvec = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, pvec)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        tvec = o - p0
        u = np.einsum("ij,ij->i", tvec, pvec) * inv
        qvec = np.cross(tvec, e1)
        v = (qvec @ d) * inv
        t = np.einsum("ij,ij->i", e2, qvec) * inv
        # a hair of slack so a ray through an edge shared by two triangles cannot slip between them
        ok = (np.abs(det) > 1e-300) & (u >= -EDGE_SLACK) & (v >= -EDGE_SLACK) & (u + v <= 1 + EDGE_SLACK) & (t >= 0)
        if cull:
            ok &= det * cull > 0
    return np.where(ok, t, np.inf)


def _slab(o, d, lo, hi) -> tuple[np.ndarray, np.ndarray]:
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1 = (lo - o) * inv
        t2 = (hi - o) * inv
    # a zero direction component: inside the slab means unbounded, outside means never
    t1 = np.where(np.isnan(t1), -np.inf, t1)
    t2 = np.where(np.isnan(t2), np.inf, t2)
    return np.minimum(t1, t2).max(axis=1), np.maximum(t1, t2).min(axis=1)


def _morton(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """30-bit Morton codes (10 bits per axis) of points in the box lo..hi: nearby points, nearby codes."""
    span = np.where(hi - lo > 0, hi - lo, 1.0)
    q = np.clip(((p - lo) * (1023 / span)).astype(np.int64), 0, 1023)
    code = np.zeros(len(p), np.int64)
    for axis in range(3):
        x = q[:, axis]
        x = (x | (x << 16)) & 0x030000FF  # spread the 10 bits two apart (the usual magic-number steps)
        x = (x | (x << 8)) & 0x0300F00F
        x = (x | (x << 4)) & 0x030C30C3
        x = (x | (x << 2)) & 0x09249249
        code |= x << axis
    return code


def _ray_segment(o, d, a, b) -> tuple[np.ndarray, np.ndarray]:
    """For each segment: distance along the ray of its closest approach, and the gap there."""
    u = b - a
    w = a - o
    uu = np.einsum("ij,ij->i", u, u)
    ud = u @ d
    wd = w @ d
    wu = np.einsum("ij,ij->i", w, u)
    denom = uu - ud * ud
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-300, (ud * wd - wu) / denom, 0.0)
    s = np.clip(np.nan_to_num(s), 0.0, 1.0)
    closest = a + s[:, None] * u
    t = (closest - o) @ d
    gap = np.linalg.norm(closest - (o + np.maximum(t, 0)[:, None] * d), axis=1)
    return t, gap


def _point_segment_distance(p, a, b) -> np.ndarray:
    u = b - a
    uu = np.einsum("ij,ij->i", u, u)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(uu > 0, np.einsum("ij,ij->i", p - a, u) / uu, 0.0)
    s = np.clip(s, 0.0, 1.0)
    return np.linalg.norm(a + s[:, None] * u - p, axis=1)


def _boundary_ring(tris: np.ndarray, vertex_ids: np.ndarray) -> np.ndarray:
    """Walk the boundary of a face's triangles (edges used once) in the order they first appear."""
    if len(tris) == 1:
        return tris[0].copy()
    directed = np.stack([tris, np.roll(tris, -1, axis=1)], axis=2).reshape(-1, 2)  # v0v1, v1v2, v2v0 per cell
    ids = vertex_ids[directed]
    key = np.minimum(ids[:, 0], ids[:, 1]) << 32 | np.maximum(ids[:, 0], ids[:, 1])
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    boundary = directed[counts[inverse.reshape(-1)] == 1]
    if not len(boundary):
        return np.unique(tris)
    nxt = {int(a): int(b) for a, b in boundary}
    ring = [int(boundary[0, 0])]
    while len(ring) <= len(boundary):
        following = nxt.get(ring[-1])
        if following is None or following == ring[0]:
            break
        ring.append(following)
    return np.asarray(ring, np.int64)


def _number_edges(cells: np.ndarray, parts: np.ndarray, vertex_ids: np.ndarray) -> dict:
    """Undirected boundary edges of every face, numbered by first appearance (faces in order)."""
    tris = np.asarray(cells, np.int64)
    n = len(tris)
    directed = np.stack([tris, np.roll(tris, -1, axis=1)], axis=2).reshape(-1, 2)
    ids = vertex_ids[directed]
    key = np.minimum(ids[:, 0], ids[:, 1]) << 32 | np.maximum(ids[:, 0], ids[:, 1])
    parts = np.asarray(parts, np.int64)
    if n > 1 and not np.all(parts[1:] >= parts[:-1]):
        walk = np.repeat(np.argsort(parts, kind="stable") * 3, 3) + np.tile(np.arange(3), n)
        key, face = key[walk], np.repeat(parts[walk[::3] // 3], 3)
    else:
        face = np.repeat(parts, 3)
    if n > 1 and np.any(parts[1:] == parts[:-1]):
        # an edge shared by two triangles of one face is inside it, not on its boundary
        order = np.lexsort((key, face))
        fk, kk = face[order], key[order]
        starts = np.r_[True, (fk[1:] != fk[:-1]) | (kk[1:] != kk[:-1])]
        run = np.cumsum(starts) - 1
        boundary = np.empty(len(key), bool)
        boundary[order] = np.bincount(run)[run] == 1
        key = key[boundary]
    unique, first = np.unique(key, return_index=True)
    numbers = np.empty(len(unique), np.int64)
    numbers[np.argsort(first, kind="stable")] = np.arange(len(unique))
    return {"keys": unique, "numbers": numbers}


_PART_LISTS = {"face": "FaceAttributeSetList", "vertex": "VertexAttributeSetList"}


def part_attribute_set(node, path: tuple[str, ...], kind: str, index: int) -> tuple[str, ...] | None:
    """Path of the attribute set a face or vertex gets from its geometry's set list, if it has one."""
    from .scene.evaluate import set_list_members

    wanted = _PART_LISTS.get(kind)
    if wanted is None or node is None:
        return None
    for i, child in enumerate(node.children):
        target = child.target if getattr(child, "target", None) is not None else child
        if target.type_name != wanted:
            continue
        position = set_list_members(target).get(int(index))
        if position is None:
            return None
        step = path + (CHILD_FMT % i,) + ((REF,) if target is not child else ())
        return step + (CHILD_FMT % position,)
    return None

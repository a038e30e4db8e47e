"""Semantic checks of a document: invalid topology and degenerate geometry.

Readers run these after parsing, so a user opening a file sees, for example,
that a Box has parallel axes or a Mesh face names a vertex that does not
exist.  Checks are vectorised; per-face area checks on very large meshes are
left to ``deep=True`` (``3dmf validate``) so that opening stays fast.
"""
from __future__ import annotations

from typing import Callable, Iterator

import numpy as np

from .attribute_arrays import ARRAY_POSITIONS
from .node import Node, Ref, UnknownNode
from .scene.pixels import PIXMAP_TYPES
from .values import Ragged

EPS = 1e-12
QUICK_FACE_LIMIT = 200_000

Issue = tuple[str, str]  # (severity, message)
Check = Callable[[Node, bool], Iterator[Issue]]


def _vec(v) -> np.ndarray:
    return np.asarray(v, np.float64)


def _no_span(v: np.ndarray) -> np.ndarray:
    """For vector triples ``v`` (n, 3, 3): which do not span 3-D space (one formula for one node or many)."""
    scale = np.prod(np.sqrt(np.sum(v * v, axis=2)), axis=1)
    return (np.abs(np.linalg.det(v)) <= EPS * np.maximum(scale, 1e-30)) | (scale == 0)


def _independent(*names: str, what: str) -> Check:
    def check(node: Node, deep: bool) -> Iterator[Issue]:
        vecs = [node.fields.get(n) for n in names]
        if any(v is None for v in vecs):
            return
        if len(vecs) == 3:
            if _no_span(np.array([[_vec(v) for v in vecs]]))[0]:
                yield "warning", f"{node.type_name} is degenerate: its {what} do not span 3-D space"
        else:
            cross = np.cross(_vec(vecs[0]), _vec(vecs[1]))
            if np.linalg.norm(cross) <= EPS * max(np.linalg.norm(_vec(vecs[0])) * np.linalg.norm(_vec(vecs[1])), 1e-30):
                yield "warning", f"{node.type_name} is degenerate: its {what} are zero or parallel"
    check.triple = (names, what) if len(names) == 3 else None  # type: ignore[attr-defined]  # batched by _batch_triples
    return check


def _positive(name: str) -> Check:
    def check(node: Node, deep: bool) -> Iterator[Issue]:
        v = node.fields.get(name)
        if v is not None and not v > 0:
            yield "warning", f"{node.type_name}.{name} is {v}, it must be positive"
    return check


def _newell(points: np.ndarray) -> np.ndarray:
    p = points.astype(np.float64)
    q = np.roll(p, -1, axis=0)
    return np.array([np.sum((p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2])),
                     np.sum((p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0])),
                     np.sum((p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1]))])


def _min_vertices(field: str, minimum: int) -> Check:
    def check(node: Node, deep: bool) -> Iterator[Issue]:
        pts = node.fields.get(field)
        if pts is not None and len(pts) < minimum:
            yield "warning", f"{node.type_name} has {len(pts)} vertices; at least {minimum} are needed (invalid topology)"
    return check


def _check_line(node: Node, deep: bool) -> Iterator[Issue]:
    v = node.fields.get("vertices")
    if v is not None and len(v) == 2 and np.array_equal(_vec(v[0]), _vec(v[1])):
        yield "warning", "Line is degenerate: its two ends coincide"


def _newell_small(points: list) -> float:
    """|Newell normal| of a few points in plain Python (numpy costs more than the work here)."""
    nx = ny = nz = 0.0
    n = len(points)
    for i in range(n):
        x0, y0, z0 = points[i]
        x1, y1, z1 = points[(i + 1) % n]
        nx += (y0 - y1) * (z0 + z1)
        ny += (z0 - z1) * (x0 + x1)
        nz += (x0 - x1) * (y0 + y1)
    return (nx * nx + ny * ny + nz * nz) ** 0.5


def _check_flat_area(field: str) -> Check:
    def check(node: Node, deep: bool) -> Iterator[Issue]:
        v = node.fields.get(field)
        if v is None or len(v) < 3:
            return
        area = _newell_small(v.tolist()) if len(v) <= 64 else float(np.linalg.norm(_newell(np.asarray(v))))
        if area <= EPS:
            yield "warning", f"{node.type_name} is degenerate: it has no area (its vertices are collinear or coincide)"
    return check


def _check_polyline(node: Node, deep: bool) -> Iterator[Issue]:
    v = node.fields.get("vertices")
    if v is None:
        return
    if len(v) < 2:
        yield "warning", f"PolyLine has {len(v)} vertices; at least 2 are needed (invalid topology)"
    elif np.all(np.asarray(v) == np.asarray(v)[0]):
        yield "warning", "PolyLine is degenerate: all its vertices coincide"


def _check_general_polygon(node: Node, deep: bool) -> Iterator[Issue]:
    contours: Ragged | None = node.fields.get("contours")
    if contours is None:
        return
    if len(contours) == 0:
        yield "warning", "GeneralPolygon has no contours (invalid topology)"
        return
    short = np.flatnonzero(contours.lengths < 3)
    if short.size:
        yield "warning", f"GeneralPolygon contour {int(short[0])} has {int(contours.lengths[short[0]])} vertices; at least 3 are needed (invalid topology)"
        return
    off = contours.offsets
    areas = [np.linalg.norm(_newell(np.asarray(contours.values[off[i]:off[i + 1]]))) for i in range(len(contours))]
    if max(areas) <= EPS:
        yield "warning", "GeneralPolygon is degenerate: it has no area"


def _check_trigrid(node: Node, deep: bool) -> Iterator[Issue]:
    r, c = node.fields.get("numRows", 0), node.fields.get("numColumns", 0)
    if r < 2 or c < 2:
        yield "warning", f"TriGrid is {r}x{c}; at least 2x2 vertices are needed (invalid topology)"


def _check_mesh(node: Node, deep: bool) -> Iterator[Issue]:
    verts = node.fields.get("vertices")
    faces: Ragged | None = node.fields.get("faces")
    if verts is None or faces is None:
        return
    nv = len(verts)
    if nv < 3:
        yield "warning", f"Mesh has {nv} vertices; at least 3 are needed (invalid topology)"
    counts = np.asarray(faces.counts, np.int64)
    if len(counts) and counts[0] < 0:
        yield "warning", "Mesh hole contour comes before any face (invalid topology)"
    short = np.flatnonzero(np.abs(counts) < 3)
    if short.size:
        yield "warning", f"Mesh face record {int(short[0])} has {abs(int(counts[short[0]]))} vertex indices; at least 3 are needed (invalid topology)"
    idx = np.asarray(faces.values)
    if idx.size and int(idx.max()) >= nv:
        yield "warning", f"Mesh face refers to vertex {int(idx.max())}, but the mesh has {nv} vertices (invalid topology)"
        return
    if short.size or not idx.size:
        return
    if len(counts) <= QUICK_FACE_LIMIT or deep:
        bad = _degenerate_mesh_faces(np.asarray(verts, np.float64), counts, idx)
        if bad:
            yield "warning", f"Mesh has {bad} degenerate face(s) with no area"


def _degenerate_mesh_faces(verts: np.ndarray, counts: np.ndarray, idx: np.ndarray) -> int:
    """Faces (not holes) whose Newell normal vanishes, computed for all faces at once."""
    if np.all(counts == 3):  # a triangle mesh: one cross product per face
        tri = verts[idx.reshape(-1, 3).astype(np.intp)]
        area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        return int(np.count_nonzero(~(area > EPS)))
    lengths = np.abs(counts)
    starts = np.concatenate(([0], np.cumsum(lengths)[:-1]))
    record = np.repeat(np.arange(len(counts)), lengths)
    nxt = np.arange(len(idx)) + 1
    ends = starts + lengths
    nxt[ends - 1] = starts
    p = verts[idx]
    q = verts[idx[nxt]]
    terms = np.stack([(p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2]),
                      (p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0]),
                      (p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1])], axis=1)
    normals = np.stack([np.bincount(record, weights=terms[:, k], minlength=len(counts)) for k in range(3)], axis=1)
    area = np.linalg.norm(normals, axis=1)
    return int(np.count_nonzero((area <= EPS) & (counts > 0)))


def _check_trimesh(node: Node, deep: bool) -> Iterator[Issue]:
    f = node.fields
    tris = f.get("triangles")
    pts = f.get("points")
    if tris is None or pts is None:
        return
    if f.get("numTriangles", 0) == 0:
        yield "warning", "TriMesh has no triangles (QuickDraw 3D and Quesa reject it)"
    if len(pts) == 0:
        yield "warning", "TriMesh has no points"
    tris = np.asarray(tris)
    if tris.size and int(tris.max()) >= len(pts):
        yield "warning", f"TriMesh triangle refers to point {int(tris.max())}, but it has {len(pts)} points (invalid topology)"
        return
    edges = np.asarray(f.get("edges", np.zeros((0, 4))))
    if edges.size:
        pe = edges[:, :2]
        te = edges[:, 2:]
        if np.any((pe >= len(pts)) & (pe != 0xFFFFFFFF)) or np.any((te >= len(tris)) & (te != 0xFFFFFFFF)):
            yield "warning", "TriMesh edge refers to a point or triangle that does not exist (invalid topology)"
    arrays = [c for c in node.children if c.type is not None and c.type.name == "AttributeArray" and not isinstance(c, Ref)]
    for pos, where in ARRAY_POSITIONS.items():
        have = sum(1 for a in arrays if a.fields.get("positionOfArray") == pos)
        if have != f.get(where.types_field, 0):
            yield "warning", (f"TriMesh declares {f.get(where.types_field)} {where.element} attribute types but has {have} "
                              "AttributeArray(s) for them")
    if tris.size and (len(tris) <= QUICK_FACE_LIMIT or deep):
        p = np.asarray(pts, np.float64)
        t = tris.astype(np.int64)
        area = np.linalg.norm(np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]), axis=1)
        bad = int(np.count_nonzero(area <= EPS))
        if bad:
            yield "warning", f"TriMesh has {bad} degenerate triangle(s) with no area"


def _check_nurb_curve(node: Node, deep: bool) -> Iterator[Issue]:
    f = node.fields
    order, n = f.get("order", 0), f.get("nPoints", 0)
    if order < 2 or n < order:
        yield "warning", f"NURBCurve of order {order} with {n} points is invalid (order >= 2 and points >= order needed)"
    yield from _knots_and_weights(node, [("knots", f.get("knots"))], f.get("points"))


def _check_nurb_patch(node: Node, deep: bool) -> Iterator[Issue]:
    f = node.fields
    if f.get("uOrder", 0) < 2 or f.get("vOrder", 0) < 2 or f.get("numColumns", 0) < f.get("uOrder", 0) \
            or f.get("numRows", 0) < f.get("vOrder", 0):
        yield "warning", "NURBPatch orders and control-point counts are inconsistent (order >= 2, points >= order in each direction)"
    yield from _knots_and_weights(node, [("uKnots", f.get("uKnots")), ("vKnots", f.get("vKnots"))], f.get("points"))


def _knots_and_weights(node: Node, knots, points) -> Iterator[Issue]:
    for name, k in knots:
        if k is not None and len(k) > 1 and np.any(np.diff(np.asarray(k, np.float64)) < 0):
            yield "warning", f"{node.type_name}.{name} decreases somewhere (knots must be non-decreasing)"
    if points is not None and len(points) and np.any(np.asarray(points)[:, -1] <= 0):
        yield "warning", f"{node.type_name} has control points with non-positive weights"


def _check_set_list(node: Node, deep: bool) -> Iterator[Issue]:
    f = node.fields
    n_obj = f.get("nObjects", 0)
    idx = np.asarray(f.get("indices", []), np.int64)
    if idx.size and (idx.max() >= n_obj or np.any(np.diff(idx) <= 0)):
        yield "warning", f"{node.type_name} indices must be increasing and below nObjects ({n_obj})"
        return
    packing = f.get("packing")
    expected = len(idx) if packing == 0 else n_obj - len(idx) if packing == 1 else None
    if packing not in (0, 1):
        yield "warning", f"{node.type_name} has unknown packing {packing}; the list and its sets are ignored"
    elif expected != len(node.children) and not (packing == 0 and len(idx) == 0 and len(node.children) == n_obj):
        yield "warning", f"{node.type_name} selects {expected} element(s) but has {len(node.children)} attribute set(s)"


def _check_pixmap(node: Node, deep: bool) -> Iterator[Issue]:
    f = node.fields
    bits = {0: 32, 1: 32, 2: 16, 3: 16, 4: 16, 5: 24}.get(f.get("pixelType"))
    if bits is not None and f.get("rowBytes", 0) * 8 < f.get("width", 0) * bits:
        yield "warning", f"{node.type_name} rowBytes {f.get('rowBytes')} is too small for {f.get('width')} pixels of {bits} bits"


CHECKS: dict[str, list[Check]] = {
    "Box": [_independent("orientation", "majorAxis", "minorAxis", what="axes")],
    "Cone": [_independent("orientation", "majorRadius", "minorRadius", what="axis and radii")],
    "Cylinder": [_independent("orientation", "majorRadius", "minorRadius", what="axis and radii")],
    "Ellipsoid": [_independent("orientation", "majorRadius", "minorRadius", what="axis and radii")],
    "Torus": [_independent("orientation", "majorRadius", "minorRadius", what="axis and radii"), _positive("ratio")],
    "Disk": [_independent("majorRadius", "minorRadius", what="radii")],
    "Ellipse": [_independent("majorRadius", "minorRadius", what="radii")],
    "Line": [_check_line],
    "Triangle": [_check_flat_area("vertices")],
    "Polygon": [_min_vertices("vertices", 3), _check_flat_area("vertices")],
    "PolyLine": [_check_polyline],
    "GeneralPolygon": [_check_general_polygon],
    "TriGrid": [_check_trigrid],
    "Mesh": [_check_mesh],
    "TriMesh": [_check_trimesh],
    "NURBCurve": [_check_nurb_curve],
    "NURBPatch": [_check_nurb_patch],
    "FaceAttributeSetList": [_check_set_list],
    "VertexAttributeSetList": [_check_set_list],
    "GeometryAttributeSetList": [_check_set_list],
    **{name: [_check_pixmap] for name in PIXMAP_TYPES},
}


def _check_stored_box(node: Node, deep: bool) -> Iterator[Issue]:
    """A bounding box the file stores (declared in the catalogue) must be the box of its points."""
    from .derived import stale_box

    found = stale_box(node.type, node.fields)
    if found is None:
        return
    spec, true = found
    stored = tuple(node.fields[name] for name in spec.fields)
    wanted = tuple(true[name] for name in spec.fields)
    yield "warning", (f"{node.type_name} stored bounding box {'/'.join(spec.fields)} {_show(stored)} does not match its "
                      f"{spec.points}, which give {_show(wanted)} (an edit recomputes it; a save keeps it as read)")


def _show(values: tuple) -> str:
    def one(v):
        if isinstance(v, tuple):
            return "(" + " ".join(f"{float(x):g}" for x in v) + ")"
        return "empty" if v else "not empty"
    return " ".join(one(v) for v in values)


def _add_box_checks() -> None:
    """Every type declaring a stored box gets its check (data in the catalogue, not per-type code here)."""
    from .catalogue_data import CATALOGUE

    for t in CATALOGUE:
        if t.boxes:
            CHECKS.setdefault(t.name, []).append(_check_stored_box)


_add_box_checks()


def check_node(node: Node, deep: bool = False) -> list[Issue]:
    checks = CHECKS.get(node.type.name) if node.type is not None else None
    if not checks or isinstance(node, (Ref, UnknownNode)) or node.raw is not None:
        return []
    out: list[Issue] = []
    for check in checks:
        try:
            out.extend(check(node, deep))
        except (TypeError, ValueError, IndexError, KeyError) as exc:  # odd values: report, never crash
            out.append(("warning", f"{node.type_name} could not be checked ({exc})"))
    return out


def _batch_triangles(nodes: list[Node], deep: bool, stacked: list) -> Iterator[tuple[Node, str, str]]:
    """All Triangles at once: 100k of them cost one numpy pass, not 100k small ones."""
    groups: list[tuple[list[Node], np.ndarray]] = []
    covered: set[int] = set()
    for run_nodes, columns in stacked:
        groups.append((run_nodes, np.asarray(columns["vertices"], np.float64)))
        covered.update(map(id, run_nodes))
    rest = [] if len(covered) == len(nodes) else \
        [n for n in nodes if id(n) not in covered and np.shape(n.fields.get("vertices")) == (3, 3)]
    if rest:
        flat = b"".join(np.asarray(n.fields["vertices"], np.float32).tobytes() for n in rest)
        groups.append((rest, np.frombuffer(flat, np.float32).reshape(-1, 3, 3).astype(np.float64)))
    for group, v in groups:
        area = np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
        for k in np.flatnonzero(~(area > EPS)):
            yield group[k], "warning", "Triangle is degenerate: it has no area (its vertices are collinear or coincide)"


def _batch_triples(nodes: list[Node], deep: bool, stacked: list) -> Iterator[tuple[Node, str, str]]:
    """Types whose first check is three independent vectors (Box, Ellipsoid, ...): 125,000 of them in a few passes.

    Nodes are taken a few thousand at a time, so the temporary arrays stay small next to the nodes.
    The other checks of the type still run per node, after it (the order check_node gives them).
    """
    checks = CHECKS[nodes[0].type.name]
    names, what = checks[0].triple
    for lo in range(0, len(nodes), _TRIPLE_CHUNK):
        part = nodes[lo:lo + _TRIPLE_CHUNK]
        try:
            rows = [[node.fields.get(n) for n in names] for node in part]
            have = [i for i, row in enumerate(rows) if not any(v is None for v in row)]
            v = np.array([rows[i] for i in have], np.float64).reshape(len(have), 3, 3)
        except (TypeError, ValueError):  # odd values somewhere: each node on its own says which
            for node in part:
                yield from _checked(checks[0], node, deep)
            continue
        for k in np.flatnonzero(_no_span(v)).tolist():
            node = part[have[k]]
            yield node, "warning", f"{node.type_name} is degenerate: its {what} do not span 3-D space"
    for check in checks[1:]:
        for node in nodes:
            yield from _checked(check, node, deep)


_TRIPLE_CHUNK = 4096


def _checked(check: Check, node: Node, deep: bool) -> Iterator[tuple[Node, str, str]]:
    """One check of one node, as check_node runs it (odd values are reported, never raised)."""
    try:
        for severity, message in check(node, deep):
            yield node, severity, message
    except (TypeError, ValueError, IndexError, KeyError) as exc:
        yield node, "warning", f"{node.type_name} could not be checked ({exc})"


BATCH_CHECKS = {"Triangle": _batch_triangles}
BATCH_CHECKS.update({name: _batch_triples for name, checks in CHECKS.items() if getattr(checks[0], "triple", None)})


def validate(doc, deep: bool = False, stacked: dict | None = None,
             by_type: dict[str, list[Node]] | None = None) -> Iterator[tuple[tuple[str, ...], Node, str, str]]:
    """(path, node, severity, message) for every problem found in the tree.

    Nodes are grouped by type first so that types with many instances are
    checked in one vectorised pass; a reader that decoded runs of objects into
    arrays passes them as ``stacked`` ({type name: [(nodes, {field: array})]})
    so they are not gathered again, and may pass the nodes it made by type
    (``by_type``) to spare a walk of the tree.  Paths are worked out only for
    nodes that have a problem.
    """
    if by_type is None:
        from .catalogue_data import CATALOGUE

        checked = {CATALOGUE[name]: name for name in CHECKS}
        by_type = {}
        for node in doc.nodes():
            name = checked.get(node.type)
            if name is not None and node.raw is None:
                by_type.setdefault(name, []).append(node)
    else:
        by_type = {name: nodes for name, nodes in by_type.items() if name in CHECKS}
    problems: list[tuple[Node, str, str]] = []
    with np.errstate(all="ignore"):  # NaN or huge coordinates are reported as degenerate, not warned about
        _run_checks(by_type, deep, stacked or {}, problems)
    if not problems:
        return
    yield from _with_paths(doc, problems)


def _run_checks(by_type: dict[str, list[Node]], deep: bool, stacked: dict, problems: list) -> None:
    for name, nodes in by_type.items():
        batch = BATCH_CHECKS.get(name)
        if batch is not None and len(nodes) > 1:
            problems.extend(batch(nodes, deep, stacked.get(name, [])))
            continue
        for node in nodes:
            problems.extend((node, severity, message) for severity, message in check_node(node, deep))


def _with_paths(doc, problems: list) -> Iterator[tuple[tuple[str, ...], Node, str, str]]:
    paths: dict[int, tuple[str, ...]] = {}
    wanted = {id(n) for n, _, _ in problems}
    for path, node in doc.walk():
        if id(node) in wanted and id(node) not in paths:
            paths[id(node)] = path
    order = {key: i for i, key in enumerate(paths)}
    problems.sort(key=lambda p: order.get(id(p[0]), len(order)))
    for node, severity, message in problems:
        yield paths.get(id(node), ()), node, severity, message

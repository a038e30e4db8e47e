"""Editing parts of a mesh: move picked vertices, delete picked faces (issue 12 point 2).

Parts are numbered as :mod:`threedmf.model.pick` numbers them: a vertex is the
object's own vertex index (a row of its points), a face is the 3DMF face index
(a TriMesh triangle; a Mesh face, the records with positive counts, its hole
contours belonging to it).  Every edit is an ordinary model command, so undo is
exact and the rule book's derived fields (counts, stored boxes) follow.
"""
from __future__ import annotations

from typing import Iterable

import numpy as np

from .commands import Batch, Command, CommandError, Delete, SetArrayElements, SetFields
from .document import Document
from .paths import CHILD_FMT, parse_path
from .scene.evaluate import Hooks, State, StopTraversal, deref, set_list_members, walk
from .values import Ragged

Path = tuple[str, ...]
NONE = 0xFFFFFFFF  # a TriMesh edge's "no triangle"
#: the field holding an object's vertex positions (the point list a vertex index is a row of)
POINT_FIELDS = {"TriMesh": "points", "Mesh": "vertices", "TriGrid": "vertices", "Polyhedron": "vertices",
                "PolyLine": "vertices", "Triangle": "vertices", "Polygon": "vertices", "Line": "vertices",
                "PointList": "points"}


class _MatrixAt(Hooks):
    """Records the accumulated matrix in force where the traversal meets ``target`` first."""

    def __init__(self, target: Path):
        self.target = target
        self.matrix: np.ndarray | None = None

    def enter(self, node, path, state: State) -> bool:
        if tuple(path) == self.target:
            self.matrix = np.array(state.matrix, np.float64)
            raise StopTraversal  # found: nothing after it matters
        # other geometry is skipped, so finding the matrix never tessellates the scene (a drag asks on every move)
        return node.type is None or node.type.category != "geometry"


def local_matrix(doc: Document, path: Path | str) -> np.ndarray:
    """The 4x4 (row-vector) matrix taking the object's local points to world space, as the evaluator accumulates it.

    An object the traversal never reaches (hidden, unpicked) is taken as untransformed.
    """
    hooks = _MatrixAt(parse_path(path))
    walk(doc, hooks)
    return np.eye(4) if hooks.matrix is None else hooks.matrix


def _node(doc: Document, path: Path):
    node = deref(doc.node_at(path))
    if node is None or node.type is None:
        raise CommandError(f"{'/'.join(path)} is not a decoded object")
    return node


def move_vertices(doc: Document, path: Path | str, vertex_indices: Iterable[int], delta_world,
                  control: str | None = None) -> Command:
    """Move vertices by a world-space step: a SetArrayElements on the object's points.

    ``delta_world`` is the step since the previous call of the same drag (the
    values are computed from the points as they are now), so commands of one
    drag pushed with one ``control`` merge into one undo step back to before
    the drag.  The world step becomes a local one through the inverse of the
    accumulated matrix's linear part (translations do not move a difference).
    """
    path = parse_path(path)
    node = _node(doc, path)
    name = POINT_FIELDS.get(node.type.name)
    points = node.fields.get(name) if name else None
    if not isinstance(points, np.ndarray) or points.ndim != 2 or points.shape[1] != 3:
        raise CommandError(f"{node.type.name} has no point array whose vertices can be moved")
    rows = np.unique(np.asarray(list(vertex_indices), np.int64))
    if rows.size and (rows.min() < 0 or rows.max() >= len(points)):
        raise CommandError(f"vertex {int(rows.max())} is outside {node.type.name}.{name} ({len(points)} points)")
    linear = local_matrix(doc, path)[:3, :3]
    try:
        step = np.asarray(delta_world, np.float64).reshape(3) @ np.linalg.inv(linear)
    except np.linalg.LinAlgError:
        raise CommandError("the object's transform is singular; its vertices cannot follow a world step") from None
    values = points[rows].astype(np.float64) + step
    command = SetArrayElements(path, name, rows, values, control=control)
    command.text = f"Move {len(rows)} vertex" + ("" if len(rows) == 1 else "es")
    return command


def delete_faces(doc: Document, path: Path | str, face_indices: Iterable[int]) -> Command:
    """Remove faces of a TriMesh or a Mesh, keeping its arrays, lists and counts consistent (one undo step).

    Points stay (unused points are allowed; the stored box stays the box of the points).
    """
    path = parse_path(path)
    node = _node(doc, path)
    faces = np.unique(np.asarray(list(face_indices), np.int64))
    if node.type.name == "TriMesh":
        commands = _trimesh_delete(node, path, faces)
    elif node.type.name == "Mesh":
        commands = _mesh_delete(node, path, faces)
    else:
        raise CommandError(f"faces of a {node.type.name} cannot be deleted (only TriMesh and Mesh)")
    n = len(faces)
    return Batch(commands, text=f"Delete {n} face" + ("" if n == 1 else "s"))


def _renumber(keep: np.ndarray) -> np.ndarray:
    """Old element -> new element number (-1 for removed)."""
    return np.where(keep, np.cumsum(keep) - 1, -1)


def _rows(values, n: int, keep: np.ndarray):
    """The rows of a per-element array that survive (a flat array of n*k values is cut per element)."""
    arr = np.asarray(values)
    if n == 0 or arr.size == 0:
        return arr
    if len(arr) == n:
        return arr[keep]
    if arr.ndim == 1 and arr.size % n == 0:
        return arr.reshape(n, -1)[keep].reshape(-1)
    raise CommandError(f"an attribute array of {len(arr)} values does not match {n} elements")


def _trimesh_delete(node, path: Path, faces: np.ndarray) -> list[Command]:
    tris = np.asarray(node.fields["triangles"])
    n = len(tris)
    if faces.size and (faces.min() < 0 or faces.max() >= n):
        raise CommandError(f"face {int(faces.max())} is outside the TriMesh ({n} triangles)")
    keep = np.ones(n, bool)
    keep[faces] = False
    new_id = _renumber(keep)
    fields: dict = {"triangles": tris[keep], "numTriangles": int(keep.sum())}
    edges = node.fields.get("edges")
    edge_keep = None
    if isinstance(edges, np.ndarray) and len(edges):
        e = edges.astype(np.int64)
        te = e[:, 2:]
        valid = (te >= 0) & (te < n) & (te != NONE)
        mapped = np.where(valid, new_id[np.clip(te, 0, max(n - 1, 0))], -1)
        edge_keep = ~(valid.any(axis=1) & (mapped < 0).all(axis=1))  # an edge of removed triangles only goes
        te_new = np.where(mapped >= 0, mapped, np.where(valid, NONE, te))
        new_edges = np.concatenate([e[:, :2], te_new], axis=1).astype(edges.dtype)[edge_keep]
        fields["edges"] = new_edges
        fields["numEdges"] = int(edge_keep.sum())
    fields = {k: v for k, v in fields.items() if k in node.type.all_fields}
    commands: list[Command] = [SetFields(path, fields, text="Delete faces")]
    for i, child in enumerate(node.children):
        if child.type is None or child.type.name != "AttributeArray" or "values" not in child.fields:
            continue
        pos = child.fields.get("positionOfArray")
        if pos == 0:
            commands.append(SetFields(path + (CHILD_FMT % i,), {"values": _rows(child.fields["values"], n, keep)}))
        elif pos == 1 and edge_keep is not None:
            commands.append(SetFields(path + (CHILD_FMT % i,),
                                      {"values": _rows(child.fields["values"], len(edge_keep), edge_keep)}))
    return commands


def _mesh_delete(node, path: Path, faces: np.ndarray) -> list[Command]:
    rag: Ragged = node.fields["faces"]
    counts = np.asarray(rag.counts, np.int64)
    is_face = counts > 0
    n_faces = int(is_face.sum())
    if faces.size and (faces.min() < 0 or faces.max() >= n_faces):
        raise CommandError(f"face {int(faces.max())} is outside the Mesh ({n_faces} faces)")
    face_no = np.cumsum(is_face) - 1  # a hole contour carries the number of the face before it
    gone = np.isin(face_no, faces) & (face_no >= 0)
    record_keep = ~gone
    value_keep = np.repeat(record_keep, rag.lengths)
    new_rag = Ragged(counts[record_keep].astype(rag.counts.dtype), rag.values[value_keep],
                     {k: np.asarray(v)[record_keep] for k, v in rag.heads.items()})
    keep = np.ones(n_faces, bool)
    keep[faces] = False
    new_id = _renumber(keep)
    commands: list[Command] = [SetFields(path, {"faces": new_rag, "nFaces": int(keep.sum()),
                                                "nContours": int(np.count_nonzero(counts[record_keep] < 0))},
                                         text="Delete faces")]
    for i, child in enumerate(node.children):
        name = child.type.name if child.type is not None else None
        child_path = path + (CHILD_FMT % i,)
        if name == "FaceAttributeSetList":
            commands += _setlist_delete(child, child_path, keep, new_id)
        elif name == "MeshCorners":
            commands += _corners_delete(child, child_path, new_id)
    return commands


def _setlist_delete(node, path: Path, keep: np.ndarray, new_id: np.ndarray) -> list[Command]:
    """A face set list after faces go: their sets removed, the rest renumbered, packing kept."""
    packing = int(node.fields.get("packing", 1))
    if packing not in (0, 1):
        raise CommandError(f"{'/'.join(path)}: packing {packing} is neither Include nor Exclude")
    members = set_list_members(node)  # face -> child position
    faces = np.array(sorted(members, key=members.get), np.int64)
    inside = faces < len(keep)
    survivor = np.zeros(len(faces), bool)
    survivor[inside] = keep[faces[inside]]
    drop_children = sorted((members[int(f)] for f in faces[~survivor]), reverse=True)
    n_new = int(keep.sum())
    with_sets = new_id[faces[survivor]]
    if packing == 0:
        indices = with_sets
    else:
        indices = np.setdiff1d(np.arange(n_new), with_sets)
    old = np.asarray(node.fields.get("indices", np.zeros(0, np.uint32)))
    values = {"nObjects": n_new, "indices": indices.astype(old.dtype if old.dtype.kind in "ui" else np.uint32)}
    if "nIndices" in node.type.all_fields:
        values["nIndices"] = len(indices)
    commands: list[Command] = [SetFields(path, values)]
    commands += [Delete(path + (CHILD_FMT % k,)) for k in drop_children if k < len(node.children)]
    return commands


def _corners_delete(node, path: Path, new_id: np.ndarray) -> list[Command]:
    """MeshCorners after faces go: removed faces leave each corner, a corner left with no face goes with its set."""
    rag: Ragged = node.fields["corners"]
    values = np.asarray(rag.values, np.int64)
    valid = (values >= 0) & (values < len(new_id))
    mapped = np.where(valid, new_id[np.clip(values, 0, max(len(new_id) - 1, 0))], -1)
    value_keep = mapped >= 0
    corner_of = np.repeat(np.arange(len(rag.counts)), rag.lengths)
    left = np.bincount(corner_of[value_keep], minlength=len(rag.counts))
    corner_keep = left > 0
    new_rag = Ragged(left[corner_keep].astype(rag.counts.dtype), mapped[value_keep].astype(rag.values.dtype),
                     {k: np.asarray(v)[corner_keep] for k, v in rag.heads.items()})
    commands: list[Command] = [SetFields(path, {"corners": new_rag, "nCorners": int(corner_keep.sum())})]
    gone = [k for k in np.flatnonzero(~corner_keep)[::-1].tolist() if k < len(node.children)]
    commands += [Delete(path + (CHILD_FMT % k,)) for k in gone]
    return commands


FACE_TYPES = frozenset({"TriMesh", "Mesh"})


def _by_path(parts, kind: str) -> dict[Path, list[int]]:
    out: dict[Path, list[int]] = {}
    for part in parts:
        if part.kind == kind:
            out.setdefault(tuple(part.path), []).append(int(part.index))
    return out


def delete_picked_faces(doc: Document, parts) -> Command | None:
    """One undo step deleting the picked faces (selection PartRefs) of every TriMesh and Mesh among them.

    None when no picked face belongs to a TriMesh or Mesh, so the caller deletes objects as before.
    """
    commands = []
    for path, faces in _by_path(parts, "face").items():
        try:
            node = deref(doc.node_at(path))
        except (KeyError, IndexError, ValueError):
            continue
        if node is not None and node.type is not None and node.type.name in FACE_TYPES:
            commands.append(delete_faces(doc, path, faces))
    if not commands:
        return None
    n = sum(len(f) for f in _by_path(parts, "face").values())
    return commands[0] if len(commands) == 1 else Batch(commands, text=f"Delete {n} faces")


def move_picked_vertices(doc: Document, parts, delta_world, control: str | None = None) -> Command | None:
    """One command moving every picked vertex (selection PartRefs) by a world step; None when none is picked."""
    commands = [move_vertices(doc, path, rows, delta_world, control)
                for path, rows in _by_path(parts, "vertex").items()]
    if not commands:
        return None
    return commands[0] if len(commands) == 1 else Batch(commands, text="Move vertices")

"""Move, rotate and scale objects in world space, written the way 3DMF expresses it.

The view's handles and the console (``window.move_selection`` ...) both come
here: an edit is a world-space 4x4 matrix ``W`` (row vectors, as
:mod:`.scene.transforms`), applied to the selected objects as model commands.

Where the edit lands (the rule, from the evaluation rules: transforms
accumulate in file order within a group's scope, a group's scope ends with the
group unless it is inline, the top level is one scope):

* **In place.** A transform object ``T`` *positions only* an object ``O`` when
  they are in the same sequence (a non-inline group's members, or the top
  level), ``T`` comes before ``O`` with only state objects that ignore the
  matrix between them (styles, attribute sets, shaders), and no member after
  ``O`` in that sequence draws or places anything (geometry, a group, a
  Reference, a light, a camera, ViewHints or an unknown object).  In an
  OrderedDisplayGroup (transforms sorted first) ``T`` must be its last transform
  and ``O`` its only such member.  Also a non-inline group whose first member
  (state objects aside) is a transform: that transform positions the group as
  a whole.  ``T`` must be the document's own object (not a Reference, nor the
  target of one, which would move every use).  Such a ``T`` is edited: its type is kept when the
  new matrix is exactly expressible by it (Translate: a pure translation;
  Scale: axis scales about the origin; Rotate: a rotation about its axis
  through the origin; RotateAboutPoint / RotateAboutAxis: a rotation about a
  parallel line; Quaternion: a rotation through the origin), otherwise it is
  replaced by a Matrix at the same place.
* **Wrap.** Otherwise ``O`` is wrapped in a new DisplayGroup whose first member
  is a new Translate (a pure translation), Scale or Matrix.

The world delta becomes local: with ``L`` the accumulated matrix before the
edited place, the new transform is ``M' = M @ L @ W @ inv(L)``.  A path
through a Reference (``.../r/...``) edits that *use*: the outermost Reference
on the path is what moves (the shared target is left alone).  Several objects
give one :class:`TransformEdit` (one undo step); edits of one drag carry the
same ``control`` and merge into one step.  ``selection_after`` names the same
objects once the edit is done (a wrapped object is one level deeper), so the
next step of a drag edits the new transform in place instead of wrapping again.
A selected state object (a transform, style, attribute set) is refused: wrapping
it would stop it applying to what follows.  Picked vertices
(:func:`transform_parts`, :func:`move_parts`) move their own points through a
SetArrayElements per object, in that object's local frame.
"""
from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np

from .commands import Batch, Command, CommandError, Delete, Insert, SetArrayElements, SetFields, Wrap, split_path
from .node import Node, Ref, new
from .paths import REF, is_within, join_path, outermost, parse_path
from .scene import transforms as tf
from .scene.evaluate import Hooks, State, Traversal, deref

__all__ = ["TransformEdit", "edit_selection", "move", "move_parts", "parts_pivot", "transform_parts", "rotate", "scale", "selection_pivot", "transform", "world_matrix",
           "rotation_matrix", "scale_matrix", "translation_matrix", "edit_target"]

#: Categories of objects that change state but ignore the matrix: allowed between a transform and its object.
_STATE_ONLY = frozenset({"style", "attribute-set", "shader"})
_INLINE = 0x2  # DisplayGroupState traversal flag: the group's state leaks to what follows it
_TOL = 1e-9


class TransformEdit(Batch):
    """The commands of one world-space edit of the selection; those of one drag (same ``control``) merge."""

    def __init__(self, commands: Iterable[Command], text: str, control: str | None = None,
                 selection_after: Sequence[tuple] = ()):
        super().__init__(commands, text)
        self.control = control
        #: where the selected objects are once this is done (a wrapped object moves into its new group);
        #: the editor re-selects these so the next edit (the next drag step) finds the same objects
        self.selection_after = [tuple(p) for p in selection_after]

    def merge_key(self) -> tuple | None:
        return None if self.control is None else ("transform-edit", self.control)

    def merge(self, other: Command) -> bool:
        if not isinstance(other, TransformEdit) or self.control is None or other.control != self.control:
            return False
        for command in other.commands:  # done after ours: undone before ours, in reverse
            same = _same_place(self.commands, command)
            if same is None:
                self.commands.append(command)
            elif isinstance(same, SetFields):
                same.new = dict(command.new)  # ours keeps the values from before the drag
            else:
                same.values = command.values
        self.selection_after = list(other.selection_after)
        return True


def _same_place(commands: list[Command], command: Command) -> Command | None:
    """The earlier command setting exactly what ``command`` sets, with no structural edit after it (paths hold)."""
    for c in reversed(commands):
        if isinstance(c, (Wrap, Insert, Delete)):
            return None
        if isinstance(c, SetFields) and isinstance(command, SetFields):
            if c.path == command.path and set(c.new) == set(command.new):
                return c
        elif isinstance(c, SetArrayElements) and isinstance(command, SetArrayElements):
            if c.merge_key() == command.merge_key() and c.merge_key() is not None:
                return c
    return None


# -- matrices ----------------------------------------------------------------------------------
def translation_matrix(delta) -> np.ndarray:
    return tf.translate(np.asarray(delta, np.float64).reshape(3))


def _axis_vector(axis) -> np.ndarray:
    if isinstance(axis, str):
        key = axis.strip().lower()
        if key not in ("x", "y", "z"):
            raise CommandError(f"axis must be 'x', 'y', 'z' or a 3-vector, not {axis!r}")
        return np.eye(3)["xyz".index(key)]
    v = np.asarray(axis, np.float64).reshape(3)
    n = float(np.linalg.norm(v))
    if not math.isfinite(n) or n == 0:
        raise CommandError("the rotation axis must be a finite, non-zero vector")
    return v / n


def rotation_matrix(axis, degrees: float, pivot=None) -> np.ndarray:
    """World rotation by ``degrees`` about ``axis`` through ``pivot`` (the origin by default)."""
    v = _axis_vector(axis)
    radians = math.radians(float(degrees))
    k = np.flatnonzero(v == 1.0)
    r = tf.rotate_axis(int(k[0]), radians) if len(k) == 1 and np.count_nonzero(v) == 1 else tf.rotate_about_vector(v, radians)
    return r if pivot is None else tf.about_point(r, np.asarray(pivot, np.float64))


def scale_matrix(factors, pivot=None) -> np.ndarray:
    f = np.asarray(factors, np.float64).reshape(3)
    s = tf.scale(f)
    if pivot is None:
        return s
    p = np.asarray(pivot, np.float64).reshape(3)
    return tf.translate(-p) @ s @ tf.translate(p)


# -- where things are --------------------------------------------------------------------------
def edit_target(path) -> tuple:
    """The document place an edit of ``path`` moves: the path up to its outermost Reference (that use)."""
    path = parse_path(path)
    return path[:path.index(REF)] if REF in path else path


class _Frames(Hooks):
    """Record the accumulated matrix before each wanted path, without tessellating anything."""

    def __init__(self, wanted: set):
        self.wanted = wanted
        self.found: dict[tuple, np.ndarray] = {}

    def enter(self, node: Node, path, state: State) -> bool:
        if path in self.wanted and path not in self.found:
            self.found[path] = state.matrix.copy()
        target = deref(node)
        return not (target is not None and target.category in ("geometry", "light", "camera"))

    def enter_hidden(self, group, path, state) -> bool:
        return True


def world_matrix(doc, paths: Iterable) -> dict[tuple, np.ndarray]:
    """The accumulated matrix in front of each path (identity for one evaluation never reaches)."""
    wanted = {parse_path(p) for p in paths}
    hooks = _Frames(wanted)
    Traversal(hooks).run(doc.roots)
    return {p: hooks.found.get(p, np.eye(4)) for p in wanted}


def selection_pivot(doc, paths, scene=None) -> np.ndarray:
    """Centre of the drawn bounding box of everything at (or under) ``paths``, in world space.

    Falls back to the objects' origins (a light, a group drawing nothing).
    """
    paths = [parse_path(p) for p in paths]
    if not paths:
        return np.zeros(3)
    if scene is None:
        from .scene.evaluate import evaluate

        scene = evaluate(doc)
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for item in scene.items:
        if len(item.points) and any(is_within(tuple(item.path), p) for p in paths):
            pts = np.asarray(item.points, np.float64)
            pts = pts[np.all(np.isfinite(pts), axis=1)]
            if len(pts):
                lo = np.minimum(lo, pts.min(axis=0))
                hi = np.maximum(hi, pts.max(axis=0))
    if np.all(np.isfinite(lo)):
        return (lo + hi) / 2
    frames = world_matrix(doc, paths)
    return np.mean([m[3, :3] for m in frames.values()], axis=0)


# -- the rule ----------------------------------------------------------------------------------
def _category(node: Node | None) -> str:
    target = deref(node) if node is not None else None
    if target is None or isinstance(target, Ref) or target.type is None:
        return "unknown"
    if target.members is not None:
        return "group"
    return target.category


def _places(node: Node) -> bool:
    """Whether ``node`` draws or places something with the matrix (so a transform before it moves it)."""
    cat = _category(node)
    return cat not in _STATE_ONLY and cat != "transform"


def _inline(group: Node) -> bool:
    for child in group.children:
        if child.type is not None and child.type.name == "DisplayGroupState":
            try:
                return bool(int(child.fields.get("traversal", 0)) & _INLINE)
            except (TypeError, ValueError):
                return True
    return False


def _referenced(doc) -> set[int]:
    out: set[int] = set()
    for root in doc.roots:
        for node in _iter(root):
            if isinstance(node, Ref) and node.target is not None:
                out.add(id(node.target))
    return out


def _iter(node: Node):
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        if isinstance(n, Ref):
            continue
        stack.extend(n.children or ())
        stack.extend(n.members or ())


def _editable(node: Node, shared: set[int]) -> bool:
    return (not isinstance(node, Ref) and node.type is not None and getattr(node, "raw", None) is None
            and node.type.name in tf.MATRIX_OF and id(node) not in shared)


def _sequence(doc, path) -> tuple[list[Node] | None, Node | None, int]:
    """(the sequence holding ``path``, its group or None for the top level, index); None when not in one."""
    parent, slot, index = split_path(path)
    if slot == "roots":
        return doc.roots, None, index
    if slot != "members":
        return None, None, index
    group = deref(doc.node_at(parent))
    return group.members, group, index


def _transform_before(doc, path, shared) -> tuple | None:
    """The path of the transform that positions only the object at ``path`` (the rule above), or None."""
    seq, group, index = _sequence(doc, path)
    if seq is None or (group is not None and _inline(group)):
        return None
    if any(_places(m) for m in seq[index + 1:]):
        return None
    parent = split_path(path)[0]
    slot = "roots" if group is None else "members"
    if group is not None and group.type.name == "OrderedDisplayGroup":
        if any(_places(m) for i, m in enumerate(seq) if i != index):
            return None
        ts = [i for i, m in enumerate(seq) if _category(m) == "transform"]
        if ts and _editable(seq[ts[-1]], shared):
            return join_path(parent, slot, ts[-1])
        return None
    j = index - 1
    while j >= 0 and _category(seq[j]) in _STATE_ONLY:
        j -= 1
    if j >= 0 and _category(seq[j]) == "transform" and _editable(seq[j], shared):
        return join_path(parent, slot, j)
    return None


def _leading_transform(doc, path, shared) -> tuple | None:
    """A group's first transform when nothing placed comes before it: it positions the whole group."""
    node = doc.node_at(path)
    if isinstance(node, Ref) or node.type is None or node.members is None or _inline(node) or node.type.name == "IOProxyDisplayGroup":
        return None
    for i, m in enumerate(node.members):
        cat = _category(m)
        if cat in _STATE_ONLY:
            continue
        if cat == "transform" and _editable(m, shared) and (
                node.type.name != "OrderedDisplayGroup"
                or sum(_category(x) == "transform" for x in node.members) == 1):
            return tuple(path) + ("m%d" % i,)
        return None
    return None


# -- type-keeping --------------------------------------------------------------------------------
def _close(a, b) -> bool:
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return bool(np.all(np.abs(a - b) <= _TOL * np.maximum(1.0, np.abs(b))))


def _affine(m: np.ndarray) -> bool:
    return _close(m[:3, 3], np.zeros(3)) and _close(m[3, 3], 1.0)


def _rotation_about(r: np.ndarray, axis: np.ndarray) -> float | None:
    """The angle of ``r`` (3x3, row vectors) as a counter-clockwise rotation about unit ``axis``, or None."""
    if not _close(r @ r.T, np.eye(3)) or np.linalg.det(r) <= 0 or not _close(axis @ r, axis):
        return None
    radians = 0.0
    u = np.cross(axis, [1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.cross(axis, [0, 1.0, 0])
    u /= np.linalg.norm(u)
    w = u @ r
    radians = math.atan2(float(np.dot(np.cross(u, w), axis)), float(np.dot(u, w)))
    if not _close(tf.rotate_about_vector(axis, radians)[:3, :3], r):
        return None
    return radians


def _fields_for(node: Node, m: np.ndarray) -> dict | None:
    """Fields of ``node``'s own type giving exactly matrix ``m``, or None when its type cannot express it."""
    name = node.type.name
    if not _affine(m):
        return None
    lin, t = m[:3, :3], m[3, :3]
    if name == "Matrix":
        return {"matrix": tuple(float(x) for x in m.reshape(16))}
    if name == "Translate":
        return {"translate": tuple(float(x) for x in t)} if _close(lin, np.eye(3)) else None
    if name == "Scale":
        d = np.diag(lin)
        return {"scale": tuple(float(x) for x in d)} if _close(lin, np.diag(d)) and _close(t, 0 * t) else None
    if name == "Quaternion":
        if not _close(t, 0 * t) or not _close(lin @ lin.T, np.eye(3)) or np.linalg.det(lin) <= 0:
            return None
        q = _quaternion_of(lin)
        return {"quaternion": q} if _close(tf.quaternion(q)[:3, :3], lin) else None
    if name in ("Rotate", "RotateAboutPoint", "RotateAboutAxis"):
        if name == "RotateAboutAxis":
            axis = _axis_vector(node.fields.get("orientation", (0, 0, 1)))
        else:
            axis = np.eye(3)[int(node.fields.get("axis", 0)) % 3]
        radians = _rotation_about(lin, axis)
        if radians is None:
            return None
        if name == "Rotate":
            return {"radians": radians} if _close(t, 0 * t) else None
        # rotation about a line parallel to ``axis`` through o: t = o (I - R); keep o's component along the axis
        old = np.asarray(node.fields.get("origin", (0, 0, 0)), np.float64)
        a = np.eye(3) - lin
        o, *_ = np.linalg.lstsq(a.T, t, rcond=None)
        o = o - np.dot(o, axis) * axis + np.dot(old, axis) * axis
        if not _close(o @ a, t):
            return None
        return {"radians": radians, "origin": tuple(float(x) for x in o)}
    return None


def _quaternion_of(r: np.ndarray) -> tuple:
    """(w, x, y, z) of rotation ``r`` in the row-vector form :func:`transforms.quaternion` builds."""
    m = r.T  # column-vector rotation matrix
    tr = float(np.trace(m))
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k]) * 2
        v = [0.0, 0.0, 0.0]
        v[i] = 0.25 * s
        v[j] = (m[j, i] + m[i, j]) / s
        v[k] = (m[k, i] + m[i, k]) / s
        w = (m[k, j] - m[j, k]) / s
        x, y, z = v
    return (float(w), float(x), float(y), float(z))


def _new_transform(m: np.ndarray) -> Node:
    if _affine(m) and _close(m[:3, :3], np.eye(3)):
        return new("Translate", translate=tuple(float(x) for x in m[3, :3]))
    if _affine(m) and _close(m[:3, :3], np.diag(np.diag(m[:3, :3]))) and _close(m[3, :3], np.zeros(3)):
        return new("Scale", scale=tuple(float(x) for x in np.diag(m[:3, :3])))
    return new("Matrix", matrix=tuple(float(x) for x in m.reshape(16)))


def _local(world: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """``frame @ world @ inv(frame)``: the world edit seen in the frame an object is drawn in."""
    if _close(frame, np.eye(4)):
        return world
    try:
        inv = np.linalg.inv(frame)
    except np.linalg.LinAlgError:
        raise CommandError("the object is drawn flattened (its accumulated transform is singular); "
                           "it cannot be moved in world space") from None
    return frame @ world @ inv


def _edits(doc, path, world: np.ndarray, frames: dict, shared: set[int]) -> list[Command]:
    """Commands applying world matrix ``world`` to the object at ``path`` (in place or by wrapping)."""
    if not _places(doc.node_at(path)):
        raise CommandError(f"{doc.node_at(path).type_name} at {'/'.join(path)} is not drawn; "
                           "select the object it applies to")
    spot = _leading_transform(doc, path, shared)
    if spot is not None:  # the group's own transform; its frame is the group's
        frame = frames[tuple(path)]
    else:
        spot = _transform_before(doc, path, shared)
        frame = frames[tuple(path)]
        if spot is not None:
            frame = frames[spot]
    if spot is not None:
        t = doc.node_at(spot)
        m = tf.MATRIX_OF[t.type.name](t.fields) @ _local(world, frame)
        if not np.all(np.isfinite(m)):
            raise CommandError("the edit makes the transform not finite")
        fields = _fields_for(t, m)
        if fields is not None:
            return [SetFields(spot, fields, text="Transform")]
        parent, slot, index = split_path(spot)
        return [Delete(spot), Insert(parent, slot, index, _new_transform(m))]
    parent, slot, index = split_path(path)
    if slot == "children":
        raise CommandError("only objects in a group or at the top level can be moved")
    local = _local(world, frame)
    if not np.all(np.isfinite(local)):
        raise CommandError("the edit is not finite")
    return [Wrap(path, 1, new("DisplayGroup", members=[])), Insert(path, "members", 0, _new_transform(local))]


# -- the public API ----------------------------------------------------------------------------
def transform(doc, paths, matrix, *, text: str = "Transform", control: str | None = None) -> TransformEdit:
    """The command applying world-space 4x4 ``matrix`` (row vectors) to each selected object: one undo step."""
    w = np.asarray(matrix, np.float64).reshape(4, 4)
    if not np.all(np.isfinite(w)):
        raise CommandError("the transform is not finite")
    targets = outermost(edit_target(p) for p in paths)
    if not targets:
        raise CommandError("nothing selected to transform")
    shared = _referenced(doc)
    spots = set(targets)
    for p in targets:
        t = _transform_before(doc, p, shared)
        if t is not None:
            spots.add(t)
    frames = world_matrix(doc, spots)
    commands: list[Command] = []
    wrapped: list[tuple] = []
    for p in targets:
        made = _edits(doc, p, w, frames, shared)
        if any(isinstance(c, Wrap) for c in made):
            wrapped.append(tuple(p))
        commands.extend(made)
    after = []
    for p in (parse_path(x) for x in paths):
        w_at = next((t for t in wrapped if is_within(p, t)), None)
        after.append(p if w_at is None else w_at + ("m1",) + p[len(w_at):])
    return TransformEdit(commands, text, control, after)


def move(doc, paths, delta, *, text: str = "Move", control: str | None = None) -> TransformEdit:
    """Translate the selection by world-space ``delta`` (dx, dy, dz)."""
    return transform(doc, paths, translation_matrix(delta), text=text, control=control)


def rotate(doc, paths, axis, degrees: float, pivot=None, *, text: str = "Rotate",
           control: str | None = None) -> TransformEdit:
    """Rotate the selection ``degrees`` about world ``axis`` ("x", "y", "z" or a vector) through ``pivot``.

    The pivot defaults to :func:`selection_pivot`.
    """
    if pivot is None:
        pivot = selection_pivot(doc, paths)
    return transform(doc, paths, rotation_matrix(axis, degrees, pivot), text=text, control=control)


def scale(doc, paths, factors, pivot=None, *, text: str = "Scale", control: str | None = None) -> TransformEdit:
    """Scale the selection by world-axis ``factors`` (sx, sy, sz) about ``pivot`` (default: the selection's centre)."""
    if pivot is None:
        pivot = selection_pivot(doc, paths)
    return transform(doc, paths, scale_matrix(factors, pivot), text=text, control=control)


# -- picked vertices -----------------------------------------------------------------------------
def _vertex_rows(doc, parts) -> dict[tuple, np.ndarray]:
    """Picked vertices grouped by object: {path: sorted unique rows}."""
    by: dict[tuple, list[int]] = {}
    for part in parts:
        if getattr(part, "kind", "vertex") == "vertex":
            by.setdefault(tuple(part.path), []).append(int(part.index))
    return {p: np.unique(np.asarray(rows, np.int64)) for p, rows in by.items()}


def _points_of(doc, path) -> tuple[str, np.ndarray]:
    from .part_edit import POINT_FIELDS

    node = deref(doc.node_at(path))
    name = POINT_FIELDS.get(node.type.name) if node is not None and node.type is not None else None
    points = node.fields.get(name) if name else None
    if not isinstance(points, np.ndarray) or points.ndim != 2 or points.shape[1] != 3:
        raise CommandError(f"{node.type_name if node is not None else 'object'} has no point array to move")
    return name, points


def parts_pivot(doc, parts) -> np.ndarray:
    """Centre of the bounding box of the picked vertices, in world space."""
    rows = _vertex_rows(doc, parts)
    if not rows:
        return np.zeros(3)
    frames = world_matrix(doc, rows)
    world = []
    for path, r in rows.items():
        _, points = _points_of(doc, path)
        r = r[(r >= 0) & (r < len(points))]
        world.append(tf.apply(frames[path], points[r].astype(np.float64)))
    allp = np.concatenate(world) if world else np.zeros((0, 3))
    return (allp.min(axis=0) + allp.max(axis=0)) / 2 if len(allp) else np.zeros(3)


def transform_parts(doc, parts, matrix, *, text: str = "Transform vertices",
                    control: str | None = None) -> TransformEdit:
    """Apply world matrix ``matrix`` to picked vertices (PartRefs of kind "vertex"): the points themselves move.

    One SetArrayElements per object, values from the points as they are now,
    so the steps of one drag (same ``control``) merge into one undo step.
    """
    w = np.asarray(matrix, np.float64).reshape(4, 4)
    rows = _vertex_rows(doc, parts)
    if not rows:
        raise CommandError("no picked vertices to transform")
    frames = world_matrix(doc, rows)
    commands: list[Command] = []
    for path, r in rows.items():
        name, points = _points_of(doc, path)
        if r.size and (r.min() < 0 or r.max() >= len(points)):
            raise CommandError(f"vertex {int(r.max())} is outside {name} ({len(points)} points)")
        local = _local(w, frames[path])
        values = tf.apply(local, points[r].astype(np.float64))
        if not np.all(np.isfinite(values)):
            raise CommandError("the edit makes the points not finite")
        commands.append(SetArrayElements(path, name, r, values, control=control))
    return TransformEdit(commands, text, control, [tuple(p) for p in rows])


def move_parts(doc, parts, delta, *, text: str = "Move vertices", control: str | None = None) -> TransformEdit:
    """Translate picked vertices by world-space ``delta``."""
    return transform_parts(doc, parts, translation_matrix(delta), text=text, control=control)


def edit_selection(doc, paths, parts, kind: str, *args, control: str | None = None) -> TransformEdit:
    """``kind`` ("move" (delta), "rotate" (axis, degrees) or "scale" (factors)) of a selection, about its centre.

    Picked vertices, when there are any, are what moves (their points);
    otherwise the selected objects.  This is what ``window.move_selection`` &c. do.
    """
    vertices = [p for p in (parts or ()) if getattr(p, "kind", None) == "vertex"]
    if kind not in ("move", "rotate", "scale"):
        raise CommandError(f"unknown transform {kind!r} (move, rotate or scale)")
    if not vertices:
        return {"move": move, "rotate": rotate, "scale": scale}[kind](doc, list(paths), *args, control=control)
    if kind == "move":
        return move_parts(doc, vertices, *args, control=control)
    pivot = parts_pivot(doc, vertices)
    world = rotation_matrix(args[0], args[1], pivot) if kind == "rotate" else scale_matrix(args[0], pivot)
    return transform_parts(doc, vertices, world, text=f"{kind.title()} vertices", control=control)

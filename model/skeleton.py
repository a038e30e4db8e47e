"""Pangea game skeletons (``NAME.skeleton.rsrc`` beside ``NAME.3dmf``) and the invariant the game checks.

Layouts are read from the game ports' sources (jorio/Bugdom and jorio/Nanosaur, ``src/System/File.c``
``ReadDataFromSkeletonFile``, ``src/Headers/file.h``, ``structs.h``, ``structformats.h``; all big-endian):

* ``Hedr`` 1000: ``>4h`` version (0x0110), numAnims, numJoints, num3DMFLimbs
* ``Bone`` 1000+j: ``>i32c3f2H8I`` parentBone, name (Pascal string in 32 bytes), coord, numPoints, numNormals
* ``BonP`` / ``BonN`` 1000+j: u16 indices into the decomposed points / normals
* ``RelP`` 1000: ``>3f`` per decomposed point (bone-relative offsets): its size / 12 must equal the count
* ``AnHd`` 1000+a: ``>B32cxh`` name length, name, pad, numAnimEvents
* ``Evnt`` 1000+a: ``>hBB`` time, type, value per event
* ``NumK`` 1000+a: one signed byte per joint (key frames of that joint in that animation)
* ``KeyF`` 1000+a*100+j: ``>ii9f`` tick, accelerationMode, coord, rotation, scale per key frame

At load the game decomposes the reference model (``src/Skeleton/Bones.c`` ``DecomposeATriMesh``): for
every TriMesh in file order and every point in order, the point joins the *first* decomposed point
(creation order) whose coordinates differ by < 0.001 on each axis (``PointsAreCloseEnough``,
``src/QD3D/3DMath.c``), else it starts a new one; normals, normalised first, likewise within 0.02.
``numDecomposedPoints`` must equal ``RelP``'s size / 12 or the game stops with
"# of points in Reference Model has changed!".  The merge here reproduces that greedy first-match
rule exactly, vectorised (grid candidates + a fixed-point over "earlier leader nearby").
"""
from __future__ import annotations

import os
import struct
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .commands import Command, CommandError
from .findings import ERROR, INFO, WARNING, Finding, Location

SKELETON_FILE_VERSION = 0x0110
POINT_TOLERANCE = np.float32(0.001)
NORMAL_TOLERANCE = np.float32(0.02)
_MIN_FLOAT = np.float32(np.finfo(np.float32).tiny)  # kQ3MinFloat in Q3Vector3D_Normalize (Pomme QD3DMath.h)
NORMAL_ATTRIBUTE = 3  # kQ3AttributeTypeNormal
VERTEX_POSITION = 2   # positionOfArray: vertex


@dataclass(frozen=True)
class EngineLimits:
    """Fixed array sizes in the game's ``structs.h``; going past one is a GAME_ASSERT (or memory corruption)."""

    game: str
    max_points: int
    max_normals: int
    max_trimeshes: int
    max_point_refs: int = 10
    max_joints: int = 20
    max_anims: int = 25
    max_keyframes: int = 15


LIMITS: dict[str, EngineLimits] = {
    # jorio/Bugdom src/Headers/structs.h: MAX_DECOMPOSED_POINTS 1000, _NORMALS 800, _TRIMESHES 36, MAX_ANIMS 25
    "bugdom": EngineLimits("Bugdom", 1000, 800, 36, max_anims=25),
    # jorio/Nanosaur src/Headers/structs.h: MAX_DECOMPOSED_POINTS 1200, _NORMALS 800, _TRIMESHES 10, MAX_ANIMS 20
    "nanosaur": EngineLimits("Nanosaur", 1200, 800, 10, max_anims=20),
}


class SkeletonError(ValueError):
    """A skeleton resource is missing or shorter than its layout; the message names the resource."""


@dataclass
class Bone:
    name: str
    parent: int
    coord: tuple[float, float, float]
    point_indices: np.ndarray
    normal_indices: np.ndarray


@dataclass
class AnimEvent:
    time: int
    type: int
    value: int


@dataclass
class Animation:
    name: str
    events: list[AnimEvent]
    keyframe_counts: np.ndarray  # per joint


@dataclass
class Skeleton:
    version: int
    num_limbs: int
    bones: list[Bone]
    animations: list[Animation]
    rel_points: np.ndarray  # (n, 3) float32, one per decomposed point
    path: str | None = None
    extra_types: list[str] = field(default_factory=list)

    @property
    def reference_point_count(self) -> int:
        return int(self.rel_points.shape[0])


def _pascal(raw: bytes, length: int | None = None) -> str:
    n = raw[0] if length is None else length
    body = raw[1:1 + n] if length is None else raw[:n]
    return body.split(b"\0", 1)[0].decode("mac_roman")


def _res(resources: dict, code: str, rid: int, need: int) -> bytes:
    try:
        data = resources[code][rid][1]
    except KeyError:
        raise SkeletonError(f"resource '{code}' {rid} is missing") from None
    if len(data) < need:
        raise SkeletonError(f"resource '{code}' {rid} has {len(data)} bytes, {need} needed")
    return data


def skeleton_from_resources(resources: dict, path: str | None = None) -> Skeleton:
    """Build a :class:`Skeleton` from ``{type: {id: (name, bytes)}}`` as the game's reader walks it."""
    version, n_anims, n_joints, n_limbs = struct.unpack(">4h", _res(resources, "Hedr", 1000, 8)[:8])
    if n_joints < 0 or n_anims < 0:
        raise SkeletonError(f"'Hedr' 1000 gives {n_joints} joints and {n_anims} animations")
    bones: list[Bone] = []
    for j in range(n_joints):
        raw = _res(resources, "Bone", 1000 + j, 84)
        parent = struct.unpack_from(">i", raw, 0)[0]
        coord = struct.unpack_from(">3f", raw, 36)
        n_pts, n_nrm = struct.unpack_from(">2H", raw, 48)
        pts = np.frombuffer(_res(resources, "BonP", 1000 + j, 2 * n_pts), ">u2", n_pts).astype(np.int64)
        nrm = np.frombuffer(_res(resources, "BonN", 1000 + j, 2 * n_nrm), ">u2", n_nrm).astype(np.int64)
        bones.append(Bone(_pascal(raw[4:36]), parent, tuple(float(c) for c in coord), pts, nrm))
    rel = _res(resources, "RelP", 1000, 0)
    rel_points = np.frombuffer(rel, ">f4", (len(rel) // 12) * 3).reshape(-1, 3).astype(np.float32)
    anims: list[Animation] = []
    for a in range(n_anims):
        hd = _res(resources, "AnHd", 1000 + a, 36)
        n_events = struct.unpack_from(">h", hd, 34)[0]
        ev_raw = _res(resources, "Evnt", 1000 + a, 4 * max(n_events, 0))
        ev = np.frombuffer(ev_raw, np.dtype([("t", ">i2"), ("k", "u1"), ("v", "u1")]), max(n_events, 0))
        events = [AnimEvent(int(t), int(k), int(v)) for t, k, v in ev.tolist()]
        counts = np.frombuffer(_res(resources, "NumK", 1000 + a, n_joints), np.int8, n_joints).astype(np.int64)
        anims.append(Animation(_pascal(hd[1:33], min(hd[0], 32)), events, counts))
    known = {"Hedr", "Bone", "BonP", "BonN", "RelP", "AnHd", "Evnt", "NumK", "KeyF"}
    return Skeleton(version, n_limbs, bones, anims, rel_points, path, sorted(set(resources) - known))


ResourceReader = Callable[[bytes], dict]
_resource_reader: list[ResourceReader] = []


def set_resource_reader(reader: ResourceReader) -> None:
    """Install the container/fork parser (``threedmf.io.resource_fork`` does so when imported).

    The model never imports the io package (the layering rule), so the parser is handed in: importing
    ``threedmf.io`` (as every file read does) registers it.
    """
    _resource_reader[:] = [reader]


def load_skeleton(path: str) -> Skeleton:
    """Read a skeleton file (AppleDouble/AppleSingle/MacBinary or bare fork) with the installed reader."""
    if not _resource_reader:
        raise SkeletonError("no resource-fork reader installed (import threedmf.io first)")
    with open(path, "rb") as fh:
        buf = fh.read()
    return skeleton_from_resources(_resource_reader[0](buf), path)


def find_skeleton(model_path: str) -> str | None:
    """The skeleton file that belongs to ``model_path``, or None.

    The games open ``Skeletons/NAME.skeleton`` (resource fork) beside ``Skeletons/NAME.3dmf``; off a Mac
    the fork is ``NAME.skeleton.rsrc`` or the AppleDouble ``._NAME.skeleton``; a ``skeletons/`` folder
    beside the model (the test corpus's layout) is looked in too.
    """
    folder, base = os.path.split(os.path.abspath(model_path))
    stem = os.path.splitext(base)[0]
    names = (f"{stem}.skeleton.rsrc", f"._{stem}.skeleton.rsrc", f"._{stem}.skeleton", f"{stem}.skeleton")
    for where in (folder, os.path.join(folder, "skeletons"), os.path.join(folder, "Skeletons")):
        for name in names:
            cand = os.path.join(where, name)
            if os.path.isfile(cand) and os.path.getsize(cand) > 0:
                return cand
    return None


# -- the decomposition -------------------------------------------------------------------------------------

def _earlier_pairs(u: np.ndarray, tol: np.float32) -> tuple[np.ndarray, np.ndarray]:
    """All (i, j) with j < i and |u[i] - u[j]| < tol on every axis (float32 arithmetic as in the game)."""
    m = u.shape[0]
    cell = np.floor(np.clip(u.astype(np.float64) / (2.0 * float(tol)), -2.0 ** 40, 2.0 ** 40)).astype(np.int64)
    mult = np.array([73856093, 19349663, 83492791], np.int64)

    def key(c: np.ndarray) -> np.ndarray:  # hash collisions only add candidates, which the exact test drops
        return (c[:, 0] * mult[0]) ^ (c[:, 1] * mult[1]) ^ (c[:, 2] * mult[2])

    order = np.argsort(key(cell), kind="stable")
    skeys = key(cell)[order]
    ii: list[np.ndarray] = []
    jj: list[np.ndarray] = []
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                nk = key(cell + np.array([dx, dy, dz], np.int64))
                lo = np.searchsorted(skeys, nk, "left")
                cnt = np.searchsorted(skeys, nk, "right") - lo
                total = int(cnt.sum())
                if total == 0:
                    continue
                i = np.repeat(np.arange(m), cnt)
                start = np.repeat(np.cumsum(cnt) - cnt, cnt)
                j = order[np.repeat(lo, cnt) + (np.arange(total) - start)]
                keep = j < i
                i, j = i[keep], j[keep]
                close = np.all(np.abs(u[i] - u[j]) < tol, axis=1)
                ii.append(i[close])
                jj.append(j[close])
    if not ii:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(ii), np.concatenate(jj)


def greedy_merge(values: np.ndarray, tol: np.float32) -> np.ndarray:
    """Index of the merged entry each row joins, by the game's rule: the first earlier *leader* within ``tol``.

    A row is a leader (starts a new entry) when no earlier leader is within ``tol`` on all axes.  Rows with a
    non-finite coordinate never compare close (NaN/inf differences), so they always lead.  Exact duplicates
    share their first occurrence's fate, so they are folded before the pair search.
    """
    v = np.ascontiguousarray(values, dtype=np.float32).reshape(-1, 3)
    n = v.shape[0]
    result = np.full(n, -1, np.int64)
    if n == 0:
        return result
    finite = np.all(np.isfinite(v), axis=1)
    fidx = np.flatnonzero(finite)
    bits = np.ascontiguousarray(v[fidx]).view(np.dtype((np.void, 12))).ravel()
    _, first, inverse = np.unique(bits, return_index=True, return_inverse=True)
    rank = np.argsort(first, kind="stable")
    reps = fidx[first[rank]]                      # representative rows, in file order
    rep_of = np.empty(len(rank), np.int64)
    rep_of[rank] = np.arange(len(rank))
    row_rep = rep_of[inverse.ravel()]             # for each finite row: its representative
    u = v[reps]
    i, j = _earlier_pairs(u, tol)
    m = u.shape[0]
    status = np.zeros(m, np.int8)                 # 0 unknown, 1 leader, 2 follower
    while True:
        unknown = status == 0
        if not unknown.any():
            break
        lead_nb = np.bincount(i[status[j] == 1], minlength=m) > 0
        open_nb = np.bincount(i[status[j] == 0], minlength=m)
        status[unknown & lead_nb] = 2
        status[unknown & ~lead_nb & (open_nb == 0)] = 1
    # each representative joins the earliest leader near it (itself if it leads)
    target = np.where(status == 1, np.arange(m), m)
    sel = status[j] == 1
    np.minimum.at(target, i[sel], j[sel])
    rep_rows = reps[target]                        # leader row of every representative
    result[fidx] = rep_rows[row_rep]
    result[~finite] = np.flatnonzero(~finite)
    # renumber leader rows to creation order
    leaders = np.unique(result)
    return np.searchsorted(leaders, result)


@dataclass
class Decomposition:
    """The reference model as the game decomposes it."""

    point_of_vertex: np.ndarray   # decomposed point index of every TriMesh vertex (all meshes, file order)
    num_points: int
    num_normals: int
    num_meshes: int
    max_refs: int
    mesh_paths: list[str]
    meshes_without_normals: list[tuple[str, int | None]]


def _trimeshes(doc) -> list[tuple[str, object]]:
    return [("/".join(p), n) for p, n in doc.walk() if n.type_name == "TriMesh"]


def _vertex_normals(node) -> np.ndarray | None:
    for c in node.children:
        if (c.type_name == "AttributeArray" and c.get("attributeType") == NORMAL_ATTRIBUTE
                and c.get("positionOfArray") == VERTEX_POSITION):
            vals = c.get("values")
            if vals is not None:
                return np.asarray(vals, np.float32).reshape(-1, 3)
    return None


def decompose(doc) -> Decomposition:
    """Merge the document's TriMesh points (and normals) the way ``DecomposeATriMesh`` does."""
    meshes = _trimeshes(doc)
    pts, nrms, missing = [], [], []
    for path, node in meshes:
        p = np.asarray(node.get("points"), np.float32).reshape(-1, 3)
        pts.append(p)
        nv = _vertex_normals(node)
        if nv is None or nv.shape[0] != p.shape[0]:
            missing.append((path, getattr(node, "loc", None)))
        else:
            length = np.sqrt(np.sum(nv * nv, axis=1, dtype=np.float32)) + _MIN_FLOAT
            nrms.append(nv * (np.float32(1.0) / length)[:, None])
    allp = np.concatenate(pts) if pts else np.zeros((0, 3), np.float32)
    point_of = greedy_merge(allp, POINT_TOLERANCE)
    n_points = int(point_of.max()) + 1 if point_of.size else 0
    refs = int(np.bincount(point_of).max()) if point_of.size else 0
    alln = np.concatenate(nrms) if nrms else np.zeros((0, 3), np.float32)
    normal_of = greedy_merge(alln, NORMAL_TOLERANCE)
    n_normals = int(normal_of.max()) + 1 if normal_of.size else 0
    return Decomposition(point_of, n_points, n_normals, len(meshes), refs, [p for p, _ in meshes], missing)


def decomposed_point_count(doc) -> int:
    """The game's ``numDecomposedPoints`` for this document (TriMesh points merged within 0.001, file order)."""
    return decompose(doc).num_points


def limits_for(path: str | None) -> list[EngineLimits]:
    """The engine limits that apply: the game named in the path, else every known game."""
    low = (path or "").lower()
    named = [lim for key, lim in LIMITS.items() if key in low]
    return named or list(LIMITS.values())


def check_skeleton(doc, skeleton: Skeleton, *, reference: Decomposition | None = None,
                   source_path: str | None = None) -> list[Finding]:
    """Findings for what the game would refuse (errors) or silently mis-skin (warnings).

    ``reference``: a decomposition taken before an edit; when given, a changed vertex-to-point assignment
    with an unchanged count is reported too (the skinning would bind vertices to the wrong bones).
    """
    out: list[Finding] = []
    skel_name = os.path.basename(skeleton.path) if skeleton.path else "skeleton"
    dec = decompose(doc)
    first = dec.mesh_paths[0] if dec.mesh_paths else ""
    expected = skeleton.reference_point_count
    if dec.num_points != expected:
        out.append(Finding(ERROR, f"# of points in Reference Model has changed! The TriMesh points merge into "
                                  f"{dec.num_points} decomposed points, {skel_name} ('RelP') expects {expected}",
                           first))
    elif reference is not None and not np.array_equal(reference.point_of_vertex, dec.point_of_vertex):
        out.append(Finding(WARNING, "the merged points keep their count but not their order or membership: "
                                    "vertices would be skinned to other bones", first))
    if skeleton.version != SKELETON_FILE_VERSION:
        out.append(Finding(ERROR, f"{skel_name}: skeleton version 0x{skeleton.version:04x}, the game needs 0x0110"))
    for path, loc in dec.meshes_without_normals:
        out.append(Finding(ERROR, "TriMesh of a skeleton model without per-vertex normals: the decomposition "
                                  "reads them", path, Location(offset=loc)))
    limits = limits_for(source_path or doc.path)
    games = "/".join(lim.game for lim in limits)
    for what, have, cap in (("decomposed points", dec.num_points, max(lim.max_points for lim in limits)),
                            ("decomposed normals", dec.num_normals, max(lim.max_normals for lim in limits)),
                            ("TriMeshes", dec.num_meshes, max(lim.max_trimeshes for lim in limits)),
                            ("joints", len(skeleton.bones), max(lim.max_joints for lim in limits)),
                            ("animations", len(skeleton.animations), max(lim.max_anims for lim in limits))):
        if have > cap:
            out.append(Finding(ERROR, f"{have} {what}: more than {games} allows ({cap})"))
    cap_refs = limits[0].max_point_refs
    if dec.max_refs > cap_refs:
        out.append(Finding(ERROR, f"a decomposed point is used by {dec.max_refs} vertices; the game allows "
                                  f"{cap_refs} (MAX_POINT_REFS)", first))
    cap_kf = max(lim.max_keyframes for lim in limits)
    for a in skeleton.animations:
        if a.keyframe_counts.size and int(a.keyframe_counts.max()) > cap_kf:
            out.append(Finding(ERROR, f"{skel_name}: animation '{a.name}' has {int(a.keyframe_counts.max())} key "
                                      f"frames on a joint; the game allows {cap_kf}"))
    for b in skeleton.bones:
        if b.point_indices.size and int(b.point_indices.max()) >= expected:
            out.append(Finding(ERROR, f"{skel_name}: bone '{b.name}' refers to point {int(b.point_indices.max())} "
                                      f"of {expected}"))
        if b.normal_indices.size and int(b.normal_indices.max()) >= dec.num_normals:
            out.append(Finding(INFO, f"{skel_name}: bone '{b.name}' refers to normal "
                                        f"{int(b.normal_indices.max())}; the model decomposes into "
                                        f"{dec.num_normals} normals"))
    return out


def skeleton_hook(doc, profile, source_path: str | None) -> list[Finding]:
    """The target checker's hook: check the skeleton beside ``source_path`` if there is one."""
    if not source_path:
        return []
    skel_path = find_skeleton(source_path)
    if skel_path is None:
        return []
    try:
        skeleton = load_skeleton(skel_path)
    except (ValueError, OSError) as exc:
        return [Finding(ERROR, f"skeleton {os.path.basename(skel_path)} cannot be read: {exc}")]
    return check_skeleton(doc, skeleton, source_path=source_path)


class SkeletonGuard:
    """Keeps a document's decomposition as the skeleton knows it: checks after edits, refuses breaking ones.

    ``reference`` is the decomposition when the guard was made (the file as opened): an edit that changes
    the count, or which vertex belongs to which decomposed point (and so to which bone), breaks the model.
    Moving points is fine while that assignment is unchanged.  ``keep_valid`` turns refusal on.
    """

    def __init__(self, doc, skeleton: Skeleton, source_path: str | None = None, keep_valid: bool = False) -> None:
        self.doc = doc
        self.skeleton = skeleton
        self.source_path = source_path
        self.keep_valid = keep_valid
        self.reference = decompose(doc)

    def rebase(self) -> bool:
        """Take the document's current decomposition as the one to keep, if its count matches the skeleton."""
        now = decompose(self.doc)
        if now.num_points != self.skeleton.reference_point_count:
            return False
        self.reference = now
        return True

    def findings(self) -> list[Finding]:
        """Everything :func:`check_skeleton` reports for the document now, against the reference assignment."""
        return check_skeleton(self.doc, self.skeleton, reference=self.reference, source_path=self.source_path)

    def broken(self) -> Finding | None:
        """The first finding that means the edit broke the skeleton (count error or changed assignment)."""
        dec = decompose(self.doc)
        expected = self.skeleton.reference_point_count
        if dec.num_points != expected and self.reference.num_points == expected:
            return Finding(ERROR, f"# of points in Reference Model has changed! {dec.num_points} decomposed points, "
                                  f"the skeleton expects {expected}")
        if not np.array_equal(dec.point_of_vertex, self.reference.point_of_vertex):
            return Finding(WARNING, f"the edit changes the model's decomposed points ({self.reference.num_points} -> "
                                    f"{dec.num_points}, or which vertices share one); "
                                    f"{self.skeleton.reference_point_count} expected by the skeleton")
        return None

    def wrap(self, command):
        """``command`` itself, or (with ``keep_valid``) a command that undoes itself and raises when it breaks."""
        return GuardedCommand(command, self) if self.keep_valid else command


class GuardedCommand(Command):
    """A command that refuses (CommandError, document unchanged) an edit breaking the skeleton invariant.

    History.push does a command before recording it, so a refusal here leaves no trace in the history.
    """

    def __init__(self, inner, guard: SkeletonGuard) -> None:
        self.inner = inner
        self.guard = guard
        self.text = getattr(inner, "text", "Edit")

    def do(self, doc):
        change = self.inner.do(doc)
        problem = self.guard.broken()
        if problem is not None:
            self.inner.undo(doc)
            raise CommandError(f"Keep skeleton valid: {problem.message}")
        return change

    def undo(self, doc):
        return self.inner.undo(doc)

    def merge_key(self):
        return self.inner.merge_key()

    def merge(self, other) -> bool:
        return self.inner.merge(other.inner if isinstance(other, GuardedCommand) else other)

    def __getattr__(self, name: str):  # path, rows, ... of the wrapped command for views that read them
        return getattr(self.inner, name)


def _register() -> None:
    from . import targets

    if skeleton_hook not in targets.CHECK_HOOKS:
        targets.CHECK_HOOKS.append(skeleton_hook)


_register()

__all__ = ["Skeleton", "Bone", "Animation", "AnimEvent", "SkeletonError", "EngineLimits", "LIMITS",
           "Decomposition", "decompose", "decomposed_point_count", "greedy_merge", "check_skeleton",
           "SkeletonGuard", "GuardedCommand", "find_skeleton", "load_skeleton", "set_resource_reader", "skeleton_from_resources", "skeleton_hook", "limits_for"]

"""Wavefront OBJ (+ MTL and its textures) to 3DMF: one TriMesh per object/group and material.

OBJ keeps separate index streams for positions, UVs and normals; a TriMesh has one, so each distinct
(v, vt, vn) corner becomes one point.  Faces with more than three corners are triangulated (convex ones fanned,
concave ones ear-clipped; reported).  OBJ's ``vt`` has v = 0 at the image's bottom row, as
3DMF does, so UVs are taken as they are.  ``l`` and ``p`` elements are not imported (reported).
"""
from __future__ import annotations

import os

import numpy as np

from . import import_build as build
from .import_images import load_image_file
from .import_lines import Lines
from .interop import InteropError, LossReport


def import_obj(path: str, report: LossReport):
    data = _read(path)
    lines = Lines(data, os.path.basename(path))
    is_v, is_vt, is_vn, is_f = (lines.keyword(k) for k in (b"v", b"vt", b"vn", b"f"))
    pos, colors = _vertices(lines, is_v)
    uv = _rows(lines, is_vt, 2, "vt", allow=(2, 3))
    nrm = _rows(lines, is_vn, 3, "vn", allow=(3,))
    for word in (b"l", b"p", b"curv", b"surf"):
        n = int(lines.keyword(word).sum())
        if n:
            report.add("element-skipped", "", f"{n} OBJ '{word.decode()}' element(s) not imported")
    materials = _materials(path, lines, report)
    if not is_f.any():
        raise InteropError(f"{os.path.basename(path)}: no faces (nothing to import)")
    # which object/group and material each face line belongs to: the last such statement before it
    name_lines = np.flatnonzero(lines.keyword(b"o") | lines.keyword(b"g"))
    mtl_lines = np.flatnonzero(lines.keyword(b"usemtl"))
    face_lines = np.flatnonzero(is_f)
    name_of = _last_before(name_lines, face_lines)
    mtl_of = _last_before(mtl_lines, face_lines)
    corners, per_face = _faces(lines, is_f, len(pos), len(uv), len(nrm))
    tris_corner, concave = build.triangulate(pos[corners[:, 0]], per_face)  # (t, 3) indices into corners
    if (per_face > 3).any():
        report.add("polygons-triangulated", "", f"{int((per_face > 3).sum()):,} face(s) with more than 3 corners "
                   f"triangulated ({concave:,} concave, ear-clipped)")
    face_of_tri = np.repeat(np.arange(len(per_face)), np.maximum(per_face - 2, 0))
    key = name_of[face_of_tri] * (len(mtl_lines) + 1) + (mtl_of[face_of_tri] + 1)
    keys, first = np.unique(key, return_index=True)
    roots = []
    for k in keys[np.argsort(first)]:
        sel = tris_corner[key == k]
        used = corners[sel.reshape(-1)]  # (3t, 3) v, vt, vn (-1: none)
        has_vt = bool((used[:, 1] >= 0).all()) and len(uv)
        has_vn = bool((used[:, 2] >= 0).all()) and len(nrm)
        cols = [used[:, 0]] + ([used[:, 1]] if has_vt else []) + ([used[:, 2]] if has_vn else [])
        stacked = np.column_stack(cols)
        first, inverse = build.weld(stacked)
        uniq = stacked[first]
        vi = uniq[:, 0]
        name_idx, mtl_idx = int(k // (len(mtl_lines) + 1)), int(k % (len(mtl_lines) + 1)) - 1
        name = lines.rest(int(name_lines[name_idx])) if name_idx >= 0 else None
        mat = materials.get(lines.rest(int(mtl_lines[mtl_idx]))) if mtl_idx >= 0 else None
        if mtl_idx >= 0 and mat is None:
            report.add("material-missing", "", f"material {lines.rest(int(mtl_lines[mtl_idx]))!r} is not defined")
        roots.append(build.trimesh(pos[vi], np.asarray(inverse).reshape(-1, 3),
                                   uvs=uv[uniq[:, 1], :2] if has_vt else None,
                                   normals=nrm[uniq[:, len(cols) - 1]] if has_vn else None,
                                   colors=colors[vi] if colors is not None and not np.isnan(colors[vi]).any() else None,
                                   material=mat, name=name or None))
    return roots


def _read(path: str) -> bytes:
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise InteropError(f"cannot read {path}: {exc.strerror or exc}") from None


def _last_before(statements: np.ndarray, lines: np.ndarray) -> np.ndarray:
    """Index into ``statements`` of the last one before each of ``lines`` (-1 when none)."""
    return np.searchsorted(statements, lines) - 1


def _vertices(lines: Lines, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Positions (n, 3) and, when some 'v' lines carry r g b, colours (n, 3; NaN where a line has none)."""
    values, counts = lines.numbers(mask)
    if not len(counts):
        return np.zeros((0, 3)), None
    ok = np.isin(counts, (3, 4, 6, 7))
    if not ok.all():
        bad = int(np.flatnonzero(mask)[np.flatnonzero(~ok)[0]]) + 1
        raise InteropError(f"{lines.what} line {bad}: a 'v' line must hold x y z [w] or x y z r g b")
    starts = np.cumsum(counts) - counts
    pos = np.stack([values[starts + j] for j in range(3)], axis=1)
    colored = counts >= 6
    if not colored.any():
        return pos, None
    colors = np.full((len(counts), 3), np.nan)
    at = starts[colored]
    colors[colored] = np.stack([values[at + 3 + j] for j in range(3)], axis=1)
    return pos, colors


def _rows(lines: Lines, mask: np.ndarray, width: int, what: str, allow: tuple[int, ...]) -> np.ndarray:
    values, counts = lines.numbers(mask)
    if not len(counts):
        return np.zeros((0, width))
    ok = np.isin(counts, allow)
    if not ok.all():
        bad = int(np.flatnonzero(mask)[np.flatnonzero(~ok)[0]]) + 1
        raise InteropError(f"{lines.what} line {bad}: a '{what}' line must hold {' or '.join(map(str, allow))} numbers")
    if (counts == counts[0]).all():
        return values.reshape(-1, int(counts[0]))[:, :width]
    starts = np.r_[0, np.cumsum(counts)[:-1]]
    return np.stack([values[starts + j] for j in range(width)], axis=1)


def _faces(lines: Lines, mask: np.ndarray, nv: int, nt: int, nn: int) -> tuple[np.ndarray, np.ndarray]:
    """(corners (c, 3) of 0-based v, vt, vn with -1 for none; corners per face), all face lines at once."""
    text, offsets = lines.gather(mask)
    from .import_lines import token_counts

    per_face = token_counts(text, offsets)  # corners per line ("1/2/3" is one token)
    slash = text == ord("/")
    slashes = np.add.reduceat(slash, offsets, dtype=np.int64)
    doubles = np.add.reduceat(slash[:-1] & slash[1:], np.minimum(offsets, len(text) - 2), dtype=np.int64) \
        if len(text) > 1 else np.zeros(len(offsets), np.int64)
    # format per line: 0 v, 1 v/vt, 2 v//vn, 3 v/vt/vn
    fmt = np.full(len(per_face), -1)
    fmt[slashes == 0] = 0
    fmt[(slashes == per_face) & (doubles == 0)] = 1
    fmt[(slashes == 2 * per_face) & (doubles == per_face)] = 2
    fmt[(slashes == 2 * per_face) & (doubles == 0)] = 3
    face_line = np.flatnonzero(mask)
    bad = np.flatnonzero((fmt < 0) | (per_face < 3))
    if bad.size:
        raise InteropError(f"{lines.what} line {int(face_line[bad[0]]) + 1}: a face needs 3 or more corners "
                           "written alike (v, v/vt, v//vn or v/vt/vn)")
    values, counts = lines.numbers(mask, slash=True, gathered=(text, offsets))
    slots = np.array([1, 2, 2, 3])[fmt]
    if (counts != per_face * slots).any():
        k = int(np.flatnonzero(counts != per_face * slots)[0])
        raise InteropError(f"{lines.what} line {int(face_line[k]) + 1}: empty or malformed face corner")
    if not np.all(values == np.round(values)) or np.abs(values).max(initial=0) > 2**53:
        raise InteropError(f"{lines.what}: face indices must be integers")
    idx = values.astype(np.int64)
    corner_line = np.repeat(np.arange(len(per_face)), per_face)
    corner_k = np.arange(len(corner_line)) - np.repeat(np.r_[0, np.cumsum(per_face)[:-1]], per_face)
    base = np.repeat(np.r_[0, np.cumsum(counts)[:-1]], per_face) + corner_k * slots[corner_line]
    f = fmt[corner_line]
    v = idx[base]
    vt = np.where((f == 1) | (f == 3), idx[np.minimum(base + 1, len(idx) - 1)], 0)
    vn = np.where(f == 2, idx[np.minimum(base + 1, len(idx) - 1)], np.where(f == 3, idx[np.minimum(base + 2, len(idx) - 1)], 0))
    def before(word: bytes, idx: np.ndarray) -> np.ndarray | int:
        """Statements of ``word`` before each corner's face line: what a negative index counts back from."""
        if not (idx < 0).any():
            return 0
        return np.cumsum(lines.keyword(word))[face_line][corner_line]

    out = np.column_stack([_resolve(v, before(b"v", v), nv, "v", lines.what, True),
                           _resolve(vt, before(b"vt", vt), nt, "vt", lines.what, False),
                           _resolve(vn, before(b"vn", vn), nn, "vn", lines.what, False)])
    return out, per_face


def _resolve(i: np.ndarray, before: np.ndarray, n: int, what: str, where: str, needed: bool) -> np.ndarray:
    out = np.where(i > 0, i - 1, np.where(i < 0, before + i, -1))
    if needed and (i == 0).any():
        raise InteropError(f"{where}: face index 0 (OBJ indices start at 1)")
    if ((out >= n) | ((out < 0) & (i != 0))).any():
        bad = int(i[(out >= n) | ((out < 0) & (i != 0))][0])
        raise InteropError(f"{where}: face names {what} {bad}, but the file has {n}")
    return out


def _materials(path: str, lines: Lines, report: LossReport) -> dict[str, build.Material]:
    """Materials of every ``mtllib`` (read line by line: material files are a few lines per material)."""
    out: dict[str, build.Material] = {}
    folder = os.path.dirname(os.path.abspath(path))
    for i in np.flatnonzero(lines.keyword(b"mtllib")):
        for lib in lines.rest(int(i)).split():
            full = os.path.join(folder, lib)
            try:
                with open(full, "rb") as fh:
                    text = fh.read().decode("utf-8", "replace")
            except OSError:
                report.add("material-missing", "", f"material library {lib} not found beside the OBJ")
                continue
            out.update(parse_mtl(text, os.path.dirname(full), report))
    return out


def parse_mtl(text: str, folder: str, report: LossReport) -> dict[str, build.Material]:
    out: dict[str, build.Material] = {}
    mat: build.Material | None = None
    for raw in text.replace("\r", "\n").split("\n"):
        parts = raw.split("#", 1)[0].split()
        if not parts:
            continue
        key, args = parts[0], parts[1:]
        if key == "newmtl":
            mat = out.setdefault(" ".join(args), build.Material())
            continue
        if mat is None:
            continue
        try:
            if key == "Kd":
                mat.diffuse = tuple(float(a) for a in args[:3])  # type: ignore[assignment]
            elif key == "Ks":
                mat.specular = tuple(float(a) for a in args[:3])  # type: ignore[assignment]
            elif key == "Ke":
                mat.emissive = tuple(float(a) for a in args[:3])  # type: ignore[assignment]
            elif key == "Ns":
                mat.specular_control = float(args[0])
            elif key == "d":
                mat.opacity = float(args[-1])
            elif key == "Tr":
                mat.opacity = 1.0 - float(args[0])
            elif key == "map_Kd" and args:
                clamp = "-clamp" in args and args[args.index("-clamp") + 1:args.index("-clamp") + 2] == ["on"]
                file = args[-1]
                image = load_image_file(os.path.join(folder, file), report, f"texture {file}")
                if image is not None:
                    mat.texture = image
                    mat.wrap = (1, 1) if clamp else (0, 0)
        except (ValueError, IndexError):
            report.add("material-value-skipped", "", f"MTL line {raw.strip()!r} not understood")
    for m in out.values():
        if m.diffuse is not None and len(m.diffuse) != 3:
            m.diffuse = None
        if m.specular is not None and len(m.specular) != 3:
            m.specular = None
        if m.emissive is not None and len(m.emissive) != 3:
            m.emissive = None
    return out

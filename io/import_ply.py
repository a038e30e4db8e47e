"""PLY (ASCII, binary little- and big-endian) to one 3DMF TriMesh.

A small reader of our own (numpy structured arrays) rather than a dependency: it must refuse a header
that claims more elements than the file can hold *before* allocating, and say exactly what is wrong.
Vertex properties used: x y z, nx ny nz, red green blue (uchar or float), u v / s t / texture_u texture_v.
Faces: the first list property (vertex_indices / vertex_index); polygons are triangulated (convex ones
fanned, concave ones ear-clipped).
"""
from __future__ import annotations

import os

import numpy as np

from . import import_build as build
from .import_lines import Lines
from .interop import InteropError, LossReport

_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
          "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
          "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
_UV_NAMES = (("u", "v"), ("s", "t"), ("texture_u", "texture_v"), ("texture_s", "texture_t"))


class _Element:
    def __init__(self, name: str, count: int):
        self.name, self.count = name, count
        self.props: list[tuple[str, str, str | None]] = []  # name, value type, list count type (None: scalar)


def import_ply(path: str, report: LossReport):
    with open(path, "rb") as fh:
        data = fh.read()
    name = os.path.basename(path)
    fmt, elements, body = _header(data, name)
    if fmt == "ascii":
        tables = _ascii(data[body:], elements, name)
    else:
        tables = _binary(data, body, elements, "<" if fmt == "binary_little_endian" else ">", name)
    vert = next((e for e in elements if e.name == "vertex"), None)
    face = next((e for e in elements if e.name == "face"), None)
    if vert is None or face is None or not face.count:
        raise InteropError(f"{name}: no faces (a PLY without faces is a point cloud; nothing to triangulate)")
    for e in elements:
        if e.name not in ("vertex", "face") and e.count:
            report.add("element-skipped", "", f"PLY element {e.name!r} ({e.count:,}) not imported")
    v = tables["vertex"]
    have = {p[0] for p in vert.props}
    if not {"x", "y", "z"} <= have:
        raise InteropError(f"{name}: the vertex element has no x, y, z")
    def cols(*names: str) -> np.ndarray:  # each column to float64 on its own (PLY may mix types)
        return np.column_stack([np.asarray(v[k], np.float64) for k in names])

    pts = cols("x", "y", "z")
    normals = cols("nx", "ny", "nz") if {"nx", "ny", "nz"} <= have else None
    colors = None
    if {"red", "green", "blue"} <= have:
        c = cols("red", "green", "blue")
        kinds = {p[1] for p in vert.props if p[0] in ("red", "green", "blue")}
        colors = c / 255.0 if all(k[0] in "iu" for k in kinds) else c
    uvs = None
    for un, vn in _UV_NAMES:
        if {un, vn} <= have:
            uvs = cols(un, vn)
            break
    counts, flat = tables["face"]
    if (counts < 3).any():
        raise InteropError(f"{name}: face {int(np.flatnonzero(counts < 3)[0])} has {int(counts[counts < 3][0])} vertices")
    if (counts != 3).any():
        if flat.size and (flat.min() < 0 or flat.max() >= len(pts)):
            raise InteropError(f"{name}: a face names vertex {int(flat.max() if flat.max() >= len(pts) else flat.min())}, "
                               f"but there are {len(pts)} vertices")
        local, concave = build.triangulate(pts[flat], counts)
        tris = flat[local]
        report.add("polygons-triangulated", "", f"{int((counts > 3).sum()):,} face(s) with more than 3 corners "
                   f"triangulated ({concave:,} concave, ear-clipped)")
    else:
        tris = flat.reshape(-1, 3)
    return [build.trimesh(pts, tris, normals=normals, uvs=uvs, colors=colors, name=os.path.splitext(name)[0])]


def _header(data: bytes, name: str) -> tuple[str, list[_Element], int]:
    if not data.startswith(b"ply"):
        raise InteropError(f"{name}: not a PLY file (it does not start with 'ply')")
    end = data.find(b"end_header", 0, 1 << 20)
    if end < 0:
        raise InteropError(f"{name}: no end_header in the first MB")
    nl = data.find(b"\n", end)
    body = len(data) if nl < 0 else nl + 1
    fmt = None
    elements: list[_Element] = []
    for raw in data[:end].replace(b"\r", b"\n").split(b"\n")[1:]:
        parts = raw.decode("ascii", "replace").split()
        if not parts or parts[0] in ("comment", "obj_info"):
            continue
        if parts[0] == "format" and len(parts) >= 2:
            fmt = parts[1]
        elif parts[0] == "element" and len(parts) == 3:
            try:
                count = int(parts[2])
            except ValueError:
                raise InteropError(f"{name}: element {parts[1]!r} count {parts[2]!r} is not a number") from None
            elements.append(_Element(parts[1], build.check_count(count, f"{name}: element {parts[1]!r}")))
        elif parts[0] == "property" and elements:
            if len(parts) == 5 and parts[1] == "list" and parts[2] in _TYPES and parts[3] in _TYPES:
                elements[-1].props.append((parts[4], _TYPES[parts[3]], _TYPES[parts[2]]))
            elif len(parts) == 3 and parts[1] in _TYPES:
                elements[-1].props.append((parts[2], _TYPES[parts[1]], None))
            else:
                raise InteropError(f"{name}: property line {' '.join(parts)!r} not understood")
        else:
            raise InteropError(f"{name}: header line {' '.join(parts)[:80]!r} not understood")
    for e in elements:
        names = [p[0] for p in e.props]
        if len(set(names)) != len(names):
            raise InteropError(f"{name}: element {e.name!r} declares a property twice")
    if len({e.name for e in elements}) != len(elements):
        raise InteropError(f"{name}: an element is declared twice")
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise InteropError(f"{name}: unknown PLY format {fmt!r}")
    return fmt, elements, body


def _binary(data: bytes, pos: int, elements: list[_Element], order: str, name: str) -> dict:
    tables: dict = {}
    for e in elements:
        lists = [p for p in e.props if p[2] is not None]
        if not lists:
            dt = np.dtype([(p[0], order + p[1]) for p in e.props])
            need = dt.itemsize * e.count
            if pos + need > len(data):
                raise InteropError(f"{name}: element {e.name!r} claims {e.count:,} records of {dt.itemsize} bytes; "
                                   f"the file has {len(data) - pos:,} bytes left")
            tables[e.name] = np.frombuffer(data, dt, e.count, pos)
            pos += need
            continue
        if len(lists) > 1 or e.props[0][2] is None:
            raise InteropError(f"{name}: element {e.name!r}: only one list property, first, is supported")
        _, vt, ct = e.props[0]
        after = [p for p in e.props[1:]]
        counts, flat, pos = _binary_lists(data, pos, e.count, np.dtype(order + ct), np.dtype(order + vt),
                                          np.dtype([(p[0], order + p[1]) for p in after]) if after else None, name, e.name)
        tables[e.name] = (counts, flat)
    return tables


def _binary_lists(data: bytes, pos: int, n: int, ct: np.dtype, vt: np.dtype, tail: np.dtype | None,
                  name: str, what: str) -> tuple[np.ndarray, np.ndarray, int]:
    """Records ``count, count values, tail`` read run by run: each run of equal counts in one numpy view."""
    tail_size = tail.itemsize if tail is not None else 0
    if pos + n * (ct.itemsize + tail_size) > len(data):
        raise InteropError(f"{name}: element {what!r} claims {n:,} records; the file is too short for them")
    counts_out, values_out = [], []
    done = 0
    while done < n:
        if pos + ct.itemsize > len(data):
            raise InteropError(f"{name}: element {what!r} ends after {done:,} of {n:,} records")
        c = int(np.frombuffer(data, ct, 1, pos)[0])
        if c < 0 or c > 1000:
            raise InteropError(f"{name}: {what} record {done} has {c} values")
        rec = np.dtype([("n", ct), ("v", vt, (c,))] + ([("t", tail)] if tail is not None else []))
        fit = min(n - done, (len(data) - pos) // rec.itemsize)
        if fit <= 0:
            raise InteropError(f"{name}: element {what!r} ends after {done:,} of {n:,} records")
        run = np.frombuffer(data, rec, fit, pos)
        same = run["n"] == c
        k = fit if same.all() else int(np.argmin(same))
        counts_out.append(np.full(k, c, np.int64))
        values_out.append(run["v"][:k].reshape(-1).astype(np.int64))
        pos += k * rec.itemsize
        done += k
    return np.concatenate(counts_out), np.concatenate(values_out), pos


def _ascii(body: bytes, elements: list[_Element], name: str) -> dict:
    lines = Lines(body, name)
    content = np.flatnonzero(~lines.blank)
    tables: dict = {}
    at = 0
    for e in elements:
        if at + e.count > len(content):
            raise InteropError(f"{name}: element {e.name!r} claims {e.count:,} lines; the file has {len(content) - at:,} left")
        mask = np.zeros(len(lines), bool)
        mask[content[at:at + e.count]] = True
        at += e.count
        # the keyword of each line is its first number: gather from the line start instead
        lines.tok_end[mask] = lines.starts[mask]
        values, counts = lines.numbers(mask)
        lists = [p for p in e.props if p[2] is not None]
        if not lists:
            width = len(e.props)
            if (counts != width).any():
                raise InteropError(f"{name}: element {e.name!r} lines must hold {width} numbers")
            rows = values.reshape(-1, width) if width else np.zeros((e.count, 0))
            tables[e.name] = {p[0]: rows[:, i] for i, p in enumerate(e.props)}
            continue
        if e.props[0][2] is None or len(lists) > 1:
            raise InteropError(f"{name}: element {e.name!r}: only one list property, first, is supported")
        starts = np.r_[0, np.cumsum(counts)[:-1]]
        n = values[starts] if len(values) else np.zeros(0)
        extra = len(e.props) - 1
        if (n != np.round(n)).any() or (n < 0).any() or (counts != n + 1 + extra).any():
            raise InteropError(f"{name}: element {e.name!r}: a line's count does not match its values")
        n = n.astype(np.int64)
        keep = np.ones(len(values), bool)
        keep[starts] = False
        if extra:
            tails = (starts + n + 1)[:, None] + np.arange(extra)
            keep[tails.reshape(-1)] = False
        flat = values[keep]
        if (flat != np.round(flat)).any():
            raise InteropError(f"{name}: element {e.name!r}: indices must be integers")
        tables[e.name] = (n, flat.astype(np.int64))
    return tables

"""STL (binary and ASCII) to one 3DMF TriMesh.

STL stores every triangle's three corners on their own; equal corners are welded back into shared
points (bit-equal corners, first-seen order), which keeps every triangle and the bounds exactly.  Facet normals are not kept:
the renderer derives the same flat normals from the triangles.
"""
from __future__ import annotations

import os

import numpy as np

from . import import_build as build
from .import_lines import Lines
from .interop import InteropError, LossReport

_REC = np.dtype([("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("attr", "<u2")])


def import_stl(path: str, report: LossReport):
    with open(path, "rb") as fh:
        data = fh.read()
    name = os.path.basename(path)
    corners = None
    solid_name = None
    if len(data) >= 84:
        n = int(np.frombuffer(data, "<u4", 1, 80)[0])
        if 84 + 50 * n == len(data):
            corners = np.frombuffer(data, _REC, n, 84)["v"].reshape(-1, 3)
    if corners is None:
        if not data.lstrip()[:5].lower() == b"solid":
            if len(data) >= 84:
                n = int(np.frombuffer(data, "<u4", 1, 80)[0])
                raise InteropError(f"{name}: binary STL header claims {n:,} triangles ({84 + 50 * n:,} bytes), "
                                   f"the file has {len(data):,} bytes")
            raise InteropError(f"{name}: not an STL file (too short, and not ASCII 'solid')")
        lines = Lines(data, name)
        first = int(np.flatnonzero(~lines.blank)[0])
        solid_name = lines.rest(first) or None
        values, counts = lines.numbers(lines.keyword(b"vertex"))
        if (counts != 3).any():
            raise InteropError(f"{name}: a 'vertex' line must hold 3 numbers")
        n_facets = int(lines.keyword(b"facet").sum())
        if len(counts) != 3 * n_facets:
            raise InteropError(f"{name}: {len(counts)} vertex lines for {n_facets} facets (3 per facet expected)")
        corners = values.reshape(-1, 3)
    if not len(corners):
        raise InteropError(f"{name}: no triangles")
    corners = np.asarray(corners, np.float32)
    with np.errstate(all="ignore"):
        corners = corners + np.float32(0)  # -0.0 -> 0.0, so equal corners have equal bits
    first, inverse = build.weld(corners)
    pts = corners[first]
    return [build.trimesh(pts, inverse.reshape(-1, 3), name=solid_name or os.path.splitext(name)[0])]

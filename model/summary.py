"""Short human-readable descriptions of nodes, and scene bounds.

Used by ``3dmf info`` / ``3dmf tree`` and by the editor's tree view, so both
describe objects the same way.
"""
from __future__ import annotations

import itertools

import numpy as np

from .node import Node, Ref, UnknownNode
from .values import Ragged

#: For each geometry type: how to get points whose hull contains it (object coordinates).
_POINT_FIELDS = {
    "Point": ("point",), "Line": ("vertices",), "Triangle": ("vertices",), "Polygon": ("vertices",),
    "PolyLine": ("vertices",), "TriGrid": ("vertices",), "Mesh": ("vertices",), "TriMesh": ("points",),
    "Polyhedron": ("vertices",), "Marker": ("location",), "PixmapMarker": ("position",),
}


def geometry_points(node: Node) -> np.ndarray | None:
    """Points bounding a geometry in its own coordinates (quadrics: a conservative box)."""
    if node.type is None or node.category != "geometry" or node.raw is not None:
        return None
    f = node.fields
    name = node.type.name
    if name in _POINT_FIELDS:
        pts = np.asarray(f[_POINT_FIELDS[name][0]], np.float64).reshape(-1, 3)
        return pts if len(pts) else None
    if name == "GeneralPolygon":
        c: Ragged = f["contours"]
        return np.asarray(c.values, np.float64).reshape(-1, 3) if len(c.values) else None
    if name in ("NURBCurve", "NURBPatch"):
        p = np.asarray(f["points"], np.float64).reshape(-1, 4)
        if not len(p):
            return None
        w = np.where(p[:, 3] == 0, 1.0, p[:, 3])
        return p[:, :3] / w[:, None]
    origin = np.asarray(f.get("origin", (0, 0, 0)), np.float64)
    if name == "Box":
        axes = [np.asarray(f[k], np.float64) for k in ("orientation", "majorAxis", "minorAxis")]
        return np.array([origin + a * axes[0] + b * axes[1] + c * axes[2] for a, b, c in itertools.product((0, 1), repeat=3)])
    major = np.asarray(f.get("majorRadius", (0, 0, 0)), np.float64)
    minor = np.asarray(f.get("minorRadius", (0, 0, 0)), np.float64)
    orient = np.asarray(f.get("orientation", (0, 0, 0)), np.float64)
    if name == "Torus":
        ratio = abs(float(f.get("ratio", 1.0)))
        tube = np.linalg.norm(orient) * max(ratio, 1.0)
        reach = (1 + ratio) * np.linalg.norm(major) + tube, (1 + ratio) * np.linalg.norm(minor) + tube
        extent = np.array([reach[0], reach[1], tube]).max()
        return np.array([origin - extent, origin + extent])
    along = (0, 1) if name in ("Cone", "Cylinder") else (-1, 1) if name == "Ellipsoid" else (0,)
    return np.array([origin + a * orient + b * major + c * minor
                     for a in along for b in (-1, 1) for c in (-1, 1)])


def document_bounds(doc) -> tuple[np.ndarray, np.ndarray] | None:
    """(min, max) over all geometry in object coordinates; transforms are not applied."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    seen = set()
    for node in doc.nodes():
        target = node.target if isinstance(node, Ref) else node
        if target is None or id(target) in seen:
            continue
        seen.add(id(target))
        pts = geometry_points(target)
        if pts is None:
            continue
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if len(pts):
            lo = np.minimum(lo, pts.min(axis=0))
            hi = np.maximum(hi, pts.max(axis=0))
    if not np.all(np.isfinite(lo)):
        return None
    return lo, hi


_COUNTS = {
    "TriMesh": (("numPoints", "points"), ("numTriangles", "triangles"), ("numEdges", "edges")),
    "Mesh": (("nVertices", "vertices"), ("nFaces", "faces"), ("nContours", "holes")),
    "Polygon": (("nVertices", "vertices"),), "PolyLine": (("nVertices", "vertices"),),
    "GeneralPolygon": (("nContours", "contours"),), "NURBCurve": (("nPoints", "points"), ("order", "order")),
    "NURBPatch": (("numRows", "rows"), ("numColumns", "columns")), "TriGrid": (("numRows", "rows"), ("numColumns", "columns")),
    "Polyhedron": (("numVertices", "vertices"), ("numTriangles", "triangles")),
    "PixmapTexture": (("width", "wide"), ("height", "high")), "MipmapTexture": (("width", "wide"), ("height", "high")),
}


def describe(node: Node, max_len: int = 60) -> str:
    """A one-line summary of an object's data for trees and listings."""
    if isinstance(node, Ref):
        target = node.target
        return f"-> {target.type_name}{' ' + target.label if target is not None and target.label else ''}" if target is not None \
            else f"-> unresolved #{node.ref_id}"
    if isinstance(node, UnknownNode):
        size = len(node.raw) if node.raw is not None else len(node.text or "")
        return f"unknown, {size} bytes kept verbatim"
    if node.type is None:
        return ""
    if node.type.name in _COUNTS:
        return ", ".join(f"{node.fields.get(k)} {word}" for k, word in _COUNTS[node.type.name] if k in node.fields)
    parts = []
    for name, value in node.fields.items():
        if isinstance(value, (np.ndarray, Ragged)):
            parts.append(f"{name}[{len(value)}]")
        elif isinstance(value, bytes):
            parts.append(repr(value.decode("latin-1")))
        elif isinstance(value, tuple):
            parts.append("(" + " ".join(f"{v:g}" for v in value) + ")")
        elif isinstance(value, float):
            parts.append(f"{value:g}")
        else:
            f = node.type.all_fields.get(name)
            if f is not None and f.enum:
                from .primitives import ENUM_NAMES, FLAG_TABLES, flag_keywords

                word = flag_keywords(f.enum, value) if f.enum in FLAG_TABLES else ENUM_NAMES[f.enum].get(value)
                parts.append(word if word is not None else str(value))
            else:
                parts.append(str(value))
    text = " ".join(parts)
    return text if len(text) <= max_len else text[:max_len - 3] + "..."

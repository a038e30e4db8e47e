"""Short human-readable descriptions of nodes, and scene bounds.

Used by ``3dmf info`` / ``3dmf tree`` and by the editor's tree view, so both
describe objects the same way.  What to show is read off the catalogue's field
declarations rather than kept per type: a geometry's points are its first
point field, and an object's summary is the counts its arrays are sized by.
"""
from __future__ import annotations

import functools
import itertools
import re

import numpy as np

from .catalogue import RAGGED, Field, ObjectType
from .node import Node, Ref, UnknownNode
from .values import Ragged

_POINT_TYPES = ("Point3D", "RationalPoint4D")


@functools.lru_cache(maxsize=None)
def point_field(t: ObjectType) -> Field | None:
    """The field holding a geometry's own points: its first point (or point array, or contour) field.

    None for types described by axes (Box and the quadrics carry Vector3D
    fields; their points follow from those) and for types with no points.
    """
    fields = list(t.all_fields.values())
    if any(f.type == "Vector3D" for f in fields):
        return None
    for f in fields:
        if f.type in _POINT_TYPES or (f.ragged is not None and RAGGED[f.ragged].element == "Point3D"):
            return f
    return None


def geometry_points(node: Node) -> np.ndarray | None:
    """Points bounding a geometry in its own coordinates (quadrics: a conservative box)."""
    if node.type is None or node.category != "geometry" or node.raw is not None:
        return None
    f = node.fields
    name = node.type.name
    spec = point_field(node.type)
    if spec is not None:
        value = f.get(spec.name)
        if value is None:
            return None
        if isinstance(value, Ragged):
            value = value.values
        if spec.type == "RationalPoint4D":
            p = np.asarray(value, np.float64).reshape(-1, 4)
            w = np.where(p[:, 3] == 0, 1.0, p[:, 3])
            pts = p[:, :3] / w[:, None]
        else:
            pts = np.asarray(value, np.float64).reshape(-1, 3)
        return pts if len(pts) else None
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


@functools.lru_cache(maxsize=None)
def count_fields(t: ObjectType) -> tuple[tuple[str, str], ...]:
    """(count field, word) pairs that summarise a geometry or texture: what its arrays are sized by.

    A count that is an array's whole size is named after the array ("12 points"); one
    among several (``nFaces+nContours``) after itself ("2 faces, 1 contours").  Point
    arrays come first; an image is described by its width and height.
    """
    if t.category not in ("geometry", "texture") or not t.layouts:
        return ()
    fields = t.all_fields
    arrays = [f for f in fields.values() if f.is_array]
    arrays.sort(key=lambda f: f.type not in _POINT_TYPES)  # stable: points first, then field order
    out: dict[str, str] = {}
    for f in arrays:
        if f.type == "RawData" and "width" in fields and "height" in fields:
            out.setdefault("width", "wide")
            out.setdefault("height", "high")
            continue
        names = [n for n in re.findall(r"[A-Za-z_]\w*", f.count) if n in fields]
        for n in names:
            out.setdefault(n, f.name if n == f.count else _word(n))
    return tuple(out.items())


def _word(count_name: str) -> str:
    """``nFaces`` -> "faces", ``numRows`` -> "rows", ``uOrder`` -> "u order"."""
    stem = re.sub(r"^(num|n)(?=[A-Z])", "", count_name)
    return re.sub(r"(?<=[a-z])(?=[A-Z])", " ", stem).lower()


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
    if node.type.name == "AttributeArray":
        return _attribute_array_text(node)
    counts = count_fields(node.type)
    if counts:
        return ", ".join(f"{node.fields.get(k)} {word}" for k, word in counts if k in node.fields)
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


def _attribute_array_text(node: Node) -> str:
    """"DiffuseColor per vertex, 5 values": the codes named (catalogue ATTRIBUTE_ARRAY_TYPES), not "5 0 2 0 0"."""
    from .attribute_arrays import ARRAY_POSITIONS
    from .catalogue_data import ATTRIBUTE_ARRAY_TYPES

    f = node.fields
    kind = ATTRIBUTE_ARRAY_TYPES.get(f.get("attributeType"))
    position = ARRAY_POSITIONS.get(f.get("positionOfArray"))
    name = kind[0] if kind is not None else f"attribute type {f.get('attributeType')}"
    where = f"per {position.element}" if position is not None else f"at position {f.get('positionOfArray')}"
    values = f.get("values")
    count = f", {len(values)} values" if values is not None and hasattr(values, "__len__") else ""
    return f"{name} {where}{count}"

"""Primitive field types of 3DMF and the enumeration/flag tables.

Every field in the catalogue names one of these primitives. Keeping their byte
widths, component counts and keyword tables in one place lets the binary codec,
the text codec and the property panels agree without knowing any object type.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Primitive:
    """A field's storage type.

    ``scalar`` is the numpy/struct code of one component ('f4', 'u4', ...) or a
    special kind ('string', 'raw', 'index', 'ragged', 'attrvalues', 'tmedges').
    ``semantic`` tells editors how to present the value.
    """

    name: str
    scalar: str
    components: int = 1
    semantic: str = "number"  # number | float | int | bool | switch | enum | flags | string | raw | special

    @property
    def fixed_size(self) -> int | None:
        """Bytes per element in binary, or None when the width is not fixed."""
        width = _SCALAR_WIDTH.get(self.scalar)
        return None if width is None else width * self.components


_SCALAR_WIDTH = {"u1": 1, "i1": 1, "u2": 2, "i2": 2, "u4": 4, "i4": 4, "u8": 8, "i8": 8, "f4": 4, "f8": 8}

PRIMITIVES: dict[str, Primitive] = {
    p.name: p
    for p in [
        Primitive("Uns8", "u1", semantic="int"),
        Primitive("Int8", "i1", semantic="int"),
        Primitive("Uns16", "u2", semantic="int"),
        Primitive("Int16", "i2", semantic="int"),
        Primitive("Uns32", "u4", semantic="int"),
        Primitive("Int32", "i4", semantic="int"),
        Primitive("Uns64", "u8", semantic="int"),
        Primitive("Int64", "i8", semantic="int"),
        Primitive("FilePointer", "u8", semantic="int"),
        Primitive("Float32", "f4", semantic="float"),
        Primitive("Float64", "f8", semantic="float"),
        Primitive("Boolean", "u4", semantic="bool"),
        Primitive("Switch", "u4", semantic="switch"),
        Primitive("Enum", "u4", semantic="enum"),
        Primitive("Flags", "u4", semantic="flags"),
        Primitive("Point2D", "f4", 2, "float"),
        Primitive("Param2D", "f4", 2, "float"),
        Primitive("Point3D", "f4", 3, "float"),
        Primitive("Vector3D", "f4", 3, "float"),
        Primitive("RationalPoint3D", "f4", 3, "float"),
        Primitive("RationalPoint4D", "f4", 4, "float"),
        Primitive("ColorRGB", "f4", 3, "color"),
        Primitive("ColorARGB", "f4", 4, "color"),
        Primitive("Quaternion", "f4", 4, "float"),
        Primitive("Tangent2D", "f4", 6, "float"),
        Primitive("Matrix3x3", "f4", 9, "matrix"),
        Primitive("Matrix4x4", "f4", 16, "matrix"),
        Primitive("IndexPair", "u4", 2, "int"),
        Primitive("Uns32x4", "u4", 4, "int"),
        Primitive("String", "string", semantic="string"),
        Primitive("RawData", "raw", semantic="raw"),
        # Variable-width TriMesh point indices, three per triangle (width from numPoints).
        Primitive("TriangleIndices", "index", 3, "int"),
        # TriMesh edges: two point indices and two triangle indices per edge.
        Primitive("TriMeshEdges", "tmedges", 4, "int"),
        # Count-prefixed variable-length records (Mesh faces, GeneralPolygon contours, MeshCorners).
        Primitive("Ragged", "ragged", semantic="special"),
        # AttributeArray values: element count and width come from the parent TriMesh.
        Primitive("AttributeValues", "attrvalues", semantic="special"),
    ]
}


# Enumeration and flag tables (format digest §4.16). Keyword spellings beyond
# the first for a value are accepted on reading; the first is written.
ENUMS: dict[str, dict[str, int]] = {
    "Boolean": {"False": 0, "True": 1, "Off": 0, "On": 1},
    "Switch": {"Off": 0, "On": 1, "False": 0, "True": 1},
    "MetafileFlags": {"Normal": 0, "Stream": 1, "Database": 2},
    "Endian": {"BigEndian": 0, "LittleEndian": 1},
    "Packing": {"Include": 0, "Exclude": 1},
    "PixelType": {"RGB32": 0, "ARGB32": 1, "RGB16": 2, "ARGB16": 3, "RGB16_565": 4, "RGB24": 5},
    "Axis": {"X": 0, "Y": 1, "Z": 2},
    "Backfacing": {"Both": 0, "Culled": 1, "Flipped": 2, "CullFront": 3},
    "Interpolation": {"None": 0, "Vertex": 1, "Pixel": 2},
    "Fill": {"Filled": 0, "Edges": 1, "Points": 2, "Empty": 3},
    "Orientation": {"CounterClockwise": 0, "Clockwise": 1},
    "SubdivisionMethod": {"Constant": 0, "WorldSpace": 1, "ScreenSpace": 2},
    "PickParts": {"Object": 0, "Face": 1, "Edge": 2, "Vertex": 4},
    "DisplayGroupState": {
        "None": 0, "Inline": 1, "IsInline": 1, "DoNotDraw": 2, "NoBoundingBox": 4,
        "NoBoundingSphere": 8, "DoNotPick": 16, "DoNotBound": 32,
    },
    "Caps": {"None": 0, "Top": 1, "Bottom": 2, "Interior": 4},
    "GeneralPolygonHint": {"Complex": 0, "Concave": 1, "Convex": 2},
    "ShaderBoundary": {"Wrap": 0, "Clamp": 1, "Mirror": 2, "MirrorRepeat": 2},
    "FallOff": {"None": 0, "Linear": 1, "Exponential": 2, "Cosine": 3, "SmoothCubic": 4},
    "Attenuation": {"None": 0, "InverseDistance": 1, "InverseDistanceSquared": 2},
    "FogMode": {"Linear": 0, "Exponential": 1, "ExponentialSquared": 2, "Alpha": 3},
    "AntiAliasMode": {"None": 0, "Edges": 1, "Filled": 2, "FullScreen": 4},
    "WriteSwitch": {"None": 0, "Depth": 1, "Color": 2},
    "PolyhedronEdge": {"None": 0, "Edge01": 1, "Edge12": 2, "Edge20": 4},
}

#: Tables whose values are bit sets written as ``A | B`` in text.
FLAG_TABLES = frozenset({"MetafileFlags", "PickParts", "DisplayGroupState", "Caps", "AntiAliasMode", "WriteSwitch", "PolyhedronEdge"})

#: Lower-cased keyword -> value, per table, for case-insensitive reading.
ENUM_LOOKUP: dict[str, dict[str, int]] = {t: {k.lower(): v for k, v in vals.items()} for t, vals in ENUMS.items()}

#: value -> canonical keyword, per table (first spelling wins).
ENUM_NAMES: dict[str, dict[int, str]] = {}
for _table, _vals in ENUMS.items():
    _names: dict[int, str] = {}
    for _k, _v in _vals.items():
        _names.setdefault(_v, _k)
    ENUM_NAMES[_table] = _names


def flag_keywords(table: str, value: int) -> str | None:
    """Spell a flag value as ``A | B``; None when some bit has no keyword."""
    names = ENUM_NAMES[table]
    if value == 0:
        return names.get(0, "None")
    parts = []
    remaining = value
    for bit_value, keyword in sorted(names.items()):
        if bit_value and bit_value & (bit_value - 1) == 0 and remaining & bit_value:
            parts.append(keyword)
            remaining &= ~bit_value
    if remaining:
        return None
    return " | ".join(parts)

"""How many values a TriMesh's AttributeArray holds: declared once, for every codec.

An AttributeArray (format digest §3.7) carries no count of its own: its values are sized by
"the TriMesh most recently read".  ``positionOfArray`` says which of the TriMesh's element kinds
the array describes, and ``attributeType`` (catalogue ``ATTRIBUTE_ARRAY_TYPES``) how many
components each element has.  The binary and text readers and writers all ask
:func:`attribute_array_shape`, so the four codecs cannot disagree about an array's size.
"""
from __future__ import annotations

from typing import NamedTuple

from .catalogue_data import ATTRIBUTE_ARRAY_TYPES, CATALOGUE


class ArrayPosition(NamedTuple):
    """One value of ``positionOfArray``: the TriMesh elements it describes."""

    element: str  # "triangle", "edge", "vertex"
    count_field: str  # the TriMesh field counting those elements
    types_field: str  # the TriMesh field counting the attribute arrays at this position


#: positionOfArray -> the TriMesh elements an AttributeArray at that position describes.
ARRAY_POSITIONS: dict[int, ArrayPosition] = {
    0: ArrayPosition("triangle", "numTriangles", "numTriangleAttributeTypes"),
    1: ArrayPosition("edge", "numEdges", "numEdgeAttributeTypes"),
    2: ArrayPosition("vertex", "numPoints", "numVertexAttributeTypes"),
}

#: Attribute types whose values are Uns32 (a switch), not Float32.
INTEGER_ATTRIBUTE_TYPES = frozenset(code for code, (name, _) in ATTRIBUTE_ARRAY_TYPES.items() if name == "HighlightState")

_TRIMESH_FIELDS = set(CATALOGUE["TriMesh"].all_fields)
assert all(p.count_field in _TRIMESH_FIELDS and p.types_field in _TRIMESH_FIELDS for p in ARRAY_POSITIONS.values()), \
    "ARRAY_POSITIONS names a field the catalogue's TriMesh does not have"


class UnsizedAttributeArray(ValueError):
    """The AttributeArray cannot be sized: no TriMesh before it, or a position no TriMesh element has."""


class AttributeArrayShape(NamedTuple):
    count: int  # elements (triangles, edges or points of the TriMesh)
    components: int  # values per element (0 for a TextureShader array, which holds none)
    kind: str  # numpy scalar kind of the values: "f4" or "u4"


def attribute_array_shape(attr_type: int, position: int, trimesh) -> AttributeArrayShape:
    """(element count, components, value kind) of an AttributeArray under ``trimesh``.

    Raises :class:`UnsizedAttributeArray` when ``trimesh`` is not a decoded TriMesh or
    ``position`` names no element kind.  An unknown ``attr_type`` has no components.
    """
    if trimesh is None or getattr(trimesh, "type", None) is None or trimesh.type.name != "TriMesh":
        raise UnsizedAttributeArray("no TriMesh before it")
    where = ARRAY_POSITIONS.get(position)
    if where is None:
        raise UnsizedAttributeArray(f"positionOfArray {position} is not 0, 1 or 2")
    n = int(trimesh.fields[where.count_field])
    info = ATTRIBUTE_ARRAY_TYPES.get(attr_type)
    return AttributeArrayShape(n, 0 if info is None else info[1], "u4" if attr_type in INTEGER_ATTRIBUTE_TYPES else "f4")

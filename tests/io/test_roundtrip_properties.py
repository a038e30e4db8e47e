"""Property-based round trips: random valid objects of every catalogue type, in every encoding.

Strategies are derived from the catalogue: each field gets a strategy from its primitive and count
expression, ``when`` predicates are honoured, and the cross-field rules the digest states (§3, §4)
are respected by a few hand-written builders: raw image lengths (rowBytes × height, rowBytes wide
enough for the width), index ranges (TriMesh, Mesh, Polyhedron, MeshCorners), TriMesh +
AttributeArray children sized by their parent, Mesh faces with hole contours, GeneralPolygon
contours, attribute set lists whose number of AttributeSet children matches their packing, NURB
orders, non-decreasing knots and positive weights.

Objects are wrapped in documents: sometimes inside containers (children) and groups (members),
sometimes shared and referenced again through ``Ref`` (before or after the definition).

Properties, for text, binary big-endian and binary little-endian:

* ``read_bytes(write_bytes(doc))`` is structurally equal to ``doc`` (floats bit for bit) and the
  reader reports no error;
* writing what was read gives the same bytes again (binary and text).

Also: runs of 16+ identical objects (which the binary reader decodes in one pass), out-of-range
enumeration values (§3.8: preserved), and explicit checks that objects of multi-layout types keep
their layout (binary size) across a binary round trip.

Set ``THREEDMF_PROPERTY_EXAMPLES=500`` (say) for a deeper search than the quick default.
"""
from __future__ import annotations

import os
import re
import struct

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st

from threedmf.io import read_bytes, write_bytes
from threedmf.model import CATALOGUE, Document, Node, Ragged, Ref, first_difference, new
from threedmf.model.catalogue import fourcc
from threedmf.model import layouts as _layouts
from threedmf.model.catalogue_data import ATTRIBUTE_ARRAY_TYPES, CUSTOM_CODES
from threedmf.model.node import UnknownNode
from threedmf.model.primitives import ENUMS, FLAG_TABLES

ENCODINGS = [("text", "big"), ("binary", "big"), ("binary", "little")]
F32 = st.floats(width=32, allow_nan=False, allow_infinity=False)
WEIGHT = st.floats(min_value=0.125, max_value=64.0, width=32)
MAX_DEPTH = 3

INT_RANGES = {"u1": (0, 0xFF), "i1": (-0x80, 0x7F), "u2": (0, 0xFFFF), "i2": (-0x8000, 0x7FFF),
              "u4": (0, 0xFFFFFFFF), "i4": (-0x80000000, 0x7FFFFFFF), "u8": (0, 2**64 - 1), "i8": (-2**63, 2**63 - 1)}

#: Every type that can appear in a file as an object with data layouts.
TYPE_NAMES = [t.name for t in CATALOGUE if t.layouts and not t.structural]

#: Types a generic parent never picks as a child: they need their parent's context (built by the
#: parent's builder) or have no layout to generate.
CONTEXT_CHILDREN = {"AttributeArray", "FaceAttributeSetList", "VertexAttributeSetList", "GeometryAttributeSetList",
                    "MeshCorners", "MeshEdges", "Reference", "CompressedPixmapTexture", "DisplayGroupState",
                    "DisplayGroupBBox"}
DISPLAY_GROUPS = {"DisplayGroup", "OrderedDisplayGroup", "IOProxyDisplayGroup"}
TEXTURES = ["PixmapTexture", "MipmapTexture"]
NAME_ELEMENT = "Apple Computer, Inc.:NameElement"

#: Count-variable ranges (min, max) where the digest demands more than "any small number".
SIZES = {
    "Polygon": {"nVertices": (3, 6)},
    "PolyLine": {"nVertices": (2, 6)},
    "TriGrid": {"numRows": (2, 4), "numColumns": (2, 4)},
    "PixmapTexture": {"rowBytes": (0, 13), "height": (0, 3)},
    "MipmapTexture": {"rowBytes": (0, 13), "height": (0, 3)},
    "PixmapMarker": {"rowBytes": (0, 13), "height": (0, 3)},
    "Marker": {"rowBytes": (0, 3), "height": (0, 5)},
    "ImageMask": {"rowBytes": (0, 3), "height": (0, 5)},
    "Unicode": {"length": (0, 9)},
    "Quesa:TriangleStripElement": {"count": (0, 6)},
}
BYTES_PER_PIXEL = {0: 4, 1: 4, 2: 2, 3: 2, 4: 2, 5: 3}


# ------------------------------------------------------------------------------------------------
# field strategies from the catalogue

def _string() -> st.SearchStrategy[bytes]:
    # NUL terminates a binary string; every other byte is fair game (text escapes what it must)
    return st.lists(st.integers(1, 255), max_size=12).map(bytes)


def scalar_strategy(f) -> st.SearchStrategy:
    prim = f.primitive
    kind = prim.scalar
    if kind == "string":
        return _string()
    if f.enum is not None:
        values = sorted(set(ENUMS[f.enum].values()))
        if f.enum in FLAG_TABLES:
            bits = [v for v in values if v]
            return st.sets(st.sampled_from(bits)).map(sum)
        return st.sampled_from(values)
    if kind[0] == "f":
        comp = F32 if kind == "f4" else st.floats(allow_nan=False, allow_infinity=False)
    else:
        comp = st.integers(*INT_RANGES[kind])
    return comp if prim.components == 1 else st.tuples(*[comp] * prim.components)


def array_strategy(f, n: int) -> st.SearchStrategy[np.ndarray]:
    prim = f.primitive
    kind = prim.scalar
    if kind == "raw":
        return st.binary(min_size=n, max_size=n).map(lambda b: np.frombuffer(b, np.uint8).copy())
    shape = (n,) if prim.components == 1 else (n, prim.components)
    if kind[0] == "f":
        return hnp.arrays(np.dtype(kind), shape, elements=F32 if kind == "f4" else st.floats(allow_nan=False, allow_infinity=False))
    return hnp.arrays(np.dtype(kind), shape, elements=st.integers(*INT_RANGES[kind]))


def _count_names(layout) -> set[str]:
    names: set[str] = set()
    for f in layout.fields:
        if f.count is not None:
            names |= set(re.findall(r"[A-Za-z_]\w*", f.count))
        names |= set(f.width_from)
    return names


_WHEN_RE = re.compile(r"^\s*(\w+)\s*(==|!=)\s*(-?\d+)\s*$")


def _when_constraint(layout) -> tuple[str, str, int] | None:
    if layout.when is None:
        return None
    m = _WHEN_RE.match(layout.when)
    assert m, f"the test cannot honour predicate {layout.when!r}; teach it"
    return m[1], m[2], int(m[3])


def draw_fields(draw, t, layout) -> dict:
    """Values for every field of ``layout``: counts first (small), arrays sized by them, ``when`` honoured."""
    counts = _count_names(layout)
    sizes = SIZES.get(t.name, {})
    when = _when_constraint(layout)
    values: dict = {}
    for f in layout.fields:
        if when and f.name == when[0]:
            _, op, k = when
            base = scalar_strategy(f)
            values[f.name] = k if op == "==" else draw(base.filter(lambda v, k=k: v != k))
        elif f.name in counts and not f.is_array:
            values[f.name] = draw(st.integers(*sizes.get(f.name, (0, 4))))
        elif f.is_array:
            values[f.name] = draw(array_strategy(f, f.count_of(values)))
        else:
            values[f.name] = draw(scalar_strategy(f))
    assert layout.accepts(values)
    return values


# ------------------------------------------------------------------------------------------------
# node builders: draw(...) -> Node

def build(draw, name: str, depth: int = 0) -> Node:
    return BUILDERS.get(name, build_generic)(draw, CATALOGUE[name], depth)


#: The model holds an object read in a shorter form (1.0 quadric, zero-size default) with the full
#: field set, missing fields at their defaults; generated nodes follow the same rule.
_complete = getattr(_layouts, "complete_fields", lambda t, layout, values: values)


def build_generic(draw, t, depth: int, layout=None) -> Node:
    layout = layout if layout is not None else draw(st.sampled_from(t.layouts))
    if not layout.fields and len(t.layouts) > 1:
        # the zero-size "default" form stands for the default values
        node = Node(t, _complete(t, layout, t.defaults()), layout=layout.name)
    else:
        fields = draw_fields(draw, t, layout)
        adjust = ADJUST.get(t.name)
        if adjust:
            adjust(draw, fields)
        completed = _complete(t, layout, fields)
        # a node built in code carries no layout; one read from a file does.  A completed node
        # needs its layout to stay in the shorter form.
        choices = [layout.name] if completed.keys() != fields.keys() else [None, layout.name]
        node = Node(t, completed, layout=draw(st.sampled_from(choices)))
    if t.alt_codes and draw(st.booleans()):
        node.code = draw(st.sampled_from(t.alt_codes))  # as read from a file using the other code ('ornt', 'lida')
    node.children = build_children(draw, t, node, depth)
    return node


def build_children(draw, t, node: Node, depth: int) -> list[Node]:
    kids: list[Node] = []
    special = SPECIAL_CHILDREN.get(t.name)
    if special:
        kids += special(draw, node, depth)
    if depth >= MAX_DEPTH:
        return kids
    allowed = [c for c in t.children if c not in CONTEXT_CHILDREN and c not in SPECIAL_ONLY.get(t.name, ())]
    if t.category in ("geometry", "group") or t.name in ("AttributeSet",):
        if NAME_ELEMENT not in allowed:
            allowed.append(NAME_ELEMENT)
    if allowed:
        for name in draw(st.lists(st.sampled_from(allowed), max_size=2, unique=True)):
            kids.append(build(draw, name, depth + 1))
    return kids


def _adjust_pixmap(draw, v: dict) -> None:
    bpp = BYTES_PER_PIXEL.get(v["pixelType"], 4)
    if "pixelSize" in v:
        v["pixelSize"] = bpp * 8
    v["width"] = draw(st.integers(0, v["rowBytes"] // bpp))


def _adjust_bitmap(draw, v: dict) -> None:
    v["width"] = draw(st.integers(0, v["rowBytes"] * 8))  # 1 bit per pixel; rowBytes >= ceil(width / 8)
    if "xOffset" in v and "bitOrder" not in v:
        # A 1.0 Marker (location width height rowBytes xOffset yOffset image) whose xOffset is >= 0 can
        # also read as a QD3D Marker (location xOffset yOffset width height rowBytes bitOrder image), in
        # binary when the sizes coincide and in text; the digest says to prefer the QD3D reading
        # (§4.3.5), so such objects cannot round-trip.  A negative xOffset (a bitmap centred on its
        # location) makes the QD3D reading's height impossible.
        v["xOffset"] = draw(st.integers(-0x80000000, -1))


ADJUST = {"PixmapTexture": _adjust_pixmap, "MipmapTexture": _adjust_pixmap, "PixmapMarker": _adjust_pixmap,
          "Marker": _adjust_bitmap, "ImageMask": _adjust_bitmap}


def _f32(draw, shape, elements=F32) -> np.ndarray:
    return draw(hnp.arrays(np.float32, shape, elements=elements))


def _u32(draw, shape, lo: int, hi: int) -> np.ndarray:
    return draw(hnp.arrays(np.uint32, shape, elements=st.integers(lo, hi)))


def _index_or_none(n: int) -> st.SearchStrategy[int]:
    return st.one_of(st.integers(0, n - 1), st.just(0xFFFFFFFF)) if n > 0 else st.just(0xFFFFFFFF)


def build_trimesh(draw, t, depth: int, force_arrays: bool = False) -> Node:
    # small meshes mostly; sometimes > 255 points / triangles so that 16-bit indices are used (§3.7)
    n_points = draw(st.one_of(st.integers(1, 8), st.integers(250, 300)))
    n_tris = draw(st.one_of(st.integers(1, 6), st.integers(254, 258)))
    n_edges = draw(st.integers(0, 4))
    edges = np.array([[draw(_index_or_none(n_points)), draw(_index_or_none(n_points)),
                       draw(_index_or_none(n_tris)), draw(_index_or_none(n_tris))] for _ in range(n_edges)],
                     np.uint32).reshape(n_edges, 4)
    elements = {0: n_tris, 1: n_edges, 2: n_points}
    arrays: list[Node] = []
    per_position = {0: 0, 1: 0, 2: 0}
    for pos in (0, 1, 2):
        for k in range(draw(st.integers(1 if force_arrays and pos == 2 else 0, 2))):
            arrays.append(build_attribute_array(draw, pos, k, elements[pos], depth + 1))
            per_position[pos] += 1
    fields = {
        "numTriangles": n_tris, "numTriangleAttributeTypes": per_position[0],
        "numEdges": n_edges, "numEdgeAttributeTypes": per_position[1],
        "numPoints": n_points, "numVertexAttributeTypes": per_position[2],
        "triangles": _u32(draw, (n_tris, 3), 0, n_points - 1),
        "edges": edges,
        "points": _f32(draw, (n_points, 3)),
        "bBoxMin": draw(scalar_strategy(t.all_fields["bBoxMin"])),
        "bBoxMax": draw(scalar_strategy(t.all_fields["bBoxMax"])),
        "bBoxEmpty": draw(st.sampled_from([0, 1])),
    }
    node = Node(t, fields, children=arrays, layout=draw(st.sampled_from([None, "full"])))
    if depth < MAX_DEPTH and draw(st.booleans()):
        node.children.append(build(draw, "AttributeSet", depth + 1))
    return node


def build_attribute_array(draw, position: int, index: int, n: int, depth: int) -> Node:
    attr_type = draw(st.one_of(st.sampled_from(sorted(ATTRIBUTE_ARRAY_TYPES)), st.integers(-2**31, -1)))
    comps = ATTRIBUTE_ARRAY_TYPES[attr_type][1] if attr_type in ATTRIBUTE_ARRAY_TYPES else 0
    if comps == 0:
        values = np.zeros(0, np.float32)
    elif attr_type == 10:  # HighlightState: Uns32 values
        values = _u32(draw, (n,), 0, 1)
    else:
        values = _f32(draw, (n,) if comps == 1 else (n, comps))
    use_flag = draw(st.sampled_from([0, 0, 1]))
    fields = {"attributeType": attr_type, "reserved": 0, "positionOfArray": position, "positionInArray": index,
              "useArrayFlag": use_flag, "values": values}
    if use_flag:
        fields["useArray"] = draw(hnp.arrays(np.uint8, (n,), elements=st.integers(0, 1)))
    node = Node(CATALOGUE["AttributeArray"], fields)
    if comps == 0 and attr_type == 11 and depth < MAX_DEPTH:
        # surface shaders: the per-element objects are the container's children (§4.4)
        node.children = [build(draw, "TextureShader", depth + 1) for _ in range(draw(st.integers(0, 2)))]
    return node


def build_mesh(draw, t, depth: int) -> Node:
    n_vertices = draw(st.integers(3, 8))
    counts: list[int] = []
    indices: list[int] = []
    n_faces = draw(st.integers(1, 4))
    for _ in range(n_faces):
        for sign in [1] + [-1] * draw(st.integers(0, 2)):  # a face, then its hole contours
            k = draw(st.integers(3, 5))
            counts.append(sign * k)
            indices += draw(st.lists(st.integers(0, n_vertices - 1), min_size=k, max_size=k))
    faces = Ragged(np.array(counts, np.int64), np.array(indices, np.uint32), {})
    fields = {"nVertices": n_vertices, "vertices": _f32(draw, (n_vertices, 3)), "nFaces": n_faces,
              "nContours": len(counts) - n_faces, "faces": faces}
    node = Node(t, fields, layout=draw(st.sampled_from([None, "full"])))
    node.children = build_children(draw, t, node, depth)
    return node


def build_general_polygon(draw, t, depth: int) -> Node:
    lengths = draw(st.lists(st.integers(3, 5), min_size=1, max_size=3))
    values = _f32(draw, (sum(lengths), 3))
    fields = {"nContours": len(lengths), "contours": Ragged(np.array(lengths, np.int64), values, {})}
    node = Node(t, fields)
    node.children = build_children(draw, t, node, depth)
    return node


def build_mesh_corners(draw, t, depth: int, n_vertices: int = 8, n_faces: int = 4) -> Node:
    n = draw(st.integers(1, 3))
    heads, counts, faces = [], [], []
    for _ in range(n):
        heads.append(draw(st.integers(0, n_vertices - 1)))
        chosen = draw(st.lists(st.integers(0, n_faces - 1), min_size=1, max_size=min(3, n_faces), unique=True))
        counts.append(len(chosen))
        faces += sorted(chosen)
    corners = Ragged(np.array(counts, np.int64), np.array(faces, np.uint32), {"vertexIndex": np.array(heads, np.uint32)})
    node = Node(t, {"nCorners": n, "corners": corners})
    node.children = [build(draw, "AttributeSet", depth + 1) for _ in range(n)]  # one set per corner
    return node


def build_mesh_edges(draw, t, depth: int, n_vertices: int = 8) -> Node:
    n = draw(st.integers(0, 3))
    node = Node(t, {"nEdges": n, "edges": _u32(draw, (n, 2), 0, n_vertices - 1)})
    node.children = [build(draw, "AttributeSet", depth + 1) for _ in range(n)]  # one set per edge
    return node


def build_set_list(draw, t, depth: int, n_objects: int | None = None) -> Node:
    n = draw(st.integers(0, 6)) if n_objects is None else n_objects
    packing = draw(st.sampled_from([0, 1]))
    chosen = sorted(draw(st.sets(st.integers(0, n - 1), max_size=min(n, 6)))) if n else []
    n_sets = len(chosen) if packing == 0 else n - len(chosen)
    layouts = [None, "uns32"] + (["uns16"] if n <= 0xFFFF else []) + (["uns8"] if n <= 0xFF else [])
    fields = {"nObjects": n, "packing": packing, "nIndices": len(chosen), "indices": np.array(chosen, np.uint32)}
    node = Node(t, fields, layout=draw(st.sampled_from(layouts)))
    sets: list[Node] = []
    for i in range(min(n_sets, 12)):
        if sets and draw(st.booleans()):
            sets.append(Ref(sets[0]))  # several elements share one attribute set (real files do this)
        else:
            sets.append(build(draw, "AttributeSet", depth + 1))
    if n_sets > 12:  # keep documents small: the rest share the first set
        sets += [Ref(sets[0])] * (n_sets - 12)
    node.children = sets
    return node


def build_nurb_curve(draw, t, depth: int) -> Node:
    comps = 4 if t.name == "NURBCurve" else 3
    order = draw(st.integers(2, 4))
    n = draw(st.integers(order, order + 3))
    points = _f32(draw, (n, comps))
    points[:, -1] = _f32(draw, (n,), WEIGHT)  # weights > 0
    knots = np.sort(_f32(draw, (order + n,)))  # non-decreasing
    node = Node(t, {"order": order, "nPoints": n, "points": points, "knots": knots})
    node.children = build_children(draw, t, node, depth)
    return node


def build_nurb_patch(draw, t, depth: int) -> Node:
    u_order, v_order = draw(st.integers(2, 3)), draw(st.integers(2, 3))
    rows, cols = draw(st.integers(v_order, 4)), draw(st.integers(u_order, 4))
    points = _f32(draw, (rows * cols, 4))
    points[:, 3] = _f32(draw, (rows * cols,), WEIGHT)
    fields = {"uOrder": u_order, "vOrder": v_order, "numRows": rows, "numColumns": cols, "points": points,
              "uKnots": np.sort(_f32(draw, (u_order + cols,))), "vKnots": np.sort(_f32(draw, (v_order + rows,)))}
    node = Node(t, fields)
    node.children = build_children(draw, t, node, depth)
    return node


def build_polyhedron(draw, t, depth: int) -> Node:
    nv, nt, ne = draw(st.integers(3, 6)), draw(st.integers(1, 4)), draw(st.integers(0, 4))
    triangles = np.concatenate([_u32(draw, (nt, 3), 0, nv - 1), _u32(draw, (nt, 1), 0, 7)], axis=1)
    edges = np.array([[draw(st.integers(0, nv - 1)), draw(st.integers(0, nv - 1)),
                       draw(_index_or_none(nt)), draw(_index_or_none(nt))] for _ in range(ne)], np.uint32).reshape(ne, 4)
    fields = {"numVertices": nv, "numEdges": ne, "numTriangles": nt, "vertices": _f32(draw, (nv, 3)),
              "edges": edges, "triangles": triangles}
    node = Node(t, fields)
    node.children = build_children(draw, t, node, depth)
    return node


def build_group(draw, t, depth: int, force_child: str | None = None) -> Node:
    children: list[Node] = []
    if t.name in DISPLAY_GROUPS:
        for name in ("DisplayGroupState", "DisplayGroupBBox"):
            if name == force_child or draw(st.booleans()):
                children.append(build_generic(draw, CATALOGUE[name], depth + 1))
    if depth < MAX_DEPTH and draw(st.booleans()):
        children.append(build(draw, NAME_ELEMENT, depth + 1))
    members = [] if depth >= MAX_DEPTH else [build_item(draw, depth + 1) for _ in range(draw(st.integers(0, 3)))]
    return Node(t, {}, children=children, members=members)


_RESERVED_CODES = {fourcc(x) for x in ("cntr", "bgng", "endg", "rfrn", "toc ", "type", "ukbn", "uktx", "3DMF")}
_UNKNOWN_4CC = st.text("abcdefghijklmnopqrstuvwxyz", min_size=3, max_size=3).map(lambda s: fourcc("z" + s)).filter(
    lambda c: CATALOGUE.lookup_code(c) is None and c not in _RESERVED_CODES)
_NEGATIVE = st.one_of(st.integers(-4, -1), st.integers(-2**31, -100_000)).filter(lambda c: c not in CUSTOM_CODES.values())
_WORD = st.text("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789", min_size=1, max_size=6)
_UNKNOWN_NAME = st.builds(lambda a, b, sep: "Zz" + a + sep + b, _WORD, _WORD, st.sampled_from(["", " ", ":", ", "])).filter(
    lambda n: CATALOGUE.lookup_name(n) is None)
_NUMBER_TEXT = st.one_of(st.integers(-1000, 1000).map(str), F32.map(lambda x: repr(float(x))))
_CONTENTS = st.lists(st.one_of(_NUMBER_TEXT, _WORD, st.just('"a string"'), st.just("( 1 2 )")), max_size=5).map(
    lambda toks: " " + " ".join(toks) + " ")


def build_unknown_text(draw, t, depth: int) -> Node:
    # an UnknownText carrier stands for an object of a type the writer did not know (§1.9)
    return UnknownNode(name=draw(_UNKNOWN_NAME), text=draw(_CONTENTS))


def build_unknown_binary(draw, t, depth: int) -> Node:
    code = draw(st.one_of(_UNKNOWN_4CC, _NEGATIVE))
    raw = draw(st.binary(max_size=13))
    return UnknownNode(code=code, raw=raw, byteorder=draw(st.sampled_from(["big", "little"])))


def build_type(draw, t, depth: int) -> Node:
    # typeIDs kept apart from the undeclared negative codes of build_unknown_binary
    name = ("Zz:Custom" + draw(_WORD)).encode("latin-1")
    return Node(t, {"typeID": draw(st.integers(-99_999, -1000)), "name": name})


def build_texture_shader(draw, t, depth: int) -> Node:
    node = Node(t, {})
    if depth < MAX_DEPTH:
        for name in draw(st.lists(st.sampled_from(["Shader", "ShaderUVTransform", "ShaderTransform"]), max_size=3, unique=True)):
            node.children.append(build(draw, name, depth + 1))
        node.children.append(build(draw, draw(st.sampled_from(TEXTURES)), depth + 1))  # exactly one texture
    return node


BUILDERS = {
    "TriMesh": build_trimesh, "Mesh": build_mesh, "GeneralPolygon": build_general_polygon,
    "MeshCorners": build_mesh_corners, "MeshEdges": build_mesh_edges,
    "FaceAttributeSetList": build_set_list, "VertexAttributeSetList": build_set_list, "GeometryAttributeSetList": build_set_list,
    "NURBCurve": build_nurb_curve, "NURBCurve2D": build_nurb_curve, "NURBPatch": build_nurb_patch,
    "Polyhedron": build_polyhedron, "UnknownText": build_unknown_text, "UnknownBinary": build_unknown_binary,
    "Type": build_type, "TextureShader": build_texture_shader,
    **{t.name: build_group for t in CATALOGUE if t.category == "group"},
}


# children that need the parent's values (set lists sized by the geometry, corners/edges of a mesh)

def _set_list(draw, name: str, n: int, depth: int) -> list[Node]:
    return [build_set_list(draw, CATALOGUE[name], depth + 1, n)] if draw(st.booleans()) else []


def _geometry_lists(*specs):
    def children(draw, node: Node, depth: int) -> list[Node]:
        out = []
        for name, count in specs:
            out += _set_list(draw, name, count(node.fields), depth)
        return out
    return children


def _mesh_children(draw, node: Node, depth: int) -> list[Node]:
    f = node.fields
    out = _geometry_lists(("FaceAttributeSetList", lambda f: f["nFaces"]),
                          ("VertexAttributeSetList", lambda f: f["nVertices"]))(draw, node, depth)
    if draw(st.booleans()):
        out.append(build_mesh_corners(draw, CATALOGUE["MeshCorners"], depth + 1, f["nVertices"], f["nFaces"]))
    if draw(st.booleans()):
        out.append(build_mesh_edges(draw, CATALOGUE["MeshEdges"], depth + 1, f["nVertices"]))
    return out


def _one(*names):
    def children(draw, node: Node, depth: int) -> list[Node]:
        return [build(draw, draw(st.sampled_from(names)), depth + 1)] if depth < MAX_DEPTH else []
    return children


def _some(name, lo, hi):
    def children(draw, node: Node, depth: int) -> list[Node]:
        return [build(draw, name, depth + 1) for _ in range(draw(st.integers(lo, hi)))] if depth < MAX_DEPTH else []
    return children


SPECIAL_CHILDREN = {
    "Box": _geometry_lists(("FaceAttributeSetList", lambda f: 6)),
    "Line": _geometry_lists(("VertexAttributeSetList", lambda f: 2)),
    "Triangle": _geometry_lists(("VertexAttributeSetList", lambda f: 3)),
    "Polygon": _geometry_lists(("VertexAttributeSetList", lambda f: f["nVertices"])),
    "PolyLine": _geometry_lists(("VertexAttributeSetList", lambda f: f["nVertices"]),
                                ("GeometryAttributeSetList", lambda f: f["nVertices"] - 1)),
    "GeneralPolygon": _geometry_lists(("VertexAttributeSetList", lambda f: int(f["contours"].lengths.sum()))),
    "TriGrid": _geometry_lists(("FaceAttributeSetList", lambda f: 2 * (f["numRows"] - 1) * (f["numColumns"] - 1)),
                               ("VertexAttributeSetList", lambda f: f["numRows"] * f["numColumns"])),
    "Mesh": _mesh_children,
    "TopCapAttributeSet": _one("AttributeSet"), "BottomCapAttributeSet": _one("AttributeSet"),
    "FaceCapAttributeSet": _one("AttributeSet"), "InteriorCapAttributeSet": _one("AttributeSet"),
    "HighlightStyle": _one("AttributeSet"),
    "TrimCurves": _some("NURBCurve2D", 1, 2),
    "Quesa:ShininessElement": _one(*TEXTURES), "Quesa:NormalMapElement": _one(*TEXTURES),
    "Quesa:EmissiveMapElement": _one(*TEXTURES), "Quesa:MetalRoughMapElement": _one(*TEXTURES),
}
#: children a type gets only from SPECIAL_CHILDREN (exactly one, not "any of the allowed ones").
SPECIAL_ONLY = {
    "TopCapAttributeSet": ("AttributeSet",), "BottomCapAttributeSet": ("AttributeSet",),
    "FaceCapAttributeSet": ("AttributeSet",), "InteriorCapAttributeSet": ("AttributeSet",),
    "HighlightStyle": ("AttributeSet",), "TrimCurves": ("NURBCurve2D",),
    "Quesa:ShininessElement": tuple(TEXTURES), "Quesa:NormalMapElement": tuple(TEXTURES),
    "Quesa:EmissiveMapElement": tuple(TEXTURES), "Quesa:MetalRoughMapElement": tuple(TEXTURES),
}

#: What may stand on its own in a sequence (roots, group members).
ITEM_TYPES = [n for n in TYPE_NAMES if n not in ("AttributeArray", "DisplayGroupState", "DisplayGroupBBox", "Type")]


GROUP_TYPES = [n for n in ITEM_TYPES if CATALOGUE[n].category == "group"]


def build_item(draw, depth: int = 0) -> Node:
    pool = GROUP_TYPES if draw(st.integers(0, 4)) == 0 else ITEM_TYPES  # groups a little more often
    return build(draw, draw(st.sampled_from(pool)), depth)


def build_focus(draw, name: str) -> Node:
    """An item that contains an object of type ``name`` (in the context that type needs)."""
    if name == "AttributeArray":
        return build_trimesh(draw, CATALOGUE["TriMesh"], 0, force_arrays=True)
    if name in ("DisplayGroupState", "DisplayGroupBBox"):
        return build_group(draw, CATALOGUE[draw(st.sampled_from(sorted(DISPLAY_GROUPS)))], 0, force_child=name)
    return build(draw, name, 0)


# ------------------------------------------------------------------------------------------------
# documents

def _share(draw, roots: list[Node]) -> None:
    """Reference one item again (once or twice, before or after its definition, maybe from a group)."""
    candidates = [i for i, n in enumerate(roots) if not isinstance(n, Ref) and not (n.type and n.type.name == "Type")]
    if not candidates:
        return
    target = roots[draw(st.sampled_from(candidates))]
    for _ in range(draw(st.integers(1, 2))):
        groups = [g for g in roots if g is not target and g.members is not None and not isinstance(g, Ref)]
        if groups and draw(st.booleans()):
            members = draw(st.sampled_from(groups)).members
            members.insert(draw(st.integers(0, len(members))), Ref(target))
        else:
            roots.insert(draw(st.integers(0, len(roots))), Ref(target))


@st.composite
def documents(draw, focus: str | None = None, max_items: int = 3):
    roots = [build_item(draw) for _ in range(draw(st.integers(0 if focus else 1, max_items)))]
    if focus is not None:
        item = build_focus(draw, focus)
        where = draw(st.sampled_from(["root", "member"])) if focus != "Type" else "root"
        if where == "member" and item.type is not None and item.type.name != "Type":
            item = Node(CATALOGUE[draw(st.sampled_from(sorted(DISPLAY_GROUPS)))], {}, members=[item])
        roots.insert(draw(st.integers(0, len(roots))), item)
    if draw(st.booleans()):
        _share(draw, roots)
    return Document(version=draw(st.sampled_from([(1, 0), (1, 5), (1, 6)])), flags=0, roots=roots)


def _type_decls(doc: Document) -> list[tuple]:
    return [(n.fields["typeID"], n.fields["name"]) for n in doc.roots if n.type is not None and n.type.name == "Type"]


def assert_round_trips(doc: Document) -> None:
    for encoding, order in ENCODINGS:
        data = write_bytes(doc, encoding, order)
        back = read_bytes(data)
        where = f"{encoding}/{order}"
        if encoding == "text":
            note(data.decode("latin-1"))
        errors = [str(f) for f in back.findings if f.severity == "error"]
        assert not errors, f"{where}: reader errors {errors}"
        diff = first_difference(doc, back)
        assert diff is None, f"{where}: {diff}"
        # Type declarations are not compared by first_difference: check ours survive
        assert set(_type_decls(doc)) <= set(_type_decls(back)), where
        again = write_bytes(back, encoding, order)
        assert again == data, f"{where}: writing what was read changes the bytes"


#: THREEDMF_PROPERTY_EXAMPLES=500 (say) runs a deeper search than the default quick one.
EXAMPLES = int(os.environ.get("THREEDMF_PROPERTY_EXAMPLES", "0")) or None
SETTINGS = settings(max_examples=EXAMPLES or 12, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def test_the_parametrized_round_trip_covers_every_type_with_layouts():
    with_layouts = {t.name for t in CATALOGUE if t.layouts}
    # only the file-structure objects the readers and writers make themselves are left out
    assert with_layouts - set(TYPE_NAMES) == {"3DMetafile", "TableOfContents", "Reference", "EndGroup"}
    assert len(TYPE_NAMES) == len(set(TYPE_NAMES))
    assert [t.name for t in CATALOGUE if not t.layouts and not t.structural] == ["CompressedPixmapTexture"]


@pytest.mark.parametrize("name", TYPE_NAMES)
@SETTINGS
@given(data=st.data())
def test_round_trip_of_each_type(name, data):
    doc = data.draw(documents(focus=name), label="document")
    assert any(_contains(n, name) for n in doc.roots)
    assert_round_trips(doc)


def _contains(node: Node, name: str) -> bool:
    for n in node.iter_tree():
        if n.type is not None and n.type.name == name:
            return True
        if isinstance(n, UnknownNode) and name in ("UnknownText", "UnknownBinary") and (n.raw is None) == (name == "UnknownText"):
            return True
    return False


@settings(max_examples=EXAMPLES or 120, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(doc=documents(max_items=6))
def test_round_trip_of_mixed_documents(doc):
    assert_round_trips(doc)


@settings(max_examples=EXAMPLES or 60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(doc=documents(max_items=4))
def test_binary_rewrite_is_byte_identical(doc):
    for order in ("big", "little"):
        first = write_bytes(doc, "binary", order)
        assert write_bytes(read_bytes(first), "binary", order) == first
    # and through text: binary bytes of a document read back from text equal those of the original
    # (text has no index widths or alternative type codes: leave documents with those out)
    if not any(n.layout in ("uns16", "uns8") or n.code is not None for n in doc.nodes() if not isinstance(n, UnknownNode)):
        from_text = read_bytes(write_bytes(doc, "text"))
        assert write_bytes(from_text, "binary", "big") == write_bytes(doc, "binary", "big")


# ------------------------------------------------------------------------------------------------
# runs of identical objects (the binary reader decodes 16+ equal headers in a row in one pass)

def _fixed_layouts(t) -> list:
    out = []
    for layout in t.layouts:
        if layout.when is not None or any(f.primitive.fixed_size is None or (f.count and not f.count.isdigit())
                                          for f in layout.fields):
            continue
        out.append(layout)
    return out


RUN_TYPES = [n for n in ITEM_TYPES if _fixed_layouts(CATALOGUE[n]) and not CATALOGUE[n].custom
             and CATALOGUE[n].category != "group"]


@st.composite
def runs(draw):
    t = CATALOGUE[draw(st.sampled_from(RUN_TYPES))]
    layout = draw(st.sampled_from(_fixed_layouts(t)))
    code = draw(st.sampled_from([None, *t.alt_codes]))
    run: list[Node] = []
    for _ in range(draw(st.integers(16, 40))):
        node = build_generic(draw, t, MAX_DEPTH, layout)
        node.code, node.children = code, []
        run.append(node)
    if draw(st.booleans()):  # something else in the middle splits the run
        run.insert(draw(st.integers(0, len(run))), build_item(draw, MAX_DEPTH))
    roots: list[Node] = [build_item(draw, MAX_DEPTH) for _ in range(draw(st.integers(0, 2)))]
    if draw(st.booleans()):
        roots.insert(draw(st.integers(0, len(roots))), Node(CATALOGUE["DisplayGroup"], {}, members=run))
    else:
        roots[draw(st.integers(0, len(roots))):0] = run
    for _ in range(draw(st.integers(0, 2))):  # references to objects inside the run (TOC targets)
        roots.insert(draw(st.integers(0, len(roots))), Ref(draw(st.sampled_from(run))))
    return Document(version=(1, 6), flags=0, roots=roots)


@settings(max_examples=EXAMPLES or 40, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(doc=runs())
def test_round_trip_of_runs_of_identical_objects(doc):
    assert_round_trips(doc)


# ------------------------------------------------------------------------------------------------
# out-of-range enumeration and flag values are preserved (§3.8)

def _predicate_fields(t) -> set[str]:
    return {n for lay in t.layouts if lay.when for n in re.findall(r"[A-Za-z_]\w*", lay.when)}


ENUM_TYPES = [n for n in ITEM_TYPES if any(f.enum for f in CATALOGUE[n].all_fields.values())
              and CATALOGUE[n].category != "group"]


@st.composite
def odd_enum_documents(draw):
    t = CATALOGUE[draw(st.sampled_from(ENUM_TYPES))]
    node = build(draw, t.name, MAX_DEPTH)
    skip = _predicate_fields(t) | {"pixelType"}  # the layout predicate; the pixmap's width was sized by pixelType
    for f in t.all_fields.values():
        if f.enum and f.name in node.fields and f.name not in skip and not f.is_array:
            node.fields[f.name] = draw(st.one_of(st.integers(0, 0xFFFFFFFF), st.integers(0, 70)))
    return Document(version=(1, 6), flags=0, roots=[node])


@settings(max_examples=EXAMPLES or 40, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(doc=odd_enum_documents())
def test_out_of_range_enum_values_survive(doc):
    assert_round_trips(doc)


# ------------------------------------------------------------------------------------------------
# layouts survive a binary round trip

def _object_sizes(data: bytes) -> list[tuple[str, int]]:
    """(4cc, size) of the top-level objects of a binary file."""
    bo = ">" if data[:4] == b"3DMF" else "<"
    out, pos = [], 24
    while pos + 8 <= len(data):
        code, size = struct.unpack_from(bo + "II", data, pos)
        out.append((code.to_bytes(4, "big").decode("latin-1"), size))
        pos += 8 + size
    return out


def _shorter(name: str, layout: str, fields: dict) -> Node:
    """A node read in a shorter form: the full field set (defaults for the missing), the short layout."""
    t = CATALOGUE[name]
    return Node(t, _complete(t, t.layout(layout), fields), layout=layout)


def _quadric_1_0(name: str) -> Node:
    fields = {f.name: (0.5, 1.5, -2.0) for f in CATALOGUE[name].layout("1.0").fields}
    if "ratio" in fields:
        fields["ratio"] = 0.25
    return _shorter(name, "1.0", fields)


LAYOUT_CASES = [
    ("Cone 1.0", lambda: _quadric_1_0("Cone"), "cone", 48, "1.0"),
    ("Cylinder 1.0", lambda: _quadric_1_0("Cylinder"), "cyln", 48, "1.0"),
    ("Ellipsoid 1.0", lambda: _quadric_1_0("Ellipsoid"), "elpd", 48, "1.0"),
    ("Torus 1.0", lambda: _quadric_1_0("Torus"), "tors", 52, "1.0"),
    ("Disk 1.0", lambda: _quadric_1_0("Disk"), "disk", 36, "1.0"),
    ("Ellipse 1.0", lambda: _quadric_1_0("Ellipse"), "elps", 36, "1.0"),
    ("Cone full", lambda: new("Cone", vMax=0.5), "cone", 64, "full"),
    ("Box default", lambda: _shorter("Box", "default", {}), "box ", 0, "default"),
    ("Point default", lambda: _shorter("Point", "default", {}), "pnt ", 0, "default"),
    ("Torus default", lambda: _shorter("Torus", "default", {}), "tors", 0, "default"),
    ("Box full", lambda: new("Box", origin=(1.0, 2.0, 3.0)), "box ", 48, "full"),
    ("SubdivisionStyle Constant",
     lambda: Node(CATALOGUE["SubdivisionStyle"], {"method": 0, "c1": 30, "c2": 7}), "sbdv", 12, "constant"),
    ("SubdivisionStyle ScreenSpace",
     lambda: Node(CATALOGUE["SubdivisionStyle"], {"method": 2, "c1": 12.5}), "sbdv", 8, "space"),
    ("SubdivisionStyle WorldSpace",
     lambda: Node(CATALOGUE["SubdivisionStyle"], {"method": 1, "c1": 0.25}), "sbdv", 8, "space"),
    ("PointLight floats",
     lambda: Node(CATALOGUE["PointLight"], {"location": (1.0, 2.0, 3.0), "attenuationC0": 1.0, "attenuationC1": 0.5,
                                            "attenuationC2": 0.25, "castsShadows": 1}), "pntl", 28, "floats"),
    ("PointLight enum", lambda: new("PointLight", attenuation=2), "pntl", 20, "enum"),
    ("SpotLight floats",
     lambda: Node(CATALOGUE["SpotLight"], {"location": (0.0, 0.0, 0.0), "orientation": (0.0, 0.0, -1.0), "castsShadows": 0,
                                           "attenuationC0": 0.0, "attenuationC1": 1.0, "attenuationC2": 0.0,
                                           "hotAngle": 0.25, "outerAngle": 0.5, "fallOff": 3}), "spot", 52, "floats"),
    ("ImageClearColor rgb",
     lambda: Node(CATALOGUE["ImageClearColor"], {"color": (0.25, 0.5, 0.75)}, layout="rgb"), "imcc", 12, "rgb"),
    ("ImageClearColor argb", lambda: new("ImageClearColor", color=(1.0, 0.25, 0.5, 0.75)), "imcc", 16, "argb"),
    ("Marker 1.0",
     lambda: _shorter("Marker", "1.0", {"location": (0.0, 0.0, 0.0), "width": 5, "height": 5, "rowBytes": 1, "xOffset": -2,
                                        "yOffset": 3, "image": np.arange(5, dtype=np.uint8)}), "mrkr", 32 + 8, "1.0"),
    ("ImageMask bitorder",
     lambda: Node(CATALOGUE["ImageMask"], {"width": 3, "height": 2, "rowBytes": 1, "bitOrder": 1,
                                           "image": np.array([1, 2], np.uint8)}, layout="bitorder"), "immk", 16 + 4, "bitorder"),
    ("FaceAttributeSetList uns16",
     lambda: Node(CATALOGUE["FaceAttributeSetList"], {"nObjects": 6, "packing": 0, "nIndices": 3,
                                                      "indices": np.array([0, 2, 5], np.uint32)}, layout="uns16"),
     "fasl", 12 + 6, "uns16"),
]


@pytest.mark.parametrize("label, make, tag, size, layout", LAYOUT_CASES, ids=[c[0] for c in LAYOUT_CASES])
@pytest.mark.parametrize("order", ["big", "little"])
def test_layout_survives_binary_round_trip(label, make, tag, size, layout, order):
    node = make()
    doc = Document(version=(1, 6), flags=0, roots=[node])
    data = write_bytes(doc, "binary", order)
    sizes = _object_sizes(data)
    assert sizes == [(tag, size)], f"{label}: wrote {sizes}"
    back = read_bytes(data)
    assert not back.errors
    assert first_difference(doc, back) is None
    (read_node,) = back.roots
    assert read_node.layout == layout
    again = write_bytes(back, "binary", order)
    assert _object_sizes(again) == sizes and again == data


@pytest.mark.parametrize("label, make, tag, size, layout", LAYOUT_CASES, ids=[c[0] for c in LAYOUT_CASES])
def test_layout_survives_text_then_binary(label, make, tag, size, layout):
    """A text file has no sizes, but the values pick the same layout again (except the zero-size form)."""
    doc = Document(version=(1, 6), flags=0, roots=[make()])
    back = read_bytes(write_bytes(doc, "text"))
    assert not back.errors and first_difference(doc, back) is None
    if layout == "uns16":
        return  # set-list index width is a binary matter: text reads it back as Uns32
    assert _object_sizes(write_bytes(back, "binary", "big")) == [(tag, size)]


@pytest.mark.parametrize("kwargs, layout, size", [
    ({}, "space", 8),
    ({"method": 0}, "constant", 12),  # Constant needs Uns32 c1, c2: new() gives that form's defaults
    ({"method": 0, "c1": 30}, "constant", 12),
    ({"method": 1, "c1": 0.5}, "space", 8),
])
def test_new_subdivision_style_picks_a_writable_form(kwargs, layout, size):
    node = new("SubdivisionStyle", **kwargs)
    assert node.layout == layout and all(node.fields[k] == v for k, v in kwargs.items())
    doc = Document(version=(1, 6), flags=0, roots=[node])
    data = write_bytes(doc, "binary")
    assert _object_sizes(data) == [("sbdv", size)]
    for encoding in ("text", "binary"):
        assert first_difference(doc, read_bytes(write_bytes(doc, encoding))) is None

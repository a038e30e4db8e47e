"""Unit tests of the object catalogue as data (format digest §3 and §4).

The catalogue is the single source of truth for both codecs, so these tests check it against the
digest's tables directly: 4cc codes, seed errata (§4.17), enumeration values (§4.16), name look-up
rules, the well-formedness of every layout, and the binary sizes of fixed layouts (computed by
encoding default values with the real binary codec).
"""
from __future__ import annotations

import keyword
import re

import numpy as np
import pytest

from threedmf.io.binary_codec import encode_layout
from threedmf.model import CATALOGUE, Ragged, code_to_tag, fourcc
from threedmf.model.catalogue import RAGGED
from threedmf.model.catalogue_data import ATTRIBUTE_ARRAY_TYPES, CUSTOM_CODES
from threedmf.model.primitives import ENUM_LOOKUP, ENUM_NAMES, ENUMS, FLAG_TABLES, PRIMITIVES

STRUCTURAL = {"3DMetafile", "TableOfContents", "Reference", "Container", "BeginGroup", "EndGroup"}

#: Text name -> 4cc, transcribed from the tables of §4.1-§4.14 (corrected codes of §4.17).
SPEC_TAGS = {
    "3DMetafile": "3DMF", "TableOfContents": "toc ", "Type": "type", "Reference": "rfrn", "Container": "cntr",
    "BeginGroup": "bgng", "EndGroup": "endg", "UnknownText": "uktx", "UnknownBinary": "ukbn",
    "MacintoshPath": "alis", "UnixPath": "unix", "Set": "set ",
    "Group": "grup", "DisplayGroup": "dspg", "OrderedDisplayGroup": "ordg", "IOProxyDisplayGroup": "iopx",
    "LightGroup": "lghg", "InfoGroup": "info", "DisplayGroupState": "dgst", "DisplayGroupBBox": "dgbb",
    "Box": "box ", "Cone": "cone", "Cylinder": "cyln", "Disk": "disk", "Ellipse": "elps", "Ellipsoid": "elpd",
    "Torus": "tors", "Point": "pnt ", "Line": "line", "Triangle": "trng", "Polygon": "plyg", "PolyLine": "plyl",
    "GeneralPolygon": "gpgn", "TriGrid": "trig", "Mesh": "mesh", "TriMesh": "tmsh", "Polyhedron": "plhd",
    "NURBCurve": "nrbc", "NURBPatch": "nrbp", "Marker": "mrkr", "PixmapMarker": "mrkp",
    "Caps": "caps", "GeneralPolygonHint": "gplh", "MeshCorners": "crnr", "MeshEdges": "edge",
    "AttributeArray": "atar", "TrimCurves": "trmc", "NURBCurve2D": "nb2c",
    "SurfaceUV": "sruv", "ShadingUV": "shuv", "Normal": "nrml", "AmbientCoefficient": "camb",
    "DiffuseColor": "kdif", "SpecularColor": "kspc", "SpecularControl": "cspc", "TransparencyColor": "kxpr",
    "SurfaceTangent": "srtn", "HighlightState": "hlst", "Quesa:EmissiveColor": "kemi", "Quesa:Metallic": "kmet",
    "InteractiveCSGId": "csgi",
    "AttributeSet": "attr", "TopCapAttributeSet": "tcas", "BottomCapAttributeSet": "bcas",
    "FaceCapAttributeSet": "fcas", "InteriorCapAttributeSet": "icas", "FaceAttributeSetList": "fasl",
    "VertexAttributeSetList": "vasl", "GeometryAttributeSetList": "gasl",
    "BackfacingStyle": "bckf", "InterpolationStyle": "intp", "FillStyle": "fist", "HighlightStyle": "high",
    "SubdivisionStyle": "sbdv", "OrientationStyle": "ofdr", "ReceiveShadowsStyle": "rcsh",
    "CastShadowsStyle": "cash", "PickIDStyle": "pkid", "PickPartsStyle": "pkpt", "AntiAliasStyle": "anti",
    "FogStyle": "fogg", "LineWidthStyle": "lnwd", "DepthRangeStyle": "dpra", "WriteSwitchStyle": "wrsw",
    "Translate": "trns", "Scale": "scal", "Matrix": "mtrx", "Rotate": "rott", "RotateAboutPoint": "rtap",
    "RotateAboutAxis": "rtaa", "Quaternion": "qtrn", "Reset": "rset", "ShaderTransform": "sdxf",
    "ShaderUVTransform": "sduv", "Quesa:Transform:Camera:Rasterize": "rast",
    "LightData": "lght", "AmbientLight": "ambn", "DirectionalLight": "drct", "PointLight": "pntl", "SpotLight": "spot",
    "CameraPlacement": "cmpl", "CameraRange": "cmrg", "CameraViewPort": "cmvp", "OrthographicCamera": "orth",
    "ViewPlaneCamera": "vwpl", "ViewAngleAspectCamera": "vana", "AllSeeingCamera": "alse",
    "Shader": "shdr", "TextureShader": "txsu", "PixmapTexture": "txpm", "MipmapTexture": "txmm",
    "CompressedPixmapTexture": "txcp", "PhongIllumination": "phil", "LambertIllumination": "lmil",
    "NULLIllumination": "nuil", "NondirectionalIllumination": "ndil",
    "WireFrame": "wrfr", "InteractiveRenderer": "ctwn", "GenericRenderer": "gnrr", "ZBuffer": "zbuf",
    "ViewHints": "vwhn", "ImageDimensions": "imdm", "ImageMask": "immk", "ImageClearColor": "imcc",
    "CString": "strc", "Unicode": "uncd",
}

CODED = [t for t in CATALOGUE if not t.custom and not t.structural]


# ------------------------------------------------------------------------------------------------
# codes

@pytest.mark.parametrize("t", CODED, ids=lambda t: t.name)
def test_code_is_the_big_endian_value_of_its_four_characters(t):
    assert t.code is not None, f"{t.name} has no code"
    tag = t.tag
    assert len(tag) == 4 and all(0x20 <= ord(c) < 0x7F for c in tag), f"{t.name}: code {t.code:#x} is not a printable 4cc"
    assert t.code == int.from_bytes(tag.encode("ascii"), "big")
    assert f"{t.code:08X}" == tag.encode("ascii").hex().upper()
    assert fourcc(tag) == t.code and code_to_tag(t.code) == tag


def test_codes_are_unique_including_alternative_codes():
    seen: dict[int, str] = {}
    for t in CATALOGUE:
        for code in ((t.code,) if t.code is not None else ()) + t.alt_codes:
            assert code not in seen, f"{code_to_tag(code)!r} used by {seen[code]} and {t.name}"
            seen[code] = t.name
    for code, name in seen.items():
        assert CATALOGUE.lookup_code(code).name == name


def test_codes_match_the_digest_tables():
    wrong = {name: (CATALOGUE[name].tag, tag) for name, tag in SPEC_TAGS.items() if CATALOGUE[name].tag != tag}
    assert not wrong, f"catalogue tag != digest tag: {wrong}"
    undocumented = [t.name for t in CATALOGUE if not t.custom and t.name not in SPEC_TAGS]
    assert not undocumented


def test_custom_types_have_no_4cc_and_conventional_codes_are_negative():
    customs = [t for t in CATALOGUE if t.custom]
    assert {t.name for t in customs} >= {"Apple Computer, Inc.:NameElement", "Apple Computer, Inc.:URLElement"}
    for t in customs:
        assert t.code is None and not t.alt_codes
    for name, code in CUSTOM_CODES.items():
        assert CATALOGUE[name].custom and code < 0
    assert CUSTOM_CODES["Apple Computer, Inc.:NameElement"] == 0xF0656E61 - (1 << 32) == -261788063
    assert len(set(CUSTOM_CODES.values())) == len(CUSTOM_CODES)


@pytest.mark.parametrize("name, code", [
    ("SubdivisionStyle", 0x73626476),
    ("DisplayGroup", 0x64737067),
    ("OrderedDisplayGroup", 0x6F726467),
    ("LightGroup", 0x6C676867),
    ("IOProxyDisplayGroup", 0x696F7078),
])
def test_seed_erratum_codes_are_the_corrected_ones(name, code):
    assert CATALOGUE[name].code == code
    assert CATALOGUE.lookup_code(code) is CATALOGUE[name]


@pytest.mark.parametrize("wrong", [0x7364636C, 0x6C697374, 0x6F72646C, 0x676C6768, 0x70727879])
def test_seed_erratum_wrong_codes_are_not_used(wrong):
    assert CATALOGUE.lookup_code(wrong) is None


@pytest.mark.parametrize("name, tags, written", [
    ("OrientationStyle", ("ofdr", "ornt"), "ofdr"),
    ("LightData", ("lght", "lida"), "lght"),
])
def test_types_with_two_codes_read_both(name, tags, written):
    t = CATALOGUE[name]
    for tag in tags:
        assert CATALOGUE.lookup_code(fourcc(tag)) is t
    assert t.tag == written


def test_lookup_code_accepts_signed_and_unsigned_spellings():
    box = CATALOGUE["Box"]
    assert CATALOGUE.lookup_code(box.code) is box
    assert CATALOGUE.lookup_code(fourcc("zzzz")) is None


# ------------------------------------------------------------------------------------------------
# enumerations (§4.16) and the seed errata about them (§4.17)

def test_pickparts_are_bit_flags_with_vertex_4():
    assert ENUMS["PickParts"] == {"Object": 0, "Face": 1, "Edge": 2, "Vertex": 4}
    assert "PickParts" in FLAG_TABLES
    assert CATALOGUE["PickPartsStyle"].all_fields["parts"].enum == "PickParts"


def test_caps_top_1_bottom_2():
    assert ENUMS["Caps"]["Top"] == 1 and ENUMS["Caps"]["Bottom"] == 2
    assert ENUMS["Caps"]["None"] == 0 and ENUMS["Caps"]["Interior"] == 4
    assert "Caps" in FLAG_TABLES


@pytest.mark.parametrize("table, expected", [
    ("Boolean", {"False": 0, "True": 1}),
    ("Switch", {"Off": 0, "On": 1}),
    ("MetafileFlags", {"Normal": 0, "Stream": 1, "Database": 2}),
    ("Endian", {"BigEndian": 0, "LittleEndian": 1}),
    ("Packing", {"Include": 0, "Exclude": 1}),
    ("PixelType", {"RGB32": 0, "ARGB32": 1, "RGB16": 2, "ARGB16": 3, "RGB16_565": 4, "RGB24": 5}),
    ("Axis", {"X": 0, "Y": 1, "Z": 2}),
    ("Backfacing", {"Both": 0, "Culled": 1, "Flipped": 2, "CullFront": 3}),
    ("Interpolation", {"None": 0, "Vertex": 1, "Pixel": 2}),
    ("Fill", {"Filled": 0, "Edges": 1, "Points": 2, "Empty": 3}),
    ("Orientation", {"CounterClockwise": 0, "Clockwise": 1}),
    ("SubdivisionMethod", {"Constant": 0, "WorldSpace": 1, "ScreenSpace": 2}),
    ("DisplayGroupState", {"None": 0, "Inline": 1, "IsInline": 1, "DoNotDraw": 2, "NoBoundingBox": 4,
                           "NoBoundingSphere": 8, "DoNotPick": 16, "DoNotBound": 32}),
    ("GeneralPolygonHint", {"Complex": 0, "Concave": 1, "Convex": 2}),
    ("ShaderBoundary", {"Wrap": 0, "Clamp": 1, "Mirror": 2}),
    ("FallOff", {"None": 0, "Linear": 1, "Exponential": 2, "Cosine": 3, "SmoothCubic": 4}),
    ("Attenuation", {"None": 0, "InverseDistance": 1, "InverseDistanceSquared": 2}),
    ("FogMode", {"Linear": 0, "Exponential": 1, "ExponentialSquared": 2, "Alpha": 3}),
    ("AntiAliasMode", {"Edges": 1, "Filled": 2, "FullScreen": 4}),
    ("WriteSwitch", {"Depth": 1, "Color": 2}),
    ("PolyhedronEdge", {"None": 0, "Edge01": 1, "Edge12": 2, "Edge20": 4}),
])
def test_enum_values_match_the_digest(table, expected):
    for keyword_, value in expected.items():
        assert ENUMS[table].get(keyword_) == value, f"{table}.{keyword_}"
        assert ENUM_LOOKUP[table][keyword_.lower()] == value


def test_is_inline_keyword_is_accepted_and_inline_is_written():
    assert ENUM_LOOKUP["DisplayGroupState"]["isinline"] == 1
    assert ENUM_LOOKUP["DisplayGroupState"]["inline"] == 1
    assert ENUM_NAMES["DisplayGroupState"][1] == "Inline"


def test_is_inline_keyword_reads_from_text():
    from threedmf.io import read_bytes

    doc = read_bytes(b"3DMetafile ( 1 6 Normal tableofcontents0> )\n"
                     b"BeginGroup ( DisplayGroup ( ) DisplayGroupState ( IsInline | DoNotPick ) )\nEndGroup ( )\n")
    assert not doc.errors
    (group,) = doc.roots
    assert group.type_name == "DisplayGroup"
    assert group.children[0].fields["traversal"] == 1 | 16


def test_flag_values_are_powers_of_two():
    for table in FLAG_TABLES:
        for keyword_, value in ENUMS[table].items():
            assert value == 0 or value & (value - 1) == 0, f"{table}.{keyword_} = {value}"


def test_canonical_enum_keywords_are_first_spellings():
    assert ENUM_NAMES["Boolean"][1] == "True" and ENUM_NAMES["Switch"][1] == "On"
    assert ENUM_NAMES["ShaderBoundary"][2] == "Mirror"


# ------------------------------------------------------------------------------------------------
# name look-up

@pytest.mark.parametrize("text, name", [
    ("Box", "Box"), ("box", "Box"), ("BOX", "Box"), ("bOx", "Box"),
    ("Light", "LightData"), ("light", "LightData"), ("LightData", "LightData"), ("LIGHTDATA", "LightData"),
    ("ShaderData", "Shader"), ("shaderdata", "Shader"), ("Shader", "Shader"),
    ("Apple Computer, Inc.:NameElement", "Apple Computer, Inc.:NameElement"),
    ("apple computer, inc.:nameelement", "Apple Computer, Inc.:NameElement"),
    ("Apple  Computer,   Inc.:NameElement", "Apple Computer, Inc.:NameElement"),
    ("NameElement", "Apple Computer, Inc.:NameElement"),
    ("Apple Computer, Inc.:URLElement", "Apple Computer, Inc.:URLElement"),
    ("Display Group", "DisplayGroup"), ("displaygroup", "DisplayGroup"),
    ("Cylindner", "Cylinder"), ("ReceiveShadows", "ReceiveShadowsStyle"),
    ("RotateTransform", "Rotate"), ("ScaleTransform", "Scale"), ("TranslateTransform", "Translate"),
    ("MatrixTransform", "Matrix"), ("QuaternionTransform", "Quaternion"),
    ("EmissiveColor", "Quesa:EmissiveColor"), ("Quesa:Metallic", "Quesa:Metallic"),
    ("Quesa:Transform:Camera:Rasterize", "Quesa:Transform:Camera:Rasterize"),
])
def test_lookup_name_is_case_insensitive_and_knows_aliases(text, name):
    t = CATALOGUE.lookup_name(text)
    assert t is not None, text
    assert t.name == name


def test_lookup_name_owner_prefix_only_for_custom_types():
    assert CATALOGUE.lookup_name("Some Vendor:NameElement").name == "Apple Computer, Inc.:NameElement"
    assert CATALOGUE.lookup_name("Some Vendor:Box") is None  # a standard type never has an owner prefix
    assert CATALOGUE.lookup_name("NoSuchType") is None


def test_every_type_is_found_by_its_name_in_any_case():
    for t in CATALOGUE:
        for spelling in (t.name, t.name.lower(), t.name.upper(), *t.aliases):
            assert CATALOGUE.lookup_name(spelling) is t, spelling


# ------------------------------------------------------------------------------------------------
# layouts as data

_PARENT_SIZED = {"attrvalues"}  # AttributeArray values: sized by the parent TriMesh, not by a field


def _names_in(expr: str) -> set[str]:
    return {w for w in re.findall(r"[A-Za-z_]\w*", expr) if not keyword.iskeyword(w)}


@pytest.mark.parametrize("t", [t for t in CATALOGUE if t.layouts], ids=lambda t: t.name)
def test_count_expressions_name_only_earlier_fields(t):
    for layout in t.layouts:
        names = [f.name for f in layout.fields]
        assert len(set(names)) == len(names), f"{t.name}/{layout.name}: duplicate field names"
        for i, f in enumerate(layout.fields):
            earlier = set(names[:i])
            if f.count is not None and f.primitive.scalar not in _PARENT_SIZED:
                assert re.fullmatch(r"[\w+*()\-]+", f.count), f"{t.name}.{f.name}: odd count {f.count!r}"
                unknown = _names_in(f.count) - earlier
                assert not unknown, f"{t.name}/{layout.name}.{f.name}[{f.count}] names later/unknown {unknown}"
                for n in _names_in(f.count):
                    assert layout.fields[names.index(n)].primitive.semantic == "int", f"{t.name}.{n} counts but is not an int"
            for n in f.width_from:
                assert n in earlier, f"{t.name}/{layout.name}.{f.name} width from {n}, not an earlier field"
            if f.ragged is not None:
                assert f.ragged in RAGGED and f.primitive.scalar == "ragged"
            if f.enum is not None:
                assert f.enum in ENUMS
        if layout.when is not None:
            assert _names_in(layout.when) <= set(names), f"{t.name}/{layout.name}: when {layout.when!r}"


def test_attribute_values_field_is_the_only_parent_sized_one():
    found = [(t.name, f.name) for t in CATALOGUE for lay in t.layouts for f in lay.fields if f.primitive.scalar in _PARENT_SIZED]
    assert found == [("AttributeArray", "values")]


@pytest.mark.parametrize("t", [t for t in CATALOGUE if t.layouts], ids=lambda t: t.name)
def test_count_expressions_evaluate_on_defaults(t):
    for layout in t.layouts:
        values = {f.name: 2 for f in layout.fields if f.primitive.semantic == "int" and not f.is_array}
        for f in layout.fields:
            if f.count is not None and f.primitive.scalar not in _PARENT_SIZED:
                assert isinstance(f.count_of(values), int)


def test_every_primitive_named_by_a_field_exists():
    for t in CATALOGUE:
        for lay in t.layouts:
            for f in lay.fields:
                assert f.type in PRIMITIVES


def test_layout_names_are_unique_per_type():
    for t in CATALOGUE:
        names = [lay.name for lay in t.layouts]
        assert len(set(names)) == len(names), t.name


def test_defaults_cover_the_preferred_layout():
    for t in CATALOGUE:
        if t.layouts:
            assert set(t.defaults()) == set(t.preferred_layout.field_names), t.name


@pytest.mark.parametrize("name", ["Box", "Cone", "Cylinder", "Disk", "Ellipse", "Ellipsoid", "Torus", "Point"])
def test_zero_size_default_layouts_exist_and_come_last(name):
    t = CATALOGUE[name]
    default = t.layout("default")
    assert default is not None and default.fields == ()
    assert t.layouts[-1] is default, "the zero-size form must be the last one a reader tries"
    assert t.preferred_layout.fields, "a new object is written in a full form"
    assert encode_layout(default, t.defaults(), ">") == []


def test_types_with_a_default_form_are_exactly_the_documented_ones():
    with_default = {t.name for t in CATALOGUE if t.layout("default") is not None}
    assert with_default == {"Box", "Cone", "Cylinder", "Disk", "Ellipse", "Ellipsoid", "Torus", "Point"}


@pytest.mark.parametrize("name, expected", [
    ("Box", {"orientation": (1.0, 0.0, 0.0), "majorAxis": (0.0, 1.0, 0.0), "minorAxis": (0.0, 0.0, 1.0), "origin": (0.0, 0.0, 0.0)}),
    ("Cone", {"orientation": (1.0, 0.0, 0.0), "majorRadius": (0.0, 1.0, 0.0), "minorRadius": (0.0, 0.0, 1.0),
              "uMin": 0.0, "uMax": 1.0, "vMin": 0.0, "vMax": 1.0}),
    ("Disk", {"majorRadius": (1.0, 0.0, 0.0), "minorRadius": (0.0, 1.0, 0.0), "origin": (0.0, 0.0, 0.0)}),
    ("Torus", {"ratio": 1.0}),
    ("Point", {"point": (0.0, 0.0, 0.0)}),
    ("LightData", {"isOn": 1, "brightness": 1.0, "color": (1.0, 1.0, 1.0)}),
    ("CameraPlacement", {"location": (0.0, 0.0, 1.0), "pointOfInterest": (0.0, 0.0, 0.0), "upVector": (0.0, 1.0, 0.0)}),
    ("CameraViewPort", {"origin": (-1.0, 1.0), "width": 2.0, "height": 2.0}),
    ("SubdivisionStyle", {"method": 2, "c1": 20.0}),
    ("SpecularColor", {"specularColor": (0.5, 0.5, 0.5)}),
    ("SpecularControl", {"specularControl": 4.0}),
    ("AmbientCoefficient", {"ambientCoefficient": 1.0}),
    ("TransparencyColor", {"transparency": (1.0, 1.0, 1.0)}),
    ("WriteSwitchStyle", {"mask": 3}),
    ("Caps", {"caps": 0}),
    ("DisplayGroupState", {"traversal": 0}),
    ("Shader", {"uBoundary": 0, "vBoundary": 0}),
    ("ShaderUVTransform", {"matrix": (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)}),
    ("ImageClearColor", {"color": (1.0, 0.0, 0.0, 0.0)}),
])
def test_documented_defaults(name, expected):
    defaults = CATALOGUE[name].defaults()
    for field, value in expected.items():
        assert defaults[field] == value, f"{name}.{field}"


def test_attribute_array_type_table():
    assert {k: v[1] for k, v in ATTRIBUTE_ARRAY_TYPES.items()} == {
        1: 2, 2: 2, 3: 3, 4: 1, 5: 3, 6: 3, 7: 1, 8: 3, 9: 6, 10: 1, 11: 0, 12: 3, 13: 1}
    for _, (name, _) in ATTRIBUTE_ARRAY_TYPES.items():
        assert CATALOGUE.lookup_name(name) is not None


# ------------------------------------------------------------------------------------------------
# binary sizes (§4), computed with the binary codec

def _size(_type: str, _layout: str | None = None, **overrides) -> int:
    """Binary data size of an object of type ``_type`` in ``_layout``: defaults, some fields overridden."""
    from threedmf.model.catalogue import default_value

    t = CATALOGUE[_type]
    lay = t.layout(_layout) if _layout else t.preferred_layout
    assert lay is not None, f"{_type} has no layout {_layout!r}"
    values = {f.name: default_value(f) for f in lay.fields}
    for f in lay.fields:  # fixed-count arrays (Line, Triangle) need their elements
        if f.count is not None and f.count.isdigit():
            values[f.name] = np.zeros((int(f.count), f.primitive.components), np.dtype(f.primitive.scalar))
    values.update(overrides)
    return sum(len(p) for p in encode_layout(lay, values, ">"))


FIXED_SIZES = [
    ("Box", "full", 48), ("Box", "default", 0),
    ("Cone", "full", 64), ("Cone", "1.0", 48), ("Cone", "default", 0),
    ("Cylinder", "full", 64), ("Cylinder", "1.0", 48), ("Cylinder", "default", 0),
    ("Ellipsoid", "full", 64), ("Ellipsoid", "1.0", 48), ("Ellipsoid", "default", 0),
    ("Torus", "full", 68), ("Torus", "1.0", 52), ("Torus", "default", 0),
    ("Disk", "full", 52), ("Disk", "1.0", 36), ("Disk", "default", 0),
    ("Ellipse", "full", 44), ("Ellipse", "1.0", 36), ("Ellipse", "default", 0),
    ("Point", "full", 12), ("Point", "default", 0),
    ("Line", None, 24), ("Triangle", None, 36),
    ("PointLight", "enum", 20), ("PointLight", "floats", 28),
    ("SpotLight", "enum", 44), ("SpotLight", "floats", 52),
    ("DirectionalLight", None, 16), ("AmbientLight", None, 0), ("LightData", None, 20),
    ("ImageClearColor", "argb", 16), ("ImageClearColor", "rgb", 12), ("ImageDimensions", None, 8),
    ("CameraPlacement", None, 36), ("CameraRange", None, 8), ("CameraViewPort", None, 16),
    ("OrthographicCamera", None, 16), ("ViewPlaneCamera", None, 20), ("ViewAngleAspectCamera", None, 8),
    ("FogStyle", None, 36), ("AntiAliasStyle", None, 12),
    ("SubdivisionStyle", "constant", 12), ("SubdivisionStyle", "space", 8),
    ("BackfacingStyle", None, 4), ("InterpolationStyle", None, 4), ("FillStyle", None, 4), ("OrientationStyle", None, 4),
    ("ReceiveShadowsStyle", None, 4), ("CastShadowsStyle", None, 4), ("PickIDStyle", None, 4),
    ("PickPartsStyle", None, 4), ("LineWidthStyle", None, 4), ("DepthRangeStyle", None, 8), ("WriteSwitchStyle", None, 4),
    ("HighlightStyle", None, 0),
    ("Translate", None, 12), ("Scale", None, 12), ("Matrix", None, 64), ("Rotate", None, 8), ("RotateAboutPoint", None, 20),
    ("RotateAboutAxis", None, 28), ("Quaternion", None, 16), ("Reset", None, 0), ("ShaderTransform", None, 64),
    ("ShaderUVTransform", None, 36),
    ("Shader", None, 8), ("TextureShader", None, 0),
    ("SurfaceUV", None, 8), ("ShadingUV", None, 8), ("Normal", None, 12), ("AmbientCoefficient", None, 4),
    ("DiffuseColor", None, 12), ("SpecularColor", None, 12), ("SpecularControl", None, 4), ("TransparencyColor", None, 12),
    ("SurfaceTangent", None, 24), ("HighlightState", None, 4), ("Quesa:EmissiveColor", None, 12),
    ("Quesa:Metallic", None, 4), ("InteractiveCSGId", None, 4),
    ("Caps", None, 4), ("GeneralPolygonHint", None, 4), ("TrimCurves", None, 0),
    ("DisplayGroupState", None, 4), ("DisplayGroupBBox", None, 24), ("Reference", None, 4), ("EndGroup", None, 0),
    ("3DMetafile", None, 16), ("TableOfContents", None, 28),
    ("AttributeSet", None, 0), ("DisplayGroup", None, 0), ("ViewHints", None, 0), ("Quesa:AlphaTestElement", None, 4),
]


@pytest.mark.parametrize("name, layout, size", FIXED_SIZES, ids=[f"{n}-{lay or 'only'}-{s}" for n, lay, s in FIXED_SIZES])
def test_fixed_layout_binary_sizes(name, layout, size):
    assert _size(name, layout) == size


def _pad(n: int) -> int:
    return (n + 3) & ~3


def _u8(n: int) -> np.ndarray:
    return np.arange(n, dtype=np.uint8)


def _pts(n: int, k: int = 3) -> np.ndarray:
    return np.zeros((n, k), np.float32)


@pytest.mark.parametrize("n", [0, 1, 3, 5])
def test_variable_layout_sizes(n):
    # §4.3: Polygon / PolyLine 4 + 12n
    assert _size("Polygon", nVertices=n, vertices=_pts(n)) == 4 + 12 * n
    assert _size("PolyLine", nVertices=n, vertices=_pts(n)) == 4 + 12 * n
    # §4.6: set lists 12 + 4·nIndices (the seed's "16 + ..." is wrong, §4.17)
    for name in ("FaceAttributeSetList", "VertexAttributeSetList", "GeometryAttributeSetList"):
        assert _size(name, nObjects=8, nIndices=n, indices=np.arange(n, dtype=np.uint32)) == 12 + 4 * n
    # §4.4: MeshEdges 4 + 8n
    assert _size("MeshEdges", nEdges=n, edges=np.zeros((n, 2), np.uint32)) == 4 + 8 * n
    # §4.14: TriangleStripElement 4 + 4n; Unicode 4 + pad(n)
    assert _size("Quesa:TriangleStripElement", count=n, indices=np.zeros(n, np.uint32)) == 4 + 4 * n
    assert _size("Unicode", length=n, data=_u8(n)) == 4 + _pad(n)
    # §4.1: UnknownBinary 12 + pad(objectSize)
    assert _size("UnknownBinary", objectSize=n, objectData=_u8(n)) == 12 + _pad(n)


@pytest.mark.parametrize("rb, h", [(0, 0), (1, 5), (3, 3), (4, 2), (7, 1)])
def test_image_layout_sizes(rb, h):
    img = _u8(rb * h)
    assert _size("PixmapTexture", rowBytes=rb, height=h, image=img) == 28 + _pad(rb * h)
    assert _size("MipmapTexture", rowBytes=rb, height=h, image=img) == 32 + _pad(rb * h)
    assert _size("Marker", "full", rowBytes=rb, height=h, image=img) == 36 + _pad(rb * h)
    assert _size("Marker", "1.0", rowBytes=rb, height=h, image=img) == 32 + _pad(rb * h)
    assert _size("PixmapMarker", rowBytes=rb, height=h, image=img) == 48 + _pad(rb * h)
    assert _size("ImageMask", "1.0", rowBytes=rb, height=h, image=img) == 12 + _pad(rb * h)
    assert _size("ImageMask", "bitorder", rowBytes=rb, height=h, image=img) == 16 + _pad(rb * h)


def test_real_marker_size_from_the_digest():
    # §4.3.5: a 5x5 marker with rowBytes 1 has size 44 = 36 + pad(5)
    assert _size("Marker", "full", width=5, height=5, rowBytes=1, image=_u8(5)) == 44


@pytest.mark.parametrize("text, size", [(b"", 4), (b"abc", 4), (b"abcd", 8), (b"abcdefg", 8), (b"abcdefgh", 12)])
def test_string_padding(text, size):
    # §3.4: len + 1 rounded up to 4
    assert _size("CString", string=text) == size
    assert _size("Type", typeID=-1, name=text) == 4 + size
    assert _size("Apple Computer, Inc.:URLElement", url=text, options=0) == size + 4


@pytest.mark.parametrize("order, n", [(2, 2), (3, 4), (4, 7)])
def test_nurb_sizes(order, n):
    pts4, pts3 = _pts(n, 4), _pts(n, 3)
    knots = np.zeros(order + n, np.float32)
    assert _size("NURBCurve", order=order, nPoints=n, points=pts4, knots=knots) == 8 + 16 * n + 4 * (order + n)
    assert _size("NURBCurve2D", order=order, nPoints=n, points=pts3, knots=knots) == 8 + 12 * n + 4 * (order + n)
    rows, cols, uo, vo = n, n + 1, order, order + 1
    size = _size("NURBPatch", uOrder=uo, vOrder=vo, numRows=rows, numColumns=cols, points=_pts(rows * cols, 4),
                 uKnots=np.zeros(uo + cols, np.float32), vKnots=np.zeros(vo + rows, np.float32))
    assert size == 16 + 16 * rows * cols + 4 * (uo + cols + vo + rows)


def test_trigrid_and_polyhedron_sizes():
    assert _size("TriGrid", numRows=2, numColumns=3, vertices=_pts(6)) == 8 + 12 * 6
    v, e, t = 4, 6, 4
    assert _size("Polyhedron", numVertices=v, numEdges=e, numTriangles=t, vertices=_pts(v),
                 edges=np.zeros((e, 4), np.uint32), triangles=np.zeros((t, 4), np.uint32)) == 12 + 12 * v + 16 * e + 16 * t


def test_ragged_layout_sizes():
    # GeneralPolygon: 4 + Σ(4 + 12·nᵢ)
    contours = Ragged(np.array([3, 4], np.int64), np.zeros((7, 3), np.float32))
    assert _size("GeneralPolygon", nContours=2, contours=contours) == 4 + (4 + 36) + (4 + 48)
    # Mesh: 4 + 12V + 8 + Σ(4 + 4·|countᵢ|), a hole contour has a negative count
    faces = Ragged(np.array([4, -3, 3], np.int64), np.arange(10, dtype=np.uint32) % 5)
    assert _size("Mesh", nVertices=5, vertices=_pts(5), nFaces=2, nContours=1, faces=faces) == \
        4 + 60 + 8 + (4 + 16) + (4 + 12) + (4 + 12)
    # MeshCorners: 4 + Σ(8 + 4·nFacesᵢ)
    corners = Ragged(np.array([1, 2], np.int64), np.array([0, 0, 1], np.uint32), {"vertexIndex": np.array([3, 4], np.uint32)})
    assert _size("MeshCorners", nCorners=2, corners=corners) == 4 + (8 + 4) + (8 + 8)


@pytest.mark.parametrize("points, triangles, pw, tw", [(3, 1, 1, 1), (255, 2, 1, 1), (256, 3, 2, 1), (70000, 300, 4, 2)])
def test_trimesh_size_is_unpadded_with_variable_index_widths(points, triangles, pw, tw):
    # §4.3.2: 24 + 3·T·pw + E·2·(pw + tw) + 12·P + 28, not padded
    edges = 2
    size = _size("TriMesh", numTriangles=triangles, numEdges=edges, numPoints=points,
                 triangles=np.zeros((triangles, 3), np.uint32), edges=np.zeros((edges, 4), np.uint32),
                 points=_pts(points), bBoxMin=(0.0, 0.0, 0.0), bBoxMax=(0.0, 0.0, 0.0), bBoxEmpty=0)
    assert size == 24 + 3 * triangles * pw + edges * 2 * (pw + tw) + 12 * points + 28


def test_attribute_array_size_is_20_plus_values():
    from threedmf.model import Node

    tm = Node(CATALOGUE["TriMesh"], {"numTriangles": 1, "numEdges": 0, "numPoints": 4})
    lay = CATALOGUE["AttributeArray"].layouts[0]
    values = {"attributeType": 1, "reserved": 0, "positionOfArray": 2, "positionInArray": 0, "useArrayFlag": 0,
              "values": np.zeros((4, 2), np.float32)}
    assert sum(len(p) for p in encode_layout(lay, values, ">", tm)) == 20 + 4 * 2 * 4
    values.update(useArrayFlag=1, useArray=np.ones(4, np.uint8))  # unpadded use array
    assert sum(len(p) for p in encode_layout(lay, values, ">", tm)) == 20 + 4 * 2 * 4 + 4  # 4 use bytes
    values.update(positionOfArray=0, values=np.zeros((1, 2), np.float32), useArray=np.ones(1, np.uint8))
    assert sum(len(p) for p in encode_layout(lay, values, ">", tm)) == 20 + 8 + 1


# ------------------------------------------------------------------------------------------------
# the editing rule book (§1.4, §1.5, §4.2, §4.6, §4.13, §4.14) and derived fields

def test_every_type_has_a_known_placement_and_file_structure_is_never_placed():
    from threedmf.model.catalogue import PLACEMENTS

    assert {t.placement for t in CATALOGUE} <= set(PLACEMENTS)
    structure = {t.name for t in CATALOGUE if t.placement == "structure"}
    assert STRUCTURAL | {"Type", "MacintoshPath", "UnixPath"} == structure
    assert {t.name for t in CATALOGUE if t.placement == "verbatim"} == {"UnknownText", "UnknownBinary"}


def test_group_kinds_declare_their_members_from_the_digest():
    members = {t.name: set(t.members) for t in CATALOGUE if t.category == "group"}
    assert members["Group"] == {"*"}
    assert members["LightGroup"] == {"light"} and members["InfoGroup"] == {"string"}
    drawables = {"geometry", "group", "transform", "style", "shader", "AttributeSet"}
    for kind in ("DisplayGroup", "OrderedDisplayGroup", "IOProxyDisplayGroup"):
        assert drawables <= members[kind]
    assert all(t.members_text for t in CATALOGUE if t.category == "group")
    assert not [t.name for t in CATALOGUE if t.members and t.category != "group"]


def test_attached_types_are_listed_as_someones_child():
    listed = {name for t in CATALOGUE for name in t.children}
    attached = {t.name for t in CATALOGUE if t.placement == "attached"}
    assert attached <= listed, attached - listed
    assert {"Caps", "MeshCorners", "MeshEdges", "DisplayGroupState", "DisplayGroupBBox", "LightData", "CameraPlacement",
            "Shader", "DiffuseColor", "TopCapAttributeSet", "FaceAttributeSetList", "ShaderTransform"} <= attached
    assert all("AttributeSet" in t.children for t in CATALOGUE if t.category == "geometry"), "§4.6: on any geometry"


def test_a_misspelt_rule_is_refused_when_the_catalogue_is_built():
    from threedmf.model.catalogue import Catalogue, ObjectType

    with pytest.raises(ValueError, match="child 'Bxo'"):
        Catalogue([ObjectType("A", None, "geometry", children=("Bxo",))])
    with pytest.raises(ValueError, match="member kind"):
        Catalogue([ObjectType("G", None, "group", members=("lihgt",))])
    with pytest.raises(ValueError, match="placement"):
        Catalogue([ObjectType("A", None, "geometry", placement="floating")])


def test_the_trimesh_box_is_declared_derived_from_its_points():
    t = CATALOGUE["TriMesh"]
    assert [(b.points, b.min, b.max, b.empty) for b in t.boxes] == [("points", "bBoxMin", "bBoxMax", "bBoxEmpty")]
    assert {t.derived[n] for n in ("bBoxMin", "bBoxMax", "bBoxEmpty", "numPoints")} == {"points"}
    assert t.defaults()["bBoxEmpty"] == 1, "a new TriMesh has no points: its box is marked empty"
    assert [x.name for x in CATALOGUE if x.boxes] == ["TriMesh"]

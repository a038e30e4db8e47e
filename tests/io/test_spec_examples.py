"""Hand-written examples from the format digest, one group per object category and per rule."""
from __future__ import annotations

import struct

import numpy as np
import pytest

from threedmf.io import read_bytes, write_bytes
from threedmf.model import CATALOGUE, Document, Node, Ref, ThreeDMFError, first_difference, fourcc, new


def text(body: str, header: str = "3DMetafile ( 1 6 Normal tableofcontents0> )\n") -> Document:
    return read_bytes((header + body).encode("latin-1"))


def only(doc: Document) -> Node:
    assert len(doc.roots) == 1, doc.roots
    return doc.roots[0]


def obj(tag: str, body: bytes, bo: str = ">") -> bytes:
    return struct.pack(bo + "II", fourcc(tag), len(body)) + body


def binary(*objects: bytes, flags: int = 0, toc: int = 0, bo: str = ">", version=(1, 6)) -> bytes:
    head = struct.pack(bo + "II", fourcc("3DMF"), 16) + struct.pack(bo + "HHIQ", version[0], version[1], flags, toc)
    return head + b"".join(objects)


def no_errors(doc: Document) -> Document:
    assert not [f for f in doc.findings if f.severity == "error"], doc.findings
    return doc


# ---- geometry ------------------------------------------------------------------------------------

def test_zero_data_box_is_the_default_box_and_stays_zero_size():
    box = only(text("Box ( )"))
    assert box.type_name == "Box" and box.layout == "default"
    assert box["orientation"] == (1.0, 0.0, 0.0) and box["minorAxis"] == (0.0, 0.0, 1.0)
    data = write_bytes(text("Box ( )"))
    assert data[24:32] == struct.pack(">II", fourcc("box "), 0)


def test_quadric_layout_is_chosen_by_size():
    cone10 = struct.pack(">12f", 0, 1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0)
    doc = no_errors(read_bytes(binary(obj("cone", cone10), version=(1, 0))))
    cone = only(doc)
    assert cone.layout == "1.0" and cone["vMax"] == 1.0 and cone["orientation"] == (0.0, 1.0, 0.0)
    assert write_bytes(doc)[28:32] == struct.pack(">I", 48), "an unmodified 1.0 cone stays 48 bytes"
    cone["uMax"] = 0.5
    assert write_bytes(doc)[28:32] == struct.pack(">I", 64), "a partial cone needs the 1.5 form"
    assert only(text("Cone ( 0 1 0  1 0 0  0 0 1  0 0 0 )")).layout == "1.0", "text: layout from the value count"


def test_triangle_polygon_polyline():
    doc = no_errors(text("Triangle ( -1 -0.5 -0.25  0 0 0  -0.5 1.5 0.45 )\n"
                         "Polygon ( 4  0 0 0  1 0 0  1 1 0  0 1 0 )\nPolyLine ( 2  0 0 0  1 1 1 )"))
    tri, poly, line = doc.roots
    np.testing.assert_array_equal(tri["vertices"], np.array([[-1, -0.5, -0.25], [0, 0, 0], [-0.5, 1.5, 0.45]], np.float32))
    assert poly["nVertices"] == 4 and poly["vertices"].shape == (4, 3)
    assert line["vertices"].dtype == np.float32


def test_mesh_faces_with_a_hole_contour():
    mesh = only(no_errors(text("Mesh ( 8  0 0 0 4 0 0 4 4 0 0 4 0  1 1 0 3 1 0 3 3 0 1 3 0  1 1  4 0 1 2 3  -4 4 5 6 7 )")))
    faces = mesh["faces"]
    assert list(faces.counts) == [4, -4], "the negative count is a hole of the face before it"
    assert list(faces.record(1)) == [4, 5, 6, 7]
    assert mesh["nFaces"] == 1 and mesh["nContours"] == 1


def test_general_polygon_contours_and_hint():
    gp = only(no_errors(text("Container ( GeneralPolygon ( 2  3  0 0 0 1 0 0 0 1 0  3  0 0 1 1 0 1 0 1 1 ) GeneralPolygonHint ( Concave ) )")))
    assert list(gp["contours"].counts) == [3, 3]
    assert gp.children[0]["shapeHint"] == 1


def test_trimesh_uses_one_byte_indices_and_is_unpadded():
    doc = no_errors(text("Container ( TriMesh ( 1 0 0 0 3 1  0 1 2  0 0 0 1 0 0 0 1 0  0 0 0 1 1 0 False )\n"
                         "AttributeArray ( 5 0 2 0 0  1 0 0  0 1 0  0 0 1 ) )"))
    data = write_bytes(doc)
    # cntr header at 24, tmsh header at 32: 24 count bytes + 3 index bytes + 36 point bytes + 28 bbox bytes
    assert data[32:40] == struct.pack(">II", fourcc("tmsh"), 24 + 3 + 36 + 28)
    atar_at = 40 + 91
    assert data[atar_at:atar_at + 4] == b"atar", "the AttributeArray starts at an unaligned offset"
    again = no_errors(read_bytes(data))
    mesh = only(again)
    np.testing.assert_array_equal(mesh.children[0]["values"], np.eye(3, dtype=np.float32))
    assert first_difference(doc, again) is None


def test_trimesh_index_width_grows_with_point_count():
    n = 300
    pts = np.random.default_rng(1).random((n, 3)).astype(np.float32)
    mesh = new("TriMesh", numTriangles=1, numPoints=n, triangles=np.array([[0, 150, 299]], np.uint32), points=pts)
    data = write_bytes(Document(roots=[mesh]))
    assert struct.unpack(">I", data[28:32])[0] == 24 + 3 * 2 + 12 * n + 28


def test_nurb_patch_knot_counts_follow_rows_and_columns():
    pts = " ".join("0 0 0 1" for _ in range(12))
    patch = only(no_errors(text(f"NURBPatch ( 4 3 3 4 {pts}  0 0 0 0 1 1 1 1  0 0 0 1 1 1 )")))
    assert len(patch["uKnots"]) == 8 and len(patch["vKnots"]) == 6


def test_marker_qd3d_layout_size():
    doc = no_errors(text("Marker ( 0 0 0  -2 2  5 5 1 BigEndian  0x2050882050000000 )"))
    assert write_bytes(doc)[28:32] == struct.pack(">I", 44), "5x5 marker, rowBytes 1: 36 + pad(5)"


# ---- attributes and attribute sets ------------------------------------------------------------------

def test_attribute_set_in_a_container_and_set_list_packing():
    doc = no_errors(text("""Container ( Triangle ( 0 0 0 1 0 0 0 1 0 )
        Container ( VertexAttributeSetList ( 3 Exclude 1 1 )
            Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) )
            Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) )
        Container ( AttributeSet ( ) DiffuseColor ( 0.8 0.5 0.2 ) ) )"""))
    tri = only(doc)
    vasl, attrs = tri.children
    assert vasl["packing"] == 1 and list(vasl["indices"]) == [1]
    assert [c.children[0]["diffuseColor"] for c in vasl.children] == [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0)]
    assert attrs.type_name == "AttributeSet"
    data = write_bytes(doc)
    assert struct.pack(">II", fourcc("vasl"), 16) in data, "set lists are 12 + 4 * nIndices bytes"


def test_attribute_defaults_from_the_catalogue():
    assert new("SpecularColor")["specularColor"] == (0.5, 0.5, 0.5)
    assert new("SpecularControl")["specularControl"] == 4.0
    assert new("TransparencyColor")["transparency"] == (1.0, 1.0, 1.0)


# ---- styles --------------------------------------------------------------------------------------

def test_subdivision_style_layout_depends_on_the_method():
    a, b = no_errors(text("SubdivisionStyle ( Constant 30 30 )\nSubdivisionStyle ( ScreenSpace 20 )")).roots
    assert (a["method"], a["c1"], a["c2"]) == (0, 30, 30) and isinstance(a["c1"], int)
    assert (b["method"], b["c1"]) == (2, 20.0) and isinstance(b["c1"], float)
    data = write_bytes(Document(roots=[a, b]))
    assert struct.pack(">II", fourcc("sbdv"), 12) in data and struct.pack(">II", fourcc("sbdv"), 8) in data


def test_flag_expressions_and_keywords():
    doc = no_errors(text("PickPartsStyle ( Face|Edge )\nPickPartsStyle ( Vertex )\nCaps ( Bottom | Interior )\n"
                         "BeginGroup ( DisplayGroup ( ) DisplayGroupState ( IsInline | DoNotPick ) ) EndGroup ( )\n"
                         "BeginGroup ( DisplayGroup ( ) DisplayGroupState ( inline ) ) EndGroup ( )"))
    parts, vertex, caps, g1, g2 = doc.roots
    assert parts["parts"] == 3 and vertex["parts"] == 4 and caps["caps"] == 6
    assert g1.children[0]["traversal"] == 0x11 and g2.children[0]["traversal"] == 1
    out = write_bytes(doc, "text").decode()
    assert "Caps ( Bottom | Interior )" in out and "DisplayGroupState ( Inline | DoNotPick )" in out


def test_orientation_style_reads_both_codes_and_writes_ofdr():
    doc = no_errors(read_bytes(binary(obj("ornt", struct.pack(">I", 1)))))
    node = only(doc)
    assert node.type_name == "OrientationStyle" and node["orientation"] == 1
    assert struct.pack(">I", fourcc("ornt")) in write_bytes(doc), "an unmodified 1.0 object keeps its code"
    assert struct.pack(">I", fourcc("ofdr")) in write_bytes(Document(roots=[new("OrientationStyle")]))


# ---- transforms, lights, cameras, shaders ---------------------------------------------------------

def test_transforms():
    rot, mat = no_errors(text("Rotate ( Z 0.785 )\nMatrix ( 1 0 0 0  0 1 0 0  0 0 1 0  2 3 4 1 )")).roots
    assert rot["axis"] == 2 and rot["radians"] == pytest.approx(0.785)
    assert mat["matrix"][12:15] == (2.0, 3.0, 4.0), "row vectors: translation in the fourth row"


def test_light_data_spellings_and_codes():
    doc = no_errors(text("Container ( AmbientLight ( ) Light ( True 0.75 1 1 1 ) )\n"
                         "Container ( DirectionalLight ( 0 -10 0 True ) LightData ( False 1 1 0 0 ) )"))
    amb, drct = doc.roots
    assert amb.children[0].type_name == "LightData" and amb.children[0]["brightness"] == 0.75
    assert drct["castsShadows"] == 1 and drct.children[0]["isOn"] == 0
    data = write_bytes(doc)
    assert data.count(struct.pack(">I", fourcc("lght"))) == 2, "QD3D's 'lght' code is written"
    lida = read_bytes(binary(obj("lida", struct.pack(">If3f", 1, 0.5, 1, 1, 1))))
    assert only(lida).type_name == "LightData"


def test_point_light_attenuation_forms():
    a, b = no_errors(text("PointLight ( 0 0 0 InverseDistance False )\nPointLight ( 0 0 0 1 0 0.5 False )")).roots
    assert a.layout == "enum" and a["attenuation"] == 1
    assert b.layout == "floats" and b["attenuationC2"] == 0.5
    data = write_bytes(Document(roots=[a, b]))
    assert struct.pack(">II", fourcc("pntl"), 20) in data and struct.pack(">II", fourcc("pntl"), 28) in data


def test_camera_with_placement_range_viewport():
    cam = only(no_errors(text("Container ( ViewAngleAspectCamera ( 0.8726646 1 ) CameraPlacement ( 0 0 5 0 0 0 0 1 0 )"
                              " CameraRange ( 0.1 10 ) CameraViewPort ( -1 1 2 2 ) )")))
    assert [c.type_name for c in cam.children] == ["CameraPlacement", "CameraRange", "CameraViewPort"]
    assert cam.children[0]["location"] == (0.0, 0.0, 5.0)


def test_image_clear_color_rgb_or_argb_by_size():
    a, b = no_errors(read_bytes(binary(obj("imcc", struct.pack(">3f", 1, 0, 0)), obj("imcc", struct.pack(">4f", 1, 0, 1, 0))))).roots
    assert a.layout == "rgb" and b.layout == "argb" and b["color"] == (1.0, 0.0, 1.0, 0.0)


def test_shader_spellings_and_pixmap_hex_blobs():
    doc = no_errors(text("""Container ( TextureShader ( ) ShaderData ( Clamp Mirror )
        PixmapTexture ( 2 2 8 16 RGB16 BigEndian LittleEndian 0x7C0003E0 0x001F7FFF
            0x00007FFF 0x00000000 ) )"""))
    shader = only(doc)
    data_obj = shader.children[0]
    assert data_obj.type_name == "Shader" and (data_obj["uBoundary"], data_obj["vBoundary"]) == (1, 2)
    tex = shader.children[1]
    assert tex["byteOrder"] == 1 and tex["image"].tobytes() == bytes.fromhex("7C0003E0001F7FFF00007FFF00000000")
    assert "0x7C0003E0001F7FFF00007FFF00000000\n" in write_bytes(doc, "text").decode(), "16 bytes per hex line"


# ---- references and the TOC -------------------------------------------------------------------------

def test_text_references_resolve_to_one_shared_node_and_ids_are_regenerated():
    doc = no_errors(text("""Container ( Marker ( 0 0 0 0 0 1 1 1 BigEndian 0x80 )
        shared:
        Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )
        Container ( Marker ( 1 0 0 0 0 1 1 1 BigEndian 0x80 ) Reference ( 7 ) )
        Container ( Marker ( 2 0 0 0 0 1 1 1 BigEndian 0x80 ) Reference ( 7 ) )
        toc:
        TableOfContents ( nothing> 8 -1 1 16 1  7 shared> AttributeSet )""",
                         header="3DMetafile ( 1 6 Normal toc> )\n"))
    shared = doc.roots[0].children[0]
    refs = [r.children[0] for r in doc.roots[1:]]
    assert all(isinstance(r, Ref) and r.target is shared for r in refs)
    data = write_bytes(doc)
    again = no_errors(read_bytes(data))
    assert first_difference(doc, again) is None
    targets = {id(n.children[0].target) for n in again.roots[1:]}
    assert len(targets) == 1 and again.roots[0].children[0] is again.roots[1].children[0].target


def test_a_new_shared_object_gets_a_toc_and_labels():
    attrs = Node(CATALOGUE["AttributeSet"], {}, [new("DiffuseColor", diffuseColor=(0.0, 1.0, 0.0))])
    doc = Document(roots=[Node(CATALOGUE["Point"], None, [attrs]), Node(CATALOGUE["Point"], None, [Ref(attrs)])])
    out = write_bytes(doc, "text").decode()
    assert "attributeset1:" in out and "Reference ( 1 )" in out and "TableOfContents" in out
    for enc, order in (("text", "big"), ("binary", "big"), ("binary", "little")):
        again = read_bytes(write_bytes(doc, enc, order))
        assert again.roots[1].children[0].target is again.roots[0].children[0], (enc, order)


def test_binary_toc_entry_type_0_and_forward_reference():
    attr = obj("cntr", obj("attr", b"") + obj("kdif", struct.pack(">3f", 0, 0, 1)))
    first = obj("cntr", obj("pnt ", struct.pack(">3f", 0, 0, 0)) + obj("rfrn", struct.pack(">I", 1)))
    target_at = 24 + len(first)
    second = obj("cntr", obj("pnt ", struct.pack(">3f", 1, 1, 1)) + attr)
    toc_at = target_at + len(second)
    toc = obj("toc ", struct.pack(">QIiIII", 0, 2, -1, 0, 12, 1) + struct.pack(">IQ", 1, target_at + 8 + 8 + 12))
    data = binary(first, second, toc, toc=toc_at)
    doc = no_errors(read_bytes(data))
    ref = doc.roots[0].children[0]
    assert isinstance(ref, Ref) and ref.target is doc.roots[1].children[0]


def test_stream_files_write_shared_objects_inline():
    attrs = Node(CATALOGUE["AttributeSet"], {}, [new("DiffuseColor")])
    doc = Document(flags=1, roots=[Node(CATALOGUE["Point"], None, [attrs]), Node(CATALOGUE["Point"], None, [Ref(attrs)])])
    data = write_bytes(doc)
    assert b"rfrn" not in data and b"toc " not in data and data.count(b"kdif") == 2


# ---- tolerance checklist (§2.10) ---------------------------------------------------------------------

def test_text_tolerance_checklist():
    source = ("3DMetafile ( 1 6 Normal tableofcontents0> ) # header comment\r"
              "# a comment line\r\n"
              "label1:\n"
              "Container (# comment after the parenthesis\n"
              "  Apple Computer, Inc.:NameElement\n  ( )\n"          # spaces, commas, colons; '(' on the next line
              "  CString (\"a # not a comment ) \\\"quoted\\\"\")\n"
              ")\n"
              "diffusecolor(0.5, 0.25, 1,)\n"                         # glued, commas, lower case
              "TRIANGLE ( -1.0, -1.0, -1.0, 0 0 0 .5 1e-1 +2 )\n"
              "FillStyle ( 1 )\n"                                     # numeric enum value
              "SomethingNew ( 1 ( nested \")\" ) 2 # )\n )\n"        # unknown, nested parens, strings, comments
              "Box()\n")
    doc = no_errors(read_bytes(source.encode("latin-1")))
    name, color, tri, fill, unknown, box = doc.roots
    assert name.type_name == "Apple Computer, Inc.:NameElement" and name.label == "label1"
    assert name.children[0]["string"] == b'a # not a comment ) "quoted"'
    assert color["diffuseColor"] == (0.5, 0.25, 1.0)
    assert tri["vertices"][2].tolist() == [0.5, pytest.approx(0.1), 2.0]
    assert fill["fill"] == 1
    assert unknown.category == "unknown" and unknown.type_name == "SomethingNew"
    assert box.layout == "default"
    out = write_bytes(doc, "text")
    assert b'SomethingNew ( 1 ( nested ")" ) 2 # )\n )' in out, "unknown objects are written back verbatim"
    assert first_difference(doc, read_bytes(out)) is None


def test_missing_toc_label_means_no_toc():
    doc = no_errors(text("Point ( 1 2 3 )"))
    assert doc.toc is None and only(doc)["point"] == (1.0, 2.0, 3.0)


def test_cr_lf_and_crlf_line_numbers():
    for eol in ("\r", "\n", "\r\n"):
        src = eol.join(["3DMetafile ( 1 6 Normal toc> )", "Point ( 0 0 0 )", "", "Triangle ( 1 2 )"])
        doc = read_bytes(src.encode())
        warning = next(f for f in doc.findings if "Triangle" in f.message)
        assert (warning.location.line, warning.location.column) == (4, 1), repr(eol)


# ---- floats in text ---------------------------------------------------------------------------------

def test_floats_are_written_shortest_and_read_back_bit_identical():
    values = np.array([0.1, 1.0, -0.0, 1e-5, 3.4028235e38, 1.4e-45, 0.5000001, 123456.7, -2.5e-20], np.float32)
    pts = values[:9].reshape(3, 3)
    doc = Document(roots=[new("Triangle", vertices=pts)])
    out = write_bytes(doc, "text").decode()
    assert "0.1 1 -0" in out and "0.100000001" not in out and "1e-05" in out
    back = only(read_bytes(out.encode()))["vertices"]
    assert back.astype(np.float32).tobytes() == pts.tobytes()


# ---- byte orders, headers, diagnostics ----------------------------------------------------------------

def test_little_endian_file_is_detected_and_read():
    data = binary(obj("pnt ", struct.pack("<3f", 1, 2, 3), "<"), bo="<")
    assert data[:4] == b"FMD3"
    doc = no_errors(read_bytes(data))
    assert doc.byteorder == "little" and only(doc)["point"] == (1.0, 2.0, 3.0)
    assert write_bytes(doc, "binary", "little") == data


def test_trailing_junk_is_a_warning_and_kept():
    data = binary(obj("pnt ", struct.pack(">3f", 1, 2, 3))) + b"\x01\x02\x03"
    doc = read_bytes(data)
    assert any("trailing" in f.message and f.location.offset == 44 for f in doc.findings)
    assert write_bytes(doc) == data


def test_truncated_object_is_an_error_finding_with_offset():
    data = binary(obj("pnt ", struct.pack(">3f", 1, 2, 3)), obj("trng", struct.pack(">9f", *range(9))))[:-10]
    doc = read_bytes(data)
    err = next(f for f in doc.findings if f.severity == "error")
    assert err.location.offset == 44 and "claims 36 bytes" in err.message
    assert only(doc).type_name == "Point"


def test_unknown_binary_objects_round_trip_verbatim_in_both_encodings():
    data = binary(obj("zzzz", b"\x00\x01\x02\x03\x04"), obj("pnt ", struct.pack(">3f", 1, 2, 3)))
    doc = read_bytes(data)
    unknown = doc.roots[0]
    assert unknown.category == "unknown" and unknown.raw == b"\x00\x01\x02\x03\x04"
    assert write_bytes(doc) == data
    via_text = read_bytes(write_bytes(doc, "text"))
    assert write_bytes(via_text) == data


def test_malformed_known_object_is_kept_verbatim_with_a_warning():
    data = binary(obj("kdif", struct.pack(">2f", 1, 1)))
    doc = read_bytes(data)
    assert any(f.severity == "warning" and "DiffuseColor" in f.message for f in doc.findings)
    assert write_bytes(doc) == data


@pytest.mark.parametrize("data, where", [
    (b"", "@0"), (b"hello world", "1:1"), (b"\x00\x01binary", "@0"), (b"3DMF\x00\x00\x00\x10\x00", "@9"),
    (b"3DMetafile ( 1 6 ", "1:13"), (b"\n\n3DMetafile 1 6 Normal )", "3:1"),
])
def test_unreadable_input_raises_the_one_exception_with_a_location(data: bytes, where: str):
    with pytest.raises(ThreeDMFError) as info:
        read_bytes(data)
    assert str(info.value.location) == where, str(info.value)


def test_text_findings_carry_line_and_column():
    doc = read_bytes(b"3DMetafile ( 1 6 Normal toc> )\nPoint ( 0 0 0 )\n  DiffuseColor ( 1 x 1 )\n")
    finding = next(f for f in doc.findings if f.severity == "warning")
    assert (finding.location.line, finding.location.column) == (3, 20), "points at the bad value"
    assert finding.path == "1"


def test_a_number_beyond_float32_keeps_the_object_verbatim():
    doc = read_bytes(b"3DMetafile ( 1 6 Normal toc> )\nDiffuseColor ( 1 1e39 0 )\nTriangle ( 0 0 0 1 0 0 0 1e40 0 )\n")
    assert [n.category for n in doc.roots] == ["unknown", "unknown"]
    assert sum(f.severity == "warning" for f in doc.findings) == 2
    assert b"DiffuseColor ( 1 1e39 0 )" in write_bytes(doc, "text")


def test_trimesh_edge_without_a_second_triangle_reads_alike_in_both_encodings():
    doc = read_bytes(b"3DMetafile ( 1 6 Normal toc> )\n"
                     b"TriMesh ( 1 0 1 0 3 0  0 1 2  0 1 0 255  0 0 0 1 0 0 0 1 0  0 0 0 1 1 0 False )\n")
    edges = only(doc)["edges"]
    assert edges.tolist() == [[0, 1, 0, 0xFFFFFFFF]], "255 is 'none' for a mesh of fewer than 255 triangles"
    assert first_difference(doc, read_bytes(write_bytes(doc))) is None
    assert first_difference(doc, read_bytes(write_bytes(doc, "text"))) is None

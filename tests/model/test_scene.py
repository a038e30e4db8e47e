"""Scene evaluation without VTK: matrices, inheritance, set lists, groups, references, tessellation, pixels."""
from __future__ import annotations

import math

import numpy as np
import pytest

from threedmf.io import read_bytes
from threedmf.model import new
from threedmf.model.scene import evaluate
from threedmf.model.scene.pixels import PixelError, decode_image
from threedmf.model.scene.transforms import MATRIX_OF, apply

HEADER = "3DMetafile ( 1 6 Normal toc> )\n"
TRI = "Triangle ( 0 0 0  1 0 0  0 1 0 )"


def scene(body: str):
    return evaluate(read_bytes((HEADER + body).encode()))


def test_transforms_accumulate_in_file_order():
    sc = scene(f"Translate ( 1 0 0 ) Scale ( 2 2 2 ) {TRI}")
    # the Scale comes after the Translate, so it acts first on the object: p * 2 + (1, 0, 0)
    np.testing.assert_allclose(sc.items[0].points, [[1, 0, 0], [3, 0, 0], [1, 2, 0]])
    sc = scene(f"Rotate ( Z 1.5707964 ) {TRI}")
    np.testing.assert_allclose(sc.items[0].points, [[0, 0, 0], [0, 1, 0], [-1, 0, 0]], atol=1e-6)
    sc = scene(f"Translate ( 5 0 0 ) Reset ( ) {TRI}")
    np.testing.assert_allclose(sc.items[0].points[1], [1, 0, 0])


@pytest.mark.parametrize("name, fields, point, expected", [
    ("RotateAboutPoint", {"axis": 2, "radians": math.pi, "origin": (1.0, 0.0, 0.0)}, (2, 0, 0), (0, 0, 0)),
    ("RotateAboutAxis", {"origin": (0.0, 0.0, 0.0), "orientation": (0.0, 0.0, 2.0), "radians": math.pi / 2}, (1, 0, 0), (0, 1, 0)),
    ("Quaternion", {"quaternion": (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))}, (1, 0, 0), (0, 1, 0)),
    ("Matrix", {"matrix": (1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 2, 3, 4, 1)}, (1, 1, 1), (3, 4, 5)),
])
def test_every_transform_type(name, fields, point, expected):
    m = MATRIX_OF[name](fields)
    np.testing.assert_allclose(apply(m, np.array([point], float))[0], expected, atol=1e-6)


def test_groups_push_and_pop_state_unless_inline():
    sc = scene(f"""BeginGroup ( DisplayGroup ( ) ) Translate ( 10 0 0 ) Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) ) {TRI} EndGroup ( )
                   {TRI}
                   BeginGroup ( DisplayGroup ( ) DisplayGroupState ( Inline ) ) Translate ( 0 5 0 ) EndGroup ( )
                   {TRI}""")
    inside, after, after_inline = sc.items
    assert inside.points[0, 0] == 10 and inside.material.diffuse == (0.0, 1.0, 0.0)
    assert after.points[0, 0] == 0 and after.material.diffuse == (1.0, 1.0, 1.0), "state popped at EndGroup"
    assert after_inline.points[0, 1] == 5, "an Inline group leaves its state behind"
    assert [i.path for i in sc.items] == [("0", "m2"), ("1",), ("3",)]


def test_do_not_draw_do_not_pick_io_proxy_and_ordered_groups():
    sc = scene(f"""BeginGroup ( DisplayGroup ( ) DisplayGroupState ( DoNotDraw ) ) {TRI} EndGroup ( )
                   BeginGroup ( DisplayGroup ( ) DisplayGroupState ( DoNotPick ) ) {TRI} EndGroup ( )
                   BeginGroup ( IOProxyDisplayGroup ( ) ) Acme:Fancy ( 1 2 3 ) {TRI} Box ( ) EndGroup ( )
                   BeginGroup ( OrderedDisplayGroup ( ) ) {TRI} Translate ( 0 0 7 ) EndGroup ( )""")
    assert [i.path for i in sc.items] == [("1", "m0"), ("2", "m1"), ("3", "m0")]
    assert sc.items[0].pickable is False and sc.items[1].pickable is True
    assert sc.items[2].points[0, 2] == 7, "the ordered group applies its transform before its geometry"


def test_attribute_inheritance_order():
    sc = scene("""Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) SpecularControl ( 9 ) )
        Container ( Triangle ( 0 0 0 1 0 0 0 1 0 )
          Container ( VertexAttributeSetList ( 3 Include 1 2 ) Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) )
          Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) ) )""")
    item = sc.items[0]
    assert item.material.diffuse == (0.0, 1.0, 0.0) and item.material.specular_control == 9.0
    np.testing.assert_allclose(item.point_colors, [[0, 1, 0], [0, 1, 0], [0, 0, 1]])


def test_face_set_list_exclude_packing_on_a_box():
    sc = scene("""Container ( Box ( )
        Container ( FaceAttributeSetList ( 6 Exclude 2 0 5 )
          Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) )
          Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) Container ( AttributeSet ( ) DiffuseColor ( 1 1 0 ) ) ) )""")
    item = sc.items[0]
    by_face = {int(p): tuple(c) for p, c in zip(item.cell_parts, item.cell_colors)}
    assert by_face == {0: (1, 1, 1), 1: (1, 0, 0), 2: (0, 1, 0), 3: (0, 0, 1), 4: (1, 1, 0), 5: (1, 1, 1)}


def test_references_are_instanced_with_their_own_paths():
    sc = scene("""shared:
        Container ( Triangle ( 0 0 0 1 0 0 0 1 0 ) Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )
        Translate ( 3 0 0 ) Reference ( 1 )
        toc: TableOfContents ( x> 2 -1 1 16 1  1 shared> Triangle )""".replace("3DMetafile ( 1 6 Normal toc> )", ""))
    assert [i.path for i in sc.items] == [("0",), ("2", "r")]
    assert sc.items[1].points[0, 0] == 3 and sc.items[1].material.diffuse == (1.0, 0.0, 0.0)


def test_trimesh_attribute_arrays_and_part_numbers():
    sc = scene("""Container ( TriMesh ( 2 1 0 0 4 2  0 1 2  0 2 3  0 0 0 1 0 0 1 1 0 0 1 0  0 0 0 1 1 0 False )
        AttributeArray ( 5 0 0 0 0  1 0 0  0 1 0 )
        AttributeArray ( 3 0 2 0 0  0 0 1  0 0 1  0 0 1  0 0 1 )
        AttributeArray ( 1 0 2 1 0  0 0  1 0  1 1  0 1 ) )""")
    item = sc.items[0]
    assert list(item.cell_parts) == [0, 1] and list(item.point_parts) == [0, 1, 2, 3]
    np.testing.assert_allclose(item.cell_colors, [[1, 0, 0], [0, 1, 0]])
    np.testing.assert_allclose(item.normals[:, 2], 1)
    np.testing.assert_allclose(item.uvs[2], [1, 1])


def test_trigrid_and_mesh_with_a_hole():
    grid = scene("TriGrid ( 3 3  0 0 0 1 0 0 2 0 0  0 1 0 1 1 0 2 1 0  0 2 0 1 2 0 2 2 0 )").items[0]
    assert len(grid.cells) == 8 and sorted(set(grid.cell_parts.tolist())) == list(range(8))
    mesh = scene("Mesh ( 8  0 0 0 4 0 0 4 4 0 0 4 0  1 1 0 3 1 0 3 3 0 1 3 0  1 1  4 0 1 2 3  -4 4 5 6 7 )").items[0]
    p = mesh.points[mesh.cells]
    area = 0.5 * np.abs(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2]).sum()
    assert area == pytest.approx(16 - 4), "the hole is cut out"
    assert set(mesh.cell_parts.tolist()) == {0}


def test_highlight_style_applies_to_highlighted_objects():
    sc = scene("""Container ( HighlightStyle ( ) Container ( AttributeSet ( ) DiffuseColor ( 1 1 0 ) ) )
        Container ( Triangle ( 0 0 0 1 0 0 0 1 0 ) Container ( AttributeSet ( ) HighlightState ( True ) DiffuseColor ( 0 0 1 ) ) )
        Triangle ( 0 0 0 1 0 0 0 1 0 )""")
    assert sc.items[0].material.diffuse == (1.0, 1.0, 0.0) and sc.items[0].highlighted
    assert sc.items[1].material.diffuse == (1.0, 1.0, 1.0)


def test_view_hints_camera_lights_and_image():
    sc = scene("""Container ( ViewHints ( )
        Container ( ViewAngleAspectCamera ( 0.5 1.5 ) CameraPlacement ( 0 0 5 0 0 0 0 1 0 ) CameraRange ( 0.2 20 ) )
        Container ( PointLight ( 1 2 3 InverseDistance False ) Light ( False 0.5 1 0 0 ) )
        ImageDimensions ( 320 200 ) ImageClearColor ( 1 0.5 0.25 0 ) )""")
    cam, = sc.cameras
    assert cam.field_of_view == 0.5 and cam.aspect == 1.5 and cam.hither == pytest.approx(0.2)
    light, = sc.lights
    assert light.kind == "point" and light.position == (1.0, 2.0, 3.0) and not light.on and light.attenuation == (0, 1, 0)
    assert sc.image_size == (320, 200) and sc.clear_color == (1.0, 0.5, 0.25, 0.0)


# -- pixels ------------------------------------------------------------------------------------------

RED, GREEN = (255, 0, 0, 255), (0, 255, 0, 255)


@pytest.mark.parametrize("kind, big", [
    (0, "00FF0000" "0000FF00"), (1, "FFFF0000" "FF00FF00"), (2, "7C00" "03E0"), (3, "FC00" "83E0"),
    (4, "F800" "07E0"), (5, "FF0000" "00FF00"),
])
@pytest.mark.parametrize("order", [0, 1])
def test_every_pixel_type_in_both_byte_orders(kind: int, big: str, order: int):
    bpp = len(big) // 4
    raw = bytes.fromhex(big)
    if order == 1:  # little-endian pixels: each pixel's bytes reversed
        raw = b"".join(raw[i:i + bpp][::-1] for i in range(0, len(raw), bpp))
    row_bytes = 2 * bpp + 3  # rows carry padding
    image = np.frombuffer((raw + b"\0" * 3) * 2, np.uint8)
    node = new("PixmapTexture", width=2, height=2, rowBytes=row_bytes, pixelSize=bpp * 8, pixelType=kind,
               byteOrder=order, image=image)
    rgba = decode_image(node)
    assert rgba.shape == (2, 2, 4)
    assert tuple(rgba[0, 0]) == RED and tuple(rgba[0, 1]) == GREEN and tuple(rgba[1, 0]) == RED


def test_alpha_bit_of_argb16_and_bad_images():
    node = new("PixmapTexture", width=1, height=1, rowBytes=2, pixelSize=16, pixelType=3, image=np.frombuffer(b"\x7c\x00", np.uint8))
    assert decode_image(node)[0, 0, 3] == 0
    with pytest.raises(PixelError):
        decode_image(new("PixmapTexture", width=4, height=4, rowBytes=2, pixelType=0, image=np.zeros(8, np.uint8)))


def test_unknown_objects_are_not_drawn():
    sc = scene("Acme:Widget ( 1 2 3 ) Triangle ( 0 0 0 1 0 0 0 1 0 )")
    assert len(sc.items) == 1 and not sc.notes


def test_polyhedron_triangles():
    sc = scene("Polyhedron ( 4 0 2  0 0 0 1 0 0 1 1 0 0 1 0  0 1 2 Edge01  0 2 3 None )".replace("Edge01", "1").replace("None", "0"))
    assert len(sc.items[0].cells) == 2 and list(sc.items[0].cell_parts) == [0, 1]


def test_subdivision_style_sets_the_tessellation_density():
    constant = scene("SubdivisionStyle ( Constant 10 5 ) Ellipsoid ( )").items[0]
    assert len(constant.cells) == 2 * 10 * 5
    coarse = scene("SubdivisionStyle ( WorldSpace 1 ) Ellipsoid ( 0 0 1  1 0 0  0 1 0  0 0 0  0 1 0 1 )").items[0]
    fine = scene("SubdivisionStyle ( WorldSpace 0.1 ) Ellipsoid ( 0 0 1  1 0 0  0 1 0  0 0 0  0 1 0 1 )").items[0]
    assert len(fine.cells) > 50 * len(coarse.cells) / 2, "edges no longer than 0.1 need many more triangles"
    curve = scene("SubdivisionStyle ( Constant 7 1 ) NURBCurve ( 2 2  0 0 0 1  1 0 0 1  0 0 1 1 )").items[0]
    assert len(curve.cells) == 7


def test_mesh_with_mixed_face_sizes_is_fanned_without_python_loops():
    sc = scene("Mesh ( 7  0 0 0 1 0 0 1 1 0 0 1 0  2 0 0 2 1 0 3 0 0  3 0  4 0 1 2 3  3 1 4 5  3 4 6 5 )")
    item = sc.items[0]
    assert len(item.cells) == 2 + 1 + 1
    assert list(item.cell_parts) == [0, 0, 1, 2]
    np.testing.assert_array_equal(item.cells[:2], [[0, 1, 2], [0, 2, 3]])


def test_cone_caps_partial_u_range_and_cap_attribute_sets():
    sc = scene("""Container ( Cone ( 0 4 0  0 0 1  3 0 0  0 -2 0  0.85 0.15 0 0.6 ) Caps ( Bottom | Interior )
        Container ( BottomCapAttributeSet ( ) Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )
        Container ( FaceCapAttributeSet ( ) Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) )
        Container ( InteriorCapAttributeSet ( ) Container ( AttributeSet ( ) DiffuseColor ( 1 1 0 ) ) ) )""")
    colours = [i.material.diffuse for i in sc.items]
    assert colours == [(0, 0, 1), (1, 0, 0), (1, 1, 0), (1, 1, 0), (1, 1, 0)], "face, bottom, cut-off top, two cut planes"
    face = sc.items[0]
    rim = face.points[np.abs(face.points[:, 1] + 2) < 1e-9]  # the base ring: x = 3 sin(u), z = cos(u)
    angles = np.degrees(np.arctan2(rim[:, 0] / 3, rim[:, 2]))
    span = (angles.max() - angles.min()) if angles.max() - angles.min() < 180 else 360 - (angles.max() - angles.min())
    assert 0 < span < 120, "uMin 0.85 .. uMax 0.15 wraps through 0: a 108-degree wedge, not the other 252"


def test_mesh_corners_split_a_vertex_with_its_own_normal():
    sc = scene("""Container ( Mesh ( 4  0 0 0  1 0 0  1 1 0  0 1 0  2 0  3 0 1 2  3 0 2 3 )
        Container ( MeshCorners ( 1  2 1 0 ) Container ( AttributeSet ( ) Normal ( 1 0 0 ) ) ) )""")
    item = sc.items[0]
    assert len(item.points) == 5 and item.point_parts[-1] == 2, "vertex 2 of face 0 became a point of its own"
    assert item.cells[0].tolist() == [0, 1, 4] and item.cells[1].tolist() == [0, 2, 3]
    np.testing.assert_allclose(item.normals[4], [1, 0, 0])
    np.testing.assert_allclose(item.normals[2], [0, 0, 1])


def test_edge_filled_trimesh_draws_its_edge_list_with_edge_colours():
    sc = scene("""FillStyle ( Edges )
        Container ( TriMesh ( 2 0 2 1 4 0  0 1 2  0 2 3  0 2 0 1  1 2 0 255  0 0 0 1 0 0 1 1 0 0 1 0  0 0 0 1 1 0 False )
          AttributeArray ( 5 0 1 0 0  1 0 0  0 1 0 ) )""")
    item = sc.items[0]
    assert item.kind == "lines" and item.cells.tolist() == [[0, 2], [1, 2]] and list(item.cell_parts) == [0, 1]
    np.testing.assert_allclose(item.cell_colors, [[1, 0, 0], [0, 1, 0]])


def test_edge_filled_mesh_draws_its_mesh_edges_with_their_colours():
    sc = scene("""FillStyle ( Edges )
        Container ( Mesh ( 4  0 0 0 1 0 0 1 1 0 0 1 0  1 0  4 0 1 2 3 )
          Container ( MeshEdges ( 2  0 1  2 3 )
            Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) ) ) )""")
    item = sc.items[0]
    assert item.kind == "lines" and item.cells.tolist() == [[0, 1], [2, 3]]
    np.testing.assert_allclose(item.cell_colors, [[1, 0, 0], [0, 1, 0]])


def test_screen_space_subdivision_follows_the_camera_distance():
    cam = "Container ( ViewHints ( ) Container ( ViewAngleAspectCamera ( 0.8 1 ) CameraPlacement ( 0 0 {z} 0 0 0 0 1 0 ) ) ImageDimensions ( 400 400 ) )"
    near = scene(cam.format(z=3) + " SubdivisionStyle ( ScreenSpace 10 ) Ellipsoid ( )").items[0]
    far = scene(cam.format(z=30) + " SubdivisionStyle ( ScreenSpace 10 ) Ellipsoid ( )").items[0]
    assert len(near.cells) > 4 * len(far.cells), "a nearby sphere needs more triangles for 10-pixel edges"


def test_unchanged_big_geometry_evaluates_to_the_same_arrays_and_edits_show():
    from threedmf.model import Document, new
    from threedmf.model.commands import History, SetArrayElements

    n = 100
    pts = np.random.default_rng(0).random((n * n, 3)).astype(np.float32)
    tris = np.arange(3 * (n * n - 2), dtype=np.uint32).reshape(-1, 3) % (n * n)
    doc = Document(roots=[new("TriMesh", numTriangles=len(tris), numPoints=len(pts), triangles=tris, points=pts)])
    first, again = evaluate(doc).items[0], evaluate(doc).items[0]
    assert again.points is first.points and again.cells is first.cells, "nothing re-converted: the view compares by identity"
    History(doc).push(SetArrayElements("0", "points", [5], [[9.0, 9.0, 9.0]]))
    edited = evaluate(doc).items[0]
    assert edited.points is not first.points and tuple(edited.points[5]) == (9.0, 9.0, 9.0)
    assert tuple(first.points[5]) != (9.0, 9.0, 9.0), "the earlier result is untouched"

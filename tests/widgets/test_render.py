"""Rendering: synthetic scenes with known pixels, and every corpus file to a non-blank image."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("vtk")
pytest.importorskip("pyvista")

from tests.conftest import REPO_ROOT, corpus_files  # noqa: E402
from threedmf.io import read, read_bytes  # noqa: E402
from threedmf.widgets.offscreen import render  # noqa: E402

HEADER = "3DMetafile ( 1 6 Normal toc> )\n"
ORTHO_VIEW = """Container ( ViewHints ( )
  Container ( OrthographicCamera ( -2 2 2 -2 ) CameraPlacement ( 0 0 10  0 0 0  0 1 0 ) CameraRange ( 1 100 ) )
  Container ( AmbientLight ( ) Light ( True 1 1 1 1 ) )
  ImageClearColor ( 1 0 0 1 ) ImageDimensions ( 64 64 ) )
"""


def scene(body: str, view: str = ORTHO_VIEW):
    return read_bytes((HEADER + view + body).encode())


def px(img, x, y):
    return tuple(int(v) for v in img[y, x])


def is_red(p):
    return p[0] > 150 and p[1] < 90 and p[2] < 90


def test_red_box_seen_by_an_orthographic_camera():
    doc = scene("Container ( Box ( 0 0 1  0 1 0  1 0 0  -0.5 -0.5 -0.5 ) Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )")
    img, sc = render(doc)
    assert img.shape == (64, 64, 3), "size from ImageDimensions"
    assert is_red(px(img, 32, 32))
    assert px(img, 1, 1) == (0, 0, 255) and px(img, 62, 62) == (0, 0, 255), "corners show the clear colour"
    # the box spans -0.5..0.5 of a 4-unit-wide view: 16 pixels
    row = img[32]
    red = np.flatnonzero((row[:, 0] > 150) & (row[:, 2] < 60))
    assert 14 <= len(red) <= 18


@pytest.mark.parametrize("geometry", [
    "Triangle ( -1 -1 0  1 -1 0  0 1 0 )",
    "Polygon ( 4  -1 -1 0  1 -1 0  1 1 0  -1 1 0 )",
    "Mesh ( 4  -1 -1 0  1 -1 0  1 1 0  -1 1 0  1 0  4 0 1 2 3 )",
    "TriMesh ( 2 0 0 0 4 0  0 1 2  0 2 3  -1 -1 0  1 -1 0  1 1 0  -1 1 0  -1 -1 0 1 1 0 False )",
    "TriGrid ( 2 2  -1 -1 0  1 -1 0  -1 1 0  1 1 0 )",
    "GeneralPolygon ( 1  4  -1 -1 0  1 -1 0  1 1 0  -1 1 0 )",
    "Ellipsoid ( 0 0 1  1 0 0  0 1 0  0 0 0  0 1 0 1 )",
    "Disk ( 1 0 0  0 1 0  0 0 0  0 1 0 1 )",
    "Torus ( 0 0 0.3  1 0 0  0 1 0  0 0 0  1  0 1 0 1 )",
    "Cone ( 0 1 0  1 0 0  0 0 1  0 -0.5 0  0 1 0 1 )",
    "Cylinder ( 0 1 0  1 0 0  0 0 1  0 -0.5 0  0 1 0 1 )",
    "NURBPatch ( 2 2 2 2  -1 -1 0 1  1 -1 0 1  -1 1 0 1  1 1 0 1  0 0 1 1  0 0 1 1 )",
    "Polyhedron ( 4 0 2  -1 -1 0 1 -1 0 1 1 0 -1 1 0  0 1 2 0  0 2 3 0 )",
    "GeneralPolygon ( 2  4  -1 -1 0  1 -1 0  1 1 0  -1 1 0  4  0.5 0.5 0  0.9 0.5 0  0.9 0.9 0  0.5 0.9 0 )",
])
def test_every_surface_type_draws_red_at_the_centre(geometry: str):
    img, sc = render(scene(f"Container ( {geometry} Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )"))
    assert sc.items and not sc.notes
    assert is_red(px(img, 32, 32)) or (geometry.startswith("Torus") and px(img, 32, 32) == (0, 0, 255))
    if geometry.startswith("Torus"):
        assert is_red(px(img, 32, 32 - 16)), "the tube is drawn, the hole shows the background"


@pytest.mark.parametrize("geometry", ["Line ( -1 0 0  1 0 0 )", "PolyLine ( 3  -1 0 0  0 0 0  1 0 0 )",
                                      "NURBCurve ( 2 2  -1 0 0 1  1 0 0 1  0 0 1 1 )",
                                      "Ellipse ( 1 0 0  0 1 0  0 0 0  0 1 )", "Point ( 0 0 0 )"])
def test_lines_and_points_are_drawn(geometry: str):
    img, _ = render(scene(f"Container ( {geometry} Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )"))
    assert np.any((img[..., 0] > 150) & (img[..., 2] < 60))


def test_inherited_colour_transforms_and_do_not_draw():
    body = """BeginGroup ( DisplayGroup ( ) )
        Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) )
        Translate ( 1 0 0 )
        Box ( 0 0 1  0 1 0  1 0 0  -0.5 -0.5 -0.5 )
      EndGroup ( )
      BeginGroup ( DisplayGroup ( ) DisplayGroupState ( DoNotDraw ) )
        Box ( 0 0 1  0 1 0  1 0 0  -1.5 -0.5 -0.5 )
      EndGroup ( )"""
    img, _ = render(scene(body))
    green = px(img, 48, 32)
    assert green[1] > 150 and green[0] < 60, "translated +1 in x, green from the group's attribute set"
    assert px(img, 16, 32) == (0, 0, 255), "the DoNotDraw group is not drawn"


def test_no_camera_fits_the_scene_and_no_lights_gives_a_headlight():
    doc = read_bytes((HEADER + "Container ( Ellipsoid ( 0 0 5  5 0 0  0 5 0  100 0 0  0 1 0 1 ) "
                      "Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )").encode())
    img, _ = render(doc, (80, 60), "front")
    assert is_red(px(img, 40, 30)) and px(img, 40, 30)[0] > 200, "fitted and lit head-on at the centre"
    assert px(img, 1, 1) == (115, 120, 128), "no clear colour in the file: a mid grey"


def test_textures_are_applied():
    body = """Container ( Polygon ( 4  -1 -1 0  1 -1 0  1 1 0  -1 1 0 )
      Container ( VertexAttributeSetList ( 4 Exclude 0 )
        Container ( AttributeSet ( ) SurfaceUV ( 0 0 ) ) Container ( AttributeSet ( ) SurfaceUV ( 1 0 ) )
        Container ( AttributeSet ( ) SurfaceUV ( 1 1 ) ) Container ( AttributeSet ( ) SurfaceUV ( 0 1 ) ) )
      Container ( AttributeSet ( ) Container ( TextureShader ( ) Shader ( Clamp Clamp )
        PixmapTexture ( 2 2 8 16 RGB16 BigEndian BigEndian 0x7C0003E0 0x00000000 0x001F7FFF 0x00000000 ) ) ) )"""
    img, sc = render(scene(body))
    assert sc.items[0].texture is not None
    top_left, top_right = px(img, 24, 24), px(img, 40, 24)
    bottom_left = px(img, 24, 40)
    # image rows run top-down: red, green on top; blue, white below
    assert top_left[0] > 150 and top_left[1] < 80, top_left
    assert top_right[1] > 150 and top_right[0] < 80, top_right
    assert bottom_left[2] > 150 and bottom_left[0] < 80, bottom_left


FILES = corpus_files()


@pytest.mark.skipif(not FILES, reason="3DMF corpus not found (set THREEDMF_CORPUS)")
def test_every_corpus_file_renders():
    blank = []
    for path in FILES:
        doc = read(path)
        img, sc = render(doc, (96, 72), "iso")
        drawn = sum(len(i.cells) for i in sc.items)
        if (img.reshape(-1, 3) != img[0, 0]).any(axis=1).sum() == 0:
            blank.append((path.name, drawn))
    unexpected = [name for name, drawn in blank if "GeoWarn" not in name and "TopoErr" not in name]
    assert not unexpected, f"blank renders: {unexpected}"


def test_render_command_writes_a_png(tmp_path):
    out = tmp_path / "sample.png"
    result = subprocess.run([sys.executable, "-m", "threedmf.editor.cli", "render", str(REPO_ROOT / "editor/samples/sample.3dmf"),
                             "-o", str(out), "--size", "160x120"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = subprocess.run([sys.executable, "-m", "threedmf.editor.cli", "render", "x.3dmf", "-o", str(out), "--size", "big"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_pixmap_marker_image_sits_at_the_projected_point():
    red = "0x" + "FF0000" * 4
    body = f"PixmapMarker ( 0 0 0  -2 -2  4 4 12 24 RGB24 BigEndian BigEndian {red} {red} {red} {red} )"
    img, sc = render(scene(body))
    assert sc.items[0].image is not None
    # upper-left corner 2 px left of and 2 px above the projected centre (32, 32): covers 30..33
    assert px(img, 31, 31) == (255, 0, 0) and px(img, 33, 33) == (255, 0, 0)
    assert px(img, 36, 32) == (0, 0, 255) and px(img, 28, 32) == (0, 0, 255)


def test_bitmap_marker_draws_set_bits_in_the_diffuse_colour():
    body = ("Container ( Marker ( 0 0 0  0 0  8 2 1 BigEndian 0xFF81 ) "
            "Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )")
    img, sc = render(scene(body))
    assert sc.items[0].image.shape == (2, 8, 4)
    row0 = [px(img, 32 + i, 32) for i in range(8)]
    assert all(is_red(p) for p in row0), row0
    assert is_red(px(img, 32, 33)) and px(img, 34, 33) == (0, 0, 255), "row 1 = 0x81: only the end bits"


def test_general_polygon_hole_shows_the_background():
    body = ("Container ( GeneralPolygon ( 2  4  -1 -1 0  1 -1 0  1 1 0  -1 1 0  4  -0.5 -0.5 0  0.5 -0.5 0  0.5 0.5 0  -0.5 0.5 0 ) "
            "Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )")
    img, _ = render(scene(body))
    assert px(img, 32, 32) == (0, 0, 255), "the second contour is a hole"
    assert is_red(px(img, 20, 32)) and is_red(px(img, 44, 44)), "the ring around it is filled"


def test_emissive_colour_lights_an_object_in_the_dark():
    view = ORTHO_VIEW.replace("Light ( True 1 1 1 1 )", "Light ( False 1 1 1 1 )")
    body = "Container ( Box ( 0 0 1  0 1 0  1 0 0  -0.5 -0.5 -0.5 ) Container ( AttributeSet ( ) Quesa:EmissiveColor ( 0 1 0 ) ) )"
    img, _ = render(scene(body, view))
    assert px(img, 32, 32)[1] > 200


def test_camera_viewport_zooms_into_part_of_the_view_plane():
    view = ORTHO_VIEW.replace("CameraRange ( 1 100 )", "CameraRange ( 1 100 ) CameraViewPort ( -0.5 0.5 1 1 )")
    doc = scene("Container ( Box ( 0 0 1  0 1 0  1 0 0  -0.5 -0.5 -0.5 ) Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )", view)
    img, _ = render(doc)
    red = np.flatnonzero((img[32, :, 0] > 150) & (img[32, :, 2] < 60))
    assert 30 <= len(red) <= 34, "the central half of the view plane fills the image: the box is twice as wide"

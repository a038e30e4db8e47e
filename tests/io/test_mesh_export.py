"""OBJ (+MTL, PNG), PLY and STL export of the evaluated scene (threedmf.io.mesh_export).

Every corpus file is exported to all three formats and loaded back with trimesh (an independent
reader): the triangle count must be the renderer's.  Hand-made scenes check the details: UVs kept
in OBJ's (= 3DMF's) convention, names, colours, normals, textures, and the loss report.
"""
from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import corpus_files
from threedmf.io import read
from threedmf.io.interop import InteropError, export_document
from threedmf.io.mesh_export import crease_normals, object_name
from threedmf.model import Document, new
from threedmf.model.scene import evaluate
from threedmf.model.scene.pixels import decode_image, encode_image

trimesh = pytest.importorskip("trimesh")

FILES = corpus_files()


def _renderer_triangles(doc) -> int:
    return sum(len(it.cells) for it in evaluate(doc).items
               if it.kind == "triangles" and np.isfinite(it.points).all())


def _load(tmp_path: Path, result):
    for name, data in result.files.items():
        (tmp_path / name).write_bytes(data)
    return trimesh.load(tmp_path / result.main_name, process=False)


def _faces(loaded) -> int:
    if isinstance(loaded, trimesh.Scene):
        return sum(len(g.faces) for g in loaded.geometry.values() if hasattr(g, "faces"))
    return len(loaded.faces) if hasattr(loaded, "faces") else 0


@pytest.mark.skipif(not FILES, reason="3DMF corpus not found (set THREEDMF_CORPUS)")
@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_corpus_exports_load_in_trimesh_with_the_renderers_triangles(path: Path, tmp_path: Path):
    doc = read(path)
    expected = _renderer_triangles(doc)
    for fmt in ("obj", "ply", "stl"):
        try:
            result = export_document(doc, fmt, "out")
        except InteropError as exc:
            assert expected == 0, f"{fmt}: {exc}"
            assert "\n" not in str(exc)
            continue
        assert result.report.counts["triangles"] == expected
        sub = tmp_path / fmt
        sub.mkdir()
        assert _faces(_load(sub, result)) == expected, fmt


def _line_doc() -> Document:
    return Document(roots=[new("Line", vertices=np.array([[0, 0, 0], [1, 1, 1]], np.float32)),
                           new("Point", point=(2.0, 0.0, 0.0))])


def test_stl_and_ply_of_a_lines_only_scene_raise_one_line():
    for fmt in ("stl", "ply"):
        with pytest.raises(InteropError, match="nothing to triangulate") as info:
            export_document(_line_doc(), fmt, "lines")
        assert "\n" not in str(info.value)


def test_obj_keeps_lines_and_points_as_l_and_p():
    result = export_document(_line_doc(), "obj", "lines")
    text = result.files["lines.obj"].decode()
    assert re.search(r"^l 1 2$", text, re.M) and re.search(r"^p 3$", text, re.M)
    mesh_only = trimesh.load(io.BytesIO(result.files["lines.obj"]), file_type="obj", process=False)
    assert mesh_only is not None


def _textured_doc() -> Document:
    """A named, textured TriMesh: UVs (0,0) at the bottom-left corner, a 2x2 image with distinct pixels."""
    rgba = np.array([[[255, 0, 0, 255], [0, 255, 0, 255]], [[0, 0, 255, 255], [255, 255, 0, 128]]], np.uint8)
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)
    tm = new("TriMesh", triangles=np.array([[0, 1, 2], [0, 2, 3]], np.uint32), points=pts, numVertexAttributeTypes=1)
    tm.children.append(new("AttributeArray", attributeType=1, positionOfArray=2, positionInArray=0, values=uv))
    shader = new("TextureShader", children=[new("Shader", uBoundary=1, vBoundary=1), new("PixmapTexture", **encode_image(rgba))])
    tm.children.append(new("AttributeSet", children=[new("DiffuseColor", diffuseColor=(0.2, 0.4, 0.6)), shader]))
    tm.children.append(new("Apple Computer, Inc.:NameElement", children=[new("CString", string=b"my quad")]))
    return Document(roots=[tm])


def test_obj_carries_uvs_unflipped_names_material_and_png(tmp_path: Path):
    doc = _textured_doc()
    result = export_document(doc, "obj", "quad")
    assert list(result.files)[:2] == ["quad.obj", "quad.mtl"]
    text = result.files["quad.obj"].decode()
    assert "o my_quad" in text and "mtllib quad.mtl" in text
    vts = np.array([list(map(float, l.split()[1:])) for l in text.splitlines() if l.startswith("vt ")])
    assert np.array_equal(vts, [[0, 0], [1, 0], [1, 1], [0, 1]])  # 3DMF's v = OBJ's v: no flip
    assert re.search(r"^f 1/1/1 2/2/2 3/3/3$", text, re.M)
    mtl = result.files["quad.mtl"].decode()
    assert "Kd 0.2 0.4 0.6" in mtl and "map_Kd -clamp on quad_tex0.png" in mtl
    from PIL import Image

    png = np.asarray(Image.open(io.BytesIO(result.files["quad_tex0.png"])))
    assert np.array_equal(png, decode_image(doc.roots[0].children[1].children[1].children[1]))
    loaded = _load(tmp_path, result)
    geom = next(iter(loaded.geometry.values())) if isinstance(loaded, trimesh.Scene) else loaded
    assert geom.visual.uv is not None and len(geom.faces) == 2
    assert result.report.counts == {"objects": 1, "triangles": 2, "textures": 1}
    assert object_name(doc, ("0",)) == "my quad"


def test_obj_positions_are_shortest_float32_text():
    pts = np.array([[0.1, 1e-7, -3.4028235e38], [1 / 3, 2.5, 1e10], [0, 1, 0]], np.float32)
    doc = Document(roots=[new("TriMesh", triangles=np.array([[0, 1, 2]], np.uint32), points=pts)])
    text = export_document(doc, "obj", "p").files["p.obj"].decode()
    rows = [l.split()[1:4] for l in text.splitlines() if l.startswith("v ")]
    back = np.array([[float(v) for v in r] for r in rows], np.float64).astype(np.float32)
    assert back.tobytes() == pts.tobytes()


def test_ply_is_binary_little_endian_with_face_colours_and_normals(tmp_path: Path):
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    tm = new("TriMesh", triangles=np.array([[0, 1, 2], [0, 2, 3]], np.uint32), points=pts, numTriangleAttributeTypes=1)
    tm.children.append(new("AttributeArray", attributeType=5, positionOfArray=0, positionInArray=0,
                           values=np.array([[1, 0, 0], [0, 0, 1]], np.float32)))
    result = export_document(Document(roots=[tm]), "ply", "faces")
    data = result.files["faces.ply"]
    assert data.startswith(b"ply\nformat binary_little_endian 1.0\n")
    mesh = _load(tmp_path, result)
    assert len(mesh.faces) == 2
    colours = mesh.visual.vertex_colors[mesh.faces][:, :, :3]
    assert (colours[0] == [255, 0, 0]).all() and (colours[1] == [0, 0, 255]).all()  # each face its own colour
    assert np.allclose(mesh.vertex_normals, [0, 0, 1])


def test_stl_facets_and_losses(tmp_path: Path):
    result = export_document(_textured_doc(), "stl", "quad")
    data = result.files["quad.stl"]
    assert len(data) == 84 + 50 * 2 and not data.startswith(b"solid")
    mesh = _load(tmp_path, result)
    assert len(mesh.faces) == 2 and np.allclose(mesh.face_normals, [0, 0, 1])
    kinds = {loss.feature for loss in result.report.losses}
    assert {"texture-dropped", "colors-dropped"} <= kinds


def test_crease_normals_keep_a_box_flat_and_an_ellipsoid_smooth():
    box = evaluate(Document(roots=[new("Box")])).items[0]
    n = crease_normals(box.points, box.cells)
    tri = box.points[box.cells]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    face /= np.linalg.norm(face, axis=1)[:, None]
    assert np.allclose(n, face[:, None, :], atol=1e-9)  # every corner: its face's own normal
    ball = evaluate(Document(roots=[new("Ellipsoid")])).items[0]
    n = crease_normals(ball.points, ball.cells)
    radial = ball.points[ball.cells]
    radial /= np.linalg.norm(radial, axis=2)[..., None]
    assert np.einsum("ijk,ijk->ij", n, radial).min() > 0.95  # smooth: close to the true sphere normal


def test_loss_report_names_markers_and_dropped_lines():
    marker = new("Marker", location=(0.0, 0.0, 0.0), width=8, height=1, rowBytes=1, image=np.array([255], np.uint8))
    doc = Document(roots=[marker, new("Line", vertices=np.array([[0, 0, 0], [1, 0, 0]], np.float32)), new("Box")])
    obj = export_document(doc, "obj", "m").report
    assert any(l.feature == "marker-as-point" and l.path == "0" for l in obj.losses)
    ply = export_document(doc, "ply", "m").report
    assert {"lines-dropped", "points-dropped"} <= {l.feature for l in ply.losses}
    assert ply.counts["triangles"] == 12 and "12 triangles" in ply.summary()

"""Import of glTF/GLB, OBJ, PLY and STL into 3DMF (threedmf.io.importers via interop.import_path).

* Round trips: corpus file -> GLB (the glTF exporter) / OBJ / PLY -> import -> 3DMF: positions
  bit-equal as float32, UVs and colours equal, textures pixel-equal for 32-bit pixel types, the same
  triangles where the renderer draws them; the result validates with no errors and saves.
* Hand-made files of every format: quads fanned, negative OBJ indices, MTL materials, PLY in ASCII and
  both binary byte orders, ASCII and binary STL, a glTF node hierarchy with TRS transforms, strips,
  samplers and data: URIs.
* Bad input: one-line InteropError (impossible counts refused before allocating) or a loss (missing
  texture, unsupported primitive mode); Hypothesis mutations of small files of each format never let
  anything else escape.
"""
from __future__ import annotations

import base64
import io
import json
import os
import struct
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import corpus_files
from threedmf.io import read, read_bytes, write_bytes
from threedmf.io.interop import InteropError, export_document, import_path
from threedmf.model import Document, new
from threedmf.model.scene import evaluate
from threedmf.model.scene.pixels import decode_image

SCALE = max(float(os.environ.get("THREEDMF_FUZZ_SCALE", "1")), 0.01)
FILES = {p.name: p for p in corpus_files()}
#: Textured game models (32- and 16-bit textures), references drawn twice, face colours, a large plain mesh.
ROUND_TRIP = ["jorio_Bugdom__Ant.3dmf", "jorio_Nanosaur__Rex.3dmf", "jorio_Nanosaur__Title.3dmf",
              "jwwalker_Quesa__Shaders_tx-32bit-little.3dmf", "jwwalker_Quesa__Shaders_tx-16bit-big.3dmf",
              "jwwalker_Quesa__references.3dmf", "jwwalker_Quesa__texture-interference.3dmf",
              "jwwalker_Quesa__Geometry_TriMesh-face-colors-flat.3dmf", "jwwalker_Quesa__F15.3dmf",
              "jorio_Bugdom__Foot.3dmf"]
ROUND_TRIP = [n for n in ROUND_TRIP if n in FILES]


def _write(folder: Path, files: dict[str, bytes]) -> None:
    for name, data in files.items():
        (folder / name).write_bytes(data)


def _tri_items(scene) -> list:
    items = [it for it in scene.items if it.kind == "triangles" and len(it.cells)]
    return sorted(items, key=lambda it: (len(it.cells), *np.round(it.points[it.cells].mean(axis=(0, 1)), 4)))


def _corner_colors(item) -> np.ndarray | None:
    if item.point_colors is not None:
        return item.point_colors[item.cells]
    if item.cell_colors is not None:
        return np.repeat(item.cell_colors[:, None, :], 3, axis=1)
    return None


def _trimeshes(doc) -> list:
    return [n for n in doc.nodes() if n.type is not None and n.type.name == "TriMesh"]


def _glb_positions(data: bytes) -> set[bytes]:
    """Every triangle primitive's POSITION bytes, read straight from the GLB (no importer code)."""
    length = struct.unpack_from("<I", data, 12)[0]
    gl = json.loads(data[20:20 + length])
    blob_at = 20 + length + 8
    out = set()
    for mesh in gl["meshes"]:
        for prim in mesh["primitives"]:
            if prim.get("mode", 4) != 4:
                continue
            acc = gl["accessors"][prim["attributes"]["POSITION"]]
            view = gl["bufferViews"][acc["bufferView"]]
            start = blob_at + view.get("byteOffset", 0) + acc.get("byteOffset", 0)
            assert view.get("byteStride", 12) == 12
            out.add(data[start:start + 12 * acc["count"]])
    return out


def _check_validates(doc) -> None:
    assert not [f for f in doc.findings if f.severity == "error"], doc.findings
    again = read_bytes(write_bytes(doc))
    assert not [f for f in again.findings if f.severity == "error"]


@pytest.mark.skipif(not ROUND_TRIP, reason="3DMF corpus not found (set THREEDMF_CORPUS)")
@pytest.mark.parametrize("name", ROUND_TRIP)
def test_corpus_glb_round_trip(name: str, tmp_path: Path):
    original = read(FILES[name])
    result = export_document(original, "glb", "model")
    _write(tmp_path, result.files)
    doc, report = import_path(tmp_path / "model.glb")
    _check_validates(doc)
    # positions: bit-equal float32, each primitive's POSITION as a TriMesh's points
    glb = _glb_positions(result.files["model.glb"])
    meshes = _trimeshes(doc)
    assert {np.asarray(m["points"], np.float32).tobytes() for m in meshes} == glb
    assert report.counts["triangles"] == result.report.counts["triangles"]
    # each glTF image is stored once, however many meshes use it (References to its TextureShader)
    gl_json = json.loads(result.files["model.glb"][20:20 + struct.unpack_from("<I", result.files["model.glb"], 12)[0]])
    assert report.counts["textures"] <= len(gl_json.get("images", []))
    # what the renderer draws: the same triangles, UVs, colours and textures
    before, after = _tri_items(evaluate(original)), _tri_items(evaluate(doc))
    assert len(before) == len(after)
    for a, b in zip(before, after):
        assert len(a.cells) == len(b.cells)
        assert np.allclose(a.points[a.cells], b.points[b.cells], rtol=1e-6, atol=1e-6 * max(1.0, np.abs(a.points).max()))
        if a.texture is not None and a.uvs is not None and a.uv_transform is None:
            assert b.uvs is not None and np.allclose(a.uvs[a.cells], b.uvs[b.cells], atol=1e-6)
            assert b.texture is not None
            if int(a.texture.fields["pixelType"]) in (0, 1):  # 32-bit: pixel-equal
                assert np.array_equal(decode_image(a.texture), decode_image(b.texture))
            else:  # 16-bit: equal after expansion to 8 bits per channel
                assert np.array_equal(decode_image(a.texture)[..., :3], decode_image(b.texture)[..., :3])
        ca = _corner_colors(a)
        if ca is not None and a.texture is None:
            cb = _corner_colors(b)
            assert cb is not None and np.allclose(ca, cb, atol=1e-6)
        elif a.texture is None:
            assert np.allclose(a.material.diffuse, b.material.diffuse, atol=1e-6)
    lo, hi = evaluate(original).bounds()
    lo2, hi2 = evaluate(doc).bounds()
    tri_pts = np.concatenate([it.points[it.cells].reshape(-1, 3) for it in before])
    assert np.allclose(lo2, tri_pts.min(axis=0), atol=1e-5) and np.allclose(hi2, tri_pts.max(axis=0), atol=1e-5)


@pytest.mark.skipif(not ROUND_TRIP, reason="3DMF corpus not found (set THREEDMF_CORPUS)")
@pytest.mark.parametrize("fmt", ["obj", "ply", "stl"])
def test_corpus_mesh_format_round_trip(fmt: str, tmp_path: Path):
    for name in ROUND_TRIP:
        original = read(FILES[name])
        result = export_document(original, fmt, "model")
        folder = tmp_path / name
        folder.mkdir()
        _write(folder, result.files)
        doc, report = import_path(folder / result.main_name)
        _check_validates(doc)
        assert report.counts["triangles"] == result.report.counts["triangles"], name
        before = np.concatenate([np.asarray(it.points, np.float32)[it.cells].reshape(-1, 3)
                                 for it in _tri_items(evaluate(original))])
        after = np.concatenate([np.asarray(m["points"], np.float32)[np.asarray(m["triangles"], np.int64)].reshape(-1, 3)
                                for m in _trimeshes(doc)])
        # every drawn corner comes back bit-equal (as float32), in some order
        assert np.array_equal(np.unique(before, axis=0), np.unique(after, axis=0)), name
        if fmt == "obj":
            textured = [it for it in evaluate(original).items if it.texture is not None and it.uvs is not None]
            if textured and int(textured[0].texture.fields["pixelType"]) in (0, 1):
                got = [decode_image(n) for n in doc.nodes() if n.type is not None and n.type.name == "PixmapTexture"]
                assert any(np.array_equal(decode_image(textured[0].texture), g) for g in got), name


# ----------------------------------------------------------------------------------------- hand-made files

def _png(rgba: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgba, "RGBA").save(buf, "PNG")
    return buf.getvalue()


RGBA = np.array([[[255, 0, 0, 255], [0, 255, 0, 128]], [[0, 0, 255, 255], [255, 255, 255, 0]]], np.uint8)


def test_obj_groups_materials_quads_negative_indices(tmp_path: Path):
    (tmp_path / "t.png").write_bytes(_png(RGBA))
    (tmp_path / "m.mtl").write_text("newmtl red\nKd 1 0 0\nKs 0.2 0.2 0.2\nNs 30\nd 0.5\nmap_Kd -clamp on t.png\n"
                                    "newmtl lost\nKd 0 1 0\nmap_Kd nowhere.png\n")
    (tmp_path / "a.obj").write_text(
        "mtllib m.mtl\n# a comment\r\n"
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
        "g quad\nusemtl red\nf 1/1/1 2/2/1 3/3/1 4/4/1\n"
        "g tri\nusemtl lost\nv 5 5 5\nf -1 -3 -2\n")
    doc, report = import_path(tmp_path / "a.obj")
    _check_validates(doc)
    quad, tri = _trimeshes(doc)
    assert quad["numTriangles"] == 2 and tri["numTriangles"] == 1
    assert np.array_equal(tri["points"], np.array([[1, 1, 0], [0, 1, 0], [5, 5, 5]], np.float32))  # v3, v4, v5
    scene = evaluate(doc)
    item = next(it for it in scene.items if len(it.cells) == 2)
    assert item.material.diffuse == pytest.approx((1, 0, 0)) and item.material.opacity == pytest.approx(0.5)
    assert item.wrap == (1, 1) and np.array_equal(decode_image(item.texture), RGBA)
    assert np.allclose(item.uvs[np.argsort(item.point_parts)], [[0, 0], [1, 0], [1, 1], [0, 1]])  # not flipped
    assert {"polygons-triangulated", "texture-missing"} <= {l.feature for l in report.losses}
    names = [n.children[0]["string"] for n in doc.nodes() if n.type is not None and n.type.name.endswith("NameElement")]
    assert names == [b"quad", b"tri"]


def test_concave_faces_are_ear_clipped(tmp_path: Path):
    # an arrow head: corner 3 is reflex, so a fan from corner 0 would cover area outside the face
    (tmp_path / "c.obj").write_text("v 0 0 0\nv 4 0 0\nv 4 4 0\nv 2 1 0\nv 0 4 0\nv 10 0 0\nv 11 0 0\nv 11 1 0\nv 10 1 0\n"
                                    "f 2 3 4 5 1\nf 6 7 8 9\n")
    doc, report = import_path(tmp_path / "c.obj")
    _check_validates(doc)
    (mesh,) = _trimeshes(doc)
    p = np.asarray(mesh["points"], np.float64)[np.asarray(mesh["triangles"], np.int64)]
    signed = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] / 2
    assert len(signed) == 5 and (signed > 0).all()  # every triangle keeps the face's winding
    assert signed[:3].sum() == pytest.approx(16 - 6) and signed[3:].sum() == pytest.approx(1)  # exactly the areas
    assert any("1 concave" in l.detail for l in report.losses)


def _ply_vertices() -> tuple[np.ndarray, np.ndarray]:
    pts = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0], [1, 2, 0]], np.float32)
    rgb = np.array([[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255], [0, 0, 0]], np.uint8)
    return pts, rgb


@pytest.mark.parametrize("order", ["ascii", "<", ">"])
def test_ply_ascii_and_both_binary_orders(order: str, tmp_path: Path):
    pts, rgb = _ply_vertices()
    kind = {"ascii": "ascii", "<": "binary_little_endian", ">": "binary_big_endian"}[order]
    head = (f"ply\nformat {kind} 1.0\ncomment made by hand\nelement vertex 5\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
            "element face 2\nproperty list uchar int vertex_indices\nelement extra 1\nproperty short k\nend_header\n").encode()
    if order == "ascii":
        body = "".join(f"{x} {y} {z} {r} {g} {b}\n" for (x, y, z), (r, g, b) in zip(pts, rgb)) + "4 0 1 2 3\n3 3 2 4\n7\n"
        data = head + body.encode()
    else:
        vdt = np.dtype([("p", order + "f4", 3), ("c", "u1", 3)])
        v = np.empty(5, vdt)
        v["p"], v["c"] = pts, rgb
        quad = np.array([4], "u1").tobytes() + np.array([0, 1, 2, 3], order + "i4").tobytes()
        tri = np.array([3], "u1").tobytes() + np.array([3, 2, 4], order + "i4").tobytes()
        data = head + v.tobytes() + quad + tri + np.array([7], order + "i2").tobytes()
    (tmp_path / "h.ply").write_bytes(data)
    doc, report = import_path(tmp_path / "h.ply")
    _check_validates(doc)
    (mesh,) = _trimeshes(doc)
    assert mesh["numTriangles"] == 3 and np.array_equal(mesh["points"], pts)
    colours = next(c for c in mesh.children if c.type.name == "AttributeArray")["values"]
    assert np.allclose(colours, rgb / 255.0)
    assert {"polygons-triangulated", "element-skipped"} <= {l.feature for l in report.losses}


def _stl_triangles() -> np.ndarray:
    return np.array([[[0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0, 0, 0], [1, 1, 0], [0, 1, 0]]], np.float32)


@pytest.mark.parametrize("kind", ["ascii", "binary"])
def test_stl_welds_corners(kind: str, tmp_path: Path):
    tris = _stl_triangles()
    if kind == "ascii":
        facets = "".join("  facet normal 0 0 1\n    outer loop\n" + "".join(f"      vertex {x} {y} {z}\n" for x, y, z in t)
                         + "    endloop\n  endfacet\n" for t in tris)
        data = f"solid plate\n{facets}endsolid plate\n".encode()
    else:
        rec = np.zeros(2, np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
        rec["v"] = tris
        data = b"solid-looking header but binary".ljust(80) + struct.pack("<I", 2) + rec.tobytes()
    (tmp_path / "p.stl").write_bytes(data)
    doc, _ = import_path(tmp_path / "p.stl")
    _check_validates(doc)
    (mesh,) = _trimeshes(doc)
    assert mesh["numPoints"] == 4 and mesh["numTriangles"] == 2
    assert np.array_equal(np.asarray(mesh["points"])[np.asarray(mesh["triangles"], np.int64)], tris)


def _gltf_doc(tmp_path: Path, *, external: bool = False) -> Path:
    """A glTF with a parent node (translation + rotation) holding a scaled child with a textured quad,
    a triangle strip and a LINES primitive; buffers and image as data: URIs (or an external .bin)."""
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)  # glTF: v = 0 at the top
    idx = np.array([0, 1, 2, 0, 2, 3], np.uint16)
    strip = np.array([0, 1, 3, 2], np.uint16)
    blob = pts.tobytes() + uv.tobytes() + idx.tobytes() + strip.tobytes()
    uri = "quad.bin" if external else "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    if external:
        (tmp_path / "quad.bin").write_bytes(blob)
    gl = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "parent", "translation": [10, 0, 0], "rotation": [0, 0, 0.7071068, 0.7071068], "children": [1]},
                  {"name": "child", "scale": [2, 2, 2], "mesh": 0}],
        "meshes": [{"name": "quad", "primitives": [
            {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0},
            {"attributes": {"POSITION": 0}, "indices": 3, "mode": 5},
            {"attributes": {"POSITION": 0}, "mode": 1}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1], "baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"wrapS": 33071, "wrapT": 10497}],
        "images": [{"uri": "data:image/png;base64," + base64.b64encode(_png(RGBA)).decode()}],
        "buffers": [{"byteLength": len(blob), "uri": uri}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                        {"buffer": 0, "byteOffset": 80, "byteLength": 12}, {"buffer": 0, "byteOffset": 92, "byteLength": 8}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
                      {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"},
                      {"bufferView": 3, "componentType": 5123, "count": 4, "type": "SCALAR"}],
    }
    path = tmp_path / "scene.gltf"
    path.write_text(json.dumps(gl))
    return path


@pytest.mark.parametrize("external", [False, True])
def test_gltf_hierarchy_transforms_strips_textures(external: bool, tmp_path: Path):
    doc, report = import_path(_gltf_doc(tmp_path, external=external))
    _check_validates(doc)
    (parent,) = doc.roots
    assert parent.type.name == "DisplayGroup"
    assert [m.type_name for m in parent.members] == ["Translate", "Quaternion", "DisplayGroup"]
    child = parent.members[2]
    assert [m.type_name for m in child.members] == ["Scale", "TriMesh", "TriMesh"]
    scene = evaluate(doc)
    quad = next(it for it in scene.items if it.texture is not None)
    # world = T R S p: scale 2, a quarter turn about z, then +10 in x
    expected = np.array([[10, 0, 0], [10, 2, 0], [8, 2, 0], [8, 0, 0]], np.float64)
    assert np.allclose(quad.points[np.argsort(quad.point_parts)], expected, atol=1e-6)
    assert np.allclose(quad.uvs[np.argsort(quad.point_parts)], [[0, 0], [1, 0], [1, 1], [0, 1]])  # v flipped back
    assert quad.wrap == (1, 0) and np.array_equal(decode_image(quad.texture), RGBA)
    strip = next(it for it in scene.items if it.texture is None)
    assert len(strip.cells) == 2
    kinds = {l.feature for l in report.losses}
    assert {"primitive-skipped", "strip-converted"} <= kinds
    names = {n.children[0]["string"] for n in doc.nodes() if n.type is not None and n.type.name.endswith("NameElement")}
    assert {b"parent", b"child"} <= names


def test_glb_of_a_made_document_keeps_vertex_colours_and_normals(tmp_path: Path):
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    tm = new("TriMesh", triangles=np.array([[0, 1, 2]], np.uint32), points=pts, numVertexAttributeTypes=2)
    tm.children.append(new("AttributeArray", attributeType=5, positionOfArray=2, positionInArray=0,
                           values=np.array([[1, 0, 0], [0, 1, 0], [0.25, 0.5, 0.75]], np.float32)))
    tm.children.append(new("AttributeArray", attributeType=3, positionOfArray=2, positionInArray=1,
                           values=np.array([[0, 0, 1]] * 3, np.float32)))
    result = export_document(Document(roots=[tm]), "glb", "c")
    _write(tmp_path, result.files)
    doc, _ = import_path(tmp_path / "c.glb")
    item = evaluate(doc).items[0]
    assert np.allclose(item.point_colors[np.argsort(item.point_parts)], [[1, 0, 0], [0, 1, 0], [0.25, 0.5, 0.75]])
    assert np.allclose(item.normals, [0, 0, 1])


# ----------------------------------------------------------------------------------------- bad input

def _one_line(exc: BaseException) -> str:
    text = str(exc)
    assert text and "\n" not in text and "Traceback" not in text
    return text


def test_absurd_ply_count_is_refused_before_allocating(tmp_path: Path):
    path = tmp_path / "huge.ply"
    path.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
                     b"property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                     b"end_header\n" + b"\0" * 64)
    t = time.perf_counter()
    with pytest.raises(InteropError) as info:
        import_path(path)
    assert time.perf_counter() - t < 1.0
    assert "1000000000000" in _one_line(info.value)
    path.write_bytes(path.read_bytes().replace(b"1000000000000", b"1000000"))  # plausible, but the data is not there
    with pytest.raises(InteropError, match="bytes left"):
        import_path(path)


@pytest.mark.parametrize("name,data,match", [
    ("bad.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "names v 9"),
    ("bad.obj", b"v 0 0 zero\nf 1 2 3\n", "line 1"),
    ("bad.obj", b"v 0 0 0\nf 1 2\n", "3 or more corners"),
    ("none.obj", b"# nothing\n", "no faces"),
    ("bad.stl", b"\0" * 80 + struct.pack("<I", 5) + b"\0" * 50, "claims 5"),
    ("bad.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n2\n", "claims 3"),
    ("bad.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                + np.zeros(9, "<f4").tobytes() + b"\x03" + np.array([0, 1, 7], "<i4").tobytes(), "names vertex 7"),
    ("bad.gltf", b"{not json", "not a readable glTF"),
    ("bad.glb", b"glTF\x02\0\0\0\xff\0\0\0", "GLB header says 255 bytes"),
    ("bad.glb", b"glTF\x01\0\0\0\x0c\0\0\0", "version 1"),
    ("bad.glb", b"glTF\x02\0\0\0\x18\0\0\0\x04\0\0\0JSON{no}", "not a readable glTF"),
    ("bad.xyz", b"", "unknown extension"),
])
def test_bad_input_is_one_line(name: str, data: bytes, match: str, tmp_path: Path):
    (tmp_path / name).write_bytes(data)
    with pytest.raises(InteropError, match=match) as info:
        import_path(tmp_path / name)
    _one_line(info.value)


def test_gltf_accessor_past_its_buffer_and_missing_bin(tmp_path: Path):
    path = _gltf_doc(tmp_path, external=True)
    gl = json.loads(path.read_text())
    gl["accessors"][0]["count"] = 10**9
    path.write_text(json.dumps(gl))
    with pytest.raises(InteropError, match="accessor 0"):
        import_path(path)
    path = _gltf_doc(tmp_path, external=True)
    (tmp_path / "quad.bin").unlink()
    with pytest.raises(InteropError, match="buffer 0"):
        import_path(path)


def test_missing_external_texture_is_a_loss(tmp_path: Path):
    path = _gltf_doc(tmp_path)
    gl = json.loads(path.read_text())
    gl["images"][0] = {"uri": "gone.png"}
    path.write_text(json.dumps(gl))
    doc, report = import_path(path)
    _check_validates(doc)
    assert any(l.feature == "texture-missing" and "gone.png" in l.detail for l in report.losses)
    assert all(it.texture is None for it in evaluate(doc).items)


# ----------------------------------------------------------------------------------------- fuzz

def _seeds() -> dict[str, bytes]:
    with tempfile.TemporaryDirectory() as tmp:
        gltf = _gltf_doc(Path(tmp)).read_bytes()
    glb = export_document(Document(roots=[new("Box")]), "glb", "b").files["b.glb"]
    ply = export_document(Document(roots=[new("Box")]), "ply", "b").files["b.ply"]
    ply_ascii = (b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                 b"element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")
    obj = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 1\nvn 0 0 1\ng a\nf 1/1/1 2/2/1 3/2/1 4/1/1\nf -1 -2 -3\n"
    stl_bin = export_document(Document(roots=[new("Box")]), "stl", "b").files["b.stl"]
    stl_ascii = b"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n"
    return {"gltf": gltf, "glb": glb, "ply": ply, "ply_ascii": ply_ascii, "obj": obj, "stl": stl_bin, "stl_ascii": stl_ascii}


SEEDS = _seeds()


@st.composite
def _mutated(draw, seed: bytes) -> bytes:
    data = bytearray(seed)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["flip", "cut", "insert", "digit"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "flip" and data:
            data[at] = draw(st.integers(0, 255))
        elif op == "cut":
            del data[at:at + draw(st.integers(1, 64))]
        elif op == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=16))
        elif data:
            data[at:at + 1] = draw(st.sampled_from([b"9", b"-", b"99999999999", b"/", b" ", b"\n", b"e", b"nan"]))
    return bytes(data)


def _import_must_behave(kind: str, data: bytes) -> None:
    ext = kind.split("_")[0]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"fuzz.{ext}"
        path.write_bytes(data)
        try:
            doc, _report = import_path(path)
        except InteropError as exc:
            text = _one_line(exc)
            assert f"malformed {ext.upper()} file (" not in text, f"the importer's safety net caught: {text}"
            return
        assert not [f for f in doc.findings if f.severity == "error"]
        write_bytes(doc)


@pytest.mark.parametrize("kind", sorted(SEEDS))
def test_fuzzed_files_only_ever_raise_interop_error(kind: str):
    @settings(max_examples=max(1, int(25 * SCALE)), deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(_mutated(SEEDS[kind]))
    def run(data: bytes) -> None:
        _import_must_behave(kind, data)

    _import_must_behave(kind, SEEDS[kind])  # the seed itself imports
    run()

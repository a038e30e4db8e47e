"""glTF/GLB export: every corpus file validates (Khronos validator) and matches the renderer; each 3DMF
feature lands where glTF says it should (UV flip, alpha modes, samplers, texture transforms, LINES/POINTS,
camera, lights, instancing, names and extras), and what cannot be carried is in the loss report."""
from __future__ import annotations

import io
import json
import math
import struct
import zlib

import numpy as np
import pygltflib
import pytest

from threedmf.io import read, read_bytes
from threedmf.io.gltf_export import EXTRAS_PATH, EXTRAS_TYPE, crease_normals, export_gltf
from threedmf.io.interop import ExportResult, InteropError, LossReport, export_document
from threedmf.io.png import encode_png
from threedmf.model.scene import evaluate
from tests.conftest import corpus_files
from tests.gltf_validator import errors_of, validate_many, validator_skip_reason

HEADER = "3DMetafile ( 1 6 Normal toc> )\n"
SQUARE = """TriMesh ( 2 0 0 0 4 1  0 1 2  0 2 3  0 0 0  1 0 0  1 1 0  0 1 0  0 0 0 1 1 0 False )
    AttributeArray ( 1 0 2 0 0  0 0  1 0  1 1  0 1 )"""


def doc_of(body: str):
    return read_bytes((HEADER + body).encode())


def glb(doc, name: str = "t") -> tuple[pygltflib.GLTF2, ExportResult]:
    res = export_document(doc, "glb", name)
    assert list(res.files) == [f"{name}.glb"]
    return pygltflib.GLTF2.load_from_bytes(res.files[f"{name}.glb"]), res


DTYPES = {5126: np.float32, 5125: np.uint32, 5123: np.uint16}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def data(gl: pygltflib.GLTF2, index: int) -> np.ndarray:
    acc = gl.accessors[index]
    view = gl.bufferViews[acc.bufferView]
    blob = gl.binary_blob()
    raw = blob[view.byteOffset + (acc.byteOffset or 0):view.byteOffset + view.byteLength]
    arr = np.frombuffer(raw, DTYPES[acc.componentType], count=acc.count * WIDTH[acc.type])
    return arr.reshape(acc.count, -1) if WIDTH[acc.type] > 1 else arr


def image_rgba(gl: pygltflib.GLTF2, index: int) -> np.ndarray:
    from PIL import Image
    view = gl.bufferViews[gl.images[index].bufferView]
    png = gl.binary_blob()[view.byteOffset:view.byteOffset + view.byteLength]
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGBA"))


def texture_doc(pixel_type: str, row_bytes: int, hexdata: str, shader: str = "", uv_transform: str = "") -> str:
    return f"""Container ( {SQUARE}
        Container ( AttributeSet ( ) Container ( TextureShader ( ) {shader} {uv_transform}
            PixmapTexture ( 2 2 {row_bytes} {32 if row_bytes == 8 else 16} {pixel_type} BigEndian BigEndian {hexdata} ) ) ) )"""


# ------------------------------------------------------------------------------------------------------
# the corpus, validated in one batch
@pytest.fixture(scope="module")
def corpus_exports(tmp_path_factory) -> dict:
    files = corpus_files()
    if not files:
        pytest.skip("3DMF corpus not found (set THREEDMF_CORPUS)")
    out = tmp_path_factory.mktemp("glb")
    exported: dict = {}
    for f in files:
        try:
            doc = read(f)
        except Exception as exc:  # noqa: BLE001 - unreadable corpus files are the readers' tests' business
            exported[f] = ("unreadable", exc)
            continue
        res = export_document(doc, "glb", f.stem)
        target = out / next(iter(res.files))
        target.write_bytes(res.files[target.name])
        exported[f] = (target, res, doc)
    reason = validator_skip_reason()
    reports = {} if reason else validate_many([v[0] for v in exported.values() if v[0] != "unreadable"])
    return {"exports": exported, "validation": reports, "skip": reason}


def test_corpus_file_exports_valid_glb_equal_to_the_renderer(corpus_file, corpus_exports):
    import trimesh
    entry = corpus_exports["exports"][corpus_file]
    if entry[0] == "unreadable":
        pytest.skip(f"not readable: {entry[1]}")
    target, res, doc = entry
    if corpus_exports["skip"] is None:
        report = corpus_exports["validation"][str(target)]
        assert report["issues"]["numErrors"] == 0, errors_of(report)
    scene = evaluate(doc)
    tris = [it for it in scene.items if it.kind == "triangles" and len(it.cells)]
    n_tri = sum(len(it.cells) for it in tris)
    assert res.report.counts["triangles"] == n_tri
    loaded = trimesh.load(io.BytesIO(target.read_bytes()), file_type="glb", process=False, force="scene")
    meshes = [m for m in loaded.dump() if isinstance(m, trimesh.Trimesh)]
    assert sum(len(m.faces) for m in meshes) == n_tri
    if tris:
        used = np.concatenate([it.points[np.unique(it.cells)] for it in tris])
        got = np.concatenate([m.vertices[np.unique(m.faces)] for m in meshes])
        scale = max(float(np.abs(used).max()), 1e-12)
        np.testing.assert_allclose(got.min(axis=0), used.min(axis=0), rtol=0, atol=2e-6 * scale)
        np.testing.assert_allclose(got.max(axis=0), used.max(axis=0), rtol=0, atol=2e-6 * scale)
    assert res.report.status == "ok"
    json.dumps(res.report.to_dict())


def test_corpus_textured_files_as_gltf_with_files_beside(corpus_file_list, tmp_path):
    reason = validator_skip_reason()
    if reason:
        pytest.skip(reason)
    written = []
    for f in corpus_file_list:
        if "tx-" not in f.name and "Ant" not in f.name:
            continue
        res = export_document(read(f), "gltf", f.stem)
        main = next(iter(res.files))
        assert main == f"{f.stem}.gltf" and f"{f.stem}.bin" in res.files
        pngs = [k for k in res.files if k.endswith(".png")]
        assert len(pngs) == res.report.counts["textures"]
        for name, blob in res.files.items():
            (tmp_path / name).write_bytes(blob)
        written.append(tmp_path / main)
    assert written
    for path, report in validate_many(written).items():
        assert report["issues"]["numErrors"] == 0, (path, errors_of(report))
        assert not any(m["code"] == "IO_ERROR" for m in report["issues"]["messages"])


def test_validator_reports_errors_in_a_broken_file(tmp_path):
    reason = validator_skip_reason()
    if reason:
        pytest.skip(reason)
    data_ = export_document(doc_of(SQUARE), "glb", "b").files["b.glb"]
    gl = pygltflib.GLTF2.load_from_bytes(data_)
    gl.accessors[0].count += 100  # runs past its buffer view
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"".join(gl.save_to_bytes()))
    assert validate_many([bad])[str(bad)]["issues"]["numErrors"] > 0


# ------------------------------------------------------------------------------------------------------
# geometry, normals, UVs, colours
def test_uv_v_is_flipped_and_positions_are_the_renderers():
    gl, _ = glb(doc_of(texture_doc("RGB32", 8, "0x00FF000000FF000000FF000000FF0000")))
    prim = gl.meshes[0].primitives[0]
    pos, uv = data(gl, prim.attributes.POSITION), data(gl, prim.attributes.TEXCOORD_0)
    # each written vertex keeps its 3DMF UV with v' = 1 - v (x = u, y = v in this square)
    np.testing.assert_allclose(uv[:, 0], pos[:, 0])
    np.testing.assert_allclose(uv[:, 1], 1.0 - pos[:, 1])
    assert gl.accessors[prim.attributes.POSITION].min == [0.0, 0.0, 0.0]
    assert gl.accessors[prim.attributes.POSITION].max == [1.0, 1.0, 0.0]


def test_texture_image_rows_keep_the_3dmf_orientation():
    # top row red, bottom row blue: 3DMF v = 0 is the bottom row, glTF v' = 0 the top row: same picture
    gl, _ = glb(doc_of(texture_doc("RGB32", 8, "0x00FF000000FF0000000000FF000000FF")))
    rgba = image_rgba(gl, 0)
    assert tuple(rgba[0, 0]) == (255, 0, 0, 255) and tuple(rgba[1, 1]) == (0, 0, 255, 255)


def test_box_gets_creased_normals_and_a_sphere_smooth_ones():
    gl, _ = glb(doc_of("Box ( 1 0 0  0 1 0  0 0 1  0 0 0 )"))
    prim = gl.meshes[0].primitives[0]
    n = data(gl, prim.attributes.NORMAL)
    assert len(data(gl, prim.attributes.POSITION)) == 24  # 8 corners x 3 faces: every edge is a crease
    np.testing.assert_allclose(np.abs(n).max(axis=1), 1.0, atol=1e-6)  # axis-aligned face normals
    gl, _ = glb(doc_of("Ellipsoid ( 0 0 1  1 0 0  0 1 0  0 0 0 )"))
    prim = gl.meshes[0].primitives[0]
    pos, n = data(gl, prim.attributes.POSITION), data(gl, prim.attributes.NORMAL)
    radial = pos / np.linalg.norm(pos, axis=1, keepdims=True)
    assert float(np.einsum("ij,ij->i", radial, n).min()) > 0.95


def test_crease_normals_split_only_sharp_edges():
    # two triangles folded by 90 degrees share an edge: split; folded by 10 degrees: shared
    def fold(deg):
        a = math.radians(deg)
        pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -math.cos(a), math.sin(a)]], float)
        return crease_normals(pts, np.array([[0, 1, 2], [0, 3, 1]]))
    src, normals, cells = fold(90)
    assert len(src) == 6 and cells.shape == (2, 3)
    src, normals, cells = fold(10)
    assert len(src) == 4
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)


def test_flat_interpolation_writes_no_normals_and_the_files_normals_are_kept():
    gl, _ = glb(doc_of("InterpolationStyle ( None ) Box ( 1 0 0  0 1 0  0 0 1  0 0 0 )"))
    assert gl.meshes[0].primitives[0].attributes.NORMAL is None
    gl, _ = glb(doc_of("""Container ( TriMesh ( 1 0 0 0 3 1  0 1 2  0 0 0  1 0 0  0 1 0  0 0 0 1 1 0 False )
        AttributeArray ( 3 0 2 0 0  0 0 1  0 0.6 0.8  0 0 1 ) )"""))
    prim = gl.meshes[0].primitives[0]
    np.testing.assert_allclose(data(gl, prim.attributes.NORMAL)[1], [0, 0.6, 0.8], atol=1e-6)
    assert len(data(gl, prim.attributes.POSITION)) == 3


def test_vertex_and_face_colours_become_color_0():
    gl, _ = glb(doc_of("""Container ( TriMesh ( 1 0 0 0 3 1  0 1 2  0 0 0  1 0 0  0 1 0  0 0 0 1 1 0 False )
        AttributeArray ( 5 0 2 0 0  1 0 0  0 1 0  0 0 1 ) )"""))
    prim = gl.meshes[0].primitives[0]
    cols, pos = data(gl, prim.attributes.COLOR_0), data(gl, prim.attributes.POSITION)
    corner = {tuple(p): tuple(c) for p, c in zip(pos.round(6), cols.round(6))}
    assert corner[(1.0, 0.0, 0.0)] == (0.0, 1.0, 0.0)
    gl, _ = glb(doc_of("""Container ( TriMesh ( 2 1 0 0 4 0  0 1 2  0 2 3  0 0 0  1 0 0  1 1 0  0 1 0  0 0 0 1 1 0 False )
        AttributeArray ( 5 0 0 0 0  1 0 0  0 0 1 ) )"""))
    prim = gl.meshes[0].primitives[0]
    cols = data(gl, prim.attributes.COLOR_0)
    idx = data(gl, prim.indices).reshape(-1, 3)
    assert {tuple(c) for c in cols[idx[0]]} == {(1.0, 0.0, 0.0)} and {tuple(c) for c in cols[idx[1]]} == {(0.0, 0.0, 1.0)}


# ------------------------------------------------------------------------------------------------------
# materials, textures, samplers, transforms
def test_materials_from_diffuse_specular_emissive_and_transparency():
    gl, _ = glb(doc_of("""Container ( Triangle ( 0 0 0 1 0 0 0 1 0 ) Container ( AttributeSet ( ) DiffuseColor ( 0.2 0.4 0.6 )
        SpecularColor ( 1 0 0 ) SpecularControl ( 30 ) TransparencyColor ( 0.5 0.5 0.5 ) EmissiveColor ( 0 0.25 0 ) ) )"""))
    m = gl.materials[gl.meshes[0].primitives[0].material]
    np.testing.assert_allclose(m.pbrMetallicRoughness.baseColorFactor, [0.2, 0.4, 0.6, 0.5], atol=1e-6)
    assert m.alphaMode == "BLEND" and m.emissiveFactor == [0.0, 0.25, 0.0]
    assert m.extensions["KHR_materials_specular"]["specularColorFactor"] == [1.0, 0.0, 0.0]
    assert m.pbrMetallicRoughness.roughnessFactor == pytest.approx(math.sqrt(2 / 32))
    gl, _ = glb(doc_of("NULLIllumination ( ) Triangle ( 0 0 0 1 0 0 0 1 0 )"))
    m = gl.materials[0]
    assert "KHR_materials_unlit" in m.extensions and m.alphaMode == "OPAQUE"
    assert "KHR_materials_unlit" in gl.extensionsUsed


@pytest.mark.parametrize("pixel_type,row_bytes,hexdata,mode,loss", [
    ("RGB16", 4, "0x7C00001F7C00001F", "OPAQUE", "pixel-type-converted"),
    ("ARGB16", 4, "0xFC00001FFC00801F", "MASK", "pixel-type-converted"),   # one pixel's alpha bit is 0
    ("ARGB32", 8, "0x80FF0000FF00FF00FF0000FFFFFFFFFF", "BLEND", None),   # half-transparent pixel
    ("ARGB32", 8, "0xFFFF0000FF00FF00FF0000FFFFFFFFFF", "OPAQUE", "pixel-type-converted"),  # alpha all opaque
])
def test_alpha_mode_follows_the_pixel_type(pixel_type, row_bytes, hexdata, mode, loss):
    gl, res = glb(doc_of(texture_doc(pixel_type, row_bytes, hexdata)))
    m = gl.materials[gl.meshes[0].primitives[0].material]
    assert m.alphaMode == mode
    assert (m.alphaCutoff == 0.5) == (mode == "MASK")
    rgba = image_rgba(gl, 0)
    if mode == "MASK":
        assert set(np.unique(rgba[..., 3])) == {0, 255}
    if mode == "BLEND":
        assert rgba[0, 0, 3] == 0x80
    assert ([x.feature for x in res.report.losses if x.feature == "pixel-type-converted"] != []) == (loss is not None)
    assert res.report.counts["textures"] == 1


@pytest.mark.parametrize("bounds,expect", [("Wrap Wrap", (10497, 10497)), ("Clamp Wrap", (33071, 10497)),
                                           ("Wrap Clamp", (10497, 33071)), ("Clamp Clamp", (33071, 33071))])
def test_sampler_wrap_per_axis(bounds, expect):
    gl, _ = glb(doc_of(texture_doc("RGB32", 8, "0x00FF000000FF000000FF000000FF0000", shader=f"Shader ( {bounds} )")))
    tex = gl.textures[gl.materials[0].pbrMetallicRoughness.baseColorTexture.index]
    s = gl.samplers[tex.sampler]
    assert (s.wrapS, s.wrapT) == expect


def _khr_apply(ext: dict, uv: np.ndarray) -> np.ndarray:
    """KHR_texture_transform as the extension's spec defines it: T * R * S."""
    sx, sy = ext.get("scale", [1, 1])
    r = ext.get("rotation", 0.0)
    ox, oy = ext.get("offset", [0, 0])
    rot = np.array([[math.cos(r), math.sin(r)], [-math.sin(r), math.cos(r)]])
    return (rot @ (np.diag([sx, sy]) @ uv.T)).T + [ox, oy]


@pytest.mark.parametrize("matrix", ["2 0 0  0 3 0  0.25 0.5 1", "0 1 0  -1 0 0  0 0 1", "0.5 0.5 0  -0.5 0.5 0  0.1 0 1",
                                    "-1 0 0  0 1 0  1 0 1"])
def test_shader_uv_transform_as_khr_texture_transform(matrix):
    gl, res = glb(doc_of(texture_doc("RGB32", 8, "0x00FF000000FF000000FF000000FF0000",
                                     uv_transform=f"ShaderUVTransform ( {matrix} )")))
    info = gl.materials[0].pbrMetallicRoughness.baseColorTexture
    ext = info.extensions["KHR_texture_transform"]
    assert "KHR_texture_transform" in gl.extensionsUsed
    prim = gl.meshes[0].primitives[0]
    gl_uv = data(gl, prim.attributes.TEXCOORD_0).astype(np.float64)
    # what 3DMF samples: T applied to (u, v) as a row vector, then looked up with v flipped
    t = np.array(matrix.split(), float).reshape(3, 3)
    uv3 = np.column_stack([gl_uv[:, 0], 1 - gl_uv[:, 1], np.ones(len(gl_uv))]) @ t
    expected = np.column_stack([uv3[:, 0], 1 - uv3[:, 1]])
    np.testing.assert_allclose(_khr_apply(ext, gl_uv), expected, atol=1e-5)
    assert not [x for x in res.report.losses if x.feature == "uv-transform-baked"]


def test_shearing_uv_transform_is_baked_into_the_uvs_and_reported():
    gl, res = glb(doc_of(texture_doc("RGB32", 8, "0x00FF000000FF000000FF000000FF0000",
                                     uv_transform="ShaderUVTransform ( 1 0 0  1 1 0  0 0 1 )")))
    assert gl.materials[0].pbrMetallicRoughness.baseColorTexture.extensions in ({}, None)
    assert [x.feature for x in res.report.losses].count("uv-transform-baked") == 1
    prim = gl.meshes[0].primitives[0]
    pos, uv = data(gl, prim.attributes.POSITION), data(gl, prim.attributes.TEXCOORD_0)
    # (u, v) @ [[1 0], [1 1]] = (u + v, v), then v flipped
    np.testing.assert_allclose(uv[:, 0], pos[:, 0] + pos[:, 1], atol=1e-6)
    np.testing.assert_allclose(uv[:, 1], 1 - pos[:, 1], atol=1e-6)


# ------------------------------------------------------------------------------------------------------
# lines, points, cameras, lights
def test_lines_and_points_become_lines_and_points_primitives():
    gl, res = glb(doc_of("""Line ( 0 0 0 1 0 0 ) PolyLine ( 3 0 0 0 0 1 0 1 1 0 ) Point ( 2 2 2 )
        Marker ( 1 1 1  0 0  8 1 1 BigEndian 0xFF )"""))
    modes = [m.primitives[0].mode for m in gl.meshes]
    assert modes == [1, 1, 0, 0]
    assert data(gl, gl.meshes[1].primitives[0].indices).tolist() == [0, 1, 1, 2]
    features = [x.feature for x in res.report.losses]
    assert features.count("lines-as-LINES") == 2 and "points-as-POINTS" in features and "marker-as-point" in features
    assert res.report.counts == {"objects": 4, "triangles": 0, "textures": 0, "segments": 3, "points": 2}
    for m in gl.meshes:
        assert "KHR_materials_unlit" in gl.materials[m.primitives[0].material].extensions


def test_camera_is_a_gltf_camera_looking_at_the_point_of_interest():
    gl, _ = glb(doc_of("""Container ( ViewAngleAspectCamera ( 0.6 1.5 )
        CameraPlacement ( 0 0 10  5 0 10  0 1 0 ) CameraRange ( 0.5 500 ) ) Triangle ( 0 0 0 1 0 0 0 1 0 )"""))
    node = next(n for n in gl.nodes if n.camera is not None)
    cam = gl.cameras[node.camera]
    assert cam.type == "perspective"
    assert cam.perspective.yfov == pytest.approx(0.6) and cam.perspective.aspectRatio == pytest.approx(1.5)
    assert (cam.perspective.znear, cam.perspective.zfar) == (0.5, 500.0)
    m = np.array(node.matrix).reshape(4, 4)  # column-major: rows of this array are the columns
    np.testing.assert_allclose(m[3, :3], [0, 0, 10])
    np.testing.assert_allclose(-m[2, :3], [1, 0, 0], atol=1e-9)  # looks down its -Z: toward +X
    np.testing.assert_allclose(m[1, :3], [0, 1, 0], atol=1e-9)


def test_lights_become_khr_lights_punctual_and_ambient_is_reported():
    gl, res = glb(doc_of("""AmbientLight ( ) DirectionalLight ( 0 -1 0 False ) Container ( PointLight ( 1 2 3 None False )
        LightData ( True 0.8 1 0.5 0 ) ) SpotLight ( 0 5 0  0 -1 0  False None 0.2 0.5 None )
        Triangle ( 0 0 0 1 0 0 0 1 0 )"""))
    lights = gl.extensions["KHR_lights_punctual"]["lights"]
    assert [x["type"] for x in lights] == ["directional", "point", "spot"]
    assert lights[1]["intensity"] == pytest.approx(0.8) and lights[1]["color"] == pytest.approx([1, 0.5, 0])
    assert lights[2]["spot"] == pytest.approx({"innerConeAngle": 0.2, "outerConeAngle": 0.5})
    nodes = {n.extensions["KHR_lights_punctual"]["light"]: n for n in gl.nodes if n.extensions}
    d = np.array(nodes[0].matrix).reshape(4, 4)
    np.testing.assert_allclose(-d[2, :3], [0, -1, 0], atol=1e-9)
    np.testing.assert_allclose(np.array(nodes[1].matrix).reshape(4, 4)[3, :3], [1, 2, 3])
    assert "KHR_lights_punctual" in gl.extensionsUsed
    assert [x.feature for x in res.report.losses].count("light-dropped") == 1


# ------------------------------------------------------------------------------------------------------
# instancing, names, extras
def test_referenced_object_drawn_twice_is_one_mesh_with_two_nodes():
    doc = doc_of(f"""shared: Container ( {SQUARE} Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )
        BeginGroup ( DisplayGroup ( ) ) Translate ( 5 0 0 ) Reference ( 1 ) EndGroup ( )
        BeginGroup ( DisplayGroup ( ) ) Scale ( 2 2 2 ) Rotate ( Z 1.0 ) Reference ( 1 ) EndGroup ( )
        toc: TableOfContents ( x> 2 -1 1 16 1  1 shared> TriMesh )""")
    gl, res = glb(doc)
    scene = evaluate(doc)
    assert len(scene.items) == 3 and len(gl.meshes) == 1  # the definition is drawn too, at its own place
    uses = [n for n in gl.nodes if n.mesh == 0]
    assert len(uses) == 3 and res.report.counts["objects"] == 3 and res.report.counts["triangles"] == 6
    pos = data(gl, gl.meshes[0].primitives[0].attributes.POSITION).astype(np.float64)
    drawn = {it.path: it for it in scene.items}
    for node in uses:
        m = np.eye(4) if node.matrix is None else np.array(node.matrix).reshape(4, 4)  # = the 3DMF row-vector matrix
        world = np.column_stack([pos, np.ones(len(pos))]) @ m
        item = drawn[tuple(node.extras[EXTRAS_PATH].split("/"))]
        np.testing.assert_allclose(np.sort(world[:, :3], axis=0), np.sort(item.points, axis=0), atol=1e-5)
    paths = sorted(n.extras[EXTRAS_PATH] for n in uses)
    assert paths[0] == "0" and all(p.endswith("/r") for p in paths[1:])


def test_names_from_name_elements_and_labels_and_extras():
    doc = doc_of("""Container ( Triangle ( 0 0 0 1 0 0 0 1 0 ) Container ( Apple Computer, Inc.:NameElement ( ) CString ( "left wing" ) ) )
        tail: Triangle ( 0 0 1 1 0 1 0 1 1 )
        Cone ( 0 0 1  1 0 0  0 1 0  0 0 0 )""")
    gl, res = glb(doc)
    names = [n.name for n in gl.nodes]
    assert names[:2] == ["left wing", "tail"] and names[2] == "Cone 2"
    assert [n.extras for n in gl.nodes] == [{EXTRAS_PATH: "0", EXTRAS_TYPE: "Triangle"}, {EXTRAS_PATH: "1", EXTRAS_TYPE: "Triangle"},
                                            {EXTRAS_PATH: "2", EXTRAS_TYPE: "Cone"}]
    assert gl.meshes[0].extras == {EXTRAS_PATH: "0", EXTRAS_TYPE: "Triangle"}
    assert [x.feature for x in res.report.losses] == ["tessellated"]


def test_cone_and_caps_are_one_node_with_several_primitives():
    gl, _ = glb(doc_of("Container ( Cone ( 0 0 1  1 0 0  0 1 0  0 0 0 ) Caps ( Bottom ) )"))
    assert len(gl.nodes) == 1 and len(gl.meshes[0].primitives) == 2


# ------------------------------------------------------------------------------------------------------
# the report, file layouts, odd input
def test_losses_for_dropped_styles_and_unknown_objects():
    gl, res = glb(doc_of("""FogStyle ( On Linear 1 10 0.5 1 1 1 1 ) Acme:Widget ( 1 2 3 ) FillStyle ( Edges )
        Container ( HighlightStyle ( ) Container ( AttributeSet ( ) DiffuseColor ( 1 1 0 ) ) )
        Triangle ( 0 0 0 1 0 0 0 1 0 )"""))
    by_kind = {(x.feature, x.path) for x in res.report.losses}
    assert ("style-dropped", "0") in by_kind and ("unknown-skipped", "1") in by_kind and ("style-dropped", "3") in by_kind
    assert ("style-dropped", "4") in by_kind  # FillStyle Edges on the triangle
    d = res.report.to_dict()
    assert d["status"] == "ok" and d["counts"]["triangles"] == 1 and json.loads(json.dumps(d)) == d
    assert "1 triangle" in res.report.summary() and "style-dropped" in res.report.summary()


def test_gltf_layout_writes_bin_and_pngs_beside_it():
    res = export_document(doc_of(texture_doc("RGB32", 8, "0x00FF000000FF000000FF000000FF0000")), "gltf", "Ant")
    assert list(res.files) == ["Ant.gltf", "Ant.bin", "Ant_tex0.png"]
    js = json.loads(res.files["Ant.gltf"])
    assert js["buffers"] == [{"byteLength": len(res.files["Ant.bin"]), "uri": "Ant.bin"}]
    assert js["images"] == [{"uri": "Ant_tex0.png"}]
    assert res.files["Ant_tex0.png"].startswith(b"\x89PNG")


def test_empty_document_gives_a_valid_glb(tmp_path):
    res = export_document(doc_of(""), "glb", "empty")
    data_ = res.files["empty.glb"]
    magic, version, length = struct.unpack("<4sII", data_[:12])
    assert (magic, version, length) == (b"glTF", 2, len(data_))
    assert res.report.counts["objects"] == 0
    if validator_skip_reason() is None:
        (tmp_path / "empty.glb").write_bytes(data_)
        assert validate_many([tmp_path / "empty.glb"])[str(tmp_path / "empty.glb")]["issues"]["numErrors"] == 0


def test_unknown_format_is_a_one_line_interop_error():
    with pytest.raises(InteropError, match="unknown export format"):
        export_document(doc_of(""), "fbx", "x")


def test_glb_chunks_are_aligned_and_export_is_deterministic():
    doc = doc_of(texture_doc("ARGB16", 4, "0xFC00001FFC00801F"))
    a = export_gltf(doc, "d").files["d.glb"]
    assert a == export_gltf(doc, "d").files["d.glb"]
    json_len = struct.unpack("<I", a[12:16])[0]
    assert json_len % 4 == 0 and a[20 + json_len + 4:20 + json_len + 8] == b"BIN\0"


def test_png_encoder_round_trips_through_pillow():
    from PIL import Image
    rng = np.random.default_rng(1)
    for shape in [(1, 1, 3), (7, 5, 4), (16, 3, 3)]:
        px = rng.integers(0, 256, shape, dtype=np.uint8)
        got = np.asarray(Image.open(io.BytesIO(encode_png(px))))
        assert np.array_equal(got, px)
    with pytest.raises(ValueError):
        encode_png(np.zeros((0, 3, 3), np.uint8))
    assert zlib.crc32(encode_png(np.zeros((2, 2, 3), np.uint8))) == zlib.crc32(encode_png(np.zeros((2, 2, 3), np.uint8)))


def test_loss_report_summary_wording():
    r = LossReport("in/Ant.3dmf", "out/Ant.glb", counts={"objects": 12, "triangles": 3412, "textures": 2})
    r.add("style-dropped", "1", "x")
    r.add("style-dropped", "2", "x")
    r.add("marker-as-point", "3", "y")
    assert r.summary() == "Ant.3dmf -> Ant.glb: 12 objects, 3,412 triangles, 2 textures; 3 losses (2 style-dropped, 1 marker-as-point)"
    failed = LossReport("a.3dmf", "a.glb", status="failed", error="not a 3DMF file")
    assert failed.summary() == "a.3dmf -> a.glb: failed: not a 3DMF file"


# ------------------------------------------------------------------------------------------------------
# every kind of document the tests above make, and damaged ones, pass the validator
FEATURE_DOCS = {
    "textured": texture_doc("ARGB16", 4, "0xFC00001FFC00801F", shader="Shader ( Clamp Wrap )",
                            uv_transform="ShaderUVTransform ( 0.5 0.5 0  -0.5 0.5 0  0.1 0 1 )"),
    "blend": texture_doc("ARGB32", 8, "0x80FF0000FF00FF00FF0000FFFFFFFFFF"),
    "sheared": texture_doc("RGB16", 4, "0x7C00001F7C00001F", uv_transform="ShaderUVTransform ( 1 0 0  1 1 0  0 0 1 )"),
    "lines": "Line ( 0 0 0 1 0 0 ) PolyLine ( 3 0 0 0 0 1 0 1 1 0 ) Point ( 2 2 2 ) Marker ( 1 1 1  0 0  8 1 1 BigEndian 0xFF )",
    "camera": """Container ( ViewAngleAspectCamera ( 0.6 1.5 ) CameraPlacement ( 0 0 10  5 0 10  0 1 0 ) CameraRange ( 0.5 500 ) )
        Container ( OrthographicCamera ( -2 1 3 -1 ) CameraPlacement ( 0 0 10  0 0 0  0 1 0 ) ) Triangle ( 0 0 0 1 0 0 0 1 0 )""",
    "lights": """AmbientLight ( ) DirectionalLight ( 0 -1 0 False ) PointLight ( 1 2 3 None False )
        SpotLight ( 0 5 0  0 -1 0  False None 0.2 0.5 None ) Triangle ( 0 0 0 1 0 0 0 1 0 )""",
    "instances": f"""shared: Container ( {SQUARE} )
        BeginGroup ( DisplayGroup ( ) ) Translate ( 5 0 0 ) Reference ( 1 ) EndGroup ( )
        BeginGroup ( DisplayGroup ( ) ) Scale ( 2 2 2 ) Rotate ( Z 1.0 ) Reference ( 1 ) EndGroup ( )
        BeginGroup ( DisplayGroup ( ) ) Scale ( -1 1 1 ) Reference ( 1 ) EndGroup ( )
        toc: TableOfContents ( x> 2 -1 1 16 1  1 shared> TriMesh )""",
    "colours": """Container ( TriMesh ( 2 1 0 0 4 0  0 1 2  0 2 3  0 0 0  1 0 0  1 1 0  0 1 0  0 0 0 1 1 0 False )
        AttributeArray ( 5 0 0 0 0  1 0 0  0 0 1 ) ) Container ( Triangle ( 0 0 1 1 0 1 0 1 1 ) Container ( AttributeSet ( )
        TransparencyColor ( 0.3 0.3 0.3 ) EmissiveColor ( 1 0 0 ) ) )""",
    "quadrics": """SubdivisionStyle ( Constant 12 8 ) Container ( Cone ( 0 0 1  1 0 0  0 1 0  0 0 0 ) Caps ( Bottom ) )
        Torus ( 0 0 1 1 0 0 0 1 0 0 0 0 0.5 ) Ellipsoid ( 0 0 1  1 0 0  0 1 0  0 0 0 ) Box ( 1 0 0  0 1 0  0 0 1  0 0 0 )""",
    "empty": "",
}


@pytest.mark.parametrize("fmt", ["glb", "gltf"])
def test_feature_documents_pass_the_validator_without_errors_or_warnings(fmt, tmp_path):
    reason = validator_skip_reason()
    if reason:
        pytest.skip(reason)
    mains = []
    for key, body in FEATURE_DOCS.items():
        res = export_document(doc_of(body), fmt, key)
        for name, blob in res.files.items():
            (tmp_path / name).write_bytes(blob)
        mains.append(tmp_path / next(iter(res.files)))
    for path, report in validate_many(mains).items():
        issues = report["issues"]
        assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, (path, issues["messages"][:5])


def test_damaged_documents_export_without_raising_and_validate(tmp_path):
    """Documents with NaN, infinite and absurd values (the evaluation fuzzer's mutations) still export to
    a GLB without a traceback, and every one of them validates."""
    from hypothesis import given, strategies as st
    from tests.model.test_scene_total import FUZZ, Document, fresh_pool, mutate, new

    written: list = []

    @FUZZ
    @given(st.data())
    def run(data):
        pool = fresh_pool()
        picks = data.draw(st.lists(st.integers(0, len(pool) - 1), min_size=1, max_size=6))
        roots = [pool[i] for i in picks]
        if data.draw(st.booleans()):
            group = new("DisplayGroup")
            group.members = roots[len(roots) // 2:]
            roots = roots[:len(roots) // 2] + [group]
        doc = Document(roots=roots)
        mutate(data, doc, data.draw(st.integers(1, 6)))
        res = export_document(doc, "glb", "fuzz")
        assert res.report.status == "ok"
        path = tmp_path / f"fuzz{len(written)}.glb"
        path.write_bytes(res.files["fuzz.glb"])
        written.append(path)

    run()
    assert written
    if validator_skip_reason() is None:
        for path, report in validate_many(written).items():
            assert report["issues"]["numErrors"] == 0, (path, errors_of(report))


def test_validator_helper_names_why_it_cannot_run(monkeypatch, tmp_path):
    monkeypatch.setenv("GLTF_VALIDATOR_DIR", str(tmp_path / "missing"))
    reason = validator_skip_reason()
    assert reason is not None and ("not installed" in reason or "Node.js" in reason)
    with pytest.raises(RuntimeError):
        validate_many([tmp_path / "x.glb"])


def test_uses_that_look_different_are_not_instanced():
    doc = doc_of(f"""shared: Container ( {SQUARE} )
        BeginGroup ( DisplayGroup ( ) ) Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) Translate ( 5 0 0 ) Reference ( 1 ) EndGroup ( )
        BeginGroup ( DisplayGroup ( ) ) Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) Translate ( 9 0 0 ) Reference ( 1 ) EndGroup ( )
        toc: TableOfContents ( x> 2 -1 1 16 1  1 shared> TriMesh )""")
    gl, res = glb(doc)
    assert len(gl.meshes) == 3 and all(n.matrix is None for n in gl.nodes)  # world space, each with its colour
    colours = {tuple(gl.materials[m.primitives[0].material].pbrMetallicRoughness.baseColorFactor) for m in gl.meshes}
    assert (1.0, 0.0, 0.0, 1.0) in colours and (0.0, 0.0, 1.0, 1.0) in colours


def test_evaluation_findings_and_mac_roman_names_reach_the_output():
    doc = doc_of("""Container ( TriMesh ( 1 0 0 0 3 0  0 1 7  0 0 0  1 0 0  0 1 0  0 0 0 1 1 0 False )
        Apple Computer, Inc.:NameElement ( ) CString ( "Caf\\x8E" ) )""")
    _, res = glb(doc)
    assert any(x.feature == "evaluation-finding" and x.path == "0" for x in res.report.losses)
    doc = doc_of('Container ( Triangle ( 0 0 0 1 0 0 0 1 0 ) Container ( Apple Computer, Inc.:NameElement ( ) CString ( "x" ) ) )')
    node = doc.roots[0].children[-1].children[0]
    node.fields["string"] = "Café".encode("mac_roman")
    gl, _ = glb(doc)
    assert gl.nodes[0].name == "Café"

"""convert_for_target: game files come back unchanged; every other corpus file becomes the game's subset
with the renderer's triangles and bounds; textures, per-face colours and model numbering as the loader needs.

The corpus is the real one (``../shared/corpus``); the tests skip without it.
"""
from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from threedmf.io import read, read_bytes, write_bytes
from threedmf.model import new
from threedmf.model.document import Document
from threedmf.model.scene import evaluate
from threedmf.model.scene.pixels import decode_image
from threedmf.model.target_convert import ConversionReport, TargetConversionError, convert_for_target
from threedmf.model.targets import POMME, check, models, refuses




def _corpus(corpus_dir):
    top = sorted(p for p in corpus_dir.iterdir() if p.is_file() and p.suffix.lower() in (".3dmf", ".3dm", ".3df"))
    games = [p for p in top if p.name.startswith("jorio_")]
    others = [p for p in top if not p.name.startswith("jorio_")]
    tests = corpus_dir / "quesa-test-models"
    if tests.is_dir():  # the whole set converts in a few seconds
        others += sorted(p for p in tests.iterdir() if p.suffix.lower().startswith(".3d"))
    return games, others


def _triangles(scene) -> tuple[int, tuple[np.ndarray, np.ndarray] | None]:
    items = [it for it in scene.items if it.kind == "triangles" and len(it.cells)]
    pts = [np.asarray(it.points)[np.unique(np.asarray(it.cells).reshape(-1))] for it in items]
    pts = [p[np.isfinite(p).all(axis=1)] for p in pts]
    pts = [p for p in pts if len(p)]
    bounds = None if not pts else (np.min([p.min(0) for p in pts], 0), np.max([p.max(0) for p in pts], 0))
    return sum(len(it.cells) for it in items), bounds


def test_every_game_file_is_returned_unchanged_and_saves_byte_identical(corpus_dir):
    games, _ = _corpus(corpus_dir)
    assert games, "no game files in the corpus"
    for path in games:
        doc = read(path)
        out, report = convert_for_target(doc, POMME)
        assert out is doc and report.unchanged and not report.changes, path.name
        assert write_bytes(out) == path.read_bytes(), path.name
        assert "unchanged" in report.summary()


def test_every_other_corpus_file_converts_to_what_the_game_loads_with_the_renderers_triangles(corpus_dir):
    _, others = _corpus(corpus_dir)
    families = set()
    converted = refused = 0
    for path in others:
        doc = read(path)
        scene = evaluate(doc)
        count, bounds = _triangles(scene)
        if count == 0:  # lines, points or nothing: refused in one line
            with pytest.raises(TargetConversionError) as info:
                convert_for_target(doc, POMME)
            assert "\n" not in str(info.value) and "nothing drawable as triangles" in str(info.value)
            refused += 1
            continue
        out, report = convert_for_target(doc, POMME)
        if report.unchanged:
            assert out is doc
            continue
        back = read_bytes(write_bytes(out))  # what the game reads: the written bytes
        errors = [f for f in check(back, POMME) if f.severity == "error"]
        assert not errors, (path.name, [str(f) for f in errors[:3]])
        assert back.encoding == "binary" and back.byteorder == "big" and tuple(back.version) == (1, 6) and back.flags == 0
        got, got_bounds = _triangles(evaluate(back))
        assert got == count == report.counts["triangles"], path.name
        extent = float(np.max(bounds[1] - bounds[0])) or 1.0
        tol = 1e-6 * max(extent, float(np.max(np.abs(np.concatenate(bounds))))) + 1e-7
        assert np.allclose(got_bounds[0], bounds[0], atol=tol) and np.allclose(got_bounds[1], bounds[1], atol=tol), path.name
        assert report.changes and all(c.kind and c.detail for c in report.changes)
        families.update(it.type_name for it in scene.items if it.kind == "triangles")
        converted += 1
    assert converted > 20 and refused > 0
    for kind in ("Box", "Cone", "Cylinder", "Disk", "Ellipsoid", "Torus", "NURBPatch", "Mesh", "Polygon",
                 "GeneralPolygon", "Triangle", "TriMesh"):
        assert kind in families, f"no corpus file converted draws a {kind}"


def _meshes(doc: Document):
    return [n for n in doc.nodes() if n.type_name == "TriMesh"]


def _arrays(mesh) -> dict[tuple[int, int], np.ndarray]:
    return {(int(a.fields["attributeType"]), int(a.fields["positionOfArray"])): np.asarray(a.fields["values"], np.float64)
            for a in mesh.children if a.type_name == "AttributeArray"}


def _textures(doc: Document):
    return [n for n in doc.nodes() if n.type_name in ("PixmapTexture", "MipmapTexture")]


def _numbered(doc: Document) -> list[tuple[int, int]]:
    """(triangles, points) of each model the game numbers; trailing empty ones (an AttributeSet container after
    the last mesh of a skeleton model starts one in the loader) are not written again."""
    out = [(m.triangles, m.points) for m in models(doc)]
    while out and out[-1][0] == 0:
        out.pop()
    return out


@pytest.mark.parametrize("name", ["jorio_Bugdom__Forest_Models.3dmf", "jorio_Nanosaur__Rex.3dmf"])
def test_a_game_model_saved_as_text_converts_back_to_the_binary_originals_meshes(corpus_dir, name):
    path = corpus_dir / name
    if not path.exists():
        pytest.skip(f"{name} not in the corpus")
    original = read(path)
    text = read_bytes(write_bytes(original, encoding="text"))
    assert refuses(check(text, POMME))  # text: the game cannot read it
    out, report = convert_for_target(text, POMME)
    back = read_bytes(write_bytes(out))
    assert not refuses(check(back, POMME))
    a, b = _meshes(original), _meshes(back)
    assert len(a) == len(b) > 1
    for x, y in zip(a, b):
        assert np.array_equal(np.asarray(x.fields["points"]), np.asarray(y.fields["points"]))
        assert np.array_equal(np.asarray(x.fields["triangles"], np.int64), np.asarray(y.fields["triangles"], np.int64))
        ax, ay = _arrays(x), _arrays(y)
        assert ax.keys() == ay.keys()
        for k in ax:
            assert np.allclose(ax[k], ay[k], atol=1e-6), k
    tx = [(n.fields["pixelType"], n.fields["width"], n.fields["height"], decode_image(n).tobytes()) for n in _textures(original)]
    ty = [(n.fields["pixelType"], n.fields["width"], n.fields["height"], decode_image(n).tobytes()) for n in _textures(back)]
    assert tx == ty
    # the game numbers the models the same way
    assert _numbered(original) == _numbered(back)
    assert {c.kind for c in report.changes} <= {"encoding", "group-state-dropped", "version"}


def _pixels_of(path) -> tuple[np.ndarray, int, np.ndarray, dict]:
    doc = read(path)
    tex = _textures(doc)[0]
    out, report = convert_for_target(doc, POMME)
    new_tex = _textures(read_bytes(write_bytes(out)))[0]
    return decode_image(tex), int(tex.fields["pixelType"]), decode_image(new_tex), dict(new_tex.fields) | {"report": report}


def test_rgb24_becomes_rgb32_and_565_becomes_rgb16_with_exact_rowbytes(corpus_dir):
    folder = corpus_dir / "quesa-test-models"
    p24, p565 = folder / "jwwalker_Quesa__Shaders_tx-24bit-big.3dmf", folder / "jwwalker_Quesa__Shaders_tx-16bit-565-little.3dmf"
    if not (p24.exists() and p565.exists()):
        pytest.skip("texture test models not in the corpus")
    before, kind, after, f = _pixels_of(p24)
    assert kind == 5 and f["pixelType"] == 0 and f["rowBytes"] == f["width"] * 4 and f["byteOrder"] == 0
    assert np.array_equal(before, after)  # 8 bits per channel both ways: exact
    assert any(c.kind == "texture-converted" and "RGB24" in c.detail for c in f["report"].changes)
    before, kind, after, f = _pixels_of(p565)
    assert kind == 4 and f["pixelType"] == 2 and f["rowBytes"] == f["width"] * 2 and f["byteOrder"] == 0
    assert np.abs(before.astype(int) - after.astype(int)).max() <= 8  # green loses its sixth bit only


def test_alpha_is_kept_when_a_little_endian_texture_is_rewritten_big_endian():
    rgba = np.zeros((2, 4, 4), np.uint8)
    rgba[..., 0], rgba[..., 3] = 200, 255
    rgba[0, 0, 3] = 0  # one transparent pixel
    image = rgba[..., [2, 1, 0, 3]].reshape(-1).copy()  # little-endian ARGB32 is stored B G R A
    tex = new("PixmapTexture", width=4, height=2, rowBytes=20, pixelSize=32, pixelType=1, bitOrder=0, byteOrder=1,
              image=np.concatenate([image.reshape(2, 16), np.zeros((2, 4), np.uint8)], axis=1).reshape(-1))
    mesh = new("TriMesh", triangles=np.array([[0, 1, 2]], np.uint32), points=np.eye(3, dtype=np.float32),
               numVertexAttributeTypes=1,
               children=[new("AttributeArray", attributeType=2, reserved=0, positionOfArray=2, positionInArray=0,
                             useArrayFlag=0, values=np.array([[0, 0], [1, 0], [0, 1]], np.float32)),
                         new("AttributeSet", children=[new("TextureShader", children=[tex])])])
    doc = Document()
    doc.roots.append(mesh)
    doc.encoding = "text"  # the loader byte-swaps little-endian pixels itself; a text file needs rebuilding
    assert np.array_equal(decode_image(tex), rgba)
    out, report = convert_for_target(doc, POMME)
    got = _textures(read_bytes(write_bytes(out)))[0]
    assert int(got.fields["pixelType"]) == 1 and int(got.fields["byteOrder"]) == 0 and int(got.fields["rowBytes"]) == 16
    assert np.array_equal(decode_image(got), rgba)  # alpha (and every colour) kept
    assert isinstance(report, ConversionReport) and report.to_dict()["counts"]["textures"] == 1
    assert any(c.kind == "texture-converted" and "big-endian" in c.detail for c in report.changes)


def test_per_face_colours_become_per_vertex_by_splitting_vertices(corpus_dir):
    path = corpus_dir / "jwwalker_Quesa__TriMesh-face-colors.3dmf"
    if not path.exists():
        pytest.skip("TriMesh-face-colors not in the corpus")
    doc = read(path)
    item = next(it for it in evaluate(doc).items if it.kind == "triangles")
    assert item.cell_colors is not None
    out, report = convert_for_target(doc, POMME)
    mesh = _meshes(read_bytes(write_bytes(out)))[0]
    arrays = _arrays(mesh)
    assert (5, 2) in arrays and (5, 0) not in arrays
    tris = np.asarray(mesh.fields["triangles"], np.int64).reshape(-1, 3)
    corner = arrays[(5, 2)][tris]  # (m, 3, 3): every corner of a triangle has the face's colour
    assert np.allclose(corner, np.asarray(item.cell_colors)[:, None, :], atol=1e-6)
    assert any(c.kind == "face-attributes-split" for c in report.changes)


def test_transforms_are_baked_and_top_level_objects_keep_model_order():
    box = new("Box")
    doc = Document()
    doc.roots.extend([new("Translate", translate=(10.0, 0.0, 0.0)), box, new("Cone")])
    doc.encoding = "text"
    out, report = convert_for_target(doc, POMME)
    back = read_bytes(write_bytes(out))
    first = np.asarray(_meshes(back)[0].fields["points"])
    assert first[:, 0].min() >= 10.0 - 1e-6  # the box was moved by the Translate
    kinds = [c.kind for c in report.changes]
    assert "transform-baked" in kinds and "tessellated" in kinds
    assert len(models(back)) == report.counts["models"] == 1  # top-level objects are one model for the loader
    assert not refuses(check(back, POMME))


def test_a_lines_only_document_is_refused_in_one_line():
    doc = Document()
    doc.roots.append(new("Line", vertices=np.array([[0, 0, 0], [1, 1, 1]], np.float32)))
    with pytest.raises(TargetConversionError) as info:
        convert_for_target(doc, POMME)
    assert str(info.value) == "nothing drawable as triangles for pomme (the file draws only lines)"


def test_a_shader_uv_transform_is_baked_into_the_uvs_and_clamp_modes_kept():
    rgba = np.full((2, 2, 4), 255, np.uint8)
    tex = new("PixmapTexture", width=2, height=2, rowBytes=8, pixelSize=32, pixelType=0, bitOrder=0, byteOrder=0,
              image=rgba.reshape(-1).copy())
    matrix = (2.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.25, 0.5, 1.0)  # scale u by 2, v by 3, then move by (0.25, 0.5)
    shader = new("TextureShader", children=[new("Shader", uBoundary=1, vBoundary=0),
                                            new("ShaderUVTransform", matrix=matrix), tex])
    uvs = np.array([[0, 0], [1, 0], [0, 1]], np.float32)
    mesh = new("TriMesh", triangles=np.array([[0, 1, 2]], np.uint32), points=np.eye(3, dtype=np.float32),
               numVertexAttributeTypes=1,
               children=[new("AttributeArray", attributeType=2, reserved=0, positionOfArray=2, positionInArray=0,
                             useArrayFlag=0, values=uvs),
                         new("AttributeSet", children=[shader])])
    doc = Document()
    doc.roots.append(mesh)
    out, report = convert_for_target(doc, POMME)
    back = read_bytes(write_bytes(out))
    assert not refuses(check(back, POMME))
    got = _arrays(_meshes(back)[0])[(2, 2)]
    expected = np.hstack([uvs, np.ones((3, 1))]) @ np.asarray(matrix).reshape(3, 3)
    assert np.allclose(got, expected[:, :2], atol=1e-6)
    assert [n.type_name for n in back.nodes() if n.type_name == "ShaderUVTransform"] == []
    shaders = [n for n in back.nodes() if n.type_name == "Shader"]
    assert [(int(s.fields["uBoundary"]), int(s.fields["vBoundary"])) for s in shaders] == [(1, 0)]
    assert any(c.kind == "uv-transform-baked" for c in report.changes)


def test_group_attributes_are_pushed_down_and_each_member_group_stays_one_model():
    tint = new("AttributeSet", children=[new("DiffuseColor", diffuseColor=(1.0, 0.0, 0.0)),
                                         new("TransparencyColor", transparency=(0.5, 0.25, 0.75))])
    first = new("DisplayGroup", members=[tint, new("Box"), new("Ellipsoid")])
    second = new("DisplayGroup", members=[new("Cone")])
    outer = new("DisplayGroup", members=[first, second])
    doc = Document()
    doc.roots.append(outer)
    out, report = convert_for_target(doc, POMME)
    back = read_bytes(write_bytes(out))
    assert not refuses(check(back, POMME))
    numbered = models(back)
    assert len(numbered) == report.counts["models"] == 2 and [len(m.meshes) for m in numbered][0] == 2
    sets = [c for m in _meshes(back) for c in m.children if c.type_name == "AttributeSet"]
    first_two = [{k.type_name: k.fields for k in s.children} for s in sets[:2]]
    for kids in first_two:
        assert np.allclose(kids["DiffuseColor"]["diffuseColor"], (1.0, 0.0, 0.0))
        t = np.asarray(kids["TransparencyColor"]["transparency"])
        assert np.allclose(t, t[0])  # grey, as the loader reads one value
    assert "TransparencyColor" not in {k.type_name for k in sets[2].children}
    assert any(c.kind == "attribute-pushed-down" for c in report.changes)


_SCALE = max(1, int(os.environ.get("THREEDMF_FUZZ_SCALE", "1") or 1))


@settings(max_examples=15 * _SCALE, deadline=None)
@given(n_points=st.integers(3, 12), n_tris=st.integers(1, 16), seed=st.integers(0, 2**31 - 1),
       flat=st.booleans(), offset=st.floats(-100, 100, allow_nan=False))
def test_property_any_mesh_with_face_colours_and_a_transform_keeps_its_look(n_points, n_tris, seed, flat, offset):
    """A TriMesh with per-face colours under a Translate and an InterpolationStyle: same triangles (moved),
    every corner coloured as its face, the output passes the check."""
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n_points, 3)).astype(np.float32)
    tris = rng.integers(0, n_points, size=(n_tris, 3)).astype(np.uint32)
    colors = rng.random((n_tris, 3)).astype(np.float32)
    mesh = new("TriMesh", triangles=tris, points=pts, numTriangleAttributeTypes=1,
               children=[new("AttributeArray", attributeType=5, reserved=0, positionOfArray=0, positionInArray=0,
                             useArrayFlag=0, values=colors)])
    doc = Document()
    doc.roots.extend([new("Translate", translate=(float(offset), 0.0, 0.0)),
                      new("InterpolationStyle", interpolation=0 if flat else 1), mesh])
    out, report = convert_for_target(doc, POMME)
    back = read_bytes(write_bytes(out))
    assert not refuses(check(back, POMME))
    (got,) = _meshes(back)
    arrays = _arrays(got)
    t = np.asarray(got.fields["triangles"], np.int64).reshape(-1, 3)
    p = np.asarray(got.fields["points"], np.float64)
    assert len(t) == n_tris
    moved = pts.astype(np.float64)[tris.astype(np.int64)] + [offset, 0, 0]
    assert np.allclose(p[t], moved, atol=1e-4 * (1 + abs(offset)))
    assert np.allclose(arrays[(5, 2)][t], colors[:, None, :], atol=1e-6)
    assert (3, 2) in arrays and np.isfinite(arrays[(3, 2)]).all()

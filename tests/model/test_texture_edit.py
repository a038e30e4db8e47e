"""Texture workbench commands: pixel types, 1-bit alpha, clamp, import; pixels checked after save and reload."""
from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from threedmf.io.files import read_bytes, write_bytes
from threedmf.model import first_difference, new
from threedmf.model import texture_edit as te
from threedmf.model.commands import CommandError
from threedmf.model.document import Document
from threedmf.model.history import History

TEX = ("0", "c0", "c0", "c0")  # TriMesh > AttributeSet > TextureShader > texture


def _rgba(h: int = 6, w: int = 5, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, (h, w, 4), dtype=np.uint8)
    img[..., 3] = np.where(rng.random((h, w)) < 0.5, 255, 0)
    return img


def _doc(type_name: str = "RGB32", kind: str = "PixmapTexture", byte_order: int = 0, rgba=None) -> Document:
    fields = te.encode_pixels(_rgba() if rgba is None else rgba, type_name, byte_order)
    if kind == "MipmapTexture":
        fields.pop("pixelSize")
    texture = new(kind, **fields)
    mesh = new("TriMesh", children=[new("AttributeSet", children=[new("TextureShader", children=[texture])])],
               triangles=np.array([[0, 1, 2]], np.uint32),
               points=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32))
    doc = Document()
    doc.roots.append(mesh)
    return doc


def _reloaded(doc: Document) -> list[Document]:
    return [read_bytes(write_bytes(doc, enc)) for enc in ("binary", "text")]


def _pixels_after_reload(doc: Document) -> np.ndarray:
    here = te.texture_rgba(doc, TEX)
    for back in _reloaded(doc):
        assert np.array_equal(te.texture_rgba(back, TEX), here)
        node = back.node_at(TEX)
        assert node.fields["rowBytes"] == doc.node_at(TEX).fields["rowBytes"]
        assert node.fields["pixelType"] == doc.node_at(TEX).fields["pixelType"]
    return here


@pytest.mark.parametrize("kind", ["PixmapTexture", "MipmapTexture"])
@pytest.mark.parametrize("byte_order", [0, 1])
def test_pixel_type_chain_round_trips(kind: str, byte_order: int) -> None:
    doc = _doc("RGB32", kind, byte_order)
    original = te.texture_rgba(doc, TEX)
    history = History(doc)
    before = copy.deepcopy(doc)
    for type_name, rb in (("ARGB16", 2), ("ARGB32", 4), ("RGB32", 4)):
        history.push(te.set_pixel_type(doc, TEX, type_name))
        node = doc.node_at(TEX)
        assert node.fields["pixelType"] == te.PIXEL_CODES[type_name]
        assert node.fields["rowBytes"] == 5 * rb
        assert int(node.fields["byteOrder"]) == byte_order  # kept
        assert ("pixelSize" in node.fields) == (kind == "PixmapTexture")
        if kind == "PixmapTexture":
            assert node.fields["pixelSize"] == 8 * rb
        now = _pixels_after_reload(doc)
        diff = np.abs(now[..., :3].astype(int) - original[..., :3].astype(int))
        assert diff.max() <= 4  # within the 5-bit quantisation
        assert (now[..., 3] == 255).all()  # RGB32 is opaque; the alpha types keep that
    # exact where lossless: 16-bit colours survive a trip through 32 bits and back
    sixteen = te.quantise(original, "RGB16")
    assert np.array_equal(te.texture_rgba(doc, TEX)[..., :3], sixteen[..., :3])
    for _ in range(3):
        history.undo()
    assert first_difference(doc, before) is None
    for _ in range(3):
        history.redo()
    assert np.array_equal(te.texture_rgba(doc, TEX), now)


def test_lossless_switches_are_exact() -> None:
    rgba = _rgba()
    doc = _doc("ARGB32", rgba=rgba)
    history = History(doc)
    history.push(te.set_pixel_type(doc, TEX, "RGB32"))
    history.push(te.set_pixel_type(doc, TEX, "ARGB32"))
    got = _pixels_after_reload(doc)
    assert np.array_equal(got[..., :3], rgba[..., :3]) and (got[..., 3] == 255).all()
    q = te.quantise(rgba, "ARGB16")
    doc = _doc("ARGB16", rgba=rgba)
    History(doc).push(te.set_pixel_type(doc, TEX, "ARGB32"))
    assert np.array_equal(_pixels_after_reload(doc), q)
    History(doc).push(te.set_pixel_type(doc, TEX, "ARGB16"))
    assert np.array_equal(_pixels_after_reload(doc), q)


def test_threshold_sets_exactly_the_expected_bits() -> None:
    rgba = _rgba()
    rgba[..., 3] = np.arange(30, dtype=np.uint8).reshape(6, 5) * 8
    doc = _doc("ARGB32", rgba=rgba)
    history = History(doc)
    before = copy.deepcopy(doc)
    history.push(te.threshold_alpha(doc, TEX, 100))
    assert doc.node_at(TEX).fields["pixelType"] == te.PIXEL_CODES["ARGB16"]
    got = _pixels_after_reload(doc)
    assert np.array_equal(got[..., 3] == 255, rgba[..., 3] >= 100)
    assert set(np.unique(got[..., 3])) <= {0, 255}
    history.undo()
    assert first_difference(doc, before) is None
    history.redo()
    assert np.array_equal(te.texture_rgba(doc, TEX), got)


def test_paint_sets_and_clears_alpha_and_a_drag_is_one_step() -> None:
    doc = _doc("RGB16")
    before = copy.deepcopy(doc)
    history = History(doc)
    shape = (6, 5)
    history.push(te.set_alpha_mask(doc, TEX, te.rect_mask(shape, 1, 1, 3, 2), False, control="brush-1"))
    history.push(te.set_alpha_mask(doc, TEX, te.brush_mask(shape, 4.2, 5.7), False, control="brush-1"))
    assert len(history) == 1
    expected = np.ones(shape, bool)
    expected[1:3, 1:4] = False
    expected[5, 4] = False
    assert doc.node_at(TEX).fields["pixelType"] == te.PIXEL_CODES["ARGB16"]
    assert np.array_equal(_pixels_after_reload(doc)[..., 3] == 255, expected)
    history.push(te.set_alpha_mask(doc, TEX, te.rect_mask(shape, 2, 1, 2, 1), True, control="brush-2"))
    expected[1, 2] = True
    assert len(history) == 2
    assert np.array_equal(_pixels_after_reload(doc)[..., 3] == 255, expected)
    history.undo()
    history.undo()
    assert first_difference(doc, before) is None
    with pytest.raises(CommandError):
        te.set_alpha_mask(doc, TEX, np.ones((2, 2), bool), True)


def test_clamp_adds_then_edits_the_shader_and_undoes_exactly() -> None:
    doc = _doc("RGB32")
    before = copy.deepcopy(doc)
    history = History(doc)
    assert te.boundaries(doc, TEX) == (0, 0)
    history.push(te.set_clamp(doc, TEX, u=True))
    shader = doc.node_at(TEX[:-1])
    assert [c.type_name for c in shader.children] == ["PixmapTexture", "Shader"]
    assert te.boundaries(doc, TEX) == (1, 0)
    history.push(te.set_clamp(doc, TEX, v=True))
    assert len(shader.children) == 2 and te.boundaries(doc, TEX) == (1, 1)
    for back in _reloaded(doc):
        assert te.boundaries(back, TEX) == (1, 1)
    history.undo()
    assert te.boundaries(doc, TEX) == (1, 0)
    history.undo()
    assert first_difference(doc, before) is None
    history.redo()
    history.redo()
    assert te.boundaries(doc, TEX) == (1, 1)
    lone = Document()
    lone.roots.append(new("PixmapTexture", **te.encode_pixels(_rgba(), "RGB32")))
    with pytest.raises(CommandError):
        te.set_clamp(lone, ("0",), u=True)


@pytest.mark.parametrize("type_name", te.PIXEL_TYPES)
def test_import_preview_equals_what_is_applied(type_name: str) -> None:
    doc = _doc("RGB32", byte_order=1)
    before = copy.deepcopy(doc)
    image = _rgba(7, 3, seed=5)
    preview, fields = te.quantise_import(image, type_name)
    history = History(doc)
    history.push(te.import_image(doc, TEX, image, type_name))
    assert int(doc.node_at(TEX).fields["byteOrder"]) == 1
    assert np.array_equal(_pixels_after_reload(doc), preview)
    assert doc.node_at(TEX).fields["width"] == 3 and doc.node_at(TEX).fields["height"] == 7
    history.undo()
    assert first_difference(doc, before) is None


def test_refusals_are_clear() -> None:
    doc = _doc("RGB32")
    with pytest.raises(CommandError, match="not a texture"):
        te.set_pixel_type(doc, ("0",), "RGB16")
    with pytest.raises(CommandError, match="pixel type"):
        te.set_pixel_type(doc, TEX, "RGB24")
    with pytest.raises(CommandError, match="no alpha"):
        te.threshold_alpha(doc, TEX, 128, to="RGB16")


@settings(max_examples=40, deadline=None)
@given(arrays(np.uint8, st.tuples(st.integers(1, 6), st.integers(1, 6), st.just(4))),
       st.sampled_from(te.PIXEL_TYPES), st.sampled_from([0, 1]))
def test_quantisation_is_idempotent_in_both_byte_orders(rgba: np.ndarray, type_name: str, byte_order: int) -> None:
    """Storing what a type shows changes nothing: switches between the types never drift."""
    shown = te.decode_fields(te.encode_pixels(rgba, type_name, byte_order))
    assert np.array_equal(shown, te.quantise(rgba, type_name))
    again = te.encode_pixels(shown, type_name, byte_order)
    assert np.array_equal(again["image"], te.encode_pixels(rgba, type_name, byte_order)["image"])
    if type_name.endswith("32"):
        assert np.array_equal(shown[..., :3], rgba[..., :3])
    else:
        assert np.abs(shown[..., :3].astype(int) - rgba[..., :3].astype(int)).max() <= 4
    if not te.has_alpha(type_name):
        assert (shown[..., 3] == 255).all()


def test_game_texture_edits_stay_loadable_by_the_game() -> None:
    """A Bugdom model's MipmapTexture given an alpha bit and clamps: pixels survive a binary save and the
    Pomme target check still passes; undoing every edit writes the original bytes again."""
    from tests.conftest import corpus_root
    from threedmf.io.files import read

    source = corpus_root() / "jorio_Bugdom__Ant.3dmf"
    if not source.exists():
        pytest.skip("corpus file absent")
    targets = pytest.importorskip("threedmf.model.targets")
    doc = read(source)
    original = write_bytes(doc, "binary")
    path = next(p for p, n in doc.walk() if n.type_name in te.TEXTURE_TYPES)
    history = History(doc)
    history.push(te.set_pixel_type(doc, path, "ARGB16"))
    history.push(te.threshold_alpha(doc, path, 12, source="luminance"))
    history.push(te.set_clamp(doc, path, u=True, v=True))
    back = read_bytes(write_bytes(doc, "binary"))
    assert np.array_equal(te.texture_rgba(back, path), te.texture_rgba(doc, path))
    assert te.boundaries(back, path) == (1, 1)
    assert back.node_at(path).fields["rowBytes"] == 2 * back.node_at(path).fields["width"]
    assert not targets.refuses(targets.check(back, targets.PROFILES["pomme"]))
    history.undo_to(0)
    assert write_bytes(doc, "binary") == original

"""The Pomme target profile: the game files pass, each hand-made breach of the loader's rules is reported.

Hand-made files are written by our writer and read back, so every finding has the byte offset the
game's parser would stop at.  Real game files come from the shared corpus (skipped when absent).
"""
from __future__ import annotations


import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from tests.conftest import corpus_root
from threedmf.io.files import read, read_bytes, write_bytes
from threedmf.model import targets
from threedmf.model.document import Document
from threedmf.model.findings import ERROR, WARNING, Finding
from threedmf.model.node import new
from threedmf.model.targets import CHECK_HOOKS, POMME, PROFILES, check, models, refuses, rule_of

CORPUS = corpus_root()
GAME_FILES = sorted(CORPUS.glob("jorio_*.3dmf")) if CORPUS.is_dir() else []

needs_corpus = pytest.mark.skipif(not GAME_FILES, reason="shared corpus of game files not present")


def rules(findings: list[Finding], severity: str | None = None) -> set[str]:
    return {rule_of(f) for f in findings if severity is None or f.severity == severity}


def mesh(n_points: int = 3, **fields) -> "targets.Node":
    pts = np.arange(n_points * 3, dtype=np.float32).reshape(n_points, 3)
    tris = np.array([[0, 1, 2]], dtype=np.uint32)
    return new("TriMesh", points=pts, triangles=tris, **fields)


def uv_array(n: int = 3, kind: int = 2, position: int = 2):
    width = {1: 2, 2: 2, 3: 3, 5: 3}[kind]
    count = n if position == 2 else 1
    return new("AttributeArray", attributeType=kind, positionOfArray=position, values=np.zeros((count, width), np.float32))


def texture(pixel_type: int = 2, **fields):
    width, height = 2, 2
    bpp = {0: 4, 1: 4, 2: 2, 3: 2, 4: 2, 5: 3}[pixel_type]
    row = fields.pop("rowBytes", width * bpp)
    tex = new("MipmapTexture", pixelType=pixel_type, width=width, height=height, rowBytes=row,
              image=np.zeros(row * height, np.uint8), **fields)
    return new("TextureShader", children=[new("Shader"), tex])


def game_model(*extra_members, attrs=None) -> Document:
    """A file shaped like a Pangea model file: an outer group holding one textured mesh container."""
    tm = mesh(numVertexAttributeTypes=1)
    tm.children = [uv_array(), new("AttributeSet", children=attrs if attrs is not None else [new("DiffuseColor"), texture()])]
    return Document(roots=[new("DisplayGroup", members=[tm, *extra_members])])


def roundtrip(doc: Document, byteorder: str = "big") -> Document:
    return read_bytes(write_bytes(doc, byteorder=byteorder))


def test_profile_is_data_with_a_loader_reference_for_every_rule():
    assert PROFILES["pomme"] is POMME
    assert POMME.versions == {(1, 5), (1, 6)} and POMME.flags == {0} and POMME.toc_entry_types == {1}
    assert POMME.pixel_types == {"RGB16", "ARGB16", "RGB32", "ARGB32"}
    assert {"TriMesh", "AttributeArray", "TextureShader", "Reference"} <= POMME.objects
    assert "Translate" not in POMME.objects and "Box" not in POMME.objects
    assert [POMME.index_width(n) for n in (3, 255, 256, 65535, 65536)] == [1, 1, 2, 2, 4]
    ids = [r.id for r in POMME.rules]
    assert len(ids) == len(set(ids))
    for r in POMME.rules:
        assert r.severity in (ERROR, WARNING) and r.why and r.what


def test_index_width_agrees_with_our_binary_codec():
    from threedmf.io.binary_codec import index_width

    for n in (1, 255, 256, 257, 65535, 65536, 1 << 20):
        assert POMME.index_width(n) == index_width(n)


def test_conforming_hand_made_file_has_no_findings():
    doc = roundtrip(game_model())
    found = check(doc, POMME)
    assert found == [] and not refuses(found)
    (model,) = models(doc)
    assert model.index == 0 and model.path == "0/m0" and model.triangles == 1 and model.textured == 1


@needs_corpus
@pytest.mark.parametrize("path", GAME_FILES, ids=lambda p: p.name)
def test_every_game_file_validates_without_errors(path):
    doc = read(path)
    found = check(doc, POMME, source_path=str(path))
    errors = [f.format(path.name) for f in found if f.severity == ERROR]
    assert errors == []


@needs_corpus
def test_a_game_file_saved_as_text_is_refused_only_for_its_encoding():
    """The Pangea sources were text (.3df); the port's loader reads binary only (its magic check)."""
    path = CORPUS / "jorio_Bugdom__AntHill_Models.3dmf"
    text = read_bytes(write_bytes(read(path), "text"))
    found = check(text, POMME)
    assert refuses(found)
    assert rules(found, ERROR) == {"encoding"}


@needs_corpus
def test_models_are_the_containers_and_groups_inside_the_outer_group():
    doc = read(CORPUS / "jorio_Bugdom__AntHill_Models.3dmf")
    (outer,) = doc.roots
    expected = [f"0/m{i}" for i, m in enumerate(outer.members) if m.members is not None or m.children or m.boxed]
    assert [m.path for m in models(doc)] == expected
    assert all(m.meshes for m in models(doc))


@needs_corpus
def test_face_normals_are_warnings_not_refusals():
    doc = read(CORPUS / "jorio_Bugdom__AntHill_Models.3dmf")
    found = check(doc, POMME)
    assert found and rules(found) == {"atar-face-normal"} and not refuses(found)


@pytest.mark.parametrize("name, build, rule, path", [
    ("box", lambda: game_model(new("Box")), "object", "0/m1"),
    ("translate", lambda: game_model(new("Translate")), "object", "0/m1"),
    ("rgb24", lambda: game_model(attrs=[texture(5)]), "pixel-type", "0/m0/c1/c0/c1"),
    ("rgb16_565", lambda: game_model(attrs=[texture(4)]), "pixel-type", "0/m0/c1/c0/c1"),
    ("mipmap-chain", lambda: game_model(attrs=[texture(2, useMipmapping=1)]), "mipmap-chain", "0/m0/c1/c0/c1"),
    ("little bit order", lambda: game_model(attrs=[texture(2, bitOrder=1)]), "bit-order", "0/m0/c1/c0/c1"),
    ("specular", lambda: game_model(attrs=[new("SpecularColor")]), "object", "0/m0/c1/c0"),
    ("grey transparency", lambda: game_model(attrs=[new("TransparencyColor", transparency=(0.5, 0.2, 0.5))]),
     "kxpr-grey", "0/m0/c1/c0"),
    ("two bare meshes", lambda: Document(roots=[new("DisplayGroup", members=[mesh(), mesh()])]), "trimesh-nested", "0/m1"),
    ("stray colour", lambda: Document(roots=[new("AttributeSet", children=[new("DiffuseColor")])]), "attr-stray", "0/c0"),
    ("edge array", lambda: Document(roots=[_with(mesh(), uv_array(kind=3), _edge_array())]), "atar-kind", "0/c1"),
    ("two uv arrays", lambda: Document(roots=[_with(mesh(), uv_array(kind=1), uv_array(kind=2))]), "atar-duplicate", "0/c1"),
    ("texture first", lambda: Document(roots=[new("MipmapTexture", pixelType=2, width=1, height=1, rowBytes=2,
                                                  image=np.zeros(2, np.uint8))]), "texture-no-shader", "0"),
])
def test_each_breach_is_reported_with_its_path_and_offset(name, build, rule, path):
    doc = roundtrip(build())
    found = [f for f in check(doc, POMME) if f.severity == ERROR]
    assert refuses(found)
    hits = [f for f in found if rules([f]) == {rule}]
    assert hits, [f.format() for f in found]
    assert hits[0].path == path
    assert hits[0].offset == doc.node_at(path).loc and hits[0].offset > 0
    assert "[rule " in hits[0].message


def _with(node, *children):
    node.children = list(children)
    return node


def _edge_array():
    return new("AttributeArray", attributeType=3, positionOfArray=1, values=np.zeros((0, 3), np.float32))


def test_trimesh_with_edges_is_refused():
    tm = mesh(edges=np.array([[0, 1, 0, 0xFFFFFFFF]], dtype=np.uint32))
    doc = roundtrip(Document(roots=[tm]))
    assert int(doc.roots[0].fields["numEdges"]) == 1
    found = check(doc, POMME)
    assert "trimesh-edges" in rules(found, ERROR)
    assert [f.path for f in found if "trimesh-edges" in rules([f])] == ["0"]


def test_little_endian_file_is_refused_at_the_header():
    doc = roundtrip(game_model(), byteorder="little")
    assert doc.byteorder == "little"
    found = check(doc, POMME)
    assert rules(found, ERROR) == {"byteorder"} and found[0].offset == 0


def test_version_1_0_and_stream_flags_are_refused():
    doc = game_model()
    doc.version = (1, 0)
    doc.flags = 1
    found = check(roundtrip(doc), POMME)
    assert {"version", "flags"} <= rules(found, ERROR)


def test_unclosed_group_and_reference_without_toc_are_refused():
    from threedmf.model.node import Ref

    doc = game_model()
    doc.roots[0].closed = False
    assert "group-closed" in rules(check(doc, POMME), ERROR)
    bare = Document(roots=[_with(mesh(), Ref(None, ref_id=3))])
    assert "reference" in rules(check(bare, POMME), ERROR)


def test_an_attribute_array_after_the_attribute_set_container_has_no_mesh():
    """The loader clears currentMesh when any Container closes, the AttributeSet's included."""
    tm = mesh()
    tm.children = [new("AttributeSet", children=[new("DiffuseColor")]), uv_array()]
    found = check(roundtrip(Document(roots=[tm])), POMME)
    assert "atar-no-mesh" in rules(found, ERROR)


def test_check_hooks_add_findings_and_a_broken_hook_is_a_warning():
    def hook(doc, profile, source):
        return [Finding(ERROR, f"hooked {profile.name} {source}")]

    def broken(doc, profile, source):
        raise RuntimeError("boom")

    CHECK_HOOKS.extend([hook, broken])
    try:
        found = check(game_model(), POMME, source_path="x.3dmf")
    finally:
        CHECK_HOOKS.remove(hook)
        CHECK_HOOKS.remove(broken)
    assert any(f.message == "hooked pomme x.3dmf" for f in found)
    assert any(f.severity == WARNING and "boom" in f.message for f in found)


_ALLOWED_MEMBERS = {"mesh": lambda: _with(mesh(), uv_array())}
_REFUSED_MEMBERS = {"Box": lambda: new("Box"), "Translate": lambda: new("Translate"),
                    "PointLight": lambda: new("PointLight"), "Scale": lambda: new("Scale")}


@settings(max_examples=15, deadline=None)
@given(st.lists(st.sampled_from(sorted(_ALLOWED_MEMBERS) + sorted(_REFUSED_MEMBERS)), min_size=1, max_size=5))
def test_a_group_is_refused_exactly_when_it_holds_an_object_the_loader_lacks(kinds):
    members = [(_ALLOWED_MEMBERS | _REFUSED_MEMBERS)[k]() for k in kinds]
    doc = Document(roots=[new("DisplayGroup", members=members)])
    found = check(doc, POMME)
    assert refuses(found) == any(k in _REFUSED_MEMBERS for k in kinds)
    refused_paths = sorted(f.path for f in found if rules([f]) == {"object"})
    assert refused_paths == sorted(f"0/m{i}" for i, k in enumerate(kinds) if k in _REFUSED_MEMBERS)


def test_a_field_of_the_wrong_kind_is_a_finding_not_a_crash():
    doc = game_model()
    tex = doc.node_at("0/m0/c1/c1/c1")
    assert tex.type_name == "MipmapTexture"
    tex.fields["pixelType"] = "not a number"
    found = check(doc, POMME)
    assert [f.path for f in found if rule_of(f) == "undecoded"] == ["0/m0/c1/c1/c1"]

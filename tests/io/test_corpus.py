"""Every real file in ../shared/corpus: reads, round-trips, and re-saves byte-identically."""
from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import corpus_files, corpus_root
from threedmf.io import read, read_bytes, write_bytes
from threedmf.model import first_difference

FILES = corpus_files()
IDS = [p.name for p in FILES]
BINARY = [p for p in FILES if p.read_bytes()[:4] == b"3DMF"]

#: The two files the corpus README calls malformed, with what a reader must say about them.
MALFORMED = {
    "jwwalker_Quesa__WriteSwitchStyle.3dmf": ("error", "Container not closed"),
    "jorio_Nanosaur__Diloph.3dmf": ("warning", "trailing data"),
}

pytestmark = pytest.mark.skipif(not FILES, reason=f"3DMF corpus not found at {corpus_root()} (set THREEDMF_CORPUS)")


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_reads_without_errors(path: Path):
    doc = read(path)
    assert doc.roots, "no objects read"
    errors = [f for f in doc.findings if f.severity == "error"]
    if path.name in MALFORMED:
        severity, text = MALFORMED[path.name]
        assert any(f.severity == severity and text in f.message for f in doc.findings), doc.findings
        if severity == "error":
            assert errors and all(f.location.line for f in errors), "text errors carry line:column"
        return
    assert not errors, errors


@pytest.mark.parametrize("path", [p for p in FILES if "GeoWarn" in p.name or "TopoErr" in p.name],
                         ids=[p.name for p in FILES if "GeoWarn" in p.name or "TopoErr" in p.name])
def test_degenerate_models_warn(path: Path):
    doc = read(path)
    warnings = [f for f in doc.findings if f.severity == "warning"]
    assert warnings, "a GeoWarn/TopoErr model must read with a warning"
    assert all(f.location.line is not None for f in warnings)


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_text_binary_round_trip(path: Path):
    """read -> text -> read -> binary -> read -> little-endian binary -> read: one model throughout."""
    original = read(path)
    via_text = read_bytes(write_bytes(original, "text"))
    assert first_difference(original, via_text) is None, first_difference(original, via_text)
    via_binary = read_bytes(write_bytes(via_text, "binary"))
    assert first_difference(original, via_binary) is None, first_difference(original, via_binary)
    little = write_bytes(via_binary, "binary", "little")
    assert little[:4] == b"FMD3"
    via_little = read_bytes(little)
    assert via_little.byteorder == "little"
    assert first_difference(original, via_little) is None, first_difference(original, via_little)
    for doc in (via_text, via_binary, via_little):
        assert not [f for f in doc.findings if f.severity == "error"]


@pytest.mark.parametrize("path", BINARY, ids=[p.name for p in BINARY])
def test_binary_resave_is_byte_identical(path: Path):
    data = path.read_bytes()
    out = write_bytes(read_bytes(data), "binary")
    if out != data:
        first = next(i for i in range(min(len(out), len(data))) if out[i] != data[i]) if len(out) == len(data) else None
        pytest.fail(f"re-saved bytes differ (sizes {len(data)} -> {len(out)}, first difference at {first})")


def test_little_endian_resave_is_byte_identical():
    """Both byte orders are symmetric: LE -> read -> LE reproduces the bytes."""
    for path in BINARY[:10]:
        little = write_bytes(read_bytes(path.read_bytes()), "binary", "little")
        assert write_bytes(read_bytes(little), "binary", "little") == little, path.name


def _by_name(name: str) -> Path:
    for p in FILES:
        if p.name == name:
            return p
    pytest.skip(f"{name} not in the corpus")


def test_text_and_binary_twins_hold_the_same_scene():
    text = read(_by_name("jwwalker_Quesa__quesa.3dmf"))
    binary = read(_by_name("jwwalker_Quesa__Quesa_Logo.3dmf"))
    assert text.encoding == "text" and binary.encoding == "binary"
    assert first_difference(text, binary) is None


def test_real_world_edit_pair_differs_by_the_added_shader():
    before = read(_by_name("jorio_Bugdom__AntHill_Models-7ee2af0.3dmf"))
    after = read(_by_name("jorio_Bugdom__AntHill_Models.3dmf"))
    diff = first_difference(before, after)
    assert diff is not None and "Shader" in diff
    assert after.type_counts().get("Shader", 0) > before.type_counts().get("Shader", 0)


def test_references_are_shared_objects():
    doc = read(_by_name("jwwalker_Quesa__nurb.3DMF"))
    refs = [n for n in doc.nodes() if n.type_name == "Reference"]
    assert len(refs) == 8
    assert len({id(r.target) for r in refs}) == 1, "all eight markers share one attribute set"
    target = refs[0].target
    assert target.type_name == "AttributeSet" and target.children[0].type_name == "DiffuseColor"


def test_custom_types_and_unknown_objects_survive():
    path = _by_name("jwwalker_Quesa__ndc-textured-background.3dmf")
    doc = read(path)
    unknown = [n for n in doc.nodes() if n.category == "unknown"]
    assert any(n.type_name == "com.write-brain:GenValue" for n in unknown)
    assert write_bytes(doc, "binary") == path.read_bytes()
    text = write_bytes(doc, "text").decode("latin-1")
    assert 'Type ( -9 "com.write-brain:GenValue" )' in text
    assert "UnknownBinary ( -9 68 BigEndian" in text


def test_unaligned_objects_after_trimesh():
    doc = read(_by_name("jwwalker_Quesa__Pod_Racer.3dmf"))
    offsets = [n.loc for n in doc.nodes() if n.type_name == "AttributeArray"]
    assert any(off % 4 for off in offsets), "Pod Racer has AttributeArrays at unaligned offsets"


def test_trailing_junk_is_kept_on_binary_save():
    path = _by_name("jorio_Nanosaur__Diloph.3dmf")
    doc = read(path)
    assert len(doc.trailing) == 67584
    assert write_bytes(doc, "binary") == path.read_bytes()

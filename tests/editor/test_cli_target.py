"""``3dmf validate --target pomme`` and the ``--json`` output of info, tree and validate.

The JSON tests parse the output and look for the documented keys, so a script checking a game folder
can rely on them; the target tests check the exit code (1 when the game would refuse a file).
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import corpus_root
from threedmf.editor.cli import main
from threedmf.io.files import write_bytes
from threedmf.model.document import Document
from threedmf.model.node import new

CORPUS = corpus_root()
GAME = sorted(CORPUS.glob("jorio_*.3dmf")) if CORPUS.is_dir() else []
needs_corpus = pytest.mark.skipif(not GAME, reason=f"game files of the corpus not found at {CORPUS}")

FINDING_KEYS = {"severity", "message", "path", "offset", "line", "column", "rule", "source"}
MODEL_KEYS = {"index", "path", "meshes", "mesh_paths", "triangles", "points", "textured_meshes"}


def _mesh():
    tm = new("TriMesh", points=np.eye(3, dtype=np.float32), triangles=np.array([[0, 1, 2]], np.uint32))
    tm.children = [new("AttributeSet", children=[new("DiffuseColor")])]
    return tm


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    """A conforming model file and hand-made breaches of the loader's rules."""
    out = {}
    good = Document(roots=[new("DisplayGroup", members=[_mesh()])])
    out["good"] = tmp_path / "good.3dmf"
    out["good"].write_bytes(write_bytes(good))
    out["box"] = tmp_path / "box.3dmf"
    out["box"].write_bytes(write_bytes(Document(roots=[new("DisplayGroup", members=[_mesh(), new("Box")])])))
    out["translate"] = tmp_path / "translate.3dmf"
    out["translate"].write_bytes(write_bytes(Document(roots=[new("DisplayGroup", members=[new("Translate"), _mesh()])])))
    out["little"] = tmp_path / "little.3dmf"
    out["little"].write_bytes(write_bytes(good, byteorder="little"))
    old = Document(roots=[new("DisplayGroup", members=[_mesh()])], version=(1, 0))
    out["v10"] = tmp_path / "v10.3dmf"
    out["v10"].write_bytes(write_bytes(old))
    out["text"] = tmp_path / "text.3dmf"
    out["text"].write_bytes(write_bytes(good, "text"))
    return out


def run(capsys, *argv) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    return code, capsys.readouterr().out


def test_conforming_file_passes(files, capsys):
    code, out = run(capsys, "validate", "--target", "pomme", files["good"])
    assert code == 0 and out == ""


@pytest.mark.parametrize("name, rule, where", [
    ("box", "object", "@"), ("translate", "object", "@"), ("little", "byteorder", "@0"), ("v10", "version", "@0"),
    ("text", "encoding", "@0"),
])
def test_each_breach_exits_1_with_location_and_rule(files, capsys, name, rule, where):
    code, out = run(capsys, "validate", "--target", "pomme", files[name])
    assert code == 1
    lines = [ln for ln in out.splitlines() if f"[rule {rule}:" in ln]
    assert lines, out
    assert lines[0].startswith(f"{files[name]}:{where}") and ": error: pomme: " in lines[0]


def test_object_findings_name_the_path(files, capsys):
    code, out = run(capsys, "validate", "--target", "pomme", files["box"])
    assert code == 1 and out.rstrip().endswith("[0/m1]") and "Box is not read by the game" in out


def test_exit_1_when_any_of_several_files_is_refused(files, capsys):
    code, out = run(capsys, "validate", "--target", "pomme", files["good"], files["box"])
    assert code == 1 and str(files["good"]) not in out


def test_unknown_target_is_a_usage_error(files):
    result = subprocess.run([sys.executable, "-m", "threedmf.editor.cli", "validate", "--target", "nope", str(files["good"])],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "Traceback" not in result.stderr


def test_validate_json_has_one_entry_per_file(files, capsys):
    code, out = run(capsys, "validate", "--target", "pomme", "--json", files["good"], files["box"], files["little"])
    assert code == 1
    data = json.loads(out)
    assert data["schema"] == "3dmf-validate/1" and data["target"] == "pomme"
    assert data["ok"] is False and data["refused"] == 2
    assert [e["file"] for e in data["files"]] == [str(files[k]) for k in ("good", "box", "little")]
    for entry in data["files"]:
        assert set(entry) == {"file", "ok", "readable", "errors", "warnings", "refused", "models", "findings"}
        for f in entry["findings"]:
            assert set(f) == FINDING_KEYS
        for m in entry["models"]:
            assert set(m) == MODEL_KEYS
    good, box, _ = data["files"]
    assert good["ok"] and good["refused"] is False and good["findings"] == []
    (hit,) = [f for f in box["findings"] if f["rule"] == "object"]
    assert hit["path"] == "0/m1" and hit["offset"] > 0 and hit["source"] == "target: pomme"


def test_validate_json_without_target_and_on_an_unreadable_file(files, tmp_path, capsys):
    junk = tmp_path / "junk.3dmf"
    junk.write_bytes(b"3DMF" + b"\xff" * 12)
    code, out = run(capsys, "validate", "--json", files["good"], junk)
    data = json.loads(out)
    assert code == 1 and data["target"] is None and data["refused"] == 0
    good, bad = data["files"]
    assert good["ok"] and good["refused"] is None and good["models"] is None
    assert bad["readable"] is False and bad["errors"] == 1 and bad["findings"][0]["source"] == "read"


def test_info_json_keys(files, capsys):
    code, out = run(capsys, "info", "--json", files["good"])
    data = json.loads(out)
    assert code == 0 and data["schema"] == "3dmf-info/1"
    assert {"file", "bytes", "encoding", "byteorder", "version", "flags", "flag_names", "objects", "top_level",
            "references", "toc", "trailing_bytes", "bounds", "types", "findings", "scene", "models"} <= set(data)
    assert data["encoding"] == "binary" and data["version"] == [1, 6] and data["types"]["TriMesh"] == 1
    assert data["bounds"]["space"] == "world" and len(data["bounds"]["min"]) == 3
    (model,) = data["models"]
    assert set(model) == MODEL_KEYS and model["path"] == "0/m0" and model["triangles"] == 1


def test_tree_json_lists_every_node_in_file_order(files, capsys):
    code, out = run(capsys, "tree", "--json", files["box"])
    data = json.loads(out)
    assert code == 0 and data["schema"] == "3dmf-tree/1"
    assert [n["path"] for n in data["nodes"]] == ["0", "0/m0", "0/m0/c0", "0/m0/c0/c0", "0/m1"]
    assert [n["role"] for n in data["nodes"]][:2] == ["root", "member"]
    assert all(set(n) == {"path", "depth", "role", "type", "label", "summary", "offset"} for n in data["nodes"])
    code, out = run(capsys, "tree", "--json", "--depth", "0", files["box"])
    assert [n["path"] for n in json.loads(out)["nodes"]] == ["0"]


@needs_corpus
def test_the_game_folder_passes_in_one_call(capsys):
    code, out = run(capsys, "validate", "--target", "pomme", "--json", *GAME)
    data = json.loads(out)
    assert code == 0 and data["ok"] and data["refused"] == 0 and len(data["files"]) == len(GAME)
    assert all(e["errors"] == 0 for e in data["files"])
    code, out = run(capsys, "validate", "--target", "pomme", "-q", *GAME)
    assert code == 0 and out == ""


def test_info_names_the_models_as_the_game_numbers_them(files, capsys):
    code, out = run(capsys, "info", files["box"])
    assert code == 0
    (line,) = [ln for ln in out.splitlines() if ln.startswith("models:")]
    assert "1 as the Pangea game ports number them (0=0/m0)" in line

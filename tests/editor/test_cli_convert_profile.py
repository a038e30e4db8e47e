"""``3dmf convert IN OUT --profile pomme [--report R.json]``: game files byte-identical, others rebuilt,
a summary on stdout, the JSON report with paths, one-line refusals that leave no output behind."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from threedmf.editor.cli import main
from threedmf.io import read, write
from threedmf.model import new
from threedmf.model.document import Document
from threedmf.model.targets import POMME, check, refuses


def run(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.corpus
def test_every_game_file_is_written_byte_identical(corpus_dir, tmp_path, capsys):
    games = sorted(p for p in corpus_dir.iterdir() if p.is_file() and p.name.startswith("jorio_"))
    assert games
    for src in games:
        dst = tmp_path / src.name
        code, out, err = run(capsys, "convert", src, dst, "--profile", "pomme")
        assert code == 0, err
        assert dst.read_bytes() == src.read_bytes(), src.name
        assert "written unchanged" in out


@pytest.mark.corpus
def test_a_text_game_model_converts_back_to_the_binary_originals_meshes(corpus_dir, tmp_path, capsys):
    src = corpus_dir / "jorio_Bugdom__Pond_Models.3dmf"
    if not src.exists():
        pytest.skip("Pond_Models not in the corpus")
    txt, back, report = tmp_path / "Pond.txt", tmp_path / "Pond.3dmf", tmp_path / "Pond.json"
    assert run(capsys, "convert", src, txt, "--text")[0] == 0
    code, out, err = run(capsys, "convert", txt, back, "--profile", "pomme", "--report", report)
    assert code == 0, err
    assert out.startswith("Pond.txt -> pomme: ") and "triangles" in out
    original, got = read(src), read(back)
    assert not refuses(check(got, POMME))
    a = [n for n in original.nodes() if n.type_name == "TriMesh"]
    b = [n for n in got.nodes() if n.type_name == "TriMesh"]
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert np.array_equal(np.asarray(x.fields["points"]), np.asarray(y.fields["points"]))
        assert np.array_equal(np.asarray(x.fields["triangles"], np.int64), np.asarray(y.fields["triangles"], np.int64))
    tex = lambda d: [bytes(np.asarray(n.fields["image"], np.uint8)) for n in d.nodes()
                     if n.type_name in ("PixmapTexture", "MipmapTexture")]
    assert tex(original) == tex(got)
    data = json.loads(report.read_text())
    assert data["profile"] == "pomme" and data["output"] == str(back) and not data["unchanged"]
    assert {"kind": "encoding", "path": "", "detail": "text file written as binary"} in data["changes"]


@pytest.mark.corpus
def test_a_quesa_scene_is_rebuilt_and_every_change_is_listed_with_its_path(corpus_dir, tmp_path, capsys):
    src = corpus_dir / "jwwalker_Quesa__Quesa_Logo.3dmf"
    if not src.exists():
        pytest.skip("Quesa_Logo not in the corpus")
    dst, report = tmp_path / "logo.3dmf", tmp_path / "logo.json"
    code, out, err = run(capsys, "convert", src, dst, "--profile", "pomme", "--report", report)
    assert code == 0, err
    assert "  transform-baked: 2: Rotate baked into points and normals" in out.splitlines()
    assert any(line.startswith("  tessellated: 3: Torus") for line in out.splitlines())
    assert not refuses(check(read(dst), POMME))
    kinds = {c["kind"] for c in json.loads(report.read_text())["changes"]}
    assert {"transform-baked", "tessellated", "camera-dropped", "light-dropped", "style-dropped"} <= kinds
    code, _, err = run(capsys, "validate", "--target", "pomme", dst)
    assert code == 0, err


def test_a_lines_only_file_is_refused_in_one_line_and_nothing_is_written(tmp_path, capsys):
    src, dst = tmp_path / "lines.3dmf", tmp_path / "out.3dmf"
    doc = Document()
    doc.roots.append(new("Line", vertices=np.array([[0, 0, 0], [1, 1, 1]], np.float32)))
    write(doc, src, encoding="binary")
    code, out, err = run(capsys, "convert", src, dst, "--profile", "pomme", "--report", tmp_path / "r.json")
    assert code == 1 and out == ""
    assert err.count("\n") == 1 and "nothing drawable as triangles" in err
    assert not dst.exists() and not (tmp_path / "r.json").exists()


def test_usage_errors(tmp_path, capsys):
    src = tmp_path / "box.3dmf"
    doc = Document()
    doc.roots.append(new("Box"))
    write(doc, src, encoding="binary")
    code, _, err = run(capsys, "convert", src, tmp_path / "o.3dmf", "--profile", "nosuchgame")
    assert code == 2 and "unknown profile" in err
    code, _, err = run(capsys, "convert", src, tmp_path / "o.3dmf", "--binary", "--report", tmp_path / "r.json")
    assert code == 2 and "--profile" in err
    with pytest.raises(SystemExit) as info:  # argparse: --profile and --text/--binary exclude each other
        main(["convert", str(src), str(tmp_path / "o.3dmf"), "--profile", "pomme", "--text"])
    assert info.value.code == 2
    code, out, err = run(capsys, "convert", src, tmp_path / "o.3dmf", "--profile", "pomme")
    assert code == 0 and "1 tessellated" in out and Path(tmp_path / "o.3dmf").exists()


# -- File > Save for Target… (the editor's side; skipped without Qt) --------------------------------------------


@pytest.fixture
def window(qtbot, tmp_path):
    pytest.importorskip("PySide6.QtWidgets")
    pytest.importorskip("pyvistaqt")
    from tests.conftest import main_window

    w = main_window(tmp_path)
    errors: list[str] = []
    w.target_save.show_error = lambda title, text: errors.append(text)
    w.errors = errors
    w.file_ops.ask_save = lambda name: "discard"
    yield w
    w.close()
    w.deleteLater()


@pytest.mark.gui
@pytest.mark.corpus
def test_save_for_target_shows_the_changes_first_and_writes_the_converted_document(qtbot, window, corpus_dir, tmp_path):
    from tests.conftest import open_and_wait

    src = corpus_dir / "jwwalker_Quesa__Quesa_Logo.3dmf"
    if not src.exists():
        pytest.skip("Quesa_Logo not in the corpus")
    open_and_wait(qtbot, window, src)
    asked = []
    target = tmp_path / "logo.3dmf"
    window.target_save.choose_path = lambda: str(target)
    window.target_save.ask = lambda parent, path, summary, changes: asked.append((summary, changes)) or False
    window.actions_by_name["save_for_target"].trigger()
    assert len(asked) == 1 and not target.exists()  # Cancel writes nothing
    summary, changes = asked[0]
    assert summary.startswith("jwwalker_Quesa__Quesa_Logo.3dmf -> pomme: ") and any("Torus" in c for c in changes)
    window.target_save.ask = lambda *a: True
    window.actions_by_name["save_for_target"].trigger()
    assert target.exists() and not refuses(check(read(target), POMME))
    assert window.session.doc.path == str(src) or Path(window.session.doc.path) == src  # the open document is untouched
    assert window.errors == []


@pytest.mark.gui
def test_save_for_target_refuses_a_lines_only_document_with_one_line(qtbot, window, tmp_path):
    from tests.conftest import open_and_wait

    src = tmp_path / "lines.3dmf"
    doc = Document()
    doc.roots.append(new("Line", vertices=np.array([[0, 0, 0], [1, 1, 1]], np.float32)))
    write(doc, src, encoding="binary")
    open_and_wait(qtbot, window, src)
    assert window.target_save.save_to(tmp_path / "out.3dmf", confirm=False) is False
    assert len(window.errors) == 1 and "nothing drawable as triangles" in window.errors[0]
    assert not (tmp_path / "out.3dmf").exists()

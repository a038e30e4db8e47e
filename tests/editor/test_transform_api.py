"""The console/scripting API: window.move_selection / rotate_selection / scale_selection on corpus files.

Each call is one undo step; the saved file's bounds as ``3dmf info --json``
prints them match the scene before the edit, transformed about the
selection's drawn box centre; undoing everything saves the original again.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from threedmf.editor import cli
from threedmf.io.files import read, write_bytes
from threedmf.model import transform_edit as te
from threedmf.model.paths import is_within
from threedmf.model.scene import transforms as tf
from threedmf.model.scene.evaluate import evaluate

from tests.conftest import main_window, open_and_wait

pytestmark = pytest.mark.gui


@pytest.fixture
def window(qtbot, tmp_path):
    win = main_window(tmp_path)
    win.file_ops.ask_save = lambda name: "discard"
    win.file_ops.show_error = lambda title, text: pytest.fail(f"unexpected error box: {text}")
    yield win
    win.close()
    win.deleteLater()


def info_bounds(path, capsys) -> tuple[np.ndarray, np.ndarray]:
    capsys.readouterr()
    cli.main(["info", "--json", str(path)])
    bounds = json.loads(capsys.readouterr().out)["bounds"]
    return np.array(bounds["min"]), np.array(bounds["max"])


def expected(scene, paths, world):
    pts = [tf.apply(world, i.points) if any(is_within(tuple(i.path), p) for p in paths) else i.points
           for i in scene.items]
    allp = np.concatenate(pts)
    return allp.min(axis=0), allp.max(axis=0)


def check(got, want) -> None:
    size = max(1.0, float(np.max(np.abs(np.concatenate(want)))))
    for g, w in zip(got, want):
        np.testing.assert_allclose(g, w, rtol=0, atol=2e-6 * size)


@pytest.mark.parametrize("name, encoding, selected", [
    ("jorio_Bugdom__AntHill_Models.3dmf", "binary", [("0", "m1"), ("0", "m3")]),
    ("jwwalker_Quesa__Mesh.3dmf", "text", [("0",)]),
])
def test_console_edits_show_in_info_bounds_and_undo_restores_the_file(qtbot, window, corpus_dir, tmp_path,
                                                                      capsys, name, encoding, selected):
    source = corpus_dir / name
    if not source.exists():
        pytest.skip(f"{name} not in the corpus")
    original = write_bytes(read(source), encoding=encoding)
    open_and_wait(qtbot, window, source)
    session = window.session
    session.select(selected)
    out = tmp_path / ("edited" + source.suffix)
    calls = [("move_selection((1.5, -2.0, 4.25))", lambda p: tf.translate((1.5, -2.0, 4.25))),
             ("rotate_selection('z', 30)", lambda p: te.rotation_matrix("z", 30, p)),
             ("scale_selection((2, 1, 0.5))", lambda p: te.scale_matrix((2, 1, 0.5), p)),
             ("rotate_selection((1, 0, 1), -60)", lambda p: te.rotation_matrix((1, 0, 1), -60, p))]
    for n, (call, world_of) in enumerate(calls, 1):
        before = evaluate(session.doc)
        pivot = te.selection_pivot(session.doc, selected, before)
        result = window.console.execute(call)
        assert result.strip() == "True", result
        assert session.history.index == n  # one undo step each
        assert window.file_ops.save_as(out, encoding=encoding)
        check(info_bounds(out, capsys), expected(before, selected, world_of(pivot)))
    while session.history.can_undo:
        session.undo()
    assert window.file_ops.save_as(out, encoding=encoding)
    assert out.read_bytes() == original


def test_nothing_selected_is_refused_with_a_message(qtbot, window, corpus_dir):
    source = corpus_dir / "jorio_Bugdom__Foot.3dmf"
    if not source.exists():
        pytest.skip("Foot not in the corpus")
    open_and_wait(qtbot, window, source)
    window.session.select([])
    with qtbot.waitSignal(window.session.refused, timeout=2000) as blocker:
        assert window.move_selection((1, 0, 0)) is False
    assert "nothing selected" in blocker.args[0]
    assert window.session.history.index == 0

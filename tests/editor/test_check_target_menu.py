"""View ▸ Check for Target in the editor: the game target's findings land in the Findings dock."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from PySide6.QtWidgets import QMenu  # noqa: E402

from threedmf.io.files import write_bytes  # noqa: E402
from threedmf.model.document import Document  # noqa: E402
from threedmf.model.node import new  # noqa: E402

from tests.conftest import main_window, open_and_wait  # noqa: E402

pytestmark = pytest.mark.gui


@pytest.fixture
def window(qtbot, tmp_path):
    w = main_window(tmp_path)
    w.file_ops.ask_save = lambda name: "discard"
    yield w
    w.file_ops.ask_save = lambda name: "discard"
    w.close()
    w.deleteLater()


def _model(*extra) -> Document:
    tm = new("TriMesh", points=np.eye(3, dtype=np.float32), triangles=np.array([[0, 1, 2]], np.uint32))
    tm.children = [new("AttributeSet", children=[new("DiffuseColor")])]
    return Document(roots=[new("DisplayGroup", members=[tm, *extra])])


def test_the_view_menu_has_one_action_per_target(window):
    menu = window.findChild(QMenu, "checkTargetMenu")
    assert menu is not None
    assert [a.objectName() for a in menu.actions()] == ["action_check_target_pomme"]
    assert "check_target_pomme" in window.actions_by_name


def test_check_shows_refusals_with_their_source_and_selects_the_object(qtbot, window, tmp_path):
    path = tmp_path / "box.3dmf"
    path.write_bytes(write_bytes(_model(new("Box"))))
    open_and_wait(qtbot, window, path)
    window.actions_by_name["check_target_pomme"].trigger()
    view = window.findings
    rows = [(f.path, src) for f, src in zip(view.model.rows, view.model.sources)]
    assert ("0/m1", "target: pomme") in rows
    row = rows.index(("0/m1", "target: pomme"))
    assert view.model.rows[row].severity == "error" and str(view.model.rows[row].location).startswith("@")
    assert "refuse" in window.statusBar().currentMessage()
    assert view.select_row(row)


def test_a_conforming_file_gets_no_target_rows(qtbot, window, tmp_path):
    path = tmp_path / "good.3dmf"
    path.write_bytes(write_bytes(_model()))
    open_and_wait(qtbot, window, path)
    window.actions_by_name["check_target_pomme"].trigger()
    assert not [s for s in window.findings.model.sources if s.startswith("target:")]
    assert "loads" in window.statusBar().currentMessage()

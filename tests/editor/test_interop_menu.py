"""File ▸ Export… and File ▸ Import… in the editor window."""
from __future__ import annotations

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")
pytest.importorskip("threedmf.io.gltf_export")

from threedmf.io.interop import LossReport  # noqa: E402
from threedmf.model import new  # noqa: E402
from threedmf.model.document import Document  # noqa: E402

from tests.conftest import REPO_ROOT, main_window, open_and_wait  # noqa: E402

pytestmark = pytest.mark.gui
SAMPLE = REPO_ROOT / "editor" / "samples" / "sample.3dmf"


@pytest.fixture
def window(qtbot, tmp_path):
    w = main_window(tmp_path)
    errors: list[str] = []
    w.interop.show_error = lambda title, text: errors.append(text)
    w.errors = errors
    w.file_ops.ask_save = lambda name: "discard"
    yield w
    w.file_ops.ask_save = lambda name: "discard"
    w.close()
    w.deleteLater()


def test_the_file_menu_has_import_and_export(window):
    texts = [a.text() for a in window.findChild(type(window.menuBar().actions()[0].menu()), "fileMenu").actions()]
    assert "&Import…" in texts and "&Export…" in texts
    assert window.actions_by_name["export"].shortcut().toString() == "Ctrl+Shift+E"


def test_export_shows_the_loss_summary_before_saving_and_cancel_writes_nothing(qtbot, window, tmp_path):
    open_and_wait(qtbot, window, SAMPLE)
    asked = []
    window.interop.ask_export = lambda parent, path, summary, losses: asked.append((path, summary, losses)) or False
    target = tmp_path / "out.glb"
    window.interop.choose_export_path = lambda: str(target)
    window.actions_by_name["export"].trigger()
    assert len(asked) == 1 and not target.exists()
    path, summary, _ = asked[0]
    assert path == str(target) and summary.startswith("sample.3dmf -> out.glb: ") and "triangles" in summary

    window.interop.ask_export = lambda parent, path, summary, losses: True
    window.actions_by_name["export"].trigger()
    assert target.read_bytes()[:4] == b"glTF" and not window.errors
    assert "Exported sample.3dmf -> out.glb" in window.statusBar().currentMessage()


def test_export_by_extension_and_refusals(qtbot, window, tmp_path):
    open_and_wait(qtbot, window, SAMPLE)
    assert window.interop.export_to(tmp_path / "out.obj", confirm=False)
    assert (tmp_path / "out.obj").read_bytes().startswith(b"#") or (tmp_path / "out.obj").stat().st_size > 0
    assert not window.interop.export_to(tmp_path / "out.fbx", confirm=False)
    assert not window.interop.export_to(tmp_path, confirm=False)  # a folder: refused, one message
    assert len(window.errors) == 2


def _fake_import(monkeypatch):
    def fake(path):
        doc = Document()
        doc.roots.extend([new("Box"), new("Box")])
        return doc, LossReport(counts={"objects": 2})

    monkeypatch.setattr("threedmf.io.interop.import_path", fake)


def test_import_into_the_current_document_is_one_undo_step_at_the_selection(qtbot, window, tmp_path, monkeypatch):
    _fake_import(monkeypatch)
    open_and_wait(qtbot, window, SAMPLE)
    doc = window.session.doc
    before = len(doc.roots)
    window.session.select([("0",)])  # the ViewHints: imported objects go right after it
    window.interop.choose_import_path = lambda: str(tmp_path / "in.glb")
    window.interop.ask_import_place = lambda parent, name: "into"
    window.actions_by_name["import"].trigger()
    assert len(doc.roots) == before + 2 and [n.type_name for n in doc.roots[1:3]] == ["Box", "Box"]
    assert window.session.modified and window.session.undo_stack.undoText() == "Import in.glb"
    assert window.session.selection.paths and set(window.session.selection.paths) == {("1",), ("2",)}
    window.session.undo()
    assert len(doc.roots) == before


def test_import_as_a_new_document(qtbot, window, tmp_path, monkeypatch):
    _fake_import(monkeypatch)
    open_and_wait(qtbot, window, SAMPLE)
    assert window.interop.import_from(tmp_path / "in.glb", "new")
    doc = window.session.doc
    assert doc.path in (None, "") and [n.type_name for n in doc.roots] == ["Box", "Box"]
    assert window.session.modified  # unsaved work: closing asks


def test_import_of_a_bad_file_is_a_message(qtbot, window, tmp_path):
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"not a glb")
    before = window.session.doc
    assert not window.interop.import_from(bad, "into")
    assert len(window.errors) == 1 and "bad.glb" in window.errors[0]
    assert window.session.doc is before and len(before.roots) == 0

"""Crash recovery: a modified document is written to a recovery folder, and a later start restores it."""
from __future__ import annotations

import json
import os

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from tests.conftest import main_window
from threedmf.editor.autosave import Autosave, pending
from threedmf.editor.session import Session
from threedmf.io import read
from threedmf.model import new
from threedmf.model.commands import Insert
from threedmf.model.document import Document

pytestmark = pytest.mark.gui


def modified_session(tmp_path) -> Session:
    original = tmp_path / "scene.3dmf"
    from threedmf.io import write

    write(Document(roots=[new("Box")]), original, encoding="text")
    doc = read(original)
    session = Session(doc)
    session.push(Insert((), "roots", 1, new("Torus")))
    return session


def test_writes_only_when_modified_and_on_the_timer(qtbot, tmp_path):
    session = Session(Document(roots=[new("Box")]))
    saver = Autosave(session, tmp_path / "recovery", interval_ms=50)
    assert not saver.write_now()  # nothing to recover
    session.push(Insert((), "roots", 1, new("Torus")))
    with qtbot.waitSignal(saver.written, timeout=3000):
        pass  # the timer fires by itself
    assert saver.data_path.exists() and saver.sidecar_path.exists()
    assert read(saver.data_path) == session.doc
    info = json.loads(saver.sidecar_path.read_text())
    assert info["pid"] == os.getpid() and info["original"] is None
    saver.stop()
    saver.discard()
    assert not saver.data_path.exists() and not saver.sidecar_path.exists()


def test_files_of_a_running_editor_are_not_offered(qtbot, tmp_path):
    session = modified_session(tmp_path)
    saver = Autosave(session, tmp_path / "recovery", interval_ms=10_000_000)
    assert saver.write_now()
    assert pending(tmp_path / "recovery") == []  # that is us, still running


def test_left_behind_files_are_restored(qtbot, tmp_path):
    session = modified_session(tmp_path)
    folder = tmp_path / "recovery"
    saver = Autosave(session, folder, interval_ms=10_000_000)
    assert saver.write_now()
    info = json.loads(saver.sidecar_path.read_text())
    info["pid"] = 2 ** 22 + 12345  # a process that no longer exists: the editor crashed
    saver.sidecar_path.write_text(json.dumps(info))
    [entry] = pending(folder)
    assert entry.original == str(tmp_path / "scene.3dmf")
    doc = entry.load()
    assert doc == session.doc
    assert (doc.path, doc.encoding) == (str(tmp_path / "scene.3dmf"), "text")  # saving goes back to the original
    entry.discard()
    assert pending(folder) == [] and list(folder.iterdir()) == []


def test_a_failed_autosave_is_reported_not_raised(qtbot, tmp_path):
    session = modified_session(tmp_path)
    blocker = tmp_path / "file-not-folder"
    blocker.write_text("x")
    saver = Autosave(session, blocker / "recovery", interval_ms=10_000_000)
    with qtbot.waitSignal(saver.failed, timeout=1000) as got:
        assert not saver.write_now()
    assert "autosave failed" in got.args[0]


def test_a_new_window_offers_and_restores_a_crashed_document(qtbot, tmp_path):
    from threedmf.editor.app import offer_recovery

    folder = tmp_path / "recovery"
    crashed = modified_session(tmp_path)
    saver = Autosave(crashed, folder, interval_ms=10_000_000)
    assert saver.write_now()
    info = json.loads(saver.sidecar_path.read_text())
    info["pid"] = 2 ** 22 + 12345  # that editor is gone
    saver.sidecar_path.write_text(json.dumps(info))

    window = main_window(tmp_path, autosave_dir=folder)
    try:
        offered = []
        assert offer_recovery(window, ask=lambda entries: offered.append(entries) or True) == 1
        assert len(offered[0]) == 1
        assert window.session.doc == crashed.doc
        assert window.session.doc.path == str(tmp_path / "scene.3dmf")
        assert window.isWindowModified()  # restored work is unsaved work
        assert not saver.data_path.exists()  # the old copy is retired...
        assert window.autosave.data_path.exists()  # ...after this window wrote its own
        assert window.file_ops.save()  # Save goes to the original file, in its encoding
        assert read(tmp_path / "scene.3dmf") == crashed.doc and not window.autosave.data_path.exists()
        assert list(folder.iterdir()) == []
    finally:
        window.close()
        window.deleteLater()


def test_declining_the_restore_discards_the_files(qtbot, tmp_path):
    from threedmf.editor.app import offer_recovery

    folder = tmp_path / "recovery"
    saver = Autosave(modified_session(tmp_path), folder, interval_ms=10_000_000)
    assert saver.write_now()
    info = json.loads(saver.sidecar_path.read_text())
    info["pid"] = 2 ** 22 + 12345
    saver.sidecar_path.write_text(json.dumps(info))

    class Host:  # offer_recovery needs only the recovery folder when the answer is no
        class autosave:
            pass

    Host.autosave.folder = folder
    assert offer_recovery(Host(), ask=lambda entries: False) == 0
    assert list(folder.iterdir()) == []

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


def crashed_recovery(tmp_path, folder, **owner) -> Autosave:
    """A recovery file as a crashed editor left it, its sidecar's owner fields replaced by ``owner``."""
    saver = Autosave(modified_session(tmp_path), folder, interval_ms=10_000_000)
    assert saver.write_now()
    saver.stop()
    info = json.loads(saver.sidecar_path.read_text())
    info.update(owner)
    saver.sidecar_path.write_text(json.dumps(info))
    return saver


def test_the_sidecar_records_pid_start_time_boot_id_and_host(qtbot, tmp_path):
    from threedmf.editor import process_identity

    saver = crashed_recovery(tmp_path, tmp_path / "recovery")
    info = json.loads(saver.sidecar_path.read_text())
    me = process_identity.current()
    assert (info["pid"], info["start_time"], info["boot_id"], info["host"]) == (me.pid, me.start_time, me.boot_id,
                                                                                 me.host)


needs_proc = pytest.mark.skipif(not os.path.exists(f"/proc/{os.getpid()}/stat"), reason="no /proc: no start times")


@needs_proc
def test_recovery_is_offered_when_the_pid_now_belongs_to_another_process(qtbot, tmp_path):
    from threedmf.editor import process_identity

    folder = tmp_path / "recovery"
    me = process_identity.current()
    # our own pid, but a different start time: the crashed editor had this pid before us (pid reuse)
    reused = crashed_recovery(tmp_path, folder, start_time=me.start_time + 1)
    assert [e.data for e in pending(folder)] == [reused.data_path]
    reused.discard()
    # pid 1 is alive, but it is init, not an editor started at that time
    crashed_recovery(tmp_path, folder, pid=1, start_time=(process_identity.start_time(1) or 0) + 99)
    assert len(pending(folder)) == 1
    for entry in pending(folder):
        entry.discard()
    # written before a reboot: same pid and start time mean nothing under another boot id
    crashed_recovery(tmp_path, folder, boot_id="00000000-0000-0000-0000-000000000000")
    assert len(pending(folder)) == 1
    for entry in pending(folder):
        entry.discard()
    # pid, start time and boot id all match a running process: a live editor's files, not offered
    live = crashed_recovery(tmp_path, folder)
    assert pending(folder) == [] and live.data_path.exists()


def test_an_old_sidecar_with_a_pid_only_is_still_judged(qtbot, tmp_path):
    folder = tmp_path / "recovery"
    saver = crashed_recovery(tmp_path, folder)
    info = json.loads(saver.sidecar_path.read_text())
    for key in ("start_time", "boot_id", "host"):
        del info[key]
    saver.sidecar_path.write_text(json.dumps(info))
    assert pending(folder) == []  # our pid: running
    info["pid"] = 2 ** 22 + 12345
    saver.sidecar_path.write_text(json.dumps(info))
    assert len(pending(folder)) == 1


def test_an_unreadable_recovery_file_is_offered_once_then_moved_aside(qtbot, tmp_path):
    from threedmf.editor.app import offer_recovery

    folder = tmp_path / "recovery"
    saver = crashed_recovery(tmp_path, folder, pid=2 ** 22 + 12345)
    saver.data_path.write_bytes(b"damaged beyond reading")
    window = main_window(tmp_path, autosave_dir=folder)
    window.file_ops.ask_save = lambda name: "discard"  # never a modal question, whatever happens
    try:
        offered = []
        assert offer_recovery(window, ask=lambda entries: offered.append(entries) or True) == 0
        assert len(offered) == 1 and len(offered[0]) == 1
        message = window.statusBar().currentMessage()
        [moved] = (folder / "broken").glob("recovery-*.unreadable-*.3dmf")
        [moved_sidecar] = (folder / "broken").glob("recovery-*.unreadable-*.json")
        assert str(moved) in message and "could not be read" in message
        assert moved.read_bytes().endswith(b"damaged beyond reading") and moved_sidecar.exists()
        assert not saver.data_path.exists() and not saver.sidecar_path.exists()
        assert window.session.doc.path is None, "the window keeps what it had"
        # the next start does not offer it again
        assert pending(folder) == []
        assert offer_recovery(window, ask=lambda entries: pytest.fail("offered again")) == 0
    finally:
        window.close()
        window.deleteLater()


def test_a_damaged_sidecar_is_offered_as_untitled_and_an_orphan_sidecar_is_removed(qtbot, tmp_path):
    folder = tmp_path / "recovery"
    saver = crashed_recovery(tmp_path, folder)
    saver.sidecar_path.write_text("{ cut sh")  # sidecars are replaced atomically: no running editor wrote this
    [entry] = pending(folder)
    assert entry.original is None and entry.load() == saver.session.doc
    entry.discard()
    orphan = crashed_recovery(tmp_path, folder, pid=2 ** 22 + 12345)
    orphan.data_path.unlink()  # the editor ended between deleting its two files
    assert pending(folder) == [] and not orphan.sidecar_path.exists()
    live = crashed_recovery(tmp_path, folder)  # but a live editor's sidecar is left alone
    live.data_path.unlink()
    assert pending(folder) == [] and live.sidecar_path.exists()

"""The one background-task helper: results, errors, progress and cancel reach the UI thread; the warm-up uses it."""
from __future__ import annotations

import threading

import numpy as np
import pytest

pytest.importorskip("PySide6")
pytestmark = pytest.mark.gui

from PySide6.QtCore import QThread  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402
from threedmf.widgets.background import Task, TaskCancelled, run_in_background, running_tasks  # noqa: E402


def on_ui_thread() -> bool:
    return QThread.currentThread() is QApplication.instance().thread()


def test_the_result_and_progress_arrive_on_the_ui_thread(qtbot):
    seen = []
    task = Task(lambda control: [control.report(k) for k in range(3)] and threading.current_thread().name, name="adder")
    task.progress.connect(lambda v: seen.append(("progress", v, on_ui_thread())))
    task.succeeded.connect(lambda v: seen.append(("result", v, on_ui_thread())))
    with qtbot.waitSignal(task.ended, timeout=5000):
        task.start()
    assert seen == [("progress", 0, True), ("progress", 1, True), ("progress", 2, True), ("result", "adder", True)]
    assert not task.running and task.error is None


def test_an_error_is_delivered_as_a_value(qtbot):
    failures = []

    def job(control):
        raise ValueError("broken file")

    with qtbot.waitSignal(run_in_background(job, failed=failures.append).ended, timeout=5000):
        pass
    assert len(failures) == 1 and isinstance(failures[0], ValueError) and str(failures[0]) == "broken file"


def test_after_cancel_nothing_but_ended_is_delivered(qtbot):
    release, started = threading.Event(), threading.Event()
    delivered = []

    def job(control):
        started.set()
        release.wait(5)
        control.report("late")
        return "late result"

    task = run_in_background(job, progress=delivered.append, succeeded=delivered.append, failed=delivered.append)
    assert started.wait(5) and task.running
    task.cancel()
    with qtbot.waitSignal(task.ended, timeout=5000):
        release.set()
    assert delivered == [] and task.cancelled


def test_a_job_stops_at_its_check_once_cancelled(qtbot):
    steps = []
    go = threading.Event()

    def job(control):
        go.wait(5)
        for k in range(1000):
            control.check()
            steps.append(k)
        return "all"

    task = run_in_background(job)
    task.cancel()
    with qtbot.waitSignal(task.ended, timeout=5000):
        go.set()
    assert steps == [] and task.result is None and task.error is None


def test_wait_and_deliver_give_the_outcome_without_the_event_loop(qtbot):
    got = []
    task = run_in_background(lambda control: 42, succeeded=got.append)
    assert task.wait(5000)
    assert task.deliver() and got == [42]
    assert not task.deliver(), "delivered once only"
    qtbot.waitUntil(lambda: task not in _running(), timeout=5000)
    assert got == [42], "the queued delivery does not repeat it"


def _running():
    from threedmf.widgets import background

    return background._RUNNING


def test_running_tasks_counts_until_the_ui_thread_sees_them_end(qtbot):
    before = running_tasks()
    task = run_in_background(lambda control: None)
    assert running_tasks() == before + 1
    with qtbot.waitSignal(task.ended, timeout=5000):
        pass
    assert running_tasks() == before
    with pytest.raises(RuntimeError):
        task.start()
    assert issubclass(TaskCancelled, Exception)


def test_the_pick_index_of_a_big_item_is_warmed_in_a_task(qtbot):
    pytest.importorskip("pyvistaqt")
    from threedmf.editor.session import Session
    from threedmf.model import Document, new
    from threedmf.model.pick import pick_index
    from threedmf.widgets.scene_view import SceneView
    from threedmf.widgets.view_picking import WARM_CELLS

    n = int(np.ceil(np.sqrt(WARM_CELLS / 2))) + 1
    grid = new("TriGrid", numRows=n, numColumns=n,
               vertices=np.stack(np.meshgrid(np.arange(n), np.arange(n), [0.0], indexing="ij"), -1).reshape(-1, 3).astype(np.float32))
    session = Session()
    view = SceneView(session)
    qtbot.addWidget(view)
    view.background_builds = False
    session.set_document(Document(roots=[grid]))
    view.render_now()
    task = view.picking._warming
    assert task is not None, "a scene with an item of WARM_CELLS triangles starts a warm-up"
    with qtbot.waitSignal(task.ended, timeout=30000):
        pass
    item = view.builder.scene.items[0]
    assert len(item.cells) >= WARM_CELLS and pick_index(item)._chunks is not None, "the index was built in the worker"
    session.set_document(Document(roots=[new("Box")]))
    view.render_now()
    assert view.picking._warming is None, "a small scene needs no warm-up"
    view.shutdown()

"""The editor and the Why list's evaluation repros (issue 13, point 4): opening or editing a file whose
evaluation is huge keeps the window responsive, and what evaluation clipped is in the Findings dock.

Responsiveness is measured as a user feels it: a 10 ms QTimer keeps firing while the view evaluates
(a frozen event loop shows as a long gap between two ticks).
"""
from __future__ import annotations

import time
from pathlib import Path

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QTimer
from threedmf.model.commands import SetField
from threedmf.widgets.findings_view import EVALUATION

from tests.conftest import main_window, open_and_wait
from tests.editor.test_cli import SET_LIST, SUBDIVIDED

pytestmark = pytest.mark.gui
CLIPPED = "clipped to 724 x 724"
STALL_LIMIT = 0.2  # seconds between two ticks of a 10 ms timer: the most the window may hold still


@pytest.fixture
def window(qtbot, tmp_path):
    made = main_window(tmp_path)
    made.file_ops.ask_save = lambda name: "discard"
    made.file_ops.show_error = lambda title, text: pytest.fail(f"unexpected error box: {text}")
    made.show()
    qtbot.waitExposed(made)
    yield made
    made.close()
    made.deleteLater()


class Ticks:
    """A 10 ms timer's ticks, kept only while ``while_`` holds (the phase being judged)."""

    def __init__(self, while_):
        self.while_ = while_
        self.gaps: list[float] = []
        self.count = 0
        self.last = time.perf_counter()
        self.timer = QTimer()
        self.timer.setInterval(10)
        self.timer.timeout.connect(self._tick)

    def _tick(self) -> None:
        now = time.perf_counter()
        if self.while_():
            self.gaps.append(now - self.last)
            self.count += 1
        self.last = now

    def start(self) -> "Ticks":
        self.last = time.perf_counter()
        self.timer.start()
        return self

    def stop(self) -> None:
        self.timer.stop()

    @property
    def longest(self) -> float:
        return max(self.gaps, default=0.0)


def evaluation_rows(window) -> list[tuple[int, str, str]]:
    model = window.findings.model
    return [(row, f.message, f.path) for row, (f, source) in enumerate(zip(model.rows, model.sources))
            if source == EVALUATION]


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_opening_the_subdivided_torus_builds_in_the_worker_while_the_window_runs(qtbot, window, tmp_path):
    view = window.scene_view
    path = write(tmp_path, "torus.3dmf", SUBDIVIDED)
    seen_building = []
    ticks = Ticks(lambda: seen_building.append(view.building) or view.building).start()
    try:
        open_and_wait(qtbot, window, path)
        qtbot.waitUntil(lambda: not view.building and bool(evaluation_rows(window)), timeout=30000)
    finally:
        ticks.stop()
    assert any(seen_building), "a one-object file asking for a million triangles is built in the worker"
    assert ticks.count >= 3, "the event loop kept turning while the worker evaluated"
    assert ticks.longest < STALL_LIMIT, f"the window froze for {ticks.longest * 1000:.0f} ms while evaluating"
    rows = evaluation_rows(window)
    assert len(rows) == 1 and CLIPPED in rows[0][1] and rows[0][2] == "1"
    assert len(view.builder.scene.items[0].cells) <= 1 << 20


def test_opening_the_set_list_repro_lists_its_finding_and_clicking_selects_the_object(qtbot, window, tmp_path):
    path = write(tmp_path, "set_list.3dmf", SET_LIST)
    t0 = time.perf_counter()
    open_and_wait(qtbot, window, path)
    qtbot.waitUntil(lambda: bool(evaluation_rows(window)), timeout=10000)
    assert time.perf_counter() - t0 < 5.0, "a 4294967295-object set list costs what the Triangle has"
    (row, message, object_path), = evaluation_rows(window)
    assert "names vertices up to 3 but the object has 3" in message and object_path == "0"
    readings = [f.message for f, s in zip(window.findings.model.rows, window.findings.model.sources) if s == "reading"]
    assert any("4294967295" in m for m in readings), "the reader's own warning stays listed beside it"
    assert window.findings.select_row(row)
    assert window.session.selection.paths == (("0",),)


def test_an_edit_of_the_clipped_torus_is_evaluated_in_the_worker(qtbot, window, tmp_path):
    view = window.scene_view
    open_and_wait(qtbot, window, write(tmp_path, "torus.3dmf", SUBDIVIDED))
    qtbot.waitUntil(lambda: not view.building and bool(evaluation_rows(window)), timeout=30000)
    before = view.builder.scene.bounds()
    frames = view.frames
    ticks = Ticks(lambda: view.updating).start()
    try:
        window.session.push(SetField(("1",), "origin", (5.0, 0.0, 0.0)))
        qtbot.waitUntil(lambda: view.updating, timeout=5000)
        qtbot.waitUntil(lambda: not view.updating and view.frames > frames, timeout=30000)
    finally:
        ticks.stop()
    assert ticks.longest < STALL_LIMIT, f"the window froze for {ticks.longest * 1000:.0f} ms while re-evaluating"
    after = view.builder.scene.bounds()
    assert after[0][0] == pytest.approx(before[0][0] + 5.0, abs=1e-4), "the moved torus is what is drawn"
    assert view.builder.last_rebuilt == 1, "its new actor was made in the worker and swapped in"
    assert [CLIPPED in m for _, m, _ in evaluation_rows(window)] == [True]


def test_findings_follow_incremental_evaluation(qtbot, window, tmp_path):
    view = window.scene_view
    open_and_wait(qtbot, window, write(tmp_path, "torus.3dmf", SUBDIVIDED))
    qtbot.waitUntil(lambda: not view.building and bool(evaluation_rows(window)), timeout=30000)
    with qtbot.waitSignal(view.evaluated, timeout=30000) as got:
        window.session.push(SetField(("0",), "c1", 12))  # a sane subdivision: nothing is clipped any more
        view.render_now()
    assert got.args == [[]]
    assert evaluation_rows(window) == []
    with qtbot.waitSignal(view.evaluated, timeout=30000):
        window.session.undo_stack.undo()
        view.render_now()
    assert [CLIPPED in m for _, m, _ in evaluation_rows(window)] == [True]


def test_an_edit_that_adds_a_huge_subdivision_to_a_light_document_goes_to_the_worker(qtbot, window, tmp_path):
    from threedmf.io import read_bytes
    from threedmf.model.commands import Insert

    view = window.scene_view
    open_and_wait(qtbot, window, write(tmp_path, "torus.3dmf", "3DMetafile ( 1 6 Normal toc> )\nTorus ( )\n"))
    qtbot.waitUntil(lambda: not view.building and view.builder.scene is not None and bool(view.builder.scene.items),
                    timeout=30000)
    assert not view._heavy, "a plain Torus is built and updated on the UI thread"
    style = read_bytes(SUBDIVIDED.encode()).roots[0]
    ticks = Ticks(lambda: view.updating).start()
    try:
        window.session.push(Insert((), "roots", 0, style))
        qtbot.waitUntil(lambda: view.updating, timeout=5000)
        qtbot.waitUntil(lambda: not view.updating and bool(evaluation_rows(window)), timeout=30000)
    finally:
        ticks.stop()
    assert ticks.longest < STALL_LIMIT, f"the window froze for {ticks.longest * 1000:.0f} ms while re-evaluating"
    assert [CLIPPED in m for _, m, _ in evaluation_rows(window)] == [True]

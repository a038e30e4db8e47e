"""NumpyTableModel: lazy over the node's own array (no copy), fast at a million rows, edits go to a callback."""
from __future__ import annotations

import time

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")

from PySide6.QtCore import Qt  # noqa: E402

from threedmf.model.values import Ragged  # noqa: E402
from threedmf.widgets.array_table import ArrayTable, NumpyTableModel  # noqa: E402

pytestmark = pytest.mark.gui


def test_a_million_rows_open_instantly_without_a_copy(qtbot):
    points = np.arange(3_000_000, dtype=">f4").reshape(-1, 3)  # big-endian, as read from a binary file
    points.flags.writeable = False
    t0 = time.perf_counter()
    model = NumpyTableModel(points)
    t_model = time.perf_counter() - t0
    t0 = time.perf_counter()
    view = ArrayTable(model)
    qtbot.addWidget(view)
    view.resize(400, 300)
    view.show()
    qtbot.waitExposed(view)
    t_view = time.perf_counter() - t0
    t0 = time.perf_counter()
    view.select_row(999_999)
    qtbot.wait(1)
    t_scroll = time.perf_counter() - t0
    print(f"\n1M-row model {t_model * 1e3:.2f} ms, view shown {t_view * 1e3:.1f} ms, scroll to the end {t_scroll * 1e3:.1f} ms")
    assert np.shares_memory(model.array, points), "the model reads the node's array itself"
    assert (model.rowCount(), model.columnCount()) == (1_000_000, 3)
    assert model.headerData(2, Qt.Horizontal) == "z" and model.headerData(999_999, Qt.Vertical) == "999999"
    assert model.data(model.index(999_999, 2)) == "3e+06"
    assert t_model < 0.05 and t_view < 2.0 and t_scroll < 1.0


def test_edits_go_to_the_callback_whole_rows(qtbot):
    seen = []
    array = np.array([[0, 1, 2], [3, 4, 5]], np.uint16)
    model = NumpyTableModel(array, on_edit=lambda row, values: seen.append((row, values.tolist())) or True)
    assert model.flags(model.index(0, 0)) & Qt.ItemIsEditable
    assert model.setData(model.index(1, 1), "40")
    assert seen == [(1, [3, 40, 5])]
    assert array[1, 1] == 4, "the model itself never writes: the command does"
    assert not model.setData(model.index(0, 0), "1.5"), "an index must be a whole number"
    assert not model.setData(model.index(0, 0), "70000"), "and in its type's range"
    assert not model.setData(model.index(0, 0), "x")
    assert model.data(model.index(1, 1), Qt.EditRole) == 4


def test_read_only_without_a_callback_and_one_column_arrays():
    model = NumpyTableModel(np.array([0.5, 1.5], np.float32))
    assert model.columnCount() == 1 and model.headerData(0, Qt.Horizontal) == "value"
    assert not model.flags(model.index(0, 0)) & Qt.ItemIsEditable
    assert not model.setData(model.index(0, 0), "2")


def test_ragged_records_are_shown_per_record():
    faces = Ragged.from_lists([[0, 1, 2, 3], [4, 5, 6]], signs=[1, -1])
    model = NumpyTableModel(faces, on_edit=lambda r, v: True)
    assert (model.rowCount(), model.columnCount()) == (2, 2)
    assert [model.data(model.index(1, c)) for c in range(2)] == ["-3", "4 5 6"]
    assert not model.flags(model.index(0, 0)) & Qt.ItemIsEditable
    corners = Ragged.from_lists([[0, 1], [2]], heads={"vertexIndex": [7, 8]})
    model = NumpyTableModel(corners)
    assert model.columns == ("vertexIndex", "count", "values")
    assert model.data(model.index(0, 0)) == "7" and model.data(model.index(0, 2)) == "0 1"


def test_set_array_resets_only_when_the_shape_changes(qtbot):
    model = NumpyTableModel(np.zeros((2, 3), np.float32))
    with qtbot.waitSignal(model.dataChanged, timeout=100):
        model.set_array(np.ones((2, 3), np.float32))
    with qtbot.waitSignal(model.modelReset, timeout=100):
        model.set_array(np.ones((5, 3), np.float32))
    assert model.rowCount() == 5

"""Bulk arrays (points, indices, attribute arrays, Ragged records) as a lazy Qt table.

The model reads the numpy array the node holds, cell by cell as the view asks,
so a million-point TriMesh opens instantly and nothing is copied.  Edits do not
write into the array: the model hands ``(row, new_row)`` to a callback, which
pushes a ``SetArrayElements`` command, so every edit is undoable and the
document stays the single source of truth.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
from PySide6.QtCore import QAbstractTableModel, QModelIndex, Qt
from PySide6.QtWidgets import QAbstractItemView, QHeaderView, QTableView, QWidget
from threedmf.model.values import Ragged

#: Column names by component count (points, colours, uv, TriMesh edges ...).
COLUMN_NAMES = {2: ("u", "v"), 3: ("x", "y", "z"), 4: ("x", "y", "z", "w")}
COLOR_COLUMNS = {3: ("r", "g", "b"), 4: ("a", "r", "g", "b")}
#: Column names of primitives whose components are not coordinates.
PRIMITIVE_COLUMNS = {
    "TriangleIndices": ("v0", "v1", "v2"), "TriMeshEdges": ("p0", "p1", "t0", "t1"), "IndexPair": ("v0", "v1"),
    "Uns32x4": ("0", "1", "2", "3"), "Param2D": ("u", "v"), "ColorRGB": COLOR_COLUMNS[3], "ColorARGB": COLOR_COLUMNS[4],
}

RowEdit = Callable[[int, np.ndarray], bool]


class NumpyTableModel(QAbstractTableModel):
    """A table over a numpy array (rows = elements) or a :class:`Ragged` (rows = records).

    ``on_edit(row, new_row)`` is called with the whole new row when a cell is
    edited; when it is None the table is read-only.  Ragged records are shown
    read-only (their lengths vary, so a row edit would be a structure edit).
    """

    def __init__(self, array, columns: tuple[str, ...] | None = None, on_edit: RowEdit | None = None, parent=None):
        super().__init__(parent)
        self._on_edit = on_edit
        self._columns_hint = columns
        self._set(array)

    # -- data source --------------------------------------------------------------------
    def _set(self, array) -> None:
        self.array = array
        if isinstance(array, Ragged):
            self._ragged = True
            self._offsets = array.offsets
            heads = tuple(array.heads)
            self._columns = heads + ("count", "values")
            self._rows = len(array)
            return
        self._ragged = False
        self._offsets = None
        a = np.asarray(array)
        self._view = a.reshape(a.shape[0], int(np.prod(a.shape[1:]))) if a.ndim > 1 else a.reshape(-1, 1)
        width = self._view.shape[1]
        if self._columns_hint and len(self._columns_hint) == width:
            self._columns = tuple(self._columns_hint)
        else:
            self._columns = COLUMN_NAMES.get(width, tuple(str(i) for i in range(width))) if width > 1 else ("value",)
        self._rows = len(self._view)

    def set_array(self, array) -> None:
        """Show a new value of the field: a reset when the shape changed, else a repaint of what is visible."""
        same_shape = (not isinstance(array, Ragged) and not self._ragged
                      and np.shape(array) == np.shape(self.array))
        if same_shape:
            self._set(array)
            if self._rows:
                self.dataChanged.emit(self.index(0, 0), self.index(self._rows - 1, len(self._columns) - 1))
            return
        self.beginResetModel()
        self._set(array)
        self.endResetModel()

    @property
    def columns(self) -> tuple[str, ...]:
        return self._columns

    def row_values(self, row: int) -> np.ndarray:
        return self._view[row].copy()

    # -- Qt model --------------------------------------------------------------------------
    def rowCount(self, parent: QModelIndex = QModelIndex()) -> int:  # noqa: B008 - Qt's name
        return 0 if parent.isValid() else self._rows

    def columnCount(self, parent: QModelIndex = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(self._columns)

    def headerData(self, section: int, orientation, role=Qt.DisplayRole):
        if role != Qt.DisplayRole:
            return None
        if orientation == Qt.Horizontal:
            return self._columns[section] if section < len(self._columns) else None
        return str(section)

    def data(self, index: QModelIndex, role=Qt.DisplayRole):
        if not index.isValid() or role not in (Qt.DisplayRole, Qt.EditRole, Qt.ToolTipRole):
            return None
        row, col = index.row(), index.column()
        if self._ragged:
            return self._ragged_cell(row, col)
        value = self._view[row, col]
        if role == Qt.EditRole:
            return float(value) if self._view.dtype.kind == "f" else int(value)
        return _format(value)

    def _ragged_cell(self, row: int, col: int):
        heads = list(self.array.heads)
        if col < len(heads):
            return str(int(self.array.heads[heads[col]][row]))
        if col == len(heads):
            return str(int(self.array.counts[row]))
        values = self.array.values[self._offsets[row]:self._offsets[row + 1]]
        text = " ".join(_format(v) for v in values.reshape(-1)[:64])
        return text + (" …" if values.size > 64 else "")

    def flags(self, index: QModelIndex):
        base = super().flags(index)
        if self._on_edit is not None and not self._ragged and index.isValid():
            return base | Qt.ItemIsEditable
        return base

    def setData(self, index: QModelIndex, value, role=Qt.EditRole) -> bool:
        if role != Qt.EditRole or self._on_edit is None or self._ragged or not index.isValid():
            return False
        try:
            number = float(value)
        except (TypeError, ValueError):
            return False
        row = self.row_values(index.row())
        if row.dtype.kind in "ui":
            info = np.iinfo(row.dtype)
            if number != int(number) or not info.min <= number <= info.max:
                return False
            number = int(number)
        row[index.column()] = number
        return bool(self._on_edit(index.row(), row))


def _format(value) -> str:
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.6g}"
    return str(value)


class ArrayTable(QTableView):
    """A QTableView set up for very many uniform rows (fixed row heights, no per-row sizing)."""

    def __init__(self, model: NumpyTableModel, parent: QWidget | None = None):
        super().__init__(parent)
        vh = self.verticalHeader()
        vh.setSectionResizeMode(QHeaderView.Fixed)
        vh.setDefaultSectionSize(self.fontMetrics().height() + 6)
        self.horizontalHeader().setSectionResizeMode(QHeaderView.Stretch)
        self.setSelectionBehavior(QAbstractItemView.SelectRows)
        self.setModel(model)

    def fit_rows(self, most: int = 10) -> None:
        """Be as tall as up to ``most`` rows (an empty array takes only its header)."""
        rows = min(self.model().rowCount(), most)
        height = self.horizontalHeader().sizeHint().height() + rows * self.verticalHeader().defaultSectionSize()
        self.setFixedHeight(height + 2 * self.frameWidth() + (self.horizontalScrollBar().sizeHint().height() if rows else 0))

    def select_row(self, row: int) -> None:
        index = self.model().index(row, 0)
        if not index.isValid():
            return
        self.selectRow(row)
        self.scrollTo(index, QAbstractItemView.PositionAtCenter)

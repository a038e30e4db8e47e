"""The hit list: everything under the last click, nearest first.

Picking reports one hit per object instance the ray meets (see
``threedmf.model.pick``); this dock lists them with the part each one
reports, so an object hidden behind another is one click away: choosing a
row selects that hit (its object, and its face, edge or vertex).
"""
from __future__ import annotations

from PySide6.QtCore import QAbstractTableModel, QModelIndex, Qt
from PySide6.QtWidgets import QAbstractItemView, QHeaderView, QLabel, QTableView, QVBoxLayout, QWidget

from threedmf.model.paths import format_path
from threedmf.model.pick import Hit
from threedmf.model.selection import PartRef

from .session_api import SessionAPI

COLUMNS = ("Path", "Type", "Pick ID", "Part", "Index", "Vertices", "Position", "Distance")


class HitTableModel(QAbstractTableModel):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.hits: list[Hit] = []

    def set_hits(self, hits: list[Hit]) -> None:
        self.beginResetModel()
        self.hits = list(hits)
        self.endResetModel()

    def rowCount(self, parent=QModelIndex()) -> int:  # noqa: N802 - Qt's name
        return 0 if parent.isValid() else len(self.hits)

    def columnCount(self, parent=QModelIndex()) -> int:  # noqa: N802
        return len(COLUMNS)

    def headerData(self, section, orientation, role=Qt.ItemDataRole.DisplayRole):  # noqa: N802
        if role != Qt.ItemDataRole.DisplayRole:
            return None
        return COLUMNS[section] if orientation == Qt.Orientation.Horizontal else str(section + 1)

    def data(self, index: QModelIndex, role=Qt.ItemDataRole.DisplayRole):
        if not index.isValid() or role not in (Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.ToolTipRole):
            return None
        return cell_text(self.hits[index.row()], index.column())


def cell_text(hit: Hit, column: int) -> str:
    if column == 0:
        return format_path(hit.path)
    if column == 1:
        return hit.type_name
    if column == 2:
        return "" if hit.pick_id is None else str(hit.pick_id)
    if column == 3:
        return hit.part
    if column == 4:
        return "" if hit.index is None else str(hit.index)
    if column == 5:
        shown = ", ".join(map(str, hit.vertices[:12]))
        return shown + (f", … ({len(hit.vertices)})" if len(hit.vertices) > 12 else "")
    if column == 6:
        return " ".join(f"{v:.4g}" for v in hit.position)
    return f"{hit.distance:.4g}"


def part_of(hit: Hit) -> PartRef | None:
    return None if hit.index is None or hit.part == "object" else PartRef(hit.path, hit.part, hit.index)


class HitList(QWidget):
    """Dock contents: a table of :class:`Hit` rows; choosing one selects it in the session."""

    def __init__(self, session: SessionAPI, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("hitList")
        self.session = session
        self.model = HitTableModel(self)
        self.table = QTableView(self)
        self.table.setObjectName("hitTable")
        self.table.setModel(self.model)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        self.table.horizontalHeader().setStretchLastSection(True)
        self.summary = QLabel("Click in the 3D view to list what is under the mouse.", self)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.summary)
        layout.addWidget(self.table, 1)
        self.table.clicked.connect(lambda index: self.choose(index.row()))
        self.table.activated.connect(lambda index: self.choose(index.row()))
        session.replaced.connect(lambda: self.set_hits([]))

    @property
    def hits(self) -> list[Hit]:
        return self.model.hits

    def set_hits(self, hits: list[Hit], where: str = "") -> None:
        self.model.set_hits(hits)
        if hits:
            self.summary.setText(f"{len(hits)} hit{'s' if len(hits) != 1 else ''}{' at ' + where if where else ''}, nearest first")
            self.table.selectRow(0)
        else:
            self.summary.setText(f"Nothing under the mouse{' at ' + where if where else ''}.")

    def choose(self, row: int) -> None:
        """Select the hit of ``row``: its object in the tree and view, its part in the property panel."""
        if not 0 <= row < len(self.model.hits):
            return
        hit = self.model.hits[row]
        self.table.selectRow(row)
        self.session.select([hit.path], part_of(hit))

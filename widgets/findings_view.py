"""The findings of the open document as a table: severity, message, location, path.

Rows come from ``doc.findings`` (what the reader noticed) plus, after
"Validate", the semantic checks of :func:`threedmf.model.validate.validate`
run in full (``deep=True``, as ``3dmf validate`` does).  Clicking a row
selects the object it names, so the tree, the 3D view and the property panel
all go there.  A table model rather than a table widget: files with
thousands of findings exist.
"""
from __future__ import annotations

from PySide6.QtCore import QAbstractTableModel, QModelIndex, Qt, Signal
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QTableView,
    QVBoxLayout,
    QWidget,
)
from threedmf.model.findings import ERROR, WARNING, Finding, Location
from threedmf.model.paths import format_path, parse_path

from .session_api import SessionAPI

COLUMNS = ("Severity", "Message", "Location", "Path")
_ORDER = {ERROR: 0, WARNING: 1}


class FindingsModel(QAbstractTableModel):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.rows: list[Finding] = []

    def set_findings(self, findings: list[Finding]) -> None:
        self.beginResetModel()
        self.rows = list(findings)
        self.endResetModel()

    def rowCount(self, parent=None) -> int:  # Qt's name
        return 0 if parent is not None and parent.isValid() else len(self.rows)

    def columnCount(self, parent=None) -> int:
        return 0 if parent is not None and parent.isValid() else len(COLUMNS)

    def headerData(self, section, orientation, role=Qt.ItemDataRole.DisplayRole):
        if role == Qt.ItemDataRole.DisplayRole and orientation == Qt.Orientation.Horizontal:
            return COLUMNS[section]
        return None

    def data(self, index, role=Qt.ItemDataRole.DisplayRole):
        if not index.isValid():
            return None
        f = self.rows[index.row()]
        if role == Qt.ItemDataRole.DisplayRole:
            return (f.severity, f.message, str(f.location), f.path)[index.column()]
        if role == Qt.ItemDataRole.ToolTipRole:
            return f.format()
        return None


class FindingsView(QWidget):
    """Findings table for a session (duck-typed: ``doc``, ``select``, ``replaced``, ``node_or_none``)."""

    validated = Signal(int)  # number of findings after a validation run

    def __init__(self, session: SessionAPI, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("findings")
        self.session = session
        self.model = FindingsModel(self)
        self.table = QTableView()
        self.table.setObjectName("findingsTable")
        self.table.setModel(self.model)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.verticalHeader().hide()
        header = self.table.horizontalHeader()
        header.setSectionResizeMode(1, QHeaderView.ResizeMode.Stretch)
        self.table.clicked.connect(self._clicked)
        self.table.activated.connect(self._clicked)
        self.summary = QLabel()
        self.validate_button = QPushButton("Validate")
        self.validate_button.setObjectName("validateButton")
        self.validate_button.setToolTip("Run every semantic check on the document, including the slow ones")
        self.validate_button.clicked.connect(self.validate)
        bar = QHBoxLayout()
        bar.addWidget(self.summary, 1)
        bar.addWidget(self.validate_button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(bar)
        layout.addWidget(self.table)
        session.replaced.connect(self.refresh)
        self.refresh()

    @property
    def findings(self) -> list[Finding]:
        return list(self.model.rows)

    def refresh(self) -> None:
        """Show the document's own findings (from reading it)."""
        self._show(list(self.session.doc.findings))

    def validate(self) -> list[Finding]:
        """Run the full validation now and show the reader's findings plus any new ones."""
        from threedmf.model.validate import validate

        doc = self.session.doc
        findings = list(doc.findings)
        seen = {(f.path, f.message) for f in findings}
        for path, node, severity, message in validate(doc, deep=True):
            key = (format_path(path), message)
            if key not in seen:
                seen.add(key)
                loc = Location(offset=node.loc) if node.loc is not None and doc.encoding == "binary" else Location()
                findings.append(Finding(severity, message, key[0], loc))
        self._show(findings)
        self.validated.emit(len(findings))
        return findings

    def _show(self, findings: list[Finding]) -> None:
        findings.sort(key=lambda f: _ORDER.get(f.severity, 2))  # stable: file order within a severity
        self.model.set_findings(findings)
        errors = sum(f.severity == ERROR for f in findings)
        warnings = sum(f.severity == WARNING for f in findings)
        self.summary.setText(f"{errors} error(s), {warnings} warning(s), {len(findings) - errors - warnings} note(s)")

    def _clicked(self, index: QModelIndex) -> None:
        self.select_row(index.row())

    def select_row(self, row: int) -> bool:
        """Select the object a finding names (True), or nothing when it names none that exists now."""
        finding = self.model.rows[row]
        path = parse_path(finding.path)
        if not path or self.session.node_or_none(path) is None:
            return False
        self.session.select([path])
        return True

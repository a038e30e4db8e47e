"""The findings of the open document as a table: severity, message, location, path, source.

Rows come from ``doc.findings`` (source "reading": what the reader noticed),
after "Validate" the semantic checks of :func:`threedmf.model.validate.validate`
run in full (``deep=True``, as ``3dmf validate`` does; source "validation"),
and the findings of the latest scene evaluation (source "evaluation": what the
3D view could not draw faithfully, such as clipped subdivision), which the
view hands over after every full or incremental evaluation through
:meth:`FindingsView.show_evaluation`.  View > Check for Target runs a game profile's check
(:func:`threedmf.model.targets.check`, :meth:`FindingsView.check_target`; source
"target: NAME": what that game's loader would refuse or ignore).  Clicking a row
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

COLUMNS = ("Severity", "Message", "Location", "Path", "Source")
READING, VALIDATION, EVALUATION = "reading", "validation", "evaluation"
_ORDER = {ERROR: 0, WARNING: 1}


class FindingsModel(QAbstractTableModel):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.rows: list[Finding] = []
        self.sources: list[str] = []  # per row: READING, VALIDATION or EVALUATION

    def set_findings(self, findings: list[Finding], sources: list[str] | None = None) -> None:
        self.beginResetModel()
        self.rows = list(findings)
        self.sources = list(sources) if sources is not None else [READING] * len(self.rows)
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
            return (f.severity, f.message, str(f.location), f.path, self.sources[index.row()])[index.column()]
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
        self._document: list[tuple[Finding, str]] = []  # reading (+ validation) findings of the document
        self._evaluation: list[Finding] = []  # the latest evaluation's, replaced by each evaluation
        session.replaced.connect(self.refresh)
        self.refresh()

    @property
    def findings(self) -> list[Finding]:
        return list(self.model.rows)

    def refresh(self) -> None:
        """Show the document's own findings (from reading it); a new document's evaluation is still to come."""
        self._document = [(f, READING) for f in self.session.doc.findings]
        self._evaluation = []
        self._update()

    def show_evaluation(self, findings: list[Finding]) -> None:
        """The latest scene evaluation's findings, in place of the previous evaluation's (the 3D view calls this)."""
        findings = list(findings)
        if findings == self._evaluation:
            return  # an edit that changed nothing here: keep the table (and its selected row) as it is
        self._evaluation = findings
        self._update()

    @property
    def evaluation_findings(self) -> list[Finding]:
        return list(self._evaluation)

    def validate(self) -> list[Finding]:
        """Run the full validation now and show the reader's findings plus any new ones."""
        from threedmf.model.validate import validate

        doc = self.session.doc
        findings = list(doc.findings)
        sources = [READING] * len(findings)
        seen = {(f.path, f.message) for f in findings}
        for path, node, severity, message in validate(doc, deep=True):
            key = (format_path(path), message)
            if key not in seen:
                seen.add(key)
                loc = Location(offset=node.loc) if node.loc is not None and doc.encoding == "binary" else Location()
                findings.append(Finding(severity, message, key[0], loc))
                sources.append(VALIDATION)
        self._document = list(zip(findings, sources))
        self._update()
        self.validated.emit(len(findings))
        return findings

    def check_target(self, profile_name: str) -> list[Finding]:
        """Check the document against a game target (View > Check for target) and show the reader's findings
        plus the target's, whose Source is ``target: NAME``; returns the target's findings.

        Why here: the dock already selects the object a row names, so a modder clicks a refused object
        and lands on it.  The rows stay until the document is replaced or validated again.
        """
        from threedmf.model import targets

        doc = self.session.doc
        found = targets.check(doc, targets.PROFILES[profile_name], source_path=doc.path)
        if doc.encoding != "binary":  # offsets into text would read as byte offsets: keep the path only
            found = [Finding(f.severity, f.message, f.path) if f.path else f for f in found]
        source = f"target: {profile_name}"
        self._document = [(f, READING) for f in doc.findings] + [(f, source) for f in found]
        self._update()
        return found

    def _update(self) -> None:
        rows = self._document + [(f, EVALUATION) for f in self._evaluation]
        rows.sort(key=lambda row: _ORDER.get(row[0].severity, 2))  # stable: reading, validation, evaluation order within a severity
        findings = [f for f, _ in rows]
        self.model.set_findings(findings, [source for _, source in rows])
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

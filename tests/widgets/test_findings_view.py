"""The findings table: what the reader noticed, full validation on demand, click to select."""
from __future__ import annotations

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")

from PySide6.QtCore import Qt
from threedmf.editor.session import Session
from threedmf.io import read
from threedmf.model import new
from threedmf.model.commands import SetField
from threedmf.model.document import Document
from threedmf.widgets.findings_view import COLUMNS, FindingsView

pytestmark = pytest.mark.gui
WARNED = "quesa-test-models/jwwalker_Quesa__Geometry_Mesh_TopoErr1.3dmf"


def cell(view, row, column) -> str:
    model = view.table.model()
    return model.data(model.index(row, column))


def test_shows_the_reader_findings_of_a_corpus_file(qtbot, corpus_dir):
    doc = read(corpus_dir / WARNED)
    session = Session(doc)
    view = FindingsView(session)
    qtbot.addWidget(view)
    assert view.objectName() == "findings"
    model = view.table.model()
    assert [model.headerData(i, Qt.Orientation.Horizontal) for i in range(len(COLUMNS))] == list(COLUMNS)
    assert model.rowCount() == len(doc.findings) == 2
    assert cell(view, 0, 0) == "warning" and "invalid topology" in cell(view, 0, 1)
    assert cell(view, 0, 2) == str(doc.findings[0].location) and ":" in cell(view, 0, 2)  # line:column
    assert "2 warning(s)" in view.summary.text()


def test_clicking_a_row_selects_its_object(qtbot, corpus_dir):
    session = Session(read(corpus_dir / WARNED))
    view = FindingsView(session)
    qtbot.addWidget(view)
    view.show()
    qtbot.waitExposed(view)
    rect = view.table.visualRect(view.table.model().index(0, 1))
    qtbot.mouseClick(view.table.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert session.selection.paths == (("0",),)


def test_validate_finds_problems_made_after_reading(qtbot):
    session = Session(Document(roots=[new("Box")]))
    view = FindingsView(session)
    qtbot.addWidget(view)
    assert view.table.model().rowCount() == 0
    session.push(SetField(("0",), "majorAxis", (0.0, 0.0, 0.0)))
    with qtbot.waitSignal(view.validated) as got:
        qtbot.mouseClick(view.validate_button, Qt.MouseButton.LeftButton)
    assert got.args == [1]
    assert "degenerate" in cell(view, 0, 1) and cell(view, 0, 3) == "0"


def test_a_new_document_replaces_the_rows(qtbot, corpus_dir):
    session = Session(read(corpus_dir / WARNED))
    view = FindingsView(session)
    qtbot.addWidget(view)
    session.set_document(Document())
    assert view.table.model().rowCount() == 0

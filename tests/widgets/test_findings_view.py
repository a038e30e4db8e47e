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


def test_evaluation_findings_are_listed_with_their_source_and_replaced_by_the_next_evaluation(qtbot, corpus_dir):
    from threedmf.model.findings import Finding

    doc = read(corpus_dir / WARNED)
    session = Session(doc)
    view = FindingsView(session)
    qtbot.addWidget(view)
    source = COLUMNS.index("Source")
    clipped = Finding("warning", "Torus: subdivision 4096 x 4096 clipped to 724 x 724", "0")
    note = Finding("info", "NURBPatch: is not drawn yet", "0")
    view.show_evaluation([note, clipped])
    model = view.table.model()
    assert model.rowCount() == len(doc.findings) + 2
    assert [cell(view, r, source) for r in range(model.rowCount())] == ["reading", "reading", "evaluation", "evaluation"]
    assert cell(view, 2, 1) == clipped.message, "sorted by severity: the warning before the note"
    assert "3 warning(s), 1 note(s)" in view.summary.text()
    view.show_evaluation([clipped])
    assert model.rowCount() == len(doc.findings) + 1 and view.evaluation_findings == [clipped]
    assert view.select_row(2) and session.selection.paths == (("0",),), "clicking selects the evaluated object"
    session.set_document(Document())
    assert model.rowCount() == 0 and view.evaluation_findings == [], "a new document waits for its own evaluation"


def test_validation_keeps_the_evaluation_rows(qtbot):
    from threedmf.model.findings import Finding

    session = Session(Document(roots=[new("Box")]))
    view = FindingsView(session)
    qtbot.addWidget(view)
    clipped = Finding("warning", "Box: something evaluation saw", "0")
    view.show_evaluation([clipped])
    session.push(SetField(("0",), "majorAxis", (0.0, 0.0, 0.0)))
    view.validate()
    sources = {cell(view, r, 1): cell(view, r, COLUMNS.index("Source")) for r in range(view.table.model().rowCount())}
    assert sources[clipped.message] == "evaluation"
    assert any(s == "validation" and "degenerate" in m for m, s in sources.items())

"""The hit list dock: rows nearest first, and choosing one selects that object and its part."""
from __future__ import annotations

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")

from threedmf.model.document import Document
from threedmf.model.node import new
from threedmf.model.pick import Hit
from threedmf.model.selection import PartRef

pytestmark = pytest.mark.gui


@pytest.fixture
def hit_list(qtbot):
    from threedmf.editor.session import Session
    from threedmf.widgets.hit_list import HitList

    session = Session(Document(roots=[new("Box"), new("TriMesh")]))
    widget = HitList(session)
    qtbot.addWidget(widget)
    widget.show()
    return widget


HITS = [Hit(("1",), "TriMesh", 7, "face", 3, (0, 2, 3), (0.5, 0.25, 1.0), 4.0),
        Hit(("0",), "Box", None, "object", None, (), (0.5, 0.25, -1.0), 6.0)]


def test_rows_show_every_hit_field(hit_list):
    hit_list.set_hits(HITS, "120, 80")
    model = hit_list.model
    assert model.rowCount() == 2 and "2 hits at 120, 80" in hit_list.summary.text()
    row = [model.index(0, c).data() for c in range(model.columnCount())]
    assert row == ["1", "TriMesh", "7", "face", "3", "0, 2, 3", "0.5 0.25 1", "4"]
    assert [model.index(1, c).data() for c in range(5)] == ["0", "Box", "", "object", ""]


def test_clicking_a_row_selects_its_object_and_part(hit_list, qtbot):
    from PySide6.QtCore import Qt

    hit_list.set_hits(HITS)
    rect = hit_list.table.visualRect(hit_list.model.index(1, 0))
    qtbot.mouseClick(hit_list.table.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert hit_list.session.selection.paths == (("0",),) and hit_list.session.selection.part is None
    hit_list.choose(0)
    assert hit_list.session.selection.part == PartRef(("1",), "face", 3)


def test_no_hits_and_a_new_document_clear_the_list(hit_list):
    hit_list.set_hits([], "3, 4")
    assert hit_list.model.rowCount() == 0 and "Nothing under the mouse at 3, 4" in hit_list.summary.text()
    hit_list.set_hits(HITS)
    hit_list.session.set_document(Document())
    assert hit_list.model.rowCount() == 0

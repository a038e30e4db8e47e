"""Copy and paste as 3DMF text on the real system clipboard."""
from __future__ import annotations

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")

from threedmf.editor.clipboard import (
    NotThreeDMF,
    nodes_to_text,
    text_to_nodes,
)
from threedmf.editor.edit_actions import EditActions
from threedmf.editor.session import Session
from threedmf.io import read, read_bytes
from threedmf.model import nodes_equal
from threedmf.model.node import Ref

from tests.conftest import REPO_ROOT

SAMPLE = REPO_ROOT / "editor" / "samples" / "sample.3dmf"
pytestmark = pytest.mark.gui


@pytest.fixture
def edit(qtbot):
    from PySide6.QtWidgets import QWidget

    host = QWidget()
    qtbot.addWidget(host)
    session = Session(read(SAMPLE))
    actions = EditActions(session, host)
    actions.host = host  # pytest-qt keeps only a weak reference
    actions.notices = []
    actions.notify = lambda title, text: actions.notices.append(text)
    return actions


def reference_path(doc):
    return next(p for p, n in doc.walk() if isinstance(n, Ref))


def test_copy_puts_valid_3dmf_text_on_the_system_clipboard(edit):
    from PySide6.QtGui import QGuiApplication

    session = edit.session
    session.select([("1", "m2")])
    text = edit.copy()
    on_clipboard = QGuiApplication.clipboard().text()
    assert on_clipboard == text
    assert on_clipboard.startswith("3DMetafile")  # what a text editor would receive
    copy = read_bytes(on_clipboard.encode("latin-1"))
    assert nodes_equal(copy.roots[0], session.doc.node_at(("1", "m2")))


def test_copy_paste_round_trip_is_one_undo_step(edit):
    session = edit.session
    original = session.doc.node_at(("1", "m2"))
    count = len(session.doc.node_at(("1",)).members)
    session.select([("1", "m2")])
    edit.actions["copy"].trigger()
    edit.actions["paste"].trigger()
    members = session.doc.node_at(("1",)).members
    assert len(members) == count + 1
    assert nodes_equal(members[3], original) and members[3] is not original
    assert session.selection.paths == (("1", "m3"),)  # the pasted object is selected
    assert session.undo_stack.count() == 1
    session.undo()
    assert len(session.doc.node_at(("1",)).members) == count


def test_a_reference_to_an_object_outside_the_copy_carries_its_target(edit):
    doc = edit.session.doc
    ref_path = reference_path(doc)
    owner = ref_path[:-1]  # the Cone whose attribute set is shared with the torus
    target = doc.node_at(ref_path).target
    text = nodes_to_text(doc, [owner])
    pasted = text_to_nodes(text)
    assert len(pasted) == 1
    inline = pasted[0].children[int(ref_path[-1][1:])]
    assert not isinstance(inline, Ref) and nodes_equal(inline, target)
    assert inline.ref_id is None and not inline.in_toc  # gets a fresh ID in its new document if shared


def test_copy_of_a_group_and_its_member_copies_the_group_once(edit):
    text = nodes_to_text(edit.session.doc, [("1", "m2"), ("1",)])
    assert len(text_to_nodes(text)) == 1


def test_pasting_plain_text_says_why(edit, qtbot):
    session = edit.session
    refused = []
    session.refused.connect(refused.append)
    from PySide6.QtGui import QGuiApplication

    QGuiApplication.clipboard().setText("hello, this is not a model")
    assert not edit.paste()
    assert edit.notices and "does not hold 3DMF text" in edit.notices[0]
    assert refused == edit.notices
    assert session.undo_stack.count() == 0
    with pytest.raises(NotThreeDMF):
        text_to_nodes("   ")


def test_paste_into_a_selected_group_and_with_nothing_selected(edit):
    session = edit.session
    box_text = "3DMetafile ( 1 6 Normal toc> )\nBox ( )\n"
    session.select([("1",)])
    assert edit.paste(box_text)
    group = session.doc.node_at(("1",))
    assert group.members[-1].type_name == "Box"
    session.select([])
    n = len(session.doc.roots)
    assert edit.paste(box_text)
    assert len(session.doc.roots) == n + 1 and session.selection.paths == ((str(n),),)


def test_cut_removes_and_paste_brings_back(edit):
    session = edit.session
    before = len(session.doc.roots)
    session.select([("1",)])
    edit.actions["cut"].trigger()
    assert len(session.doc.roots) == before - 1
    assert session.undo_stack.undoText() == "Cut"
    session.select([])
    edit.actions["paste"].trigger()
    assert len(session.doc.roots) == before

"""The Session: the model History mirrored on a QUndoStack, merged drags, refused edits, a selection that follows the tree."""
from __future__ import annotations

import os

import numpy as np
import pytest

pytest.importorskip("PySide6")

from threedmf.model import commands as cmd  # noqa: E402
from threedmf.model.document import Document  # noqa: E402
from threedmf.model.node import new  # noqa: E402

pytestmark = pytest.mark.gui


@pytest.fixture
def session(qapp):
    from threedmf.editor.session import Session

    doc = Document(roots=[new("DisplayGroup", members=[new("Triangle"), new("DiffuseColor"), new("Box")])])
    return Session(doc)


def test_push_undo_redo_and_clean_state(session):
    changes = []
    session.changed.connect(changes.append)
    assert session.push(cmd.SetField("0/m1", "diffuseColor", (1.0, 0.0, 0.0)))
    assert session.modified and session.undo_stack.count() == 1
    session.undo()
    assert session.doc.node_at("0/m1")["diffuseColor"] == (1.0, 1.0, 1.0) and not session.modified
    session.redo()
    assert session.doc.node_at("0/m1")["diffuseColor"] == (1.0, 0.0, 0.0)
    assert [c.fields for c in changes] == [[("0", "m1")]] * 3  # do, undo, redo each reported once


def test_one_control_dragging_merges_until_saved(session):
    for g in (0.1, 0.2, 0.3):
        session.push(cmd.SetField("0/m1", "diffuseColor", (1.0, g, 0.0), control="spin"))
    assert session.undo_stack.count() == 1
    session.mark_saved()
    session.push(cmd.SetField("0/m1", "diffuseColor", (1.0, 0.9, 0.0), control="spin"))
    assert session.undo_stack.count() == 2  # a saved state is never merged away
    session.undo()
    assert session.doc.node_at("0/m1")["diffuseColor"] == (1.0, 0.3, 0.0) and not session.modified


def test_a_refused_edit_says_why_and_stays_off_the_stack(session):
    refused = []
    session.refused.connect(refused.append)
    assert not session.push(cmd.Insert("0/m0", "children", 0, new("Box")))
    assert "cannot be a child" in refused[0] and session.undo_stack.count() == 0


def test_selection_drops_deleted_objects_but_not_shifted_ones(session):
    session.select([("0", "m0"), ("0", "m2")])
    session.push(cmd.Delete("0/m1"))
    # 0/m2 now names nothing; 0/m0 is still the Triangle
    assert session.selection.paths == (("0", "m0"),)
    session.select([("0", "m1")])  # the Box, shifted up
    session.push(cmd.Insert("0", "members", 0, new("Triangle")))
    assert session.selection.paths == ()  # 0/m1 is now the first Triangle, not the Box


def test_hidden_is_view_only_and_covers_subtrees(session):
    seen = []
    session.visibility_changed.connect(lambda: seen.append(True))
    session.set_hidden(("0",))
    assert session.is_hidden(("0", "m2")) and not session.is_hidden(("1",))
    session.set_hidden(("0",))  # already hidden: no signal
    assert len(seen) == 1 and session.undo_stack.count() == 0


def test_a_multi_object_batch_is_one_step(session):
    session.doc.roots[0].members.append(new("DiffuseColor", diffuseColor=(0.0, 0.0, 1.0)))
    batch = cmd.Batch([cmd.SetField("0/m1", "diffuseColor", (1.0, 0.5, 1.0)),
                       cmd.SetField("0/m3", "diffuseColor", (0.0, 0.5, 1.0))], text="Set green")
    session.push(batch)
    session.undo()
    assert session.doc.node_at("0/m3")["diffuseColor"] == (0.0, 0.0, 1.0)
    assert session.undo_stack.count() == 1


def test_replace_texture_and_duplicate(session):
    session.doc.roots.append(new("PixmapTexture"))
    rgba = np.zeros((2, 3, 4), np.uint8)
    rgba[..., 0] = 200
    rgba[..., 3] = 128
    session.push(cmd.replace_texture("1", rgba))
    from threedmf.model.scene.pixels import decode_image

    assert (decode_image(session.doc.node_at("1")) == rgba).all()
    session.push(cmd.duplicate(session.doc, "0/m2"))
    members = session.doc.roots[0].members
    assert [m.type_name for m in members] == ["Triangle", "DiffuseColor", "Box", "Box"] and members[2] is not members[3]
    session.undo()
    session.undo()
    assert len(members) == 3 and session.doc.node_at("1")["width"] != 3


def _script_and_editor_agree(session, steps):
    """Run the same steps on a script's History and on the Session; compare after every step."""
    from threedmf.model.compare import first_difference

    script_doc = Document(roots=[new("DisplayGroup", members=[new("Triangle"), new("DiffuseColor"), new("Box")])])
    script = cmd.History(script_doc)
    for name, make in steps:
        for target, push, undo, redo, save in (
                (script, script.push, script.undo, script.redo, script.set_clean),
                (session, session.push, session.undo, session.redo, session.mark_saved)):
            if name == "push":
                try:
                    push(make())
                except cmd.CommandError:
                    pass
            else:
                {"undo": undo, "redo": redo, "save": save}[name]()
        stack = session.undo_stack
        assert first_difference(session.doc, script_doc) is None, name
        assert (stack.count(), stack.index(), stack.isClean()) == (len(script), script.index, script.is_clean), name
        assert session.history.clean_index == script.clean_index and session.modified == (not script.is_clean)
        assert stack.cleanIndex() == script.clean_index, "the mirror's own clean index agrees"
        assert stack.undoText() == script.undo_text and stack.redoText() == script.redo_text


def test_a_scripts_history_and_the_editor_give_identical_results(session):
    spin = [("push", lambda g=g: cmd.SetField("0/m1", "diffuseColor", (1.0, g, 0.0), control="spin"))
            for g in (0.1, 0.2)]
    _script_and_editor_agree(session, [
        *spin, ("save", None), *spin,  # merged, then not merged into the saved state
        ("push", lambda: cmd.Insert("0/m0", "children", 0, new("Box"))),  # refused: no trace
        ("push", lambda: cmd.Delete("0/m2")), ("undo", None), ("undo", None), ("redo", None), ("undo", None),
        ("undo", None), ("push", lambda: cmd.Delete("0/m0")),  # the saved state is replaced: unreachable
        ("undo", None), ("redo", None), ("save", None), ("undo", None), ("undo", None), ("redo", None)])


def test_qt_callers_go_through_the_model_history(session, qtbot):
    from PySide6.QtCore import QItemSelectionModel
    from PySide6.QtWidgets import QUndoView

    for g in (0.1, 0.2, 0.3):
        session.push(cmd.SetField("0/m1", "diffuseColor", (1.0, g, 0.0)))
    changes = []
    session.changed.connect(changes.append)
    stack = session.undo_stack
    undo_action = stack.createUndoAction(None, "Undo")
    undo_action.trigger()  # the Edit menu: Qt's own slot
    assert session.history.index == 2 and stack.index() == 2 and len(changes) == 1
    assert undo_action.text() == "Undo Set diffuseColor"
    view = QUndoView(stack)
    qtbot.addWidget(view)
    view.selectionModel().setCurrentIndex(view.model().index(0, 0), QItemSelectionModel.SelectionFlag.ClearAndSelect)
    assert session.history.index == 0 and stack.index() == 0 and not session.modified  # a click on "<empty>"
    assert session.doc.node_at("0/m1")["diffuseColor"] == (1.0, 1.0, 1.0) and len(changes) == 3
    view.selectionModel().setCurrentIndex(view.model().index(3, 0), QItemSelectionModel.SelectionFlag.ClearAndSelect)
    assert session.history.index == 3 and session.doc.node_at("0/m1")["diffuseColor"] == (1.0, 0.3, 0.0)
    stack.resetClean()  # what the autosave restore does: modified until saved
    assert session.modified and session.history.clean_index == -1 and stack.cleanIndex() == -1
    stack.setClean()
    assert not session.modified and session.history.clean_index == 3
    session.history.undo()  # a script in the console drives the history directly: the mirror follows
    assert stack.index() == 2 and not stack.isClean()


def test_edits_made_through_any_history_reach_the_views_and_a_new_document_starts_afresh(session):
    changes = []
    session.changed.connect(changes.append)
    session.select([("0", "m2")])
    cmd.History(session.doc).push(cmd.Delete("0/m2"))  # a script's own history on the session's document
    assert len(changes) == 1 and session.selection.paths == ()
    old = session.doc
    session.push(cmd.SetField("0/m1", "diffuseColor", (1.0, 0.0, 0.0)))
    session.set_document(Document(roots=[new("Box")]))
    assert session.undo_stack.count() == 0 and not session.modified and session.history.doc is session.doc
    cmd.History(old).push(cmd.Delete("0/m0"))  # the old document no longer reaches the session
    assert len(changes) == 2


def test_select_with_a_part_is_one_signal(session):
    from threedmf.model.selection import PartRef

    seen = []
    session.selection_changed.connect(lambda added, removed: seen.append((added, removed)))
    session.select([("0", "m0")])
    session.select([("0", "m2")], PartRef(("0", "m2"), "face", 0))
    assert seen == [((("0", "m0"),), ()), ((("0", "m2"),), (("0", "m0"),))]


def test_the_mirror_stack_takes_no_commands_of_its_own(session):
    from PySide6.QtGui import QUndoCommand

    with pytest.raises(TypeError):
        session.undo_stack.push(QUndoCommand("bypass"))
    session.undo_stack.push(cmd.SetField("0/m1", "diffuseColor", (1.0, 0.0, 0.0)))  # a model command is fine
    assert len(session.history) == 1 and session.undo_stack.count() == 1


OPS = ["spin", "other", "plain", "refused", "delete", "undo", "redo", "save", "reset_clean", "click_row"]


def test_random_sequences_agree_between_a_script_and_the_editor(qapp):
    """Property: for any sequence of pushes (merging or not, refused or not), undo, redo, save and QUndoView
    clicks, the editor's Session and a script's History end up identical, step by step."""
    from hypothesis import given, settings
    from hypothesis import strategies as st
    from PySide6.QtCore import QItemSelectionModel
    from PySide6.QtWidgets import QUndoView

    from threedmf.editor.session import Session
    from threedmf.model.compare import first_difference

    def fresh():
        return Document(roots=[new("DisplayGroup", members=[new("Triangle"), new("Box")]), new("DiffuseColor")])

    def make(op, value):
        if op in ("spin", "other", "plain"):
            return cmd.SetField("1", "diffuseColor", (value, 0.0, 0.0), control=None if op == "plain" else op)
        if op == "refused":
            return cmd.Insert("0/m0", "children", 0, new("Box"))
        return cmd.Delete("0/m0")  # refused once the group is empty

    @given(st.lists(st.tuples(st.sampled_from(OPS), st.floats(0, 1), st.integers(0, 8)), max_size=20))
    @settings(max_examples=int(30 * float(os.environ.get("THREEDMF_FUZZ_SCALE", "1"))), deadline=None)
    def run(steps):
        session, script = Session(fresh()), cmd.History(fresh())
        view = QUndoView(session.undo_stack)
        for op, value, row in steps:
            if op in ("undo", "redo"):
                getattr(session, op)()
                getattr(script, op)()
            elif op == "save":
                session.mark_saved()
                script.set_clean()
            elif op == "reset_clean":
                session.undo_stack.resetClean()
                script.reset_clean()
            elif op == "click_row":  # a click on a row of the History dock
                row = min(row, len(script))
                view.selectionModel().setCurrentIndex(view.model().index(row, 0),
                                                      QItemSelectionModel.SelectionFlag.ClearAndSelect)
                script.undo_to(row)
            else:
                ok = session.push(make(op, value))
                try:
                    script.push(make(op, value))
                    assert ok
                except cmd.CommandError:
                    assert not ok
            stack = session.undo_stack
            assert first_difference(session.doc, script.doc) is None
            assert (stack.count(), stack.index(), stack.cleanIndex()) == (len(script), script.index, script.clean_index)
            assert session.modified == (not script.is_clean) and stack.undoText() == script.undo_text
        view.deleteLater()

    run()

"""The Session: model commands on a QUndoStack, merged drags, refused edits and a selection that follows the tree."""
from __future__ import annotations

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

"""model.history: the one undo history (merging, clean state, refusals without trace, events)."""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from threedmf.model import commands as cmd
from threedmf.model.compare import first_difference
from threedmf.model.document import Document
from threedmf.model.history import History, HistoryEvent
from threedmf.model.node import new


def doc() -> Document:
    return Document(roots=[new("DisplayGroup", members=[new("Triangle"), new("DiffuseColor"), new("Box")])])


def colour(h: History):
    return h.doc.node_at("0/m1")["diffuseColor"]


def test_commands_module_re_exports_the_one_history():
    assert cmd.History is History


def test_push_undo_redo_and_clean_state():
    h = History(doc())
    assert h.is_clean and not h.can_undo
    h.push(cmd.SetField("0/m1", "diffuseColor", (1.0, 0.0, 0.0)))
    assert not h.is_clean and h.undo_text == "Set diffuseColor"
    h.undo()
    assert colour(h) == (1.0, 1.0, 1.0) and h.is_clean and h.redo_text == "Set diffuseColor"
    h.redo()
    assert colour(h) == (1.0, 0.0, 0.0) and h.index == 1 and h.undo() is not None and h.undo() is None


def test_a_refused_command_leaves_no_trace():
    h = History(doc())
    h.push(cmd.SetField("0/m1", "diffuseColor", (1.0, 0.0, 0.0)))
    h.undo()  # something to redo, which a refusal must not drop
    events: list[HistoryEvent] = []
    h.subscribe(events.append)
    before = doc()
    before.roots[0].members[1].fields.update(h.doc.node_at("0/m1").fields)
    with pytest.raises(cmd.CommandError):
        h.push(cmd.SetField("0/m1", "noSuchField", 1))
    with pytest.raises(cmd.CommandError):
        h.push(cmd.Delete("0/m9"))
    assert events == [] and len(h) == 1 and h.can_redo and h.is_clean
    assert first_difference(h.doc, before) is None


def test_merging_stops_at_the_saved_state_and_at_another_control():
    h = History(doc())
    for g in (0.1, 0.2, 0.3):
        h.push(cmd.SetField("0/m1", "diffuseColor", (1.0, g, 0.0), control="spin"))
    assert len(h) == 1
    h.set_clean()
    h.push(cmd.SetField("0/m1", "diffuseColor", (1.0, 0.9, 0.0), control="spin"))
    assert len(h) == 2  # a saved state is never merged away
    h.push(cmd.SetField("0/m1", "diffuseColor", (0.5, 0.9, 0.0), control="other"))
    assert len(h) == 3
    h.undo()
    h.undo()
    assert colour(h) == (1.0, 0.3, 0.0) and h.is_clean
    h.undo()
    assert colour(h) == (1.0, 1.0, 1.0)


def test_the_saved_state_becomes_unreachable_when_its_redo_is_replaced():
    h = History(doc())
    h.push(cmd.SetField("0/m1", "diffuseColor", (1.0, 0.0, 0.0)))
    h.set_clean()
    h.undo()
    assert not h.is_clean
    h.push(cmd.SetField("0/m1", "diffuseColor", (0.0, 1.0, 0.0)))
    assert h.clean_index == -1 and not h.is_clean
    h.undo()
    assert not h.is_clean  # back at the opened state, but the saved file holds the red one
    h.reset_clean()
    h.set_clean()
    assert h.is_clean


def test_events_and_document_notifications():
    d = doc()
    changes, events = [], []
    d.subscribe(changes.append)
    h = History(d)
    h.subscribe(events.append)
    h.push(cmd.SetField("0/m1", "diffuseColor", (1.0, 0.1, 0.0), control="spin"))
    h.push(cmd.SetField("0/m1", "diffuseColor", (1.0, 0.2, 0.0), control="spin"))
    h.set_clean()
    h.undo()
    h.redo()
    h.undo_to(0)
    h.clear()
    assert [(e.kind, e.index, e.clean) for e in events] == [
        ("push", 1, False), ("merge", 1, False), ("clean", 1, True), ("undo", 0, False), ("redo", 1, True),
        ("undo", 0, False), ("reset", 0, True)]
    assert len(changes) == 5 and all(c.fields == [("0", "m1")] for c in changes)
    d.unsubscribe(changes.append)
    History(d).push(cmd.Delete("0/m0"))
    assert len(changes) == 5


edits = st.lists(st.one_of(
    st.tuples(st.just("set"), st.sampled_from(["a", "b", None]), st.floats(0, 1)),
    st.tuples(st.just("undo"), st.none(), st.none()),
    st.tuples(st.just("redo"), st.none(), st.none()),
    st.tuples(st.just("save"), st.none(), st.none())), max_size=25)


@given(edits)
@settings(max_examples=40, deadline=None)
def test_undoing_everything_gives_back_the_original_and_clean_follows_the_saved_state(ops):
    h = History(doc())
    saved_colour = colour(h)
    for op, control, value in ops:
        if op == "set":
            h.push(cmd.SetField("0/m1", "diffuseColor", (value, 0.0, 0.0), control=control))
        elif op == "undo":
            h.undo()
        elif op == "redo":
            h.redo()
        else:
            h.set_clean()
            saved_colour = colour(h)
        if h.is_clean:
            assert colour(h) == saved_colour
    top = h.index
    h.undo_to(0)
    assert first_difference(h.doc, doc()) is None
    h.undo_to(len(h))
    assert h.index == len(h) >= top


def test_observing_subscribes_only_inside_the_block():
    h = History(doc())
    events = []
    with h.observing(events.append):
        h.push(cmd.Delete("0/m0"))
    h.undo()
    assert [e.kind for e in events] == ["push"] and h.undo_text == "" and h.redo_text == "Delete"

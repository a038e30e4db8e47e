"""model.drop: drag-and-drop planning without Qt, judged by the one rule book."""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from threedmf.model import rules
from threedmf.model.commands import CommandError, History
from threedmf.model.compare import first_difference
from threedmf.model.document import Document
from threedmf.model.drop import drop_place, drop_refusal, plan_drop
from threedmf.model.node import Ref, new


def doc() -> Document:
    inner = new("DisplayGroup", members=[new("Triangle")])
    lights = new("LightGroup", members=[new("PointLight"), new("AmbientLight")])
    box = new("Box")
    return Document(roots=[new("DisplayGroup", members=[box, new("Cone"), inner]), lights, new("Triangle"), Ref(box)])


def test_a_drop_onto_a_group_moves_into_its_members_as_one_undo_step():
    d = doc()
    plan = plan_drop(d, [("2",), ("0", "m0")], ("0", "m2"), -1)
    assert first_difference(d, doc()) is None  # planning leaves the document as it was
    history = History(d)
    history.push(plan.command)
    assert [m.type_name for m in d.node_at("0/m1").members] == ["Triangle", "Box", "Triangle"]
    assert plan.landed_paths() == [("0", "m1", "m1"), ("0", "m1", "m2")]  # document order kept
    history.undo()
    assert first_difference(d, doc()) is None


def test_drop_place_counts_children_then_members():
    d = doc()
    d.roots[0].children.append(new("DisplayGroupState"))
    assert drop_place(d, ("0",), -1) == ("members", 3)
    assert drop_place(d, ("0",), 0) == ("children", 0)
    assert drop_place(d, ("0",), 2) == ("members", 1)
    assert drop_place(d, (), -1) == ("roots", 4)
    with pytest.raises(CommandError, match="Reference"):
        drop_place(d, ("3",), -1)
    with pytest.raises(CommandError, match="nothing at"):
        drop_place(d, ("9",), -1)


def test_a_drop_the_rules_refuse_is_refused_with_their_reason():
    d = doc()
    reason = rules.refusal(d, ("1",), "members", d.node_at("2"))
    assert reason is not None  # a Triangle is no light
    with pytest.raises(CommandError) as info:
        plan_drop(d, [("2",)], ("1",), -1)
    assert reason in str(info.value) and drop_refusal(d, [("2",)], ("1",), -1) == str(info.value)
    assert drop_refusal(d, [("0",)], ("0", "m2"), -1) == "an object cannot be moved into itself"
    assert drop_refusal(d, [("0", "r")], (), -1) == "nothing to move"
    assert drop_refusal(d, [("1", "m0")], ("1",), 0) is None  # reordering lights is fine
    assert first_difference(d, doc()) is None


def test_a_drop_where_nothing_moves_has_no_command():
    d = doc()
    assert plan_drop(d, [("0", "m1")], ("0",), 1).command is None  # the Cone before itself


def _all_paths(d):
    return [p for p, n in d.walk()]


@given(st.data())
@settings(max_examples=60, deadline=None)
def test_planned_drops_agree_with_the_rules_and_undo_exactly(data):
    d = doc()
    paths = _all_paths(d)
    sources = data.draw(st.lists(st.sampled_from(paths), min_size=1, max_size=3))
    parent = data.draw(st.sampled_from([(), *paths]))
    node = d.node_at(parent) if parent else None
    rows = 0 if node is None else len(node.children) + len(node.members or ())
    row = data.draw(st.integers(-1, rows if parent else len(d.roots)))
    reason = drop_refusal(d, sources, parent, row)
    try:
        plan = plan_drop(d, sources, parent, row)
    except CommandError as exc:
        assert reason == str(exc)
        assert first_difference(d, doc()) is None
        return
    assert reason is None and first_difference(d, doc()) is None
    if plan.command is None:
        return
    history = History(d)
    history.push(plan.command)
    landed = plan.landed_paths()
    for path in landed:  # every dragged object sits where the rules allow
        parent_path, slot = (path[:-1], "members" if path[-1][0] == "m" else "children") if len(path) > 1 else ((), "roots")
        assert rules.refusal(d, parent_path, slot, d.node_at(path)) is None
    history.undo()
    assert first_difference(d, doc()) is None
    history.redo()
    assert plan.landed_paths() == landed

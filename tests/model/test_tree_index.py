"""model.tree_index: the tree's rows, definitions of referenced objects and the flat search index, without Qt."""
from __future__ import annotations

from threedmf.model.document import Document
from threedmf.model.node import Ref, new
from threedmf.model.tree_index import FlatIndex, find_definition, position, row_step, rows_of


def doc() -> Document:
    box = new("Box")
    box.label = "crate"
    group = new("DisplayGroup", children=[new("DisplayGroupState")], members=[new("Translate"), Ref(box)])
    return Document(roots=[box, group, new("Triangle")])


def test_rows_are_children_then_members_and_a_reference_is_a_leaf():
    d = doc()
    group = d.roots[1]
    assert rows_of(group) == [*group.children, *group.members]
    assert rows_of(group.members[1]) == []
    assert [row_step(group, i) for i in range(3)] == ["c0", "m0", "m1"] and row_step(None, 2) == "2"


def test_flat_index_lists_every_object_in_walk_order_with_its_path():
    d = doc()
    flat = FlatIndex(d)
    walked = list(d.walk())
    assert len(flat) == len(walked)
    assert [flat.path(i) for i in range(len(flat))] == [p for p, _ in walked]
    assert all(flat.nodes[i] is n for i, (_, n) in enumerate(walked))
    assert flat.position(d.roots[2]) == len(flat) - 1 and flat.position(new("Box")) is None


def test_search_matches_type_names_and_labels_case_insensitively():
    flat = FlatIndex(doc())
    assert flat.search_paths("box") == [("0",)]
    assert flat.search_paths("CRATE") == [("0",)]
    assert flat.search_paths("display") == [("1",), ("1", "c0")]  # DisplayGroup, DisplayGroupState
    assert flat.search_paths("reference") == [("1", "m1")]
    assert flat.search("  ") == [] and flat.search("nothing-like-this") == []


def test_definition_of_a_referenced_object_is_found_by_identity():
    d = doc()
    ref = d.node_at("1/m1")
    assert find_definition(d, ref.target) == ("0",)
    assert find_definition(d, new("Box")) is None
    twin = new("Box")
    lst = [twin, ref.target]
    assert position(lst, ref.target) == 1  # an equal node before it is not it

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


def _apply(old, diff, new):
    """Replay a RowDiff on ``old`` as a view would and return the rows it then believes."""
    rows = list(old)
    if diff.move is not None:
        src, dst = diff.move
        node = rows.pop(src)
        rows.insert(dst - 1 if dst > src else dst, node)
        return rows
    (r0, r1), (i0, i1) = diff.removed, diff.inserted
    del rows[r0:r1]
    rows[i0:i0] = new[i0:i1]
    return rows


def test_row_diff_announces_moves_runs_and_slid_windows():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from threedmf.model.tree_index import row_diff

    items = [new("Box") for _ in range(8)]
    moved = items[:2] + items[3:6] + [items[2]] + items[6:]
    assert row_diff(items, moved).move == (2, 6)  # one row to later: Qt's destination counts before the move
    back = items[:2] + [items[5]] + items[2:5] + items[6:]
    assert row_diff(items, back).move == (5, 2)
    slid = [new("Cone")] + items[:-1]  # a chunk window after an insert in front of it
    diff = row_diff(items, slid)
    assert diff.move is None and diff.removed == (7, 8) and diff.inserted == (0, 1)

    @given(st.lists(st.integers(0, 9), max_size=8), st.lists(st.integers(0, 9), max_size=8))
    @settings(max_examples=80, deadline=None)
    def replay(a, b):
        pool = [new("Box") for _ in range(10)]
        old = [pool[i] for i in dict.fromkeys(a)]
        new_rows = [pool[i] for i in dict.fromkeys(b)]
        result = _apply(old, row_diff(old, new_rows), new_rows)
        assert len(result) == len(new_rows) and all(x is y for x, y in zip(result, new_rows))

    replay()


def test_row_text_names_a_references_definition():
    from threedmf.model.tree_index import node_text

    d = doc()
    assert node_text(d.node_at("1/m1"), ("0",)) == "Reference → Box 'crate' (defined at 0)"
    assert node_text(d.node_at("1/m1")) == "Reference → Box 'crate' (not defined in this document)"
    assert node_text(d.roots[0]).startswith("Box 'crate'")


def _trimesh(triangles: int):
    return new("TriMesh", numTriangles=triangles)


def test_group_rows_name_the_group_and_count_its_geometry():
    from threedmf.model.tree_index import forget_texts, node_text

    named = new("DisplayGroup", children=[new("Apple Computer, Inc.:NameElement", children=[new("CString", string=b"Ant")])],
                members=[_trimesh(1000), _trimesh(200), new("Translate"), _trimesh(4)])
    labelled = new("DisplayGroup", members=[new("Box"), new("Triangle")])
    labelled.label = "crates"
    plain = new("DisplayGroup", members=[_trimesh(2), new("DisplayGroup", members=[_trimesh(3), new("Box")]), new("Cone")])
    forget_texts()
    assert node_text(named) == "DisplayGroup 'Ant' — 3 TriMeshes, 1,204 triangles"
    assert node_text(labelled) == "DisplayGroup 'crates' — 2 geometries, 1 triangle"
    assert node_text(plain) == "DisplayGroup — TriMesh ×2, Box ×1 + 1 more, 5 triangles"
    assert node_text(new("DisplayGroup", members=[])) == "DisplayGroup — empty"


def test_group_row_text_is_cached_per_node_until_forgotten():
    from threedmf.model.tree_index import forget_texts, node_text

    group = new("DisplayGroup", members=[_trimesh(2)])
    forget_texts()
    assert node_text(group) == "DisplayGroup — TriMesh ×1, 2 triangles"
    group.members.append(_trimesh(5))
    assert node_text(group) == "DisplayGroup — TriMesh ×1, 2 triangles"  # cached: no walk per paint
    forget_texts()  # what the Session does on every change event
    assert node_text(group) == "DisplayGroup — TriMesh ×2, 7 triangles"
    twin = new("DisplayGroup", members=[_trimesh(2)])
    assert node_text(twin) == "DisplayGroup — TriMesh ×1, 2 triangles"  # equal nodes are cached apart (identity)


def test_group_counts_follow_references_once():
    from threedmf.model.tree_index import forget_texts, node_text

    mesh = _trimesh(10)
    forget_texts()
    group = new("DisplayGroup", members=[Ref(mesh), Ref(mesh)])
    assert node_text(group) == "DisplayGroup — TriMesh ×1, 10 triangles"


def test_isolating_hides_only_the_drawn_siblings_along_the_ancestry():
    from threedmf.model.tree_index import isolating_hidden

    bank = new("DisplayGroup", children=[new("DisplayGroupState")],
               members=[new("DisplayGroup", members=[new("Box"), new("Cone")]) for _ in range(4)])
    d = Document(roots=[new("Translate"), bank, new("Triangle")])
    assert isolating_hidden(d, [("1", "m2")]) == {("1", "m0"), ("1", "m1"), ("1", "m3"), ("2",)}
    assert isolating_hidden(d, [("1", "m2", "m1"), ("1", "m0")]) == {("1", "m1"), ("1", "m3"), ("2",),
                                                                        ("1", "m2", "m0")}
    assert isolating_hidden(d, [("1",), ("1", "m1", "m0")]) == {("2",)}  # an isolated group shows all of itself


def test_a_change_forgets_only_the_texts_along_its_path_and_those_through_references():
    from threedmf.model.tree_index import _TEXTS, forget_texts, node_text

    inner = new("DisplayGroup", members=[_trimesh(2)])
    other = new("DisplayGroup", members=[_trimesh(3)])
    via = new("DisplayGroup", members=[Ref(other.members[0])])
    d = Document(roots=[new("DisplayGroup", members=[inner]), other, via])
    forget_texts()
    texts = [node_text(n) for n in (d.roots[0], inner, other, via)]
    assert texts[0] == "DisplayGroup — TriMesh ×1, 2 triangles" and len(_TEXTS) == 4
    forget_texts(d, [("0", "m0", "m0")])  # the mesh inside ``inner`` changed
    assert {id(n) for n, _, _ in _TEXTS.values()} == {id(other)}  # its ancestors and the referencing group went

"""World-space move/rotate/scale as 3DMF edits: drawn bounds after save and reload, in place vs wrap, undo.

Expected bounds come from the scene evaluated before the edit, the selected
items' points transformed by the world matrix; the edited document is saved,
read back and evaluated as ``3dmf info`` does.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from threedmf.io.files import read, read_bytes, write_bytes
from threedmf.model import transform_edit as te
from threedmf.model.commands import CommandError
from threedmf.model.document import Document
from threedmf.model.history import History
from threedmf.model.node import Ref, new
from threedmf.model.paths import is_within
from threedmf.model.scene import transforms as tf
from threedmf.model.scene.evaluate import evaluate

CORPUS = Path("/work/shared/corpus")


def corpus(name: str) -> Path:
    path = CORPUS / name
    if not path.exists():
        pytest.skip(f"corpus file {name} not available")
    return path


def expected_bounds(scene, paths, world) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of ``scene`` with the items at or under ``paths`` moved by ``world``."""
    pts = []
    for item in scene.items:
        p = np.asarray(item.points, np.float64)
        if any(is_within(tuple(item.path), s) for s in paths):
            p = tf.apply(world, p)
        pts.append(p)
    allp = np.concatenate(pts)
    return allp.min(axis=0), allp.max(axis=0)


def saved_bounds(doc):
    """Bounds of the document as saved and read back (what ``3dmf info`` prints)."""
    return evaluate(read_bytes(write_bytes(doc))).bounds()


def assert_bounds(got, want, rel=2e-6) -> None:
    size = max(1.0, float(np.max(np.abs(np.concatenate(want)))))
    for g, w in zip(got, want):
        np.testing.assert_allclose(g, w, rtol=0, atol=rel * size)


def drawn_paths(doc):
    return sorted({tuple(i.path) for i in evaluate(doc).items})


# -- bounds on corpus files ---------------------------------------------------------------------
@pytest.mark.parametrize("name", ["jwwalker_Quesa__Box.3dmf", "jwwalker_Quesa__Mesh.3dmf",
                                  "jwwalker_Quesa__Pod_Racer.3dmf", "jorio_Bugdom__Foot.3dmf"])
def test_move_rotate_scale_show_in_the_bounds(name):
    doc = read(corpus(name))
    original = write_bytes(doc)
    history = History(doc)
    target = drawn_paths(doc)[0]
    steps = [lambda p: (te.move(doc, [p], (1.25, -2.5, 4.0)), tf.translate((1.25, -2.5, 4.0))),
             lambda p: _rot(doc, p, "y", 30.0),
             lambda p: _scl(doc, p, (2.0, 0.5, 3.0)),
             lambda p: _rot(doc, p, (1.0, 1.0, 0.0), -45.0)]
    for step in steps:
        before = evaluate(doc)
        command, world = step(target)
        want = expected_bounds(before, [target], world)
        history.push(command)
        assert_bounds(saved_bounds(doc), want)
    while history.can_undo:
        history.undo()
    assert write_bytes(doc) == original


def _rot(doc, path, axis, degrees):
    pivot = te.selection_pivot(doc, [path])
    return te.rotate(doc, [path], axis, degrees), te.rotation_matrix(axis, degrees, pivot)


def _scl(doc, path, factors):
    pivot = te.selection_pivot(doc, [path])
    return te.scale(doc, [path], factors), te.scale_matrix(factors, pivot)


def test_undo_all_gives_the_original_file_bytes_binary():
    path = corpus("jorio_Bugdom__AntHill_Models.3dmf")
    raw = path.read_bytes()
    doc = read(path)
    history = History(doc)
    models = [("0", "m%d" % i) for i in range(3)]
    history.push(te.move(doc, models, (10, 0, -5)))
    history.push(te.rotate(doc, models[:2], "z", 90))
    history.push(te.scale(doc, models[1:], (1, 2, 1)))
    assert write_bytes(doc) != raw
    while history.can_undo:
        history.undo()
    assert write_bytes(doc) == raw


def test_several_objects_one_step_each_moved_and_the_rest_unmoved():
    doc = read(corpus("jorio_Bugdom__AntHill_Models.3dmf"))
    history = History(doc)
    before = evaluate(doc)
    models = [("0", "m0"), ("0", "m2"), ("0", "m4")]
    world = te.rotation_matrix("x", 90, te.selection_pivot(doc, models, before))
    history.push(te.rotate(doc, models, "x", 90))
    assert len(history) == 1
    want = expected_bounds(before, models, world)
    assert_bounds(saved_bounds(doc), want)
    after = evaluate(doc)
    for item in after.items:  # an unselected model draws exactly where it did
        if not any(is_within(tuple(item.path), m) for m in models):
            old = next(i for i in before.items if i.path == item.path)
            np.testing.assert_array_equal(item.points, old.points)


# -- where the edit lands --------------------------------------------------------------------------
def _box(**fields):
    return new("Box", **fields)


def _doc(roots):
    doc = Document()
    doc.roots[:] = roots
    return doc


def test_wrap_then_the_new_translate_is_kept_and_summed():
    doc = _doc([_box(), _box()])
    history = History(doc)
    history.push(te.move(doc, [("0",)], (1, 2, 3)))
    wrapper = doc.roots[0]
    assert wrapper.type_name == "DisplayGroup" and [m.type_name for m in wrapper.members] == ["Translate", "Box"]
    history.push(te.move(doc, [("0",)], (1, 0, 0)))  # the wrapper's leading transform positions it: in place
    assert [m.type_name for m in doc.roots[0].members] == ["Translate", "Box"]
    assert tuple(doc.roots[0].members[0]["translate"]) == (2.0, 2.0, 3.0)
    history.push(te.move(doc, [("0", "m1")], (0, 0, 1)))  # the box itself: the Translate before it, same
    assert tuple(doc.roots[0].members[0]["translate"]) == (2.0, 2.0, 4.0)
    assert doc.roots[1].type_name == "Box"  # the second box was never touched


def test_top_level_transform_before_the_last_object_is_edited_in_place():
    doc = _doc([_box(), new("Translate", translate=(5.0, 0.0, 0.0)), new("AttributeSet"), _box()])
    History(doc).push(te.move(doc, [("3",)], (0, 1, 0)))
    assert [r.type_name for r in doc.roots] == ["Box", "Translate", "AttributeSet", "Box"]
    assert tuple(doc.roots[1]["translate"]) == (5.0, 1.0, 0.0)


def test_transform_shared_with_a_later_object_is_not_edited_the_object_is_wrapped():
    doc = _doc([new("Translate", translate=(5.0, 0.0, 0.0)), _box(), _box()])
    before = evaluate(doc)
    History(doc).push(te.move(doc, [("1",)], (0, 1, 0)))
    assert tuple(doc.roots[0]["translate"]) == (5.0, 0.0, 0.0)
    assert doc.roots[1].type_name == "DisplayGroup"
    assert tuple(doc.roots[1].members[0]["translate"]) == (0.0, 1.0, 0.0)  # the local frame is only translated
    assert_bounds(saved_bounds(doc), expected_bounds(before, [("1",)], tf.translate((0, 1, 0))))


def test_delta_is_converted_to_the_local_frame():
    doc = _doc([new("Scale", scale=(2.0, 2.0, 2.0)), _box(), _box()])
    History(doc).push(te.move(doc, [("1",)], (4, 0, 0)))
    inner = doc.roots[1].members[0]
    assert inner.type_name == "Translate" and tuple(inner["translate"]) == (2.0, 0.0, 0.0)


def test_rotate_kept_as_rotate_then_a_move_makes_it_a_matrix():
    doc = _doc([new("DisplayGroup", members=[new("Rotate", axis=2, radians=0.5), _box()])])
    history = History(doc)
    history.push(te.rotate(doc, [("0", "m1")], "z", 30, pivot=(0, 0, 0)))
    rot = doc.roots[0].members[0]
    assert rot.type_name == "Rotate" and rot["radians"] == pytest.approx(0.5 + math.radians(30))
    before = evaluate(doc)
    history.push(te.move(doc, [("0", "m1")], (1, 0, 0)))
    assert doc.roots[0].members[0].type_name == "Matrix"
    assert_bounds(saved_bounds(doc), expected_bounds(before, [("0", "m1")], tf.translate((1, 0, 0))))


def test_rotate_about_point_stays_exact_for_a_move_across_its_axis():
    doc = _doc([new("DisplayGroup", members=[new("RotateAboutPoint", axis=2, radians=0.5, origin=(1.0, 0.0, 0.0)),
                                              _box()])])
    before = evaluate(doc)
    History(doc).push(te.move(doc, [("0", "m1")], (0.5, 0.25, 0)))
    t = doc.roots[0].members[0]
    assert t.type_name == "RotateAboutPoint" and t["radians"] == pytest.approx(0.5)
    assert_bounds(saved_bounds(doc), expected_bounds(before, [("0", "m1")], tf.translate((0.5, 0.25, 0))))


def test_scale_kept_as_scale_about_the_origin():
    doc = _doc([new("DisplayGroup", members=[new("Scale", scale=(1.0, 2.0, 3.0)), _box()])])
    History(doc).push(te.scale(doc, [("0", "m1")], (2, 2, 2), pivot=(0, 0, 0)))
    t = doc.roots[0].members[0]
    assert t.type_name == "Scale" and tuple(t["scale"]) == (2.0, 4.0, 6.0)


def test_quaternion_kept_for_a_rotation_about_the_origin():
    doc = _doc([new("DisplayGroup", members=[new("Quaternion", quaternion=(1.0, 0.0, 0.0, 0.0)), _box()])])
    before = evaluate(doc)
    world = te.rotation_matrix((0, 1, 1), 40)
    History(doc).push(te.transform(doc, [("0", "m1")], world))
    assert doc.roots[0].members[0].type_name == "Quaternion"
    assert_bounds(saved_bounds(doc), expected_bounds(before, [("0", "m1")], world))


def test_a_referenced_transform_is_left_alone():
    shared = new("Translate", translate=(1.0, 0.0, 0.0))
    doc = _doc([new("DisplayGroup", members=[shared, _box()]), new("DisplayGroup", members=[Ref(shared), _box()])])
    History(doc).push(te.move(doc, [("0", "m1")], (0, 0, 1)))
    assert tuple(shared["translate"]) == (1.0, 0.0, 0.0)
    assert doc.roots[0].members[1].type_name == "DisplayGroup"


def test_ordered_display_group_with_two_drawables_wraps():
    doc = _doc([new("OrderedDisplayGroup", members=[_box(), new("Translate", translate=(1.0, 0.0, 0.0)), _box()])])
    before = evaluate(doc)
    History(doc).push(te.move(doc, [("0", "m0")], (0, 3, 0)))
    assert tuple(doc.roots[0].members[1]["translate"]) == (1.0, 0.0, 0.0)
    assert doc.roots[0].members[0].type_name == "DisplayGroup"
    assert_bounds(saved_bounds(doc), expected_bounds(before, [("0", "m0")], tf.translate((0, 3, 0))))


# -- references ---------------------------------------------------------------------------------
def test_an_object_drawn_through_a_reference_moves_that_use():
    doc = read(corpus("jwwalker_Quesa__references.3dmf"))
    original = write_bytes(doc)
    history = History(doc)
    use = ("0", "m5", "m1", "r", "m1")  # a member of a group drawn through a Reference
    assert te.edit_target(use) == ("0", "m5", "m1")
    before = evaluate(doc)
    target_before = [m.type_name for m in doc.node_at(("0", "m5", "m1")).target.members]
    history.push(te.move(doc, [use], (0, 2, 0)))
    assert_bounds(saved_bounds(doc), expected_bounds(before, [("0", "m5", "m1")], tf.translate((0, 2, 0))))
    assert [m.type_name for m in doc.node_at(("0", "m5", "m1")).target.members] == target_before  # shared: untouched
    assert doc.node_at(("0", "m5", "m0")).type_name == "Translate"  # the Translate before the use: edited in place
    history.undo()
    assert write_bytes(doc) == original


def test_a_reference_without_its_own_transform_is_wrapped():
    box = _box()
    doc = _doc([new("DisplayGroup", members=[box]), Ref(box), Ref(box)])
    before = evaluate(doc)
    History(doc).push(te.move(doc, [("1", "r")], (0, 0, 7)))
    assert doc.roots[1].type_name == "DisplayGroup" and isinstance(doc.roots[1].members[1], Ref)
    assert_bounds(evaluate(doc).bounds(), expected_bounds(before, [("1",)], tf.translate((0, 0, 7))))


# -- drags and refusals -------------------------------------------------------------------------
def test_one_drag_is_one_undo_step():
    doc = _doc([_box(), _box()])
    start = write_bytes(doc)
    history = History(doc)
    for _ in range(5):
        history.push(te.move(doc, [("0",), ("1",)], (0.5, 0, 0), control="drag-1"))
    assert len(history) == 1
    assert tuple(doc.roots[0].members[0]["translate"]) == (2.5, 0.0, 0.0)
    history.undo()
    assert write_bytes(doc) == start
    history.redo()
    assert tuple(doc.roots[1].members[0]["translate"]) == (2.5, 0.0, 0.0)


def test_refusals_are_clear():
    doc = _doc([new("Scale", scale=(0.0, 1.0, 1.0)), _box(), _box()])
    with pytest.raises(CommandError, match="singular"):
        te.move(doc, [("1",)], (1, 0, 0))
    with pytest.raises(CommandError, match="nothing selected"):
        te.move(doc, [], (1, 0, 0))
    with pytest.raises(CommandError, match="axis"):
        te.rotate(doc, [("2",)], "w", 10)
    with pytest.raises(CommandError, match="finite"):
        te.move(doc, [("2",)], (math.inf, 0, 0))


def test_selection_after_follows_a_wrapped_object_and_drag_steps_keep_it():
    doc = _doc([new("DisplayGroup", members=[_box(), _box()])])
    history = History(doc)
    first = te.move(doc, [("0", "m0"), ("0", "m1")], (1, 0, 0), control="drag")
    history.push(first)
    assert first.selection_after == [("0", "m0", "m1"), ("0", "m1", "m1")]
    assert all(doc.node_at(p).type_name == "Box" for p in first.selection_after)
    history.push(te.move(doc, first.selection_after, (1, 0, 0), control="drag"))  # in place now, merged
    assert len(history) == 1 and history.entries[0].selection_after == first.selection_after
    assert tuple(doc.node_at(("0", "m1", "m0"))["translate"]) == (2.0, 0.0, 0.0)


# -- picked vertices -------------------------------------------------------------------------------
def test_picked_vertices_move_rotate_in_the_local_frame_and_a_drag_merges():
    from threedmf.model.selection import PartRef

    doc = read(corpus("jwwalker_Quesa__TriMesh-face-colors.3dmf"))
    original = write_bytes(doc, encoding="text")
    path = next(p for p in drawn_paths(doc) if doc.node_at(p).type_name == "TriMesh")
    doc.roots[:] = [new("Scale", scale=(2.0, 2.0, 2.0))] + doc.roots  # a local frame unlike the world
    path = (str(int(path[0]) + 1),) + tuple(path[1:])
    parts = [PartRef(path, "vertex", 0), PartRef(path, "vertex", 2)]
    frame = te.world_matrix(doc, [path])[path]
    points0 = np.asarray(doc.node_at(path)["points"], np.float64)
    world0 = tf.apply(frame, points0)
    history = History(doc)
    for _ in range(4):
        history.push(te.move_parts(doc, parts, (0.25, 0, -0.5), control="vdrag"))
    assert len(history) == 1
    world1 = tf.apply(frame, np.asarray(doc.node_at(path)["points"], np.float64))
    np.testing.assert_allclose(world1[[0, 2]], world0[[0, 2]] + [1.0, 0, -2.0], atol=1e-5)
    np.testing.assert_array_equal(world1[1], world0[1])
    pivot = te.parts_pivot(doc, parts)
    history.push(te.edit_selection(doc, [], parts, "rotate", "z", 90))
    world2 = tf.apply(frame, np.asarray(doc.node_at(path)["points"], np.float64))
    np.testing.assert_allclose(world2[[0, 2]], tf.apply(te.rotation_matrix("z", 90, pivot), world1[[0, 2]]), atol=1e-5)
    while history.can_undo:
        history.undo()
    del doc.roots[0]
    assert write_bytes(doc, encoding="text") == original


def test_a_state_object_is_not_moved_it_would_stop_positioning_what_follows():
    doc = _doc([new("Translate", translate=(1.0, 0.0, 0.0)), _box()])
    with pytest.raises(CommandError, match="not drawn"):
        te.move(doc, [("0",)], (1, 0, 0))


# -- property: any scene, any selection, any edit ----------------------------------------------------
import os  # noqa: E402

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

FUZZ = max(1, int(os.environ.get("THREEDMF_FUZZ_SCALE", "1") or 1))
_num = st.floats(-3, 3, allow_nan=False).map(lambda v: round(v, 3))
_transforms = st.one_of(
    st.tuples(_num, _num, _num).map(lambda t: new("Translate", translate=t)),
    st.tuples(st.sampled_from([0.5, 2.0, -1.0]), st.sampled_from([1.0, 3.0]), st.sampled_from([1.0, 0.25]))
    .map(lambda s: new("Scale", scale=s)),
    st.tuples(st.integers(0, 2), _num).map(lambda a: new("Rotate", axis=a[0], radians=a[1])),
    st.tuples(st.integers(0, 2), _num, _num).map(lambda a: new("RotateAboutPoint", axis=a[0], radians=a[1],
                                                                  origin=(a[2], 1.0, -a[2]))),
    st.tuples(_num, _num).map(lambda q: new("Quaternion", quaternion=(1.0, q[0], q[1], 0.5))),
)
_leaf = st.one_of(_transforms, st.just(None).map(lambda _: _box()), st.just(None).map(lambda _: new("AttributeSet")))
_members = st.recursive(st.lists(_leaf, min_size=1, max_size=4),
                        lambda inner: st.lists(st.one_of(_leaf, inner.map(lambda ms: new("DisplayGroup", members=ms))),
                                               min_size=1, max_size=4), max_leaves=10)
_edit = st.one_of(
    st.tuples(st.just("move"), st.tuples(st.tuples(_num, _num, _num))),
    st.tuples(st.just("rotate"), st.tuples(st.sampled_from(["x", "y", "z", (1.0, 2.0, -0.5)]), st.floats(-180, 180))),
    st.tuples(st.just("scale"), st.tuples(st.tuples(st.sampled_from([0.5, 2.0, -1.0]), st.just(1.5), st.just(0.75)))),
)


@settings(max_examples=40 * FUZZ, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_members, st.data(), _edit, _edit)
def test_property_edits_move_exactly_the_selection_and_undo_restores(roots, data, first, second):
    doc = _doc(roots)
    drawn = drawn_paths(doc)
    if not drawn:
        return
    chosen = data.draw(st.lists(st.sampled_from(drawn), min_size=1, max_size=3, unique=True))
    start = write_bytes(doc)
    history = History(doc)
    selection = chosen
    for kind, args in (first, second):
        before = evaluate(doc)
        outer = [p for p in selection if not any(q != p and is_within(p, q) for q in selection)]
        pivot = te.selection_pivot(doc, outer, before)
        world = {"move": lambda: tf.translate(args[0]), "rotate": lambda: te.rotation_matrix(
            args[0], args[1], pivot), "scale": lambda: te.scale_matrix(args[0], pivot)}[kind]()
        command = te.edit_selection(doc, selection, (), kind, *args)
        history.push(command)
        lo, hi = evaluate(doc).bounds()
        want = expected_bounds(before, outer, world)
        size = max(1.0, float(np.max(np.abs(np.concatenate(want)))))
        np.testing.assert_allclose(lo, want[0], atol=1e-9 * size)
        np.testing.assert_allclose(hi, want[1], atol=1e-9 * size)
        selection = command.selection_after
        assert all(doc.node_at(p).type_name == "Box" for p in selection)
    while history.can_undo:
        history.undo()
    assert write_bytes(doc) == start

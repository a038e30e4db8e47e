"""Scene evaluation is total: any readable document evaluates, in bounded time, without raising.

Documents are built from catalogue types and from corpus files, then damaged
the way real files and careless edits damage them: NaN and infinite floats,
huge counts and subdivisions, zero axes, indices past the end.  Whatever comes
in, evaluation returns a scene whose drawn points are finite, whose cells name
existing points, whose bounds are finite, and it reports what it left out as
findings.  Runs derandomized; ``THREEDMF_FUZZ_SCALE`` multiplies the examples.
"""
from __future__ import annotations

import math
import os
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from threedmf.io import read_bytes
from threedmf.model import CATALOGUE, Document, Node, new
from threedmf.model.effective import effective_attributes
from threedmf.model.pick import pick_ray
from threedmf.model.scene import evaluate
from threedmf.model.scene.evaluate import Hooks, StopTraversal, Traversal, walk
from threedmf.model.scene.incremental import SceneCache
from threedmf.model.scene.tessellate import TRIANGLE_BUDGET
from threedmf.model.values import Ragged

from tests.conftest import corpus_files

SCALE = max(float(os.environ.get("THREEDMF_FUZZ_SCALE", "1")), 0.01)
TIME_LIMIT = 10.0  # seconds per document on a busy machine; a hang or a runaway allocation takes far longer
FUZZ = settings(max_examples=max(5, int(25 * SCALE)), derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])

FLOATS = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1e30, -1e30, 3.4e38, 1e-30, 4294967295.0]
INTS = [0, 1, 2, 3, 255, 65535, 2**31 - 1, 2**32 - 1, 2**40]


# -- a pool of objects worth damaging ----------------------------------------------------------------

TEXT_POOL = """3DMetafile ( 1 6 Normal toc> )
SubdivisionStyle ( Constant 12 8 )
Mesh ( 4 0 0 0 1 0 0 1 1 0 0 1 0 1 1 4 0 1 2 3 -3 0 1 2
  Container ( FaceAttributeSetList ( 1 Exclude 0 ) Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) ) )
Container ( TriMesh ( 2 1 0 0 4 0  0 1 2  0 2 3  0 0 0  1 0 0  1 1 0  0 1 0  0 0 0 1 1 0 False )
  AttributeArray ( 5 0 0 0 0  1 0 0  0 1 0 ) )
TriGrid ( 2 2 0 0 0 1 0 0 0 1 0 1 1 0 )
Container ( Triangle ( 0 0 0 1 0 0 0 1 0 ) Container ( VertexAttributeSetList ( 3 Include 2 0 2 )
  Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) ) Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) ) )
NURBCurve ( 3 3 0 0 0 1 1 1 0 1 2 0 0 1 0 0 0 1 1 1 )
NURBPatch ( 2 2 2 2 0 0 0 1 1 0 0 1 0 1 0 1 1 1 0 1 0 0 1 1 0 0 1 1 )
Container ( Cone ( 0 0 1 1 0 0 0 1 0 0 0 0 0 1 0 1 ) Caps ( Bottom ) )
Container ( Mesh ( 4 0 0 0 1 0 0 1 1 0 0 1 0 1 0 4 0 1 2 3 ) MeshCorners ( 1 0 1 0 ) AttributeSet ( ) Normal ( 0 0 1 ) )
GeneralPolygon ( 2 4 0 0 0 4 0 0 4 4 0 0 4 0 3 1 1 0 2 1 0 1 2 0 )
Rotate ( Z 1 )
RotateAboutAxis ( 0 0 0 0 0 1 0.5 )
Quaternion ( 1 0 0 0 )
Torus ( 0 0 1 1 0 0 0 1 0 0 0 0 0.5 )
"""


def fresh_pool() -> list[Node]:
    """The hand-made objects above and a default object of every drawable type, new each time
    (mutations must not leak between examples)."""
    nodes = list(read_bytes(TEXT_POOL.encode(), "pool.3dmf").roots)
    for t in CATALOGUE:
        if t.category in ("geometry", "transform", "style", "light", "camera") and t.layouts:
            nodes.append(new(t.name))
    return nodes


# -- mutations ------------------------------------------------------------------------------------

def mutate_value(data, value):
    """A damaged version of a field value, of the same kind a reader or an edit could leave there."""
    if isinstance(value, bool) or isinstance(value, bytes):
        return value
    if isinstance(value, float):
        return data.draw(st.sampled_from(FLOATS))
    if isinstance(value, int):
        return data.draw(st.sampled_from(INTS))
    if isinstance(value, tuple) and value and all(isinstance(v, (int, float)) for v in value):
        if data.draw(st.booleans()):
            return (0.0,) * len(value)  # a zero vector or axis
        k = data.draw(st.integers(0, len(value) - 1))
        return value[:k] + (data.draw(st.sampled_from(FLOATS)),) + value[k + 1:]
    if isinstance(value, np.ndarray) and value.size:
        out = value.copy()
        flat = out.reshape(-1)
        k = data.draw(st.integers(0, len(flat) - 1))
        if np.issubdtype(out.dtype, np.floating):
            flat[k] = data.draw(st.sampled_from(FLOATS))
        elif np.issubdtype(out.dtype, np.integer):
            flat[k] = min(data.draw(st.sampled_from(INTS)), np.iinfo(out.dtype).max)
        return out
    if isinstance(value, Ragged) and len(value.values):
        heads = dict(value.heads)
        if heads and data.draw(st.booleans()):  # a MeshCorners vertex index past the end, say
            name = data.draw(st.sampled_from(sorted(heads)))
            heads[name] = mutate_value(data, np.asarray(heads[name]))
            return Ragged(value.counts, value.values, heads)
        return Ragged(value.counts, mutate_value(data, np.asarray(value.values)), heads)
    return value


def mutate(data, doc: Document, rounds: int) -> None:
    nodes = [n for n in doc.nodes() if n.type is not None and n.fields]
    for _ in range(rounds):
        if not nodes:
            return
        node = data.draw(st.sampled_from(nodes))
        name = data.draw(st.sampled_from(sorted(node.fields)))
        node.fields[name] = mutate_value(data, node.fields[name])


# -- the property ------------------------------------------------------------------------------------

def evaluate_within(doc: Document, limit: float = TIME_LIMIT):
    """Evaluate in a worker so a hang fails the test instead of stalling the run."""
    box: dict = {}

    def run() -> None:
        try:
            box["scene"] = evaluate(doc)
        except BaseException as exc:  # noqa: BLE001 - reported below
            box["error"] = exc

    worker = threading.Thread(target=run, daemon=True)
    t0 = time.perf_counter()
    worker.start()
    worker.join(limit)
    assert not worker.is_alive(), f"evaluation did not finish within {limit} s"
    if "error" in box:
        raise AssertionError(f"evaluation raised {type(box['error']).__name__}: {box['error']}") from box["error"]
    return box["scene"], time.perf_counter() - t0


def check_scene(scene) -> None:
    for item in scene.items:
        assert np.isfinite(item.points).all(), f"{item.path}: a drawn point is not finite"
        cells = np.asarray(item.cells).reshape(len(item.cells), -1) if len(item.cells) else np.zeros((0, 1), np.int64)
        assert ((cells >= 0) & (cells < len(item.points))).all(), f"{item.path}: a cell names a missing point"
        assert len(item.cell_parts) == len(item.cells)
        if item.kind == "triangles" and item.type_name in ("Ellipsoid", "Torus", "Cone", "Cylinder", "Disk", "NURBPatch"):
            assert len(item.cells) <= TRIANGLE_BUDGET + 4096, f"{item.path}: {len(item.cells)} triangles"
    bounds = scene.bounds()
    if bounds is not None:
        assert np.isfinite(bounds[0]).all() and np.isfinite(bounds[1]).all()


def exercise(doc: Document) -> None:
    scene, _ = evaluate_within(doc)
    check_scene(scene)
    if scene.items:  # what consumes a scene copes with it too
        pick_ray(scene, (0.0, 0.0, 10.0), (0.0, 0.0, -1.0), mode="face")
    again = SceneCache().evaluate(doc)
    assert len(again.items) == len(scene.items) and again.notes == scene.notes
    for i in range(min(len(doc.roots), 3)):
        effective_attributes(doc, (str(i),))


@FUZZ
@given(st.data())
def test_generated_documents_evaluate_totally(data):
    pool = fresh_pool()
    picks = data.draw(st.lists(st.integers(0, len(pool) - 1), min_size=1, max_size=6))
    roots = [pool[i] for i in picks]
    if data.draw(st.booleans()):  # some inside a group, after a style or transform that may itself be damaged
        group = new("DisplayGroup")
        group.members = roots[len(roots) // 2:]
        roots = roots[:len(roots) // 2] + [group]
    doc = Document(roots=roots)
    mutate(data, doc, data.draw(st.integers(1, 6)))
    exercise(doc)


SMALL_CORPUS = sorted((p for p in corpus_files() if p.stat().st_size < 150_000), key=lambda p: p.name)


@pytest.mark.skipif(not SMALL_CORPUS, reason="3DMF corpus not found (set THREEDMF_CORPUS)")
@FUZZ
@given(st.data())
def test_damaged_corpus_files_evaluate_totally(data):
    path = data.draw(st.sampled_from(SMALL_CORPUS))
    try:
        doc = read_bytes(path.read_bytes(), path.name)
    except Exception:  # noqa: BLE001 - a file our reader refuses is not a readable document
        return
    mutate(data, doc, data.draw(st.integers(1, 8)))
    exercise(doc)


# -- the cases found by the mutation run, one by one -------------------------------------------------

def text_doc(text: str) -> Document:
    return read_bytes(f"3DMetafile ( 1 6 Normal toc> )\n{text}\n".encode(), "case.3dmf")


def messages(scene) -> str:
    return "\n".join(scene.notes)


@pytest.mark.parametrize("c1, c2", [(4294967295, 4294967295), (4294967295, 2), (2, 4294967295)])
def test_a_huge_constant_subdivision_is_clipped_to_the_budget(c1, c2):
    doc = text_doc(f"SubdivisionStyle ( Constant {c1} {c2} ) Ellipsoid ( ) Torus ( )")
    scene, seconds = evaluate_within(doc)
    assert len(scene.items) == 2 and all(len(item.cells) <= TRIANGLE_BUDGET for item in scene.items)
    assert "clipped" in messages(scene) and seconds < TIME_LIMIT
    assert {f.path for f in scene.findings} == {"1", "2"}


def test_many_objects_with_huge_subdivisions_share_one_scene_budget():
    from threedmf.model.scene.evaluate import MIN_OBJECT_BUDGET, SCENE_BUDGET

    doc = text_doc("SubdivisionStyle ( Constant 4294967295 4294967295 ) " + "Ellipsoid ( ) " * 12)
    scene, seconds = evaluate_within(doc)
    total = sum(len(item.cells) for item in scene.items)
    assert len(scene.items) == 12 and total <= SCENE_BUDGET + 12 * MIN_OBJECT_BUDGET and seconds < TIME_LIMIT
    assert len(scene.items[-1].cells) <= MIN_OBJECT_BUDGET, "the last ones are coarse: the scene's budget is spent"


def test_non_finite_subdivision_values_use_the_display_density():
    doc = Document(roots=[new("SubdivisionStyle", method=1, c1=math.nan), new("Ellipsoid"),
                          new("SubdivisionStyle", method=0, c1=math.inf, c2=3), new("Cylinder")])
    scene, _ = evaluate_within(doc)
    assert len(scene.items) == 2 and "not finite" in messages(scene)


def test_rotations_with_infinite_angles_or_zero_axes_do_not_raise():
    doc = Document(roots=[new("Rotate", radians=math.inf), new("RotateAboutAxis", orientation=(0.0, 0.0, 0.0), radians=1.0),
                          new("RotateAboutPoint", axis=7, radians=-math.inf), new("Quaternion", quaternion=(0.0, 0.0, 0.0, 0.0)),
                          new("Box")])
    scene, _ = evaluate_within(doc)
    assert len(scene.items) == 1 and np.isfinite(scene.items[0].points).all()
    assert [f.path for f in scene.findings] == ["0", "2"], "the two infinite angles are reported and skipped"


def test_a_set_list_that_claims_4294967295_objects_allocates_nothing_of_that_size():
    doc = text_doc("""Container ( Triangle ( 0 0 0 1 0 0 0 1 0 ) Container ( VertexAttributeSetList ( 4294967295 Exclude 0 )
                      Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) ) )""")
    assert doc.roots[0].children[0].fields["nObjects"] == 4294967295
    scene, seconds = evaluate_within(doc, 5.0)
    assert seconds < 5.0 and len(scene.items) == 1
    np.testing.assert_allclose(scene.items[0].point_colors[0], (1, 0, 0))


def test_set_list_indices_past_the_object_are_reported_and_ignored():
    doc = text_doc("""Container ( Box ( ) Container ( FaceAttributeSetList ( 6 Include 2 1 4000000000 )
                      Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) ) )""")
    scene, _ = evaluate_within(doc)
    item = scene.items[0]
    assert item.cell_colors is not None and "faces up to 4000000000" in messages(scene)
    np.testing.assert_allclose(item.cell_colors[item.cell_parts == 1][0], (1, 0, 0))


def test_an_attribute_array_of_the_wrong_length_is_reported_not_raised():
    doc = text_doc("""Container ( TriMesh ( 2 0 0 0 4 0  0 1 2  0 2 3  0 0 0  1 0 0  1 1 0  0 1 0  0 0 0 1 1 0 False )
                      AttributeArray ( 5 0 0 0 0  1 0 0  0 1 0 ) )""")
    doc.roots[0].children[0].fields["values"] = np.array([1.0, 0.0, 0.0], np.float32)  # one colour for two faces
    scene, _ = evaluate_within(doc)
    assert len(scene.items) == 1 and scene.items[0].cell_colors is None and "ignored" in messages(scene)


def test_points_that_are_not_finite_leave_the_bounds_and_are_reported():
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [np.nan, 0, 0], [np.inf, 1, 1]], np.float32)
    tris = np.array([[0, 1, 2], [1, 3, 2], [2, 4, 0]], np.uint32)
    doc = Document(roots=[new("TriMesh", numTriangles=3, numPoints=5, triangles=tris, points=pts)])
    scene, _ = evaluate_within(doc)
    lo, hi = scene.bounds()
    np.testing.assert_allclose(lo, (0, 0, 0))
    np.testing.assert_allclose(hi, (1, 1, 0))
    assert len(scene.items[0].cells) == 1 and "2 of its 5 points are not finite" in messages(scene)
    assert scene.findings[0].path == "0"


def test_cells_naming_missing_points_are_not_drawn():
    doc = text_doc("Mesh ( 3 0 0 0 1 0 0 0 1 0 2 0 3 0 1 2 3 0 1 9 )")
    scene, _ = evaluate_within(doc)
    assert len(scene.items[0].cells) == 1 and "name points it does not have" in messages(scene)


def test_a_grid_whose_size_lies_is_reported():
    doc = Document(roots=[new("TriGrid", numRows=4294967295, numColumns=4294967295,
                              vertices=np.zeros((4, 3), np.float32))])
    scene, seconds = evaluate_within(doc, 5.0)
    assert not scene.items and "could not be tessellated" in messages(scene)


def test_a_nurb_curve_of_absurd_order_is_not_drawn():
    n = 40
    doc = Document(roots=[new("NURBCurve", order=n, nPoints=n, points=np.ones((n, 4), np.float32),
                              knots=np.r_[np.zeros(n), np.ones(n)].astype(np.float32))])
    scene, _ = evaluate_within(doc)
    assert not scene.items and "above QuickDraw 3D's limit" in messages(scene)


def test_references_that_branch_at_every_level_stop_at_the_instance_budget():
    from threedmf.model.node import Ref
    from threedmf.model.scene.evaluate import MAX_INSTANCED

    level = new("Point")
    for _ in range(30):  # 2**30 instances if followed to the end
        group = new("DisplayGroup")
        group.members = [Ref(level, 1), Ref(level, 2)]
        level = group
    scene, seconds = evaluate_within(Document(roots=[level]))
    assert 0 < len(scene.items) <= MAX_INSTANCED and seconds < TIME_LIMIT
    assert "references expand to more than" in messages(scene)


# -- the public traversal -----------------------------------------------------------------------------

def test_hooks_see_state_changes_scopes_and_draw_items_and_can_stop():
    doc = text_doc("""DiffuseColor ( 1 0 0 )
        BeginGroup ( DisplayGroup ( ) ) Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) ) Box ( ) EndGroup ( )
        BeginGroup ( DisplayGroup ( ) DisplayGroupState ( DoNotDraw ) ) Box ( ) EndGroup ( )
        Translate ( 1 0 0 ) Point ( 0 0 0 )""")
    seen = []

    class Record(Hooks):
        def applied(self, node, path, state):
            seen.append(("applied", node.type_name, "/".join(path)))

        def push(self, group, path, state):
            seen.append(("push", "/".join(path)))

        def pop(self, group, path, state):
            seen.append(("pop", "/".join(path)))

        def drawn(self, item, node, path):
            seen.append(("drawn", node.type_name, "/".join(path)))

    scene = walk(doc, Record())
    assert seen == [("push", "1"), ("applied", "AttributeSet", "1/m0"), ("drawn", "Box", "1/m1"), ("pop", "1"),
                    ("applied", "Translate", "3"), ("drawn", "Point", "4")]
    assert len(scene.items) == 2

    class Hidden(Hooks):
        def enter_hidden(self, group, path, state):
            return True

        def enter(self, node, path, state):
            if path == ("3",):
                raise StopTraversal
            return True

    stopped = Traversal(Hidden()).run(doc.roots)
    assert [item.path for item in stopped.items] == [("1", "m1"), ("2", "m0")], "the hidden group walked, then a stop"

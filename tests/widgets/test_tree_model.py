"""DocumentTreeModel: rows follow the document, updates are incremental, drops become Move commands."""
from __future__ import annotations

import time

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")

from PySide6.QtCore import QModelIndex, QPersistentModelIndex, Qt  # noqa: E402

from threedmf.editor.session import Session  # noqa: E402
from threedmf.io import read_bytes  # noqa: E402
from threedmf.io.files import read  # noqa: E402
from threedmf.model import rules  # noqa: E402
from threedmf.model.catalogue_data import CATALOGUE  # noqa: E402
from threedmf.model.commands import Delete, Insert, Move, SetField  # noqa: E402
from threedmf.model.compare import first_difference  # noqa: E402
from threedmf.model.document import Document  # noqa: E402
from threedmf.model.node import Node, Ref, new  # noqa: E402
from threedmf.model.paths import format_path  # noqa: E402
from threedmf.widgets.tree_model import CHUNK, MIME_TYPE, DocumentTreeModel, FlatIndex  # noqa: E402

pytestmark = pytest.mark.gui

SRC = b"""3DMetafile ( 1 6 Normal toc> )
BeginGroup ( DisplayGroup ( ) )
  Container ( Box ( ) Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )
  Container ( TriMesh ( 1 0 0 0 3 0  0 1 2  0 0 0 1 0 0 0 1 0  0 0 0 1 1 0 False ) )
  BeginGroup ( DisplayGroup ( ) )
    Triangle ( 0 0 0 1 0 0 0 1 0 )
  EndGroup ( )
EndGroup ( )
Triangle ( 0 0 0 1 0 0 0 1 0 )
"""


def model_rows(model, parent=QModelIndex()):  # noqa: B008
    """(path, text) of every row, depth first, expanding everything (buckets are passed through)."""
    out = []
    for row in range(model.rowCount(parent)):
        index = model.index(row, 0, parent)
        path = model.path_of(index)
        if path is not None:
            out.append((path, model.data(index)))
        out.extend(model_rows(model, index))
    return out


def fresh(src=SRC):
    session = Session(read_bytes(src))
    return session, DocumentTreeModel(session)


@pytest.fixture
def refs_file(corpus_dir):
    path = corpus_dir / "jwwalker_Quesa__references.3dmf"
    if not path.exists():
        pytest.skip("references.3dmf not in the corpus")
    return path


def test_rows_are_the_documents_objects_and_references_name_their_definition(qtbot, refs_file):
    doc = read(refs_file)
    session = Session(doc)
    model = DocumentTreeModel(session)
    rows = model_rows(model)
    assert [p for p, _ in rows] == [p for p, _ in doc.walk()]
    texts = dict(rows)
    assert texts[("0", "m0")] == "TriMesh 'trimesh3' — 4 points, 2 triangles, 0 edges"
    first_real = {}
    for path, node in doc.walk():
        if not isinstance(node, Ref):
            first_real.setdefault(id(node), path)
    refs = [(p, n) for p, n in doc.walk() if isinstance(n, Ref)]
    assert len(refs) == 5
    for path, ref in refs:
        definition = first_real[id(ref.target)]
        assert model.definition_path(path) == definition
        assert texts[path] == f"Reference → {ref.target.type_name} '{ref.target.label}' (defined at {format_path(definition)})"
        assert not model.hasChildren(model.index_of(path))  # never expanded through (cycles)
    assert model.definition_path(("0", "m0")) is None
    # a path through a reference (a pick in the 3D view) finds the Reference row
    assert model.path_of(model.index_of(("0", "m4", "m1", "r", "c0"))) == ("0", "m4", "m1")
    assert model.data(model.index_of(("0", "m0")), Qt.ItemDataRole.DecorationRole) is not None


@pytest.mark.parametrize("name", ["jorio_Nanosaur__Global_Models.3dmf", "jwwalker_Quesa__ndc-textured-background.3dmf",
                                  "jwwalker_Quesa__Quesa_Logo.3dmf"])
def test_corpus_files_show_every_object(qtbot, corpus_dir, name):
    if not (corpus_dir / name).exists():
        pytest.skip(f"{name} not in the corpus")
    doc = read(corpus_dir / name)
    model = DocumentTreeModel(Session(doc))
    rows = model_rows(model)
    assert [(p, doc.node_at(p).type_name) for p, _ in rows] == [(p, n.type_name) for p, n in doc.walk()]
    assert all(text.startswith(doc.node_at(p).type_name) for p, text in rows)


def test_insert_delete_and_set_field_update_only_their_rows(qtbot):
    session, model = fresh()
    events = []
    model.rowsInserted.connect(lambda parent, a, b: events.append(("ins", model.path_of(parent), a, b)))
    model.rowsRemoved.connect(lambda parent, a, b: events.append(("del", model.path_of(parent), a, b)))
    model.modelReset.connect(lambda: events.append("reset"))
    changed = []
    model.dataChanged.connect(lambda a, b, roles=(): changed.append(model.path_of(a)))
    model_rows(model)  # Qt has seen every row
    later = QPersistentModelIndex(model.index_of(("0", "m2", "m0")))  # the inner Triangle, after the insert point
    assert session.push(Insert(("0",), "members", 0, new("Cone")))
    assert events == [("ins", ("0",), 0, 0)]
    assert model.data(model.index_of(("0", "m0"))).startswith("Cone")
    assert later.isValid() and model.path_of(later) == ("0", "m3", "m0")  # kept, at its new path
    assert model.rowCount(model.index_of(("0",))) == 4
    events.clear()
    assert session.push(Delete(("0", "m1")))  # the Box
    assert events == [("del", ("0",), 1, 1)]
    assert later.isValid() and model.path_of(later) == ("0", "m2", "m0")
    changed.clear()
    assert "(5 0 0)" not in model.data(model.index_of(("0", "m0")))
    assert session.push(SetField(("0", "m0"), "origin", (5.0, 0.0, 0.0)))  # the Cone
    assert changed == [("0", "m0")]
    assert "(5 0 0)" in model.data(model.index_of(("0", "m0")))
    session.undo()
    session.undo()
    session.undo()
    assert first_difference(session.doc, read_bytes(SRC)) is None
    assert [p for p, _ in model_rows(model)] == [p for p, _ in session.doc.walk()]
    assert "reset" not in events
    session.set_document(read_bytes(SRC))
    assert "reset" in events


def drop(model, paths, parent_path, row=-1):
    """Drag ``paths`` onto ``parent_path`` as Qt does: ask canDropMimeData, then drop (also when refused,
    which a view never does, so dropMimeData's own refusal is tested too)."""
    data = model.mimeData([model.index_of(p) for p in paths])
    assert data.hasFormat(MIME_TYPE)
    parent = model.index_of(parent_path) if parent_path else QModelIndex()
    allowed = model.canDropMimeData(data, Qt.DropAction.MoveAction, row, 0, parent)
    done = model.dropMimeData(data, Qt.DropAction.MoveAction, row, 0, parent)
    assert allowed == done, "the view offers exactly the drops that then happen"
    return done


def test_drop_onto_a_group_moves_into_its_members_and_undo_restores(qtbot):
    session, model = fresh()
    model_rows(model)
    assert drop(model, [("1",)], ("0", "m2"))  # the top-level Triangle into the inner group
    assert len(session.doc.roots) == 1
    assert [m.type_name for m in session.doc.node_at(("0", "m2")).members] == ["Triangle", "Triangle"]
    assert session.selection.paths == (("0", "m2", "m1"),)  # the moved object stays selected
    assert [p for p, _ in model_rows(model)] == [p for p, _ in session.doc.walk()]
    assert session.undo_stack.count() == 1
    session.undo()
    assert first_difference(session.doc, read_bytes(SRC)) is None
    assert [p for p, _ in model_rows(model)] == [p for p, _ in session.doc.walk()]


def test_drop_between_rows_reorders_several_objects_as_one_step(qtbot):
    session, model = fresh()
    model_rows(model)
    # Box and inner group, dropped before the group's first member: order kept, one undo step
    assert drop(model, [("0", "m2"), ("0", "m0")], ("0",), row=0)
    assert [m.type_name for m in session.doc.roots[0].members] == ["Box", "DisplayGroup", "TriMesh"]
    assert drop(model, [("0", "m2")], (), row=0)  # the TriMesh to the top level, first
    assert [n.type_name for n in session.doc.roots] == ["TriMesh", "DisplayGroup", "Triangle"]
    assert [p for p, _ in model_rows(model)] == [p for p, _ in session.doc.walk()]
    assert session.undo_stack.count() == 2
    session.undo()
    session.undo()
    assert first_difference(session.doc, read_bytes(SRC)) is None


def test_drop_into_a_later_sibling_subtree_lands_in_the_right_place(qtbot):
    """A source before an ancestor of the destination shifts that ancestor's path when taken out."""
    inner = Node(CATALOGUE["DisplayGroup"])
    outer = Node(CATALOGUE["DisplayGroup"], members=[Node(CATALOGUE["DisplayGroup"]), inner])
    box = new("Box")
    session = Session(Document(roots=[box, new("Cone"), outer]))
    model = DocumentTreeModel(session)
    model_rows(model)
    assert drop(model, [("0",)], ("2", "m1"))
    assert [n.type_name for n in session.doc.roots] == ["Cone", "DisplayGroup"]
    assert inner.members == [box]
    assert session.selection.paths == (("1", "m1", "m0"),)
    assert session.undo_stack.count() == 1
    session.undo()
    assert session.doc.roots == [box, session.doc.roots[1], outer] and inner.members == []


def test_illegal_drops_are_refused_with_a_message(qtbot):
    session, model = fresh()
    model_rows(model)
    refused = []
    session.refused.connect(refused.append)
    before = session.undo_stack.count()
    for _ in range(2):  # hovering: the reason is shown once per place, not on every mouse move
        assert not model.canDropMimeData(model.mimeData([model.index_of(("1",))]), Qt.DropAction.MoveAction, -1, 0,
                                         model.index_of(("0", "m0", "c0")))
    assert len(refused) == 1
    assert not drop(model, [("1",)], ("0", "m0", "c0"))  # a Triangle into an AttributeSet's children
    reason = rules.refusal(session.doc, ("0", "m0", "c0"), "children", session.doc.node_at("1"))
    assert reason and reason in refused[-1]  # the rule book's own reason, in the status bar
    assert not drop(model, [("0",)], ("0", "m2"))  # a group into its own member
    assert "into itself" in refused[-1]
    lights = Session(Document(roots=[new("LightGroup", members=[new("PointLight")]), new("Box")]))
    light_model = DocumentTreeModel(lights)
    model_rows(light_model)
    assert not drop(light_model, [("1",)], ("0",))  # the rule book: a LightGroup takes lights only
    assert light_model.session.doc.roots[0].members[0].type_name == "PointLight" and len(lights.doc.roots) == 2
    assert session.undo_stack.count() == before
    assert first_difference(session.doc, read_bytes(SRC)) is None
    # mime data from another document is not accepted
    other = DocumentTreeModel(Session(read_bytes(SRC)))
    data = other.mimeData([other.index_of(("1",))])
    assert not model.canDropMimeData(data, Qt.DropAction.MoveAction, -1, 0, model.index_of(("0",)))
    assert not model.dropMimeData(data, Qt.DropAction.MoveAction, -1, 0, model.index_of(("0",)))


def test_visibility_column_is_view_only(qtbot):
    session, model = fresh()
    index = model.index_of(("0", "m0"), column=1)
    assert model.flags(index) & Qt.ItemFlag.ItemIsUserCheckable
    assert model.data(index, Qt.ItemDataRole.CheckStateRole) == Qt.CheckState.Checked
    assert model.setData(index, Qt.CheckState.Unchecked.value, Qt.ItemDataRole.CheckStateRole)
    assert session.hidden == {("0", "m0")}
    assert model.data(index, Qt.ItemDataRole.CheckStateRole) == Qt.CheckState.Unchecked
    child = model.index_of(("0", "m0", "c0"))
    assert model.data(child, Qt.ItemDataRole.ForegroundRole) is not None  # greyed: under a hidden object
    assert model.data(model.index_of(("1",)), Qt.ItemDataRole.ForegroundRole) is None
    assert session.undo_stack.count() == 0 and not session.modified
    model.setData(index, Qt.CheckState.Checked, Qt.ItemDataRole.CheckStateRole)
    assert session.hidden == set()


def big_doc(n=100_000, tail=True):
    box = new("Box")
    group = Node(CATALOGUE["DisplayGroup"])
    group.members = [Node(CATALOGUE["Box"], dict(box.fields)) for _ in range(n)]
    group.members[n - 1].label = "needle"
    return Document(roots=[group, new("Cone")] if tail else [group])


def test_long_lists_show_in_chunks_and_follow_edits(qtbot):
    session = Session(big_doc(2500))
    model = DocumentTreeModel(session)
    group = model.index_of(("0",))
    assert model.rowCount(group) == 3
    assert model.path_of(model.index(0, 0, group)) is None
    assert model.data(model.index(2, 0, group)) == "m2000 … m2499  (500 objects)"
    index = model.index_of(("0", "m2400"))
    assert model.path_of(index) == ("0", "m2400") and model.node_of(index) is session.doc.node_at(("0", "m2400"))
    assert model.index_of(("0", "m2400")).parent().parent() == group
    node = model.node_of(index)
    middle = QPersistentModelIndex(model.index_of(("0", "m1500")))
    removed = []
    model.rowsRemoved.connect(lambda parent, a, b: removed.append((a, b)))
    assert session.push(Insert(("0",), "members", 0, new("Cone")))  # every chunk slides by one object
    assert middle.isValid() and model.path_of(middle) == ("0", "m1501")  # one row out, one in, per chunk
    assert (999, 999) in removed and not any(b - a > 10 for a, b in removed)
    session.undo()
    assert middle.isValid() and model.path_of(middle) == ("0", "m1500")
    assert session.push(Insert(("0",), "members", 0, [new("Cone") for _ in range(600)]))
    assert model.rowCount(group) == 4
    assert model.node_of(model.index_of(("0", "m3000"))) is node
    assert [p for p, _ in model_rows(model)] == [p for p, _ in session.doc.walk()]
    # a drop between the rows of a chunk lands in the group at that position
    bucket = model.index(1, 0, group)
    target = model.drop_target(bucket, 5)
    assert target == (("0",), CHUNK + 5)
    session.undo()
    assert model.rowCount(group) == 3
    assert [p for p, _ in model_rows(model)] == [p for p, _ in session.doc.walk()]


def test_100k_objects_model_and_search_are_lazy(qtbot):
    t0 = time.perf_counter()
    doc = big_doc()
    t1 = time.perf_counter()
    session = Session(doc)
    model = DocumentTreeModel(session)
    group = model.index_of(("0",))
    rows = model.rowCount(group)
    t2 = time.perf_counter()
    deep = model.index_of(("0", "m99999"))
    t3 = time.perf_counter()
    flat = FlatIndex(doc)
    t4 = time.perf_counter()
    assert flat.search("needle") == [100_000]  # the first search makes the type tables
    t5 = time.perf_counter()
    hits = flat.search("NEEDLE")
    assert len(flat.search("box")) == 100_000
    t6 = time.perf_counter()
    print(f"\n100k: build doc {1e3 * (t1 - t0):.0f} ms, model + group rows {1e3 * (t2 - t1):.1f} ms, "
          f"index of m99999 {1e3 * (t3 - t2):.2f} ms, flat index {1e3 * (t4 - t3):.0f} ms, "
          f"first search {1e3 * (t5 - t4):.1f} ms, two more {1e3 * (t6 - t5):.1f} ms")
    assert rows == 100 and model.rowCount() == 2
    assert model.data(deep) == "Box 'needle' — (1 0 0) (0 1 0) (0 0 1) (0 0 0)"
    assert [flat.path(i) for i in hits] == [("0", "m99999")]
    assert len(flat) == 100_002 and flat.path(len(flat) - 1) == ("1",)
    assert len(model._entries) < 10  # nothing made per object
    assert session.push(Move(("0", "m99999"), (), "roots", 0))
    assert model.rowCount() == 3 and model.data(model.index(0, 0)).startswith("Box 'needle'")
    assert model.rowCount(model.index_of(("1",))) == 100

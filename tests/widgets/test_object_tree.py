"""ObjectTree widget: what a user sees and does in the tree panel (real widgets under Xvfb)."""
from __future__ import annotations

import time

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")

from PySide6.QtCore import QMimeData, QPoint, QPointF, Qt  # noqa: E402
from PySide6.QtGui import QAction, QDragEnterEvent, QDragMoveEvent, QDropEvent  # noqa: E402
from PySide6.QtWidgets import QApplication, QStyle, QStyleOptionViewItem  # noqa: E402

from threedmf.editor.session import Session  # noqa: E402
from threedmf.io import read_bytes  # noqa: E402
from threedmf.io.files import read  # noqa: E402
from threedmf.model.catalogue_data import CATALOGUE  # noqa: E402
from threedmf.model.commands import Insert  # noqa: E402
from threedmf.model.compare import first_difference  # noqa: E402
from threedmf.model.document import Document  # noqa: E402
from threedmf.model.node import Node, new  # noqa: E402
from threedmf.widgets.object_tree import ObjectTree  # noqa: E402
from threedmf.widgets.tree_model import MIME_TYPE  # noqa: E402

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


def make_tree(qtbot, doc) -> tuple[Session, ObjectTree]:
    session = Session(doc)
    tree = ObjectTree(session)
    qtbot.addWidget(tree)
    tree.resize(520, 700)
    tree.show()
    qtbot.waitExposed(tree)
    return session, tree


def visible_texts(tree) -> list[str]:
    """Row texts as drawn, top to bottom, over what is expanded."""
    out, index = [], tree.view.indexAt(QPoint(5, 5))
    while index.isValid():
        out.append(index.data())
        index = tree.view.indexBelow(index)
    return out


def click_row(qtbot, tree, path, modifier=Qt.KeyboardModifier.NoModifier):
    index = tree.reveal(path)
    rect = tree.view.visualRect(index)
    qtbot.mouseClick(tree.view.viewport(), Qt.MouseButton.LeftButton, modifier, rect.center())


def simulate_drop(tree, mime, path) -> None:
    """Drag enter, move and drop at the middle of ``path``'s row, as a drag from elsewhere delivers them."""
    pos = tree.view.visualRect(tree.index_of(path)).center()
    viewport = tree.view.viewport()
    args = (Qt.DropAction.MoveAction, mime, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(viewport, QDragEnterEvent(pos, *args))
    QApplication.sendEvent(viewport, QDragMoveEvent(pos, *args))
    QApplication.sendEvent(viewport, QDropEvent(QPointF(pos), *args))


@pytest.fixture
def refs_doc(corpus_dir):
    path = corpus_dir / "jwwalker_Quesa__references.3dmf"
    if not path.exists():
        pytest.skip("references.3dmf not in the corpus")
    return read(path)


def test_tree_shows_the_corpus_file_and_selection_goes_to_the_session(qtbot, refs_doc):
    session, tree = make_tree(qtbot, refs_doc)
    assert tree.objectName() == "objectTree"
    texts = visible_texts(tree)
    assert len(texts) == 1 and texts[0].startswith("DisplayGroup 'displaygroup2' — ")  # named, with its counts
    tree.view.expandAll()
    assert visible_texts(tree) == [tree.model.data(tree.index_of(p)) for p, _ in refs_doc.walk()]
    click_row(qtbot, tree, ("0", "m2"))
    assert session.selection.paths == (("0", "m2"),)
    click_row(qtbot, tree, ("0", "m4", "m1"), Qt.KeyboardModifier.ControlModifier)
    assert session.selection.paths == (("0", "m2"), ("0", "m4", "m1"))
    assert session.selection.current == ("0", "m4", "m1")
    assert tree.selected_paths() == [("0", "m2"), ("0", "m4", "m1")]


def test_session_selection_is_shown_and_revealed_without_expanding_the_object(qtbot, refs_doc):
    session, tree = make_tree(qtbot, refs_doc)
    deep = ("0", "m1", "c1", "c0")  # a TextureShader inside an AttributeSet inside a TriMesh
    selections = []
    session.selection_changed.connect(lambda a, r: selections.append((a, r)))
    session.select([deep])
    assert len(selections) == 1  # showing it in the tree did not echo a second change
    index = tree.index_of(deep)
    assert tree.view.selectionModel().isSelected(index)
    assert tree.view.isExpanded(tree.index_of(("0", "m1", "c1")))
    assert not tree.view.isExpanded(index)  # its own subtree stays closed
    assert tree.view.viewport().rect().intersects(tree.view.visualRect(index))
    assert tree.selected_paths() == [deep]
    session.select([])
    assert not tree.view.selectionModel().hasSelection()


def test_reference_rows_jump_to_their_definition_on_double_click(qtbot, refs_doc):
    session, tree = make_tree(qtbot, refs_doc)
    index = tree.reveal(("0", "m5", "m1"))
    assert index.data() == "Reference → DisplayGroup 'displaygroup10' (defined at 0/m2)"
    rect = tree.view.visualRect(index)
    qtbot.mouseClick(tree.view.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert session.selection.paths == (("0", "m5", "m1"),)
    qtbot.mouseDClick(tree.view.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert session.selection.paths == (("0", "m2"),)
    assert tree.view.selectionModel().isSelected(tree.index_of(("0", "m2")))


def test_filter_lists_matches_by_type_and_label(qtbot, refs_doc):
    session, tree = make_tree(qtbot, refs_doc)
    qtbot.keyClicks(tree.filter_edit, "trimesh1")
    qtbot.waitUntil(lambda: tree.filtering, timeout=2000)
    model = tree.results_model
    shown = [model.path_at(r) for r in range(model.rowCount())]
    assert shown == [("0", "m2", "m1"), ("0", "m3")]  # labels trimesh11 and trimesh12
    tree.apply_filter("translate")
    assert [model.path_at(r) for r in range(model.rowCount())] == [("0", "m4", "m0"), ("0", "m5", "m0")]
    tree.results.selectRow(1)
    assert session.selection.paths == (("0", "m5", "m0"),)
    tree.apply_filter("")
    assert not tree.filtering and tree.view.isVisible()
    assert tree.view.selectionModel().isSelected(tree.index_of(("0", "m5", "m0")))  # selection carried over
    # typing in the tree goes to the filter
    tree.view.setFocus()
    qtbot.keyClicks(tree.view, "Ref")
    assert tree.filter_edit.text() == "Ref" and tree.focusWidget() is tree.filter_edit
    qtbot.waitUntil(lambda: tree.filtering and model.rowCount() == 5, timeout=2000)
    qtbot.keyClick(tree.filter_edit, Qt.Key.Key_Escape)
    assert tree.filter_edit.text() == "" and not tree.filtering


def test_visibility_check_box_hides_in_the_view_only(qtbot, refs_doc):
    session, tree = make_tree(qtbot, refs_doc)
    tree.view.expand(tree.index_of(("0",)))
    index = tree.index_of(("0", "m3"), column=1)
    option = QStyleOptionViewItem()
    tree.view.initViewItemOption(option)
    option.rect = tree.view.visualRect(index)
    option.features |= QStyleOptionViewItem.ViewItemFeature.HasCheckIndicator
    box = tree.view.style().subElementRect(QStyle.SubElement.SE_ItemViewItemCheckIndicator, option, tree.view)
    signals = []
    session.visibility_changed.connect(lambda: signals.append(1))
    qtbot.mouseClick(tree.view.viewport(), Qt.MouseButton.LeftButton, pos=box.center())
    assert session.hidden == {("0", "m3")} and signals == [1]
    assert index.data(Qt.ItemDataRole.CheckStateRole) == Qt.CheckState.Unchecked
    assert not session.modified and session.undo_stack.count() == 0
    qtbot.mouseClick(tree.view.viewport(), Qt.MouseButton.LeftButton, pos=box.center())
    assert session.hidden == set()


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # QDragMoveEvent's constructor
def test_dropping_rows_on_a_group_moves_them_and_undo_restores(qtbot):
    session, tree = make_tree(qtbot, read_bytes(SRC))
    tree.view.expandAll()
    mime = tree.model.mimeData([tree.index_of(("1",))])
    assert mime.hasFormat(MIME_TYPE)
    simulate_drop(tree, mime, ("0", "m2"))
    assert len(session.doc.roots) == 1
    assert [m.type_name for m in session.doc.node_at(("0", "m2")).members] == ["Triangle", "Triangle"]
    assert session.selection.paths == (("0", "m2", "m1"),)
    assert tree.view.selectionModel().isSelected(tree.index_of(("0", "m2", "m1")))
    session.undo()
    assert first_difference(session.doc, read_bytes(SRC)) is None
    assert tree.model.rowCount() == 2


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_an_illegal_drop_is_refused_with_a_message(qtbot):
    session, tree = make_tree(qtbot, read_bytes(SRC))
    tree.view.expandAll()
    messages = []
    session.refused.connect(messages.append)
    mime = tree.model.mimeData([tree.index_of(("1",))])
    simulate_drop(tree, mime, ("0", "m0", "c0"))  # onto an AttributeSet
    assert messages and "cannot be a child" in messages[0]
    assert first_difference(session.doc, read_bytes(SRC)) is None
    foreign = QMimeData()
    foreign.setText("not ours")
    assert not tree.model.canDropMimeData(foreign, Qt.DropAction.MoveAction, -1, 0, tree.index_of(("0",)))


def test_edits_elsewhere_update_the_rows(qtbot):
    session, tree = make_tree(qtbot, read_bytes(SRC))
    tree.view.expand(tree.index_of(("0",)))
    tree.view.expand(tree.index_of(("0", "m2")))
    assert session.push(Insert(("0",), "members", 0, new("Cone")))
    assert visible_texts(tree)[0].startswith("DisplayGroup — Cone ×1")  # the group's text follows the edit
    assert visible_texts(tree)[1] == tree.model.data(tree.index_of(("0", "m0")))
    assert visible_texts(tree)[1].startswith("Cone")
    assert tree.view.isExpanded(tree.index_of(("0", "m3")))  # the inner group kept its expansion
    session.undo()
    assert not visible_texts(tree)[1].startswith("Cone")


def test_context_menu_offers_the_windows_actions(qtbot):
    session, tree = make_tree(qtbot, read_bytes(SRC))
    assert tree.context_menu().isEmpty()
    delete, copy = QAction("Delete", tree), QAction("Copy", tree)
    tree.set_context_actions([copy, None, delete])
    menu = tree.context_menu()
    assert [a.text() for a in menu.actions() if not a.isSeparator()] == ["Copy", "Delete"]
    assert sum(a.isSeparator() for a in menu.actions()) == 1


def test_100k_member_group_expands_reveals_and_filters_quickly(qtbot):
    box = new("Box")
    group = Node(CATALOGUE["DisplayGroup"])
    group.members = [Node(CATALOGUE["Box"], dict(box.fields)) for _ in range(100_000)]
    group.members[77_777].label = "needle"
    t0 = time.perf_counter()
    session, tree = make_tree(qtbot, Document(roots=[group, new("Cone")]))
    t1 = time.perf_counter()
    tree.view.expand(tree.index_of(("0",)))
    QApplication.processEvents()
    t2 = time.perf_counter()
    session.select([("0", "m77777")])
    QApplication.processEvents()
    t3 = time.perf_counter()
    tree.apply_filter("needle")
    QApplication.processEvents()
    t4 = time.perf_counter()
    tree.apply_filter("box")
    QApplication.processEvents()
    t5 = time.perf_counter()
    print(f"\n100k tree: widget {1e3 * (t1 - t0):.0f} ms, expand group {1e3 * (t2 - t1):.0f} ms, "
          f"select + reveal m77777 {1e3 * (t3 - t2):.0f} ms, filter (first, indexes) {1e3 * (t4 - t3):.0f} ms, "
          f"filter 100k matches {1e3 * (t5 - t4):.0f} ms")
    index = tree.index_of(("0", "m77777"))
    assert index.data() == "Box 'needle' — (1 0 0) (0 1 0) (0 0 1) (0 0 0)"
    assert tree.results_model.rowCount() == 100_000
    tree.apply_filter("")
    assert tree.view.selectionModel().isSelected(index)
    assert tree.view.viewport().rect().intersects(tree.view.visualRect(index))

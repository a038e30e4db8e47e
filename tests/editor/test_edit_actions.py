"""Add, delete, duplicate, wrap and move through the real QActions, each one undo step."""
from __future__ import annotations

import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")

from threedmf.editor.edit_actions import EditActions
from threedmf.editor.session import Session
from threedmf.model import new
from threedmf.model.document import Document

pytestmark = pytest.mark.gui


def scene() -> Document:
    group = new("DisplayGroup", members=[new("Translate"), new("Box"), new("Cone")])
    return Document(roots=[new("ViewHints"), group, new("Torus")])


@pytest.fixture
def edit(qtbot):
    from PySide6.QtWidgets import QWidget

    host = QWidget()
    qtbot.addWidget(host)
    actions = EditActions(Session(scene()), host)
    actions.host = host
    actions.refusals = []
    actions.session.refused.connect(actions.refusals.append)
    return actions


def types(nodes) -> list[str]:
    return [n.type_name for n in nodes]


def test_actions_follow_the_selection(edit):
    assert not edit.actions["delete"].isEnabled()
    edit.session.select([("2",)])
    assert edit.actions["delete"].isEnabled() and edit.actions["duplicate"].isEnabled()


def test_standard_shortcuts(edit):
    from PySide6.QtGui import QKeySequence

    for name, key in (("copy", QKeySequence.StandardKey.Copy), ("paste", QKeySequence.StandardKey.Paste),
                      ("cut", QKeySequence.StandardKey.Cut), ("delete", QKeySequence.StandardKey.Delete)):
        assert edit.actions[name].shortcut() == QKeySequence(key), name


def test_add_menu_lists_catalogue_types_by_category(edit, qtbot):
    edit.session.select([("1",)])
    edit.add_menu.aboutToShow.emit()
    subs = [a.text() for a in edit.add_menu.actions()]
    assert subs == ["Add Member", "Add Child", "Add After"]
    member_menu = edit.add_menu.actions()[0].menu()
    categories = [a.text() for a in member_menu.actions()]
    assert categories[0] == "Geometry" and "Light" not in categories
    geometry = member_menu.actions()[0].menu()
    box = next(a for a in geometry.actions() if a.text() == "Box")
    box.trigger()
    group = edit.session.doc.node_at(("1",))
    assert types(group.members) == ["Translate", "Box", "Cone", "Box"]
    assert edit.session.selection.paths == (("1", "m3"),)
    assert edit.session.undo_stack.undoText() == "Add Box"
    edit.session.undo()
    assert len(group.members) == 3


def test_add_refuses_a_type_the_place_does_not_allow(edit):
    edit.session.select([("1", "m1")])  # a Box: children are attribute sets and elements, siblings drawables
    assert not edit.add("LightData")
    assert edit.refusals and edit.refusals[-1].startswith("a LightData cannot be a child of a Box (allowed:")
    assert edit.add("AttributeSet", "child")
    assert types(edit.session.doc.node_at(("1", "m1")).children) == ["AttributeSet"]


def test_delete_several_is_one_step(edit):
    session = edit.session
    session.select([("1", "m0"), ("1", "m2"), ("2",)])
    edit.actions["delete"].trigger()
    assert types(session.doc.roots) == ["ViewHints", "DisplayGroup"]
    assert types(session.doc.node_at(("1",)).members) == ["Box"]
    assert session.undo_stack.count() == 1
    session.undo()
    assert types(session.doc.roots) == ["ViewHints", "DisplayGroup", "Torus"]
    assert types(session.doc.node_at(("1",)).members) == ["Translate", "Box", "Cone"]


def test_duplicate_selects_the_copies(edit):
    session = edit.session
    session.select([("1", "m1"), ("1", "m2")])
    edit.actions["duplicate"].trigger()
    members = session.doc.node_at(("1",)).members
    assert types(members) == ["Translate", "Box", "Box", "Cone", "Cone"]
    assert members[1] is not members[2]
    assert set(session.selection.paths) == {("1", "m2"), ("1", "m4")}
    assert session.undo_stack.count() == 1
    session.undo()
    assert types(session.doc.node_at(("1",)).members) == ["Translate", "Box", "Cone"]


def test_wrap_in_group_and_in_container(edit):
    session = edit.session
    session.select([("1", "m1"), ("1", "m2")])
    edit.actions["wrap_group"].trigger()
    group = session.doc.node_at(("1",))
    assert types(group.members) == ["Translate", "DisplayGroup"]
    assert types(group.members[1].members) == ["Box", "Cone"]
    assert session.selection.paths == (("1", "m1"),)
    session.undo()
    assert types(group.members) == ["Translate", "Box", "Cone"]
    # a container: an AttributeSet on a Box goes under a new FaceAttributeSetList
    session.select([("1", "m1")])
    assert edit.add("AttributeSet", "child")
    edit.wrap_menu.aboutToShow.emit()
    entry = next(a for a in edit.wrap_menu.actions() if a.text() == "Container of FaceAttributeSetList")
    entry.trigger()
    box = session.doc.node_at(("1", "m1"))
    assert types(box.children) == ["FaceAttributeSetList"] and types(box.children[0].children) == ["AttributeSet"]


def test_wrap_refuses_objects_that_are_not_consecutive(edit):
    edit.session.select([("0",), ("2",)])
    assert not edit.wrap()
    assert "consecutive" in edit.refusals[-1]


def test_move_up_and_down(edit):
    session = edit.session
    session.select([("1", "m2")])
    edit.actions["move_up"].trigger()
    assert types(session.doc.node_at(("1",)).members) == ["Translate", "Cone", "Box"]
    assert session.selection.paths == (("1", "m1"),)
    edit.actions["move_up"].trigger()
    edit.actions["move_up"].trigger()  # already at the top: refused, nothing pushed
    assert types(session.doc.node_at(("1",)).members) == ["Cone", "Translate", "Box"]
    assert "top" in edit.refusals[-1]
    assert session.undo_stack.count() == 2
    session.select([("0",), ("1",)])
    edit.actions["move_down"].trigger()
    assert types(session.doc.roots) == ["Torus", "ViewHints", "DisplayGroup"]
    assert session.undo_stack.count() == 3
    session.undo()
    assert types(session.doc.roots) == ["ViewHints", "DisplayGroup", "Torus"]


def test_context_actions_include_the_submenus(edit):
    texts = [a.text() for a in edit.context_actions() if not a.isSeparator()]
    assert "&Add" in texts and "&Delete" in texts and "Wrap &In" in texts


def test_menus_offer_what_the_rule_book_accepts(edit):
    from threedmf.model import CATALOGUE, insertion, rules

    doc = edit.session.doc
    for selected in (None, ("0",), ("1",), ("1", "m1"), ("2",)):
        edit.session.select([selected] if selected else [])
        for target in edit.targets():
            offered = {t.name for t in target.types}
            accepted = {t.name for t in CATALOGUE if insertion.creatable(t)
                        and rules.refusal(doc, target.parent, target.slot, new(t.name)) is None}
            assert offered == accepted, (selected, target.kind)


def test_paste_and_wrap_refusals_carry_the_rule_books_reason(edit):
    session = edit.session
    session.doc.roots.append(new("LightGroup"))
    session.select([("3",)])  # a LightGroup: pasted objects go in as members
    before = [types(n.members or []) for n in session.doc.roots]
    assert not edit.paste("3DMetafile ( 1 6 Normal toc> )\nBox ( )\n")
    assert "a Box cannot be a member of a LightGroup (it takes lights only)" in edit.refusals[-1]
    assert [types(n.members or []) for n in session.doc.roots] == before and session.undo_stack.count() == 0
    assert edit.paste("3DMetafile ( 1 6 Normal toc> )\nPointLight ( 0 0 0 None False )\n")
    assert types(session.doc.node_at(("3",)).members) == ["PointLight"]
    session.select([("1", "m1")])
    assert not edit.wrap("LightGroup")
    assert "a Box cannot be a member of a LightGroup" in edit.refusals[-1]

"""Where objects may be added, pasted and wrapped: driven by the catalogue's rule book, agreeing with the commands."""
from __future__ import annotations

import pytest
from threedmf.io import read
from threedmf.model import CATALOGUE, Node, new
from threedmf.model.commands import CommandError, History, Insert
from threedmf.model.document import Document
from threedmf.model.insertion import (
    GROUP_MEMBERS,
    accepts,
    allowed_children,
    allowed_members,
    by_category,
    insertion_targets,
    paste_target,
    sibling_run,
    top_level_types,
    wrapper_types,
)

from tests.conftest import REPO_ROOT

SAMPLE = REPO_ROOT / "editor" / "samples" / "sample.3dmf"


def names(types) -> set[str]:
    return {t.name for t in types}


def test_every_offered_child_and_member_is_accepted_by_insert():
    for parent_type in CATALOGUE:
        parent = Node(parent_type)
        for slot, offered in (("children", allowed_children(parent)), ("members", allowed_members(parent))):
            for t in offered:
                doc = Document(roots=[Node(parent_type)])
                History(doc).push(Insert(("0",), slot, 0, new(t.name)))  # raises CommandError if the two disagree
    for t in top_level_types():
        History(Document()).push(Insert((), "roots", 0, new(t.name)))


def test_group_members_table_derives_from_the_catalogue():
    assert GROUP_MEMBERS["Group"] is None
    assert GROUP_MEMBERS["LightGroup"] == frozenset({"light"})
    assert GROUP_MEMBERS["InfoGroup"] == frozenset({"string"})
    assert set(GROUP_MEMBERS) == {t.name for t in CATALOGUE if t.category == "group"}
    assert all(GROUP_MEMBERS[t.name] == frozenset(t.members) for t in CATALOGUE if t.category == "group" and t.name != "Group")


def test_children_come_from_the_catalogue_tables():
    box = new("Box")
    assert {"AttributeSet", "FaceAttributeSetList", "Apple Computer, Inc.:NameElement"} <= names(allowed_children(box))
    assert "Caps" not in names(allowed_children(box))
    assert "Caps" in names(allowed_children(new("Cylinder")))
    assert "LightData" in names(allowed_children(new("PointLight")))
    assert "DiffuseColor" in names(allowed_children(new("AttributeSet")))
    assert "Reference" not in names(allowed_children(new("AttributeArray")))  # a reference needs a target


def test_group_kinds_decide_members():
    display = names(allowed_members(new("DisplayGroup")))
    assert {"Box", "Translate", "AttributeSet", "DisplayGroup", "TextureShader"} <= display
    assert not {"AmbientLight", "LightData", "DiffuseColor", "CameraPlacement"} & display
    assert names(allowed_members(new("LightGroup"))) == {"AmbientLight", "DirectionalLight", "PointLight", "SpotLight"}
    assert "CString" in names(allowed_members(new("InfoGroup")))
    assert "ViewHints" in names(allowed_members(new("Group")))
    assert allowed_members(new("Box")) == ()


def test_top_level_excludes_objects_that_only_live_inside_others():
    top = names(top_level_types())
    assert {"ViewHints", "Box", "DisplayGroup", "AttributeSet", "PointLight"} <= top
    assert not {"LightData", "Caps", "ImageDimensions", "ShaderTransform", "DiffuseColor", "TopCapAttributeSet",
                "Container", "Reference", "CompressedPixmapTexture"} & top


def test_targets_for_a_selected_group_and_nothing_selected():
    doc = read(SAMPLE)
    group = ("1",)
    kinds = [t.kind for t in insertion_targets(doc, group)]
    assert kinds == ["member", "child", "after"]
    member = insertion_targets(doc, group)[0]
    assert (member.parent, member.slot, member.index) == (group, "members", len(doc.node_at(group).members))
    top = insertion_targets(doc, None)
    assert [(t.slot, t.index) for t in top] == [("roots", len(doc.roots))]
    insert = Insert(member.parent, member.slot, member.index, new("Box"))
    insert.do(doc)  # the place is real
    assert doc.node_at(group + (f"m{member.index}",)).type_name == "Box"


def test_categories_for_menus_are_ordered():
    cats = list(by_category(allowed_members(new("DisplayGroup"))))
    assert cats[0] == "geometry" and "style" in cats


def test_paste_target():
    doc = read(SAMPLE)
    assert paste_target(doc, None) == ((), "roots", len(doc.roots))
    assert paste_target(doc, ("1",)) == (("1",), "members", len(doc.node_at(("1",)).members))
    assert paste_target(doc, ("1", "m2")) == (("1",), "members", 3)
    assert paste_target(doc, ("0", "c1")) == (("0",), "children", 2)


def test_sibling_runs():
    assert sibling_run([("1", "m3"), ("1", "m2")]) == (("1", "m2"), 2)
    assert sibling_run([("1", "m3"), ("1", "m5")]) is None
    assert sibling_run([("1", "m3"), ("0", "c1")]) is None
    assert sibling_run([("4",)]) == (("4",), 1)


def test_wrappers_must_fit_both_the_place_and_the_objects():
    doc = Document(roots=[new("Box"), new("Translate")])
    groups, containers = wrapper_types(doc, [("0",), ("1",)])
    assert {"DisplayGroup", "Group", "OrderedDisplayGroup"} <= names(groups)
    assert "LightGroup" not in names(groups) and containers == []
    box = new("Box", children=[new("AttributeSet")])
    doc = Document(roots=[box])
    groups, containers = wrapper_types(doc, [("0", "c0")])
    assert groups == []  # a group cannot be a child of a Box
    assert "FaceAttributeSetList" in names(containers)
    assert wrapper_types(doc, [("0",), ("0", "c0")]) == ([], [])


def test_insert_refuses_what_is_not_offered_with_the_reason():
    doc = Document(roots=[new("Box")])
    assert not accepts(doc, ("0",), "children", new("LightData"))
    with pytest.raises(CommandError, match="a LightData cannot be a child of a Box"):
        History(doc).push(Insert(("0",), "children", 0, new("LightData")))
    assert "LightData" not in names(allowed_children(new("Box")))
    assert doc.roots[0].children == []

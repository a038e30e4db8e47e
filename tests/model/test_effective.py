"""Effective attributes: value and source at an object agree with what scene evaluation draws."""
from __future__ import annotations

import pytest

from threedmf.io import read_bytes
from threedmf.model.commands import History
from threedmf.model.effective import DEFAULT, HERE, INHERITED, effective_attribute, effective_attributes, override, revert
from threedmf.model.scene import evaluate

HEADER = "3DMetafile ( 1 6 Normal toc> )\n"
TRI = "Triangle ( 0 0 0  1 0 0  0 1 0 )"


def doc_of(body: str):
    return read_bytes((HEADER + body).encode())


def diffuse(doc, path):
    return effective_attribute(doc, tuple(path.split("/")), "DiffuseColor")


def drawn_diffuse(doc, path):
    return next(i for i in evaluate(doc).items if i.path == tuple(path.split("/"))).material.diffuse


def test_default_when_nothing_sets_it():
    doc = doc_of(TRI)
    a = diffuse(doc, "0")
    assert a.source == DEFAULT and a.value == (1.0, 1.0, 1.0) and a.source_path is None
    spec = effective_attribute(doc, ("0",), "SpecularControl")
    assert spec.source == DEFAULT and spec.value == 4.0
    names = [x.type_name for x in effective_attributes(doc, ("0",))]
    assert "DiffuseColor" in names and "TextureShader" in names and "Quesa:EmissiveColor" in names


def test_set_here_in_the_objects_own_set():
    doc = doc_of(f"Container ( {TRI} Container ( AttributeSet ( ) SpecularColor ( 1 0 1 ) DiffuseColor ( 0 1 1 ) ) )")
    a = diffuse(doc, "0")
    assert a.source == HERE and a.value == (0.0, 1.0, 1.0)
    assert a.source_path == ("0", "c0", "c1") and a.set_path == ("0", "c0")
    assert doc.node_at(a.source_path).type_name == "DiffuseColor"


def test_top_level_set_applies_to_later_objects_only():
    doc = doc_of(f"{TRI} Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) {TRI}")
    assert diffuse(doc, "0").source == DEFAULT
    later = diffuse(doc, "2")
    assert later.source == INHERITED and later.value == (1.0, 0.0, 0.0) and later.source_path == ("1", "c0")
    assert drawn_diffuse(doc, "2") == later.value


def test_own_set_overrides_inherited_and_later_sets_win():
    doc = doc_of(f"""Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) )
        Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) )
        {TRI}
        Container ( {TRI} Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) )""")
    mid = diffuse(doc, "2")
    assert mid.source == INHERITED and mid.value == (0.0, 1.0, 0.0) and mid.source_path == ("1", "c0")
    own = diffuse(doc, "3")
    assert own.source == HERE and own.value == (0.0, 0.0, 1.0)
    assert drawn_diffuse(doc, "3") == own.value


def test_groups_scope_their_sets_unless_inline():
    doc = doc_of(f"""BeginGroup ( DisplayGroup ( ) )
          Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) )
          {TRI}
        EndGroup ( )
        {TRI}
        BeginGroup ( DisplayGroup ( ) DisplayGroupState ( Inline ) )
          Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) )
        EndGroup ( )
        {TRI}""")
    inside = diffuse(doc, "0/m1")
    assert inside.source == INHERITED and inside.source_path == ("0", "m0", "c0") and inside.value == (1.0, 0.0, 0.0)
    assert diffuse(doc, "1").source == DEFAULT, "a group's set does not leak out"
    after_inline = diffuse(doc, "3")
    assert after_inline.source == INHERITED and after_inline.source_path == ("2", "m0", "c0")
    assert drawn_diffuse(doc, "3") == after_inline.value == (0.0, 1.0, 0.0)


def test_nested_groups_and_a_group_itself():
    doc = doc_of(f"""Container ( AttributeSet ( ) AmbientCoefficient ( 0.5 ) )
        BeginGroup ( DisplayGroup ( ) )
          Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) )
          BeginGroup ( DisplayGroup ( ) ) {TRI} EndGroup ( )
        EndGroup ( )""")
    deep = effective_attributes(doc, ("1", "m1", "m0"))
    by = {a.type_name: a for a in deep}
    assert by["DiffuseColor"].source_path == ("1", "m0", "c0")
    assert by["AmbientCoefficient"].source == INHERITED and by["AmbientCoefficient"].value == 0.5
    assert by["AmbientCoefficient"].source_path == ("0", "c0")
    group = {a.type_name: a for a in effective_attributes(doc, ("1", "m1"))}
    assert group["DiffuseColor"].source == INHERITED, "what the inner group inherits"


def test_shared_set_through_a_reference_is_here_but_shared():
    doc = doc_of("""shared: Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) )
        Container ( Triangle ( 0 0 0 1 0 0 0 1 0 ) Reference ( 1 ) )
        toc: TableOfContents ( x> 2 -1 1 16 1  1 shared> AttributeSet )""")
    a = diffuse(doc, "1")
    assert a.source == HERE and a.shared and a.source_path == ("1", "c0", "r", "c0")
    history = History(doc)
    history.push(override(doc, ("1",), "DiffuseColor"))  # a set of its own, after the shared one
    own = diffuse(doc, "1")
    assert own.source == HERE and not own.shared and own.set_path == ("1", "c1")
    assert drawn_diffuse(doc, "1") == (1.0, 0.0, 0.0)


def test_referenced_geometry_instance_inherits_at_its_place():
    doc = doc_of("""shared: Triangle ( 0 0 0 1 0 0 0 1 0 )
        Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) )
        Reference ( 1 )
        toc: TableOfContents ( x> 2 -1 1 16 1  1 shared> Triangle )""")
    assert diffuse(doc, "0").source == DEFAULT
    inst = diffuse(doc, "2")
    assert inst.source == INHERITED and inst.value == (0.0, 0.0, 1.0)
    assert diffuse(doc, "2/r").value == (0.0, 0.0, 1.0)


def test_group_level_texture_shader_and_highlight_style():
    doc = doc_of(f"""TextureShader ( )
        {TRI}
        Container ( HighlightStyle ( ) Container ( AttributeSet ( ) DiffuseColor ( 1 1 0 ) ) )
        Container ( {TRI} Container ( AttributeSet ( ) HighlightState ( True ) DiffuseColor ( 0 0 1 ) ) )""")
    shader = effective_attribute(doc, ("1",), "TextureShader")
    assert shader.source == INHERITED and shader.source_path == ("0",)
    lit = diffuse(doc, "3")
    assert lit.value == (1.0, 1.0, 0.0) and lit.source == INHERITED and lit.set_path == ("2",)
    assert drawn_diffuse(doc, "3") == lit.value
    assert effective_attribute(doc, ("3",), "HighlightState").source == HERE


def test_override_creates_the_set_and_revert_removes_it():
    doc = doc_of(f"Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) {TRI}")
    history = History(doc)
    history.push(override(doc, ("1",), "DiffuseColor"))
    a = diffuse(doc, "1")
    assert a.source == HERE and a.value == (1.0, 0.0, 0.0) and a.set_path == ("1", "c0")
    history.push(override(doc, ("1",), "SpecularControl"))  # into the same set, with the default value
    spec = effective_attribute(doc, ("1",), "SpecularControl")
    assert spec.source == HERE and spec.value == 4.0 and spec.set_path == ("1", "c0")
    history.push(revert(doc, ("1",), "DiffuseColor"))
    assert diffuse(doc, "1").source == INHERITED and len(doc.node_at("1/c0").children) == 1
    history.push(revert(doc, ("1",), "SpecularControl"))
    assert doc.node_at("1").children == [], "a set left empty goes too"
    for _ in range(4):
        history.undo()
    assert doc.node_at("1").children == [] and diffuse(doc, "1").source == INHERITED
    with pytest.raises(ValueError):
        revert(doc, ("1",), "DiffuseColor")


def test_override_of_non_geometry_is_refused():
    doc = doc_of("BeginGroup ( DisplayGroup ( ) ) EndGroup ( )")
    with pytest.raises(ValueError):
        override(doc, ("0",), "DiffuseColor")


def test_an_object_in_a_group_that_is_not_drawn_is_answered_as_if_it_were():
    doc = doc_of(f"""Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) )
        BeginGroup ( DisplayGroup ( ) DisplayGroupState ( DoNotDraw | Inline ) )
          Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) ) {TRI}
        EndGroup ( )
        BeginGroup ( IOProxyDisplayGroup ( ) ) {TRI} Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) {TRI} EndGroup ( )
        {TRI}""")
    hidden = diffuse(doc, "1/m1")
    assert hidden.source == INHERITED and hidden.value == (0.0, 1.0, 0.0) and hidden.set_path == ("1", "m0")
    unused = diffuse(doc, "2/m2")  # the proxy's second representation: not drawn, still answered
    assert unused.value == (0.0, 0.0, 1.0) and unused.set_path == ("2", "m1")
    after = diffuse(doc, "3")
    assert after.value == (1.0, 0.0, 0.0) == drawn_diffuse(doc, "3"), "a group that is not drawn changes nothing after it"
    assert [i.path for i in evaluate(doc).items] == [("2", "m0"), ("3",)]

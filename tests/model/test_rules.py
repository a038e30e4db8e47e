"""The one rule book: what ``rules.refusal``/``insertion.accepts`` allow is exactly what the commands do.

Exhaustive over every catalogue type in every kind of place (cheap), plus a
hypothesis property over generated documents and a few corpus files: random
sequences of inserts, deletes, moves, wraps and field edits agree with the
rules, refused commands change nothing, and undo/redo give back the original
and the edited document.
"""
from __future__ import annotations

import copy
import os
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from threedmf.io import read, write_bytes
from threedmf.model import CATALOGUE, Node, first_difference, new
from threedmf.model import insertion, rules
from threedmf.model.commands import (Batch, CommandError, Delete, History, Insert, Move, SetArrayElements, SetField,
                                     SetFields, Wrap, duplicate, paste)
from threedmf.model.document import Document
from threedmf.model.node import Ref, UnknownNode

from tests.conftest import corpus_files

SCALE = max(1, int(os.environ.get("THREEDMF_FUZZ_SCALE", "1") or 1))
GROUPS = [t for t in CATALOGUE if t.category == "group"]


Make = Callable[[], Node]


def specimens() -> list[Make]:
    """Makers of one node of every catalogue type (defaults), an unknown object, and references resolved and not."""
    out: list[Make] = [lambda t=t: Node(t) for t in CATALOGUE]
    out.append(lambda: UnknownNode(code=0x7a7a7a7a, raw=b"\0\0\0\0", byteorder="big"))
    out.append(lambda: Ref(None, ref_id=7))
    out += [lambda name=name: Ref(new(name)) for name in ("Box", "LightData", "AttributeSet", "CString", "PointLight")]
    return out


def places() -> list[tuple[Make | None, str]]:
    """(owner maker, slot): the top level, children of every type and of an unknown object, members of every group kind."""
    out: list[tuple[Make | None, str]] = [(None, "roots")]
    out += [(lambda t=t: Node(t), "children") for t in CATALOGUE]
    out.append((lambda: UnknownNode(code=0x7a7a7a7b, raw=b""), "children"))
    out += [(lambda t=t: Node(t), "members") for t in GROUPS]
    return out


def _label(node: Node) -> str:
    return f"Ref->{node.target.type_name if node.target is not None else None}" if isinstance(node, Ref) else node.type_name


def _bytes(doc: Document) -> bytes | None:
    try:
        return write_bytes(doc)
    except Exception:  # noqa: BLE001 - some specimens (a reference to an object outside the file) cannot be written
        return None


def test_insert_and_move_agree_with_the_rules_for_every_type_in_every_place():
    disagreements = []
    for make_owner, slot in places():
        parent = () if make_owner is None else ("0",)
        for make in specimens():
            doc = Document(roots=[] if make_owner is None else [make_owner()])
            node = make()
            ok = insertion.accepts(doc, parent, slot, node)
            reason = rules.refusal(doc, parent, slot, node)
            assert ok == (reason is None)
            try:
                History(doc).push(Insert(parent, slot, 0, node))
                inserted = True
            except CommandError as exc:
                inserted = False
                assert str(exc) == reason
                assert first_difference(doc, Document(roots=[] if make_owner is None else [make_owner()])) is None
            # the same kind of node moved there from the end of the top level
            def build() -> Document:
                return Document(roots=([] if make_owner is None else [make_owner()]) + [make()])
            doc = build()
            try:
                History(doc).push(Move((str(len(doc.roots) - 1),), parent, slot, 0))
                moved = True
            except CommandError as exc:
                moved = False
                assert str(exc) == reason
                assert first_difference(doc, build()) is None, "a refused move changed the document"
            if not (ok == inserted == moved):
                where = "the top level" if make_owner is None else f"{slot} of {doc.roots[0].type_name}"
                disagreements.append(f"{_label(node)} in {where}: accepts={ok} insert={inserted} move={moved}")
    assert disagreements == []


def test_menus_offer_exactly_the_creatable_types_the_rules_accept():
    for make_owner, slot in places():
        doc = Document(roots=[] if make_owner is None else [make_owner()])
        parent = () if make_owner is None else ("0",)
        offered = {t.name for t in insertion.slot_types(doc, parent, slot)}
        accepted = {t.name for t in CATALOGUE if insertion.creatable(t) and insertion.accepts(doc, parent, slot, new(t.name))}
        assert offered == accepted, (parent and doc.roots[0].type_name, slot)


def test_wrap_agrees_with_the_rules_for_the_wrapper_and_the_wrapped():
    wrappers = [t for t in CATALOGUE if insertion.creatable(t)]
    for make in specimens():
        groups, containers = insertion.wrapper_types(Document(roots=[make()]), [("0",)])
        offered = set(groups + containers)
        for wrapper_type in wrappers:
            doc = Document(roots=[make()])
            wrapper = new(wrapper_type.name)
            inner = "members" if wrapper.members is not None else "children"
            expected = (rules.refusal(doc, (), "roots", wrapper) is None
                        and rules.refusal_in(wrapper, inner, doc.roots[0]) is None)
            assert (wrapper_type in offered) == expected, (wrapper_type.name, _label(doc.roots[0]))
            try:
                History(doc).push(Wrap(("0",), 1, wrapper))
                done = True
            except CommandError:
                done = False
                assert doc.roots[0] is not wrapper and not getattr(wrapper, inner)
            assert done == expected, (wrapper_type.name, _label(doc.roots[0]))


def test_reasons_name_the_rule():
    doc = Document(roots=[new("LightGroup"), new("Box"), new("InfoGroup")])
    assert rules.refusal(doc, ("0",), "members", new("Box")) == "a Box cannot be a member of a LightGroup (it takes lights only)"
    with pytest.raises(CommandError, match="cannot be a member of a LightGroup"):
        History(doc).push(Move(("1",), ("0",), "members", 0))
    assert doc.roots[0].members == [] and doc.roots[1].type_name == "Box"
    for name in ("3DMetafile", "TableOfContents", "BeginGroup", "EndGroup", "Container", "Type", "Reference"):
        reason = rules.refusal(doc, (), "roots", Node(CATALOGUE[name]))
        assert reason is not None and "file structure" in reason
        assert not insertion.accepts(doc, ("0",), "members", Node(CATALOGUE[name]))
        assert not insertion.accepts(doc, ("1",), "children", Node(CATALOGUE[name]))
    assert "a child of Cone, Cylinder" in rules.refusal(doc, (), "roots", new("Caps"))
    assert rules.refusal(doc, ("1",), "members", new("Translate")) == "a Box is not a group; it has no members"
    assert rules.refusal(doc, ("2",), "members", new("CString")) is None
    assert "strings only" in rules.refusal(doc, ("2",), "members", new("Box"))
    assert rules.refusal(doc, (), "roots", new("CString")).startswith("a CString cannot be at the top level (it is a member of an InfoGroup")
    assert rules.refusal(doc, ("9",), "children", new("Box")) == "nothing at 9"


def test_unknown_objects_and_references_follow_one_rule_everywhere():
    unknown = UnknownNode(code=0x7a7a7a7a, raw=b"")
    doc = Document(roots=[new("Box"), new("LightGroup"), new("InfoGroup")])
    for parent, slot in (((), "roots"), (("0",), "children"), (("1",), "members"), (("2",), "members")):
        assert insertion.accepts(doc, parent, slot, unknown)
        assert insertion.accepts(doc, parent, slot, Ref(None))
        assert insertion.accepts(doc, parent, slot, Node(CATALOGUE["UnknownText"]))
    assert not insertion.accepts(doc, ("0",), "members", unknown)  # a slot that does not exist
    light = Ref(new("PointLight"))
    assert insertion.accepts(doc, ("1",), "members", light) and not insertion.accepts(doc, ("0",), "children", light)
    assert insertion.accepts(doc, ("0",), "children", Ref(new("AttributeSet")))
    assert insertion.accepts(doc, ("0",), "children", Ref(Ref(new("AttributeSet"))))  # a chain is its final target
    # a parent reached through a reference is its target
    doc.roots.append(Ref(doc.roots[1]))
    assert insertion.accepts(doc, ("3",), "members", new("SpotLight")) and not insertion.accepts(doc, ("3",), "members", new("Box"))
    # custom elements decorate anything, but stand nowhere on their own
    name = new("NameElement")
    assert all(insertion.accepts(doc, (str(i),), "children", name) for i in range(3))
    assert not insertion.accepts(doc, (), "roots", name) and not insertion.accepts(doc, ("1",), "members", name)


def test_display_groups_take_drawables():
    for kind in ("DisplayGroup", "OrderedDisplayGroup", "IOProxyDisplayGroup"):
        doc = Document(roots=[new(kind)])
        for ok in ("Box", "TriMesh", "Group", "Translate", "FillStyle", "TextureShader", "PhongIllumination", "AttributeSet"):
            assert insertion.accepts(doc, ("0",), "members", new(ok)), (kind, ok)
        for bad in ("AmbientLight", "PixmapTexture", "ViewHints", "TopCapAttributeSet", "DiffuseColor", "CString",
                    "OrthographicCamera", "ShaderTransform"):
            assert not insertion.accepts(doc, ("0",), "members", new(bad)), (kind, bad)
        assert insertion.accepts(doc, ("0",), "children", new("DisplayGroupState"))
        assert not insertion.accepts(doc, (), "roots", new("DisplayGroupBBox"))


# -- the property: random edit sequences on generated and real documents -------------------------------

FREE = [t.name for t in CATALOGUE if insertion.creatable(t) and t.placement == "free"]
ANY = [t.name for t in CATALOGUE]


@st.composite
def generated(draw) -> Document:
    """A small tree of free-standing objects, groups with members, and some children."""
    def node(depth: int) -> Node:
        n = Node(CATALOGUE[draw(st.sampled_from(FREE))])
        if depth < 2 and n.members is not None:
            n.members = [node(depth + 1) for _ in range(draw(st.integers(0, 3)))]
        if depth < 2 and n.type.children and draw(st.booleans()):
            kids = [k for k in n.type.children if CATALOGUE[k].layouts]
            if kids:
                n.children = [Node(CATALOGUE[draw(st.sampled_from(kids))])]
        return n
    roots = [node(0) for _ in range(draw(st.integers(1, 4)))]
    if draw(st.booleans()):
        roots.append(new("TriMesh", points=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32),
                         triangles=np.array([[0, 1, 2]], np.uint32)))
    return Document(roots=roots)


def _small_corpus() -> list:
    files = [p for p in corpus_files() if p.stat().st_size < 40_000]
    return files[:: max(1, len(files) // 6)][:6]


def _paths(doc: Document) -> list[tuple]:
    return [p for p, _ in doc.walk()]


def _random_command(data, doc: Document):
    """One command at a random place: valid or not, the rules decide."""
    paths = _paths(doc)
    places = [((), "roots")] + [(p, s) for p in paths for s in ("children", "members")]
    kind = data.draw(st.sampled_from(["insert", "insert", "delete", "move", "move", "wrap", "set", "rows", "paste"]))
    if kind in ("insert", "paste"):
        parent, slot = data.draw(st.sampled_from(places))
        which = data.draw(st.sampled_from(ANY + ["?unknown", "?ref"]))
        node = (UnknownNode(code=0x7a7a7a7a, raw=b"\1\2\3\4") if which == "?unknown" else Ref(None, ref_id=3)
                if which == "?ref" else Node(CATALOGUE[which]))
        size = _size(doc, parent, slot)
        index = data.draw(st.integers(0, size)) if size is not None else 0
        return (paste(parent, slot, index, [node]) if kind == "paste" else Insert(parent, slot, index, node)), (parent, slot, node)
    if not paths:
        return None, None
    path = data.draw(st.sampled_from(paths))
    if kind == "delete":
        return Delete(path), None
    if kind == "move":
        parent, slot = data.draw(st.sampled_from(places))
        size = _size(doc, parent, slot)
        index = data.draw(st.integers(0, max(0, (size or 1) - 1)))
        return Move(path, parent, slot, index), (parent, slot, doc.node_at(path))
    if kind == "wrap":  # mostly what the Wrap menu offers there, sometimes anything
        groups, containers = insertion.wrapper_types(doc, [path])
        offered = [t.name for t in groups + containers]
        name = data.draw(st.sampled_from(offered)) if offered and data.draw(st.booleans()) else data.draw(st.sampled_from(FREE))
        return Wrap(path, 1, new(name)), None
    node = doc.node_at(path)
    if kind == "rows" and isinstance(node.fields.get("points"), np.ndarray) and len(node.fields["points"]):
        return SetArrayElements(path, "points", [0], [[data.draw(st.floats(-5, 5, width=32))] * 3], control="drag"), None
    if kind == "set" and node.type is not None:
        if node.type.name == "TriMesh":
            pts = np.array(data.draw(st.lists(st.tuples(*[st.floats(-9, 9, width=32)] * 3), max_size=4)), np.float32).reshape(-1, 3)
            return SetFields(path, {"points": pts}), None
        for name, value in node.fields.items():
            if isinstance(value, float):
                return SetField(path, name, data.draw(st.floats(-1, 1, width=32)), control="spin"), None
    return duplicate(doc, path), None


def _size(doc: Document, parent, slot) -> int | None:
    try:
        owner = doc.node_at(parent) if parent else None
    except (KeyError, IndexError):
        return None
    if owner is None:
        return len(doc.roots)
    owner = rules.resolve(owner)
    return len(owner.members) if slot == "members" and owner.members is not None else len(owner.children)


def _check_sequence(doc: Document, data) -> None:
    original = copy.deepcopy(doc)
    history = History(doc)
    for _ in range(data.draw(st.integers(1, 8))):
        command, judged = _random_command(data, doc)
        if command is None:
            continue
        expected = None if judged is None else rules.refusal(doc, *judged)
        before = copy.deepcopy(doc)
        before_bytes = _bytes(doc)
        true_before = _box_nodes(doc) - _untrue_boxes(doc)  # a file's own wrong boxes are kept (and copied) as read
        try:
            history.push(command)
        except CommandError as exc:
            event(f"{type(command).__name__} refused")
            assert first_difference(doc, before) is None, f"refused {command.text} changed the document"
            assert before_bytes is None or _bytes(doc) == before_bytes
            if judged is not None and expected is not None:
                assert str(exc) == expected or "outside" in str(exc) or "into itself" in str(exc)
            continue
        assert expected is None, f"{command.text} was done although the rules say: {expected}"
        event(f"{type(command).__name__} done")
        untrue = _untrue_boxes(doc)
        assert not untrue & true_before, f"{command.text} made a true stored bounding box untrue"
        if isinstance(command, (SetFields, SetArrayElements)):
            assert id(rules.resolve(doc.node_at(command.path))) not in untrue, "an edited box is not true"
    edited = copy.deepcopy(doc)
    steps = len(history.done)
    for _ in range(steps):
        history.undo()
    assert first_difference(doc, original) is None
    for _ in range(steps):
        history.redo()
    assert first_difference(doc, edited) is None


def _box_nodes(doc: Document) -> set[int]:
    return {id(n) for n in doc.nodes() if n.type is not None and n.type.boxes and n.raw is None}


def _untrue_boxes(doc: Document) -> set[int]:
    from threedmf.model.derived import stale_box

    return {id(n) for n in doc.nodes() if n.type is not None and n.type.boxes and n.raw is None
            and stale_box(n.type, n.fields) is not None}


@settings(max_examples=25 * SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(doc=generated(), data=st.data())
def test_random_edits_on_generated_documents_agree_with_the_rules_and_undo_exactly(doc, data):
    _check_sequence(doc, data)


@pytest.mark.corpus
@settings(max_examples=8 * SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_edits_on_corpus_files_agree_with_the_rules_and_undo_exactly(data):
    files = _small_corpus()
    if not files:
        pytest.skip("no corpus")
    doc = read(data.draw(st.sampled_from(files)))
    _check_sequence(doc, data)


def test_merged_edits_undo_in_one_step():
    doc = Document(roots=[new("Translate"), new("TriMesh", points=np.zeros((3, 3), np.float32))])
    original = copy.deepcopy(doc)
    history = History(doc)
    for v in (0.1, 0.2, 0.3):
        history.push(SetField("0", "translate", (v, 0.0, 0.0), control="drag"))
    for v in (1.0, 2.0):
        history.push(SetArrayElements("1", "points", [1], [[v, v, v]], control="drag"))
    history.push(Batch([SetField("0", "translate", (9.0, 0.0, 0.0), control="x")]))
    history.push(Batch([SetField("0", "translate", (8.0, 0.0, 0.0), control="x")]))
    assert len(history.done) == 3
    assert doc.roots[1]["bBoxMax"] == (2.0, 2.0, 2.0)
    for _ in range(3):
        history.undo()
    assert first_difference(doc, original) is None

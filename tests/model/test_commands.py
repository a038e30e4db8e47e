"""Edit commands: do, undo, redo, merging, structure edits and the catalogue's child rules."""
from __future__ import annotations

import numpy as np
import pytest

from threedmf.io import read_bytes, write_bytes
from threedmf.model import CATALOGUE, Node, first_difference, new
from threedmf.model.commands import (CommandError, Delete, History, Insert, Move, SetArrayElements, SetField, SetFields,
                                     Wrap)

SRC = b"""3DMetafile ( 1 6 Normal toc> )
BeginGroup ( DisplayGroup ( ) )
  Container ( Box ( ) Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )
  Container ( TriMesh ( 1 0 0 0 3 0  0 1 2  0 0 0 1 0 0 0 1 0  0 0 0 1 1 0 False ) )
EndGroup ( )
Triangle ( 0 0 0 1 0 0 0 1 0 )
"""


def fresh():
    doc = read_bytes(SRC)
    return doc, History(doc)


def test_set_field_undo_redo_and_the_written_file():
    doc, history = fresh()
    original = read_bytes(SRC)
    change = history.push(SetField("0/m0/c0/c0", "diffuseColor", (0.0, 0.0, 1.0)))
    assert change.fields == [("0", "m0", "c0", "c0")]
    assert read_bytes(write_bytes(doc)).node_at("0/m0/c0/c0")["diffuseColor"] == (0.0, 0.0, 1.0)
    history.undo()
    assert first_difference(doc, original) is None
    history.redo()
    assert doc.node_at("0/m0/c0/c0")["diffuseColor"] == (0.0, 0.0, 1.0)


def test_drags_of_one_control_merge_into_one_step():
    doc, history = fresh()
    for v in (0.1, 0.2, 0.3):
        history.push(SetField("0/m0/c0/c0", "diffuseColor", (v, 0.0, 0.0), control="colour-picker"))
    history.push(SetField("1", "vertices", np.eye(3, dtype=np.float32)))
    assert len(history.done) == 2
    history.undo()
    history.undo()
    assert doc.node_at("0/m0/c0/c0")["diffuseColor"] == (1.0, 0.0, 0.0), "one undo goes back to before the drag"


def test_array_rows_on_read_only_file_views():
    doc = read_bytes(write_bytes(read_bytes(SRC)))  # binary: arrays are views on the file's bytes
    history = History(doc)
    points = doc.node_at("0/m1")["points"]
    assert not points.flags.writeable
    history.push(SetArrayElements("0/m1", "points", [2], [[5, 5, 5]]))
    assert doc.node_at("0/m1")["points"][2].tolist() == [5, 5, 5]
    history.undo()
    assert doc.node_at("0/m1")["points"][2].tolist() == [0, 1, 0]
    with pytest.raises(CommandError):
        history.push(SetArrayElements("0/m1", "points", [7], [[0, 0, 0]]))


def test_insert_delete_move_and_reparent():
    doc, history = fresh()
    history.push(Insert("0", "members", 0, new("Translate", translate=(1.0, 0.0, 0.0))))
    assert doc.node_at("0/m0").type_name == "Translate"
    history.push(Delete("0/m0"))
    assert doc.node_at("0/m0").type_name == "Box"
    history.push(Move("1", "0", "members", 0))  # the Triangle into the group, first
    assert [m.type_name for m in doc.roots[0].members] == ["Triangle", "Box", "TriMesh"] and len(doc.roots) == 1
    history.undo()
    history.undo()
    history.undo()
    assert first_difference(doc, read_bytes(SRC)) is None


def test_illegal_children_are_refused_with_a_reason():
    doc, history = fresh()
    with pytest.raises(CommandError, match="cannot be a child of a Box"):
        history.push(Insert("0/m0", "children", 0, new("CameraPlacement")))
    with pytest.raises(CommandError, match="into itself"):
        history.push(Move("0", "0/m0", "children", 0))
    history.push(Insert("0/m0", "children", 0, new("FaceAttributeSetList")))
    assert doc.node_at("0/m0/c0").type_name == "FaceAttributeSetList"


def test_wrap_in_group_and_in_container():
    doc, history = fresh()
    group = Node(CATALOGUE["DisplayGroup"])
    history.push(Wrap("0/m0", 2, group))
    assert [m.type_name for m in doc.node_at("0/m0").members] == ["Box", "TriMesh"]
    again = read_bytes(write_bytes(doc))
    assert first_difference(doc, again) is None
    history.undo()
    assert first_difference(doc, read_bytes(SRC)) is None
    with pytest.raises(CommandError):
        history.push(Wrap("1", 1, new("Box")))  # a Triangle is no child of a Box


def test_set_fields_checks_names_and_is_atomic_for_textures():
    doc, history = fresh()
    with pytest.raises(CommandError):
        history.push(SetFields("1", {"radius": 1.0}))
    tex = new("PixmapTexture", width=1, height=1, rowBytes=4, pixelSize=32, image=np.zeros(4, np.uint8))
    history.push(Insert((), "roots", 2, tex))
    history.push(SetFields("2", {"width": 2, "rowBytes": 8, "image": np.full(8, 255, np.uint8)}, text="Replace texture"))
    assert read_bytes(write_bytes(doc)).node_at("2")["width"] == 2
    history.undo()
    assert doc.node_at("2")["width"] == 1


def test_clean_state_follows_undo_redo_and_is_lost_when_replaced():
    doc, history = fresh()
    history.push(SetField("1", "vertices", np.eye(3, dtype=np.float32)))
    history.set_clean()
    assert history.is_clean
    history.undo()
    assert not history.is_clean
    history.redo()
    assert history.is_clean
    history.undo()
    history.push(SetField("1", "vertices", np.zeros((3, 3), np.float32)))  # a different edit replaces the saved one
    assert not history.is_clean
    history.undo()
    assert not history.is_clean, "the saved state cannot come back"


def test_a_move_into_a_later_siblings_subtree_finds_its_destination_and_undoes():
    from threedmf.model.document import Document

    doc = Document(roots=[new("Box"), new("DisplayGroup", members=[new("DisplayGroup")]), new("Cone")])
    history = History(doc)
    change = history.push(Move("0", ("1", "m0"), "members", 0))
    assert [n.type_name for n in doc.roots] == ["DisplayGroup", "Cone"]
    assert doc.node_at("0/m0/m0").type_name == "Box" and change.structure == [()]
    history.undo()
    assert [n.type_name for n in doc.roots] == ["Box", "DisplayGroup", "Cone"] and doc.roots[1].members[0].members == []
    # a refused move leaves everything where it was
    with pytest.raises(CommandError):
        history.push(Move("0", ("2",), "children", 0))  # a Cone takes no Box child
    assert [n.type_name for n in doc.roots] == ["Box", "DisplayGroup", "Cone"]
    with pytest.raises(CommandError):
        history.push(Move("0", ("1", "m0"), "members", 5))
    assert len(doc.roots) == 3


# -- stored values derived from others stay true (bounding boxes, counts) ---------------------------

def test_editing_points_recomputes_the_stored_box_and_undo_restores_the_old_one():
    doc, history = fresh()
    mesh = doc.node_at("0/m1")
    stored = (mesh["bBoxMin"], mesh["bBoxMax"], mesh["bBoxEmpty"])
    history.push(SetArrayElements("0/m1", "points", [1], [[4, -2, 7]]))
    assert (mesh["bBoxMin"], mesh["bBoxMax"], mesh["bBoxEmpty"]) == ((0.0, -2.0, 0.0), (4.0, 1.0, 7.0), 0)
    history.undo()
    assert (mesh["bBoxMin"], mesh["bBoxMax"], mesh["bBoxEmpty"]) == stored
    assert first_difference(doc, read_bytes(SRC)) is None
    history.push(SetFields("0/m1", {"points": np.zeros((0, 3), np.float32), "triangles": np.zeros((0, 3), np.uint32)}))
    assert mesh["bBoxEmpty"] == 1 and mesh["numPoints"] == 0 and mesh["numTriangles"] == 0
    again = read_bytes(write_bytes(doc))
    assert first_difference(doc, again) is None, "the edited object re-reads as it is held"
    history.undo()
    assert first_difference(doc, read_bytes(SRC)) is None


def test_a_merged_drag_of_points_keeps_one_box_step():
    doc, history = fresh()
    for v in (2.0, 3.0, 5.0):
        history.push(SetArrayElements("0/m1", "points", [0], [[v, v, v]], control="drag"))
    assert len(history.done) == 1 and doc.node_at("0/m1")["bBoxMax"] == (5.0, 5.0, 5.0)
    history.undo()
    assert first_difference(doc, read_bytes(SRC)) is None
    history.redo()
    assert doc.node_at("0/m1")["bBoxMax"] == (5.0, 5.0, 5.0)


def test_new_objects_have_true_boxes_and_counts():
    from threedmf.model.derived import stale_box

    empty = new("TriMesh")
    assert empty["bBoxEmpty"] == 1 and stale_box(empty.type, empty.fields) is None
    assert Node(CATALOGUE["TriMesh"])["bBoxEmpty"] == 1, "the catalogue default is an empty box"
    made = new("TriMesh", points=np.array([[1, 2, 3], [-1, 5, 0]], np.float32))
    assert (made["bBoxMin"], made["bBoxMax"], made["bBoxEmpty"], made["numPoints"]) == ((-1.0, 2.0, 0.0), (1.0, 5.0, 3.0), 0, 2)
    kept = new("TriMesh", points=np.zeros((1, 3), np.float32), bBoxMax=(9.0, 9.0, 9.0))
    assert kept["bBoxMax"] == (9.0, 9.0, 9.0), "a value given explicitly is kept"


def test_validate_reports_a_stored_box_that_does_not_match_its_points():
    doc = read_bytes(SRC.replace(b"0 0 0 1 1 0 False", b"0 0 0 1 3 0 False"))
    boxes = [f for f in doc.findings if "bounding box" in f.message]
    assert len(boxes) == 1 and boxes[0].severity == "warning" and boxes[0].path == "0/m1"
    assert not [f for f in read_bytes(SRC).findings if "bounding box" in f.message]
    history = History(doc)
    history.push(SetArrayElements("0/m1", "points", [0], [[0, 0, 0]]))
    from threedmf.model.validate import check_node

    assert not [m for _, m in check_node(doc.node_at("0/m1")) if "bounding box" in m]


def test_refusals_carry_the_rule_books_reason_and_change_nothing():
    doc, history = fresh()
    before = write_bytes(doc)
    for command, reason in (
        (Insert((), "roots", 0, Node(CATALOGUE["3DMetafile"])), "file structure"),
        (Insert("0", "members", 0, new("Caps")), "cannot be a member of a DisplayGroup"),
        (Insert((), "roots", 0, new("Caps")), "cannot be at the top level"),
        (Insert("0", "members", 0, [new("Box"), new("AmbientLight")]), "an AmbientLight cannot be a member"),
        (Move("1", "0/m0", "members", 0), "a Box is not a group"),
        (Wrap("0/m0", 2, new("LightGroup")), "cannot be a member of a LightGroup"),
        (Wrap("0/m0", 1, new("Caps")), "cannot be a member of a DisplayGroup"),
    ):
        with pytest.raises(CommandError, match=reason):
            history.push(command)
        assert write_bytes(doc) == before, command.text
    assert history.done == []

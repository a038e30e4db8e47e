"""The document model: paths, walking, node construction, structural equality, validation."""
from __future__ import annotations

import numpy as np
import pytest

from threedmf.model import CATALOGUE, Document, Node, Ragged, Ref, UnknownNode, first_difference, new
from threedmf.model.paths import format_path
from threedmf.model.summary import describe, document_bounds
from threedmf.model.validate import validate


def scene() -> Document:
    attrs = Node(CATALOGUE["AttributeSet"], {}, [new("DiffuseColor", diffuseColor=(1.0, 0.0, 0.0))])
    box = new("Box", children=[attrs])
    state = new("DisplayGroupState", traversal=0x10)
    group = Node(CATALOGUE["DisplayGroup"], {}, [state], [new("Translate", translate=(1.0, 0.0, 0.0)), Ref(box)])
    return Document(roots=[box, group])


def test_walk_names_paths_like_the_readers():
    doc = scene()
    paths = [(format_path(p), n.type_name) for p, n in doc.walk()]
    assert paths == [("0", "Box"), ("0/c0", "AttributeSet"), ("0/c0/c0", "DiffuseColor"), ("1", "DisplayGroup"),
                     ("1/c0", "DisplayGroupState"), ("1/m0", "Translate"), ("1/m1", "Reference")]
    through = [(format_path(p), n.type_name) for p, n in doc.walk(follow_refs=True)]
    assert ("1/m1/r", "Box") in through and ("1/m1/r/c0/c0", "DiffuseColor") in through
    assert doc.node_at("1/m1/r/c0") is doc.roots[0].children[0]
    assert doc.describe_path(("1", "m1", "r")) == "1:DisplayGroup/m1:Reference/r:Box"


def test_node_at_rejects_bad_paths():
    doc = scene()
    for bad in ("0/m0", "1/m0/r", "0/x1", "5"):
        with pytest.raises((KeyError, IndexError)):
            doc.node_at(bad)


def test_new_uses_catalogue_defaults_and_rejects_unknown_fields():
    cone = new("Cone")
    assert cone["uMax"] == 1.0 and cone["orientation"] == (1.0, 0.0, 0.0)
    assert new("subdivisionstyle", method=0, c1=5, c2=6).layout == "constant"
    assert new("SubdivisionStyle").layout == "space"
    with pytest.raises(KeyError):
        new("Box", radius=1.0)
    with pytest.raises(KeyError):
        new("NoSuchThing")
    assert Node("DisplayGroup").members == []


def test_type_counts_and_summary():
    doc = scene()
    assert doc.type_counts()["DiffuseColor"] == 1
    assert describe(doc.roots[1].members[1]) == "-> Box"
    assert describe(new("TriMesh", numPoints=3, numTriangles=1)).startswith("3 points, 1 triangles")
    lo, hi = document_bounds(doc)
    np.testing.assert_allclose(lo, [0, 0, 0]) and np.testing.assert_allclose(hi, [1, 1, 1])


def test_structural_equality_ignores_encoding_artefacts_but_not_values():
    a, b = scene(), scene()
    assert first_difference(a, b) is None and a == b
    b.roots[0].label = "somebox"
    b.roots[0].ref_id = 42
    assert a == b
    b.roots[0]["origin"] = (0.0, 0.0, -0.0)
    assert "origin" in first_difference(a, b), "-0.0 and 0.0 differ bit for bit"
    c = scene()
    c.roots[1].members[1] = Ref(new("Box"))
    assert first_difference(a, c) is not None, "a reference to a different (childless) box"


def test_ragged_helpers():
    r = Ragged.from_lists([[0, 1, 2], [3, 4, 5, 6]], signs=[1, -1])
    assert list(r.counts) == [3, -4] and list(r.offsets) == [0, 3, 7]
    assert list(r.record(1)) == [3, 4, 5, 6] and len(r.records()) == 2


def test_unknown_node_identity():
    u = UnknownNode(code=0x7A7A7A7A, raw=b"abc", byteorder="big")
    assert u.type_name == "zzzz" and u.category == "unknown"
    assert UnknownNode(code=-9, raw=b"").type_name == "-9"
    assert UnknownNode(name="Acme:Thing", text=" 1 2 ").type_name == "Acme:Thing"


@pytest.mark.parametrize("node, message", [
    (new("Box", orientation=(0.0, 0.0, 0.0)), "Box is degenerate"),
    (new("Line", vertices=np.zeros((2, 3), np.float32)), "two ends coincide"),
    (new("Polygon", nVertices=2, vertices=np.zeros((2, 3), np.float32)), "at least 3"),
    (new("Mesh", nVertices=3, vertices=np.eye(3, dtype=np.float32), nFaces=1, nContours=0,
         faces=Ragged(np.array([3]), np.array([0, 1, 5], np.uint32))), "refers to vertex 5"),
    (new("TriMesh", numTriangles=1, numPoints=3, triangles=np.array([[0, 1, 1]], np.uint32), points=np.eye(3, dtype=np.float32)),
     "degenerate triangle"),
    (new("NURBCurve", order=2, nPoints=2, points=np.array([[0, 0, 0, 1], [1, 0, 0, 1]], np.float32),
         knots=np.array([0, 1, 0.5, 1], np.float32)), "decreases"),
    (new("TriGrid", numRows=1, numColumns=4, vertices=np.zeros((4, 3), np.float32)), "at least 2x2"),
])
def test_validation_reports_topology_and_degeneracy(node: Node, message: str):
    found = [m for _, _, _, m in validate(Document(roots=[node]))]
    assert any(message in m for m in found), found


def test_validation_is_quiet_on_good_geometry():
    good = [new("Box"), new("Cone"), new("Triangle", vertices=np.eye(3, dtype=np.float32)),
            new("Mesh", nVertices=3, vertices=np.eye(3, dtype=np.float32), nFaces=1, nContours=0,
                faces=Ragged(np.array([3]), np.array([0, 1, 2], np.uint32)))]
    assert list(validate(Document(roots=good))) == []


def test_many_triangles_are_validated_in_one_pass():
    v = np.random.default_rng(0).random((5000, 3, 3)).astype(np.float32)
    v[1234, 2] = v[1234, 0]
    doc = Document(roots=[Node(CATALOGUE["Triangle"], {"vertices": v[i]}) for i in range(5000)])
    found = list(validate(doc))
    assert [p for p, *_ in found] == [("1234",)]


def test_the_document_announces_changes_to_its_subscribers():
    from threedmf.model.commands import Change, Delete, History, SetField

    doc = scene()
    seen: list[Change] = []
    doc.subscribe(seen.append)
    history = History(doc)
    history.push(SetField("0/c0/c0", "diffuseColor", (0.0, 1.0, 0.0)))
    history.push(Delete("1/m0"))
    history.undo()
    assert [c.fields for c in seen] == [[("0", "c0", "c0")], [], []]
    assert [c.structure for c in seen] == [[], [("1",)], [("1",)]]
    doc.notify(Change(fields=[("0",)]))  # a script that edited a node by hand tells the views itself
    assert seen[-1].fields == [("0",)]
    doc.unsubscribe(seen.append)
    history.redo()
    assert len(seen) == 4
    twin = scene()
    twin.roots[1].members.pop(0)
    twin.roots[0].children[0].children[0].fields["diffuseColor"] = (0.0, 1.0, 0.0)
    assert doc == twin and "_listeners" not in repr(doc)  # listeners take no part in equality or repr

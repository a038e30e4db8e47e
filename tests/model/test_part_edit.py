"""Part editing: vertex moves and face deletion on a TriMesh and a Mesh with attribute arrays and lists."""
from __future__ import annotations

import numpy as np
import pytest

from threedmf.io import read_bytes, write_bytes
from threedmf.model import first_difference
from threedmf.model.commands import CommandError, History
from threedmf.model.part_edit import NONE, delete_faces, local_matrix, move_vertices
from threedmf.model.scene.evaluate import evaluate, resolve_set_list
from threedmf.model.validate import validate

TRIMESH_SRC = b"""3DMetafile ( 1 6 Normal toc> )
BeginGroup ( DisplayGroup ( ) )
  Scale ( 2 2 2 )
  Container ( TriMesh ( 3 1 2 1 5 1  0 1 2  0 2 3  1 4 2   0 2 0 1  1 2 0 2
                        0 0 0  1 0 0  1 1 0  0 1 0  2 0 0   0 0 0  2 1 0  False )
    AttributeArray ( 5 0 0 0 0  1 0 0  0 1 0  0 0 1 )
    AttributeArray ( 4 0 1 0 0  0.25 0.75 )
    AttributeArray ( 3 0 2 0 0  0 0 1  0 0 1  0 0 1  0 0 1  0 0 1 ) )
EndGroup ( )
"""

MESH_SRC = b"""3DMetafile ( 1 6 Normal toc> )
Container ( Mesh ( 12  0 0 0  4 0 0  4 4 0  0 4 0  1 1 0  3 1 0  3 3 0  1 3 0  5 0 0  6 0 0  6 1 0  5 1 0
                   3 1   4 0 1 2 3  -4 7 6 5 4  3 8 9 10  3 8 10 11 )
  Container ( FaceAttributeSetList ( 3 Exclude 1 1 )
    Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) )
    Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) )
  Container ( MeshCorners ( 2  8 2 1 2  0 1 0 )
    Container ( AttributeSet ( ) Normal ( 1 0 0 ) )
    Container ( AttributeSet ( ) Normal ( 0 1 0 ) ) ) )
"""


def _clean(doc) -> list[str]:
    return [m for _, _, _, m in validate(doc)]


def _reload_equal(doc) -> None:
    assert first_difference(doc, read_bytes(write_bytes(doc))) is None, "the edit saves and reloads as held"


def test_vertex_drag_converts_the_world_step_and_merges_into_one_step():
    doc = read_bytes(TRIMESH_SRC)
    history = History(doc)
    assert np.allclose(local_matrix(doc, "0/m1")[:3, :3], 2 * np.eye(3))
    for _ in range(3):  # three mouse moves of one drag, each 1 world unit along x
        history.push(move_vertices(doc, "0/m1", [4, 1], (1.0, 0.0, 0.0), control="drag-1"))
    mesh = doc.node_at("0/m1")
    assert len(history.done) == 1
    assert mesh["points"][4].tolist() == [3.5, 0, 0] and mesh["points"][1].tolist() == [2.5, 0, 0]
    assert mesh["bBoxMax"] == (3.5, 1.0, 0.0), "the stored box follows the points"
    world = evaluate(doc).items[0]
    assert np.allclose(world.points[world.point_parts == 4][0], (7, 0, 0))
    assert _clean(doc) == []
    _reload_equal(doc)
    history.undo()
    assert first_difference(doc, read_bytes(TRIMESH_SRC)) is None
    with pytest.raises(CommandError):
        move_vertices(doc, "0/m1", [9], (1, 0, 0))


def test_trimesh_face_delete_keeps_arrays_edges_and_counts_true():
    doc = read_bytes(TRIMESH_SRC)
    history = History(doc)
    history.push(delete_faces(doc, "0/m1", [0]))
    mesh = doc.node_at("0/m1")
    assert mesh["triangles"].tolist() == [[0, 2, 3], [1, 4, 2]] and mesh["numTriangles"] == 2
    assert mesh["edges"].tolist() == [[0, 2, NONE, 0], [1, 2, NONE, 1]] and mesh["numEdges"] == 2
    colours = mesh.children[0]["values"]
    assert np.asarray(colours).reshape(-1, 3).tolist() == [[0, 1, 0], [0, 0, 1]]
    assert _clean(doc) == []
    assert len(evaluate(doc).items[0].cells) == 2
    _reload_equal(doc)
    assert len(history.done) == 1
    history.undo()
    assert first_difference(doc, read_bytes(TRIMESH_SRC)) is None

    history.push(delete_faces(doc, "0/m1", [0, 1]))
    assert mesh["edges"].tolist() == [[1, 2, NONE, 0]], "an edge of removed triangles only is dropped"
    assert np.asarray(mesh.children[1]["values"]).reshape(-1).tolist() == [0.75], "edge arrays follow the edges"
    assert np.asarray(mesh.children[0]["values"]).reshape(-1, 3).tolist() == [[0, 0, 1]]
    assert mesh["bBoxMin"] == (0.0, 0.0, 0.0) and mesh["bBoxMax"] == (2.0, 1.0, 0.0)
    assert _clean(doc) == []
    _reload_equal(doc)
    history.undo()
    assert first_difference(doc, read_bytes(TRIMESH_SRC)) is None
    with pytest.raises(CommandError):
        delete_faces(doc, "0/m1", [3])


def test_mesh_face_delete_removes_holes_with_their_face_and_remaps_lists():
    doc = read_bytes(MESH_SRC)
    history = History(doc)
    history.push(delete_faces(doc, "0", [1]))
    mesh = doc.node_at("0")
    faces = mesh["faces"]
    assert faces.counts.tolist() == [4, -4, 3] and mesh["nFaces"] == 2 and mesh["nContours"] == 1
    colours = resolve_set_list(mesh.children[0])
    assert {k: v["DiffuseColor"] for k, v in colours.items()} == {0: (1.0, 0.0, 0.0), 1: (0.0, 0.0, 1.0)}
    corners = mesh.children[1]["corners"]
    assert corners.values.tolist() == [1, 0] and corners.heads["vertexIndex"].tolist() == [8, 0]
    assert _clean(doc) == []
    _reload_equal(doc)
    history.undo()
    assert first_difference(doc, read_bytes(MESH_SRC)) is None

    history.push(delete_faces(doc, "0", [0]))
    faces = mesh["faces"]
    assert faces.counts.tolist() == [3, 3] and mesh["nFaces"] == 2 and mesh["nContours"] == 0, "the hole goes too"
    setlist = mesh.children[0]
    assert len(setlist.children) == 1 and {k: v["DiffuseColor"] for k, v in resolve_set_list(setlist).items()} \
        == {1: (0.0, 0.0, 1.0)}
    corners = mesh.children[1]
    assert corners["nCorners"] == 1 and len(corners.children) == 1, "a corner of removed faces only goes, with its set"
    assert corners["corners"].values.tolist() == [0, 1]
    item = evaluate(doc).items[0]
    assert sorted(set(item.cell_parts.tolist())) == [0, 1]
    assert _clean(doc) == []
    _reload_equal(doc)
    history.undo()
    assert first_difference(doc, read_bytes(MESH_SRC)) is None


def test_mesh_vertex_move_and_refusals():
    doc = read_bytes(MESH_SRC)
    history = History(doc)
    history.push(move_vertices(doc, "0", [8, 9], (0, 0, 1)))
    assert doc.node_at("0")["vertices"][[8, 9], 2].tolist() == [1, 1]
    _reload_equal(doc)
    history.undo()
    assert first_difference(doc, read_bytes(MESH_SRC)) is None
    with pytest.raises(CommandError):
        delete_faces(doc, "0/c0", [0])


def test_picked_parts_commands_group_by_object():
    from threedmf.model.part_edit import delete_picked_faces, move_picked_vertices
    from threedmf.model.selection import PartRef

    doc = read_bytes(TRIMESH_SRC)
    history = History(doc)
    path = ("0", "m1")
    assert delete_picked_faces(doc, [PartRef(path, "vertex", 0)]) is None
    history.push(delete_picked_faces(doc, [PartRef(path, "face", 2), PartRef(path, "face", 0)]))
    assert doc.node_at(path)["triangles"].tolist() == [[0, 2, 3]]
    history.undo()
    for _ in range(2):
        history.push(move_picked_vertices(doc, [PartRef(path, "vertex", 0), PartRef(path, "vertex", 3)], (0, 2, 0), "d"))
    assert len(history.done) == 1 and doc.node_at(path)["points"][[0, 3], 1].tolist() == [2, 3]
    history.undo()
    assert first_difference(doc, read_bytes(TRIMESH_SRC)) is None


def _fan_trimesh(n: int) -> bytes:
    """A TriMesh fan of n triangles around point 0, with triangle colours, edge values and vertex normals."""
    angles = np.linspace(0, np.pi, n + 1)
    pts = [(0.0, 0.0, 0.0)] + [(round(float(np.cos(a)), 6), round(float(np.sin(a)), 6), 0.0) for a in angles]
    tris = " ".join(f"0 {i} {i + 1}" for i in range(1, n + 1))
    edges = " ".join(f"0 {i} {i - 2} {i - 1}" for i in range(2, n + 1))  # spoke i between triangles i-2 and i-1
    p = " ".join(f"{x:.6f} {y:.6f} {z}" for x, y, z in pts)
    lo, hi = np.min(np.float32(pts), axis=0), np.max(np.float32(pts), axis=0)
    box = " ".join(f"{v:.9g}" for v in (*lo, *hi))
    colours = " ".join(f"{i / n:.4f} 0 1" for i in range(n))
    edge_values = " ".join(str(i) for i in range(n - 1))
    normals = " ".join("0 0 1" for _ in pts)
    return (f"3DMetafile ( 1 6 Normal toc> )\nContainer ( TriMesh ( {n} 1 {n - 1} 1 {len(pts)} 1 {tris} {edges} {p} "
            f"{box} False )\n AttributeArray ( 5 0 0 0 0 {colours} )\n AttributeArray ( 4 0 1 0 0 {edge_values} )\n"
            f" AttributeArray ( 3 0 2 0 0 {normals} ) )\n").encode()


try:
    from hypothesis import given, settings
    from hypothesis import strategies as st
except ImportError:  # pragma: no cover - hypothesis is a test dependency
    given = None

if given is not None:
    @settings(max_examples=15, deadline=None)
    @given(st.integers(2, 9).flatmap(lambda n: st.tuples(st.just(n), st.sets(st.integers(0, n - 1), min_size=1,
                                                                             max_size=n - 1))))
    def test_property_trimesh_delete_keeps_every_array_in_step(case):
        n, gone = case
        src = _fan_trimesh(n)
        doc = read_bytes(src)
        history = History(doc)
        before = doc.node_at("0")
        colours = np.asarray(before.children[0]["values"]).reshape(-1, 3).copy()
        tris = np.asarray(before["triangles"]).copy()
        history.push(delete_faces(doc, "0", gone))
        mesh = doc.node_at("0")
        keep = [i for i in range(n) if i not in gone]
        assert mesh["triangles"].tolist() == tris[keep].tolist()
        assert np.asarray(mesh.children[0]["values"]).reshape(-1, 3).tolist() == colours[keep].tolist()
        assert len(np.asarray(mesh.children[1]["values"]).reshape(-1)) == mesh["numEdges"] == len(mesh["edges"])
        te = mesh["edges"][:, 2:].astype(np.int64)
        assert np.all((te == NONE) | (te < mesh["numTriangles"])) and np.all((te != NONE).any(axis=1))
        assert _clean(doc) == []
        _reload_equal(doc)
        history.undo()
        assert first_difference(doc, read_bytes(src)) is None


def _strip_mesh(n: int, holes: set, coloured: list, include: bool) -> bytes:
    """A Mesh strip of n unit quads (some with a hole), a face set list colouring ``coloured`` faces, one corner."""
    verts, records = [], []
    for i in range(n):
        base = len(verts)
        verts += [(i, 0, 0), (i + 1, 0, 0), (i + 1, 1, 0), (i, 1, 0)]
        records.append(f"4 {base} {base + 1} {base + 2} {base + 3}")
        if i in holes:
            h = len(verts)
            verts += [(i + 0.25, 0.25, 0), (i + 0.25, 0.75, 0), (i + 0.75, 0.75, 0), (i + 0.75, 0.25, 0)]
            records.append(f"-4 {h} {h + 1} {h + 2} {h + 3}")
    v = " ".join(f"{x} {y} {z}" for x, y, z in verts)
    if include:
        head = f"{n} Include {len(coloured)} " + " ".join(map(str, coloured))
    else:
        others = [i for i in range(n) if i not in coloured]
        head = f"{n} Exclude {len(others)} " + " ".join(map(str, others))
    sets = " ".join(f"Container ( AttributeSet ( ) DiffuseColor ( {f / n:.4f} 0 0 ) )" for f in coloured)
    return (f"3DMetafile ( 1 6 Normal toc> )\nContainer ( Mesh ( {len(verts)} {v} {n} {len(holes)} {' '.join(records)} )\n"
            f" Container ( FaceAttributeSetList ( {head} ) {sets} )\n"
            f" Container ( MeshCorners ( 1  1 2 0 {n - 1} ) Container ( AttributeSet ( ) Normal ( 0 0 1 ) ) ) )\n").encode()


if given is not None:
    @settings(max_examples=15, deadline=None)
    @given(st.integers(2, 7).flatmap(lambda n: st.tuples(
        st.just(n), st.sets(st.integers(0, n - 1), min_size=1, max_size=n - 1), st.sets(st.integers(0, n - 1)),
        st.sets(st.integers(0, n - 1), min_size=1), st.booleans())))
    def test_property_mesh_delete_keeps_holes_sets_and_corners_with_their_faces(case):
        n, gone, holes, coloured, include = case
        src = _strip_mesh(n, holes, sorted(coloured), include)
        doc = read_bytes(src)
        history = History(doc)
        colour_of = {f: a["DiffuseColor"] for f, a in resolve_set_list(doc.node_at("0").children[0]).items()}
        history.push(delete_faces(doc, "0", gone))
        mesh = doc.node_at("0")
        keep = [i for i in range(n) if i not in gone]
        assert mesh["nFaces"] == len(keep) and mesh["nContours"] == len(holes - gone)
        assert len(mesh["faces"]) == mesh["nFaces"] + mesh["nContours"]
        now = {f: a["DiffuseColor"] for f, a in resolve_set_list(mesh.children[0]).items()}
        assert now == {k: colour_of[f] for k, f in enumerate(keep) if f in colour_of}
        corners = mesh.children[1]
        expected = [keep.index(f) for f in (0, n - 1) if f in keep]
        assert corners["corners"].values.tolist() == expected and len(corners.children) == corners["nCorners"]
        assert _clean(doc) == []
        _reload_equal(doc)
        history.undo()
        assert first_difference(doc, read_bytes(src)) is None

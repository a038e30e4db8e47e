"""Pick semantics: PickPartsStyle on Mesh, TriMesh, TriGrid and Box, PickIDStyle scoping, DoNotPick, references."""
from __future__ import annotations

import numpy as np
import pytest

from threedmf.io import read_bytes
from threedmf.model.pick import pick_ray
from threedmf.model.scene import evaluate

HEAD = "3DMetafile ( 1 6 Normal toc> )\n"
DOWN = (0.0, 0.0, -1.0)
# a unit square in z = 0 as two triangles (TriMesh), a 3x3 TriGrid and a one-face Mesh with four vertices
TRIMESH = "TriMesh ( 2 0 0 0 4 0  0 1 2  0 2 3  0 0 0 1 0 0 1 1 0 0 1 0  0 0 0 1 1 0 False )"
TRIGRID = "TriGrid ( 3 3  0 0 0 1 0 0 2 0 0  0 1 0 1 1 0 2 1 0  0 2 0 1 2 0 2 2 0 )"
MESH = "Mesh ( 5  0 0 0 2 0 0 2 2 0 0 2 0 1 3 0  2 0  4 0 1 2 3  3 3 2 4 )"


def picks(body: str, at=(0.3, 0.6), **kw):
    scene = evaluate(read_bytes((HEAD + body).encode()))
    return pick_ray(scene, (at[0], at[1], 10.0), DOWN, **kw)


def one(body: str, at=(0.3, 0.6), **kw):
    hits = picks(body, at, **kw)
    assert len(hits) == 1, hits
    return hits[0]


@pytest.mark.parametrize("geometry", [TRIMESH, TRIGRID, MESH])
def test_without_a_parts_style_meshes_are_hit_whole(geometry):
    hit = one(geometry)
    assert hit.part == "object" and hit.index is None and hit.vertices == ()
    assert hit.distance == pytest.approx(10.0) and hit.position == pytest.approx((0.3, 0.6, 0.0))
    assert hit.pick_id is None and hit.path == ("0",)


def test_trimesh_faces_edges_and_vertices():
    face = one(f"PickPartsStyle ( Face ) {TRIMESH}", at=(0.3, 0.6))
    assert (face.part, face.index, face.vertices) == ("face", 1, (0, 2, 3))
    # edges: 0-1, 1-2, 2-0 (triangle 0), then 2-3, 3-0 (triangle 1): first appearance numbering
    edge = one(f"PickPartsStyle ( Edge ) {TRIMESH}", at=(0.5, 0.98))
    assert (edge.part, set(edge.vertices), edge.index) == ("edge", {2, 3}, 3)
    diagonal = one(f"PickPartsStyle ( Edge ) {TRIMESH}", at=(0.5, 0.52))
    assert set(diagonal.vertices) == {0, 2} and diagonal.index == 2
    vertex = one(f"PickPartsStyle ( Vertex ) {TRIMESH}", at=(0.9, 0.85))
    assert (vertex.part, vertex.index, vertex.vertices) == ("vertex", 2, (2,))


def test_trimesh_with_its_own_edge_list_numbers_edges_as_listed():
    body = ("PickPartsStyle ( Edge ) TriMesh ( 2 0 2 0 4 0  0 1 2  0 2 3  3 0 255 1  1 2 0 255 "
            " 0 0 0 1 0 0 1 1 0 0 1 0  0 0 0 1 1 0 False )")
    assert one(body, at=(0.05, 0.5)).index == 0  # the edge 3-0 is listed first
    assert one(body, at=(0.97, 0.5)).index == 1


def test_combined_parts_prefer_a_close_vertex_then_a_close_edge_then_the_face():
    style = "PickPartsStyle ( Face | Edge | Vertex ) "
    assert one(style + TRIMESH, at=(0.99, 0.99), tolerance=0.05).part == "vertex"
    assert one(style + TRIMESH, at=(0.5, 0.99), tolerance=0.05).part == "edge"
    assert one(style + TRIMESH, at=(0.3, 0.6), tolerance=0.05).part == "face"


def test_trigrid_faces_follow_the_grid_numbering():
    hits = [one(f"PickPartsStyle ( Face ) {TRIGRID}", at=at) for at in ((0.2, 0.2), (1.8, 1.8))]
    assert {h.index for h in hits} == {0, 7} and all(len(h.vertices) == 3 for h in hits)
    vertex = one(f"PickPartsStyle ( Vertex ) {TRIGRID}", at=(1.05, 1.02))
    assert vertex.vertices == (4,)  # the centre vertex of the 3 x 3 grid


def test_mesh_faces_are_polygons_with_their_vertices_in_order():
    quad = one(f"PickPartsStyle ( Face ) {MESH}", at=(1.0, 0.5))
    assert (quad.index, quad.vertices) == (0, (0, 1, 2, 3))
    tri = one(f"PickPartsStyle ( Face ) {MESH}", at=(1.0, 2.5))
    assert (tri.index, tri.vertices) == (1, (3, 2, 4))
    # the quad's inner diagonal is not an edge: the nearest boundary edge is reported
    edge = one(f"PickPartsStyle ( Edge ) {MESH}", at=(1.0, 0.9))
    assert set(edge.vertices) in ({0, 1}, {1, 2}, {2, 3}, {3, 0}) and edge.index in range(4)
    shared = one(f"PickPartsStyle ( Edge ) {MESH}", at=(1.0, 1.98))
    assert set(shared.vertices) == {2, 3} and shared.index == 2  # 0-1, 1-2, 2-3, 3-0, then 2-4, 4-3


def test_a_parts_style_does_not_apply_to_a_box_unless_forced():
    box = "Box ( 1 0 0  0 1 0  0 0 1  0 0 -1 )"
    assert one(f"PickPartsStyle ( Face ) {box}").part == "object"
    forced = one(box, at=(0.5, 0.5), mode="face")
    assert forced.part == "face" and forced.index == 2 and len(forced.vertices) == 4  # front face: +minorAxis (z)
    edge = one(box, at=(0.5, 0.02), mode="edge")
    assert edge.part == "edge" and 0 <= edge.index < 12
    corner = one(box, at=(0.97, 0.97), mode="vertex")
    assert corner.part == "vertex" and 0 <= corner.index < 8
    assert one(box, at=(0.5, 0.5), mode="object").part == "object"


def test_pick_id_scopes_through_nested_groups_and_containers():
    body = f"""PickIDStyle ( 1 )
    BeginGroup ( DisplayGroup ( ) )
      PickIDStyle ( 2 )
      Container ( Translate ( 0 0 1 ) )
      {TRIMESH}
    EndGroup ( )
    Translate ( 0 0 -1 )
    {TRIMESH}"""
    hits = picks(body)
    assert [(h.path, h.pick_id) for h in hits] == [(("1", "m2"), 2), (("3",), 1)]
    assert [h.path for h in picks(body, pick_id=1)] == [("3",)]
    assert picks(body, pick_id=9) == []


def test_do_not_pick_groups_in_front_are_passed_through():
    body = f"""BeginGroup ( DisplayGroup ( ) DisplayGroupState ( DoNotPick ) ) Translate ( 0 0 5 ) {TRIMESH} EndGroup ( )
    BeginGroup ( DisplayGroup ( ) DisplayGroupState ( DoNotDraw ) ) Translate ( 0 0 3 ) {TRIMESH} EndGroup ( )
    {TRIMESH}"""
    assert [h.path for h in picks(body)] == [("2",)]


def test_references_are_hit_at_their_instance_paths():
    body = f"""shared: {TRIMESH}
    Translate ( 0 0 2 )
    Reference ( 1 )
    toc: TableOfContents ( x> 2 -1 1 16 1  1 shared> TriMesh )"""
    hits = picks(body)
    assert [h.path for h in hits] == [("2", "r"), ("0",)]
    assert hits[0].distance == pytest.approx(8.0)


def test_lines_and_points_need_the_tolerance():
    line = "Line ( 0 0 0  1 0 0 )"
    assert picks(line, at=(0.5, 0.05)) == []
    hit = one(line, at=(0.5, 0.05), tolerance=0.1)
    assert hit.part == "object" and hit.position[0] == pytest.approx(0.5)
    assert one(line, at=(0.5, 0.05), tolerance=0.1, mode="edge").part == "edge"
    assert one("Point ( 1 1 0 )", at=(1.02, 1.0), tolerance=0.05).type_name == "Point"
    # the tolerance may grow with distance (a pixel's size at that depth)
    assert one(line, at=(0.5, 0.05), slope=0.02).distance == pytest.approx(10.0, abs=0.01)


def test_hits_are_nearest_first_and_hidden_paths_are_skipped():
    body = f"{TRIMESH} Translate ( 0 0 3 ) {TRIMESH}"
    hits = picks(body)
    assert [h.path for h in hits] == [("2",), ("0",)] and hits[0].distance < hits[1].distance
    assert [h.path for h in picks(body, skip=[("2",)])] == [("0",)]
    assert hits[0].as_dict() == {"path": "2", "type": "TriMesh", "pick_id": None, "part": "object", "index": None,
                                 "vertices": [], "position": [0.3, 0.6, 3.0], "distance": pytest.approx(7.0)}


def test_a_large_mesh_is_searched_through_its_index_and_agrees_with_brute_force():
    rng = np.random.default_rng(1)
    n = 40
    g = np.stack(np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n)), -1).reshape(-1, 2)
    pts = np.c_[g, rng.uniform(-0.01, 0.01, len(g))]
    i = np.arange(n * n).reshape(n, n)
    a, b, c, d = i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, 1:].ravel(), i[1:, :-1].ravel()
    tris = np.r_[np.c_[a, b, c], np.c_[a, c, d]]
    from threedmf.model.scene.drawitem import DrawItem, Scene

    item = DrawItem(("0",), "TriMesh", "triangles", pts, tris, np.arange(len(tris)), np.arange(len(pts)), pick_parts=1)
    scene = Scene(items=[item])
    for x, y in rng.uniform(0.01, 0.99, (25, 2)):
        hit = pick_ray(scene, (x, y, 1.0), DOWN)[0]
        p = pts[tris[hit.index]]
        # brute force: the triangle containing (x, y) in projection
        v0, v1, v2 = p[:, :2]
        m = np.array([v1 - v0, v2 - v0]).T
        u, v = np.linalg.solve(m, np.array([x, y]) - v0)
        assert u >= -1e-9 and v >= -1e-9 and u + v <= 1 + 1e-9
    with pytest.raises(ValueError):
        pick_ray(scene, (0, 0, 1), (0, 0, 0))

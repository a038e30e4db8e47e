"""Incremental updates: after an edit only the actors of changed objects are rebuilt."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("vtk")
pytest.importorskip("pyvista")

import vtk  # noqa: E402

from threedmf.io import read_bytes  # noqa: E402
from threedmf.widgets.scene_builder import SceneBuilder  # noqa: E402

SRC = b"""3DMetafile ( 1 6 Normal toc> )
Container ( TriMesh ( 2 0 0 0 4 0  0 1 2  0 2 3  0 0 0 1 0 0 1 1 0 0 1 0  0 0 0 1 1 0 False )
  Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )
Container ( Box ( ) Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) ) )
Container ( Triangle ( 5 0 0 6 0 0 5 1 0 ) Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) )
"""


def actors(renderer):
    props = renderer.GetViewProps()
    props.InitTraversal()
    return [props.GetNextProp() for _ in range(props.GetNumberOfItems())]


def test_only_changed_objects_are_rebuilt():
    doc = read_bytes(SRC)
    renderer = vtk.vtkRenderer()
    builder = SceneBuilder(renderer)
    builder.build(doc)
    before = actors(renderer)
    assert len(before) == 1, "three small objects share one merged actor"
    assert builder.update(doc) == 0 and actors(renderer) == before, "nothing changed, nothing rebuilt"

    colour = doc.roots[1].children[0].children[0]
    colour["diffuseColor"] = (1.0, 1.0, 0.0)
    assert builder.update(doc) == 1
    poly = actors(renderer)[0].GetMapper().GetInput()
    from vtk.util.numpy_support import vtk_to_numpy

    rgb = vtk_to_numpy(poly.GetCellData().GetArray("rgb"))
    items = vtk_to_numpy(poly.GetCellData().GetArray("item"))
    assert {tuple(c) for c in rgb[items == 1]} == {(255, 255, 0)}, "the box's cells carry its new colour"


def test_a_big_object_keeps_its_actor_when_a_small_one_changes():
    n = 3000
    pts = " ".join(f"{i} 0 0 {i} 1 0" for i in range(n // 2 + 1))
    tris = " ".join(f"{2 * i} {2 * i + 1} {2 * i + 2} {2 * i + 1} {2 * i + 3} {2 * i + 2}" for i in range(n // 2))
    src = (f"3DMetafile ( 1 6 Normal toc> )\nTriMesh ( {n} 0 0 0 {n + 2} 0 {tris} {pts} 0 0 0 1 1 0 False )\n"
           "Translate ( 0 5 0 )\nTriangle ( 0 0 0 1 0 0 0 1 0 )\n").encode()
    doc = read_bytes(src)
    renderer = vtk.vtkRenderer()
    builder = SceneBuilder(renderer)
    builder.build(doc)
    big = [b for b in builder.built if b.paths == (("0",),)][0].actor
    doc.roots[1]["translate"] = (0.0, 7.0, 0.0)  # moves only the triangle after it
    assert builder.update(doc) == 1
    assert [b for b in builder.built if b.paths == (("0",),)][0].actor is big
    tri = [b for b in builder.built if b.paths == (("2",),)][0]
    assert np.allclose(tri.items[0].points[:, 1].min(), 7.0)

"""Level of detail: the decimated copy is made, drawn while the camera is dragged, and the full mesh is back after."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytestmark = pytest.mark.gui

from PySide6.QtCore import QPoint, Qt  # noqa: E402
from PySide6.QtGui import QMouseEvent  # noqa: E402
from PySide6.QtCore import QEvent, QPointF  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402
from threedmf.editor.session import Session  # noqa: E402
from threedmf.io import read_bytes  # noqa: E402
from threedmf.model import CATALOGUE, Node, new  # noqa: E402
from threedmf.widgets.lod import cluster_decimate  # noqa: E402
from threedmf.widgets.scene_view import SceneView  # noqa: E402

HEADER = "3DMetafile ( 1 6 Normal toc> )\n"


def grid_mesh(side: int):
    x, y = np.meshgrid(np.linspace(-1, 1, side), np.linspace(-1, 1, side), indexing="ij")
    z = 0.2 * np.sin(3 * x) * np.cos(2 * y)
    pts = np.stack([x, y, z], -1).reshape(-1, 3).astype(np.float32)
    r, c = np.meshgrid(np.arange(side - 1), np.arange(side - 1), indexing="ij")
    a = (r * side + c).reshape(-1)
    tris = np.concatenate([np.stack([a, a + side, a + 1], 1), np.stack([a + 1, a + side, a + side + 1], 1)])
    return pts, tris


def test_vertex_clustering_keeps_the_shape_with_far_fewer_triangles():
    pts, tris = grid_mesh(300)  # 178,802 triangles
    first, new_tris, kept = cluster_decimate(pts, tris, target=20_000)
    assert 5_000 < len(new_tris) < 40_000
    assert new_tris.max() < len(first) and len(kept) == len(new_tris)
    assert np.all(new_tris[:, 0] != new_tris[:, 1]) and np.all(new_tris[:, 1] != new_tris[:, 2])
    kept_pts = pts[first]
    assert np.allclose(kept_pts.min(0), pts.min(0), atol=0.05) and np.allclose(kept_pts.max(0), pts.max(0), atol=0.05)


def mouse(widget, kind, pos: QPoint, buttons) -> None:
    event = QMouseEvent(kind, QPointF(pos), QPointF(widget.mapToGlobal(pos)), Qt.MouseButton.LeftButton,
                        buttons, Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(widget, event)


def test_drag_draws_the_copy_and_release_brings_the_full_mesh_back(qtbot):
    pts, tris = grid_mesh(120)  # 28,322 triangles: "big" for this test's threshold
    mesh = new("TriMesh", numTriangles=len(tris), numPoints=len(pts), triangles=tris.astype(np.uint32), points=pts,
               bBoxMin=tuple(pts.min(0).tolist()), bBoxMax=tuple(pts.max(0).tolist()))
    mesh.children.append(Node(CATALOGUE["AttributeSet"], {}, [new("DiffuseColor", diffuseColor=(1.0, 0.5, 0.0))]))
    doc = read_bytes(HEADER.encode())
    doc.roots.append(mesh)
    view = SceneView(Session(doc))
    qtbot.addWidget(view)
    view.lod.min_cells, view.lod.target = 10_000, 3_000
    view.resize(400, 300)
    view.show()
    qtbot.waitExposed(view)
    view.render_now()
    assert view.lod.wait()
    assert view.lod.copies, "a decimated copy was made in the background"
    (actor, (full, _, copy)), = view.lod.copies.items()
    assert full.GetInput().GetNumberOfCells() == len(tris) and copy.GetNumberOfCells() < len(tris) / 3
    widget = view.plotter
    centre = QPoint(widget.width() // 2, widget.height() // 2)
    camera = view.renderer.GetActiveCamera()
    before = camera.GetPosition()
    mouse(widget, QEvent.Type.MouseButtonPress, centre, Qt.MouseButton.LeftButton)
    for step in range(1, 6):
        mouse(widget, QEvent.Type.MouseMove, centre + QPoint(10 * step, 4 * step), Qt.MouseButton.LeftButton)
        assert actor.GetMapper().GetInput() is copy, "the copy is drawn while dragging"
    assert camera.GetPosition() != before, "the drag orbited"
    mouse(widget, QEvent.Type.MouseButtonRelease, centre + QPoint(50, 20), Qt.MouseButton.NoButton)
    assert actor.GetMapper() is full and not view.lod.swapped, "the full mesh is back after release"
    view.shutdown()

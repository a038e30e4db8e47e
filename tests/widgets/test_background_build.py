"""Big documents are built off the UI thread: the view stays responsive, edits and newer documents win."""
from __future__ import annotations

import threading
import time

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")
pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytestmark = pytest.mark.gui

import vtk  # noqa: E402
from PySide6.QtCore import QTimer  # noqa: E402
from threedmf.editor.session import Session  # noqa: E402
from threedmf.io import read  # noqa: E402
from threedmf.model import CATALOGUE, Document, Node, new  # noqa: E402
from threedmf.model.commands import SetField  # noqa: E402
from threedmf.model.scene import evaluate  # noqa: E402
from threedmf.widgets.scene_builder import SceneBuilder  # noqa: E402
from threedmf.widgets.scene_view import SceneView, is_large  # noqa: E402
from threedmf.widgets.scene_vtk import numpy_image  # noqa: E402
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402

from tests.conftest import corpus_files  # noqa: E402

N = 6000  # objects: 18k nodes, well over the background threshold, built in well under a second
RED, GREEN, BLUE = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


def grid_doc(n: int = N, colour=RED) -> Document:
    """``n`` flat triangles of one colour in a 100-wide grid, each with its own attribute set."""
    roots = []
    for i in range(n):
        x, y = (i % 100) * 1.5, (i // 100) * 1.5
        tri = new("Triangle", vertices=np.array([[x, y, 0], [x + 1.4, y, 0], [x, y + 1.4, 0]], np.float32))
        tri.children.append(Node(CATALOGUE["AttributeSet"], {}, [new("DiffuseColor", diffuseColor=colour)]))
        roots.append(tri)
    return Document(roots=roots)


@pytest.fixture
def view(qtbot):
    session = Session()
    widget = SceneView(session)
    qtbot.addWidget(widget)
    widget.resize(480, 400)
    widget.show()
    qtbot.waitExposed(widget)
    widget.set_file_lights(False)  # a headlight: colours come out close to the diffuse colour
    widget.render_now()
    yield widget
    widget.shutdown()


def drawn_items(view) -> dict:
    return {item.path: item for b in view.builder.built for item in b.items}


def share(img: np.ndarray, channel: int) -> float:
    """Fraction of pixels where ``channel`` clearly dominates the other two."""
    others = [c for c in range(3) if c != channel]
    c = img[..., channel].astype(int)
    return float(np.mean((c > 80) & (c > 2 * img[..., others[0]]) & (c > 2 * img[..., others[1]])))


def start(view, qtbot, doc) -> None:
    view.session.set_document(doc)
    qtbot.waitUntil(lambda: view.building, timeout=2000)


def test_a_big_document_builds_in_the_background_and_is_drawn(view, qtbot):
    doc = grid_doc()
    assert is_large(doc)
    ticks: list[float] = []
    heartbeat = QTimer()
    heartbeat.setInterval(10)
    heartbeat.timeout.connect(lambda: ticks.append(time.perf_counter()))
    heartbeat.start()
    with qtbot.waitSignal(view.build_finished, timeout=20000):
        start(view, qtbot, doc)
        assert view.builder.built == [], "nothing of the previous document is left to pick meanwhile"
        t_start = time.perf_counter()
    heartbeat.stop()
    assert not view.building
    during = [t for t in ticks if t > t_start]
    assert len(during) >= 2, "the event loop kept running while the worker built the view"
    items = drawn_items(view)
    assert len(items) == N and ("0",) in items and (str(N - 1),) in items
    assert sum(1 for b in view.builder.built if view.renderer.HasViewProp(b.actor)) == len(view.builder.built)
    assert share(view.grab_array(), 0) > 0.05, "red triangles are on screen"


def test_a_small_document_is_still_built_at_once(view, qtbot):
    view.session.set_document(grid_doc(20))
    view.render_now()
    assert not view.building and len(drawn_items(view)) == 20


def test_an_edit_pushed_during_the_build_is_shown_after_it(view, qtbot):
    start(view, qtbot, grid_doc())
    assert view.session.push(SetField(("0", "c0", "c0"), "diffuseColor", GREEN, control="test"))
    qtbot.waitUntil(lambda: not view.building, timeout=20000)
    qtbot.waitUntil(lambda: drawn_items(view)[("0",)].material.diffuse == GREEN, timeout=20000)
    assert drawn_items(view)[("1",)].material.diffuse == RED
    merged = [b for b in view.builder.built if ("0",) in b.paths][0]
    data = merged.actor.GetMapper().GetInput().GetCellData()
    rgb, owner = vtk_to_numpy(data.GetArray("rgb")), vtk_to_numpy(data.GetArray("item"))
    assert {tuple(c) for c in rgb[owner == 0]} == {(0, 255, 0)}, "the merged actor carries the new colour"


def test_a_newer_document_supersedes_a_running_build(view, qtbot):
    finished = []
    view.build_finished.connect(lambda: finished.append(len(drawn_items(view))))
    second = grid_doc(N // 2, BLUE)
    start(view, qtbot, grid_doc(N, RED))
    view.session.set_document(second)
    qtbot.waitUntil(lambda: bool(finished) and not view.building, timeout=20000)
    qtbot.wait(300)  # the superseded worker's result, if it arrives now, must be dropped
    items = drawn_items(view)
    assert len(items) == N // 2 and all(item.material.diffuse == BLUE for item in items.values())
    assert finished == [N // 2], "only the newer document was installed"
    view.render_now()
    img = view.grab_array()
    assert share(img, 2) > 0.02 and share(img, 0) < 0.001


def test_shutdown_during_a_build_abandons_it_cleanly(qtbot):
    session = Session()
    widget = SceneView(session)
    qtbot.addWidget(widget)
    widget.show()
    qtbot.waitExposed(widget)
    finished = []
    widget.build_finished.connect(lambda: finished.append(True))
    start(widget, qtbot, grid_doc())
    worker = widget._build
    widget.shutdown()
    assert not widget.building and worker.cancelled
    assert worker.wait(20000), "the cancelled worker stops at its next check"
    qtbot.wait(100)
    assert finished == [], "an abandoned build is never installed"


def _offscreen(builder_renderer: vtk.vtkRenderer) -> vtk.vtkRenderWindow:
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetMultiSamples(0)
    win.SetSize(200, 160)
    win.AddRenderer(builder_renderer)
    return win


def _arrays(builder: SceneBuilder) -> list:
    out = []
    for b in builder.built:
        poly = b.actor.GetMapper().GetInput()
        cells = poly.GetCellData()
        out.append((b.paths, vtk_to_numpy(poly.GetPoints().GetData()).copy(),
                    *(vtk_to_numpy(cells.GetArray(name)).copy() for name in ("item", "part") if cells.GetArray(name))))
    return out


def test_prepare_in_a_worker_then_install_matches_build_scene_on_a_corpus_file(qtbot):
    files = [p for p in corpus_files() if p.stat().st_size < 200_000]
    if not files:
        pytest.skip("no corpus")
    for path in files:
        try:
            scene = evaluate(read(path))
        except Exception:
            continue
        if sum(1 for it in scene.items if len(it.cells) and it.image is None) >= 3:
            break
    else:
        pytest.skip("no corpus file with three drawable items")
    direct_renderer, worker_renderer = vtk.vtkRenderer(), vtk.vtkRenderer()
    direct = SceneBuilder(direct_renderer)
    direct.build_scene(evaluate(read(path)))
    staged = SceneBuilder(worker_renderer)
    box: dict = {}
    thread = threading.Thread(target=lambda: box.setdefault("p", staged.prepare(evaluate(read(path)))))
    thread.start()
    thread.join(30)
    assert worker_renderer.GetViewProps().GetNumberOfItems() == 0, "prepare touches no renderer"
    staged.install(box["p"])
    assert worker_renderer.GetViewProps().GetNumberOfItems() == direct_renderer.GetViewProps().GetNumberOfItems()
    a, b = _arrays(direct), _arrays(staged)
    assert len(a) == len(b) > 0
    for x, y in zip(a, b):
        assert x[0] == y[0] and all(np.array_equal(u, v) for u, v in zip(x[1:], y[1:]))
    images = []
    for renderer in (direct_renderer, worker_renderer):
        win = _offscreen(renderer)
        renderer.ResetCamera()
        win.Render()
        images.append(numpy_image(win))
        win.Finalize()
    assert images[0].std() > 0, "something was drawn"
    assert np.array_equal(images[0], images[1]), f"{path.name}: same pixels"

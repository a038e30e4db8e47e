"""Editor responsiveness benchmark (not part of the test suite).

    xvfb-run -a -s "-screen 0 1920x1080x24 -nolisten tcp" .venv/bin/python bench/editor_bench.py [--quick]

A synthetic TriMesh of 1M triangles (numpy, in memory) is opened in a
SceneView inside a shown window (1280x800 viewport, multisampling off), then:

(a) a DiffuseColor edit pushed through the session until its frame has been
    rendered (target <= 200 ms);
(b) selecting the TriMesh until the highlighted frame has been rendered
    (target <= 100 ms; the view redraws only its overlay layer over a saved
    image of the unchanged scene);
(c) opening a file of 100k small objects through the editor's background
    Loader while a 10 ms heartbeat timer runs: the longest event-loop stall
    and the time to the first frame (``bench_open_many``; skipped with
    ``--quick`` or when ``threedmf.editor.loader`` is missing).

(d) orbiting the TriMesh (camera Azimuth steps, a frame each) with the level-of-detail copy
    swapped in as during a mouse drag (target >= 20 fps), next to the full-detail frame rate;
(e) editor start to the first frame of the bundled sample in a fresh process (target <= 2.0 s),
    next to ``python -c pass`` in the same run;
(f) transform-handle drags on the TriMesh (move along an axis, rotate on a ring, scale along an axis):
    each preview frame (target <= 50 ms) next to the view's own overlay-only frame, and release to the
    undo entry (target <= 100 ms).

Each timing is the median of several runs, printed with ratios against
baselines measured in the same run: the view's own frame (a bare render of
the unchanged scene) and a bare VTK off-screen render of the same mesh.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("QT_API", "pyside6")

WIDTH, HEIGHT = 1280, 800


def sphere_trimesh(n_tri: int):
    """The render bench's sphere TriMesh of about ``n_tri`` triangles, with a DiffuseColor attribute set."""
    from threedmf.model import CATALOGUE, Node, new

    from bench.render_bench import sphere_mesh

    mesh = sphere_mesh(n_tri)
    mesh.children.append(Node(CATALOGUE["AttributeSet"], {}, [new("DiffuseColor", diffuseColor=(0.8, 0.3, 0.2))]))
    return mesh


def wait_frame(app, view, since: int, timeout: float = 10.0) -> None:
    """Spin the event loop until the view has rendered a frame after frame number ``since``, and Qt has
    handled the paint that puts it on screen."""
    deadline = time.perf_counter() + timeout
    while view.frames == since:
        app.processEvents()
        if time.perf_counter() > deadline:
            raise RuntimeError("no frame rendered")
    app.processEvents()


def median_ms(samples: list[float]) -> float:
    return statistics.median(samples) * 1000


def verdict(ms: float, target: float) -> str:
    return "MET" if ms <= target else "MISSED"


def bare_vtk_frame(item, runs: int) -> float:
    """Median off-screen render of the same triangles handed straight to VTK (normals as the view has them)."""
    import pyvista as pv
    import vtk

    poly = pv.PolyData.from_regular_faces(np.ascontiguousarray(item.points, np.float32), np.ascontiguousarray(item.cells))
    normals = vtk.vtkPolyDataNormals()
    normals.SetInputData(poly)
    normals.Update()
    mapper = vtk.vtkPolyDataMapper()
    mapper.SetInputData(normals.GetOutput())
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    renderer = vtk.vtkRenderer()
    renderer.AddActor(actor)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetMultiSamples(0)
    win.AddRenderer(renderer)
    win.SetSize(WIDTH, HEIGHT)
    renderer.ResetCamera()
    win.Render()
    times = []
    for i in range(runs):
        actor.GetProperty().SetColor(i % 2, 0.5, 0.5)
        t = time.perf_counter()
        win.Render()
        times.append(time.perf_counter() - t)
    win.Finalize()
    return median_ms(times)


def bench_trimesh(app, n_tri: int, runs: int) -> None:
    from PySide6.QtWidgets import QMainWindow
    from threedmf.editor.session import Session
    from threedmf.model import Document
    from threedmf.model.commands import SetField
    from threedmf.model.scene import evaluate
    from threedmf.widgets.scene_view import SceneView

    doc = Document(roots=[sphere_trimesh(n_tri)])
    t = time.perf_counter()
    scene = evaluate(doc)
    evaluate_ms = (time.perf_counter() - t) * 1000
    n = len(scene.items[0].cells)

    session = Session(doc)
    window = QMainWindow()
    t = time.perf_counter()
    view = SceneView(session)
    window.setCentralWidget(view)
    window.show()
    view.plotter.setFixedSize(WIDTH, HEIGHT)
    for _ in range(20):
        app.processEvents()
    view.render_now()
    open_ms = (time.perf_counter() - t) * 1000
    print(f"TriMesh {n:,} triangles in a {view.plotter.width()}x{view.plotter.height()} viewport: "
          f"open + first frame {open_ms:.0f} ms; evaluate() alone {evaluate_ms:.0f} ms")

    # baselines: the view's own frame, and a bare VTK render of the same mesh
    frames = []
    for _ in range(runs):
        t = time.perf_counter()
        view.plotter.render_window.Render()
        frames.append(time.perf_counter() - t)
    frame_ms = median_ms(frames)
    bare_ms = bare_vtk_frame(scene.items[0], runs)
    print(f"  baselines: view frame {frame_ms:.0f} ms, bare VTK off-screen frame {bare_ms:.0f} ms")

    # (a) colour edit -> frame
    colour = ("0", "c0", "c0")
    edits, updates, restyled = [], [], []
    for i in range(runs):
        rgb = (0.2 + 0.6 * (i % 2), 0.4, 0.9 - 0.6 * (i % 2))
        since = view.frames
        t = time.perf_counter()
        session.push(SetField(colour, "diffuseColor", rgb, control="bench"))
        wait_frame(app, view, since)
        edits.append(time.perf_counter() - t)
        updates.append(view.last_update_ms / 1000)
        restyled.append(view.builder.last_restyled == 1 and view.builder.last_rebuilt == 0)
    edit_ms = median_ms(edits)
    print(f"  (a) DiffuseColor edit -> frame: {edit_ms:.0f} ms (target <= 200 ms: {verdict(edit_ms, 200)}); "
          f"scene update {median_ms(updates):.0f} ms of it; {edit_ms / frame_ms:.2f}x the view frame, "
          f"{edit_ms / bare_ms:.2f}x the bare VTK frame; fast path (property swap, no rebuild) every time: {all(restyled)}")

    # (b) select -> highlighted frame
    selects, highlights = [], []
    for _ in range(runs):
        if session.selection.paths:
            since = view.frames
            session.select([])
            wait_frame(app, view, since)
        since = view.frames
        t = time.perf_counter()
        session.select([("0",)])
        wait_frame(app, view, since)
        selects.append(time.perf_counter() - t)
        highlights.append(view.highlight.last_ms / 1000)
    select_ms = median_ms(selects)
    print(f"  (b) select -> highlighted frame: {select_ms:.0f} ms (target <= 100 ms: {verdict(select_ms, 100)}); "
          f"highlight build {median_ms(highlights):.1f} ms of it ({'outline' if view.highlight.outlined else 'wireframe'} drawn over the saved scene image); "
          f"{select_ms / frame_ms:.2f}x the view frame, {select_ms / bare_ms:.2f}x the bare VTK frame")
    # (d) orbit with the level of detail, as a drag does (StartInteraction swaps the copies in)
    t = time.perf_counter()
    view.lod.wait()
    lod_wait_ms = (time.perf_counter() - t) * 1000
    camera = view.renderer.GetActiveCamera()

    def orbit_fps(frames: int = 20) -> float:
        t0 = time.perf_counter()
        for _ in range(frames):
            camera.Azimuth(3.0)
            view.plotter.render_window.Render()
        return frames / (time.perf_counter() - t0)

    full_fps = orbit_fps(10)
    view.lod.swap_in()
    copies = [copy.GetNumberOfCells() for _, _, copy in view.lod.copies.values()]
    lod_fps = orbit_fps(20)
    t = time.perf_counter()
    view.lod.restore()  # the release: full mesh back, one full frame
    release_ms = (time.perf_counter() - t) * 1000
    print(f"  (d) orbit with LOD ({copies} triangles drawn): {lod_fps:.1f} fps (target >= 20: {'met' if lod_fps >= 20 else 'NOT met'}); "
          f"full detail {full_fps:.1f} fps; release -> full frame {release_ms:.0f} ms; copy ready {lod_wait_ms:.0f} ms after asking")
    view.shutdown()
    window.close()


FIRST_FRAME = """
import sys, time
t0 = float(sys.argv[1])
from PySide6.QtWidgets import QApplication
app = QApplication([])
from threedmf.editor.main_window import MainWindow
from threedmf.editor.app import SAMPLE
w = MainWindow()
w.show()
w.file_ops.open_path(str(SAMPLE), ask=False)  # as ``3dmf edit`` opens the bundled sample
view = w.scene_view
while (view.frames == 0 or view.building) and time.time() - t0 < 60:
    app.processEvents()
print(time.time() - t0)
"""


def bench_first_frame(runs: int) -> None:
    import subprocess

    def wall(argv):
        t = time.time()
        subprocess.run(argv, check=True, capture_output=True, cwd=ROOT)
        return time.time() - t

    bare = median_ms([wall([sys.executable, "-c", "pass"]) for _ in range(runs)])
    firsts = []
    for _ in range(runs):
        out = subprocess.run([sys.executable, "-c", FIRST_FRAME, repr(time.time())], check=True, capture_output=True,
                             text=True, cwd=ROOT, env=dict(os.environ, QT_API="pyside6"))
        firsts.append(float(out.stdout.strip().splitlines()[-1]))
    first = median_ms(firsts) / 1000
    print(f"  (e) editor start -> first frame of the sample: {first:.2f} s (target <= 2.0 s: {'met' if first <= 2.0 else 'NOT met'}); "
          f"python -c pass {bare / 1000:.2f} s")


def bench_handles(app, n_tri: int) -> None:
    """(f) Drag each handle kind on the TriMesh as the mouse does (begin, 20 moves, release)."""
    from PySide6.QtCore import QPoint
    from PySide6.QtWidgets import QMainWindow
    from threedmf.editor.session import Session
    from threedmf.model import Document
    from threedmf.widgets.handles import HANDLE_PX
    from threedmf.widgets.scene_view import SceneView

    session = Session(Document(roots=[sphere_trimesh(n_tri)]))
    window = QMainWindow()
    view = SceneView(session)
    window.setCentralWidget(view)
    window.show()
    view.plotter.setFixedSize(WIDTH, HEIGHT)
    for _ in range(20):
        app.processEvents()
    view.wait_build()
    view.render_now()
    session.select([("0",)])
    for _ in range(5):
        app.processEvents()
    view.render_now()
    for mode in ("move", "rotate", "scale"):
        view.handles.set_mode(mode)
        view.render_now()
        overlay = []
        for _ in range(8):
            t = time.perf_counter()
            view._overlay_frame()
            overlay.append((time.perf_counter() - t) * 1000)
        pivot, size = view.handles._pivot, view.handles._scale
        if mode == "rotate":  # a point on the X ring
            start = view.world_to_widget(pivot + size * np.array([0.0, np.cos(0.7), np.sin(0.7)]))
        else:  # a point on the X arrow / cube
            along = (0.6 if mode == "move" else 0.8) * size
            start = view.world_to_widget(pivot + np.array([along, 0.0, 0.0]))
        handle = view.handles.hit_test(start.x(), start.y())
        if handle is None:
            print(f"  (f) {mode}: no handle under the probe point; skipped")
            continue
        view.handles.begin(handle, start)
        for k in range(1, 21):
            view.handles.update(QPoint(start.x() + 3 * k, start.y() - 2 * k))
            app.processEvents()
        frames = list(view.handles.preview_ms)
        view.handles.finish()
        preview = statistics.median(frames)
        print(f"  (f) {mode} handle drag: preview frame {preview:.1f} ms median, {max(frames):.1f} max "
              f"(target <= 50 ms: {'met' if preview <= 50 else 'NOT met'}); view's overlay frame "
              f"{statistics.median(overlay):.1f} ms; release -> undo entry {view.handles.last_release_ms:.1f} ms "
              f"(target <= 100 ms: {'met' if view.handles.last_release_ms <= 100 else 'NOT met'})")
    view.shutdown()
    window.close()


def bench_open_many(app, n_objects: int) -> None:
    """(c) Open a file of ``n_objects`` small objects as the editor does: background Loader, then the view.

    Reports the longest gap between 10 ms heartbeat ticks (an event-loop stall) while reading in the
    background, while the view builds the new document (in its own worker when the document is big),
    and while it installs the actors and draws the first frame; and the time to that first frame.
    """
    try:
        from threedmf.editor.loader import Loader
    except ImportError:
        print("  (c) not measured: threedmf.editor.loader is missing")
        return
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QMainWindow
    from threedmf.editor.session import Session
    from threedmf.widgets.scene_view import UPLOAD_BATCH, SceneView

    from bench.render_bench import make_many_objects

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "many.3dmf"
        make_many_objects(path, n_objects)
        session = Session()
        window = QMainWindow()
        view = SceneView(session)
        window.setCentralWidget(view)
        window.show()
        view.plotter.setFixedSize(WIDTH, HEIGHT)
        for _ in range(20):
            app.processEvents()
        view.render_now()  # the window has drawn its empty view before a file is opened, as in the editor
        ticks: list[float] = []
        heartbeat = QTimer()
        heartbeat.setInterval(10)
        heartbeat.timeout.connect(lambda: ticks.append(time.perf_counter()))
        loader = Loader()
        got: dict = {}
        loader.finished.connect(lambda doc: got.setdefault("doc", (doc, time.perf_counter())))
        marks: dict[str, float] = {}
        view.build_finished.connect(lambda: marks.setdefault("built", time.perf_counter()))
        heartbeat.start()
        t0 = time.perf_counter()
        loader.load(str(path))
        while "doc" not in got:
            app.processEvents()
            if time.perf_counter() - t0 > 300:
                raise RuntimeError("loading did not finish")
        doc, t_loaded = got["doc"]
        session.set_document(doc)  # the view starts its build from a zero-delay timer
        while not view.building and "built" not in marks:
            app.processEvents()
        background = view.building
        t_build = time.perf_counter()
        while view.building:
            app.processEvents()
            if time.perf_counter() - t0 > 300:
                raise RuntimeError("building did not finish")
        t_frame = marks.get("built", time.perf_counter())  # build_finished comes after the first frame
        for _ in range(5):
            app.processEvents()
        time.sleep(0.03)  # one more tick after the first frame
        app.processEvents()
        heartbeat.stop()

        def stall(start: float, stop: float) -> float:
            inside = [t for t in ticks if start < t < stop]
            return max(np.diff([start] + inside + [stop]), default=0.0) * 1000

        before = max([t for t in ticks if t < t_frame], default=t_loaded)
        after = min([t for t in ticks if t > t_frame], default=time.perf_counter())
        plain = []
        for _ in range(3):
            t = time.perf_counter()
            view.plotter.render_window.Render()
            plain.append(time.perf_counter() - t)
        print(f"  (c) baseline: one frame of the loaded scene costs {median_ms(plain):.0f} ms (every frame of it "
              f"does, orbiting too); its GPU upload runs before, in batches of {UPLOAD_BATCH:,} cells")
        print(f"  (c) {n_objects:,} objects: read in the background {t_loaded - t0:.2f} s (longest stall "
              f"{stall(t0, t_loaded):.0f} ms); view built {'in a worker' if background else 'on the UI thread'} "
              f"in {before - t_loaded:.2f} s (longest stall {stall(t_loaded, before):.0f} ms); install + first frame "
              f"{(after - before) * 1000:.0f} ms (install {view.last_update_ms:.0f} ms); first frame "
              f"{t_frame - t0:.2f} s after starting ({len(view.builder.built)} actors)")
        loader.wait()
        view.shutdown()
        window.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100k triangles, 3 runs, no 100k-object file")
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--open-only", action="store_true", help="only (c): open the 100k-object file")
    parser.add_argument("--objects", type=int, default=100_000, help="objects in the (c) file")
    args = parser.parse_args()
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance() or QApplication(sys.argv)
    runs = 3 if args.quick else args.runs
    if not args.open_only:
        bench_first_frame(runs)
        bench_trimesh(app, 100_000 if args.quick else 1_000_000, runs)
        bench_handles(app, 100_000 if args.quick else 1_000_000)
    if not args.quick:
        bench_open_many(app, args.objects)


if __name__ == "__main__":
    main()

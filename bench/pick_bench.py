"""Picking latency benchmark (not part of the test suite).

    xvfb-run -a -s "-screen 0 1920x1080x24 -nolisten tcp" .venv/bin/python bench/pick_bench.py [--quick]

A synthetic TriMesh of 1M triangles (a sphere) is shown in the editor's 3D
view (1280x800) beside a hit list.  A real mouse click (press and release
sent to the viewport) is timed until the hit list shows the hits, median of
several clicks at different places, for object picks (the file's styles: no
PickPartsStyle) and for part picks (faces, edges, vertices forced from the
toolbar).  Targets: 50 ms for objects, 100 ms for parts.

Baselines measured in the same run: the model's ``pick_ray`` alone on the
same mesh (the hit test without Qt), and one frame of the view.  The cold
cost of building the mesh's pick index (done in the background after the
scene is built) is printed separately.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("QT_API", "pyside6")

WIDTH, HEIGHT = 1280, 800


def median_ms(samples) -> float:
    return statistics.median(samples) * 1000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100k triangles")
    parser.add_argument("--clicks", type=int, default=9)
    args = parser.parse_args()
    from PySide6.QtCore import QPoint, Qt
    from PySide6.QtTest import QTest
    from PySide6.QtWidgets import QApplication, QMainWindow, QSplitter

    app = QApplication.instance() or QApplication(sys.argv)
    from bench.editor_bench import sphere_trimesh
    from threedmf.editor.session import Session
    from threedmf.model import Document
    from threedmf.model.pick import clear_cache, pick_index, pick_ray
    from threedmf.widgets.hit_list import HitList
    from threedmf.widgets.scene_view import SceneView

    n_tri = 100_000 if args.quick else 1_000_000
    doc = Document(roots=[sphere_trimesh(n_tri)])
    session = Session(doc)
    window = QMainWindow()
    split = QSplitter()
    view = SceneView(session)
    hits = HitList(session)
    split.addWidget(view)
    split.addWidget(hits)
    window.setCentralWidget(split)
    view.picking.hits_changed.connect(lambda found, where: hits.set_hits(found, where))
    window.show()
    view.plotter.setFixedSize(WIDTH, HEIGHT)
    for _ in range(20):
        app.processEvents()
    view.render_now()
    view.wait_build()
    item = view.builder.scene.items[0]
    print(f"TriMesh {len(item.cells):,} triangles in a {view.plotter.width()}x{view.plotter.height()} viewport")

    clear_cache()
    t = time.perf_counter()
    pick_index(item).intersect(np.zeros(3), np.array([0.0, 0.0, 1.0]))
    print(f"  cold pick index (Morton-sorted chunks of triangles, built in the background after loading): "
          f"{(time.perf_counter() - t) * 1000:.0f} ms")

    # points on the sphere's silhouette-free middle, spread over the image
    centre = view.world_to_widget((0.0, 0.0, 0.0))
    rng = np.random.default_rng(2)
    spots = [QPoint(centre.x() + int(dx), centre.y() + int(dy)) for dx, dy in rng.uniform(-120, 120, (args.clicks, 2))]

    # baseline: the model's hit test alone, for the same rays
    from threedmf.widgets.picking import ray_at

    dpr = view.plotter.devicePixelRatioF()
    rays = [ray_at(view.renderer, p.x() * dpr, p.y() * dpr) for p in spots]
    model_obj, model_part = [], []
    for origin, direction, tol, slope in rays:
        t = time.perf_counter()
        pick_ray(view.builder.scene, origin, direction, tolerance=tol, slope=slope)
        model_obj.append(time.perf_counter() - t)
        t = time.perf_counter()
        pick_ray(view.builder.scene, origin, direction, mode="edge", tolerance=tol, slope=slope)
        model_part.append(time.perf_counter() - t)
    frames = []
    for _ in range(3):
        t = time.perf_counter()
        view.plotter.render_window.Render()
        frames.append(time.perf_counter() - t)
    print(f"  baselines: model pick_ray alone {median_ms(model_obj):.1f} ms (object), {median_ms(model_part):.1f} ms "
          f"(edge); one view frame {median_ms(frames):.0f} ms")

    def clicks(mode: str) -> tuple[float, float]:
        view.picking.set_mode(mode)
        to_list, to_frame = [], []
        for p in spots:
            if session.selection.paths:  # start from nothing selected, so every click draws its selection
                frames_before = view.frames
                session.select([])
                while view.frames == frames_before:
                    app.processEvents()
            shown = []
            hits.model.modelReset.connect(lambda: shown.append(time.perf_counter()))
            frames_before = view.frames
            t = time.perf_counter()
            QTest.mouseClick(view.plotter, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, p)
            deadline = time.perf_counter() + 10
            while not shown or view.frames == frames_before:
                app.processEvents()
                if time.perf_counter() > deadline:
                    raise RuntimeError("the click gave no hit list or no frame")
            to_frame.append(time.perf_counter() - t)
            to_list.append(shown[0] - t)
            hits.model.modelReset.disconnect()
            assert hits.hits and hits.hits[0].part == ("object" if mode == "file" else mode), hits.hits[:1]
        return median_ms(to_list), median_ms(to_frame)

    for mode, label, target in (("file", "object picks", 50), ("face", "face picks", 100), ("edge", "edge picks", 100),
                                ("vertex", "vertex picks", 100)):
        listed, framed = clicks(mode)
        verdict = "MET" if listed <= target else "MISSED"
        print(f"  {label:12s}: click -> hit list {listed:5.1f} ms (target <= {target} ms: {verdict}); "
              f"-> selection drawn {framed:5.1f} ms; {listed / max(median_ms(model_obj), 1e-3):.1f}x the model pick alone")
    view.shutdown()
    window.close()


if __name__ == "__main__":
    main()

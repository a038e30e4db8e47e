"""Rendering benchmark (not part of the test suite).

    python bench/render_bench.py [--quick]

1. A binary TriMesh of 1M triangles: time from starting to read it to the
   first rendered frame (read, evaluate, build actors, render), then the
   frame time while orbiting (10 frames).
2. A scene of 10k small objects (each a Box or Triangle in its own container
   with its own colour): evaluation and actor-building time per object.

3. Start-up (``--startup``, or first by default): wall time of ``3dmf render`` of the bundled
   sample in a fresh process (target <= 1.0 s when the machine is idle), next to same-run
   baselines: ``python -c pass`` and importing only the VTK modules the render path loads;
   and ``3dmf pick`` (no render window) and a 2-file ``3dmf render a b -o folder/``.

Rendering is off-screen (EGL without a display), 1280x800, multisampling off,
as in the editor's view. A same-run baseline renders the same triangles
handed straight to VTK from numpy (no 3DMF reading or evaluation).
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


def sphere_mesh(n_tri: int):
    """A TriMesh node of about ``n_tri`` triangles on a unit sphere (numpy-built)."""
    from threedmf.model import new

    side = int(np.sqrt(n_tri / 2)) + 1
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, side), np.linspace(0.1, np.pi - 0.1, side), indexing="ij")
    pts = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1).reshape(-1, 3).astype(np.float32)
    r, c = np.meshgrid(np.arange(side - 1), np.arange(side - 1), indexing="ij")
    a = (r * side + c).reshape(-1)
    tris = np.concatenate([np.stack([a, a + side, a + 1], 1), np.stack([a + 1, a + side, a + side + 1], 1)])[:n_tri]
    return new("TriMesh", numTriangles=len(tris), numPoints=len(pts), triangles=tris.astype(np.uint32), points=pts,
               bBoxMin=(-1.0, -1.0, -1.0), bBoxMax=(1.0, 1.0, 1.0))


def make_trimesh_file(path: Path, n_tri: int) -> None:
    from threedmf.io import write
    from threedmf.model import Document

    write(Document(roots=[sphere_mesh(n_tri)]), path)


def make_many_objects(path: Path, n: int) -> None:
    from threedmf.io import write
    from threedmf.model import CATALOGUE, Document, Node, new

    rng = np.random.default_rng(3)
    roots = []
    for i in range(n):
        colour = new("DiffuseColor", diffuseColor=tuple(float(x) for x in rng.random(3)))
        attrs = Node(CATALOGUE["AttributeSet"], {}, [colour])
        x, y = (i % 100) * 1.5, (i // 100) * 1.5
        if i % 2:
            geom = new("Box", origin=(x, y, 0.0))
        else:
            geom = new("Triangle", vertices=np.array([[x, y, 0], [x + 1, y, 0], [x, y + 1, 0]], np.float32))
        geom.children.append(attrs)
        roots.append(geom)
    write(Document(roots=roots), path)


def window(width=1280, height=800):
    import vtk

    renderer = vtk.vtkRenderer()
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetMultiSamples(0)
    win.AddRenderer(renderer)
    win.SetSize(width, height)
    return renderer, win


def orbit(renderer, win, frames=10) -> float:
    cam = renderer.GetActiveCamera()
    times = []
    for _ in range(frames):
        cam.Azimuth(360 / frames)
        t = time.perf_counter()
        win.Render()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def bench_trimesh(path: Path) -> None:
    import vtk  # noqa: F401  (loaded before timing, as the editor has it loaded)

    from threedmf.io import read
    from threedmf.model.scene import evaluate
    from threedmf.widgets.scene_builder import SceneBuilder
    from threedmf.widgets.scene_vtk import set_camera

    t0 = time.perf_counter()
    doc = read(path)
    t1 = time.perf_counter()
    scene = evaluate(doc)
    t2 = time.perf_counter()
    renderer, win = window()
    SceneBuilder(renderer).build_scene(scene)
    set_camera(renderer, scene, "iso", 1280, 800)
    t3 = time.perf_counter()
    win.Render()
    t4 = time.perf_counter()
    frame = orbit(renderer, win)
    n = sum(len(i.cells) for i in scene.items)
    print(f"TriMesh {n:,} triangles: read {t1 - t0:.3f} s, evaluate {t2 - t1:.3f} s, build {t3 - t2:.3f} s, "
          f"first render {t4 - t3:.3f} s -> first frame {t4 - t0:.3f} s after starting to read (target <= 1.5 s: "
          f"{'MET' if t4 - t0 <= 1.5 else 'MISSED'})")
    print(f"  orbiting: {frame * 1000:.0f} ms per frame = {1 / frame:.1f} fps (target >= 5 fps: {'MET' if frame <= 0.2 else 'MISSED'})")
    # baseline: the same triangles straight from numpy into VTK
    import pyvista as pv
    import vtk as _vtk

    item = scene.items[0]
    tb = time.perf_counter()
    poly = pv.PolyData.from_regular_faces(item.points.astype(np.float32), item.cells)
    mapper = _vtk.vtkPolyDataMapper()
    mapper.SetInputData(poly)
    actor = _vtk.vtkActor()
    actor.SetMapper(mapper)
    r2, w2 = window()
    r2.AddActor(actor)
    r2.ResetCamera()
    w2.Render()
    base = time.perf_counter() - tb
    print(f"  baseline (numpy -> VTK, no 3DMF, no normals): first frame {base:.3f} s; ours is x{(t4 - t1) / base:.1f} of it "
          f"after the read; orbit {orbit(r2, w2) * 1000:.0f} ms per frame")


def bench_many(path: Path) -> None:
    from threedmf.io import read
    from threedmf.model.scene import evaluate
    from threedmf.widgets.scene_builder import SceneBuilder

    doc = read(path)
    n = len(doc.roots)
    t0 = time.perf_counter()
    scene = evaluate(doc)
    t1 = time.perf_counter()
    renderer, win = window()
    builder = SceneBuilder(renderer)
    builder.build_scene(scene)
    actors = builder.built
    t2 = time.perf_counter()
    renderer.ResetCamera()
    win.Render()
    t3 = time.perf_counter()
    per = (t2 - t0) / n * 1e6
    print(f"{n:,} small objects: evaluate {t1 - t0:.3f} s, build {t2 - t1:.3f} s ({len(actors)} actors) = "
          f"{per:.0f} us per object (target <= 50 us: {'MET' if per <= 50 else 'MISSED'}); first render {t3 - t2:.3f} s")


SAMPLE = ROOT / "editor" / "samples" / "sample.3dmf"
VTK_ONLY = ("import vtkmodules.vtkCommonCore, vtkmodules.vtkCommonDataModel, vtkmodules.vtkRenderingCore, "
            "vtkmodules.vtkRenderingOpenGL2, vtkmodules.vtkFiltersCore, vtkmodules.vtkIOImage")


def wall_s(argv: list[str], runs: int = 5) -> float:
    """Median wall time of a fresh process running ``argv`` (seconds)."""
    import statistics
    import subprocess

    times = []
    for _ in range(runs):
        t = time.perf_counter()
        subprocess.run(argv, check=True, capture_output=True, cwd=ROOT)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def bench_startup(runs: int) -> None:
    py = sys.executable
    folder = Path(tempfile.mkdtemp(prefix="3dmf-startup-bench-"))
    second = folder / "copy.3dmf"
    second.write_bytes(SAMPLE.read_bytes())
    bare = wall_s([py, "-c", "pass"], runs)
    vtk_only = wall_s([py, "-c", VTK_ONLY], runs)
    render = wall_s([py, "-m", "threedmf.editor.cli", "render", str(SAMPLE), "-o", str(folder / "s.png")], runs)
    two = wall_s([py, "-m", "threedmf.editor.cli", "render", str(SAMPLE), str(second), "-o", str(folder / "out") + "/"], runs)
    pick = wall_s([py, "-m", "threedmf.editor.cli", "pick", str(SAMPLE), "--at", "400,300"], runs)
    verdict = "met" if render <= 1.0 else "NOT met"
    print(f"start-up (median of {runs} fresh processes): 3dmf render sample {render:.2f} s (target <= 1.0 s: {verdict}); "
          f"baselines: python -c pass {bare:.2f} s, the render path's VTK modules alone {vtk_only:.2f} s")
    print(f"  3dmf render of 2 files into a folder {two:.2f} s ({two - render:+.2f} s for the second file); "
          f"3dmf pick (camera ray, no render window) {pick:.2f} s")
    for f in sorted(folder.rglob("*"), reverse=True):
        f.rmdir() if f.is_dir() else f.unlink()
    folder.rmdir()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="100k triangles and 1k objects")
    ap.add_argument("--startup", action="store_true", help="only the start-up figures (3dmf render/pick of the sample)")
    args = ap.parse_args()
    bench_startup(3 if args.quick else 5)
    if args.startup:
        return
    folder = Path(tempfile.mkdtemp(prefix="3dmf-render-bench-"))
    big, many = folder / "trimesh.3dmf", folder / "many.3dmf"
    make_trimesh_file(big, 100_000 if args.quick else 1_000_000)
    make_many_objects(many, 1_000 if args.quick else 10_000)
    bench_trimesh(big)
    bench_many(many)
    for f in folder.iterdir():
        f.unlink()
    folder.rmdir()


if __name__ == "__main__":
    main()

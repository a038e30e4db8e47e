"""Start-up paths stay light: no matplotlib, no render window for ``3dmf pick``, several files per render.

Why subprocesses: ``sys.modules`` of the test process holds whatever earlier tests imported; a fresh
interpreter shows exactly what one command or one main window pulls in.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("vtkmodules")
pytest.importorskip("pyvista")

SAMPLE = Path(__file__).resolve().parents[1] / "editor" / "samples" / "sample.3dmf"
HEAVY = ("matplotlib", "pyvista.plotting", "pyvistaqt", "vtkmodules.all")

PROBE = """
import json, sys
from threedmf.editor.cli import main
code = main(sys.argv[1:])
print(json.dumps({"code": code, "loaded": [m for m in %r if m in sys.modules]}))
""" % (HEAVY,)


def probe(*args: str) -> dict:
    done = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_render_imports_neither_matplotlib_nor_all_of_vtk(tmp_path):
    result = probe("render", str(SAMPLE), "-o", str(tmp_path / "s.png"))
    assert result == {"code": 0, "loaded": []}
    assert (tmp_path / "s.png").read_bytes().startswith(b"\x89PNG")


def test_render_of_several_files_writes_each_into_the_folder(tmp_path):
    second = tmp_path / "second.3dmf"
    second.write_bytes(SAMPLE.read_bytes())
    out = tmp_path / "images"  # made by the command
    result = probe("render", str(SAMPLE), str(second), "-o", str(out) + "/", "--size", "64x48")
    assert result["code"] == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["sample.png", "second.png"]
    assert all((out / n).read_bytes().startswith(b"\x89PNG") for n in names)


def test_a_single_render_into_an_existing_folder_named_without_slash_is_still_refused(tmp_path):
    result = probe("render", str(SAMPLE), "-o", str(tmp_path))
    assert result["code"] == 2


def test_pick_needs_no_render_window_and_hits_what_the_rendered_camera_shows(monkeypatch):
    """The pick ray from the camera alone equals the ray through the same pixel of a real render window."""
    import numpy as np
    from threedmf.editor.cli import _load
    from threedmf.model.scene import evaluate
    from threedmf.widgets import offscreen
    from threedmf.widgets.picking import ray_at
    from threedmf.widgets.vtk_light import vtk

    doc = _load(str(SAMPLE))
    scene = evaluate(doc)
    expected = {}
    for view in ("file", "iso", "top"):
        renderer, window, _ = offscreen._stage(doc, (160, 90), view, False, scene)
        expected[view] = [ray_at(renderer, x, y) for x, y in ((0, 0), (80, 45), (159, 89))]
        window.Finalize()

    def no_window(*_a, **_k):
        raise AssertionError("3dmf pick made a render window")

    monkeypatch.setattr(vtk, "vtkRenderWindow", no_window)
    for view, rays in expected.items():
        camera = offscreen.pick_camera(scene, view, 160, 90)
        from threedmf.widgets.picking import camera_ray
        for (x, y), ray in zip(((0, 0), (80, 45), (159, 89)), rays):
            got = camera_ray(camera, 160, 90, x, y)
            for a, b in zip(got, ray):
                assert np.allclose(a, b, rtol=1e-9, atol=1e-9), (view, x, y)
        offscreen.pick(doc, 80, 45, (160, 90), view, scene=scene)  # the whole path, window-free
    with pytest.raises(ValueError, match="outside"):
        offscreen.pick(doc, 160, 0, (160, 90), "iso", scene=scene)


def test_pick_process_loads_no_plotting_modules():
    result = probe("pick", str(SAMPLE), "--at", "400,300", "--view", "iso")
    assert result == {"code": 0, "loaded": []}


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="the main window needs an X server (run under xvfb-run)")
def test_main_window_imports_no_matplotlib():
    code = """
import json, sys
from PySide6.QtWidgets import QApplication
app = QApplication([])
from threedmf.editor.main_window import MainWindow
w = MainWindow()
w.show(); app.processEvents()
print(json.dumps([m for m in ("matplotlib", "pyvista.plotting", "pyvistaqt") if m in sys.modules]))
w.close()
"""
    env = dict(os.environ, QT_API="pyside6")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(done.stdout.strip().splitlines()[-1]) == []

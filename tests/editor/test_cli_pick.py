"""``3dmf pick``: hits under a pixel of the image the file's camera shows, as a user runs it."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("vtk")
pytest.importorskip("pyvista")

# A 200 x 100 image of an orthographic camera looking down -z over x in [-2, 2], y in [-1, 1]; a TriMesh
# square (tagged pick ID 7, faces reported) on the left and a Box (pick ID 9) on the right, nearer.
SCENE = """3DMetafile ( 1 6 Normal toc> )
Container ( ViewHints ( )
  Container ( OrthographicCamera ( -2 1 2 -1 ) CameraPlacement ( 0 0 10  0 0 0  0 1 0 ) CameraRange ( 1 100 ) )
  ImageDimensions ( 200 100 ) )
PickIDStyle ( 7 )
PickPartsStyle ( Face )
TriMesh ( 2 0 0 0 4 0  0 1 2  0 2 3  -1.8 -0.8 0  -0.2 -0.8 0  -0.2 0.8 0  -1.8 0.8 0  -1.8 -0.8 0 -0.2 0.8 0 False )
PickIDStyle ( 9 )
Box ( 1 0 0  0 1 0  0 0 1  0.5 -0.5 1 )
"""


def run(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "threedmf.editor.cli", "pick", *map(str, args)], capture_output=True,
                          text=True, timeout=120)


@pytest.fixture
def scene(tmp_path) -> Path:
    path = tmp_path / "scene.3dmf"
    path.write_text(SCENE)
    return path


def test_json_hit_with_the_files_pick_id_and_parts(scene):
    # pixel (30, 30): x = -2 + 30.5 / 50 = -1.39, y = 1 - 30.5 / 50 = 0.39: above the diagonal, face 1
    result = run(scene, "--at", "30,30", "--json")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 1
    hit = json.loads(lines[0])
    assert set(hit) == {"path", "type", "pick_id", "part", "index", "vertices", "position", "distance"}
    assert (hit["path"], hit["type"], hit["pick_id"], hit["part"], hit["index"], hit["vertices"]) == \
        ("3", "TriMesh", 7, "face", 1, [0, 2, 3])
    assert hit["position"] == pytest.approx([-1.39, 0.39, 0.0]) and hit["distance"] == pytest.approx(10.0)


def test_plain_lines_nearest_first_and_the_pick_id_filter(scene):
    result = run(scene, "--at", "130,50", "--mode", "face")  # x = 0.61, y = -0.01: on the Box's front face
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 1, "the Box hides nothing: the TriMesh is further left"
    fields = lines[0].split("\t")
    # the front face (+z, Quesa's face 2) with its four corners, numbered by first appearance
    assert fields == ["5", "Box", "pick_id 9", "face 2 vertices 1,7,6,2", "at 0.61 -0.01 2", "distance 8"]
    assert run(scene, "--at", "130,50", "--pick-id", "7").stdout == ""  # only pick ID 7: the Box does not count
    assert run(scene, "--at", "130,50", "--pick-id", "9", "--json").stdout.count("\n") == 1


def test_no_hit_prints_nothing_and_bad_pixels_are_one_line(scene):
    nothing = run(scene, "--at", "199,0")
    assert nothing.returncode == 0 and nothing.stdout == "" and nothing.stderr == ""
    outside = run(scene, "--at", "200,10")
    assert outside.returncode == 2 and "outside the 200x100 image" in outside.stderr
    assert len(outside.stderr.strip().splitlines()) == 1 and "Traceback" not in outside.stderr
    bad = run(scene, "--at", "ten,10")
    assert bad.returncode == 2 and "expected X,Y" in bad.stderr


def test_size_defaults_to_800x600_without_image_dimensions(tmp_path):
    path = tmp_path / "plain.3dmf"
    path.write_text("3DMetafile ( 1 6 Normal toc> )\nBox ( )\n")
    assert run(path, "--at", "799,599").returncode == 0
    assert run(path, "--at", "800,10").returncode == 2
    centre = run(path, "--at", "400,300", "--json")
    assert json.loads(centre.stdout)["type"] == "Box", "the fitted default view looks at the box"

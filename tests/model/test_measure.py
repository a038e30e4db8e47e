"""Measure: distance of two points, angle of three, vertex snapping, the status text."""
from __future__ import annotations

import math

import numpy as np

from threedmf.io import read_bytes
from threedmf.model.measure import Measurement, angle, distance, point_of_hit
from threedmf.model.pick import pick_ray
from threedmf.model.scene.evaluate import evaluate


def test_distance_and_angle_values():
    assert distance((0, 0, 0), (3, 4, 0)) == 5.0
    assert math.isclose(angle((1, 0, 0), (0, 0, 0), (0, 2, 0)), 90.0)
    assert math.isclose(angle((1, 0, 0), (0, 0, 0), (1, 1, 0)), 45.0)
    assert angle((0, 0, 0), (0, 0, 0), (1, 0, 0)) == 0.0


def test_measurement_collects_points_and_says_so():
    m = Measurement()
    assert m.text() == "Measure: pick a point"
    m.add((0, 0, 0))
    assert "pick another" in m.text() and m.distance is None
    m.add((3, 4, 0))
    assert m.distance == 5.0 and m.text() == "Measure: distance 5"
    m.add((3, 0, 0))
    assert math.isclose(m.angle, math.degrees(math.atan2(3, 4)))
    assert m.text().startswith("Measure: angle 36.87°") and "arms 5, 4" in m.text()
    m.add((1, 1, 1))
    assert len(m.points) == 1, "a fourth pick starts again"


def test_a_picked_vertex_snaps_and_a_face_pick_is_the_hit_position():
    doc = read_bytes(b"3DMetafile ( 1 6 Normal toc> )\nTranslate ( 1 0 0 )\n"
                     b"TriMesh ( 1 0 0 0 3 0  0 1 2  0 0 0 2 0 0 0 2 0  0 0 0 2 2 0 False )\n")
    scene = evaluate(doc)
    hit = pick_ray(scene, (1.05, 0.05, 5), (0, 0, -1), mode="vertex")[0]
    assert hit.part == "vertex" and hit.index == 0
    assert point_of_hit(scene, hit).tolist() == [1, 0, 0], "snapped to the vertex, in world space"
    face = pick_ray(scene, (1.5, 0.5, 5), (0, 0, -1), mode="face")[0]
    assert np.allclose(point_of_hit(scene, face), (1.5, 0.5, 0))

"""Measuring in the scene (issue 12 point 3): the distance of two points, the angle at the middle one of three.

Pure model: points are world positions; :func:`point_of_hit` turns a pick hit
into one (a vertex snaps to the vertex, anything else is where the ray hit).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .scene.drawitem import Scene


def distance(a, b) -> float:
    """Euclidean distance of two world points."""
    return float(np.linalg.norm(np.asarray(b, np.float64) - np.asarray(a, np.float64)))


def angle(a, b, c) -> float:
    """The angle a-b-c at ``b`` in degrees (0 when an arm has no length)."""
    u = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    v = np.asarray(c, np.float64) - np.asarray(b, np.float64)
    nu, nv = np.linalg.norm(u), np.linalg.norm(v)
    if nu == 0 or nv == 0:
        return 0.0
    return float(np.degrees(np.arccos(np.clip(np.dot(u, v) / (nu * nv), -1.0, 1.0))))


def point_of_hit(scene: Scene | None, hit) -> np.ndarray:
    """The world point a pick adds: a picked vertex's own position (snapped), else the ray's hit position."""
    if hit.part == "vertex" and scene is not None and 0 <= hit.item < len(scene.items) and hit.index is not None:
        item = scene.items[hit.item]
        rows = np.flatnonzero(np.asarray(item.point_parts) == hit.index)
        if rows.size:
            return np.asarray(item.points[rows[0]], np.float64).copy()
    return np.asarray(hit.position, np.float64)


@dataclass
class Measurement:
    """Up to three points picked in order; a fourth starts a new measurement."""

    points: list[np.ndarray] = field(default_factory=list)

    def add(self, point) -> None:
        if len(self.points) >= 3:
            self.points.clear()
        self.points.append(np.asarray(point, np.float64).reshape(3))

    def clear(self) -> None:
        self.points.clear()

    @property
    def distance(self) -> float | None:
        """Distance of the last two points (of the first two when only two)."""
        return distance(self.points[-2], self.points[-1]) if len(self.points) >= 2 else None

    @property
    def angle(self) -> float | None:
        return angle(*self.points) if len(self.points) == 3 else None

    def text(self) -> str:
        """The status bar's line."""
        n = len(self.points)
        if n == 0:
            return "Measure: pick a point"
        if n == 1:
            p = self.points[0]
            return f"Measure: point ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}); pick another"
        if n == 2:
            return f"Measure: distance {self.distance:.6g}"
        d1 = distance(self.points[0], self.points[1])
        d2 = distance(self.points[1], self.points[2])
        return f"Measure: angle {self.angle:.4g}° (arms {d1:.6g}, {d2:.6g})"

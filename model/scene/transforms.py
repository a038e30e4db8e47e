"""4x4 matrices of the transform objects (row-vector convention, as 3DMF stores them).

A point ``p`` (a row ``[x y z 1]``) maps to ``p @ M``; translation sits in the
fourth row.  Each transform type is one entry of ``MATRIX_OF``.

Every function returns a 4x4 matrix for any input: an angle or axis that is
not finite gives a matrix that is not finite (the evaluator reports and skips
it), a zero rotation axis or quaternion gives the identity.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

IDENTITY = np.eye(4)


def translate(v) -> np.ndarray:
    m = np.eye(4)
    m[3, :3] = v
    return m


def scale(v) -> np.ndarray:
    return np.diag([v[0], v[1], v[2], 1.0])


def rotate_axis(axis: int, radians: float) -> np.ndarray:
    """Rotation about X, Y or Z (``axis`` 0, 1, 2; other numbers wrap), counter-clockwise looking down the axis."""
    c, s = _cos_sin(radians)
    m = np.eye(4)
    i, j = [(1, 2), (2, 0), (0, 1)][int(axis) % 3]
    m[i, i] = c
    m[i, j] = s
    m[j, i] = -s
    m[j, j] = c
    return m


def rotate_about_vector(v, radians: float) -> np.ndarray:
    v = np.asarray(v, np.float64).reshape(3)
    with np.errstate(all="ignore"):
        n = float(np.linalg.norm(v))
    if n == 0:
        return np.eye(4)
    if not math.isfinite(n):
        return np.full((4, 4), np.nan)
    x, y, z = v / n
    c, s = _cos_sin(radians)
    t = 1 - c
    r = np.array([[t * x * x + c, t * x * y + s * z, t * x * z - s * y],
                  [t * x * y - s * z, t * y * y + c, t * y * z + s * x],
                  [t * x * z + s * y, t * y * z - s * x, t * z * z + c]])
    m = np.eye(4)
    m[:3, :3] = r
    return m


def _cos_sin(radians) -> tuple[float, float]:
    r = float(radians)
    if not math.isfinite(r):
        return math.nan, math.nan
    return math.cos(r), math.sin(r)


def about_point(rotation: np.ndarray, origin) -> np.ndarray:
    return translate(-np.asarray(origin, np.float64)) @ rotation @ translate(origin)


def quaternion(q) -> np.ndarray:
    w, x, y, z = (float(c) for c in q)
    with np.errstate(all="ignore"):
        n = float(np.sqrt(np.float64(w) ** 2 + x * x + y * y + z * z)) or 1.0
    w, x, y, z = w / n, x / n, y / n, z / n
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)],
                  [2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)],
                  [2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = r
    return m


MATRIX_OF: dict[str, Callable[[dict], np.ndarray]] = {
    "Translate": lambda f: translate(f["translate"]),
    "Scale": lambda f: scale(f["scale"]),
    "Matrix": lambda f: np.asarray(f["matrix"], np.float64).reshape(4, 4),
    "Rotate": lambda f: rotate_axis(int(f["axis"]), f["radians"]),
    "RotateAboutPoint": lambda f: about_point(rotate_axis(int(f["axis"]), f["radians"]), f["origin"]),
    "RotateAboutAxis": lambda f: about_point(rotate_about_vector(f["orientation"], f["radians"]), f["origin"]),
    "Quaternion": lambda f: quaternion(f["quaternion"]),
}


def apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Transform (n, 3) points by a row-vector matrix (homogeneous divide when the matrix projects)."""
    p = np.asarray(points, np.float64)
    if _is_identity(matrix):
        return p  # most geometry sits under no transform: skip a pass over a million points
    out = p @ matrix[:3, :3] + matrix[3, :3]
    if matrix[0, 3] or matrix[1, 3] or matrix[2, 3] or matrix[3, 3] != 1.0:  # a projective matrix
        w = p @ matrix[:3, 3] + matrix[3, 3]
        out = out / np.where(w == 0, 1.0, w)[:, None]
    return out


def apply_vectors(matrix: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Normals transform by the inverse transpose (row vectors: n @ inv(M)^T)."""
    m = matrix[:3, :3]
    if _is_identity(matrix):
        out = np.array(vectors, np.float64)
    else:
        try:
            inv_t = np.linalg.inv(m).T
        except np.linalg.LinAlgError:
            inv_t = m
        out = np.asarray(vectors, np.float64) @ inv_t
    norm = np.linalg.norm(out, axis=1, keepdims=True)
    return out / np.where(norm == 0, 1.0, norm)


_IDENTITY = np.eye(4)


def _is_identity(matrix: np.ndarray) -> bool:
    return matrix.shape == (4, 4) and bool(np.array_equal(matrix, _IDENTITY))

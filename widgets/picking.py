"""Rays through pixels of a VTK view, for the model's pick semantics.

The hit test itself is pure model (``threedmf.model.pick``) so that the
command line, scripts and the editor agree; this module only turns a pixel
of a renderer (top-left origin, as Qt and images count) into a world ray and
the size of a pixel along it, which sets the reach for lines, points, edges
and vertices.
"""
from __future__ import annotations

import math

import numpy as np

from .vtk_light import vtk

PIXEL_REACH = 3.0  # pixels within which a line, point, edge or vertex counts as under the cursor


def ray_at(renderer: vtk.vtkRenderer, x: float, y: float) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(origin, unit direction, tolerance, slope) of the ray through the centre of pixel (x, y).

    ``tolerance + slope * distance`` is the world size of :data:`PIXEL_REACH`
    pixels at that distance along the ray.
    """
    vw, vh = renderer.GetSize()
    ox, oy = renderer.GetOrigin()
    win_h = renderer.GetRenderWindow().GetSize()[1]
    return camera_ray(renderer.GetActiveCamera(), vw, vh, x, y, origin=(ox, oy), window_height=win_h)


def camera_ray(cam: vtk.vtkCamera, width: int, height: int, x: float, y: float, *,
               origin: tuple[int, int] = (0, 0), window_height: int | None = None) -> tuple[np.ndarray, np.ndarray, float, float]:
    """:func:`ray_at` from the camera alone: a viewport of ``width`` x ``height`` pixels at ``origin``
    (bottom left, VTK's display counting) in a window ``window_height`` pixels tall (default: the viewport's).

    Why apart: ``3dmf pick`` needs only the camera's matrices, and a render window (an OpenGL context on
    EGL or X) costs more than the whole hit test.  The arithmetic is numpy on the camera's parameters.
    """
    vw, vh = max(int(width), 1), max(int(height), 1)
    ox, oy = origin
    win_h = vh if window_height is None else int(window_height)
    # the pixel centre in normalised device coordinates, as OpenGL rasterises (VTK's own display
    # conversion spans width - 1 pixels and would be up to half a pixel off at the borders)
    ndc_x = 2.0 * (x - ox + 0.5) / vw - 1.0
    ndc_y = 2.0 * ((win_h - 1 - y) - oy + 0.5) / vh - 1.0
    to_ndc = _matrix(cam.GetCompositeProjectionTransformMatrix(vw / vh, -1.0, 1.0))
    from_ndc = np.linalg.inv(to_ndc)
    near = _apply(from_ndc, (ndc_x, ndc_y, -1.0))
    far = _apply(from_ndc, (ndc_x, ndc_y, 1.0))
    direction = far - near
    direction /= np.linalg.norm(direction)
    if cam.GetParallelProjection():
        # from the camera's plane (not the near plane), so distances are from the eye as in perspective
        position = np.asarray(cam.GetPosition(), np.float64)
        origin_point = near - direction * float((near - position) @ direction)
        return origin_point, direction, PIXEL_REACH * 2 * cam.GetParallelScale() / vh, 0.0
    eye = np.asarray(cam.GetPosition(), np.float64)
    angle = math.radians(cam.GetViewAngle())
    span = 2 * math.tan(angle / 2)
    if cam.GetUseHorizontalViewAngle():
        span *= vh / vw
    return eye, direction, 0.0, PIXEL_REACH * span / vh


def _matrix(m: vtk.vtkMatrix4x4) -> np.ndarray:
    out = [0.0] * 16
    m.DeepCopy(out, m)
    return np.array(out, np.float64).reshape(4, 4)


def _apply(matrix: np.ndarray, point) -> np.ndarray:
    w = matrix @ np.array([*point, 1.0])
    return w[:3] / w[3]

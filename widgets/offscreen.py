"""Headless rendering of a document to an image, on machines with or without an X server.

Without a DISPLAY, VTK's EGL window is selected before VTK loads (it needs only
libEGL and Mesa); the variable is never set to an empty string, which would
make VTK skip EGL and crash (see the CI recipe).
"""
from __future__ import annotations

import os

import numpy as np

DEFAULT_BACKGROUND = (0.45, 0.47, 0.5)


def _prepare_vtk() -> None:
    if not os.environ.get("DISPLAY") and not os.environ.get("VTK_DEFAULT_OPENGL_WINDOW"):
        os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkEGLRenderWindow"


def render(doc, size: tuple[int, int] | None = None, view: str = "file", antialias: bool = False, scene=None):
    """Evaluate and render ``doc``; returns (height, width, 3) uint8 RGB, top row first, and the scene.

    ``scene``: ``doc`` evaluated already (the CLI evaluates first, to report evaluation on its own).
    """
    from .scene_vtk import numpy_image

    renderer, window, scene = _stage(doc, size, view, antialias, scene)
    window.Render()
    image = numpy_image(window)
    window.Finalize()
    return image, scene


def pick(doc, x: float, y: float, size: tuple[int, int] | None = None, view: str = "file",
         pick_id: int | None = None, mode: str = "file", scene=None):
    """Hits under pixel (x, y) (0, 0 = top left) of the image :func:`render` would make, nearest first.

    The camera is set exactly as for rendering, so a pixel showing an object
    picks that object; nothing is drawn.
    """
    from threedmf.model.pick import pick_ray
    from threedmf.model.scene import evaluate

    from .picking import camera_ray

    if scene is None:
        scene = evaluate(doc)
    width, height = (int(v) for v in (size or scene.image_size or (800, 600)))
    if not (0 <= x < width and 0 <= y < height):
        raise ValueError(f"pixel {x:g},{y:g} is outside the {width}x{height} image")
    camera = pick_camera(scene, view, width, height)
    origin, direction, tolerance, slope = camera_ray(camera, width, height, x, y)
    return pick_ray(scene, origin, direction, pick_id=pick_id, mode=mode, tolerance=tolerance, slope=slope)


def pick_camera(scene, view: str, width: int, height: int):
    """The vtkCamera :func:`render` would use, set up without a render window or actors.

    Why: an off-screen window means an OpenGL context, and actors mean polydata and normals for every
    item, while a ray needs only the camera.  A renderer with no window keeps the aspect it is given,
    so fitting a standard view to the scene's bounds lands where the rendered image has it."""
    from .scene_vtk import set_camera
    from .vtk_light import vtk

    renderer = vtk.vtkRenderer()
    renderer.SetAspect(width / height, 1.0)
    bounds = None
    if view != "file" or not scene.cameras:
        box = scene.bounds()
        bounds = (-1.0, 1.0, -1.0, 1.0, -1.0, 1.0) if box is None else tuple(float(v) for v in np.ravel(np.transpose(box)))
    set_camera(renderer, scene, view if scene.cameras or view != "file" else "iso", width, height, fit_bounds=bounds)
    return renderer.GetActiveCamera()


def _stage(doc, size, view: str, antialias: bool, scene=None):
    """Renderer, window and scene (``doc`` evaluated, unless given) set up as the file's camera (or ``view``) shows it."""
    _prepare_vtk()
    from threedmf.model.scene import evaluate

    from .scene_builder import SceneBuilder
    from .scene_vtk import set_camera
    from .vtk_light import vtk

    if scene is None:
        scene = evaluate(doc)
    width, height = size or scene.image_size or (800, 600)
    renderer = vtk.vtkRenderer()
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetMultiSamples(8 if antialias else 0)
    window.AddRenderer(renderer)
    window.SetSize(int(width), int(height))
    # without an ImageClearColor: a mid grey, on which both the default white and black objects show
    renderer.SetBackground(*(scene.clear_color[1:4] if scene.clear_color is not None else DEFAULT_BACKGROUND))
    SceneBuilder(renderer).build_scene(scene)
    set_camera(renderer, scene, view if scene.cameras or view != "file" else "iso", int(width), int(height))
    if view != "file" or not scene.cameras:
        renderer.ResetCameraClippingRange()
    return renderer, window, scene


def png_bytes(image) -> bytes:
    """``image`` ((height, width, 3) uint8 RGB, top row first) encoded as PNG, in memory.

    Why in memory: ``vtkPNGWriter`` writing to a file reports a full disk only as a VTK error message and
    leaves a truncated PNG behind, with the command still exiting 0.  Encoding to memory, then writing the
    bytes through :func:`threedmf.io.safe_write.safe_write`, checks every write and never truncates an
    existing image."""
    from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

    from .vtk_light import vtk

    h, w, _ = image.shape
    data = vtk.vtkImageData()
    data.SetDimensions(w, h, 1)
    flat = numpy_to_vtk(image[::-1].reshape(-1, 3).copy(), deep=True)
    data.GetPointData().SetScalars(flat)
    writer = vtk.vtkPNGWriter()
    writer.WriteToMemoryOn()
    writer.SetInputData(data)
    writer.Write()
    result = writer.GetResult()
    encoded = vtk_to_numpy(result).tobytes() if result is not None and result.GetNumberOfTuples() else b""
    if writer.GetErrorCode() or not encoded.startswith(b"\x89PNG\r\n\x1a\n"):
        raise OSError(f"the PNG encoder failed (VTK error code {writer.GetErrorCode()})")
    return encoded


def write_png(image, path, *, inputs=(), force: bool = False) -> None:
    """Write ``image`` as a PNG file through the safe writer (``inputs``: files the image must not replace).

    Raises :class:`~threedmf.io.safe_write.OutputRefused` or the ``OSError`` that stopped the write; an
    existing file at ``path`` is then untouched."""
    from threedmf.io.safe_write import safe_write

    safe_write(path, png_bytes(image), inputs=inputs, force=force)

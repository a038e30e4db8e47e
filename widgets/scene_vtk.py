"""Draw items to VTK actors, lights and cameras (used by the 3D view and by ``3dmf render``).

Each actor's polydata carries two cell arrays, ``part`` (the 3DMF face, segment
or vertex index) and ``item`` (the draw item's index), so a picked cell leads
back to "face 12 of the TriMesh at 3/m5".  Polygons are triangulated by the
evaluator and drawn with a plain vtkPolyDataMapper, so VTK's cell ids are the
triangles we made (see the picking pitfalls in the CI recipe).
"""
from __future__ import annotations

import math

import numpy as np
from threedmf.model.scene import DrawItem, Scene
from threedmf.model.scene.drawitem import CameraItem
from threedmf.model.scene.pixels import PixelError, decode_image
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

from .vtk_light import vtk


def item_polydata(item: DrawItem, index: int, members: list[int] | None = None) -> vtk.vtkPolyData:
    """The item's polydata: points, its cells, the ``part``/``item`` cell arrays, colours, normals, UVs.

    Plain VTK filled from numpy (no pyvista): the render path then loads neither ``pyvista`` nor the
    modules it imports, about a quarter of ``3dmf render``'s start-up."""
    pts = np.ascontiguousarray(item.points, np.float32)
    poly = vtk.vtkPolyData()
    points = vtk.vtkPoints()
    points.SetData(numpy_to_vtk(pts, deep=True))
    poly.SetPoints(points)
    cells = np.asarray(item.cells, np.int64)
    per_cell = {"triangles": 3, "lines": 2}.get(item.kind, 1)
    connectivity = np.ascontiguousarray(cells.reshape(-1), np.int64)
    offsets = np.arange(0, per_cell * len(cells) + 1, per_cell, dtype=np.int64)
    array = vtk.vtkCellArray()
    array.SetData(numpy_to_vtk(offsets, deep=True, array_type=vtk.VTK_ID_TYPE),
                  numpy_to_vtk(connectivity, deep=True, array_type=vtk.VTK_ID_TYPE))
    if item.kind == "triangles":
        poly.SetPolys(array)
    elif item.kind == "lines":
        poly.SetLines(array)
    else:
        poly.SetVerts(array)
    _add(poly.GetCellData(), "part", np.asarray(item.cell_parts, np.int32))
    if members is None:
        _add(poly.GetCellData(), "item", np.full(len(cells), index, np.int32))
    else:  # a merged actor: which item each cell came from
        _add(poly.GetCellData(), "item", np.asarray(_member_of_cells(item, members), np.int32))
    if item.cell_colors is not None:
        _add(poly.GetCellData(), "rgb", np.clip(item.cell_colors * 255, 0, 255).astype(np.uint8))
    elif item.point_colors is not None:
        _add(poly.GetPointData(), "rgb", np.clip(item.point_colors * 255, 0, 255).astype(np.uint8))
    if item.normals is not None and len(item.normals) == len(pts):
        _add(poly.GetPointData(), "Normals", np.asarray(item.normals, np.float32))
        poly.GetPointData().SetActiveNormals("Normals")
    if item.uvs is not None and len(item.uvs) == len(pts):
        uv = np.asarray(item.uvs, np.float64)
        if item.uv_transform is not None:
            uv = np.hstack([uv, np.ones((len(uv), 1))]) @ item.uv_transform
            uv = uv[:, :2]
        _add(poly.GetPointData(), "TCoords", np.asarray(uv, np.float32))
        poly.GetPointData().SetActiveTCoords("TCoords")
    return poly


def _add(data, name: str, values: np.ndarray) -> None:
    array = numpy_to_vtk(np.ascontiguousarray(values), deep=True)
    array.SetName(name)
    data.AddArray(array)


def _member_of_cells(item: DrawItem, members: list[int]) -> np.ndarray:
    return np.repeat(np.asarray(members), item.member_cells)


def item_actor(item: DrawItem, index: int, fill_override: int | None = None, members: list[int] | None = None) -> vtk.vtkActor:
    poly = item_polydata(item, index, members)
    mapper = vtk.vtkPolyDataMapper()
    if item.kind == "triangles" and item.normals is None and item.interpolation != 0:
        # QuickDraw 3D shades with vertex normals averaged over the faces; edges sharper than
        # 40 degrees stay creased (a Box keeps flat faces, a sphere is smooth). Cell data survive.
        normals = vtk.vtkPolyDataNormals()
        normals.SetInputData(poly)
        normals.SetFeatureAngle(40.0)
        normals.SplittingOn()
        normals.ConsistencyOff()
        normals.AutoOrientNormalsOff()
        normals.Update()
        poly = normals.GetOutput()
    mapper.SetInputData(poly)
    cell_rgb = poly.GetCellData().HasArray("rgb")
    if cell_rgb or poly.GetPointData().HasArray("rgb"):
        # field-data modes: SelectColorArray is ignored by UseCellData, which would colour by the active
        # scalars (the int ``item`` or ``part`` array, near black)
        mapper.SetScalarModeToUseCellFieldData() if cell_rgb else mapper.SetScalarModeToUsePointFieldData()
        mapper.SelectColorArray("rgb")
        mapper.SetColorModeToDirectScalars()
        mapper.ScalarVisibilityOn()
    else:
        mapper.ScalarVisibilityOff()
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    actor.SetProperty(item_property(item, fill_override))
    prop = actor.GetProperty()
    if item.texture is not None and item.uvs is not None:
        try:
            image = decode_image(item.texture)
        except (PixelError, KeyError, ValueError):
            image = None
        if image is not None:
            # 3DMF images run top row first and v = 0 is the image's bottom row; pyvista takes
            # arrays top row first too, so the rows go in as they are
            texture = image_texture(image)
            texture.SetRepeat(item.wrap[0] == 0)
            texture.SetInterpolate(True)
            actor.SetTexture(texture)
            prop.SetColor(1.0, 1.0, 1.0)
    return actor


def image_texture(image: np.ndarray) -> vtk.vtkTexture:
    """A vtkTexture of ``image`` ((h, w, 3 or 4) uint8, top row first, as 3DMF and pyvista keep images).

    Built here rather than with ``pyvista.Texture``: that class lives in ``pyvista.plotting``, whose import
    loads matplotlib (about a second) only to offer colour maps the renderer never uses.  VTK's rows run
    bottom first, so they are flipped, as ``pyvista.Texture`` does.
    """
    image = np.ascontiguousarray(image, np.uint8)
    if image.ndim == 2:
        image = image[:, :, None]
    h, w, channels = image.shape
    data = vtk.vtkImageData()
    data.SetDimensions(w, h, 1)
    scalars = numpy_to_vtk(np.ascontiguousarray(image[::-1]).reshape(-1, channels), deep=True)
    scalars.SetName("Image")
    data.GetPointData().SetScalars(scalars)
    texture = vtk.vtkTexture()
    texture.SetInputData(data)
    return texture


def item_property(item: DrawItem, fill_override: int | None = None, textured: bool = False) -> vtk.vtkProperty:
    """The look of an item's actor as a fresh vtkProperty.

    Kept apart from the geometry so that a material edit (a colour, the fill override) can swap
    the property of an existing actor without rebuilding its polydata and normals.
    """
    prop = vtk.vtkProperty()
    m = item.material
    prop.SetColor(*m.diffuse)
    prop.SetOpacity(m.opacity)
    if m.illumination == "NULL" or m.illumination == "Nondirectional":
        prop.LightingOff()
    else:
        prop.SetDiffuse(1.0)
        if m.illumination == "Phong":
            prop.SetSpecular(min(1.0, float(np.mean(m.specular))))
            prop.SetSpecularColor(*m.specular)
            prop.SetSpecularPower(max(1.0, m.specular_control))
        else:
            prop.SetSpecular(0.0)
    if any(m.emissive):  # emission: a self-lit ambient term in the emissive colour (VTK has no emissive term)
        prop.SetAmbient(1.0)
        prop.SetAmbientColor(*m.emissive)
    fill = item.fill if fill_override is None else fill_override
    if fill == 1:
        prop.SetRepresentationToWireframe()
    elif fill == 2:
        prop.SetRepresentationToPoints()
        prop.SetPointSize(3)
    if item.kind != "triangles":
        prop.LightingOff()
        prop.SetLineWidth(1.5)
        prop.SetPointSize(4)
    if item.backfacing == 1:
        prop.BackfaceCullingOn()
    elif item.backfacing == 3:
        prop.FrontfaceCullingOn()
    if item.interpolation == 0:
        prop.SetInterpolationToFlat()
    else:
        prop.SetInterpolationToGouraud()
    if textured:
        prop.SetColor(1.0, 1.0, 1.0)  # the texture's own colours
    return prop


MERGE_BELOW = 2000  # items with fewer cells share actors (10k small objects would be 10k actors otherwise)
MERGE_CAP = 50_000  # cells in one merged actor at most: its first upload to the GPU stays a few ms


def marker_actor(item: DrawItem) -> vtk.vtkActor2D:
    """A marker's image at its projected point: VTK re-projects the world position every frame."""
    image = item.image
    h, w, _ = image.shape
    data = vtk.vtkImageData()
    data.SetDimensions(w, h, 1)
    data.GetPointData().SetScalars(numpy_to_vtk(np.ascontiguousarray(image[::-1]).reshape(-1, 4), deep=True))
    mapper = vtk.vtkImageMapper()
    mapper.SetInputData(data)
    mapper.SetColorWindow(255)
    mapper.SetColorLevel(127.5)
    actor = vtk.vtkActor2D()
    actor.SetMapper(mapper)
    anchor = vtk.vtkCoordinate()
    anchor.SetCoordinateSystemToWorld()
    anchor.SetValue(*item.points[0])
    position = actor.GetPositionCoordinate()
    position.SetCoordinateSystemToDisplay()
    position.SetReferenceCoordinate(anchor)
    dx, dy = item.image_offset  # to the upper-left corner, y growing downwards; VTK places the lower-left corner
    position.SetValue(dx, -dy - h)
    return actor


def look_of(item: DrawItem) -> tuple:
    """What must be equal for two items to share an actor (kept on the item: items do not change)."""
    look = item.__dict__.get("_look")
    if look is None:
        look = item.__dict__["_look"] = _look(item)
    return look


def _look(item: DrawItem) -> tuple:
    m = item.material
    per_point = item.point_colors is not None  # the diffuse colour itself becomes per-cell colour when merged
    return (item.kind, per_point, m.specular, m.specular_control, m.opacity, m.ambient, m.emissive,
            m.illumination, item.fill, item.backfacing, item.interpolation, item.normals is not None)


def merge_items(items: list[DrawItem]) -> DrawItem:
    """One item drawing all of ``items`` (alike looks), each one's cells tagged by ``member_cells``.

    Built with whole-array operations (lengths, ``np.repeat`` over them, one concatenation per
    array): 100k small items merge in well under a second, and no single step holds the GIL long.
    """
    first = items[0]
    n = len(items)
    n_points = np.fromiter((len(it.points) for it in items), np.int64, n)
    n_cells = np.fromiter((len(it.cells) for it in items), np.int64, n)
    offsets = np.zeros(n, np.int64)
    np.cumsum(n_points[:-1], out=offsets[1:])
    cells = np.concatenate([it.cells for it in items])
    shift = np.repeat(offsets, n_cells)
    cells = cells + (shift[:, None] if cells.ndim == 2 else shift)
    merged = DrawItem(path=(), type_name="(merged)", kind=first.kind, points=np.concatenate([it.points for it in items]),
                      cells=cells, cell_parts=np.concatenate([it.cell_parts for it in items]),
                      point_parts=np.concatenate([it.point_parts for it in items]), material=first.material,
                      fill=first.fill, backfacing=first.backfacing, interpolation=first.interpolation)
    if first.point_colors is not None:
        merged.point_colors = np.concatenate([it.point_colors for it in items])
    else:  # each item's own colours, or its diffuse colour on every cell
        own = [k for k, it in enumerate(items) if it.cell_colors is not None]
        if len(own) == n:
            merged.cell_colors = np.concatenate([it.cell_colors for it in items])
        else:
            colors = np.repeat(np.array([it.material.diffuse for it in items], np.float64), n_cells, axis=0)
            if own:
                colors = colors.astype(np.result_type(colors, *(items[k].cell_colors for k in own)), copy=False)
                starts = np.concatenate([[0], np.cumsum(n_cells)])
                for k in own:
                    colors[starts[k]:starts[k + 1]] = items[k].cell_colors
            merged.cell_colors = colors
    if first.normals is not None:
        merged.normals = np.concatenate([it.normals for it in items])
    merged.member_cells = n_cells.tolist()
    return merged


def apply_ambient(actor: vtk.vtkProp, scene: Scene, coefficient: float = 1.0) -> None:
    """QuickDraw 3D ambient lights as the actor's ambient term (VTK has no ambient light object)."""
    ambient = ambient_of(scene)
    if ambient is None or not isinstance(actor, vtk.vtkActor) or not actor.GetProperty().GetLighting() \
            or actor.GetProperty().GetAmbient() > 0:  # emissive actors keep their own ambient term
        return
    strength, color = ambient
    diffuse = np.asarray(actor.GetProperty().GetDiffuseColor())  # GetColor() blends in the specular colour
    actor.GetProperty().SetAmbient(strength * coefficient)
    actor.GetProperty().SetAmbientColor(*(np.asarray(color) * diffuse))


def ambient_of(scene: Scene):
    amb = [light for light in scene.lights if light.kind == "ambient" and light.on]
    if not amb:
        return None
    strength = min(1.0, sum(light.intensity for light in amb))
    color = np.mean([light.color for light in amb], axis=0)
    return strength, color


def add_lights(renderer: vtk.vtkRenderer, scene: Scene) -> bool:
    """The file's lights; False (and a headlight) when it has none that shine."""
    added = 0
    for light in scene.lights:
        if not light.on or light.kind == "ambient":
            continue
        v = vtk.vtkLight()
        v.SetLightTypeToSceneLight()
        v.SetColor(*light.color)
        v.SetIntensity(light.intensity)
        if light.kind == "directional":
            d = np.asarray(light.direction or (0, 0, -1), np.float64)
            v.SetPositional(False)
            v.SetPosition(*(-d))
            v.SetFocalPoint(0, 0, 0)
        else:
            v.SetPositional(True)
            v.SetPosition(*light.position)
            v.SetAttenuationValues(*light.attenuation)
            if light.kind == "spot":
                d = np.asarray(light.direction or (0, 0, -1), np.float64)
                v.SetFocalPoint(*(np.asarray(light.position) + d))
                v.SetConeAngle(math.degrees(light.outer_angle))
                v.SetExponent(1.0 if light.falloff == 0 else 2.0)
            else:
                v.SetConeAngle(180)
        renderer.AddLight(v)
        added += 1
    if not added and not any(light.kind == "ambient" and light.on for light in scene.lights):
        renderer.AutomaticLightCreationOn()
        return False
    renderer.AutomaticLightCreationOff()
    return True


VIEWS = {
    "front": ((0, 0, 1), (0, 1, 0)), "back": ((0, 0, -1), (0, 1, 0)), "left": ((-1, 0, 0), (0, 1, 0)),
    "right": ((1, 0, 0), (0, 1, 0)), "top": ((0, 1, 0), (0, 0, -1)), "bottom": ((0, -1, 0), (0, 0, 1)),
    "iso": ((1, 1, 1), (0, 1, 0)),
}


def set_camera(renderer: vtk.vtkRenderer, scene: Scene, view: str, width: int, height: int,
               camera: CameraItem | None = None, fit_bounds=None) -> None:
    """Point the renderer's camera: ``view`` "file" uses ``camera`` (default: the file's first one), else a VIEWS name.

    ``fit_bounds`` (xmin, xmax, ymin, ymax, zmin, zmax): what a standard view fits, for a renderer without
    actors or window (``3dmf pick``); by default the renderer's visible actors."""
    cam = renderer.GetActiveCamera()
    file_cam = camera if camera is not None else scene.cameras[0] if scene.cameras else None
    if view == "file" and file_cam is not None:
        cam.SetPosition(*file_cam.location)
        cam.SetFocalPoint(*file_cam.point_of_interest)
        cam.SetViewUp(*file_cam.up)
        if file_cam.kind == "orthographic" and file_cam.ortho is not None:
            left, top, right, bottom = file_cam.ortho
            cam.ParallelProjectionOn()
            cam.SetParallelScale(abs(top - bottom) / 2 or 1.0)
            cam.SetWindowCenter((left + right) / (right - left or 1), (top + bottom) / (top - bottom or 1))
        else:
            cam.ParallelProjectionOff()
            # as Quesa's frustum: the angle spans the camera's shorter side (vertical when aspect >= 1)
            fov = math.degrees(file_cam.field_of_view)
            cam.SetUseHorizontalViewAngle(file_cam.aspect < 1.0)
            cam.SetViewAngle(min(max(fov, 1.0), 179.0))
        # CameraViewPort picks a window of the view plane ([-1, 1] both ways = all of it); a view plane
        # camera's centre offset moves that window the same way
        ox, oy, vw, vh = file_cam.viewport
        cx, cy = ox + vw / 2 + file_cam.center[0], oy - vh / 2 + file_cam.center[1]
        if (cx, cy) != (0.0, 0.0) and file_cam.kind != "orthographic":
            cam.SetWindowCenter(cx, cy)
        if vh > 0 and vh != 2.0:
            cam.Zoom(2.0 / vh)
        cam.SetClippingRange(max(file_cam.hither, 1e-4), max(file_cam.yon, file_cam.hither * 2))
        return
    direction, up = VIEWS.get(view, VIEWS["iso"])
    bounds = scene.bounds()
    center = np.zeros(3) if bounds is None else (bounds[0] + bounds[1]) / 2
    cam.SetFocalPoint(*center)
    cam.SetPosition(*(center + np.asarray(direction, np.float64)))
    cam.SetViewUp(*up)
    if fit_bounds is not None:
        renderer.ResetCamera(*fit_bounds)
        renderer.ResetCameraClippingRange(*fit_bounds)
        return
    renderer.ResetCamera()
    renderer.ResetCameraClippingRange()


def numpy_image(window: vtk.vtkRenderWindow, rerender: bool = True) -> np.ndarray:
    """The rendered frame as (height, width, 3) uint8, top row first (``rerender``: draw it first)."""
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.SetShouldRerender(rerender)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.Update()
    img = grab.GetOutput()
    w, h, _ = img.GetDimensions()
    arr = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)
    return arr[::-1, :, :3].copy()


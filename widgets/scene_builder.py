"""Keeps a document's actors in a VTK renderer and, after an edit, rebuilds only those that changed.

An update re-evaluates through the builder's :class:`SceneCache`: after a
field edit only the top-level objects it touched are evaluated again (and
those after one whose outgoing state changed); the rest hand back their very
DrawItem objects.  Each group of items is then compared with the actor built
for the same paths, by identity first and by value after, so a changed
transform that moves later siblings is caught without tracking dependencies.
Actors whose items are all unchanged are kept as they are.

A change of material alone (a colour edit, the fill override) does not touch
geometry: the actor keeps its polydata and normals and only gets a new
vtkProperty (or, in a merged actor, new values in its per-cell colour array),
so recolouring a million-triangle mesh costs no more than recolouring a box.

A whole-scene build is split in two so that a big document can be built off
the UI thread: :meth:`SceneBuilder.prepare` does all the data work (grouping,
merging, polydata, normals, actors and mappers that no renderer knows yet)
and may run in a worker thread; :meth:`SceneBuilder.install` only hands the
finished actors to the renderer (a few milliseconds) and must run on the UI
thread.  :meth:`SceneBuilder.build_scene` is the two in a row.

An update can be split the same way: :meth:`SceneBuilder.prepare_update`
(worker thread) makes the actors of the groups whose geometry changed, and
:meth:`SceneBuilder.update_scene` given them (UI thread) only keeps, restyles
and swaps actors, so re-evaluating a huge clipped subdivision after an edit
does not hold the window.
"""
from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from threedmf.model.scene import DrawItem, Scene
from threedmf.model.scene.drawitem import points_bounds
from threedmf.model.scene.incremental import SceneCache
from vtkmodules.util.numpy_support import vtk_to_numpy

from .vtk_light import vtk  # only the VTK modules drawing needs (``import vtk`` loads them all)
from .scene_vtk import (
    MERGE_BELOW,
    MERGE_CAP,
    add_lights,
    apply_ambient,
    item_actor,
    item_property,
    look_of,
    marker_actor,
    merge_items,
)


@dataclass
class _Built:
    actor: vtk.vtkProp
    paths: tuple  # the item paths it draws
    items: list[DrawItem] = field(default_factory=list)
    indices: list[int] = field(default_factory=list)  # the values of the actor's ``item`` cell array, per item
    styled: tuple | None = None  # (fill override, file lights) it was made with, when made ahead in a worker


@dataclass
class Prepared:
    """A scene's actors, made but not yet in any renderer (see :meth:`SceneBuilder.prepare`)."""

    scene: Scene
    built: list[_Built]
    fill_override: int | None  # the view options the actors were styled with; install restyles if they changed
    file_lights: bool
    bounds: tuple | None = None  # Scene.bounds(), computed in one numpy pass
    seconds: float = 0.0  # how long prepare took
    cache: SceneCache | None = None  # the evaluation it came from, for incremental updates after install


class Cancelled(Exception):
    """prepare() was told to stop: a newer document superseded this build, or the view closed."""


class SceneBuilder:
    def __init__(self, renderer: vtk.vtkRenderer, fill_override: int | None = None,
                 is_hidden: Callable[[tuple], bool] | None = None):
        self.renderer = renderer
        self.fill_override = fill_override
        self.is_hidden = is_hidden  # view-only: items it accepts are not drawn
        self.file_lights = True  # False: a headlight instead of the file's lights
        self.scene: Scene | None = None
        self.cache = SceneCache()  # per top-level object evaluation, so an edit re-evaluates only what it touched
        self.built: list[_Built] = []
        self.last_rebuilt = 0  # actors built anew by the last update
        self.last_restyled = 0  # actors that only got a new look (property or colour array)
        self._lights: list[vtk.vtkLight] = []
        self._light_items: list | None = None

    # -- building ---------------------------------------------------------------------------
    def build(self, doc) -> Scene:
        cache = SceneCache()
        prepared = self.prepare(cache.evaluate(doc))
        prepared.cache = cache
        self.install(prepared)
        return prepared.scene

    def build_scene(self, scene: Scene) -> Scene:
        self.install(self.prepare(scene))
        return scene

    def prepare(self, scene: Scene, cancelled: Callable[[], bool] | None = None) -> Prepared:
        """Every actor of ``scene``, made without touching the renderer: safe in a worker thread.

        The view options (fill override, file lights, hidden paths) are read once at the start;
        :meth:`install` restyles if the first two changed meanwhile.  ``cancelled`` is polled between
        actors: when it returns True, :class:`Cancelled` is raised and nothing is kept.
        """
        t0 = time.perf_counter()
        fill, file_lights = self.fill_override, self.file_lights
        built = []
        for group in self._groups(scene):
            if cancelled is not None and cancelled():
                raise Cancelled
            built.append(self._make(group, scene, fill, file_lights))
        bounds = _bounds(scene)
        return Prepared(scene, built, fill, file_lights, bounds, time.perf_counter() - t0)

    def install(self, prepared: Prepared) -> Scene:
        """Show prepared actors in place of the current ones (UI thread; only renderer calls)."""
        self.clear()
        scene = prepared.scene
        # the view's camera code calls scene.bounds(), a Python loop over every item (0.8 s for 100k
        # items, on the UI thread); the value prepare computed in one numpy pass answers instead
        bounds = prepared.bounds
        scene.bounds = lambda: bounds
        self.scene = scene
        self.built = prepared.built
        self.cache = prepared.cache if prepared.cache is not None else SceneCache()
        restyle = prepared.fill_override != self.fill_override or prepared.file_lights != self.file_lights
        self._set_lights(scene)
        for b in self.built:
            self.renderer.AddViewProp(b.actor)
            if restyle:
                self._restyle(b)
        self.last_rebuilt, self.last_restyled = len(self.built), 0
        return scene

    def clear(self) -> None:
        """Take every actor out of the renderer and forget the scene (the view shows nothing)."""
        for b in self.built:
            self.renderer.RemoveViewProp(b.actor)
        self.built = []
        self.scene = Scene()  # empty, not None: the camera code keeps working while a build runs

    def update(self, doc, change=None) -> int:
        """Re-evaluate ``doc`` (only what ``change``, the edit since the last call, touched, when given);
        rebuild the actors whose items differ. Returns how many actors changed."""
        if self.scene is None:
            self.build(doc)
            return len(self.built)
        return self.update_scene(self.cache.evaluate(doc, change))

    def prepare_update(self, new_scene: Scene, cancelled: Callable[[], bool] | None = None) -> dict[tuple, _Built]:
        """The actors :meth:`update_scene` would build anew for ``new_scene``, made without touching the
        renderer (safe in a worker thread while the UI thread leaves this builder alone); keyed by paths.

        Only groups whose geometry differs from the actor drawn for the same paths are made; the
        rest are kept or restyled by ``update_scene``, which is cheap.
        """
        old = {b.paths: b for b in self.built}
        fill, file_lights = self.fill_override, self.file_lights
        made: dict[tuple, _Built] = {}
        for group in self._groups(new_scene):
            paths = tuple(item.path for _, item in group)
            previous = old.get(paths)
            if previous is not None and all(same_geometry(a, b) for a, (_, b) in zip(previous.items, group)):
                continue
            if cancelled is not None and cancelled():
                raise Cancelled
            made[paths] = self._make(group, new_scene, fill, file_lights)
            made[paths].styled = (fill, file_lights)
        return made

    def update_scene(self, new_scene: Scene, made: dict[tuple, _Built] | None = None) -> int:
        """Show ``new_scene``, keeping, restyling or rebuilding each actor. Returns rebuilt + restyled.

        ``made``: actors :meth:`prepare_update` made for it; a group that needs a new actor uses its
        one when it was made from these very items."""
        made = made or {}
        old = {b.paths: b for b in self.built}
        keep: list[_Built] = []
        rebuilt = restyled = 0
        self.scene = new_scene  # apply_ambient reads the new scene's lights
        if self._light_items != new_scene.lights:
            self._set_lights(new_scene)
        for group in self._groups(new_scene):
            paths = tuple(item.path for _, item in group)
            previous = old.pop(paths, None)
            if previous is not None:
                how = self._reuse(previous, group)
                if how is not None:
                    keep.append(previous)
                    restyled += how
                    continue
                self.renderer.RemoveViewProp(previous.actor)
            ready = made.get(paths)
            if ready is not None and len(ready.items) == len(group) and all(a is b for a, (_, b) in zip(ready.items, group)):
                self.renderer.AddViewProp(ready.actor)
                if ready.styled != (self.fill_override, self.file_lights):
                    self._restyle(ready)  # the view options changed while it was being made
                keep.append(ready)
            else:
                keep.append(self._add(group))
            rebuilt += 1
        for gone in old.values():
            self.renderer.RemoveViewProp(gone.actor)
        self.built = keep
        self.last_rebuilt, self.last_restyled = rebuilt, restyled
        return rebuilt + restyled

    def refresh(self) -> int:
        """Re-apply the view-only state (hidden items) to the current scene without re-evaluating."""
        if self.scene is None:
            return 0
        return self.update_scene(self.scene)

    def set_fill_override(self, fill: int | None) -> None:
        """Draw everything filled (0), as edges (1) or points (2), or as the file says (None)."""
        self.fill_override = fill
        for b in self.built:
            self._restyle(b)

    def set_file_lights(self, on: bool) -> None:
        """The file's lights (and ambient terms), or a plain headlight following the camera."""
        self.file_lights = on
        if self.scene is not None:
            self._set_lights(self.scene)
            for b in self.built:
                self._restyle(b)

    # -- helpers ---------------------------------------------------------------------------------
    def _groups(self, scene: Scene) -> list[list[tuple[int, DrawItem]]]:
        """Items in actor-sized groups: large or textured items alone, small alike ones together."""
        singles: list[list[tuple[int, DrawItem]]] = []
        merged: dict[tuple, list[list[tuple[int, DrawItem]]]] = {}  # look -> its groups, the last one filling
        filled: dict[tuple, int] = {}  # cells in each look's last group
        hidden = self.is_hidden
        last_look, last_groups = None, None  # neighbours usually look alike: skip the dict lookup then
        for i, item in enumerate(scene.items):
            n_cells = len(item.cells)
            if n_cells == 0 or len(item.points) == 0:
                continue
            if hidden is not None and hidden(item.path):
                continue
            if n_cells < MERGE_BELOW and item.image is None and item.texture is None:
                look = look_of(item)
                if look != last_look:
                    last_look, last_groups = look, merged.setdefault(look, [[]])
                if filled.get(look, 0) + n_cells > MERGE_CAP and last_groups[-1]:
                    last_groups.append([])  # a merged actor stays small enough to upload within a frame
                    filled[look] = 0
                last_groups[-1].append((i, item))
                filled[look] = filled.get(look, 0) + n_cells
            else:
                singles.append([(i, item)])
        return singles + [group for groups in merged.values() for group in groups]

    def _add(self, group: list[tuple[int, DrawItem]]) -> _Built:
        built = self._make(group, self.scene, self.fill_override, self.file_lights)
        self.renderer.AddViewProp(built.actor)
        return built

    @staticmethod
    def _make(group: list[tuple[int, DrawItem]], scene: Scene, fill: int | None, file_lights: bool) -> _Built:
        """One group's actor, styled, not yet in a renderer (no ``self`` state: runs in a worker thread too)."""
        indices = [i for i, _ in group]
        items = [item for _, item in group]
        if len(group) == 1:
            item = items[0]
            actor = marker_actor(item) if item.image is not None else item_actor(item, indices[0], fill)
        else:
            actor = item_actor(merge_items(items), -1, fill, indices)
        if file_lights:
            apply_ambient(actor, scene, items[0].material.ambient)
        return _Built(actor, tuple(item.path for item in items), items, indices)

    def _ambient(self, actor, first: DrawItem) -> None:
        if self.file_lights:
            apply_ambient(actor, self.scene, first.material.ambient)

    def _reuse(self, previous: _Built, group: list[tuple[int, DrawItem]]) -> int | None:
        """Keep ``previous`` for ``group`` if only looks changed: 0 = unchanged, 1 = restyled, None = rebuild."""
        new = [item for _, item in group]
        if all(same_item(a, b) for a, b in zip(previous.items, new)):
            previous.items = new
            return 0
        if not all(same_geometry(a, b) for a, b in zip(previous.items, new)) or not isinstance(previous.actor, vtk.vtkActor):
            return None
        if len(new) > 1:  # a merged actor: diffuse colours live in its per-cell rgb array
            recolour = [(k, b) for k, (a, b) in enumerate(zip(previous.items, new)) if a.material != b.material]
            if any(not _diffuse_only(previous.items[k], b) for k, b in recolour):
                return None
            data = previous.actor.GetMapper().GetInput().GetCellData()
            rgb, owner = data.GetArray("rgb"), data.GetArray("item")
            if rgb is None or owner is None:
                return None
            rgb_np, owner_np = vtk_to_numpy(rgb), vtk_to_numpy(owner)
            for k, b in recolour:
                rgb_np[owner_np == previous.indices[k]] = np.clip(np.asarray(b.material.diffuse) * 255, 0, 255).astype(np.uint8)
            rgb.Modified()
        previous.items = new
        self._restyle(previous)
        return 1

    def _restyle(self, b: _Built) -> None:
        """A fresh property from the items' materials and the view's overrides (geometry untouched)."""
        actor = b.actor
        if not isinstance(actor, vtk.vtkActor):
            return  # markers are images: nothing to restyle
        first = b.items[0]
        # copied into the actor's own property: a new property object makes VTK recheck the actor's
        # buffers on the next frame, which costs a million-triangle mesh a few per cent of a frame
        actor.GetProperty().DeepCopy(item_property(first, self.fill_override, textured=actor.GetTexture() is not None))
        self._ambient(actor, first)

    def _set_lights(self, scene: Scene) -> None:
        for light in self._lights:
            self.renderer.RemoveLight(light)
        before = _lights_of(self.renderer)
        if self.file_lights:
            add_lights(self.renderer, scene)
            self._lights = [light for light in _lights_of(self.renderer) if light not in before]
        else:
            head = vtk.vtkLight()
            head.SetLightTypeToHeadlight()
            self.renderer.AddLight(head)
            self.renderer.AutomaticLightCreationOff()
            self._lights = [head]
        self._light_items = list(scene.lights)


def _bounds(scene: Scene) -> tuple | None:
    """Scene.bounds() (every item, hidden ones too; finite points only), in one numpy pass."""
    return points_bounds([it.points for it in scene.items])


def _lights_of(renderer: vtk.vtkRenderer) -> list[vtk.vtkLight]:
    lights = renderer.GetLights()
    lights.InitTraversal()
    return [lights.GetNextItem() for _ in range(lights.GetNumberOfItems())]


def _diffuse_only(a: DrawItem, b: DrawItem) -> bool:
    """Whether two items differ at most in a diffuse colour that a merged actor keeps per cell."""
    if a.cell_colors is not None or b.cell_colors is not None or a.point_colors is not None or b.point_colors is not None:
        return False
    return dataclasses.replace(a.material, diffuse=b.material.diffuse) == b.material


_FLAGS = ("kind", "fill", "backfacing", "interpolation", "highlighted", "wrap", "image_offset")
_ARRAYS = ("points", "cells", "cell_parts", "cell_colors", "point_colors", "normals", "uvs", "cell_opacity",
           "point_opacity", "image", "uv_transform")


def same_geometry(a: DrawItem, b: DrawItem) -> bool:
    """Whether two draw items have the same polydata (everything but the material)."""
    if a.texture is not b.texture:
        return False
    for name in _FLAGS:
        if getattr(a, name) != getattr(b, name):
            return False
    for name in _ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        if x is y:
            continue
        if x is None or y is None or np.shape(x) != np.shape(y) or not np.array_equal(x, y):
            return False
    return True


def same_item(a: DrawItem, b: DrawItem) -> bool:
    """Whether two draw items would give the same actor (the same item object, reused by incremental
    evaluation, trivially does)."""
    if a is b:
        return True
    return a.material == b.material and same_geometry(a, b)

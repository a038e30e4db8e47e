"""Keeps a document's actors in a VTK renderer and, after an edit, rebuilds only those that changed.

Evaluation is cheap next to building VTK actors, so an update re-evaluates the
whole document and compares each draw item with the one it had at the same
path: a changed transform earlier in a group moves every later sibling, and
comparing results catches that without tracking dependencies.  Actors whose
items are all unchanged are kept as they are.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import vtk

from threedmf.model.scene import DrawItem, Scene, evaluate

from .scene_vtk import MERGE_BELOW, add_lights, apply_ambient, item_actor, look_of, marker_actor, merge_items


@dataclass
class _Built:
    actor: vtk.vtkProp
    paths: tuple  # the item paths it draws
    items: list[DrawItem] = field(default_factory=list)


class SceneBuilder:
    def __init__(self, renderer: vtk.vtkRenderer, fill_override: int | None = None):
        self.renderer = renderer
        self.fill_override = fill_override
        self.scene: Scene | None = None
        self.built: list[_Built] = []

    # -- building ---------------------------------------------------------------------------
    def build(self, doc) -> Scene:
        return self.build_scene(evaluate(doc))

    def build_scene(self, scene: Scene) -> Scene:
        for b in self.built:
            self.renderer.RemoveViewProp(b.actor)
        self.built = []
        self.scene = scene
        for group in self._groups(scene):
            self._add(group)
        add_lights(self.renderer, scene)
        return scene

    def update(self, doc) -> int:
        """Re-evaluate ``doc``; rebuild the actors whose items differ. Returns how many actors were rebuilt."""
        if self.scene is None:
            self.build(doc)
            return len(self.built)
        new_scene = evaluate(doc)
        old = {b.paths: b for b in self.built}
        keep: list[_Built] = []
        rebuilt = 0
        for group in self._groups(new_scene):
            paths = tuple(item.path for _, item in group)
            previous = old.pop(paths, None)
            if previous is not None and all(same_item(a, b) for a, (_, b) in zip(previous.items, group)):
                keep.append(previous)
                continue
            if previous is not None:
                self.renderer.RemoveViewProp(previous.actor)
            self.scene = new_scene
            keep.append(self._add(group, register=False))
            rebuilt += 1
        for gone in old.values():
            self.renderer.RemoveViewProp(gone.actor)
        self.built = keep
        self.scene = new_scene
        return rebuilt

    # -- helpers ---------------------------------------------------------------------------------
    def _groups(self, scene: Scene) -> list[list[tuple[int, DrawItem]]]:
        """Items in actor-sized groups: large or textured items alone, small alike ones together."""
        singles: list[list[tuple[int, DrawItem]]] = []
        merged: dict[tuple, list[tuple[int, DrawItem]]] = {}
        for i, item in enumerate(scene.items):
            if len(item.points) == 0 or len(item.cells) == 0:
                continue
            if item.image is None and len(item.cells) < MERGE_BELOW and item.texture is None:
                merged.setdefault(look_of(item), []).append((i, item))
            else:
                singles.append([(i, item)])
        return singles + list(merged.values())

    def _add(self, group: list[tuple[int, DrawItem]], register: bool = True) -> _Built:
        if len(group) == 1:
            i, item = group[0]
            actor = marker_actor(item) if item.image is not None else item_actor(item, i, self.fill_override)
        else:
            actor = item_actor(merge_items([it for _, it in group]), -1, self.fill_override, [i for i, _ in group])
        apply_ambient(actor, self.scene, group[0][1].material.ambient)
        self.renderer.AddViewProp(actor)
        built = _Built(actor, tuple(item.path for _, item in group), [item for _, item in group])
        if register:
            self.built.append(built)
        return built


def same_item(a: DrawItem, b: DrawItem) -> bool:
    """Whether two draw items would give the same actor."""
    if a.kind != b.kind or a.material != b.material or a.texture is not b.texture:
        return False
    for name in ("fill", "backfacing", "interpolation", "highlighted", "wrap", "image_offset"):
        if getattr(a, name) != getattr(b, name):
            return False
    for name in ("points", "cells", "cell_parts", "cell_colors", "point_colors", "normals", "uvs", "cell_opacity",
                 "point_opacity", "image", "uv_transform"):
        x, y = getattr(a, name), getattr(b, name)
        if (x is None) != (y is None) or (x is not None and not np.array_equal(x, y)):
            return False
    return True

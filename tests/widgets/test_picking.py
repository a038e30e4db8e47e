"""A pick ray through a pixel hits exactly what that pixel shows (model picking against VTK's rasteriser)."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("vtk")
pytest.importorskip("pyvista")

from threedmf.io import read
from threedmf.model.pick import pick_ray

pytestmark = pytest.mark.corpus


@pytest.mark.parametrize("name", ["jorio_Bugdom__Ant.3dmf", "jwwalker_Quesa__quesa.3dmf"])
def test_every_pixel_picks_what_it_shows(corpus_dir, name):
    from threedmf.widgets import offscreen
    from threedmf.widgets.picking import ray_at
    from threedmf.widgets.scene_vtk import numpy_image

    doc = read(corpus_dir / name)
    renderer, window, scene = offscreen._stage(doc, (80, 60), "file", False)
    renderer.SetBackground(0, 0, 0)
    actors = renderer.GetActors()
    actors.InitTraversal()
    for _ in range(actors.GetNumberOfItems()):
        prop = actors.GetNextActor().GetProperty()
        prop.LightingOff()  # flat colour: every covered pixel is non-black
        prop.SetColor(1, 1, 1)
    window.Render()
    drawn = numpy_image(window).sum(axis=2) > 0
    picked = np.zeros_like(drawn)
    for y in range(drawn.shape[0]):
        for x in range(drawn.shape[1]):
            origin, direction, _, _ = ray_at(renderer, x, y)
            picked[y, x] = bool(pick_ray(scene, origin, direction))
    window.Finalize()
    assert drawn.sum() > 200, "the scene is in view"
    wrong = picked != drawn
    # the rasteriser snaps vertices to 1/256 pixel, so a pixel centre within that of a silhouette may go
    # either way: a disagreement is allowed only there (next to both a drawn and an empty pixel), and rarely
    padded = np.pad(drawn, 1, mode="edge")
    around = [padded[1 + dy:padded.shape[0] - 1 + dy, 1 + dx:padded.shape[1] - 1 + dx] for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
    silhouette = np.any(around, axis=0) & ~np.all(around, axis=0)
    assert not (wrong & ~silhouette).any(), f"{(wrong & ~silhouette).sum()} pixels disagree away from any silhouette"
    assert wrong.sum() <= max(2, silhouette.sum() // 200), f"{wrong.sum()} of {silhouette.sum()} silhouette pixels disagree"

"""Incremental re-evaluation gives exactly the scene a full evaluation gives, and reuses what did not change."""
from __future__ import annotations

import numpy as np
import pytest

from threedmf.io import read, read_bytes
from threedmf.model.commands import History, SetField
from threedmf.model.scene import evaluate
from threedmf.model.scene.incremental import SceneCache

ARRAYS = ("points", "cells", "cell_parts", "point_parts", "cell_colors", "point_colors", "normals", "uvs")


def assert_same_scene(a, b):
    assert [i.path for i in a.items] == [i.path for i in b.items]
    for x, y in zip(a.items, b.items):
        assert x.material == y.material and x.fill == y.fill and x.pick_id == y.pick_id, x.path
        for name in ARRAYS:
            p, q = getattr(x, name), getattr(y, name)
            assert (p is None) == (q is None) and (p is None or np.array_equal(p, q)), (x.path, name)
    assert a.lights == b.lights and a.cameras == b.cameras
    assert a.image_size == b.image_size and a.clear_color == b.clear_color and a.notes == b.notes


DOC = b"""3DMetafile ( 1 6 Normal toc> )
Container ( Box ( ) Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )
Translate ( 0 0 1 )
Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) )
Container ( Triangle ( 0 0 0 1 0 0 0 1 0 ) Container ( AttributeSet ( ) DiffuseColor ( 0 0 1 ) ) )
Box ( )
"""


def test_an_edit_inside_one_object_redoes_only_that_object():
    doc = read_bytes(DOC)
    cache = SceneCache()
    before = cache.evaluate(doc)
    change = History(doc).push(SetField("3/c0/c0", "diffuseColor", (1.0, 1.0, 0.0)))
    after = cache.evaluate(doc, change)
    assert not cache.last_full
    assert_same_scene(after, evaluate(doc))
    assert after.items[0] is before.items[0] and after.items[2] is before.items[2], "untouched objects are reused"
    assert after.items[1] is not before.items[1] and after.items[1].material.diffuse == (1.0, 1.0, 0.0)


def test_an_edit_of_a_top_level_transform_or_attribute_redoes_what_follows():
    doc = read_bytes(DOC)
    cache = SceneCache()
    cache.evaluate(doc)
    history = History(doc)
    for change in (history.push(SetField("1", "translate", (0.0, 0.0, 5.0))),
                   history.push(SetField("2/c0", "diffuseColor", (0.5, 0.5, 0.5)))):
        assert_same_scene(cache.evaluate(doc, change), evaluate(doc))
    assert evaluate(doc).items[2].points[:, 2].min() == 5.0 and evaluate(doc).items[2].material.diffuse == (0.5, 0.5, 0.5)


def test_structure_changes_and_references_fall_back_to_a_full_evaluation():
    from threedmf.model.commands import Delete

    doc = read_bytes(DOC)
    cache = SceneCache()
    cache.evaluate(doc)
    change = History(doc).push(Delete("4"))
    assert_same_scene(cache.evaluate(doc, change), evaluate(doc)) and cache.last_full
    refs = read_bytes(b"""3DMetafile ( 1 6 Normal toc> )
    shared: Container ( Box ( ) Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) )
    Translate ( 2 0 0 ) Reference ( 1 )
    toc: TableOfContents ( x> 2 -1 1 16 1  1 shared> Container )""")
    cache.evaluate(refs)
    change = History(refs).push(SetField("0/c0/c0", "diffuseColor", (0.0, 1.0, 0.0)))
    scene = cache.evaluate(refs, change)
    assert cache.last_full and [i.material.diffuse for i in scene.items] == [(0.0, 1.0, 0.0)] * 2


@pytest.mark.parametrize("name", ["quesa-test-models/jwwalker_Quesa__Geometry_Cone_CapAttributesB.3dmf", "jwwalker_Quesa__quesa.3dmf", "jwwalker_Quesa__fill-style.3dmf",
                                  "jorio_Nanosaur__Diloph.3dmf"])
def test_random_field_edits_of_corpus_files_match_full_evaluation(corpus_dir, name):
    doc = read(corpus_dir / name)
    cache = SceneCache()
    cache.evaluate(doc)
    history = History(doc)
    rng = np.random.default_rng(5)
    editable = [(p, n) for p, n in doc.walk() if "r" not in p and n.type_name in
                ("DiffuseColor", "Translate", "Scale", "FillStyle", "Box", "SpecularColor", "TransparencyColor")]
    assert editable, "the file has something to edit"
    for k in rng.choice(len(editable), min(8, len(editable)), replace=False):
        path, node = editable[int(k)]
        name_, value = next(iter(node.fields.items()))
        if isinstance(value, tuple):
            value = tuple(float(v) for v in rng.uniform(0.1, 0.9, len(value)))
        elif isinstance(value, int):
            value = int(rng.integers(0, 3)) if node.type_name == "FillStyle" else value
        change = history.push(SetField(path, name_, value))
        assert_same_scene(cache.evaluate(doc, change), evaluate(doc))

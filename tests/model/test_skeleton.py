"""Skeletons: the real files beside their models, the game's greedy point merge, the check and the guard."""
from __future__ import annotations

import os
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from threedmf.io.files import read
from threedmf.model import targets
from threedmf.model.commands import SetArrayElements
from threedmf.model.findings import ERROR
from threedmf.model.history import History
from threedmf.model.skeleton import (
    SkeletonError,
    SkeletonGuard,
    check_skeleton,
    decompose,
    decomposed_point_count,
    find_skeleton,
    greedy_merge,
    load_skeleton,
    skeleton_from_resources,
    skeleton_hook,
)

FUZZ = int(os.environ.get("THREEDMF_FUZZ_SCALE", "1"))
NAMES = ["jorio_Bugdom__Ant", "jorio_Bugdom__Foot", "jorio_Bugdom__QueenBee", "jorio_Bugdom__RootSwing",
         "jorio_Nanosaur__Deinon", "jorio_Nanosaur__Diloph", "jorio_Nanosaur__Rex", "jorio_Nanosaur__Stego"]


def naive_merge(points: np.ndarray, tol: float) -> np.ndarray:
    """DecomposeATriMesh's loop, literally: first decomposed point within tol on every axis, else a new one."""
    tol32 = np.float32(tol)
    leaders: list[np.ndarray] = []
    out = []
    for v in points.astype(np.float32):
        for k, lead in enumerate(leaders):
            if np.all(np.abs(v - lead) < tol32):
                out.append(k)
                break
        else:
            leaders.append(v)
            out.append(len(leaders) - 1)
    return np.array(out, np.int64)


@pytest.mark.corpus
@pytest.mark.parametrize("name", NAMES)
def test_real_skeletons_match_their_models(corpus_dir: Path, name: str) -> None:
    model = corpus_dir / f"{name}.3dmf"
    skel_path = find_skeleton(str(model))
    assert skel_path == str(corpus_dir / "skeletons" / f"{name}.skeleton.rsrc")
    skel = load_skeleton(skel_path)
    doc = read(str(model))
    assert decomposed_point_count(doc) == skel.reference_point_count > 0
    assert not [f for f in check_skeleton(doc, skel, source_path=str(model)) if f.severity == ERROR]
    assert skel.version == 0x0110
    assert 1 <= len(skel.bones) <= 20 and skel.bones[0].parent == -1  # joint 0 is the base (NO_PREVIOUS_JOINT)
    assert all(-1 <= b.parent < i for i, b in enumerate(skel.bones))
    assert all(b.name.isprintable() and b.name for b in skel.bones)
    assert skel.animations and all(a.name.isprintable() and a.name for a in skel.animations)
    assert all(a.keyframe_counts.shape == (len(skel.bones),) for a in skel.animations)
    # every point belongs to some bone, indices inside RelP
    attached = np.concatenate([b.point_indices for b in skel.bones])
    assert attached.max() < skel.reference_point_count
    # the pomme target check runs the hook and finds no skeleton errors
    found = targets.check(doc, targets.POMME, source_path=str(model))
    assert not [f for f in found if "Reference Model" in f.message]


@pytest.mark.corpus
def test_known_names(corpus_dir: Path) -> None:
    ant = load_skeleton(str(corpus_dir / "skeletons" / "jorio_Bugdom__Ant.skeleton.rsrc"))
    assert [b.name for b in ant.bones][:2] == ["Pelvis", "Head"]
    assert [a.name for a in ant.animations][:2] == ["Standing", "Walk"]
    rex = load_skeleton(str(corpus_dir / "skeletons" / "jorio_Nanosaur__Rex.skeleton.rsrc"))
    assert "Head" in [b.name for b in rex.bones] and "Run" in [a.name for a in rex.animations]


@pytest.mark.corpus
def test_exact_against_the_games_loop(corpus_dir: Path) -> None:
    doc = read(str(corpus_dir / "jorio_Bugdom__QueenBee.3dmf"))
    pts = np.concatenate([np.asarray(n["points"], np.float32) for _, n in doc.walk() if n.type_name == "TriMesh"])
    assert np.array_equal(greedy_merge(pts, 0.001), naive_merge(pts, 0.001))


@settings(max_examples=120 * FUZZ, deadline=None)
@given(st.lists(st.tuples(*[st.integers(-6, 6)] * 3), min_size=0, max_size=60),
       st.sampled_from([0.0004, 0.0005, 0.0007, 0.001]))
def test_greedy_merge_equals_the_loop(cells, step) -> None:
    """Points on a grid finer than the tolerance: chains where transitive merging would differ from the game's."""
    pts = np.array(cells, np.float32).reshape(-1, 3) * np.float32(step)
    assert np.array_equal(greedy_merge(pts, np.float32(0.001)), naive_merge(pts, 0.001))


def test_non_finite_points_never_merge() -> None:
    pts = np.array([[np.nan, 0, 0], [np.nan, 0, 0], [np.inf, 0, 0], [np.inf, 0, 0], [0, 0, 0], [0, 0, 0.0005]],
                   np.float32)
    assert greedy_merge(pts, np.float32(0.001)).tolist() == [0, 1, 2, 3, 4, 4]


def test_big_mesh_is_vectorised() -> None:
    rng = np.random.default_rng(1)
    pts = rng.integers(0, 200, (200_000, 3)).astype(np.float32) * np.float32(0.01)
    out = greedy_merge(pts, np.float32(0.001))
    assert out.max() + 1 == len(np.unique(pts, axis=0))


def _singleton_leader(doc) -> tuple[tuple, int, int]:
    """(mesh path, row of a vertex alone in its decomposed point, row of another point's vertex) in mesh 0."""
    dec = decompose(doc)
    path, node = next((p, n) for p, n in doc.walk() if n.type_name == "TriMesh")
    n = len(node["points"])
    counts = np.bincount(dec.point_of_vertex)
    own = dec.point_of_vertex[:n]
    alone = [r for r in range(n) if counts[own[r]] == 1]
    other = next(r for r in range(n) if own[r] != own[alone[0]])
    return path, alone[0], other


@pytest.mark.corpus
def test_merging_two_points_is_reported_and_refused(corpus_dir: Path, tmp_path: Path) -> None:
    model = corpus_dir / "jorio_Bugdom__Foot.3dmf"
    skel = load_skeleton(str(corpus_dir / "skeletons" / "jorio_Bugdom__Foot.skeleton.rsrc"))
    doc = read(str(model))
    path, row, other = _singleton_leader(doc)
    points = doc.node_at(path)["points"]
    onto = SetArrayElements(path, "points", [row], points[other][None, :])
    # without the toggle: the edit is made, the check reports the game's error
    hist = History(doc)
    hist.push(onto)
    found = check_skeleton(doc, skel)
    assert any(f.severity == ERROR and "Reference Model has changed" in f.message for f in found)
    assert decomposed_point_count(doc) == skel.reference_point_count - 1
    hist.undo()
    assert not [f for f in check_skeleton(doc, skel) if f.severity == ERROR]
    # with "Keep skeleton valid": refused, the document and the history unchanged
    guard = SkeletonGuard(doc, skel, keep_valid=True)
    before = doc.node_at(path)["points"].copy()
    entries = len(hist)
    from threedmf.model.commands import CommandError
    with pytest.raises(CommandError, match="Keep skeleton valid"):
        hist.push(guard.wrap(SetArrayElements(path, "points", [row], points[other][None, :])))
    assert np.array_equal(doc.node_at(path)["points"], before) and len(hist) == entries
    # a small move that keeps the merged set and its order is fine
    nudged = before[row] + np.float32(0.0002)
    hist.push(guard.wrap(SetArrayElements(path, "points", [row], nudged[None, :])))
    assert np.array_equal(doc.node_at(path)["points"][row], nudged)
    assert guard.broken() is None and not [f for f in guard.findings() if f.severity == ERROR]
    # the validate hook finds the skeleton beside a copy of the model and reports a merge there
    shutil.copy(model, tmp_path / "Foot.3dmf")
    shutil.copy(skel.path, tmp_path / "Foot.skeleton.rsrc")
    hist.push(SetArrayElements(path, "points", [row], points[other][None, :]))
    hits = targets.check(doc, targets.POMME, source_path=str(tmp_path / "Foot.3dmf"))
    assert any("Reference Model has changed" in f.message for f in hits) and targets.refuses(hits)


def test_no_skeleton_no_findings(tmp_path: Path) -> None:
    (tmp_path / "Plain.3dmf").write_bytes(b"")
    assert find_skeleton(str(tmp_path / "Plain.3dmf")) is None
    assert skeleton_hook(None, targets.POMME, str(tmp_path / "Plain.3dmf")) == []
    assert skeleton_hook(None, targets.POMME, None) == []


def test_appledouble_name_is_found(tmp_path: Path) -> None:
    (tmp_path / "Bug.3dmf").write_bytes(b"")
    (tmp_path / "._Bug.skeleton").write_bytes(b"\x00\x05\x16\x07")
    assert find_skeleton(str(tmp_path / "Bug.3dmf")) == str(tmp_path / "._Bug.skeleton")


def test_unreadable_skeleton_is_one_finding(tmp_path: Path) -> None:
    (tmp_path / "Bug.3dmf").write_bytes(b"")
    (tmp_path / "Bug.skeleton.rsrc").write_bytes(b"\x00\x05\x16\x07\x00\x02\x00\x00" + bytes(20))
    found = skeleton_hook(None, targets.POMME, str(tmp_path / "Bug.3dmf"))
    assert len(found) == 1 and found[0].severity == ERROR and "cannot be read" in found[0].message


def test_missing_resources_are_named() -> None:
    with pytest.raises(SkeletonError, match="'Hedr' 1000 is missing"):
        skeleton_from_resources({})
    hedr = {"Hedr": {1000: (None, struct.pack(">4h", 0x110, 0, 1, 1))}}
    with pytest.raises(SkeletonError, match="'Bone' 1000 is missing"):
        skeleton_from_resources(hedr)
    hedr["Bone"] = {1000: (None, bytes(10))}
    with pytest.raises(SkeletonError, match="10 bytes, 84 needed"):
        skeleton_from_resources(hedr)


@pytest.mark.corpus
def test_engine_limits_are_errors(corpus_dir: Path) -> None:
    import dataclasses

    doc = read(str(corpus_dir / "jorio_Bugdom__Foot.3dmf"))
    skel = load_skeleton(str(corpus_dir / "skeletons" / "jorio_Bugdom__Foot.skeleton.rsrc"))
    many = dataclasses.replace(skel, bones=skel.bones * 7)  # 21 joints: MAX_JOINTS is 20
    assert any("21 joints" in f.message and f.severity == ERROR for f in check_skeleton(doc, many))
    anim = dataclasses.replace(skel.animations[0], keyframe_counts=np.full(3, 16))
    frames = dataclasses.replace(skel, animations=[anim])
    assert any("16 key frames" in f.message for f in check_skeleton(doc, frames))
    old = dataclasses.replace(skel, version=0x0100)
    assert any("0x0100" in f.message for f in check_skeleton(doc, old))


@pytest.mark.corpus
def test_validate_cli_reports_a_merged_point(corpus_dir: Path, tmp_path: Path) -> None:
    """``3dmf validate --target pomme`` on a model whose points no longer match its skeleton: exit 1, one line."""
    import subprocess
    import sys

    from threedmf.io import write

    doc = read(str(corpus_dir / "jorio_Bugdom__Foot.3dmf"))
    path, row, other = _singleton_leader(doc)
    History(doc).push(SetArrayElements(path, "points", [row], doc.node_at(path)["points"][other][None, :]))
    write(doc, str(tmp_path / "Foot.3dmf"))
    shutil.copy(corpus_dir / "skeletons" / "jorio_Bugdom__Foot.skeleton.rsrc", tmp_path / "Foot.skeleton.rsrc")
    run = subprocess.run([sys.executable, "-m", "threedmf.editor.cli", "validate", "--target", "pomme",
                          str(tmp_path / "Foot.3dmf")], capture_output=True, text=True, timeout=120)
    assert run.returncode == 1, run.stdout + run.stderr
    assert "Reference Model has changed! The TriMesh points merge into 273 decomposed points" in run.stdout + run.stderr
    shutil.copy(corpus_dir / "jorio_Bugdom__Foot.3dmf", tmp_path / "Foot.3dmf")
    ok = subprocess.run([sys.executable, "-m", "threedmf.editor.cli", "validate", "--target", "pomme",
                         str(tmp_path / "Foot.3dmf")], capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stdout + ok.stderr


@pytest.mark.corpus
def test_rebase_only_to_a_matching_state(corpus_dir: Path) -> None:
    doc = read(str(corpus_dir / "jorio_Bugdom__Foot.3dmf"))
    skel = load_skeleton(str(corpus_dir / "skeletons" / "jorio_Bugdom__Foot.skeleton.rsrc"))
    guard = SkeletonGuard(doc, skel)
    path, row, other = _singleton_leader(doc)
    hist = History(doc)
    hist.push(SetArrayElements(path, "points", [row], doc.node_at(path)["points"][other][None, :]))
    assert not guard.rebase() and guard.broken() is not None  # a broken state is never the one kept
    hist.undo()
    assert guard.rebase() and guard.broken() is None

"""The Skeleton panel: bones and animations of the skeleton beside the model, warnings and the keep-valid toggle."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")

from threedmf.editor.session import Session
from threedmf.io import read
from threedmf.model.commands import SetArrayElements
from threedmf.model.document import Document
from threedmf.model.skeleton import decompose
from threedmf.widgets.skeleton_panel import SkeletonPanel

pytestmark = pytest.mark.gui


def _rows(doc):
    """(mesh path, a vertex alone in its decomposed point, a vertex of another point) in the first TriMesh."""
    dec = decompose(doc)
    path, node = next((p, n) for p, n in doc.walk() if n.type_name == "TriMesh")
    n = len(node["points"])
    counts = np.bincount(dec.point_of_vertex)
    alone = next(r for r in range(n) if counts[dec.point_of_vertex[r]] == 1)
    other = next(r for r in range(n) if dec.point_of_vertex[r] != dec.point_of_vertex[alone])
    return path, alone, other


def test_panel_shows_bones_and_animations_and_guards_edits(qtbot, corpus_dir):
    doc = read(corpus_dir / "jorio_Nanosaur__Rex.3dmf")
    session = Session(doc)
    panel = SkeletonPanel(session)
    qtbot.addWidget(panel)
    assert panel.skeleton is not None and panel.bones.topLevelItemCount() == 1  # one root bone, the rest below it
    names = []

    def walk(item):
        names.append(item.text(0).split(": ", 1)[1])
        for i in range(item.childCount()):
            walk(item.child(i))
    walk(panel.bones.topLevelItem(0))
    assert len(names) == len(panel.skeleton.bones) and "Head" in names
    assert panel.animations.topLevelItemCount() == len(panel.skeleton.animations)
    assert "326 decomposed points = 326" in panel.summary.text()

    path, alone, other = _rows(doc)
    points = doc.node_at(path)["points"]
    warnings: list[str] = []
    panel.warning.connect(warnings.append)
    # an edit that merges two points: made, and reported at once (status bar signal and findings)
    assert session.push(SetArrayElements(path, "points", [alone], points[other][None, :]))
    assert warnings and "Reference Model has changed" in warnings[-1]
    assert any(f.severity == "error" for f in panel.current_findings)
    session.undo()
    assert not [f for f in panel.current_findings if f.severity == "error"]
    # with Keep skeleton valid: refused, document unchanged
    panel.keep_valid.setChecked(True)
    refused: list[str] = []
    session.refused.connect(refused.append)
    before = doc.node_at(path)["points"].copy()
    assert not session.push(SetArrayElements(path, "points", [alone], points[other][None, :]))
    assert refused and "Keep skeleton valid" in refused[-1]
    assert np.array_equal(doc.node_at(path)["points"], before)
    # a move that keeps the merged set is fine
    assert session.push(SetArrayElements(path, "points", [alone], (before[alone] + np.float32(0.0002))[None, :]))


def test_no_skeleton_for_other_documents(qtbot, corpus_dir):
    session = Session(Document())
    panel = SkeletonPanel(session)
    qtbot.addWidget(panel)
    seen: list[bool] = []
    panel.available.connect(seen.append)
    assert panel.skeleton is None and panel.filter_command("x") == "x"
    session.set_document(read(corpus_dir / "jorio_Bugdom__Foot.3dmf"))
    assert seen == [True] and panel.skeleton is not None and len(panel.skeleton.bones) == 3
    session.set_document(read(corpus_dir / "jwwalker_Quesa__Box.3dmf"))
    assert seen == [True, False] and panel.skeleton is None

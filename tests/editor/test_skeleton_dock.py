"""The editor with a skeleton model open: the Skeleton dock appears, a breaking edit reaches status bar and Findings."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from threedmf.model.commands import SetArrayElements
from threedmf.model.skeleton import decompose

from tests.conftest import main_window, open_and_wait

pytestmark = pytest.mark.gui


def test_skeleton_dock_status_and_findings(qtbot, tmp_path, corpus_dir):
    window = main_window(tmp_path)
    window.file_ops.ask_save = lambda name: "discard"
    try:
        window.show()
        open_and_wait(qtbot, window, corpus_dir / "jorio_Bugdom__Foot.3dmf")
        dock = window.dock("skeletonPanel")
        assert dock is not None and dock.isVisible()
        doc = window.session.doc
        dec = decompose(doc)
        path, node = next((p, n) for p, n in doc.walk() if n.type_name == "TriMesh")
        counts = np.bincount(dec.point_of_vertex)
        n = len(node["points"])
        alone = next(r for r in range(n) if counts[dec.point_of_vertex[r]] == 1)
        other = next(r for r in range(n) if dec.point_of_vertex[r] != dec.point_of_vertex[alone])
        assert window.session.push(SetArrayElements(path, "points", [alone], node["points"][other][None, :]))
        assert "Reference Model has changed" in window.statusBar().currentMessage()
        assert any("Reference Model has changed" in f.message for f in window.findings.findings)
        window.session.undo()
        assert not any("Reference Model has changed" in f.message for f in window.findings.findings)
        open_and_wait(qtbot, window, corpus_dir / "jwwalker_Quesa__Box.3dmf")
        assert not dock.isVisible()
    finally:
        window.close()
        window.deleteLater()

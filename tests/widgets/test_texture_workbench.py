"""The Texture dock driven through its real widgets and mouse events; every edit one undo step."""
from __future__ import annotations

import copy

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")

from PySide6.QtCore import QPoint, Qt  # noqa: E402

from tests.conftest import corpus_root, main_window, open_and_wait  # noqa: E402
from threedmf.editor.session import Session  # noqa: E402
from threedmf.io.files import read_bytes, write_bytes  # noqa: E402
from threedmf.model import Document, first_difference, new  # noqa: E402
from threedmf.model import texture_edit as te  # noqa: E402
from threedmf.widgets.texture_workbench import ImportPreview, TextureWorkbench  # noqa: E402

pytestmark = pytest.mark.gui
TEX = ("0", "c0", "c0", "c0")


def _doc(type_name: str = "RGB32") -> Document:
    rng = np.random.default_rng(3)
    rgba = rng.integers(0, 256, (8, 8, 4), dtype=np.uint8)
    rgba[..., 3] = 255
    texture = new("PixmapTexture", **te.encode_pixels(rgba, type_name))
    mesh = new("TriMesh", children=[new("AttributeSet", children=[new("TextureShader", children=[texture])])],
               triangles=np.array([[0, 1, 2]], np.uint32),
               points=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32))
    doc = Document()
    doc.roots.append(mesh)
    return doc


@pytest.fixture
def bench(qtbot):
    session = Session(_doc())
    widget = TextureWorkbench(session)
    widget.resize(420, 560)
    qtbot.addWidget(widget)
    widget.show()
    qtbot.waitExposed(widget)
    session.select([("0",)])  # the mesh: its texture is found under it
    return session, widget


def _snapshot(doc: Document) -> Document:
    """A copy of the document's objects (the session's document has Qt subscribers, which do not copy)."""
    twin = Document()
    twin.roots = copy.deepcopy(doc.roots)
    return twin


def _reloaded_alpha(doc: Document) -> list[np.ndarray]:
    return [te.texture_rgba(read_bytes(write_bytes(doc, enc)), TEX)[..., 3] for enc in ("binary", "text")]


def test_shows_the_texture_of_the_selected_object(bench) -> None:
    session, widget = bench
    assert widget.path == TEX
    assert widget.pixel_type.currentText() == "RGB32"
    assert "8 × 8" in widget.info.text()
    session.select([])
    assert widget.path is None and not widget.pixel_type.isEnabled()
    session.select([TEX])
    assert widget.path == TEX and widget.pixel_type.isEnabled()


def _wheel(target, delta: int) -> None:
    from PySide6.QtCore import QPointF
    from PySide6.QtGui import QWheelEvent
    from PySide6.QtWidgets import QApplication

    pos = QPointF(2, 2)
    event = QWheelEvent(pos, target.mapToGlobal(pos), QPoint(0, 0), QPoint(0, delta), Qt.MouseButton.NoButton,
                        Qt.KeyboardModifier.NoModifier, Qt.ScrollPhase.NoScrollPhase, False)
    QApplication.sendEvent(target, event)


def test_zoom_and_alpha_only(bench, qtbot) -> None:
    _session, widget = bench
    widget.zoom_box.setCurrentText("4×")
    assert widget.canvas.width() == 32
    widget.zoom_box.setCurrentText("1:1")
    assert widget.canvas.width() == 8
    _wheel(widget.canvas, 120)  # a real wheel event: zoom in
    assert widget.canvas.width() == 16
    _wheel(widget.canvas, -120)
    _wheel(widget.canvas, -120)
    assert widget.canvas.width() == 4
    widget.zoom_box.setCurrentText("Fit")
    assert widget.canvas.width() > 16
    widget.alpha_only.setChecked(True)
    assert widget.canvas.image.pixelColor(0, 0).red() == 255  # opaque alpha shown as white


def test_pixel_type_combo_threshold_and_clamp_are_undoable(bench, qtbot) -> None:
    session, widget = bench
    before = _snapshot(session.doc)
    widget.pixel_type.setCurrentText("ARGB16")
    widget.pixel_type.activated.emit(widget.pixel_type.currentIndex())
    assert session.doc.node_at(TEX).fields["pixelType"] == te.PIXEL_CODES["ARGB16"]
    assert "rowBytes 16" in widget.info.text()
    qtbot.mouseClick(widget.u_clamp, Qt.MouseButton.LeftButton)
    assert te.boundaries(session.doc, TEX) == (1, 0) and widget.u_clamp.isChecked()
    qtbot.mouseClick(widget.v_clamp, Qt.MouseButton.LeftButton)
    assert te.boundaries(session.doc, TEX) == (1, 1)
    widget.threshold.setValue(200)
    qtbot.mouseClick(widget.threshold_apply, Qt.MouseButton.LeftButton)  # opaque stays opaque
    assert (widget.rgba[..., 3] == 255).all()
    widget.threshold_source.setCurrentText("luminance")
    widget.threshold.setValue(100)
    lum = (te.texture_rgba(session.doc, TEX)[..., :3].astype(int) * [299, 587, 114]).sum(-1) // 1000
    qtbot.mouseClick(widget.threshold_apply, Qt.MouseButton.LeftButton)
    assert session.doc.node_at(TEX).fields["pixelType"] == te.PIXEL_CODES["ARGB16"]
    assert np.array_equal(widget.rgba[..., 3] == 255, lum >= 100)
    for alpha in _reloaded_alpha(session.doc):
        assert np.array_equal(alpha == 255, lum >= 100)
    assert len(session.history) == 5
    for _ in range(5):
        session.undo()
    assert first_difference(session.doc, before) is None
    assert widget.pixel_type.currentText() == "RGB32" and not widget.u_clamp.isChecked()


def test_paint_drag_with_real_mouse_events_is_one_step(bench, qtbot) -> None:
    session, widget = bench
    before = _snapshot(session.doc)
    widget.zoom_box.setCurrentText("8×")
    qtbot.mouseClick(widget.paint, Qt.MouseButton.LeftButton)
    assert widget.paint.isChecked()
    canvas = widget.canvas
    qtbot.mousePress(canvas, Qt.MouseButton.LeftButton, pos=canvas.widget_pos(1, 2))
    for x in (2, 3, 4):
        qtbot.mouseMove(canvas, canvas.widget_pos(x, 2))
    qtbot.mouseRelease(canvas, Qt.MouseButton.LeftButton, pos=canvas.widget_pos(4, 2))
    assert len(session.history) == 1
    expected = np.full((8, 8), 255, np.uint8)
    expected[2, 1:5] = 0
    node = session.doc.node_at(TEX)
    assert node.fields["pixelType"] == te.PIXEL_CODES["ARGB32"]
    assert np.array_equal(widget.rgba[..., 3], expected)
    for alpha in _reloaded_alpha(session.doc):
        assert np.array_equal(alpha, expected)
    widget.paint_mode.setCurrentIndex(1)  # set: a second stroke, a second step
    qtbot.mouseClick(canvas, Qt.MouseButton.LeftButton, pos=canvas.widget_pos(3, 2))
    expected[2, 3] = 255
    assert len(session.history) == 2 and np.array_equal(widget.rgba[..., 3], expected)
    session.undo()
    session.undo()
    assert first_difference(session.doc, before) is None


def test_import_preview_equals_what_is_applied(bench, qtbot) -> None:
    session, widget = bench
    rng = np.random.default_rng(9)
    image = rng.integers(0, 256, (5, 7, 4), dtype=np.uint8)
    dialog = ImportPreview(image, "ARGB16")
    qtbot.addWidget(dialog)
    dialog.types.setCurrentText("RGB16")
    assert widget.import_rgba(image, dialog.type_name)
    assert np.array_equal(widget.rgba, dialog.preview)
    assert session.doc.node_at(TEX).fields["pixelType"] == te.PIXEL_CODES["RGB16"]
    session.undo()
    assert widget.rgba.shape == (8, 8, 4)


def test_export_png(bench, tmp_path) -> None:
    from PySide6.QtGui import QImage

    from threedmf.widgets.texture_view import qimage_to_rgba

    _session, widget = bench
    out = tmp_path / "t.png"
    widget.export_to(str(out))
    assert np.array_equal(qimage_to_rgba(QImage(str(out))), widget.rgba)


def test_main_window_texture_dock(qtbot, tmp_path) -> None:
    source = corpus_root() / "jwwalker_Quesa__tx-argb16-big.3dmf"
    if not source.exists():
        pytest.skip("corpus file absent")
    window = main_window(tmp_path)
    qtbot.addWidget(window)
    window.show()
    open_and_wait(qtbot, window, source)
    dock = window.dock("textureWorkbench")
    assert dock is not None
    from PySide6.QtWidgets import QMenu, QPushButton

    assert dock.toggleViewAction() in window.findChild(QMenu, "viewMenu").actions()  # View > Texture
    window.session.select([("1",)])
    assert window.texture_workbench.path == ("1", "c1", "c0", "c0")
    assert window.texture_workbench.pixel_type.currentText() == "ARGB16"
    assert dock.isVisible()
    window.session.select([("0", "c1", "c0", "c0")])  # Properties of the RGB16 texture: its button opens the dock
    window.texture_workbench.show_path(None)
    dock.hide()
    button = window.property_panel.findChild(QPushButton, "textureOpenWorkbench")
    assert button is not None and button.isVisible()
    qtbot.mouseClick(button, Qt.MouseButton.LeftButton)
    assert window.texture_workbench.path == ("0", "c1", "c0", "c0")
    assert window.texture_workbench.pixel_type.currentText() == "RGB16"
    assert dock.isVisible()
    window.file_ops.ask_save = lambda name: "discard"
    window.close()


def test_follows_the_selection_when_paths_shift(bench) -> None:
    from threedmf.model.commands import Delete, Insert

    session, widget = bench
    assert session.push(Insert((), "roots", 0, new("Box")))  # the textured mesh is now root 1
    assert widget.path != ("0", "c0", "c0", "c0")  # never a stale path
    session.select([("1",)])
    assert widget.path == ("1", "c0", "c0", "c0")
    assert session.push(Delete(("1",)))
    assert widget.path is None and not widget.pixel_type.isEnabled()

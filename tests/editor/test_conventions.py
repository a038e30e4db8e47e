"""Issue 12 point 5: the conventions users bring from other 3D tools, with real widgets and events."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")
pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QPoint, QPointF, QSettings, Qt
from PySide6.QtGui import QImage, QWheelEvent
from PySide6.QtWidgets import QApplication, QMenu, QMessageBox, QWidgetAction

from tests.conftest import REPO_ROOT, main_window, open_and_wait

pytestmark = pytest.mark.gui
SAMPLE = REPO_ROOT / "editor" / "samples" / "sample.3dmf"


@pytest.fixture
def window(qtbot, tmp_path):
    made = main_window(tmp_path)
    made.file_ops.ask_save = lambda name: "discard"
    made.resize(1280, 800)
    made.show()
    qtbot.waitExposed(made)
    open_and_wait(qtbot, made, SAMPLE)
    made.scene_view.wait_build(20)
    made.scene_view.set_view("front")

    def drawn() -> bool:
        made.scene_view.render_now()
        image = made.scene_view.grab_array()
        return bool(np.any(image != image[1, 1]))

    qtbot.waitUntil(drawn, timeout=10000)  # the first frame of a new window may come a little later
    yield made
    made.file_ops.ask_save = lambda name: "discard"
    made.close()
    made.deleteLater()


def _toolbar_buttons(bar):
    return [a for a in bar.actions() if not a.isSeparator()]


def test_toolbar_fits_1280_with_icons_and_tooltips(window, qtbot):
    bar = window.scene_view.toolbar
    qtbot.wait(50)
    assert window.width() <= 1280
    # every action is shown on the bar itself: none moved into the overflow (») menu
    hidden = [a.objectName() for a in _toolbar_buttons(bar) if not bar.widgetForAction(a).isVisible()]
    assert hidden == []
    assert bar.sizeHint().width() <= bar.width(), (bar.sizeHint().width(), bar.width())
    assert bar.toolButtonStyle() == Qt.ToolButtonStyle.ToolButtonIconOnly
    for action in _toolbar_buttons(bar):
        if isinstance(action, QWidgetAction):
            continue  # the pick-mode box and pick-ID field
        assert not action.icon().isNull(), action.objectName()
        assert action.text().replace("&", "") in action.toolTip()
        for key in action.shortcuts():
            assert key.toString() in action.toolTip(), (action.objectName(), action.toolTip())
    assert "(F)" in window.scene_view.fit_selection_action.toolTip()


def test_view_menu_pick_mode_and_pick_id(window, qtbot, monkeypatch):
    view_menu = window.findChild(QMenu, "viewMenu")
    menu = window.findChild(QMenu, "pickModeMenu")
    assert menu is not None and menu.menuAction() in view_menu.actions()
    face = window.findChild(type(view_menu.actions()[0]), "action_pick_mode_face")
    face.trigger()
    assert window.scene_view.picking.mode == "face"
    assert window.scene_view.picking.mode_box.currentData() == "face"
    window.scene_view.picking.set_mode("vertex")
    assert window.findChild(type(face), "action_pick_mode_vertex").isChecked()
    from PySide6.QtWidgets import QInputDialog

    monkeypatch.setattr(QInputDialog, "getInt", lambda *a, **k: (7, True))
    pick_id = window.actions_by_name["pick_id"]
    assert pick_id in view_menu.actions()
    pick_id.trigger()
    assert window.scene_view.picking.pick_id == 7
    assert window.scene_view.picking.id_box.value() == 7


def _object_pixel(view):
    """A viewport point showing an object: the middle of the drawn (non-background) pixels."""
    image = view.grab_array()
    background = image[1, 1]
    ys, xs = np.nonzero(np.any(image != background, axis=2))
    assert len(xs), "nothing drawn"
    i = len(xs) // 2
    order = np.lexsort((xs, ys))
    y, x = ys[order[i]], xs[order[i]]
    dpr = view.plotter.devicePixelRatioF()
    return int(x / dpr), int(y / dpr)


def test_status_bar_under_the_mouse(window, qtbot):
    from threedmf.model.paths import format_path

    view = window.scene_view
    x, y = _object_pixel(view)
    hits = view.pick(x, y)
    assert hits
    qtbot.mouseMove(view.plotter, QPoint(x, y))
    label = window.conventions.status.hover_label
    qtbot.waitUntil(lambda: label.text() != "", timeout=3000)
    assert format_path(hits[0].path) in label.text()
    assert hits[0].type_name in label.text()
    px = f"{hits[0].position[0]:.4g}"
    assert px in label.text()
    scene = window.conventions.status.scene_label.text()
    assert f"{len(window.session.doc.roots)} objects" in scene and "triangles" in scene
    # a part mode names the part under the mouse too
    view.picking.set_mode("vertex")
    part_hits = view.pick(x, y)
    assert part_hits and part_hits[0].part == "vertex"  # the sample's TriMesh is under that pixel

    def hover_names_the_vertex() -> bool:
        # hover is coalesced to the latest mouse position: wiggle until a pick in the new mode has landed
        # (under a loaded machine one move can be absorbed while the view is busy)
        qtbot.mouseMove(view.plotter, QPoint(x + 1, y))
        qtbot.wait(30)
        qtbot.mouseMove(view.plotter, QPoint(x, y))
        qtbot.wait(120)
        return "vertex" in label.text()

    qtbot.waitUntil(hover_names_the_vertex, timeout=8000)
    assert f"vertex {part_hits[0].index}" in label.text()
    view.picking.set_mode("file")
    # selection summary follows a click
    qtbot.mouseClick(view.plotter, Qt.MouseButton.LeftButton, pos=QPoint(x, y))
    assert format_path(hits[0].path) in window.conventions.status.selection_label.text()


def test_escape_and_ctrl_a(window, qtbot):
    view = window.scene_view
    window.activateWindow()
    view.plotter.setFocus()
    qtbot.waitUntil(lambda: QApplication.focusWidget() is view.plotter, timeout=2000)
    qtbot.keyClick(view.plotter, Qt.Key.Key_A, Qt.KeyboardModifier.ControlModifier)
    assert len(window.session.selection.paths) == len(window.session.doc.roots) > 0
    assert "selected" in window.conventions.status.selection_label.text()
    qtbot.keyClick(view.plotter, Qt.Key.Key_Escape)
    assert window.session.selection.paths == ()
    # in the tree's filter box Escape clears the filter and keeps the selection
    window.session.select([("1",)])
    box = window.object_tree.filter_edit
    box.setFocus()
    qtbot.waitUntil(lambda: QApplication.focusWidget() is box, timeout=2000)
    qtbot.keyClicks(box, "Tri")
    qtbot.keyClick(box, Qt.Key.Key_Escape)
    assert box.text() == "" and window.session.selection.paths == (("1",),)
    tree = window.object_tree.view
    qtbot.waitUntil(lambda: QApplication.focusWidget() is tree, timeout=2000)
    qtbot.keyClick(tree, Qt.Key.Key_Escape)
    assert window.session.selection.paths == ()


def test_turntable_default_and_trackball_option(window, tmp_path):
    import vtk

    interactor = window.scene_view.plotter.iren.interactor
    assert isinstance(interactor.GetInteractorStyle(), vtk.vtkInteractorStyleTerrain)
    window.findChild(QMenu, "orbitMenu").actions()[1].trigger()
    assert isinstance(interactor.GetInteractorStyle(), vtk.vtkInteractorStyleTrackballCamera)
    assert window.conventions.prefs.orbit_style == "trackball"


def test_wheel_zooms_to_the_cursor(window, qtbot):
    view = window.scene_view
    x, y = _object_pixel(view)
    target = np.asarray(view.pick(x, y)[0].position)
    cam = view.renderer.GetActiveCamera()
    before = np.linalg.norm(np.array(cam.GetPosition()) - target)
    event = QWheelEvent(QPointF(x, y), QPointF(view.plotter.mapToGlobal(QPoint(x, y))), QPoint(0, 0),
                        QPoint(0, 120), Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier,
                        Qt.ScrollPhase.NoScrollPhase, False)
    QApplication.sendEvent(view.plotter, event)
    after = np.linalg.norm(np.array(cam.GetPosition()) - target)
    assert after == pytest.approx(before / 1.2, rel=1e-6)
    # the point under the cursor stays under it
    moved = view.world_to_widget(target)
    assert abs(moved.x() - x) <= 2 and abs(moved.y() - y) <= 2
    # zoom to cursor off: the wheel still zooms (turntable has no wheel of its own), towards the focal point
    window.conventions.wheel.enabled = False
    focal = np.array(cam.GetFocalPoint())
    distance = cam.GetDistance()
    QApplication.sendEvent(view.plotter, event)
    assert cam.GetDistance() == pytest.approx(distance / 1.2, rel=1e-6)
    assert np.allclose(cam.GetFocalPoint(), focal)


def test_export_image_matches_render(window, tmp_path, monkeypatch):
    from threedmf.editor import preferences
    from threedmf.widgets.offscreen import render

    out = tmp_path / "shot.png"
    monkeypatch.setattr(preferences.ExportImageDialog, "exec", lambda self: (self.width_box.setValue(320),
                        self.height_box.setValue(200), self.view_box.setCurrentText("iso"),
                        preferences.QDialog.DialogCode.Accepted)[-1])
    monkeypatch.setattr(preferences.QFileDialog, "getSaveFileName", lambda *a, **k: (str(out), ""))
    window.actions_by_name["export_image"].trigger()
    image = QImage(str(out))
    assert (image.width(), image.height()) == (320, 200)
    expected, _ = render(window.session.doc, (320, 200), "iso")
    got = image.convertToFormat(QImage.Format.Format_RGB888)
    array = np.frombuffer(got.constBits(), np.uint8).reshape(200, got.bytesPerLine())[:, :960].reshape(200, 320, 3)
    assert np.array_equal(array, expected)
    jpeg = tmp_path / "shot.jpg"
    preferences.export_image(window.session.doc, jpeg, (64, 48), "front")
    assert jpeg.read_bytes()[:2] == b"\xff\xd8" and QImage(str(jpeg)).width() == 64


def test_preferences_persisted(window, tmp_path, qtbot):
    ini = tmp_path / "settings.ini"
    dialog = window.conventions.preferences_dialog()
    dialog.set_colour("#204060")
    dialog.orbit_box.setCurrentIndex(1)
    dialog.zoom_box.setChecked(False)
    dialog.accept()
    view = window.scene_view
    assert view.pixel_at(2, 2) == (38, 43, 56)  # the sample's own ImageClearColor (0.15 0.17 0.22) wins
    window.file_ops.new_document()
    qtbot.waitUntil(lambda: view.builder.scene is not None and view.builder.scene.clear_color is None, timeout=5000)
    view.wait_build(20)
    view.render_now()
    assert view.pixel_at(2, 2) == (0x20, 0x40, 0x60)  # a file without one shows the user's background
    assert window.conventions.wheel.enabled is False
    stored = QSettings(str(ini), QSettings.Format.IniFormat)
    assert stored.value("view/background") == "#204060"
    assert stored.value("view/orbit_style") == "trackball"
    from threedmf.editor.preferences import Preferences

    again = Preferences(stored)
    assert (again.background, again.orbit_style, again.zoom_to_cursor) == ("#204060", "trackball", False)


def test_about_shows_version(window, monkeypatch):
    import threedmf

    shown = []
    monkeypatch.setattr(QMessageBox, "about", lambda parent, title, text: shown.append(text))
    window.actions_by_name["about"].trigger()
    assert shown and threedmf.__version__ in shown[0]


# -- the property panel ----------------------------------------------------------------------------------
def _panel(qtbot, doc, width: int = 520):
    from threedmf.editor.session import Session
    from threedmf.widgets.property_panel import PropertyPanel

    session = Session(doc)
    panel = PropertyPanel(session)
    qtbot.addWidget(panel)
    panel.resize(width, 800)
    panel.show()
    return session, panel


def test_counts_read_only_and_colours_with_four_decimals(qtbot):
    from threedmf.io import read_bytes
    from threedmf.model.catalogue_data import CATALOGUE
    from threedmf.widgets.field_editors import ReadOnlyEditor

    doc = read_bytes(b"3DMetafile ( 1 6 Normal toc> )\n"
                     b"TriMesh ( 1 0 0 0 3 0  0 1 2  0 0 0 1 0 0 0 1 0  0 0 0 1 1 0 False )\n"
                     b"DiffuseColor ( 0.1234 0.5678 0.9012 )\n")
    session, panel = _panel(qtbot, doc, 300)
    session.select([("0",)])
    for name in CATALOGUE["TriMesh"].derived:
        if name in panel.editors:
            assert type(panel.editors[name]) is ReadOnlyEditor, name
    session.select([("1",)])
    qtbot.wait(20)
    for box, expected in zip(panel.editors["diffuseColor"].boxes, ("0.1234", "0.5678", "0.9012")):
        assert box.text() == expected
        room = box.lineEdit().width()
        assert box.lineEdit().fontMetrics().horizontalAdvance(expected) <= room, (expected, room)


def test_texture_preview_scaled_to_fit_not_cropped(qtbot):
    from threedmf.model import Document, new
    from threedmf.model.scene.pixels import encode_image

    rgba = np.zeros((64, 400, 4), np.uint8)
    rgba[..., 3] = 255
    rgba[:, -1, :3] = 255  # a white last column: cropped previews lose it
    doc = Document()
    doc.roots.append(new("PixmapTexture", **encode_image(rgba)))
    for width in (300, 560):
        session, panel = _panel(qtbot, doc, width)
        session.select([("0",)])
        qtbot.wait(20)
        label = panel.texture.image_label
        pix = label.pixmap()
        assert pix.width() <= label.contentsRect().width()
        # the preview uses the room it has (not a fixed thumbnail), up to the image's own size
        assert pix.width() >= min(400, label.contentsRect().width() - 2)
        assert pix.width() / pix.height() == pytest.approx(400 / 64, rel=0.05)
        last = pix.toImage().pixelColor(pix.width() - 1, pix.height() // 2)
        assert last.red() > 100  # the image's last column is still in the preview


def test_tree_labels_name_codes():
    from threedmf.model import new
    from threedmf.model.tree_index import node_text

    fill = new("FillStyle", fill=1)
    assert "Edges" in node_text(fill) and "1" not in node_text(fill).split("—")[-1]
    array = new("AttributeArray", attributeType=3, reserved=0, positionOfArray=2, positionInArray=0, useArrayFlag=0,
                values=np.zeros((2, 3), np.float32))
    assert "Normal per vertex" in node_text(array)


def test_actions_added_later_get_icons_and_tooltips(window, qtbot):
    from PySide6.QtGui import QAction

    action = QAction("Isolate", window.scene_view)
    action.setObjectName("view_isolate_probe")
    action.setShortcut("I")
    window.scene_view.toolbar.addAction(action)
    qtbot.waitUntil(lambda: not action.icon().isNull(), timeout=2000)
    assert action.toolTip() == "Isolate (I)"
    window.scene_view.toolbar.removeAction(action)

"""Editor conventions users expect from other 3D tools (issue 12, point 5).

Turntable orbit by default (trackball as an option), zoom towards the point
under the cursor, Escape clears / Ctrl+A selects all, a status bar that says
what the scene holds, what is selected and what is under the mouse, File ▸
Export Image… through the same off-screen renderer as ``3dmf render``, and
Edit ▸ Preferences (background colour, orbit style, zoom to cursor) kept in
QSettings.  Everything is attached by :func:`install` so the main window
stays an assembly of parts.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from PySide6.QtCore import QEvent, QObject, Qt
from PySide6.QtGui import QAction, QActionGroup, QColor, QKeySequence
from PySide6.QtWidgets import (
    QColorDialog,
    QComboBox,
    QCheckBox,
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QFormLayout,
    QLabel,
    QMenu,
    QMessageBox,
    QPushButton,
    QSpinBox,
    QWidget,
)

ORBIT_STYLES = ("turntable", "trackball")
DEFAULT_BACKGROUND = "#737880"  # close to offscreen.DEFAULT_BACKGROUND (0.45, 0.47, 0.5)
IMAGE_VIEWS = ("file", "iso", "front", "back", "left", "right", "top", "bottom")
WHEEL_STEP = 1.2  # distance factor per wheel notch


# -- preferences in QSettings ---------------------------------------------------------------------
class Preferences:
    """The user's preferences on a QSettings (the window's Settings.q, so tests use temporary files)."""

    def __init__(self, qsettings):
        self.q = qsettings

    @property
    def orbit_style(self) -> str:
        value = str(self.q.value("view/orbit_style", "turntable"))
        return value if value in ORBIT_STYLES else "turntable"

    @orbit_style.setter
    def orbit_style(self, value: str) -> None:
        if value not in ORBIT_STYLES:
            raise ValueError(f"orbit style must be one of {', '.join(ORBIT_STYLES)}")
        self.q.setValue("view/orbit_style", value)

    @property
    def background(self) -> str:
        value = str(self.q.value("view/background", DEFAULT_BACKGROUND))
        return value if QColor(value).isValid() else DEFAULT_BACKGROUND

    @background.setter
    def background(self, value: str) -> None:
        if not QColor(value).isValid():
            raise ValueError(f"not a colour: {value!r}")
        self.q.setValue("view/background", QColor(value).name())

    @property
    def zoom_to_cursor(self) -> bool:
        return str(self.q.value("view/zoom_to_cursor", "true")).lower() in ("true", "1")

    @zoom_to_cursor.setter
    def zoom_to_cursor(self, on: bool) -> None:
        self.q.setValue("view/zoom_to_cursor", "true" if on else "false")

    def sync(self) -> None:
        self.q.sync()


# -- the view: orbit style, background, zoom to cursor ----------------------------------------------
def apply_orbit_style(view, style: str) -> None:
    """Turntable (VTK's terrain style: the up axis stays up) or trackball (free rotation)."""
    from threedmf.widgets.vtk_light import vtk

    if style not in ORBIT_STYLES:
        raise ValueError(f"orbit style must be one of {', '.join(ORBIT_STYLES)}")
    interactor = view.plotter.iren.interactor if hasattr(view.plotter.iren, "interactor") else view.plotter.iren
    made = vtk.vtkInteractorStyleTerrain() if style == "turntable" else vtk.vtkInteractorStyleTrackballCamera()
    made.SetDefaultRenderer(view.renderer)
    interactor.SetInteractorStyle(made)
    view.orbit_style = style
    view._orbit_style_object = made  # kept alive beside the interactor


def apply_background(view, colour: str) -> None:
    """The view's background for files without an ImageClearColor (a file's own colour wins, as in ``3dmf render``)."""
    c = QColor(colour)
    view.default_background = (c.redF(), c.greenF(), c.blueF())
    view.background_colour = c.name()
    scene = view.builder.scene
    if scene is None or scene.clear_color is None:
        view.renderer.SetBackground(*view.default_background)
        view._render()  # a full frame: the saved backdrop image still has the old colour


def zoom_to_point(view, x: float, y: float, factor: float) -> None:
    """Move the camera towards (factor > 1) the world point under widget point (x, y), or away from it.

    The point under the cursor stays under the cursor: position and focal point both move along the
    line towards it.  Empty space uses the focal plane's point under the cursor."""
    from threedmf.widgets.picking import ray_at

    cam = view.renderer.GetActiveCamera()
    hits = view.pick(x, y)
    if hits:
        target = np.asarray(hits[0].position, np.float64)
    else:
        dpr = view.plotter.devicePixelRatioF()
        origin, direction, _tol, _slope = ray_at(view.renderer, x * dpr, y * dpr)
        origin, direction = np.asarray(origin, np.float64), np.asarray(direction, np.float64)
        focal, position = np.array(cam.GetFocalPoint()), np.array(cam.GetPosition())
        normal = focal - position
        denom = float(np.dot(normal, direction))
        t = float(np.dot(normal, focal - origin)) / denom if abs(denom) > 1e-12 else 0.0
        target = origin + direction * t
    if cam.GetParallelProjection():
        # orthographic: scale, then shift so the point stays put
        cam.SetParallelScale(cam.GetParallelScale() / factor)
    keep = 1.0 - 1.0 / factor
    position, focal = np.array(cam.GetPosition()), np.array(cam.GetFocalPoint())
    if not cam.GetParallelProjection():
        cam.SetPosition(*(position + (target - position) * keep))
    cam.SetFocalPoint(*(focal + (target - focal) * keep))
    if cam.GetParallelProjection():
        cam.SetPosition(*(position + (target - focal) * keep))
    view.renderer.ResetCameraClippingRange()
    view.render_now()


class WheelZoom(QObject):
    """Wheel over the viewport: zoom to the cursor, or (preference off) towards the view's centre.

    Handled here rather than by VTK because VTK's terrain (turntable) style has no wheel zoom."""

    def __init__(self, view, enabled: bool = True):
        super().__init__(view)
        self.view = view
        self.enabled = enabled
        view.plotter.installEventFilter(self)

    def eventFilter(self, obj, event) -> bool:  # noqa: N802 - Qt's name
        if event.type() == QEvent.Type.Wheel:
            steps = event.angleDelta().y() / 120.0
            if steps and self.enabled:
                p = event.position()
                zoom_to_point(self.view, p.x(), p.y(), WHEEL_STEP ** steps)
            elif steps:
                self.view.zoom(WHEEL_STEP ** steps)
            return True
        return False


# -- status bar --------------------------------------------------------------------------------------
class StatusInfo(QObject):
    """Permanent status-bar labels: scene counts, the selection, and the hover hit (object, part, position)."""

    def __init__(self, window):
        super().__init__(window)
        self.window = window
        self.scene_label = QLabel()
        self.scene_label.setObjectName("statusScene")
        self.selection_label = QLabel()
        self.selection_label.setObjectName("statusSelection")
        self.hover_label = QLabel()
        self.hover_label.setObjectName("statusHover")
        bar = window.statusBar()
        for label in (self.hover_label, self.selection_label, self.scene_label):
            bar.addPermanentWidget(label)
        session, view = window.session, window.scene_view
        session.selection_changed.connect(self.update_selection)
        session.part_changed.connect(self.update_selection)
        session.replaced.connect(self.update_selection)
        view.build_finished.connect(self.update_scene)
        view.evaluated.connect(self.update_scene)
        hover = getattr(view.picking, "hover_changed", None)
        if hover is not None:
            hover.connect(self.update_hover)
        self.update_scene()
        self.update_selection()
        self.update_hover(None)

    def update_scene(self, *_) -> None:
        doc = self.window.session.doc
        scene = self.window.scene_view.builder.scene
        triangles = 0
        if scene is not None:
            triangles = sum(len(item.cells) for item in scene.items if item.kind == "triangles")
        self.scene_label.setText(f"{len(doc.roots)} objects · {triangles:,} triangles")

    def update_selection(self, *_) -> None:
        from threedmf.model.paths import format_path

        selection = self.window.session.selection
        paths = selection.paths
        if not paths:
            text = "nothing selected"
        elif len(paths) == 1:
            node = self.window.session.node_or_none(paths[0])
            name = node.type.name if node is not None and node.type is not None else "?"
            text = f"{name} {format_path(paths[0])}"
        else:
            text = f"{len(paths)} selected"
        part = selection.part
        if part is not None:
            text += f" · {part.kind} {part.index}"
        self.selection_label.setText(text)

    def update_hover(self, hit) -> None:
        from threedmf.model.paths import format_path

        if hit is None:
            self.hover_label.setText("")
            return
        part = "" if hit.part == "object" else f" {hit.part} {hit.index}"
        x, y, z = (float(v) for v in hit.position)
        self.hover_label.setText(f"{hit.type_name} {format_path(hit.path)}{part} at ({x:.4g}, {y:.4g}, {z:.4g})")


# -- export image ---------------------------------------------------------------------------------
def export_image(doc, path, size: tuple[int, int], view: str = "file", *, inputs=(), force: bool = False) -> None:
    """Render ``doc`` as ``3dmf render`` does (widgets.offscreen) and write PNG or JPEG (by suffix) safely."""
    from threedmf.io.safe_write import safe_write
    from threedmf.widgets.offscreen import png_bytes, render

    image, _scene = render(doc, (int(size[0]), int(size[1])), view)
    suffix = Path(path).suffix.lower()
    if suffix in (".jpg", ".jpeg"):
        data = _jpeg_bytes(image)
    elif suffix in (".png", ""):
        data = png_bytes(image)
    else:
        raise ValueError(f"cannot write {suffix} images (PNG or JPEG)")
    safe_write(path, data, inputs=inputs, force=force)


def _jpeg_bytes(image: np.ndarray) -> bytes:
    from PySide6.QtCore import QBuffer, QByteArray, QIODevice
    from PySide6.QtGui import QImage

    h, w, _ = image.shape
    data = np.ascontiguousarray(image)
    qimage = QImage(data.data, w, h, 3 * w, QImage.Format.Format_RGB888).copy()
    out = QByteArray()
    buffer = QBuffer(out)
    buffer.open(QIODevice.OpenModeFlag.WriteOnly)
    if not qimage.save(buffer, "JPEG", 92):
        raise OSError("the JPEG encoder failed")
    buffer.close()
    return bytes(out.data())


class ExportImageDialog(QDialog):
    """Size and view of the exported image (the file name is asked afterwards)."""

    def __init__(self, parent: QWidget, width: int, height: int):
        super().__init__(parent)
        self.setWindowTitle("Export Image")
        form = QFormLayout(self)
        self.width_box, self.height_box = QSpinBox(), QSpinBox()
        for box, value in ((self.width_box, width), (self.height_box, height)):
            box.setRange(16, 8192)
            box.setValue(value)
        self.view_box = QComboBox()
        self.view_box.addItems(IMAGE_VIEWS)
        form.addRow("Width", self.width_box)
        form.addRow("Height", self.height_box)
        form.addRow("View", self.view_box)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)


# -- preferences dialog ------------------------------------------------------------------------------
class PreferencesDialog(QDialog):
    def __init__(self, parent: QWidget, prefs: Preferences):
        super().__init__(parent)
        self.setObjectName("preferencesDialog")
        self.setWindowTitle("Preferences")
        self.prefs = prefs
        form = QFormLayout(self)
        self.colour = prefs.background
        self.colour_button = QPushButton(self.colour)
        self.colour_button.setObjectName("backgroundButton")
        self.colour_button.clicked.connect(self._pick_colour)
        self.orbit_box = QComboBox()
        self.orbit_box.setObjectName("orbitStyle")
        self.orbit_box.addItems(["Turntable", "Trackball"])
        self.orbit_box.setCurrentIndex(ORBIT_STYLES.index(prefs.orbit_style))
        self.zoom_box = QCheckBox("Wheel zooms towards the cursor")
        self.zoom_box.setObjectName("zoomToCursor")
        self.zoom_box.setChecked(prefs.zoom_to_cursor)
        form.addRow("Background", self.colour_button)
        form.addRow("Orbit", self.orbit_box)
        form.addRow("", self.zoom_box)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)

    def set_colour(self, colour: str) -> None:
        self.colour = QColor(colour).name()
        self.colour_button.setText(self.colour)

    def _pick_colour(self) -> None:
        chosen = QColorDialog.getColor(QColor(self.colour), self, "Background")
        if chosen.isValid():
            self.set_colour(chosen.name())

    def store(self) -> None:
        self.prefs.background = self.colour
        self.prefs.orbit_style = ORBIT_STYLES[self.orbit_box.currentIndex()]
        self.prefs.zoom_to_cursor = self.zoom_box.isChecked()
        self.prefs.sync()


class Conventions(QObject):
    """The window's part owning all of the above (``window.conventions``)."""

    def __init__(self, window):
        super().__init__(window)
        self.window = window
        self.prefs = Preferences(window.settings.q)
        view = window.scene_view
        self.wheel = WheelZoom(view, self.prefs.zoom_to_cursor)
        apply_orbit_style(view, self.prefs.orbit_style)
        if self.prefs.q.contains("view/background"):  # else the view keeps its own default, exactly
            apply_background(view, self.prefs.background)
        self.status = StatusInfo(window)
        self.actions: dict[str, QAction] = {}
        self._menus()
        from threedmf.widgets.icons import decorate_toolbar

        decorate_toolbar(view.toolbar)
        view.toolbar.installEventFilter(self)  # actions other tools add later get icons and tooltips too
        # the view's toolbar spans the window (the view between the docks is too narrow for it at 1280 px)
        view.toolbar.setMovable(False)
        window.addToolBar(Qt.ToolBarArea.TopToolBarArea, view.toolbar)
        window.addToolBarBreak(Qt.ToolBarArea.TopToolBarArea)  # notices (InfoArea) go on a row of their own

    def eventFilter(self, obj, event) -> bool:  # noqa: N802 - Qt's name
        if event.type() == QEvent.Type.ActionAdded and obj is self.window.scene_view.toolbar:
            from PySide6.QtCore import QTimer
            from threedmf.widgets.icons import decorate_toolbar

            QTimer.singleShot(0, lambda bar=obj: decorate_toolbar(bar))  # once the action's button exists
        return False

    def _action(self, name: str, text: str, slot, key=None, checkable: bool = False) -> QAction:
        action = QAction(text, self.window)
        action.setObjectName(f"action_{name}")
        if key is not None:
            action.setShortcut(QKeySequence(key))
        action.setCheckable(checkable)
        (action.toggled if checkable else action.triggered).connect(slot)
        self.window.addAction(action)
        self.actions[name] = action
        return action

    def _menus(self) -> None:
        w = self.window
        file_menu, edit_menu, view_menu = (w.findChild(QMenu, n) for n in ("fileMenu", "editMenu", "viewMenu"))
        export = self._action("export_image", "Export &Image…", self.export_image_dialog, "Ctrl+Shift+P")
        if file_menu is not None:
            anchor = w.actions_by_name.get("save_for_target")
            after = _next_action(file_menu, anchor)
            file_menu.insertAction(after, export) if after is not None else file_menu.addAction(export)
        select_all = self._action("select_all", "Select &All", self.select_all, QKeySequence.StandardKey.SelectAll)
        select_none = self._action("select_none", "Select &None", self.select_none, "Escape")
        # Escape clears the selection only in the view and the tree: text fields and dialogs keep their own Escape
        select_none.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        w.removeAction(select_none)
        w.scene_view.addAction(select_none)
        tree_view = getattr(w.object_tree, "view", None)
        if tree_view is not None:
            tree_view.addAction(select_none)
        prefs = self._action("preferences", "&Preferences…", self.preferences_dialog, QKeySequence.StandardKey.Preferences)
        prefs.setMenuRole(QAction.MenuRole.PreferencesRole)
        if edit_menu is not None:
            edit_menu.addSeparator()
            edit_menu.addActions([select_all, select_none])
            edit_menu.addSeparator()
            edit_menu.addAction(prefs)
        if view_menu is not None:
            view_menu.addSeparator()
            view_menu.addMenu(self._pick_mode_menu())
            view_menu.addAction(self._action("pick_id", "Pick &ID…", self.pick_id_dialog))
            view_menu.addMenu(self._orbit_menu())
        w.actions_by_name.update(self.actions)

    def _pick_mode_menu(self) -> QMenu:
        from threedmf.model.pick import MODES
        from threedmf.widgets.view_picking import MODE_TEXT

        picking = self.window.scene_view.picking
        menu = QMenu("&Pick Mode", self.window)
        menu.setObjectName("pickModeMenu")
        group = QActionGroup(menu)
        self.pick_mode_actions = {}
        for mode in MODES:
            action = QAction(MODE_TEXT[mode], menu, checkable=True)
            action.setObjectName(f"action_pick_mode_{mode}")
            action.setChecked(picking.mode == mode)
            action.triggered.connect(lambda _=False, m=mode: picking.set_mode(m))
            group.addAction(action)
            menu.addAction(action)
            self.pick_mode_actions[mode] = action
        # the toolbar's box and this menu show the same mode
        picking.mode_box.currentIndexChanged.connect(
            lambda i: self.pick_mode_actions[picking.mode_box.itemData(i)].setChecked(True))
        return menu

    def _orbit_menu(self) -> QMenu:
        menu = QMenu("&Orbit", self.window)
        menu.setObjectName("orbitMenu")
        group = QActionGroup(menu)
        self.orbit_actions = {}
        for style in ORBIT_STYLES:
            action = QAction(style.capitalize(), menu, checkable=True)
            action.setObjectName(f"action_orbit_{style}")
            action.setChecked(self.prefs.orbit_style == style)
            action.triggered.connect(lambda _=False, s=style: self.set_orbit_style(s))
            group.addAction(action)
            menu.addAction(action)
            self.orbit_actions[style] = action
        return menu

    # -- slots -------------------------------------------------------------------------------------
    def set_orbit_style(self, style: str) -> None:
        """Use and remember the orbit style."""
        apply_orbit_style(self.window.scene_view, style)
        self.prefs.orbit_style = style
        self.orbit_actions[style].setChecked(True)

    def set_background(self, colour: str) -> None:
        self.prefs.background = colour
        apply_background(self.window.scene_view, self.prefs.background)

    def select_all(self) -> None:
        """Ctrl+A: every top-level object (a text field with focus keeps its own Select All)."""
        from threedmf.editor.edit_actions import paths_of

        session = self.window.session
        session.select(paths_of(session.doc, session.doc.roots))

    def select_none(self) -> None:
        self.window.session.select([])

    def pick_id_dialog(self) -> None:
        from PySide6.QtWidgets import QInputDialog

        picking = self.window.scene_view.picking
        value, ok = QInputDialog.getInt(self.window, "Pick ID", "Only pick objects with PickIDStyle id (-1: any)",
                                        -1 if picking.pick_id is None else picking.pick_id, -1, 2_147_483_647)
        if ok:
            picking.set_pick_id(None if value < 0 else value)

    def export_image_dialog(self) -> None:
        view = self.window.scene_view.plotter
        dialog = ExportImageDialog(self.window, view.width(), view.height())
        if dialog.exec() != QDialog.DialogCode.Accepted:
            return
        path, _ = QFileDialog.getSaveFileName(self.window, "Export Image", "", "PNG image (*.png);;JPEG image (*.jpg)")
        if not path:
            return
        size = (dialog.width_box.value(), dialog.height_box.value())
        source = self.window.session.doc.path
        try:
            export_image(self.window.session.doc, path, size, dialog.view_box.currentText(),
                         inputs=(source,) if source else (), force=True)
        except (OSError, ValueError) as exc:
            QMessageBox.warning(self.window, "Export Image", f"Cannot write {path}: {exc}")
            return
        self.window.show_status(f"Wrote {path} ({size[0]}×{size[1]})")

    def preferences_dialog(self) -> PreferencesDialog:
        dialog = PreferencesDialog(self.window, self.prefs)
        dialog.accepted.connect(lambda: self._apply(dialog))
        dialog.open()
        return dialog

    def _apply(self, dialog: PreferencesDialog) -> None:
        dialog.store()
        view = self.window.scene_view
        apply_background(view, self.prefs.background)
        self.set_orbit_style(self.prefs.orbit_style)
        self.wheel.enabled = self.prefs.zoom_to_cursor


def _next_action(menu: QMenu, anchor: QAction | None) -> QAction | None:
    actions = menu.actions()
    if anchor is None or anchor not in actions:
        return None
    i = actions.index(anchor)
    return actions[i + 1] if i + 1 < len(actions) else None


def install(window) -> Conventions:
    """Attach the conventions to a built MainWindow (after its menus)."""
    window.conventions = Conventions(window)
    return window.conventions


def about_text() -> str:
    """The About box's text, with the version the package reports."""
    import threedmf

    version = getattr(threedmf, "__version__", "unknown")
    return (f"<b>3DMF Studio</b> {version}<br>An editor for QuickDraw 3D Metafiles (text and binary 3DMF).")

"""The editor window: object tree | 3D view | properties, with history, findings and console docks.

This file only assembles parts: menus live in :mod:`.actions`, structural
edits in :mod:`.edit_actions`, files in :mod:`.file_ops`, background loading
in :mod:`.loader`, crash recovery in :mod:`.autosave`.  Every part talks to
the one :class:`~.session.Session`.
"""
from __future__ import annotations

from functools import partial
from pathlib import Path

from PySide6.QtCore import QPoint, QRect, Qt
from PySide6.QtGui import QCloseEvent, QDragEnterEvent, QDropEvent, QImage, QPainter, QPixmap
from PySide6.QtWidgets import (
    QApplication,
    QDockWidget,
    QMainWindow,
    QUndoView,
    QWidget,
)
from threedmf.widgets.findings_view import FindingsView
from threedmf.widgets.hit_list import HitList
from threedmf.widgets.object_tree import ObjectTree
from threedmf.widgets.property_panel import PropertyPanel
from threedmf.widgets.scene_view import SceneView
from threedmf.widgets.skeleton_panel import SkeletonPanel
from threedmf.widgets.texture_workbench import TextureWorkbench
from threedmf.widgets.models_dock import ModelsDock

from . import actions as menus
from . import preferences
from .autosave import Autosave
from .clipboard import Clipboard
from .console import Console
from .edit_actions import EditActions
from .file_ops import FileOps
from .info_bar import InfoArea
from .interop_actions import InteropActions
from .target_save import TargetSave
from .loader import Loader, LoadProgress
from .session import Session
from .settings import Settings
from .watcher import DiskPrompt

APP_NAME = "3DMF Studio"


class MainWindow(QMainWindow):
    def __init__(self, session: Session | None = None, settings: Settings | None = None,
                 autosave_dir: str | Path | None = None, autosave_ms: int | None = None,
                 clipboard: Clipboard | None = None, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("mainWindow")
        self.session = session or Session(parent=self)
        self.settings = settings or Settings()
        self.loader = Loader(self)
        self.autosave = Autosave(self.session, autosave_dir, autosave_ms or self.settings.autosave_ms, self)
        self.file_ops = FileOps(self, self.session, self.settings, self.loader, self.autosave)
        self.edit = EditActions(self.session, self, clipboard)
        self.interop = InteropActions(self, self.session)  # File > Import… / Export…
        self.target_save = TargetSave(self, self.session)  # File > Save for Target… (issue 11)

        self.scene_view = SceneView(self.session)
        self.setCentralWidget(self.scene_view)
        self.object_tree = ObjectTree(self.session)
        self.property_panel = PropertyPanel(self.session)
        self.undo_view = QUndoView(self.session.undo_stack)
        self.undo_view.setObjectName("undoHistory")
        self.undo_view.setEmptyLabel("<opened>")
        self.findings = FindingsView(self.session)
        self.skeleton_panel = SkeletonPanel(self.session)  # the game skeleton beside the model (issue 11)
        self._show_evaluation(self.scene_view.evaluation_findings)  # the view evaluated before the dock existed
        self.scene_view.evaluated.connect(self._show_evaluation)
        self.skeleton_panel.findings_changed.connect(self._show_skeleton_findings)
        self.hit_list = HitList(self.session)
        self.scene_view.picking.hits_changed.connect(self.hit_list.set_hits)
        self.console = Console(self.session, self)
        self.texture_workbench = TextureWorkbench(self.session)  # the Texture dock (issue 11: game textures)
        self.models_dock = ModelsDock(self.session)  # a *_Models bank's models (issue 12)
        self.models_dock.isolated.connect(self.scene_view.fit_selection)
        self._docks: list[QDockWidget] = []
        left, right, bottom = (Qt.DockWidgetArea.LeftDockWidgetArea, Qt.DockWidgetArea.RightDockWidgetArea,
                               Qt.DockWidgetArea.BottomDockWidgetArea)
        self._dock("Objects", self.object_tree, left)
        models = self._dock("Models", self.models_dock, left)
        self.splitDockWidget(self.dock("objectTree"), models, Qt.Orientation.Vertical)
        models.setVisible(bool(self.models_dock.models))
        self.models_dock.available.connect(models.setVisible)
        props = self._dock("Properties", self.property_panel, right)
        history = self._dock("History", self.undo_view, right)
        self.splitDockWidget(props, history, Qt.Orientation.Vertical)
        self.tabifyDockWidget(history, self._dock("Texture", self.texture_workbench, right))
        skeleton = self._dock("Skeleton", self.skeleton_panel, right)
        self.tabifyDockWidget(history, skeleton)
        skeleton.setVisible(self.skeleton_panel.skeleton is not None)
        self.skeleton_panel.available.connect(self._show_skeleton_dock)
        history.raise_()
        findings = self._dock("Findings", self.findings, bottom)
        console = self._dock("Console", self.console, bottom)
        hits = self._dock("Hits", self.hit_list, bottom)
        self.tabifyDockWidget(findings, console)
        self.tabifyDockWidget(findings, hits)
        findings.raise_()
        self.resize(1400, 900)
        self.resizeDocks([props, history], [560, 160], Qt.Orientation.Vertical)  # the properties need the room
        self.resizeDocks([findings], [170], Qt.Orientation.Vertical)
        self.resizeDocks([self.dock("objectTree"), props], [300, 430], Qt.Orientation.Horizontal)
        self._default_state = self.saveState()

        self.actions_by_name = menus.build_menus(self)
        preferences.install(self)  # toolbar icons, status bar, orbit, Export Image, Preferences (issue 12)
        self.object_tree.set_context_actions(self.edit.context_actions())
        self.progress = LoadProgress(self.loader, self)
        self.statusBar().addPermanentWidget(self.progress)
        # bound methods, not lambdas: Qt drops the connections when the window goes
        self.session.refused.connect(self.show_status)
        self.skeleton_panel.warning.connect(self.show_status)
        self.session.selection_changed.connect(self._show_texture_dock)
        self.property_panel.texture_workbench_requested.connect(self.open_texture_workbench)
        self.file_ops.message.connect(self.show_status)
        self.interop.message.connect(self.show_status)
        self.target_save.message.connect(self.show_status)
        self.autosave.failed.connect(self.show_status)
        self.scene_view.build_started.connect(partial(self.statusBar().showMessage, "Building view…"))
        self.scene_view.build_finished.connect(self.statusBar().clearMessage)
        self.session.undo_stack.cleanChanged.connect(self._clean_changed)
        self.session.replaced.connect(self.update_title)
        self.file_ops.saved.connect(self.update_title)
        self.setAcceptDrops(True)
        self.settings.restore_window(self)
        # notices across the top (file changed on disk, also open elsewhere); made after the layout is restored,
        # so a saved layout never shows an empty strip
        self.info_area = InfoArea(self)
        self.addToolBar(Qt.ToolBarArea.TopToolBarArea, self.info_area)
        self.disk_prompt = DiskPrompt(self, self.file_ops, self.info_area)
        self.update_title()

    # -- layout ------------------------------------------------------------------------
    def _dock(self, title: str, widget: QWidget, area) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(f"{widget.objectName() or title.lower()}Dock")
        dock.setWidget(widget)
        self.addDockWidget(area, dock)
        self._docks.append(dock)
        return dock

    def docks(self) -> list[QDockWidget]:
        return list(self._docks)

    def dock(self, widget_name: str) -> QDockWidget | None:
        """The dock holding the widget with this objectName."""
        return next((d for d in self._docks if d.widget().objectName() == widget_name), None)

    def reset_layout(self) -> None:
        self.restoreState(self._default_state)
        for dock in self._docks:
            dock.show()

    def _show_texture_dock(self, *_changed) -> None:
        """A selected texture (or an object with one) brings the Texture dock to the front."""
        dock = self.dock("textureWorkbench")
        if dock is not None and self.texture_workbench.path is not None:
            dock.show()
            dock.raise_()

    def open_texture_workbench(self, path) -> None:
        """Properties ▸ Texture workbench…: the texture at ``path`` in the Texture dock."""
        self.texture_workbench.show_path(path)
        dock = self.dock("textureWorkbench")
        dock.show()
        dock.raise_()

    def _show_evaluation(self, findings) -> None:
        """The scene evaluation's findings plus the skeleton check's, in the Findings dock."""
        self.findings.show_evaluation(list(findings) + self.skeleton_panel.current_findings)

    def _show_skeleton_findings(self, _findings) -> None:
        self._show_evaluation(self.scene_view.evaluation_findings)

    def _show_skeleton_dock(self, available: bool) -> None:
        dock = self.dock("skeletonPanel")
        if dock is not None:
            dock.setVisible(available)

    def show_status(self, text: str) -> None:
        self.statusBar().showMessage(text, 8000)

    def _clean_changed(self, clean: bool) -> None:
        self.setWindowModified(not clean)

    def update_title(self, *_) -> None:
        self.setWindowTitle(f"{self.file_ops.display_name}[*] — {APP_NAME}")
        self.setWindowModified(self.session.modified)

    # -- actions the menus call ------------------------------------------------------------
    def focus_find(self) -> None:
        """Find: put the cursor in the object tree's filter box."""
        dock = self.dock(self.object_tree.objectName())
        if dock is not None:
            dock.show()
            dock.raise_()
        self.object_tree.focus_filter()

    def quit(self) -> None:
        QApplication.closeAllWindows()

    def about(self) -> None:
        menus.about(self)

    # -- view-only visibility (View menu: I, H, Alt+H; console: window.isolate_selection() …) ----------
    def isolate_selection(self) -> None:
        """Show only the selection and frame it; the file is unchanged (Show All ends it)."""
        self.session.isolate(self.session.selection.paths)
        self.scene_view.fit_selection()

    def hide_selection(self) -> None:
        """Hide the selected objects in the view (the file is unchanged)."""
        self.session.hide(self.session.selection.paths)

    def show_all(self) -> None:
        """Show every hidden object again and end Isolate."""
        self.session.show_all()

    # -- picking (also bound in the console) ------------------------------------------------
    def pick(self, x: float, y: float, pick_id: int | None = None) -> list:
        """Hits under point (x, y) of the 3D view (top-left origin), nearest first."""
        return self.scene_view.pick(x, y, pick_id)

    def pick_ray(self, origin, direction, pick_id: int | None = None) -> list:
        """Hits along a world ray, nearest first."""
        return self.scene_view.pick_ray(origin, direction, pick_id)

    def open_path(self, path) -> bool:
        return self.file_ops.open_path(path)

    def screenshot(self) -> QPixmap:
        """The window as shown, with the 3D view's own frame painted in.

        ``QWidget.grab`` reads an OpenGL child back as black on many X servers (Xvfb among them), so the
        view's rendered frame is read from its render window and drawn over its place in the grab.
        """
        shot = self.grab()
        frame = self.scene_view.grab_array()
        h, w, _ = frame.shape
        viewport = self.scene_view.plotter
        painter = QPainter(shot)
        painter.drawImage(QRect(viewport.mapTo(self, QPoint(0, 0)), viewport.size()),
                          QImage(frame.tobytes(), w, h, 3 * w, QImage.Format.Format_RGB888))
        painter.end()
        return shot

    # -- transforms of the selection (issue 12; also bound in the console) -------------------
    def move_selection(self, delta) -> bool:
        """Move the selection by world (dx, dy, dz): one undo step (threedmf.model.transform_edit.move)."""
        return self._transform_selection("move", delta)

    def rotate_selection(self, axis, degrees: float) -> bool:
        """Rotate the selection about world axis "x"|"y"|"z" (or a vector) through its drawn box centre."""
        return self._transform_selection("rotate", axis, degrees)

    def scale_selection(self, factors) -> bool:
        """Scale the selection by world-axis (sx, sy, sz) about its drawn box centre."""
        return self._transform_selection("scale", factors)

    def _transform_selection(self, kind: str, *args) -> bool:
        from threedmf.model import transform_edit
        from threedmf.model.commands import CommandError

        try:
            selection = self.session.selection  # picked vertices move their points, else the objects move
            command = transform_edit.edit_selection(self.session.doc, selection.paths, selection.parts, kind, *args)
        except CommandError as exc:
            self.session.refused.emit(str(exc))
            return False
        if not self.session.push(command):
            return False
        if not self.session.selection.parts:
            self.session.selection.set(command.selection_after)  # the same objects, even once wrapped in a group
        return True

    # -- drag and drop -----------------------------------------------------------------------
    def dragEnterEvent(self, event: QDragEnterEvent) -> None:
        if self._dropped_file(event.mimeData()) is not None:
            event.acceptProposedAction()
        else:
            event.ignore()

    def dragMoveEvent(self, event) -> None:
        self.dragEnterEvent(event)

    def dropEvent(self, event: QDropEvent) -> None:
        path = self._dropped_file(event.mimeData())
        if path is None:
            event.ignore()
            return
        event.acceptProposedAction()
        self.file_ops.open_path(path)

    @staticmethod
    def _dropped_file(mime) -> str | None:
        if mime is None or not mime.hasUrls():
            return None
        for url in mime.urls():
            if url.isLocalFile() and Path(url.toLocalFile()).is_file():
                return url.toLocalFile()
        return None

    # -- closing ---------------------------------------------------------------------------------
    def closeEvent(self, event: QCloseEvent) -> None:
        if not self.file_ops.maybe_save():
            event.ignore()
            return
        self.loader.cancel()
        self.loader.wait()
        self.autosave.stop()
        self.autosave.discard()
        self.file_ops.release()  # no longer "open in another window" for the others
        self.settings.save_window(self)
        self.scene_view.shutdown()  # release OpenGL before the widgets go
        event.accept()

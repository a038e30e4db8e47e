"""The 3D view: the session's document drawn with VTK, its selection highlighted, picked by clicking.

The view owns no model state.  It reads ``session.doc`` and answers the
session's signals: ``changed`` re-evaluates and rebuilds only the actors that
differ (a colour edit swaps a vtkProperty, see SceneBuilder), ``replaced``
rebuilds everything and resets the camera, ``visibility_changed`` drops hidden
items, ``selection_changed`` redraws the highlight.  Work arriving in one
event-loop turn (a spin-box drag) is done once, in a zero-delay timer, and
followed by exactly one synchronous VTK render.

A big new document (``replaced``) is evaluated and its actors made in a
worker thread (SceneBuilder.prepare, run as a :class:`~.background.Task`,
the helper the loader and the pick-index warm-up use too), so opening 100k objects does not freeze
the window: the view is empty meanwhile (``building`` is True), then the
actors are installed and one frame rendered (``build_finished``).  Edits that
arrive during the build are applied after it; a newer document supersedes it.
A small file can still ask for a huge evaluation (a SubdivisionStyle clipped
to a million triangles, references that branch): a document holding a
SubdivisionStyle or a Reference is built in the worker too.  After a build or
update that cost the UI thread more than :data:`HEAVY_UPDATE_S` (or ran in the
worker), edits are evaluated in the worker as well (``updating`` is True
meanwhile; the old scene stays drawn and pickable): the worker re-evaluates
through the builder's SceneCache and makes the changed actors
(SceneBuilder.prepare_update), the UI thread only swaps them in.  Every
evaluation's findings go out in ``evaluated``.

Shortcuts (active while the view has focus): Home or A fit all, F fit the
selection, 1-7 front/back/left/right/top/bottom/iso, 0 the file's first
camera, O orthographic on/off, Ctrl++ / Ctrl+- zoom (the standard zoom keys).
"""
from __future__ import annotations

import gc
import math
import sys
import threading
import time
from contextlib import contextmanager
from functools import partial

import numpy as np
from .vtk_light import vtk
from PySide6.QtCore import QEvent, QObject, QPoint, QPointF, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QActionGroup, QKeySequence
from PySide6.QtWidgets import QMenu, QToolBar, QVBoxLayout, QWidget
from threedmf.model.commands import Change
from threedmf.model.paths import format_path
from threedmf.model.scene.incremental import SceneCache

from .background import Control, Task
from .highlight import SelectionHighlight
from .offscreen import DEFAULT_BACKGROUND
from .scene_builder import SceneBuilder
from .session_api import SessionAPI
from .scene_vtk import VIEWS, numpy_image, set_camera
from .view_picking import PickController
from .vtk_widget import ViewportWidget
from .lod import LevelOfDetail
from .part_drag import PartDragController
from .measure_view import MeasureController
from .handles import TransformHandles

CLICK_SLOP = 4  # pixels a press may travel and still be a click (more is a camera drag)
VIEW_KEYS = {"front": "1", "back": "2", "left": "3", "right": "4", "top": "5", "bottom": "6", "iso": "7"}
FILLS = [("As in file", None), ("Filled", 0), ("Edges", 1), ("Points", 2)]
RANK = {None: 0, "visibility": 1, "update": 2, "full": 3}
BACKGROUND_NODES = 2000  # a new document with more nodes than this is built in a worker thread...
BACKGROUND_VALUES = 600_000  # ...and so is one whose arrays hold more numbers (about 200k triangles)


#: Objects whose evaluation may cost far more than their size: a subdivision may ask for the whole
#: triangle budget (a million per object), references may expand to 200k objects.
COSTLY_TYPES = frozenset({"SubdivisionStyle", "Reference"})
HEAVY_UPDATE_S = 0.05  # a build or update that held the UI thread longer sends later updates to the worker


def is_large(doc, nodes: int = BACKGROUND_NODES, values: int = BACKGROUND_VALUES) -> bool:
    """Whether building ``doc`` would stall the window noticeably; looks at no more than ``nodes`` nodes."""
    total = 0
    for count, node in enumerate(doc.nodes()):
        if count >= nodes:
            return True
        if node.type_name in COSTLY_TYPES:
            return True
        for value in node.fields.values():
            if isinstance(value, np.ndarray):
                total += value.size
        if total > values:
            return True
    return False


BUILD_SWITCH_INTERVAL = 1e-5  # seconds; see _prompt_switching
_switching = {"depth": 0, "saved": None}
_switching_lock = threading.Lock()


@contextmanager
def _prompt_switching():
    """A short GIL switch interval while a build runs, so the UI thread's turn comes within milliseconds.

    numpy releases and retakes the GIL inside many tiny calls (``np.arange`` in every tessellated
    object).  Each release wakes the waiting UI thread, which loses the race for the lock and starts
    its 5 ms wait afresh, so it never asks for the GIL to be handed over: measured, the window froze
    for 1-4 s during a 100k-object evaluation.  With a 10 microsecond interval its wait runs out
    between two releases and CPython hands the GIL over; the worker's own speed was unchanged.
    """
    with _switching_lock:
        if _switching["depth"] == 0:
            _switching["saved"] = sys.getswitchinterval()
            sys.setswitchinterval(BUILD_SWITCH_INTERVAL)
        _switching["depth"] += 1
    try:
        yield
    finally:
        with _switching_lock:
            _switching["depth"] -= 1
            if _switching["depth"] == 0:
                sys.setswitchinterval(_switching["saved"])


def update_job(builder: SceneBuilder, cache: SceneCache, doc, change):
    """The work of a background update: re-evaluate through ``cache`` (the builder's, taken on the UI
    thread; incrementally when ``change`` is given) and make the actors that changed; the renderer is
    not touched."""

    def job(control: Control):
        with _prompt_switching():
            scene = cache.evaluate(doc, change)
            control.check()
            return scene, builder.prepare_update(scene, lambda: control.cancelled)

    return job


def build_job(builder: SceneBuilder, doc):
    """The work of a background build (a Task's job): evaluate the document and make its actors; no renderer is touched.

    The cyclic collector is paused meanwhile and the new objects frozen after (as the reader does):
    a full collection over a million new scene objects holds the GIL, and so freezes the window,
    for 150-250 ms each time.  Draw items hold no reference cycles; reference counting frees them.
    A cancelled build stops between actors (``Cancelled``) and delivers nothing.
    """

    def job(control: Control):
        was_enabled = gc.isenabled()
        gc.disable()
        try:
            with _prompt_switching():
                cache = SceneCache()
                scene = cache.evaluate(doc)
                control.check()
                prepared = builder.prepare(scene, lambda: control.cancelled)
                prepared.cache = cache
                return prepared
        finally:
            gc.freeze()
            if was_enabled:
                gc.enable()

    return job


UPLOAD_BATCH = 60_000  # cells uploaded to the GPU per event-loop turn when a big scene first appears


def upload_batches(built) -> list[list]:
    """The built actors in batches of about UPLOAD_BATCH cells (one batch each turn of the event loop)."""
    batches: list[list] = [[]]
    cells = 0
    for b in built:
        n = sum(len(item.cells) for item in b.items)
        if batches[-1] and cells + n > UPLOAD_BATCH:
            batches.append([])
            cells = 0
        batches[-1].append(b.actor)
        cells += n
    return [batch for batch in batches if batch]


class SceneView(QWidget):
    rendered = Signal()  # after every frame the view renders (the bench waits on it)
    build_started = Signal()  # a new document is being built in the background (the view is empty meanwhile)
    build_finished = Signal()  # ... and is now drawn
    evaluated = Signal(object)  # the findings (list of Finding) of each new evaluation, full or incremental

    def __init__(self, session: SessionAPI, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("sceneView")
        self.session = session
        self.plotter = ViewportWidget(self, multi_samples=0)  # not pyvistaqt: its import pulls in matplotlib
        self.plotter.setObjectName("sceneViewport")
        self.renderer = self.plotter.renderer
        self._make_layers()
        self.builder = SceneBuilder(self.renderer, is_hidden=session.is_hidden)
        self.highlight = SelectionHighlight(self.overlay, self.builder)
        self.frames = 0
        self.last_update_ms = 0.0
        self._pending: str | None = None  # None, "update", "visibility" or "full"
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(0)
        self._timer.timeout.connect(self._flush)
        self._press = None  # (point, modifiers, event) of a left press not yet known to be a click or a drag
        self._dragging = False
        self._forwarding = False
        self._ortho = False
        self._camera_index: int | None = None
        self.building = False  # a background build of the session's document is running
        self.background_builds = True  # False: always build on the UI thread
        self._build: Task | None = None
        self._after_build: str | None = None  # work requested during the build, done after it
        self._staging = None  # (scene, actor batches) still to upload after a background build
        self._changes = Change()  # what the edits since the last update touched
        self._changes_known = True  # False: an edit raced a background build, so evaluate everything
        self.updating = False  # an edit's re-evaluation is running in a worker (the old scene stays drawn)
        self._update: Task | None = None
        self._heavy = False  # the last build or update was costly: evaluate the next edits in the worker

        self.toolbar = QToolBar("View", self)
        self.toolbar.setObjectName("sceneViewToolbar")
        self._make_actions()
        self._overlay_timer = QTimer(self)
        self._overlay_timer.setSingleShot(True)
        self._overlay_timer.setInterval(0)
        self._overlay_timer.timeout.connect(self._overlay_now)
        self.picking = PickController(self)  # clicks, hover, box selection, pick mode and pick-ID tools
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        layout.addWidget(self.toolbar)
        layout.addWidget(self.plotter, 1)
        self.plotter.installEventFilter(self)
        self.part_drag = PartDragController(self)  # drags picked vertices; after the view's filter, before the handles'
        self.measure = MeasureController(self)  # M: picks add points; distance or angle shown
        self.handles = TransformHandles(self)  # W/E/R/Q handles; installed after the view's filter so it sees events first

        session.changed.connect(self._on_changed)
        session.replaced.connect(self._on_replaced)
        session.visibility_changed.connect(lambda: self._request("visibility"))
        session.selection_changed.connect(self._on_selection)
        self._replace()

    # -- actions ---------------------------------------------------------------------------
    def _action(self, text: str, slot, shortcuts=(), checkable: bool = False, name: str = "") -> QAction:
        action = QAction(text, self)
        action.setObjectName(name or "view_" + text.lower().replace(" ", "_"))
        if shortcuts:
            action.setShortcuts([QKeySequence(s) for s in shortcuts])
            action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        action.setCheckable(checkable)
        (action.toggled if checkable else action.triggered).connect(slot)
        self.addAction(action)
        return action

    def _make_actions(self) -> None:
        self.fit_all_action = self._action("Fit All", self.fit_all, ["Home", "A"])
        self.fit_selection_action = self._action("Fit Selection", self.fit_selection, ["F"])
        self.view_actions = {name: self._action(name.capitalize(), lambda _=False, n=name: self.set_view(n), [key],
                                                name=f"view_{name}") for name, key in VIEW_KEYS.items()}
        self.ortho_action = self._action("Orthographic", self.set_orthographic, ["O"], checkable=True)
        self.zoom_in_action = self._action("Zoom In", lambda: self.zoom(1.25), [QKeySequence.StandardKey.ZoomIn])
        self.zoom_out_action = self._action("Zoom Out", lambda: self.zoom(0.8), [QKeySequence.StandardKey.ZoomOut])
        self.camera_menu = QMenu("Camera", self)
        self.camera_menu.setObjectName("viewCameraMenu")
        self.camera_action = self.camera_menu.menuAction()
        self.camera_action.setObjectName("view_cameras")
        self._camera_group = QActionGroup(self)
        self.first_camera_action = self._action("File Camera", lambda: self.use_camera(0), ["0"], name="view_file_camera")
        self.fill_menu = QMenu("Fill", self)
        self.fill_menu.setObjectName("viewFillMenu")
        self.fill_action = self.fill_menu.menuAction()
        self.fill_action.setObjectName("view_fill")
        fills = QActionGroup(self)
        self.fill_actions = {}
        for text, value in FILLS:
            action = QAction(text, self, checkable=True)
            action.setObjectName(f"view_fill_{text.split()[-1].lower()}")
            action.setChecked(value is None)
            action.triggered.connect(lambda _=False, v=value: self.set_fill_override(v))
            fills.addAction(action)
            self.fill_menu.addAction(action)
            self.fill_actions[value] = action
        self.headlight_action = self._action("Headlight", lambda on: self.set_file_lights(not on), checkable=True)
        self.axes_action = self._action("Axes", self.set_axes_visible, checkable=True)
        for action in self.actions_list():
            self.toolbar.addAction(action)

    def actions_list(self) -> list[QAction]:
        """The view's actions in menu order (Camera and Fill carry submenus); a window may add them to a menu."""
        return [self.fit_all_action, self.fit_selection_action, *self.view_actions.values(), self.ortho_action,
                self.zoom_in_action, self.zoom_out_action, self.camera_action, self.first_camera_action,
                self.fill_action, self.headlight_action, self.axes_action]

    # -- session signals -------------------------------------------------------------------
    def _on_changed(self, change) -> None:
        """An edit: remember what it touched (so only that is re-evaluated) and schedule an update."""
        if self.building or self._staging is not None:
            self._changes_known = False  # the scene being built predates it: the next update is a full one
        self._changes.fields.extend(change.fields)
        self._changes.structure.extend(change.structure)
        self._request("update")

    def _request(self, what: str) -> None:
        if RANK[what] > RANK[self._pending]:
            self._pending = what
        self._timer.start()

    def _on_selection(self, added, removed) -> None:
        self.highlight.show(self.session.selection.paths)
        if self._pending is None and not self.building and self._backdrop_ready():
            self._overlay_frame()  # the scene is unchanged: redraw only the highlight over its saved image
        else:
            self._timer.start()

    def _flush(self) -> None:
        """Do the pending scene work, then render one frame."""
        self._timer.stop()
        pending, self._pending = self._pending, None
        t0 = time.perf_counter()
        if pending == "full":
            self._replace()
            return
        if (self.building or self.updating) and pending is not None:  # the scene is not there yet: do it after
            if RANK[pending] > RANK[self._after_build]:
                self._after_build = pending
            pending = None
        if pending == "update":
            change, self._changes = self._changes, Change()
            change = change if self._changes_known else None
            self._changes_known = True
            if (self._heavy or self._costly(change)) and self.background_builds and self.builder.scene is not None:
                self._start_update(change)
                return
            t1 = time.perf_counter()
            self.builder.update(self.session.doc, change)
            self._heavy = time.perf_counter() - t1 > HEAVY_UPDATE_S  # evaluation and actors, not the frame
            self._refresh_cameras()
            self._emit_evaluated()
        elif pending == "visibility":
            self.builder.refresh()
        if pending is not None:
            self.highlight.show(self.session.selection.paths)
        self.last_update_ms = (time.perf_counter() - t0) * 1000
        self._render()

    def _costly(self, change) -> bool:
        """Whether an edit may make evaluation expensive: it changed a SubdivisionStyle or a Reference, or
        (a structure edit or an unknown one: everything is evaluated again) the document now holds one."""
        doc = self.session.doc
        if change is None or change.structure:
            return is_large(doc)
        for path in change.fields[:100]:
            try:
                if doc.node_at(path).type_name in COSTLY_TYPES:
                    return True
            except (KeyError, IndexError, ValueError, AttributeError):
                continue
        return False

    def _start_update(self, change) -> None:
        """Re-evaluate an edit in a worker (see the module docstring); the current scene stays drawn."""
        update = Task(update_job(self.builder, self.builder.cache, self.session.doc, change), name="SceneView update")
        update.succeeded.connect(partial(self._on_updated, update))
        update.failed.connect(partial(self._on_updated, update))
        self._update, self.updating, self._after_build = update, True, None
        update.start()

    def _on_updated(self, update: Task, result) -> None:
        """The worker's updated scene (UI thread): swap in the changed actors and draw one frame."""
        if update is not self._update:
            return
        self._update, self.updating = None, False
        t0 = time.perf_counter()
        if isinstance(result, BaseException) or result is None:
            self.builder.update(self.session.doc, None)  # a structure edit raced it, or a defect: evaluate it all here
        else:
            scene, made = result
            self.builder.update_scene(scene, made)
        self._refresh_cameras()
        self.highlight.show(self.session.selection.paths)
        self.last_update_ms = (time.perf_counter() - t0) * 1000
        self._emit_evaluated()
        self._render()
        after, self._after_build = self._after_build, None
        if after is not None:
            self._request(after)

    def _on_replaced(self) -> None:
        self._abandon_build()  # its document is gone: its result must never be shown
        self._request("full")

    def _replace(self) -> None:
        """A new document: built here when small, else in a worker thread while the window runs on."""
        self._abandon_build()
        self._changes, self._changes_known = Change(), True  # edits before it no longer matter
        if self.background_builds and is_large(self.session.doc):
            self._start_build()
        else:
            self._rebuild()

    def _start_build(self) -> None:
        # the old actors go at once: picking them would name paths of the previous document
        self.builder.clear()
        self.highlight.show(self.session.selection.paths)
        build = Task(build_job(self.builder, self.session.doc), name="SceneView build")
        build.succeeded.connect(partial(self._on_built, build))
        build.failed.connect(partial(self._on_built, build))  # an edit raced the evaluation, or a defect: built here
        self._build, self.building, self._after_build = build, True, None
        self._render()  # before the worker starts: a frame's Python callbacks would share the GIL with it
        build.start()
        self.build_started.emit()

    def _on_built(self, build: Task, result) -> None:
        """The worker's result (on the UI thread): install it unless a newer build replaced it."""
        if build is not self._build:
            return
        self._build = None
        self._heavy = True  # a document big or costly enough to build in the worker: its edits go there too
        if result is None or isinstance(result, BaseException):
            self.building = False
            self._rebuild()  # the document changed under the worker (or evaluation failed): build it here
            self._heavy = True
            self._build_done()
            return
        t0 = time.perf_counter()
        self.builder.install(result)
        self.last_update_ms = (time.perf_counter() - t0) * 1000
        self._emit_evaluated()
        batches = upload_batches(self.builder.built)
        self._staging = (result.scene, batches)
        for batch in batches:
            for actor in batch:
                actor.VisibilityOff()
        QTimer.singleShot(0, self._upload_next)

    def _upload_next(self) -> None:
        """Upload one batch of a new scene's actors to the GPU, drawn in a tiny hidden viewport.

        A first frame of 100k objects spends most of its time copying their
        geometry to the GPU; done all at once it holds the event loop for a
        quarter of a second.  Batch by batch, each event-loop turn stays short,
        and the saved image of the empty view stays on screen meanwhile.
        """
        if self._staging is None:
            return
        scene, batches = self._staging
        if batches:
            batch = batches.pop(0)
            for actor in batch:
                actor.VisibilityOn()
            if len(batches) or len(batch) < len(self.builder.built):
                cullers = self.renderer.GetCullers()
                kept = [cullers.GetItemAsObject(i) for i in range(cullers.GetNumberOfItems())]
                cullers.RemoveAllItems()  # the coverage culler would skip (and so not upload) everything
                self.renderer.SetViewport(0.0, 0.0, 0.002, 0.002)
                self.backdrop.SetDraw(1)
                try:
                    self.plotter.render_window.Render()
                finally:
                    self.renderer.SetViewport(0.0, 0.0, 1.0, 1.0)
                    self.backdrop.SetDraw(0)
                    for culler in kept:
                        cullers.AddItem(culler)
                for actor in batch:
                    actor.VisibilityOff()  # the next batch's warm-up draws only its own actors
            if batches:
                QTimer.singleShot(0, self._upload_next)
                return
            for b in self.builder.built:
                b.actor.VisibilityOn()
        self._staging = None
        self.building = False
        self._show_scene(scene)
        self._build_done()

    def _build_done(self) -> None:
        self.build_finished.emit()
        after, self._after_build = self._after_build, None
        if after is not None and self.builder.scene is not None:
            self._request(after)

    def wait_build(self, timeout: float | None = None) -> bool:
        """Block until a running background build is installed (tests, render_now); False on timeout."""
        while self._staging is not None:  # installed, still uploading: finish now
            self._upload_next()
        update = self._update
        if update is not None:
            if not update.wait(None if timeout is None else int(timeout * 1000)):
                return False
            update.deliver()
        build = self._build
        if build is None:
            return True
        if not build.wait(None if timeout is None else int(timeout * 1000)):
            return False
        build.deliver()  # now, not on the next event-loop turn
        while self._staging is not None:
            self._upload_next()
        return True

    def _abandon_build(self) -> None:
        """Stop caring about a running build: it stops at its next check and its result is dropped."""
        if self._staging is not None:  # installed but still uploading: the next document replaces it
            self._staging = None
            self.building = False
        if self._update is not None:  # an edit's update of the old document: never shown
            self._update.cancel()
            self._update, self.updating = None, False
        build = self._build
        if build is None:
            return
        build.cancel()  # it stops at its next check and delivers nothing
        self._build, self.building = None, False

    def _rebuild(self) -> None:
        t0 = time.perf_counter()
        scene = self.builder.build(self.session.doc)
        self._heavy = time.perf_counter() - t0 > HEAVY_UPDATE_S  # evaluation and actors, not the frame
        self._show_scene(scene)
        self._emit_evaluated()

    @property
    def evaluation_findings(self) -> list:
        """What the latest evaluation could not draw faithfully (``Scene.findings``; empty while a build runs)."""
        scene = self.builder.scene
        return list(scene.findings) if scene is not None else []

    def _emit_evaluated(self) -> None:
        self.evaluated.emit(self.evaluation_findings)

    def _show_scene(self, scene) -> None:
        """Background, highlight, cameras and a reset view for a newly built scene, then one frame."""
        # the file's ImageClearColor, else the user's background (Edit > Preferences sets default_background)
        color = scene.clear_color[1:4] if scene.clear_color is not None else getattr(self, "default_background",
                                                                                      DEFAULT_BACKGROUND)
        self.renderer.SetBackground(*color)
        self.highlight.show(self.session.selection.paths)
        self._refresh_cameras()
        if scene.cameras:
            self.use_camera(0, render=False)
        else:
            self._ortho = False
            self._sync_check(self.ortho_action, False)
            self.set_view("iso", render=False)
        self.picking.scene_built()
        self._render()

    def _render(self) -> None:
        """Draw the scene, keep a copy of it without overlays, then draw the overlays over that copy."""
        self._overlay_dirty = False
        self.renderer.ResetCameraClippingRange()
        window = self.plotter.render_window
        if not self.overlay.GetViewProps().GetNumberOfItems():
            window.Render()  # nothing over the scene: this frame is the clean image, kept when first needed
            self._clean_draw = self._scene_draws
            self.frames += 1
            self.rendered.emit()
            return
        self.overlay.SetDraw(0)
        window.Render()
        self._save_backdrop()
        self.overlay.SetDraw(1)
        self._overlay_frame()

    # -- layers: the scene, a saved image of it, and overlays drawn over either ---------------
    def _make_layers(self) -> None:
        """An overlay renderer (layer 1, sharing the camera) and a backdrop renderer in the scene's layer.

        A frame that changes only overlays (selection, hover, picked parts)
        draws the backdrop, a textured quad holding the last scene image, instead of
        the scene: about 10 ms instead of a full frame (170 ms for a million
        triangles on a CPU renderer).
        """
        window = self.plotter.render_window
        window.SetNumberOfLayers(2)
        self.overlay = vtk.vtkRenderer()
        self.overlay.SetLayer(1)
        self.overlay.InteractiveOff()
        self.overlay.SetActiveCamera(self.renderer.GetActiveCamera())
        self.backdrop = vtk.vtkRenderer()
        self.backdrop.SetLayer(0)
        self.backdrop.InteractiveOff()
        self.backdrop.SetDraw(0)
        self._backdrop_texture = vtk.vtkTexture()
        self._backdrop_image = vtk.vtkImageData()
        self._backdrop_texture.SetInputData(self._backdrop_image)
        self.backdrop.SetBackgroundTexture(self._backdrop_texture)
        self.backdrop.TexturedBackgroundOn()
        window.AddRenderer(self.backdrop)
        window.AddRenderer(self.overlay)
        self._backdrop_fresh = False
        self._overlay_dirty = False  # overlays changed since the last frame drew them
        self._scene_draws = 0  # frames that drew the scene
        self._clean_draw = -1  # the scene draw whose image, without overlays, is still in the frame buffer
        # any frame that draws the scene (an orbit, a resize) outdates the saved image
        self.renderer.AddObserver("StartEvent", lambda *_: self._scene_drawn())
        # a frame drawn with no overlays (an orbit with nothing selected) is itself a clean scene image
        self.renderer.AddObserver("EndEvent", lambda *_: self._maybe_clean())
        # after an orbit with overlays shown, draw once more without them so the next selection is cheap
        self._after_orbit = QTimer(self)
        self._after_orbit.setSingleShot(True)
        self._after_orbit.setInterval(250)
        self._after_orbit.timeout.connect(self._refresh_backdrop)
        self.plotter.iren.add_observer("EndInteractionEvent", lambda *_: self._after_orbit.start())
        self.lod = LevelOfDetail(self)  # big meshes orbit as decimated copies made in the background

    def _maybe_clean(self) -> None:
        if not self.overlay.GetViewProps().GetNumberOfItems() or not self.overlay.GetDraw():
            self._clean_draw = self._scene_draws

    def _refresh_backdrop(self) -> None:
        if not self._backdrop_ready() and self._pending is None and not self.building and self._staging is None:
            self._render()

    def _scene_drawn(self) -> None:
        self._backdrop_fresh = False
        self._scene_draws += 1

    def _backdrop_ready(self) -> bool:
        """Whether a saved scene image is at hand (saving it now if the last frame was a clean one)."""
        if not self._backdrop_fresh and self._clean_draw == self._scene_draws:
            self._save_backdrop()
        return self._backdrop_fresh

    def _save_backdrop(self) -> None:
        window = self.plotter.render_window
        if hasattr(window, "GetReadyForRendering") and not window.GetReadyForRendering():
            return  # not shown yet: nothing drawn to keep
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(self.plotter.render_window)
        grab.SetInputBufferTypeToRGB()
        grab.ReadFrontBufferOff()
        grab.ShouldRerenderOff()
        grab.Update()
        self._backdrop_image.DeepCopy(grab.GetOutput())
        self._backdrop_image.Modified()
        self._backdrop_fresh = True

    def request_overlay_frame(self) -> None:
        """Redraw soon because only overlays changed (hover, picked parts): cheap while the scene is unchanged."""
        self._overlay_dirty = True
        if self._pending is None and not self.building and self._staging is None:
            self._overlay_timer.start()
        else:
            self._timer.start()

    def _overlay_now(self) -> None:
        if self._pending is not None or self._timer.isActive() or not self._overlay_dirty:
            return  # a full frame is coming anyway, or a frame since has drawn the overlays already
        if self._backdrop_ready():
            self._overlay_frame()
        else:
            self._render()

    def _overlay_frame(self) -> None:
        """Draw the saved scene image plus the overlays (the scene itself is not drawn)."""
        self._overlay_dirty = False
        window = self.plotter.render_window
        self.renderer.SetDraw(0)
        self.backdrop.SetDraw(1)
        try:
            window.Render()
        finally:
            self.renderer.SetDraw(1)
            self.backdrop.SetDraw(0)
        self.frames += 1
        self.rendered.emit()

    # -- rendering for tests and benches ---------------------------------------------------
    def render_now(self) -> None:
        """Finish any pending scene work (waiting for a background build or update) and render synchronously."""
        if self.building or self.updating:
            self.wait_build()
        if self._pending is not None or self._timer.isActive():
            self._flush()
            if self.updating:  # the edit went to the worker: its delivery draws the frame
                self.wait_build()
        else:
            self._render()

    def grab_array(self) -> np.ndarray:
        """The rendered frame as (height, width, 3) uint8, top row first, in device pixels."""
        self.plotter.render_window.MakeCurrent()
        return numpy_image(self.plotter.render_window, rerender=False)

    def pixel_at(self, x: int, y: int) -> tuple[int, int, int]:
        """Colour at widget point (x, y) of the viewport (``self.plotter`` coordinates)."""
        img = self.grab_array()
        dpr = self.plotter.devicePixelRatioF()
        return tuple(int(v) for v in img[min(int(y * dpr), img.shape[0] - 1), min(int(x * dpr), img.shape[1] - 1)])

    def display_to_widget(self, x: float, y: float) -> QPoint:
        """A VTK display point (origin bottom left, device pixels) as a viewport widget point."""
        dpr = self.plotter.devicePixelRatioF()
        return QPoint(round(x / dpr), round(self.plotter.height() - 1 - y / dpr))

    def world_to_widget(self, point) -> QPoint:
        """Where a world point is drawn, as a viewport widget point."""
        coord = vtk.vtkCoordinate()
        coord.SetCoordinateSystemToWorld()
        coord.SetValue(*map(float, point))
        x, y = coord.GetComputedDoubleDisplayValue(self.renderer)
        return self.display_to_widget(x, y)

    # -- picking ------------------------------------------------------------------------------
    def pick(self, x: float, y: float, pick_id: int | None = None) -> list:
        """Hits under viewport widget point (x, y), nearest first, with the file's pick semantics
        (``threedmf.model.pick``) and the toolbar's pick mode; ``pick_id`` restricts to one PickIDStyle id."""
        return self.picking.pick(x, y, pick_id)

    def pick_ray(self, origin, direction, pick_id: int | None = None) -> list:
        """Hits along a world ray (the view's hidden objects left out), nearest first."""
        return self.picking.pick_ray(origin, direction, pick_id)

    def pick_path(self, x: float, y: float):
        """The path of the nearest object drawn at viewport widget point (x, y), or None."""
        hits = self.pick(x, y)
        return hits[0].path if hits else None

    def click(self, x: float, y: float, modifiers=Qt.KeyboardModifier.NoModifier) -> None:
        """What a click does: list the hits, select the nearest; Ctrl toggles it, Shift adds it; empty space clears."""
        self.picking.click(x, y, modifiers)

    def eventFilter(self, obj: QObject, event: QEvent) -> bool:
        """Tell clicks from drags: VTK only sees a left press once the mouse has moved past CLICK_SLOP.

        A click therefore never reaches VTK's camera style, which would render
        a full frame on every release; only the pick's cheap overlay frame is drawn.
        """
        kind = event.type()
        if obj is self.plotter and not self._forwarding:
            if kind == QEvent.Type.MouseButtonPress and event.button() == Qt.MouseButton.LeftButton:
                # Qt deletes the event after this call: keep what a re-sent press needs, not the event
                self._press = (event.position().toPoint(), event.modifiers(),
                               (QPointF(event.position()), QPointF(event.globalPosition()), event.buttons()))
                self._dragging = False
                return True
            if kind == QEvent.Type.MouseMove and self._press is not None and not self._dragging:
                start = self._press[0]
                if (event.position().toPoint() - start).manhattanLength() <= CLICK_SLOP:
                    return True
                self._dragging = True
                self._forward(self._press)  # a drag after all: VTK starts rotating from where it began
                return False
            if kind == QEvent.Type.MouseButtonRelease and event.button() == Qt.MouseButton.LeftButton and self._press:
                start, modifiers, _ = self._press
                self._press = None
                if self._dragging:
                    self._dragging = False
                    return False
                end = event.position().toPoint()
                self.click(end.x(), end.y(), modifiers)
                return True
            if kind in (QEvent.Type.KeyPress, QEvent.Type.KeyRelease):
                # VTK's and pyvista's own keys ('q' closes, 'w' wireframes everything, '3' stereo) bypass
                # the session; the view's keys are QActions, which Qt handles before this event
                return True
        return super().eventFilter(obj, event)

    def _forward(self, press) -> None:
        from PySide6.QtGui import QMouseEvent
        from PySide6.QtWidgets import QApplication

        position, global_position, buttons = press[2]
        copy = QMouseEvent(QEvent.Type.MouseButtonPress, position, global_position, Qt.MouseButton.LeftButton, buttons,
                           press[1])
        self._forwarding = True
        try:
            QApplication.sendEvent(self.plotter, copy)
        finally:
            self._forwarding = False

    # -- camera ------------------------------------------------------------------------------
    def _camera_reset(self) -> vtk.vtkCamera:
        """Undo what a file camera set that our own views do not (window centre, angle, zoom)."""
        cam = self.renderer.GetActiveCamera()
        cam.SetWindowCenter(0.0, 0.0)
        cam.SetViewAngle(30.0)
        cam.SetUseHorizontalViewAngle(False)
        cam.SetParallelProjection(self._ortho)
        return cam

    def set_view(self, name: str, render: bool = True) -> None:
        """Look at everything from one of VIEWS (front, back, left, right, top, bottom, iso)."""
        if name not in VIEWS:
            raise ValueError(f"no view {name!r}; one of {', '.join(VIEWS)}")
        self._camera_reset()
        self._camera_index = None
        self._check_camera(None)
        set_camera(self.renderer, self.builder.scene, name, self.plotter.width(), self.plotter.height())
        if render:
            self._render()

    def fit_all(self) -> None:
        self.renderer.ResetCamera()
        self._render()

    def fit_selection(self) -> None:
        """Frame the selected objects (everything when nothing is selected)."""
        bounds = self.highlight.bounds()
        if bounds is None:
            self.fit_all()
            return
        lo, hi = bounds
        self.renderer.ResetCamera(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])
        self._render()

    def zoom(self, factor: float) -> None:
        cam = self.renderer.GetActiveCamera()
        if cam.GetParallelProjection():
            cam.SetParallelScale(cam.GetParallelScale() / factor)
        else:
            cam.Dolly(factor)
        self._render()

    def set_orthographic(self, on: bool) -> None:
        """Parallel projection keeping what is in view about the same size."""
        on = bool(on)
        cam = self.renderer.GetActiveCamera()
        if on and not cam.GetParallelProjection():
            cam.SetParallelScale(cam.GetDistance() * math.tan(math.radians(cam.GetViewAngle()) / 2))
        self._ortho = on
        cam.SetParallelProjection(on)
        if self.ortho_action.isChecked() != on:
            self.ortho_action.blockSignals(True)
            self.ortho_action.setChecked(on)
            self.ortho_action.blockSignals(False)
        self._render()

    def cameras(self) -> list:
        """The cameras stored in the file (CameraItem), in file order."""
        return list(self.builder.scene.cameras) if self.builder.scene is not None else []

    def use_camera(self, index: int, render: bool = True) -> None:
        """Look through the file's camera number ``index``."""
        cams = self.cameras()
        if not 0 <= index < len(cams):
            return
        self._camera_reset()
        set_camera(self.renderer, self.builder.scene, "file", self.plotter.width(), self.plotter.height(), cams[index])
        self._camera_index = index
        self._ortho = bool(self.renderer.GetActiveCamera().GetParallelProjection())
        self.ortho_action.blockSignals(True)
        self.ortho_action.setChecked(self._ortho)
        self.ortho_action.blockSignals(False)
        self._check_camera(index)
        if render:
            self._render()

    @staticmethod
    def _sync_check(action: QAction, on: bool) -> None:
        """Show a state on a checkable action without running its slot again."""
        if action.isChecked() != on:
            action.blockSignals(True)
            action.setChecked(on)
            action.blockSignals(False)

    def _refresh_cameras(self) -> None:
        cams = self.cameras()
        if len(self.camera_menu.actions()) == len(cams) and all(
                a.data() == i for i, a in enumerate(self.camera_menu.actions())):
            return
        self.camera_menu.clear()
        for action in self._camera_group.actions():
            self._camera_group.removeAction(action)
        for i, cam in enumerate(cams):
            where = format_path(cam.path) or "?"
            action = QAction(f"{i + 1}: {cam.kind} camera at {where}", self, checkable=True)
            action.setData(i)
            action.triggered.connect(lambda _=False, n=i: self.use_camera(n))
            self._camera_group.addAction(action)
            self.camera_menu.addAction(action)
        self.camera_action.setEnabled(bool(cams))
        self.first_camera_action.setEnabled(bool(cams))

    def _check_camera(self, index: int | None) -> None:
        for action in self.camera_menu.actions():
            action.setChecked(action.data() == index)

    # -- display options -------------------------------------------------------------------
    def set_fill_override(self, fill: int | None) -> None:
        """Draw everything filled (0), as edges (1), as points (2), or as the file says (None)."""
        self.builder.set_fill_override(fill)
        self.highlight.refresh()
        self.fill_actions[fill].setChecked(True)
        self._render()

    def set_file_lights(self, on: bool) -> None:
        """The file's lights, or (False) a headlight that follows the camera."""
        self.builder.set_file_lights(bool(on))
        self.highlight.refresh()
        if self.headlight_action.isChecked() == bool(on):
            self.headlight_action.blockSignals(True)
            self.headlight_action.setChecked(not on)
            self.headlight_action.blockSignals(False)
        self._render()

    def set_axes_visible(self, on: bool) -> None:
        """The orientation axes in the lower-left corner."""
        if on:
            self.plotter.show_axes()
        else:
            self.plotter.hide_axes()
        if self.axes_action.isChecked() != bool(on):
            self.axes_action.blockSignals(True)
            self.axes_action.setChecked(bool(on))
            self.axes_action.blockSignals(False)
        self._render()

    def axes_visible(self) -> bool:
        widget = getattr(self.renderer, "axes_widget", None)
        return bool(widget is not None and widget.GetEnabled())

    # -- teardown ----------------------------------------------------------------------------
    def closeEvent(self, event) -> None:
        self.shutdown()
        super().closeEvent(event)

    def shutdown(self) -> None:
        """Release the OpenGL resources (call before the widget goes away)."""
        self._abandon_build()
        self._timer.stop()
        self.plotter.close()

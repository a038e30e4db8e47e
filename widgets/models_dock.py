"""The Models dock: a bank of models (a game's ``*_Models`` file) as a list of thumbnails, numbered as the game does.

A Pangea game loads a ``*_Models`` file as one outer group whose members are
the models, and asks for them by number; :func:`threedmf.model.targets.models`
is that numbering, so the list shows exactly what a level's code means by
"model 5".  The 3D view draws every model on top of each other, so each row
has its own picture: the document is evaluated once in a worker thread
(:class:`~threedmf.widgets.background.Task`), and each model's draw items are
rendered off-screen one per event-loop turn, so the window stays responsive.
Pictures are cached in memory and on disk by (file stamp, model index,
size): opening the same file again shows them at once.

Clicking a row selects the model; double-clicking isolates it (view only:
:meth:`Session.isolate`) and asks the window to frame it (``isolated``).
"""
from __future__ import annotations

import dataclasses
import hashlib
import os
from collections.abc import Callable
from pathlib import Path as FsPath

from PySide6.QtCore import QSize, QStandardPaths, Qt, QTimer, Signal
from PySide6.QtGui import QIcon, QImage, QPixmap
from PySide6.QtWidgets import QLabel, QListWidget, QListWidgetItem, QVBoxLayout, QWidget

from threedmf.model.paths import parse_path
from threedmf.model.targets import ModelInfo, models
from threedmf.model.tree_index import geometry_counts, name_of

from .background import Task

PATH_ROLE = Qt.ItemDataRole.UserRole
DEFAULT_SIZE = 96

#: (stamp, model index, size) -> thumbnail, shared by every dock in the process (a reopened file shows at once)
_MEMORY: dict[tuple[str, int, int], QImage] = {}


def default_cache_dir() -> FsPath:
    """Where thumbnails are kept between runs: the platform's cache folder for the app, ``thumbnails`` inside."""
    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.CacheLocation) or os.path.expanduser("~/.cache/3dmf-studio")
    return FsPath(base) / "thumbnails"


def bank_models(doc) -> list[ModelInfo]:
    """The models of a bank file (one outer group whose members are the models), else an empty list.

    The game's numbering (``targets.models``) also counts a lone top-level
    group as one model, and the members of a scene's one group as models;
    a bank is at least two models, mostly groups (a Nanosaur bank has a few
    bare TriMeshes among them).
    """
    found = models(doc)
    if len(found) < 2 or any(len(parse_path(m.path)) != 2 for m in found):
        return []
    groups = sum(doc.node_at(parse_path(m.path)).members is not None for m in found)
    if groups < 2 or 2 * groups < len(found):
        return []  # one group of assorted objects (a scene), not a bank of models
    return found


def model_title(doc, info: ModelInfo) -> str:
    """``5  'Ant' · 84 tris``: the game's index, the model's name (NameElement, label, else its first mesh type)."""
    node = doc.node_at(parse_path(info.path))
    name = name_of(node) or node.label
    if not name:
        first = doc.node_at(parse_path(info.meshes[0])) if info.meshes else None
        name = first.type_name if first is not None else node.type_name
    else:
        name = f"'{name}'"
    if info.triangles:
        return f"{info.index}  {name}\n{info.triangles:,} triangles"
    kinds, triangles = geometry_counts(node)
    what = f"{triangles:,} triangles" if triangles else ", ".join(f"{k} ×{v}" for k, v in list(kinds.items())[:2])
    return f"{info.index}  {name}\n{what or 'no geometry'}"


class ModelsDock(QWidget):
    """One row per model of a bank file: thumbnail, the game's index and the model's name."""

    available = Signal(bool)  # the document is (True) or is not a bank of models: the window shows the dock
    thumbnails_done = Signal()  # every row has its picture
    isolated = Signal()  # a double-click isolated a model: the window frames it

    def __init__(self, session, cache_dir: str | os.PathLike | None = None, size: int = DEFAULT_SIZE,
                 stamp: Callable[[], str | None] | None = None, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("modelsDock")
        self.session = session
        self.size = int(size)
        self.cache_dir = FsPath(cache_dir) if cache_dir is not None else default_cache_dir()
        self.file_stamp = stamp  # the open file's identity on disk, or None while it is edited / unsaved
        self.models: list[ModelInfo] = []
        self._generation = 0  # bumps on every edit: the memory key of an unsaved document's pictures
        self._task: Task | None = None
        self._queue: list[tuple[int, object]] = []  # (row, sub-scene) waiting for a render
        self._stamp = ""
        self.list = QListWidget(self)
        self.list.setObjectName("modelsList")
        self.list.setViewMode(QListWidget.ViewMode.IconMode)
        self.list.setResizeMode(QListWidget.ResizeMode.Adjust)
        self.list.setMovement(QListWidget.Movement.Static)
        self.list.setIconSize(QSize(self.size, self.size))
        self.list.setGridSize(QSize(self.size + 40, self.size + 44))
        self.list.setWordWrap(True)
        self.list.itemClicked.connect(self._clicked)
        self.list.itemDoubleClicked.connect(self._double_clicked)
        self.note = QLabel("This file is not a bank of models.", self)
        self.note.setObjectName("modelsNote")
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.note)
        layout.addWidget(self.list)
        self._refresh_timer = QTimer(self, singleShot=True, interval=400)
        self._refresh_timer.timeout.connect(self.refresh)
        self._render_timer = QTimer(self, singleShot=False, interval=0)
        self._render_timer.timeout.connect(self._render_next)
        session.replaced.connect(self.refresh)
        session.changed.connect(self._on_changed)
        self.refresh()

    # -- contents ---------------------------------------------------------------------------
    def _on_changed(self, _change) -> None:
        self._generation += 1
        self._refresh_timer.start()  # a burst of edits refreshes once

    def stamp(self) -> str:
        """The cache key of the document as it is now: the file on disk when unedited, else this session's state."""
        disk = self.file_stamp() if self.file_stamp is not None else self._disk_stamp()
        return f"file:{disk}" if disk else f"doc:{id(self.session.doc)}:{self._generation}"

    def _disk_stamp(self) -> str | None:
        """The document's file as it is on disk (real path, size, modification time), while it is unedited."""
        path = getattr(self.session.doc, "path", None)
        if not path or not self.session.history.is_clean:
            return None
        try:
            st = os.stat(path)
        except OSError:
            return None
        return f"{os.path.realpath(path)}|{st.st_size}|{st.st_mtime_ns}"

    def refresh(self) -> None:
        """Re-list the models and start making the pictures that are not cached."""
        self._cancel()
        doc = self.session.doc
        self.models = bank_models(doc)
        old, self._stamp = self._stamp, self.stamp()
        if old.startswith("doc:") and old != self._stamp:  # an edited document's earlier pictures are never shown again
            for key in [k for k in _MEMORY if k[0] == old]:
                del _MEMORY[key]
        self.list.clear()
        self.note.setVisible(not self.models)
        self.list.setVisible(bool(self.models))
        missing: list[int] = []
        for row, info in enumerate(self.models):
            item = QListWidgetItem(model_title(doc, info))
            item.setData(PATH_ROLE, info.path)  # the text form: a QVariant keeps it as it is
            item.setToolTip(f"model {info.index} of the file ({info.path}): {len(info.meshes)} mesh(es), "
                            f"{info.triangles:,} triangles, {info.points:,} points")
            item.setTextAlignment(Qt.AlignmentFlag.AlignHCenter | Qt.AlignmentFlag.AlignTop)
            item.setSizeHint(self.list.gridSize())
            image = self._cached(info.index)
            if image is not None:
                item.setIcon(QIcon(QPixmap.fromImage(image)))
            else:
                missing.append(row)
            self.list.addItem(item)
        self.available.emit(bool(self.models))
        if missing:
            self._start(missing)
        elif self.models:
            self.thumbnails_done.emit()

    def thumbnail(self, row: int) -> QImage | None:
        """The picture shown on ``row`` (None while it is being made)."""
        if not (0 <= row < len(self.models)):
            return None
        return self._cached(self.models[row].index)

    def pending(self) -> int:
        """How many rows still wait for their picture."""
        return sum(self.thumbnail(r) is None for r in range(len(self.models)))

    # -- cache ----------------------------------------------------------------------------
    def _disk_file(self, index: int) -> FsPath | None:
        if not self._stamp.startswith("file:"):
            return None  # an edited document's pictures live only in memory
        key = hashlib.sha1(f"{self._stamp}|{index}|{self.size}".encode()).hexdigest()
        return self.cache_dir / f"{key}.png"

    def _cached(self, index: int) -> QImage | None:
        key = (self._stamp, index, self.size)
        image = _MEMORY.get(key)
        if image is None:
            file = self._disk_file(index)
            if file is not None and file.is_file():
                loaded = QImage(str(file))
                if not loaded.isNull():
                    image = _MEMORY[key] = loaded
        return image

    def _store(self, index: int, image: QImage) -> None:
        _MEMORY[(self._stamp, index, self.size)] = image
        file = self._disk_file(index)
        if file is not None:
            try:
                file.parent.mkdir(parents=True, exist_ok=True)
                image.save(str(file), "PNG")
            except OSError:
                pass  # a read-only cache costs only the re-render next time

    # -- pictures ---------------------------------------------------------------------------
    def _start(self, rows: list[int]) -> None:
        """Evaluate the document in a worker; then each missing model's items are rendered one per turn."""
        from threedmf.model.scene import evaluate

        doc = self.session.doc
        prefixes = [(row, parse_path(self.models[row].path)) for row in rows]

        def job(control):
            scene = evaluate(doc)
            control.check()
            out = []
            for row, prefix in prefixes:
                n = len(prefix)
                items = [it for it in scene.items if tuple(it.path[:n]) == prefix]
                out.append((row, dataclasses.replace(scene, items=items, cameras=[], image_size=None, findings=[])))
            return out

        task = self._task = Task(job, name="model thumbnails", parent=self)
        task.succeeded.connect(self._evaluated)
        task.failed.connect(lambda _exc: self.thumbnails_done.emit())  # the rows keep their names, without pictures
        task.start()

    def _evaluated(self, queue: list) -> None:
        self._queue = list(queue)
        self._render_timer.start()

    def _render_next(self) -> None:
        """Render one model off-screen (a few tens of milliseconds) and put it on its row."""
        from .offscreen import render

        if not self._queue:
            self._render_timer.stop()
            self.thumbnails_done.emit()
            return
        row, scene = self._queue.pop(0)
        if row >= len(self.models):
            return
        try:
            pixels, _ = render(self.session.doc, (self.size, self.size), view="iso", scene=scene)
        except Exception:  # noqa: BLE001 - one model that cannot be drawn leaves its row without a picture
            return
        h, w, _ = pixels.shape
        image = QImage(pixels.tobytes(), w, h, 3 * w, QImage.Format.Format_RGB888).copy()
        self._store(self.models[row].index, image)
        item = self.list.item(row)
        if item is not None:
            item.setIcon(QIcon(QPixmap.fromImage(image)))

    def _cancel(self) -> None:
        if self._task is not None:
            self._task.cancel()
            self._task = None
        self._queue = []
        self._render_timer.stop()

    # -- clicks ---------------------------------------------------------------------------------
    def _clicked(self, item: QListWidgetItem) -> None:
        self.session.select([parse_path(item.data(PATH_ROLE))])

    def _double_clicked(self, item: QListWidgetItem) -> None:
        path = parse_path(item.data(PATH_ROLE))
        self.session.select([path])
        self.session.isolate([path])
        self.isolated.emit()

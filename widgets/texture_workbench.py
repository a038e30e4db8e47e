"""The Texture dock: a texture at zoom with its alpha, and the game ports' texture edits.

Shows the texture of the selected object (the object itself, or the first
PixmapTexture/MipmapTexture under it) over a checkerboard, and offers what
the port maintainer did by hand: switch pixel type (RGB16, ARGB16, RGB32,
ARGB32), threshold or paint a 1-bit alpha, clamp U/V, import a PNG with a
preview of its quantisation, export PNG.  Every edit is a command from
:mod:`threedmf.model.texture_edit` pushed on the session's history (one undo
step; a paint drag merges into one).
"""
from __future__ import annotations

import itertools

import numpy as np
from PySide6.QtCore import QPoint, QRect, Qt, Signal
from PySide6.QtGui import QColor, QImage, QMouseEvent, QPainter, QPaintEvent, QPixmap, QWheelEvent
from PySide6.QtWidgets import (QCheckBox, QComboBox, QDialog, QDialogButtonBox, QFileDialog, QFormLayout, QHBoxLayout,
                               QLabel, QPushButton, QScrollArea, QSlider, QSpinBox, QVBoxLayout, QWidget)
from threedmf.model import texture_edit as te
from threedmf.model.commands import CommandError
from threedmf.model.document import Path
from threedmf.model.node import Ref
from threedmf.model.scene.pixels import TEXTURE_TYPES

from .session_api import SessionAPI
from .texture_view import load_rgba, rgba_to_qimage

ZOOMS: tuple[tuple[str, float | None], ...] = (("Fit", None), ("1:1", 1.0), ("2×", 2.0), ("4×", 4.0), ("8×", 8.0))
_strokes = itertools.count(1)


def alpha_view(rgba: np.ndarray) -> np.ndarray:
    """The alpha channel as an opaque grey image (the "alpha only" view)."""
    out = np.empty_like(rgba)
    out[..., :3] = rgba[..., 3:4]
    out[..., 3] = 255
    return out


class TextureCanvas(QWidget):
    """The image at a zoom over a checkerboard; reports presses and drags in pixel coordinates."""

    pressed = Signal(float, float)
    dragged = Signal(float, float)
    released = Signal()
    zoom_step = Signal(int)  # +1 / -1 from the mouse wheel

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("textureCanvas")
        self.image: QImage | None = None
        self.zoom = 1.0
        self.setMouseTracking(False)

    def set_image(self, image: QImage | None, zoom: float) -> None:
        self.image, self.zoom = image, zoom
        if image is None:
            self.setFixedSize(64, 64)
        else:
            self.setFixedSize(max(1, round(image.width() * zoom)), max(1, round(image.height() * zoom)))
        self.update()

    def pixel_at(self, pos: QPoint) -> tuple[float, float]:
        return pos.x() / self.zoom, pos.y() / self.zoom

    def widget_pos(self, x: float, y: float) -> QPoint:
        """The widget point over the centre of pixel (x, y) (tests click there)."""
        return QPoint(int((x + 0.5) * self.zoom), int((y + 0.5) * self.zoom))

    def paintEvent(self, event: QPaintEvent) -> None:  # noqa: N802 - Qt override
        painter = QPainter(self)
        cell = 8
        light, dark = QColor(204, 204, 204), QColor(153, 153, 153)
        for y in range(0, self.height(), cell):
            for x in range(0, self.width(), cell):
                painter.fillRect(x, y, cell, cell, light if (x // cell + y // cell) % 2 == 0 else dark)
        if self.image is not None:
            painter.drawImage(QRect(0, 0, self.width(), self.height()), self.image)
        painter.end()

    def mousePressEvent(self, event: QMouseEvent) -> None:  # noqa: N802
        if event.button() == Qt.MouseButton.LeftButton:
            self.pressed.emit(*self.pixel_at(event.position().toPoint()))

    def mouseMoveEvent(self, event: QMouseEvent) -> None:  # noqa: N802
        if event.buttons() & Qt.MouseButton.LeftButton:
            self.dragged.emit(*self.pixel_at(event.position().toPoint()))

    def mouseReleaseEvent(self, event: QMouseEvent) -> None:  # noqa: N802
        if event.button() == Qt.MouseButton.LeftButton:
            self.released.emit()

    def wheelEvent(self, event: QWheelEvent) -> None:  # noqa: N802
        delta = event.angleDelta().y()
        if delta:
            self.zoom_step.emit(1 if delta > 0 else -1)
            event.accept()


class ImportPreview(QDialog):
    """Import PNG…: the image as it will be stored in the chosen pixel type, before it is applied."""

    def __init__(self, rgba: np.ndarray, type_name: str, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("textureImportPreview")
        self.setWindowTitle("Import image")
        self.rgba = rgba
        self.types = QComboBox()
        self.types.setObjectName("importPixelType")
        self.types.addItems(te.PIXEL_TYPES)
        self.types.setCurrentText(type_name if type_name in te.PIXEL_TYPES else "ARGB32")
        self.picture = QLabel()
        self.picture.setObjectName("importPreviewImage")
        self.picture.setAlignment(Qt.AlignmentFlag.AlignCenter)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        form = QFormLayout()
        form.addRow("Store as", self.types)
        layout.addLayout(form)
        layout.addWidget(self.picture)
        layout.addWidget(buttons)
        self.types.currentTextChanged.connect(self._refresh)
        self._refresh()

    @property
    def type_name(self) -> str:
        return self.types.currentText()

    def _refresh(self) -> None:
        self.preview, _ = te.quantise_import(self.rgba, self.type_name)
        pix = QPixmap.fromImage(rgba_to_qimage(self.preview))
        scale = max(1, 256 // max(pix.width(), pix.height()))
        self.picture.setPixmap(pix.scaled(pix.width() * scale, pix.height() * scale, Qt.AspectRatioMode.KeepAspectRatio,
                                          Qt.TransformationMode.FastTransformation))


class TextureWorkbench(QWidget):
    """The Texture dock's widget; ``path`` is the texture shown (None when the selection has none)."""

    def __init__(self, session: SessionAPI, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("textureWorkbench")
        self.session = session
        self.path: Path | None = None
        self.rgba: np.ndarray | None = None
        self._stroke: str | None = None
        self._zoom: float | None = None  # None: fit

        self.canvas = TextureCanvas()
        self.scroll = QScrollArea()
        self.scroll.setObjectName("textureScroll")
        self.scroll.setWidget(self.canvas)
        self.scroll.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.scroll.setMinimumHeight(160)
        self.info = QLabel("No texture selected")
        self.info.setObjectName("textureWorkbenchInfo")
        self.zoom_box = QComboBox()
        self.zoom_box.setObjectName("textureZoom")
        self.zoom_box.addItems([name for name, _ in ZOOMS])
        self.alpha_only = QCheckBox("Alpha only")
        self.alpha_only.setObjectName("textureAlphaOnly")
        self.pixel_type = QComboBox()
        self.pixel_type.setObjectName("texturePixelType")
        self.pixel_type.addItems(te.PIXEL_TYPES)
        self.threshold = QSlider(Qt.Orientation.Horizontal)
        self.threshold.setObjectName("textureThreshold")
        self.threshold.setRange(1, 255)
        self.threshold.setValue(128)
        self.threshold_label = QLabel("128")
        self.threshold_source = QComboBox()
        self.threshold_source.setObjectName("textureThresholdSource")
        self.threshold_source.addItems(["alpha", "luminance"])
        self.threshold_source.setToolTip("Opaque where this value is at least the threshold (luminance: cut out dark pixels)")
        self.threshold_apply = QPushButton("Apply 1-bit alpha")
        self.threshold_apply.setObjectName("textureThresholdApply")
        self.paint = QCheckBox("Paint alpha")
        self.paint.setObjectName("texturePaint")
        self.paint_mode = QComboBox()
        self.paint_mode.setObjectName("texturePaintMode")
        self.paint_mode.addItems(["Clear (transparent)", "Set (opaque)"])
        self.brush = QSpinBox()
        self.brush.setObjectName("textureBrush")
        self.brush.setRange(1, 64)
        self.brush.setPrefix("brush ")
        self.u_clamp = QCheckBox("U clamp")
        self.u_clamp.setObjectName("textureUClamp")
        self.v_clamp = QCheckBox("V clamp")
        self.v_clamp.setObjectName("textureVClamp")
        import_button = QPushButton("Import PNG…")
        import_button.setObjectName("textureImport")
        export_button = QPushButton("Export PNG…")
        export_button.setObjectName("textureExportPng")

        top = QHBoxLayout()
        top.addWidget(QLabel("Zoom"))
        top.addWidget(self.zoom_box)
        top.addWidget(self.alpha_only)
        top.addStretch(1)
        form = QFormLayout()
        form.addRow("Pixel type", self.pixel_type)
        thr = QHBoxLayout()
        thr.addWidget(self.threshold_source)
        thr.addWidget(self.threshold, 1)
        thr.addWidget(self.threshold_label)
        thr.addWidget(self.threshold_apply)
        form.addRow("1-bit alpha", thr)
        paint = QHBoxLayout()
        paint.addWidget(self.paint)
        paint.addWidget(self.paint_mode)
        paint.addWidget(self.brush)
        form.addRow("", paint)
        clamp = QHBoxLayout()
        clamp.addWidget(self.u_clamp)
        clamp.addWidget(self.v_clamp)
        clamp.addStretch(1)
        form.addRow("Boundaries", clamp)
        files = QHBoxLayout()
        files.addWidget(import_button)
        files.addWidget(export_button)
        files.addStretch(1)
        layout = QVBoxLayout(self)
        layout.addLayout(top)
        layout.addWidget(self.scroll, 1)
        layout.addWidget(self.info)
        layout.addLayout(form)
        layout.addLayout(files)
        self.controls = [self.pixel_type, self.threshold, self.threshold_source, self.threshold_apply, self.paint, self.paint_mode, self.brush,
                         self.u_clamp, self.v_clamp, import_button, export_button, self.zoom_box, self.alpha_only]

        self.zoom_box.currentIndexChanged.connect(self._zoom_chosen)
        self.alpha_only.toggled.connect(self._show_image)
        self.pixel_type.activated.connect(lambda _i: self.set_pixel_type(self.pixel_type.currentText()))
        self.threshold.valueChanged.connect(lambda v: self.threshold_label.setText(str(v)))
        self.threshold_apply.clicked.connect(lambda: self.apply_threshold(self.threshold.value()))
        self.u_clamp.clicked.connect(lambda on: self.set_clamp(u=on))
        self.v_clamp.clicked.connect(lambda on: self.set_clamp(v=on))
        import_button.clicked.connect(self.import_dialog)
        export_button.clicked.connect(self.export_dialog)
        self.canvas.pressed.connect(self._press)
        self.canvas.dragged.connect(self._drag)
        self.canvas.released.connect(self._release)
        self.canvas.zoom_step.connect(self.step_zoom)
        session.selection_changed.connect(self._selection_changed)
        session.changed.connect(self._changed)
        if hasattr(session, "replaced"):
            session.replaced.connect(lambda: self.show_path(None))
        self.show_path(None)

    # -- which texture ---------------------------------------------------------------------------
    def texture_for(self, path: Path | None) -> Path | None:
        """The texture shown for a selected object: itself, or the first texture in its subtree (file order)."""
        if path is None:
            return None
        node = self.session.node_or_none(path)
        if node is None:
            return None
        if isinstance(node, Ref) and node.target is not None:
            node = node.target
        stack = [(tuple(path), node)]  # the selected object's own subtree only, depth first in file order
        while stack:
            here, sub = stack.pop()
            if isinstance(sub, Ref):  # a shared texture counts; a reference is not followed further (no cycles)
                if sub.target is not None and sub.target.type_name in TEXTURE_TYPES:
                    return here
                continue
            if sub.type_name in TEXTURE_TYPES:
                return here
            kids = [(here + (f"c{i}",), c) for i, c in enumerate(sub.children)]
            kids += [(here + (f"m{i}",), m) for i, m in enumerate(sub.members or ())]
            stack.extend(reversed(kids))
        return None

    def _selection_changed(self, *_args) -> None:
        self.show_path(self.texture_for(self.session.selection.current))

    def _changed(self, change) -> None:
        if change.structure:  # paths may have shifted: follow the selection again
            current = self.session.selection.current
            self.show_path(self.texture_for(current) if current is not None else None)
            return
        if self.path is None:
            return
        if self.session.node_or_none(self.path) is None:
            self.show_path(None)
        elif any(tuple(p) == self.path[:len(p)] for p in list(change.fields) + list(change.structure)):
            self.show_path(self.path)

    def show_path(self, path: Path | None) -> None:
        """Show the texture at ``path`` (None: nothing) and set the controls from it."""
        node = self.session.node_or_none(path) if path is not None else None
        self.path = tuple(path) if node is not None else None
        self.rgba = None
        why = ""
        if node is not None:
            try:
                self.rgba = te.texture_rgba(self.session.doc, self.path)
            except CommandError as exc:
                why = str(exc)
        for control in self.controls:
            control.setEnabled(self.rgba is not None)
        if node is None:
            self.info.setText("No texture selected")
        elif self.rgba is None:
            self.info.setText(f"{node.type_name}: image not shown ({why})")
        else:
            f = node.fields
            order = "little" if int(f.get("byteOrder", 0) or 0) else "big"
            name = te.pixel_type_name(node)
            self.info.setText(f"{node.type_name} {f['width']} × {f['height']}, {name}, {order}-endian, "
                              f"rowBytes {f['rowBytes']}")
            self.pixel_type.setCurrentIndex(te.PIXEL_TYPES.index(name) if name in te.PIXEL_TYPES else -1)
            try:
                u, v = te.boundaries(self.session.doc, self.path)
                shader = True
            except CommandError:
                u = v = 0
                shader = False
            for box, value in ((self.u_clamp, u), (self.v_clamp, v)):
                box.setEnabled(shader)
                box.setChecked(value == 1)
        self._show_image()

    # -- view ------------------------------------------------------------------------------------
    @property
    def zoom(self) -> float:
        """The zoom in effect (Fit: the largest that fits the view, at least 1 pixel per texel when it fits)."""
        if self._zoom is not None:
            return self._zoom
        if self.rgba is None:
            return 1.0
        h, w = self.rgba.shape[:2]
        area = self.scroll.viewport().size()
        return max(0.05, min((area.width() - 4) / w, (area.height() - 4) / h))

    def set_zoom(self, zoom: float | None) -> None:
        self._zoom = zoom
        self._show_image()

    def step_zoom(self, step: int) -> None:
        """Mouse wheel: double or halve the zoom (1/8 to 32)."""
        self._zoom = float(min(32.0, max(0.125, self.zoom * (2.0 if step > 0 else 0.5))))
        self.zoom_box.blockSignals(True)
        names = {z: i for i, (_, z) in enumerate(ZOOMS)}
        self.zoom_box.setCurrentIndex(names.get(self._zoom, -1))
        self.zoom_box.blockSignals(False)
        self._show_image()

    def _zoom_chosen(self, index: int) -> None:
        if 0 <= index < len(ZOOMS):
            self.set_zoom(ZOOMS[index][1])

    def resizeEvent(self, event) -> None:  # noqa: N802
        super().resizeEvent(event)
        if self._zoom is None:
            self._show_image()

    def _show_image(self) -> None:
        if self.rgba is None:
            self.canvas.set_image(None, 1.0)
            return
        shown = alpha_view(self.rgba) if self.alpha_only.isChecked() else self.rgba
        self.canvas.set_image(rgba_to_qimage(shown), self.zoom)

    # -- edits -----------------------------------------------------------------------------------
    def _push(self, make) -> bool:
        if self.path is None:
            return False
        try:
            command = make()
        except CommandError as exc:
            if hasattr(self.session, "refused"):
                self.session.refused.emit(str(exc))
            return False
        return self.session.push(command)

    def set_pixel_type(self, type_name: str) -> bool:
        return self._push(lambda: te.set_pixel_type(self.session.doc, self.path, type_name))

    def apply_threshold(self, level: int) -> bool:
        """1-bit alpha where the chosen source (alpha or luminance) >= ``level``: ARGB16, or ARGB32 for 32-bit textures."""
        node = self.session.node_or_none(self.path) if self.path else None
        to = "ARGB32" if node is not None and te.pixel_type_name(node) in ("RGB32", "ARGB32", "RGB24") else "ARGB16"
        return self._push(lambda: te.threshold_alpha(self.session.doc, self.path, level,
                                                     source=self.threshold_source.currentText(), to=to))

    def set_clamp(self, u: bool | None = None, v: bool | None = None) -> bool:
        return self._push(lambda: te.set_clamp(self.session.doc, self.path, u=u, v=v))

    def paint_at(self, x: float, y: float) -> bool:
        """Set or clear alpha under the brush at pixel (x, y); pushes merge while one stroke lasts."""
        if self.rgba is None:
            return False
        h, w = self.rgba.shape[:2]
        if not (0 <= x < w and 0 <= y < h):
            return False
        mask = te.brush_mask((h, w), x, y, self.brush.value() - 0.5)
        opaque = self.paint_mode.currentIndex() == 1
        if self._stroke is None:
            self._stroke = f"texture-paint-{next(_strokes)}"
        control = self._stroke
        return self._push(lambda: te.set_alpha_mask(self.session.doc, self.path, mask, opaque, control=control))

    def _press(self, x: float, y: float) -> None:
        if self.paint.isChecked():
            self._stroke = None
            self.paint_at(x, y)

    def _drag(self, x: float, y: float) -> None:
        if self.paint.isChecked() and self._stroke is not None:
            self.paint_at(x, y)

    def _release(self) -> None:
        self._stroke = None

    def import_rgba(self, rgba: np.ndarray, type_name: str) -> bool:
        """Apply an imported image quantised to ``type_name`` (what :class:`ImportPreview` showed)."""
        return self._push(lambda: te.import_image(self.session.doc, self.path, rgba, type_name))

    def export_to(self, filename: str) -> None:
        """Write the shown texture as a PNG (RGBA, as decoded)."""
        from threedmf.io.png import encode_png
        from threedmf.io.safe_write import safe_write

        if self.path is None:
            raise ValueError("no texture is shown")
        safe_write(filename, encode_png(te.texture_rgba(self.session.doc, self.path)))

    def import_dialog(self) -> None:  # pragma: no cover - thin dialog wrapper
        filename, _ = QFileDialog.getOpenFileName(self, "Import image", "", "Images (*.png *.jpg *.jpeg *.bmp *.gif)")
        if not filename or self.path is None:
            return
        try:
            rgba = load_rgba(filename)
        except ValueError as exc:
            self.session.refused.emit(str(exc))
            return
        dialog = ImportPreview(rgba, self.pixel_type.currentText() or "ARGB32", self)
        if dialog.exec() == QDialog.DialogCode.Accepted:
            self.import_rgba(rgba, dialog.type_name)

    def export_dialog(self) -> None:  # pragma: no cover - thin dialog wrapper
        filename, _ = QFileDialog.getSaveFileName(self, "Export PNG", "texture.png", "PNG (*.png)")
        if filename:
            try:
                self.export_to(filename)
            except (OSError, ValueError, CommandError) as exc:
                self.session.refused.emit(str(exc))

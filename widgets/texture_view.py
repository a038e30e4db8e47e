"""A texture's or pixmap marker's image, with Replace and Export buttons.

Conversion between the model's RGBA arrays (top row first) and QImage lives
here so the panel and tests share it.  The view only shows pixels and asks for
files; the panel turns a replaced image into a model command.
"""
from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QImage, QPixmap
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QVBoxLayout, QWidget
from threedmf.model.node import Node
from threedmf.model.primitives import ENUM_NAMES
from threedmf.model.scene.pixels import PIXMAP_TYPES, TEXTURE_TYPES, PixelError, decode_image

IMAGE_TYPES = PIXMAP_TYPES  # what the preview decodes, from the catalogue
PREVIEW_SIZE = 192


def rgba_to_qimage(rgba: np.ndarray) -> QImage:
    """A QImage owning a copy of an (h, w, 4) uint8 RGBA array."""
    rgba = np.ascontiguousarray(rgba, np.uint8)
    h, w = rgba.shape[:2]
    return QImage(rgba.data, w, h, 4 * w, QImage.Format_RGBA8888).copy()


def qimage_to_rgba(image: QImage) -> np.ndarray:
    """(h, w, 4) uint8 RGBA of any QImage (alpha 255 where it has none)."""
    image = image.convertToFormat(QImage.Format_RGBA8888)
    h, w, stride = image.height(), image.width(), image.bytesPerLine()
    buf = np.frombuffer(image.constBits(), np.uint8, count=stride * h)
    return buf.reshape(h, stride)[:, :4 * w].reshape(h, w, 4).copy()


def load_rgba(path: str) -> np.ndarray:
    image = QImage(path)
    if image.isNull():
        raise ValueError(f"cannot read an image from {path}")
    return qimage_to_rgba(image)


def decode_or_none(node: Node) -> tuple[np.ndarray | None, str]:
    """The node's RGBA image, or None with the reason it cannot be shown."""
    try:
        return decode_image(node), ""
    except (PixelError, KeyError, ValueError, TypeError) as exc:
        return None, str(exc)


class TextureView(QWidget):
    """Preview of an image field plus Replace…/Export… (the panel answers those requests)."""

    replace_requested = Signal()
    export_requested = Signal()
    workbench_requested = Signal()  # textures: open the Texture dock (pixel type, alpha, clamp)

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("textureView")
        self.image_label = QLabel()
        self.image_label.setObjectName("textureImage")
        self.image_label.setAlignment(Qt.AlignCenter)
        self.image_label.setMinimumSize(64, 64)
        self.info = QLabel()
        self.info.setObjectName("textureInfo")
        replace = QPushButton("Replace…")
        replace.setObjectName("textureReplace")
        export = QPushButton("Export…")
        export.setObjectName("textureExport")
        self.workbench = QPushButton("Texture workbench…")
        self.workbench.setObjectName("textureOpenWorkbench")
        self.workbench.clicked.connect(self.workbench_requested.emit)
        replace.clicked.connect(self.replace_requested.emit)
        export.clicked.connect(self.export_requested.emit)
        buttons = QHBoxLayout()
        buttons.addWidget(replace)
        buttons.addWidget(export)
        buttons.addWidget(self.workbench)
        buttons.addStretch(1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.image_label)
        layout.addWidget(self.info)
        layout.addLayout(buttons)
        self.image: QImage | None = None

    def show_node(self, node: Node) -> None:
        self.workbench.setVisible(node.type_name in TEXTURE_TYPES)
        rgba, why = decode_or_none(node)
        pixel = ENUM_NAMES["PixelType"].get(int(node.fields.get("pixelType", -1)), "?")
        if rgba is None:
            self.image = None
            self.image_label.setPixmap(QPixmap())
            self.image_label.setText("(image not shown)")
            self.info.setText(why)
            return
        self.image = rgba_to_qimage(rgba)
        pix = QPixmap.fromImage(self.image)
        if max(pix.width(), pix.height()) > PREVIEW_SIZE:
            pix = pix.scaled(PREVIEW_SIZE, PREVIEW_SIZE, Qt.KeepAspectRatio, Qt.SmoothTransformation)
        elif max(pix.width(), pix.height()) < 64:
            pix = pix.scaled(64, 64, Qt.KeepAspectRatio, Qt.FastTransformation)
        self.image_label.setText("")
        self.image_label.setPixmap(pix)
        self.info.setText(f"{rgba.shape[1]} × {rgba.shape[0]}, {pixel}")

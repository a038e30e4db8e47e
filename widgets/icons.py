"""Small painted glyphs for object categories (no image files to ship or find).

The tree asks for an icon per visible row, so every glyph is painted once per
category and kept; the cache is keyed by category name.
"""
from __future__ import annotations

from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import (
    QBrush,
    QColor,
    QIcon,
    QPainter,
    QPainterPath,
    QPen,
    QPixmap,
    QPolygonF,
)

SIZE = 16

#: Colour of each category's glyph (categories from model/catalogue_data.py).
COLOURS: dict[str, str] = {
    "group": "#d9a530", "group-state": "#b08a40", "geometry": "#3f86d6", "geometry-part": "#7ea9d8",
    "attribute": "#c0503c", "attribute-set": "#d4744f", "style": "#8a5cc2", "transform": "#2f9e6e",
    "light": "#e0c020", "light-part": "#c9b45a", "camera": "#555e6b", "camera-part": "#7d8591",
    "shader": "#b0479c", "shader-part": "#c77ab8", "texture": "#4aa0a0", "renderer": "#6b6b6b",
    "view": "#6b7f99", "string": "#5a7d3a", "element": "#7a9a4a", "structure": "#777777",
    "unknown": "#9a9a9a", "reference": "#1f7fbf",
}

_cache: dict[str, QIcon] = {}


def category_icon(category: str) -> QIcon:
    """The glyph for a category (``"reference"`` for Reference rows); painted once, then cached."""
    icon = _cache.get(category)
    if icon is None:
        icon = _cache[category] = QIcon(_paint(category))
    return icon


def _paint(category: str) -> QPixmap:
    pixmap = QPixmap(SIZE, SIZE)
    pixmap.fill(Qt.GlobalColor.transparent)
    colour = QColor(COLOURS.get(category, "#888888"))
    p = QPainter(pixmap)
    p.setRenderHint(QPainter.RenderHint.Antialiasing)
    p.setPen(QPen(colour.darker(140), 1.2))
    p.setBrush(QBrush(colour))
    (_GLYPHS.get(category) or _GLYPHS.get(category.split("-")[0], _square))(p, colour)
    p.end()
    return pixmap


def _folder(p: QPainter, colour: QColor) -> None:
    path = QPainterPath()
    path.moveTo(1.5, 4)
    path.lineTo(6, 4)
    path.lineTo(7.5, 2.5)
    path.lineTo(14.5, 2.5)
    path.lineTo(14.5, 13.5)
    path.lineTo(1.5, 13.5)
    path.closeSubpath()
    p.drawPath(path)


def _triangle(p: QPainter, colour: QColor) -> None:
    p.drawPolygon(QPolygonF([QPointF(8, 1.5), QPointF(14.5, 14), QPointF(1.5, 14)]))


def _dot(p: QPainter, colour: QColor) -> None:
    p.drawEllipse(QRectF(3, 3, 10, 10))


def _diamond(p: QPainter, colour: QColor) -> None:
    p.drawPolygon(QPolygonF([QPointF(8, 1.5), QPointF(14.5, 8), QPointF(8, 14.5), QPointF(1.5, 8)]))


def _arrows(p: QPainter, colour: QColor) -> None:
    p.setPen(QPen(colour, 2.2))
    p.drawLine(QPointF(8, 2), QPointF(8, 14))
    p.drawLine(QPointF(2, 8), QPointF(14, 8))
    p.drawEllipse(QRectF(6, 6, 4, 4))


def _sun(p: QPainter, colour: QColor) -> None:
    p.drawEllipse(QRectF(4.5, 4.5, 7, 7))
    p.setPen(QPen(colour.darker(120), 1.4))
    for a, b in (((8, 0.5), (8, 3)), ((8, 13), (8, 15.5)), ((0.5, 8), (3, 8)), ((13, 8), (15.5, 8))):
        p.drawLine(QPointF(*a), QPointF(*b))


def _camera(p: QPainter, colour: QColor) -> None:
    p.drawRoundedRect(QRectF(1.5, 4.5, 13, 9), 2, 2)
    p.setBrush(QBrush(QColor("white")))
    p.drawEllipse(QRectF(5.5, 6.5, 5, 5))


def _checker(p: QPainter, colour: QColor) -> None:
    p.drawRect(QRectF(1.5, 1.5, 13, 13))
    p.setBrush(QBrush(colour.lighter(160)))
    p.setPen(Qt.PenStyle.NoPen)
    p.drawRect(QRectF(2, 2, 6, 6))
    p.drawRect(QRectF(8, 8, 6, 6))


def _link(p: QPainter, colour: QColor) -> None:
    p.setPen(QPen(colour, 2.2))
    p.drawLine(QPointF(2.5, 13.5), QPointF(12.5, 3.5))
    p.setBrush(QBrush(colour))
    p.drawPolygon(QPolygonF([QPointF(14.5, 1.5), QPointF(14.5, 8), QPointF(8, 1.5)]))


def _letter(p: QPainter, colour: QColor) -> None:
    p.setPen(QPen(colour, 2.2))
    p.drawLine(QPointF(3, 3), QPointF(13, 3))
    p.drawLine(QPointF(8, 3), QPointF(8, 14))


def _question(p: QPainter, colour: QColor) -> None:
    p.setBrush(Qt.BrushStyle.NoBrush)
    p.setPen(QPen(colour.darker(120), 2))
    p.drawArc(QRectF(4, 1.5, 8, 7), 180 * 16, -270 * 16)
    p.drawLine(QPointF(8, 8.5), QPointF(8, 11))
    p.drawPoint(QPointF(8, 14))


def _square(p: QPainter, colour: QColor) -> None:
    p.drawRect(QRectF(3, 3, 10, 10))


_GLYPHS = {
    "group": _folder, "group-state": _square, "geometry": _triangle, "attribute": _dot, "style": _diamond, "transform": _arrows,
    "light": _sun, "camera": _camera, "shader": _checker, "texture": _checker, "reference": _link,
    "string": _letter, "element": _letter, "unknown": _question,
}

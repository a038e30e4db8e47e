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


# -- toolbar glyphs -----------------------------------------------------------------------------------
# Why painted: the toolbar must fit a 1280 px window, which text buttons do not (issue 12); painting keeps
# the package free of image files.  Each action's objectName picks a glyph; unknown names get a lettered tile.

ACTION_SIZE = 20
_action_cache: dict[str, QIcon] = {}


def action_icon(name: str, text: str = "") -> QIcon:
    """The toolbar glyph for the action named ``name`` (its objectName); a lettered tile when none is drawn."""
    key = name or text
    icon = _action_cache.get(key)
    if icon is None:
        pixmap = QPixmap(ACTION_SIZE, ACTION_SIZE)
        pixmap.fill(Qt.GlobalColor.transparent)
        p = QPainter(pixmap)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.setPen(QPen(QColor("#2b3a4a"), 1.6))
        p.setBrush(Qt.BrushStyle.NoBrush)
        painter = _ACTION_GLYPHS.get(name)
        if painter is None:
            _tile(p, _initials(text or name))
        else:
            painter(p)
        p.end()
        icon = _action_cache[key] = QIcon(pixmap)
    return icon


def _initials(text: str) -> str:
    words = [w for w in text.replace("&", "").replace("view_", "").replace("_", " ").split() if w]
    return "".join(w[0].upper() for w in words[:2]) or "?"


def _tile(p: QPainter, letters: str) -> None:
    p.setBrush(QBrush(QColor("#dfe6ee")))
    p.drawRoundedRect(QRectF(1.5, 1.5, 17, 17), 3, 3)
    font = p.font()
    font.setPixelSize(9 if len(letters) > 1 else 12)
    font.setBold(True)
    p.setFont(font)
    p.drawText(QRectF(0, 0, ACTION_SIZE, ACTION_SIZE), Qt.AlignmentFlag.AlignCenter, letters)


def _frame(p: QPainter) -> None:
    for x, y, dx, dy in ((2, 2, 1, 1), (18, 2, -1, 1), (2, 18, 1, -1), (18, 18, -1, -1)):
        p.drawLine(QPointF(x, y), QPointF(x + 5 * dx, y))
        p.drawLine(QPointF(x, y), QPointF(x, y + 5 * dy))


def _fit_all(p: QPainter) -> None:
    _frame(p)
    p.setBrush(QBrush(QColor("#3f86d6")))
    p.drawRect(QRectF(6, 6, 8, 8))


def _fit_selection(p: QPainter) -> None:
    _frame(p)
    p.setBrush(QBrush(QColor("#e0a020")))
    p.drawEllipse(QRectF(6, 6, 8, 8))


def _cube_face(face: str):
    """A cube in oblique view with one face (front/back/left/right/top/bottom/iso) filled."""
    front = [QPointF(3, 7), QPointF(13, 7), QPointF(13, 17), QPointF(3, 17)]
    top = [QPointF(3, 7), QPointF(7, 3), QPointF(17, 3), QPointF(13, 7)]
    side = [QPointF(13, 7), QPointF(17, 3), QPointF(17, 13), QPointF(13, 17)]
    filled = {"front": [front], "back": [front], "top": [top], "bottom": [top], "right": [side], "left": [side],
              "iso": [front, top, side]}[face]

    def paint(p: QPainter) -> None:
        for poly in (front, top, side):
            p.setBrush(QBrush(QColor("#3f86d6") if poly in filled else QColor("#f4f6f8")))
            if face in ("back", "bottom", "left") and poly in filled:
                p.setBrush(QBrush(QColor("#3f86d6"), Qt.BrushStyle.Dense4Pattern))
            p.drawPolygon(QPolygonF(poly))
    return paint


def _ortho(p: QPainter) -> None:
    p.drawLine(QPointF(2, 6), QPointF(18, 6))
    p.drawLine(QPointF(2, 14), QPointF(18, 14))
    p.drawRect(QRectF(6, 3, 8, 14))


def _zoom(sign: str):
    def paint(p: QPainter) -> None:
        p.drawEllipse(QRectF(2, 2, 11, 11))
        p.setPen(QPen(QColor("#2b3a4a"), 2.4))
        p.drawLine(QPointF(11.5, 11.5), QPointF(18, 18))
        p.setPen(QPen(QColor("#2b3a4a"), 1.6))
        p.drawLine(QPointF(5, 7.5), QPointF(10, 7.5))
        if sign == "+":
            p.drawLine(QPointF(7.5, 5), QPointF(7.5, 10))
    return paint


def _camera_glyph(number: str = ""):
    def paint(p: QPainter) -> None:
        p.setBrush(QBrush(QColor("#7d8591")))
        p.drawRoundedRect(QRectF(1.5, 6, 13, 10), 2, 2)
        p.drawPolygon(QPolygonF([QPointF(14.5, 11), QPointF(18.5, 7), QPointF(18.5, 15)]))
        if number:
            p.setPen(QPen(QColor("white")))
            font = p.font()
            font.setPixelSize(9)
            font.setBold(True)
            p.setFont(font)
            p.drawText(QRectF(1.5, 6, 13, 10), Qt.AlignmentFlag.AlignCenter, number)
    return paint


def _fill(p: QPainter) -> None:
    p.setBrush(QBrush(QColor("#3f86d6")))
    p.drawPolygon(QPolygonF([QPointF(10, 2), QPointF(18, 17), QPointF(2, 17)]))
    p.setBrush(Qt.BrushStyle.NoBrush)
    p.setPen(QPen(QColor("white"), 1.0))
    p.drawLine(QPointF(10, 2), QPointF(10, 17))


def _headlight(p: QPainter) -> None:
    p.setBrush(QBrush(QColor("#e0c020")))
    p.drawEllipse(QRectF(2, 5, 10, 10))
    for y in (5, 10, 15):
        p.drawLine(QPointF(13, 10), QPointF(18.5, y))


def _axes(p: QPainter) -> None:
    origin = QPointF(5, 15)
    for colour, end in (("#d03030", QPointF(18, 15)), ("#30a030", QPointF(5, 2)), ("#3060d0", QPointF(14, 8))):
        p.setPen(QPen(QColor(colour), 2.0))
        p.drawLine(origin, end)


def _box_select(p: QPainter) -> None:
    p.setPen(QPen(QColor("#2b3a4a"), 1.4, Qt.PenStyle.DashLine))
    p.drawRect(QRectF(2, 2, 13, 13))
    p.setPen(QPen(QColor("#2b3a4a"), 1.6))
    p.setBrush(QBrush(QColor("white")))
    p.drawPolygon(QPolygonF([QPointF(11, 11), QPointF(18, 14), QPointF(15, 15), QPointF(14, 18)]))


_ACTION_GLYPHS = {
    "view_fit_all": _fit_all, "view_fit_selection": _fit_selection,
    **{f"view_{face}": _cube_face(face) for face in ("front", "back", "left", "right", "top", "bottom", "iso")},
    "view_orthographic": _ortho, "view_zoom_in": _zoom("+"), "view_zoom_out": _zoom("-"),
    "view_cameras": _camera_glyph(), "view_file_camera": _camera_glyph("0"), "view_fill": _fill,
    "view_headlight": _headlight, "view_axes": _axes, "view_box_select": _box_select,
}


def decorate_toolbar(toolbar) -> None:
    """Icons on every action of ``toolbar``, its text and shortcut in the tooltip, and icon-only buttons.

    Called again after other parts add actions (it only fills what is missing), so actions added later
    by other tools get the same treatment."""
    from PySide6.QtGui import QKeySequence

    toolbar.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonIconOnly)
    for action in toolbar.actions():
        if action.isSeparator() or action.property("threedmf_decorated"):
            continue
        if action.icon().isNull() and not _is_widget_action(toolbar, action):
            action.setIcon(action_icon(action.objectName(), action.text()))
        text = action.text().replace("&", "")
        keys = [k.toString(QKeySequence.SequenceFormat.NativeText) for k in action.shortcuts() if not k.isEmpty()]
        tip = action.toolTip() if action.toolTip() and action.toolTip() != action.text().replace("&", "") else ""
        head = f"{text} ({', '.join(keys)})" if keys else text
        action.setToolTip(f"{head}: {tip}" if tip and tip != text else head)
        action.setProperty("threedmf_decorated", True)


def _is_widget_action(toolbar, action) -> bool:
    from PySide6.QtWidgets import QWidgetAction

    return isinstance(action, QWidgetAction)

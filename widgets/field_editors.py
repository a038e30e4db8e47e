"""One editor widget per kind of catalogue field, chosen by a single table (no per-object code).

A field's *kind* follows from its catalogue declaration alone (primitive,
count, enum table): :func:`kind_of`.  :data:`EDITORS` maps each kind to an
editor class.  Editors never touch the document: they show a value
(:meth:`FieldEditor.set_value`, silently) and report what the user changed as
an :class:`Edit` through the ``edited`` signal.  An Edit is a *change*, not a
value (component 1 becomes 0.5, bit 4 is set), so the panel can apply it to
several selected objects and each keeps its other components.

Continuous gestures (spin-box arrows, wheel, colour-dialog previews) keep the
same :attr:`FieldEditor.control_id` until the gesture ends (Enter, focus out,
dialog closed), so the undo stack merges them into one step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (
    QCheckBox,
    QColorDialog,
    QComboBox,
    QDoubleSpinBox,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QSizePolicy,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)
from threedmf.model.catalogue import Field, ObjectType
from threedmf.model.primitives import ENUM_NAMES, FLAG_TABLES

from .array_table import COLOR_COLUMNS, PRIMITIVE_COLUMNS, ArrayTable, NumpyTableModel

FLOAT_DECIMALS = 6
FLOAT_LIMIT = 3.4e38
SAFE_INT = 2 ** 53  # doubles hold integers exactly up to here (64-bit fields beyond it are rare: file offsets)


# -- edits ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Edit:
    """What the user changed: the whole value, some components of a tuple, or some bits of a flag set."""

    value: Any = None  # the whole new value (components is None and mask is None)
    components: tuple[tuple[int, float], ...] | None = None  # (index, new value) pairs
    mask: int | None = None  # bits changed
    on: bool = False  # set (True) or clear (False) the mask's bits

    def apply(self, old: Any) -> Any:
        """The new value of a field that was ``old`` (each selected object has its own old value)."""
        if self.mask is not None:
            old = int(old or 0)
            return old | self.mask if self.on else old & ~self.mask
        if self.components is not None:
            out = list(old) if old is not None else [0.0] * (max(i for i, _ in self.components) + 1)
            for i, v in self.components:
                out[i] = v
            return tuple(out)
        return self.value


# -- base -----------------------------------------------------------------------------------

class FieldEditor(QWidget):
    """Shows one field's value and emits ``edited(Edit)`` when the user changes it."""

    edited = Signal(object)

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        super().__init__(parent)
        self.field = field
        self.otype = otype
        self.gesture = 0
        self.setObjectName(f"field:{field.name}")

    @property
    def control_id(self) -> str:
        """Stable id of the current gesture: edits with the same id merge into one undo step."""
        return f"prop:{self.field.name}#{self.gesture}"

    def end_gesture(self) -> None:
        self.gesture += 1

    def set_value(self, value: Any) -> None:
        raise NotImplementedError

    def _emit(self, edit: Edit) -> None:
        self.edited.emit(edit)


class FloatBox(QDoubleSpinBox):
    """A double spin box that shows 0.85, not 0.850000, and does not size itself to its ±3.4e38 range."""

    def textFromValue(self, value: float) -> str:
        text = f"{value:.{self.decimals()}f}"
        return text.rstrip("0").rstrip(".") if "." in text else text

    def sizeHint(self):
        hint = super().sizeHint()
        hint.setWidth(min(hint.width(), self.fontMetrics().horizontalAdvance("-0000.000000") + 28))
        return hint

    def minimumSizeHint(self):
        hint = super().minimumSizeHint()
        hint.setWidth(min(hint.width(), self.fontMetrics().horizontalAdvance("-00.00") + 24))
        return hint


def _int_range(field: Field) -> tuple[int, int]:
    info = np.iinfo(np.dtype(field.primitive.scalar))
    return max(int(info.min), -SAFE_INT), min(int(info.max), SAFE_INT)


def _number_box(kind: str, field: Field | None = None) -> QSpinBox | QDoubleSpinBox:
    """A spin box for one number; keyboard tracking off so typing commits on Enter, not per keystroke."""
    if kind == "int" and field is not None:
        lo, hi = _int_range(field)
        if -2 ** 31 <= lo and hi <= 2 ** 31 - 1:
            box = QSpinBox()
            box.setRange(lo, hi)
        else:  # Uns32 and 64-bit counts do not fit a QSpinBox (int32): a double spin box with no decimals
            box = FloatBox()
            box.setDecimals(0)
            box.setRange(lo, hi)
    else:
        box = FloatBox()
        box.setDecimals(FLOAT_DECIMALS)
        box.setRange(-FLOAT_LIMIT, FLOAT_LIMIT)
        box.setSingleStep(0.1)
    box.setKeyboardTracking(False)
    box.setAccelerated(True)
    box.setSizePolicy(QSizePolicy.Preferred, QSizePolicy.Fixed)  # may shrink to minimumSizeHint in a narrow panel
    return box


def _set_box(box, value) -> None:
    """Show a value without a signal, and without retyping a box that already shows it (keeps the cursor)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return
    if isinstance(box, QDoubleSpinBox):
        tol = 0.5 * 10 ** -box.decimals()
        if math.isfinite(v) and abs(box.value() - v) <= tol:
            return
    elif box.value() == v:
        return
    box.blockSignals(True)
    box.setValue(v if isinstance(box, QDoubleSpinBox) else int(v))
    box.blockSignals(False)


# -- scalar numbers ---------------------------------------------------------------------------

class NumberEditor(FieldEditor):
    """Integers (with their type's range) and floats."""

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        super().__init__(field, otype, parent)
        self.integer = field.primitive.scalar[0] in "ui"
        self.box = _number_box("int" if self.integer else "float", field)
        self.box.setObjectName(f"{field.name}:value")
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.box)
        self.box.valueChanged.connect(self._changed)
        self.box.editingFinished.connect(self.end_gesture)

    def _changed(self, v) -> None:
        self._emit(Edit(int(round(v)) if self.integer else float(v)))

    def set_value(self, value: Any) -> None:
        _set_box(self.box, value)


class VectorEditor(FieldEditor):
    """Points, vectors, uv parameters, quaternions, colours' channels, matrices: one spin box per component."""

    labels: ClassVar[dict[int, tuple[str, ...]]] = {
        2: ("x", "y"), 3: ("x", "y", "z"), 4: ("x", "y", "z", "w"), 6: ("u.x", "u.y", "v.x", "v.y", "w.x", "w.y")}
    columns_per_row = 0  # 0: all in one row

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        super().__init__(field, otype, parent)
        n = field.primitive.components
        self.integer = field.primitive.scalar[0] in "ui"
        names = self._labels(n)
        self.boxes: list[QDoubleSpinBox] = []
        grid = QGridLayout(self)
        grid.setContentsMargins(0, 0, 0, 0)
        grid.setHorizontalSpacing(4)
        per_row = self.columns_per_row or n
        for i in range(n):
            box = _number_box("int" if self.integer else "float", field)
            self._configure(box, i)
            box.setObjectName(f"{field.name}:{i}")
            box.setToolTip(names[i])
            box.valueChanged.connect(lambda v, i=i: self._emit(Edit(components=((i, self._number(v)),))))
            box.editingFinished.connect(self.end_gesture)
            r, c = divmod(i, per_row)
            if not self.columns_per_row:
                grid.addWidget(QLabel(names[i]), r, 2 * c)
                grid.addWidget(box, r, 2 * c + 1)
            else:
                grid.addWidget(box, r, c)
            self.boxes.append(box)

    def _labels(self, n: int) -> tuple[str, ...]:
        return self.labels.get(n, tuple(str(i) for i in range(n)))

    def _number(self, v: float) -> float | int:
        return int(round(v)) if self.integer else float(v)

    def _configure(self, box: QDoubleSpinBox, index: int) -> None:
        pass

    def set_value(self, value: Any) -> None:
        if value is None:
            return
        for box, v in zip(self.boxes, value):
            _set_box(box, v)


class MatrixEditor(VectorEditor):
    """3x3 and 4x4 matrices as a grid (row-major, as the file stores them)."""

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        self.columns_per_row = int(round(math.sqrt(field.primitive.components)))
        super().__init__(field, otype, parent)
        for box in self.boxes:
            box.setDecimals(4)
            box.setMinimumWidth(60)

    def _labels(self, n: int) -> tuple[str, ...]:
        k = self.columns_per_row
        return tuple(f"[{i // k}][{i % k}]" for i in range(n))


class ColorEditor(VectorEditor):
    """ColorRGB / ColorARGB channels (0..1) and a swatch button that opens a colour dialog.

    The dialog's ``currentColorChanged`` previews are pushed under one control id
    (one undo step); cancelling undoes them.
    """

    preview_cancelled = Signal()

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        super().__init__(field, otype, parent)
        self.alpha = field.primitive.components == 4
        self.swatch = QPushButton()
        self.swatch.setObjectName(f"{field.name}:swatch")
        self.swatch.setFixedWidth(36)
        self.swatch.setToolTip("Choose a colour")
        self.swatch.clicked.connect(self.open_color_dialog)
        self.layout().addWidget(self.swatch, 0, 2 * len(self.boxes))
        self._value: tuple = (1.0,) * len(self.boxes)
        self.dialog: QColorDialog | None = None

    def _labels(self, n: int) -> tuple[str, ...]:
        return COLOR_COLUMNS[n]

    def _configure(self, box: QDoubleSpinBox, index: int) -> None:
        box.setRange(0.0, 1.0)
        box.setSingleStep(0.05)
        box.setDecimals(4)
        # room for "0.1234" whole: FloatBox's minimum (for ±3.4e38 ranges) would let a narrow dock clip it
        box.setMinimumWidth(box.fontMetrics().horizontalAdvance("0.0000") + 28)

    def set_value(self, value: Any) -> None:
        super().set_value(value)
        if value is not None:
            self._value = tuple(float(v) for v in value)
            self.swatch.setStyleSheet(f"background-color: {self.qcolor().name()};")

    def qcolor(self) -> QColor:
        v = [min(max(c, 0.0), 1.0) for c in self._value]
        return QColor.fromRgbF(v[1], v[2], v[3], v[0]) if self.alpha else QColor.fromRgbF(v[0], v[1], v[2])

    def apply_color(self, color: QColor) -> None:
        """Set the channels from a QColor (what the dialog's previews do)."""
        rgb = (color.redF(), color.greenF(), color.blueF())
        values = ((color.alphaF(),) + rgb) if self.alpha else rgb
        self._emit(Edit(components=tuple(enumerate(float(v) for v in values))))

    def color_dialog(self) -> QColorDialog:
        """A colour dialog wired to preview into the document (not shown: tests drive it directly)."""
        self.end_gesture()
        dialog = QColorDialog(self.qcolor(), self)
        dialog.setObjectName("colorDialog")
        dialog.setOption(QColorDialog.ShowAlphaChannel, self.alpha)
        dialog.setOption(QColorDialog.DontUseNativeDialog, True)
        dialog.currentColorChanged.connect(self.apply_color)
        dialog.accepted.connect(lambda: (self.apply_color(dialog.currentColor()), self.end_gesture()))
        dialog.rejected.connect(lambda: (self.preview_cancelled.emit(), self.end_gesture()))
        self.dialog = dialog
        return dialog

    def open_color_dialog(self) -> None:  # pragma: no cover - thin wrapper around a dialog
        self.color_dialog().open()


# -- choices ------------------------------------------------------------------------------------

class BoolEditor(FieldEditor):
    """Boolean and Switch fields."""

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        super().__init__(field, otype, parent)
        names = ENUM_NAMES.get(field.enum or "Boolean", {1: "True"})
        self.check = QCheckBox(names.get(1, "True"))
        self.check.setObjectName(f"{field.name}:check")
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.check)
        self.check.toggled.connect(lambda on: (self._emit(Edit(1 if on else 0)), self.end_gesture()))

    def set_value(self, value: Any) -> None:
        self.check.blockSignals(True)
        self.check.setChecked(bool(value))
        self.check.blockSignals(False)


class EnumEditor(FieldEditor):
    """An enumeration as a combo box of its keywords (an unknown stored value stays listed as a number)."""

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        super().__init__(field, otype, parent)
        self.combo = QComboBox()
        self.combo.setObjectName(f"{field.name}:combo")
        for value, name in sorted(ENUM_NAMES[field.enum].items()):
            self.combo.addItem(name, value)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.combo)
        self.combo.activated.connect(self._chosen)

    def _chosen(self, index: int) -> None:
        self._emit(Edit(int(self.combo.itemData(index))))
        self.end_gesture()

    def set_value(self, value: Any) -> None:
        value = int(value or 0)
        i = self.combo.findData(value)
        if i < 0:
            self.combo.addItem(f"{value} (unknown)", value)
            i = self.combo.count() - 1
        self.combo.blockSignals(True)
        self.combo.setCurrentIndex(i)
        self.combo.blockSignals(False)


class FlagsEditor(FieldEditor):
    """A bit set as one check box per single-bit keyword; a toggle changes only that bit."""

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        super().__init__(field, otype, parent)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        self.checks: dict[int, QCheckBox] = {}
        for bit, name in sorted(ENUM_NAMES[field.enum].items()):
            if bit == 0 or bit & (bit - 1):
                continue
            check = QCheckBox(name)
            check.setObjectName(f"{field.name}:{name}")
            check.toggled.connect(lambda on, bit=bit: (self._emit(Edit(mask=bit, on=on)), self.end_gesture()))
            layout.addWidget(check)
            self.checks[bit] = check
        self.extra = QLabel()
        layout.addWidget(self.extra)
        layout.addStretch(1)

    def set_value(self, value: Any) -> None:
        value = int(value or 0)
        known = 0
        for bit, check in self.checks.items():
            known |= bit
            check.blockSignals(True)
            check.setChecked(bool(value & bit))
            check.blockSignals(False)
        rest = value & ~known
        self.extra.setText(f"+ 0x{rest:X}" if rest else "")


# -- text and bytes -----------------------------------------------------------------------------

class StringEditor(FieldEditor):
    """A String field (bytes in the model; shown as Latin-1 so every byte survives an edit)."""

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        super().__init__(field, otype, parent)
        self.line = QLineEdit()
        self.line.setObjectName(f"{field.name}:text")
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.line)
        self._bytes = True
        self._shown: Any = b""
        self.line.editingFinished.connect(self._commit)

    def _commit(self) -> None:
        text = self.line.text()
        value = text.encode("latin-1", "replace") if self._bytes else text
        if value != self._shown:
            self._emit(Edit(value))
        self.end_gesture()

    def set_value(self, value: Any) -> None:
        self._bytes = not isinstance(value, str)
        self._shown = value
        text = value.decode("latin-1") if isinstance(value, (bytes, bytearray)) else str(value or "")
        if self.line.text() != text:
            self.line.setText(text)


class RawEditor(FieldEditor):
    """Raw data: its size, and buttons whose requests the panel turns into file dialogs."""

    import_requested = Signal(str)
    export_requested = Signal(str)

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        super().__init__(field, otype, parent)
        self.size = QLabel()
        self.size.setObjectName(f"{field.name}:size")
        imp = QPushButton("Import…")
        imp.setObjectName(f"{field.name}:import")
        exp = QPushButton("Export…")
        exp.setObjectName(f"{field.name}:export")
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.size, 1)
        layout.addWidget(imp)
        layout.addWidget(exp)
        imp.clicked.connect(lambda: self.import_requested.emit(field.name))
        exp.clicked.connect(lambda: self.export_requested.emit(field.name))

    def set_value(self, value: Any) -> None:
        n = len(value) if value is not None else 0
        self.size.setText(f"{n:,} bytes")


class ReadOnlyEditor(FieldEditor):
    """Counts that follow from an array (editing them alone would corrupt the object) and undeclared fields."""

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        super().__init__(field, otype, parent)
        self.label = QLabel()
        self.label.setObjectName(f"{field.name}:readonly")
        self.label.setTextInteractionFlags(Qt.TextSelectableByMouse)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.label)

    def set_value(self, value: Any) -> None:
        self.label.setText(str(value) if not isinstance(value, np.ndarray) else f"array {value.shape}")


class ArrayEditor(FieldEditor):
    """A bulk array in a lazy table; a cell edit is reported through ``row_edited(field, row, new_row)``."""

    row_edited = Signal(str, int, object)

    def __init__(self, field: Field, otype: ObjectType | None = None, parent: QWidget | None = None):
        super().__init__(field, otype, parent)
        self.count = QLabel()
        self.count.setObjectName(f"{field.name}:rows")
        columns = PRIMITIVE_COLUMNS.get(field.type)
        self.model = NumpyTableModel(np.zeros((0, max(field.primitive.components, 1))), columns, self._row_edit, self)
        self.table = ArrayTable(self.model)
        self.table.setObjectName(f"{field.name}:table")
        self.table.setMinimumWidth(120)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.count)
        layout.addWidget(self.table)

    def _row_edit(self, row: int, values: np.ndarray) -> bool:
        self.row_edited.emit(self.field.name, row, values)
        self.end_gesture()
        return True

    def set_value(self, value: Any) -> None:
        if value is None:
            return
        rows_before = self.model.rowCount()
        self.model.set_array(value)
        if self.model.rowCount() != rows_before or not self.table.minimumHeight():
            self.table.fit_rows()
        self.count.setText(f"{len(value):,} rows")

    def select_row(self, row: int) -> None:
        self.table.select_row(row)


# -- the table ------------------------------------------------------------------------------------

EDITORS: dict[str, type[FieldEditor]] = {
    "int": NumberEditor,
    "float": NumberEditor,
    "vector": VectorEditor,
    "matrix": MatrixEditor,
    "color": ColorEditor,
    "bool": BoolEditor,
    "enum": EnumEditor,
    "flags": FlagsEditor,
    "string": StringEditor,
    "raw": RawEditor,
    "array": ArrayEditor,
    "readonly": ReadOnlyEditor,
}


def kind_of(field: Field, otype: ObjectType | None = None) -> str:
    """The editor kind of a catalogue field, from its declaration only."""
    prim = field.primitive
    if field.is_array:
        return "raw" if prim.scalar == "raw" else "array"
    if otype is not None and field.name in otype.derived:
        return "readonly"  # a count of an array field
    if prim.semantic in ("bool", "switch"):
        return "bool"
    if prim.semantic == "flags" or field.enum in FLAG_TABLES:
        return "flags" if field.enum else "int"
    if field.enum:
        return "enum"
    if prim.semantic in ("color", "matrix", "string", "raw"):
        return prim.semantic
    if prim.scalar in ("ragged", "attrvalues", "index", "tmedges"):
        return "readonly"
    if prim.components > 1:
        return "vector"
    return "float" if prim.scalar.startswith("f") else "int"


def make_editor(field: Field, otype: ObjectType | None = None, parent: QWidget | None = None) -> FieldEditor:
    return EDITORS[kind_of(field, otype)](field, otype, parent)

"""The property panel: the selected object's fields, generated from the catalogue.

Every editor comes from :mod:`field_editors`' kind table, so a new object type
in the catalogue gets a panel with no code here.  The panel keeps no model
state: it shows ``session.doc``, turns each edit into a model command pushed
through ``session.push`` (so it is undoable and every view hears of it), and
re-reads the document on ``changed``.  Edits apply to every selected object of
the current object's type, one component at a time (each object keeps its
other components).

Sections: header (type, path, label), fields, bulk arrays (lazy tables),
image (textures and pixmap markers) and, for geometry, the effective surface
attributes with where each comes from and one-click override / revert.
Dialog-driven actions have a method that takes the answer
(:meth:`replace_texture_from`, :meth:`import_raw`, ...) and a thin dialog wrapper.
"""
from __future__ import annotations

import os
from typing import Any

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QFileDialog,
    QFormLayout,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QScrollArea,
    QVBoxLayout,
    QWidget,
)
from threedmf.model import effective
from threedmf.model.catalogue import Field
from threedmf.model.commands import (
    Batch,
    SetArrayElements,
    SetField,
    SetFields,
    replace_texture,
)
from threedmf.model.node import Node, Ref
from threedmf.model.paths import format_path
from threedmf.model.pick import part_attribute_set
from threedmf.model.scene.pixels import TEXTURE_TYPES, decode_image, encode_image

from .field_editors import (
    ArrayEditor,
    ColorEditor,
    Edit,
    FieldEditor,
    RawEditor,
    ReadOnlyEditor,
    make_editor,
)
from .session_api import SessionAPI
from .texture_view import IMAGE_TYPES, TextureView, load_rgba, rgba_to_qimage

Path = tuple[str, ...]


class FittedTextureView(TextureView):
    """The texture preview scaled to fit the panel's width, never cropped (issue 12: textures unclipped).

    A QLabel draws its pixmap at its own size and crops it when the dock is narrower; here the label may
    shrink (Ignored width) and the pixmap is rescaled from the full image on every resize."""

    MAX_SIDE = 512

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        from PySide6.QtWidgets import QSizePolicy

        self.image_label.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)

    def show_node(self, node: Node) -> None:
        super().show_node(node)
        self._fit()

    def resizeEvent(self, event) -> None:  # noqa: N802 - Qt's name
        super().resizeEvent(event)
        self._fit()

    def _fit(self) -> None:
        if self.image is None or self.image.isNull():
            return
        from PySide6.QtCore import QSize
        from PySide6.QtGui import QPixmap

        room = max(self.image_label.contentsRect().width(), 32)
        side = min(room, self.MAX_SIDE)
        w, h = self.image.width(), self.image.height()
        scale = min(side / w, side / h) if max(w, h) > side else max(1.0, min(64 / max(w, h), side / max(w, h)))
        size = QSize(max(1, round(w * scale)), max(1, round(h * scale)))
        mode = Qt.TransformationMode.SmoothTransformation if scale < 1 else Qt.TransformationMode.FastTransformation
        pix = QPixmap.fromImage(self.image).scaled(size, Qt.AspectRatioMode.KeepAspectRatio, mode)
        self.image_label.setPixmap(pix)
        self.image_label.setMinimumHeight(pix.height())
#: Which array holds a picked part: by primitive type, or by Ragged record spec.
PART_ARRAYS = {"vertex": ("Point3D", "RationalPoint4D", "RationalPoint3D"), "face": ("TriangleIndices", "MeshFaces", "Uns32x4"),
               "edge": ("TriMeshEdges", "IndexPair")}


def _deref(node: Node | None) -> Node | None:
    return node.target if isinstance(node, Ref) and node.target is not None else node


class PropertyPanel(QWidget):
    texture_workbench_requested = Signal(object)  # the shown texture's path: open it in the Texture dock

    def __init__(self, session: SessionAPI, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("propertyPanel")
        self.session = session
        self.path: Path | None = None
        self.targets: list[Path] = []
        self.editors: dict[str, FieldEditor] = {}
        self.texture: TextureView | None = None
        self.attribute_rows: dict[str, dict[str, QWidget]] = {}
        self._node: Node | None = None
        self._field_names: list[str] = []
        self._shown_image = None
        self._last_push: tuple[str, int] | None = None  # (control id, undo index) of the latest edit
        self._effective: dict[str, effective.EffectiveAttribute] = {}

        self.scroll = QScrollArea()
        self.scroll.setWidgetResizable(True)
        self.status = QLabel()
        self.status.setObjectName("propertyStatus")
        self.status.setWordWrap(True)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.scroll, 1)
        layout.addWidget(self._make_picked_row())
        layout.addWidget(self.status)
        self.body: QWidget | None = None

        session.changed.connect(self._on_changed)
        session.selection_changed.connect(lambda added, removed: self.rebuild())
        session.replaced.connect(self.rebuild)
        session.part_changed.connect(self._on_part)
        self.rebuild()

    # -- what is shown --------------------------------------------------------------------------
    def node(self) -> Node | None:
        """The object shown (a reference's target)."""
        return _deref(self.session.node_or_none(self.path)) if self.path is not None else None

    def _targets(self) -> list[Path]:
        """The selected paths an edit applies to: the current one and every other of its type."""
        current = self.node()
        out = []
        for p in self.session.selection.paths:
            n = _deref(self.session.node_or_none(p))
            if n is not None and current is not None and n.type is current.type and n.type_name == current.type_name:
                out.append(p)
        if self.path in out:
            out.remove(self.path)
        return [self.path] + out

    def rebuild(self) -> None:
        """Make the editors for the current selection afresh."""
        self.path = self.session.selection.current
        node = self.node()
        self._node = node
        self.editors = {}
        self.texture = None
        self.attribute_rows = {}
        self._effective = {}
        self._shown_image = None
        self.status.clear()
        body = QWidget()
        body.setObjectName("propertyBody")
        layout = QVBoxLayout(body)
        self.body = body
        if node is None:
            self.targets = []
            self._field_names = []
            empty = QLabel("Nothing selected" if self.path is None else "The selected object no longer exists")
            empty.setObjectName("propertyEmpty")
            layout.addWidget(empty)
            layout.addStretch(1)
            self._install(body)
            return
        self.targets = self._targets()
        self._field_names = list(node.fields)
        layout.addWidget(self._header(node))
        if node.fields:
            layout.addWidget(self._fields_section(node))
        elif node.raw is not None:
            note = QLabel(f"Kept verbatim: {len(node.raw):,} bytes")
            note.setObjectName("propertyRaw")
            layout.addWidget(note)
        if node.type_name in IMAGE_TYPES:
            layout.addWidget(self._image_section(node))
        if effective.can_override(self.session.doc, self.path):
            layout.addWidget(self._attributes_section())
        layout.addStretch(1)
        self._install(body)
        self._refresh_values(node)

    def _install(self, body: QWidget) -> None:
        """Show a new body; the old one is deleted later (an editor of it may be emitting the signal that led here)."""
        old = self.scroll.takeWidget()
        if old is not None:
            old.hide()
            old.deleteLater()
        self.scroll.setWidget(body)

    # -- header -------------------------------------------------------------------------------------
    def _header(self, node: Node) -> QWidget:
        box = QWidget()
        grid = QVBoxLayout(box)
        grid.setContentsMargins(0, 0, 0, 0)
        shown = self.session.node_or_none(self.path)
        kind = node.type_name if not isinstance(shown, Ref) else f"Reference → {node.type_name}"
        title = QLabel(f"<b>{kind}</b>")
        title.setObjectName("propertyType")
        where = QLabel(self.session.doc.describe_path(self.path))
        where.setObjectName("propertyPath")
        where.setTextInteractionFlags(Qt.TextSelectableByMouse)
        grid.addWidget(title)
        grid.addWidget(where)
        if node.label or (shown is not None and shown.label):
            label = QLabel(f"label: {node.label or shown.label}")
            label.setObjectName("propertyLabel")
            grid.addWidget(label)
        if len(self.session.selection) > 1:
            others = len(self.session.selection) - len(self.targets)
            text = f"{len(self.targets)} {node.type_name} objects selected: edits apply to all of them"
            if others:
                text += f" ({others} other object{'s' if others > 1 else ''} unchanged)"
            multi = QLabel(text)
            multi.setObjectName("propertyTargets")
            multi.setWordWrap(True)
            grid.addWidget(multi)
        return box

    # -- fields -------------------------------------------------------------------------------------
    def _fields_section(self, node: Node) -> QWidget:
        group = QGroupBox("Fields")
        group.setObjectName("fieldsSection")
        form = QFormLayout(group)
        form.setFieldGrowthPolicy(QFormLayout.AllNonFixedFieldsGrow)
        declared = dict(node.type.all_fields) if node.type is not None else {}
        layout = node.type.layout(node.layout) if node.type is not None and node.layout else None
        if layout is not None:  # the object's own layout decides a field's type (SubdivisionStyle c1: Uns32 or Float32)
            declared.update({f.name: f for f in layout.fields})
        for name in node.fields:
            spec = declared.get(name)
            editor = make_editor(spec, node.type, group) if spec is not None else ReadOnlyEditor(Field(name, "String"), None, group)
            editor.edited.connect(lambda edit, e=editor: self._on_edit(e, edit))
            if isinstance(editor, ArrayEditor):
                editor.row_edited.connect(self._on_row_edit)
                form.addRow(QLabel(name), editor)
            else:
                form.addRow(name, editor)
            if isinstance(editor, RawEditor):
                editor.import_requested.connect(self.import_raw_dialog)
                editor.export_requested.connect(self.export_raw_dialog)
            if isinstance(editor, ColorEditor):
                editor.preview_cancelled.connect(lambda e=editor: self._cancel_preview(e))
            self.editors[name] = editor
        return group

    def _refresh_values(self, node: Node) -> None:
        for name, editor in self.editors.items():
            editor.set_value(node.fields.get(name))
        if self.texture is not None and node.fields.get("image") is not self._shown_image:
            self._shown_image = node.fields.get("image")
            self.texture.show_node(node)

    # -- editing ------------------------------------------------------------------------------------
    def _on_edit(self, editor: FieldEditor, edit: Edit) -> None:
        name = editor.field.name
        commands = []
        for p in self.targets:
            target = _deref(self.session.node_or_none(p))
            if target is None:
                continue
            commands.append(SetField(p, name, edit.apply(target.fields.get(name)), control=editor.control_id))
        if not commands:
            return
        command = commands[0] if len(commands) == 1 else Batch(commands, text=f"Set {name} on {len(commands)} objects")
        self._push(command, editor.control_id)

    def _on_row_edit(self, name: str, row: int, values: np.ndarray) -> None:
        editor = self.editors[name]
        self._push(SetArrayElements(self.path, name, row, values, control=f"table:{name}#{editor.gesture}"))

    def _push(self, command, control: str | None = None) -> bool:
        ok = self.session.push(command)
        if ok:
            self.status.clear()
            self._last_push = (control, self.session.history.index) if control else None
        return ok

    def _cancel_preview(self, editor: ColorEditor) -> None:
        """A cancelled colour dialog: undo its previews (they are one merged step on top of the stack)."""
        last = self._last_push
        if last is not None and last[0] == editor.control_id and self.session.history.index == last[1]:
            self.session.undo()
            self._last_push = None

    def _on_changed(self, change) -> None:
        if self.path is None:
            return
        node = self.node()
        if node is None or node is not self._node or list(node.fields) != self._field_names:
            self.rebuild()
            return
        self._refresh_values(node)
        if self.attribute_rows and self._attributes_may_change(change, node):
            self._refresh_attributes()

    def _attributes_may_change(self, change, node: Node) -> bool:
        """Field edits of the shown geometry itself cannot change its attributes; anything else may."""
        if change.structure:
            return True
        return any(p not in self.targets for p in change.fields)

    def _make_picked_row(self) -> QWidget:
        """A line naming the picked face, edge or vertex, with a button to its attribute set in a set list."""
        row = QWidget()
        row.setObjectName("pickedPart")
        line = QHBoxLayout(row)
        line.setContentsMargins(4, 0, 4, 0)
        self.picked_label = QLabel()
        self.picked_label.setObjectName("pickedPartLabel")
        self.picked_set_button = QPushButton("Select its attribute set")
        self.picked_set_button.setObjectName("pickedAttributeSet")
        self.picked_set_button.clicked.connect(self.select_picked_attribute_set)
        line.addWidget(self.picked_label, 1)
        line.addWidget(self.picked_set_button)
        self.picked_set: Path | None = None
        row.hide()
        self._picked_row = row
        return row

    def _on_part(self, part) -> None:
        """A picked vertex / face / edge of the shown object: its row in the matching array, its attribute set."""
        self._picked_row.hide()
        self.picked_set = None
        if part is None or self.path is None or tuple(part.path) != self.path:
            return
        self.picked_set = part_attribute_set(self.node(), self.path, part.kind, part.index)
        text = f"Picked {part.kind} {part.index}"
        if self.picked_set is not None:
            text += f": its attribute set is {format_path(self.picked_set)}"
        self.picked_label.setText(text)
        self.picked_set_button.setVisible(self.picked_set is not None)
        self._picked_row.show()
        wanted = PART_ARRAYS.get(part.kind, ())
        for name, editor in self.editors.items():
            f = editor.field
            if isinstance(editor, ArrayEditor) and (f.type in wanted or f.ragged in wanted):
                self.select_row(name, part.index)
                return

    def select_picked_attribute_set(self) -> None:
        """Show the picked face's or vertex's own attribute set (from the geometry's set list)."""
        if self.picked_set is not None:
            self.session.select([self.picked_set])

    def select_row(self, field_name: str, row: int) -> None:
        """Select and scroll to one row of an array field's table (a picked vertex, face or edge)."""
        editor = self.editors.get(field_name)
        if not isinstance(editor, ArrayEditor):
            raise KeyError(f"{field_name!r} is not an array field of the shown object")
        editor.select_row(row)
        self.scroll.ensureWidgetVisible(editor)

    # -- images -------------------------------------------------------------------------------------
    def _image_section(self, node: Node) -> QWidget:
        group = QGroupBox("Image")
        group.setObjectName("imageSection")
        layout = QVBoxLayout(group)
        self.texture = FittedTextureView(group)
        self.texture.replace_requested.connect(self.replace_texture_dialog)
        self.texture.export_requested.connect(self.export_texture_dialog)
        self.texture.workbench_requested.connect(lambda: self.texture_workbench_requested.emit(self.path))
        layout.addWidget(self.texture)
        return group

    def replace_texture_from(self, path: str) -> bool:
        """Replace the shown texture's (or pixmap marker's) image with a PNG/JPEG file, as one undo step."""
        rgba = load_rgba(path)
        node = self.node()
        if node is None or node.type_name not in IMAGE_TYPES:
            raise ValueError("the shown object has no image")
        if node.type_name in TEXTURE_TYPES:
            command = replace_texture(self.path, rgba)
        else:
            command = SetFields(self.path, encode_image(rgba), text="Replace image")
        return self._push(command)

    def export_texture_to(self, path: str) -> None:
        """Save the shown image to a file (format from the extension)."""
        node = self.node()
        if node is None or node.type_name not in IMAGE_TYPES:
            raise ValueError("the shown object has no image")
        from PySide6.QtCore import QBuffer, QByteArray, QIODevice

        from threedmf.io.safe_write import safe_write

        encoded = QByteArray()
        buffer = QBuffer(encoded)
        buffer.open(QIODevice.OpenModeFlag.WriteOnly)
        kind = (os.path.splitext(path)[1].lstrip(".") or "png").upper()  # encoded in memory, written by the safe writer
        if not rgba_to_qimage(decode_image(node)).save(buffer, kind):
            raise ValueError(f"could not encode the image as {kind} for {path}")
        buffer.close()
        safe_write(path, bytes(encoded.data()))

    def replace_texture_dialog(self) -> None:  # pragma: no cover - thin dialog wrapper
        path, _ = QFileDialog.getOpenFileName(self, "Replace image", "", "Images (*.png *.jpg *.jpeg *.bmp *.gif)")
        if path:
            self._report(lambda: self.replace_texture_from(path))

    def export_texture_dialog(self) -> None:  # pragma: no cover - thin dialog wrapper
        path, _ = QFileDialog.getSaveFileName(self, "Export image", "texture.png", "Images (*.png *.jpg)")
        if path:
            self._report(lambda: self.export_texture_to(path))

    # -- raw data -----------------------------------------------------------------------------------
    def import_raw(self, field: str, path: str) -> bool:
        """Replace a raw-data field with a file's bytes; a count field that sizes it follows."""
        node = self.node()
        spec = node.type.all_fields.get(field) if node is not None and node.type is not None else None
        if spec is None or spec.primitive.scalar != "raw":
            raise ValueError(f"{field!r} is not a raw data field")
        with open(path, "rb") as fh:
            data = np.frombuffer(fh.read(), np.uint8).copy()
        values: dict[str, Any] = {field: data}
        if spec.count and spec.count.isidentifier() and spec.count in node.fields:
            values[spec.count] = len(data)
        elif spec.count:
            expected = spec.count_of(node.fields)
            if len(data) != expected:
                raise ValueError(f"{field} must be {expected:,} bytes ({spec.count}); the file has {len(data):,}")
        return self._push(SetFields(self.path, values, text=f"Import {field}"))

    def export_raw(self, field: str, path: str) -> None:
        node = self.node()
        value = node.fields.get(field) if node is not None else None
        if not isinstance(value, np.ndarray):
            raise ValueError(f"{field!r} is not raw data")
        from threedmf.io.safe_write import safe_write

        safe_write(path, np.ascontiguousarray(value, np.uint8).tobytes())  # checked, atomic, symlinks kept

    def import_raw_dialog(self, field: str) -> None:  # pragma: no cover - thin dialog wrapper
        path, _ = QFileDialog.getOpenFileName(self, f"Import {field}")
        if path:
            self._report(lambda: self.import_raw(field, path))

    def export_raw_dialog(self, field: str) -> None:  # pragma: no cover - thin dialog wrapper
        path, _ = QFileDialog.getSaveFileName(self, f"Export {field}", f"{field}.bin")
        if path:
            self._report(lambda: self.export_raw(field, path))

    def _report(self, action) -> None:
        try:
            action()
        except (OSError, ValueError) as exc:
            self.status.setText(str(exc))

    # -- attributes ---------------------------------------------------------------------------------
    def _attributes_section(self) -> QWidget:
        group = QGroupBox("Attributes")
        group.setObjectName("attributesSection")
        grid = QGridLayout(group)
        for row, name in enumerate(effective.SURFACE_ATTRIBUTES):
            title = QLabel(name)
            value = QLabel()
            value.setObjectName(f"value:{name}")
            source = QLabel()
            source.setObjectName(f"source:{name}")
            source.setWordWrap(True)
            button = QPushButton()
            button.setObjectName(f"attr:{name}")
            button.clicked.connect(lambda _=False, n=name: self._toggle_attribute(n))
            for col, w in enumerate((title, value, source, button)):
                grid.addWidget(w, row, col)
            self.attribute_rows[name] = {"value": value, "source": source, "button": button}
        grid.setColumnStretch(2, 1)
        self._refresh_attributes()
        return group

    def _refresh_attributes(self) -> None:
        doc = self.session.doc
        self._effective = {a.type_name: a for a in effective.effective_attributes(doc, self.path)}
        for name, widgets in self.attribute_rows.items():
            a = self._effective[name]
            widgets["value"].setText(_describe(a.value))
            if a.source == effective.HERE:
                text = "set here" + (" (in a shared set)" if a.shared else "")
            elif a.source == effective.INHERITED:
                where = doc.describe_path(a.set_path) if a.set_path else "?"
                text = f"inherited from {where}"
            else:
                text = "default"
            widgets["source"].setText(text)
            revert = a.source == effective.HERE and not a.shared
            button = widgets["button"]
            button.setText("Revert" if revert else "Override")
            button.setToolTip("Remove this object's own value" if revert else "Set the value shown on this object itself")
            button.setEnabled(revert or name != "TextureShader" or a.source_path is not None)

    def _toggle_attribute(self, name: str) -> None:
        a = self._effective.get(name)
        if a is not None and a.source == effective.HERE and not a.shared:
            self._report(lambda: self.revert_attribute(name))
        else:
            self._report(lambda: self.override_attribute(name))

    def effective_attributes(self) -> dict[str, effective.EffectiveAttribute]:
        return dict(self._effective) if self.attribute_rows else {}

    def override_attribute(self, name: str) -> bool:
        """Put the attribute, with its current effective value, into the object's own AttributeSet."""
        return self._push(effective.override(self.session.doc, self.path, name))

    def revert_attribute(self, name: str) -> bool:
        """Remove the object's own value, so it inherits again."""
        return self._push(effective.revert(self.session.doc, self.path, name))


def _describe(value: Any) -> str:
    if isinstance(value, Node):
        return value.type_name
    if isinstance(value, tuple):
        return " / ".join(_describe(v) for v in value) if value and isinstance(value[0], tuple) else \
            ", ".join(f"{float(v):.4g}" for v in value)
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)

"""Edits as command objects: the only way the editor changes a document.

Each command holds what it needs to undo itself (the old value, the removed
node and where it was) and reports the paths it touched as a :class:`Change`,
so views re-read just those objects.  Commands are pure Python and are done,
undone and merged by :class:`~threedmf.model.history.History` (scripts and
the editor alike; the editor's QUndoStack only mirrors it).  Consecutive edits of one field by one control
(a spin-box drag, colour-picker previews) merge into one step via
:meth:`Command.merge`.

Paths are taken when a command is made and stay valid because commands are
done and undone strictly in stack order.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, Iterable

import numpy as np

from . import derived
from . import paths as _paths
from . import rules
from .document import Document, Path
from .history import History  # noqa: F401 - the one undo history, public here as before
from .node import Node, Ref
from .paths import join_path, parse_path  # noqa: F401 - public here as before


class CommandError(ValueError):
    """The edit is not allowed (an illegal child, a path that does not exist); says why."""


@dataclass
class Change:
    """What a command touched: ``paths`` whose fields changed, ``structure`` paths whose children changed."""

    fields: list[Path] = field(default_factory=list)
    structure: list[Path] = field(default_factory=list)


def _slot(doc: Document, parent: Path, slot: str) -> list[Node]:
    """The list a child lives in: top level (parent ()), a node's children, or a group's members."""
    if not parent:
        return doc.roots
    try:
        node = doc.node_at(parent)
    except (KeyError, IndexError, ValueError):
        raise CommandError(f"nothing at {_paths.format_path(parent)}") from None
    if isinstance(node, Ref) and node.target is not None:
        node = node.target
    if slot == "members":
        if node.members is None:
            raise CommandError(f"{rules._article(node.type_name)} is not a group; it has no members")
        return node.members
    return node.children


def split_path(path: Path) -> tuple[Path, str, int]:
    """(parent path, slot, index) of the place a path names (:func:`paths.split_path`, refusing as a CommandError)."""
    try:
        return _paths.split_path(path)
    except _paths.PathError as exc:
        raise CommandError(str(exc)) from None


class Command:
    text = "edit"

    def do(self, doc: Document) -> Change:
        raise NotImplementedError

    def undo(self, doc: Document) -> Change:
        raise NotImplementedError

    def merge_key(self) -> tuple | None:
        """Commands with the same key may merge (a continuous drag of one control)."""
        return None

    def merge(self, other: "Command") -> bool:
        return False


class SetFields(Command):
    """Set one or more fields of one object (a colour, a transform, a texture's whole image)."""

    def __init__(self, path: Path | str, values: dict[str, Any], control: str | None = None, text: str | None = None):
        self.path = parse_path(path)
        self.new = dict(values)
        self.old: dict[str, Any] = {}
        self.control = control
        self.text = text or f"Set {', '.join(values)}"

    def do(self, doc: Document) -> Change:
        node = _target(doc.node_at(self.path))
        fields = node.type.all_fields if node.type is not None else {}
        for name in self.new:
            if name not in fields:
                raise CommandError(f"{node.type_name} has no field {name!r}")
        self.old = {name: node.fields.get(name) for name in self.new}
        node.fields.update(self.new)
        for name, value in derived.refresh(node, self.new).items():  # counts and stored boxes stay true
            self.old.setdefault(name, value)
        return Change(fields=[self.path])

    def undo(self, doc: Document) -> Change:
        node = _target(doc.node_at(self.path))
        for name, value in self.old.items():
            if value is None:
                node.fields.pop(name, None)
            else:
                node.fields[name] = value
        return Change(fields=[self.path])

    def merge_key(self) -> tuple | None:
        return None if self.control is None else ("set", self.path, tuple(sorted(self.new)), self.control)

    def merge(self, other: Command) -> bool:
        if not isinstance(other, SetFields) or other.merge_key() is None or other.merge_key() != self.merge_key():
            return False
        self.new = dict(other.new)  # keep our old values: one undo step back to before the drag
        return True


def SetField(path: Path | str, name: str, value: Any, control: str | None = None) -> SetFields:  # noqa: N802
    return SetFields(path, {name: value}, control, f"Set {name}")


class SetArrayElements(Command):
    """Change some rows of a bulk array (points, colours, indices) without copying the rest into the undo stack."""

    def __init__(self, path: Path | str, name: str, rows, values, control: str | None = None):
        self.path = parse_path(path)
        self.name = name
        self.rows = np.atleast_1d(np.asarray(rows, np.int64))
        self.values = np.asarray(values)
        self.old: np.ndarray | None = None
        self.old_derived: dict[str, Any] = {}
        self.control = control
        self.text = f"Edit {name}"

    def do(self, doc: Document) -> Change:
        node = _target(doc.node_at(self.path))
        array = node.fields.get(self.name)
        if not isinstance(array, np.ndarray):
            raise CommandError(f"{node.type_name}.{self.name} is not an array")
        if self.rows.size and (self.rows.min() < -len(array) or self.rows.max() >= len(array)):
            raise CommandError(f"row {int(self.rows.max())} is outside {node.type_name}.{self.name} ({len(array)} rows)")
        # always a new array: views on the file's bytes are read-only, and an array object never changes
        # content once made, so evaluation may cache what it derives from one (see scene.tessellate._big)
        changed = array.copy()
        self.old = changed[self.rows].copy()
        changed[self.rows] = self.values.astype(changed.dtype, copy=False)
        node.fields[self.name] = changed
        self.old_derived = derived.refresh(node, (self.name,))  # a box over these points follows them
        return Change(fields=[self.path])

    def undo(self, doc: Document) -> Change:
        node = _target(doc.node_at(self.path))
        restored = node.fields[self.name].copy()
        restored[self.rows] = self.old
        node.fields[self.name] = restored
        _restore(node, self.old_derived)
        return Change(fields=[self.path])

    def merge_key(self) -> tuple | None:
        if self.control is None:
            return None
        return ("rows", self.path, self.name, self.control, tuple(self.rows.tolist()))

    def merge(self, other: Command) -> bool:
        if not isinstance(other, SetArrayElements) or other.merge_key() is None or other.merge_key() != self.merge_key():
            return False
        self.values = other.values
        return True


class Insert(Command):
    """Put new nodes at a place: top level, a node's children or a group's members."""

    def __init__(self, parent: Path | str, slot: str, index: int, nodes: Node | Iterable[Node], text: str = "Insert"):
        self.parent = parse_path(parent)
        self.slot = slot
        self.index = index
        self.nodes = [nodes] if isinstance(nodes, Node) else list(nodes)
        self.text = text

    def do(self, doc: Document) -> Change:
        for node in self.nodes:  # all judged before anything changes
            _allow(rules.refusal(doc, self.parent, self.slot, node))
        target = _slot(doc, self.parent, self.slot)
        if not 0 <= self.index <= len(target):
            raise CommandError(f"position {self.index} is outside 0..{len(target)}")
        target[self.index:self.index] = self.nodes
        return Change(structure=[self.parent])

    def undo(self, doc: Document) -> Change:
        target = _slot(doc, self.parent, self.slot)
        del target[self.index:self.index + len(self.nodes)]
        return Change(structure=[self.parent])


class Delete(Command):
    def __init__(self, path: Path | str, text: str = "Delete"):
        self.path = parse_path(path)
        self.parent, self.slot, self.index = split_path(self.path)
        self.node: Node | None = None
        self.text = text

    def do(self, doc: Document) -> Change:
        target = _slot(doc, self.parent, self.slot)
        if not 0 <= self.index < len(target):
            raise CommandError(f"nothing at {_paths.format_path(self.path)}")
        self.node = target.pop(self.index)
        return Change(structure=[self.parent])

    def undo(self, doc: Document) -> Change:
        _slot(doc, self.parent, self.slot).insert(self.index, self.node)
        return Change(structure=[self.parent])


class Move(Command):
    """Move an object to another place (reordering or reparenting); illegal children are refused.

    ``index`` is the position in the destination list as it is once the
    object has left its old place.  Both lists are resolved before anything
    changes, so a destination whose path shifts when the object leaves (a
    later sibling's subtree) is still found, and a refused move changes nothing.
    """

    def __init__(self, path: Path | str, new_parent: Path | str, slot: str, index: int, text: str = "Move"):
        self.path = parse_path(path)
        self.src = split_path(self.path)
        self.dst = (parse_path(new_parent), slot, index)
        self.text = text
        self._lists: tuple[list[Node], list[Node]] | None = None

    def do(self, doc: Document) -> Change:
        parent, slot, index = self.src
        new_parent, new_slot, new_index = self.dst
        source = _slot(doc, parent, slot)
        if not 0 <= index < len(source):
            raise CommandError(f"nothing at {_paths.format_path(self.path)}")
        node = source[index]
        if new_parent[:len(self.path)] == self.path:
            raise CommandError("an object cannot be moved into itself")
        _allow(rules.refusal(doc, new_parent, new_slot, node))
        target = _slot(doc, new_parent, new_slot)
        room = len(target) - (1 if target is source else 0)
        if not 0 <= new_index <= room:
            raise CommandError(f"position {new_index} is outside 0..{room}")
        del source[index]
        target.insert(new_index, node)
        self._lists = (source, target)
        return self._change()

    def undo(self, doc: Document) -> Change:
        source, target = self._lists
        node = target.pop(self.dst[2])
        source.insert(self.src[2], node)
        return self._change()

    def _change(self) -> Change:
        parent, slot, index = self.src
        if _shifted_by_removal(parent, slot, index, self.dst[0]):
            return Change(structure=[parent])  # the destination lies inside the source's later siblings
        return Change(structure=[parent] if parent == self.dst[0] else [parent, self.dst[0]])


def _shifted_by_removal(parent: Path, slot: str, index: int, other: Path) -> bool:
    """Whether taking the ``index``-th object out of ``parent``'s ``slot`` renames the path ``other``."""
    if len(other) <= len(parent) or other[:len(parent)] != parent:
        return False
    step = other[len(parent)]
    if slot == "roots":
        return step.isdigit() and int(step) > index
    return step[0] == ("m" if slot == "members" else "c") and step[1:].isdigit() and int(step[1:]) > index


class Wrap(Command):
    """Put consecutive siblings into a new group (as members) or under a new container root (as children)."""

    def __init__(self, first: Path | str, count: int, wrapper: Node, text: str | None = None):
        self.first = parse_path(first)
        self.parent, self.slot, self.index = split_path(self.first)
        self.count = count
        self.wrapper = wrapper
        self.text = text or f"Wrap in {wrapper.type_name}"

    def do(self, doc: Document) -> Change:
        target = _slot(doc, self.parent, self.slot)
        if self.count < 1 or self.index + self.count > len(target):
            raise CommandError("nothing to wrap there")
        moved = target[self.index:self.index + self.count]
        _allow(rules.refusal(doc, self.parent, self.slot, self.wrapper))  # the wrapper takes their place
        inner_slot = "members" if self.wrapper.members is not None else "children"
        for node in moved:
            _allow(rules.refusal_in(self.wrapper, inner_slot, node))
        inner = self.wrapper.members if self.wrapper.members is not None else self.wrapper.children
        inner[:] = moved
        target[self.index:self.index + self.count] = [self.wrapper]
        return Change(structure=[self.parent])

    def undo(self, doc: Document) -> Change:
        target = _slot(doc, self.parent, self.slot)
        inner = self.wrapper.members if self.wrapper.members is not None else self.wrapper.children
        target[self.index:self.index + 1] = list(inner)
        inner[:] = []
        return Change(structure=[self.parent])


class Batch(Command):
    """Several commands done and undone as one step (an edit applied to every selected object).

    Batches of the same commands from the same control merge, so dragging a
    spin box with three objects selected is still one undo step.
    """

    def __init__(self, commands: Iterable[Command], text: str | None = None):
        self.commands = list(commands)
        self.text = text or (self.commands[0].text if self.commands else "edit")

    def do(self, doc: Document) -> Change:
        done: list[Command] = []
        total = Change()
        try:
            for command in self.commands:
                _merge_change(total, command.do(doc))
                done.append(command)
        except Exception:
            for command in reversed(done):
                command.undo(doc)
            raise
        return total

    def undo(self, doc: Document) -> Change:
        total = Change()
        for command in reversed(self.commands):
            _merge_change(total, command.undo(doc))
        return total

    def merge_key(self) -> tuple | None:
        keys = tuple(c.merge_key() for c in self.commands)
        return None if not keys or None in keys else ("batch",) + keys

    def merge(self, other: Command) -> bool:
        if not isinstance(other, Batch) or other.merge_key() is None or other.merge_key() != self.merge_key():
            return False
        return all(a.merge(b) for a, b in zip(self.commands, other.commands))


def _merge_change(total: Change, part: Change) -> None:
    total.fields.extend(p for p in part.fields if p not in total.fields)
    total.structure.extend(p for p in part.structure if p not in total.structure)


def clone(node: Node) -> Node:
    """A deep copy for duplicate and paste: fields and subtree copied, a reference still names the same target."""
    twin = object.__new__(type(node))
    twin.__dict__.update(node.__dict__)
    twin.fields = {k: copy.deepcopy(v) for k, v in node.fields.items()}
    twin.children = [clone(c) for c in node.children]
    if "members" in node.__dict__ and node.members is not None:
        twin.members = [clone(m) for m in node.members]
    if "ref_id" in node.__dict__ and not isinstance(node, Ref):
        twin.ref_id = None  # the copy is a new object; the writer gives it an ID if something references it
    return twin


def duplicate(doc: Document, path: Path | str) -> Insert:
    """Insert a copy of the object right after it."""
    path = parse_path(path)
    parent, slot, index = split_path(path)
    return Insert(parent, slot, index + 1, clone(doc.node_at(path)), text="Duplicate")


def paste(parent: Path | str, slot: str, index: int, nodes: Iterable[Node]) -> Insert:
    return Insert(parent, slot, index, list(nodes), text="Paste")


def replace_texture(path: Path | str, rgba) -> SetFields:
    """Replace a PixmapTexture or MipmapTexture image with an RGBA array (rows top first)."""
    from .scene.pixels import encode_image

    fields = encode_image(rgba)
    return _TextureFields(path, fields)


class _TextureFields(SetFields):
    def __init__(self, path, fields):
        super().__init__(path, fields, text="Replace texture")

    def do(self, doc: Document) -> Change:
        node = _target(doc.node_at(self.path))
        from .scene.pixels import TEXTURE_TYPES

        if node.type_name not in TEXTURE_TYPES:
            raise CommandError(f"a {node.type_name} is not a texture")
        new = dict(self.new)
        if node.type_name == "MipmapTexture":
            new.pop("pixelSize", None)
            new.update(useMipmapping=False, offset=0)
        self.new = new
        return super().do(doc)


def _target(node: Node) -> Node:
    return node.target if isinstance(node, Ref) and node.target is not None else node


def _allow(reason: str | None) -> None:
    """Refuse the command with the rule book's reason (before it has changed anything)."""
    if reason is not None:
        raise CommandError(reason)


def _restore(node: Node, old: dict[str, Any]) -> None:
    for name, value in old.items():
        if value is None:
            node.fields.pop(name, None)
        else:
            node.fields[name] = value


"""Structural edits of the selection: add, delete, duplicate, cut/copy/paste, wrap, move.

Every operation is one undo step (several selected objects make one
``Batch``), goes through ``session.push`` so a refused edit reaches the
status bar, and selects what it produced.  Which types can be added or wrap
the selection comes from :mod:`threedmf.model.insertion`, and every refusal
from the one rule book (:mod:`threedmf.model.rules`, data in the catalogue),
never from per-type code here.  The QActions built here serve the Edit menu
and the object tree's context menu alike.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable

from PySide6.QtCore import QObject, Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMenu, QMessageBox, QWidget
from threedmf.model import insertion, part_edit, rules
from threedmf.model.commands import (
    Batch,
    Command,
    CommandError,
    Delete,
    Insert,
    Move,
    Wrap,
    duplicate,
    paste,
    split_path,
)
from threedmf.model.document import Document, Path
from threedmf.model.node import Node, new

from .clipboard import Clipboard, NotThreeDMF, path_key, top_most

Notify = Callable[[str, str], None]


def paths_of(doc: Document, nodes: Iterable[Node]) -> list[Path]:
    """Where these node objects are now (first place each is reached), in the order given."""
    wanted = {id(n): None for n in nodes}
    remaining = len(wanted)
    for path, node in doc.walk():
        if id(node) in wanted and wanted[id(node)] is None:
            wanted[id(node)] = path
            remaining -= 1
            if not remaining:
                break
    return [p for p in wanted.values() if p is not None]


class EditActions(QObject):
    """The Edit operations and their QActions for one session."""

    def __init__(self, session, parent: QWidget | None = None, clipboard: Clipboard | None = None):
        super().__init__(parent)
        self.session = session
        self.clipboard = clipboard or Clipboard()
        self.notify: Notify = lambda title, text: QMessageBox.information(parent, title, text)  # patched by tests
        self.actions: dict[str, QAction] = {}
        self._make_actions(parent)
        session.selection_changed.connect(self._selection_changed)  # bound methods: disconnected when we go
        session.replaced.connect(self.update_enabled)
        self.update_enabled()

    # -- actions -------------------------------------------------------------------------
    def _make_actions(self, parent: QWidget | None) -> None:
        table = [  # name, text, shortcut, slot
            ("cut", "Cu&t", QKeySequence.StandardKey.Cut, self.cut),
            ("copy", "&Copy", QKeySequence.StandardKey.Copy, self.copy),
            ("paste", "&Paste", QKeySequence.StandardKey.Paste, lambda: self.paste()),
            ("delete", "&Delete", QKeySequence.StandardKey.Delete, self.delete),
            ("duplicate", "D&uplicate", QKeySequence("Ctrl+D"), self.duplicate),
            ("wrap_group", "Wrap in &Group", QKeySequence("Ctrl+G"), lambda: self.wrap()),
            ("move_up", "Move &Up", QKeySequence("Ctrl+Shift+Up"), lambda: self.move(-1)),
            ("move_down", "Move Do&wn", QKeySequence("Ctrl+Shift+Down"), lambda: self.move(1)),
        ]
        for name, text, key, slot in table:
            action = QAction(text, parent)
            action.setObjectName(f"action_{name}")
            action.setShortcut(key)
            action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
            action.triggered.connect(lambda _=False, f=slot: f())  # not the 'checked' flag as an argument
            self.actions[name] = action
        self.add_menu = QMenu("&Add", parent)
        self.add_menu.setObjectName("addMenu")
        self.add_menu.aboutToShow.connect(self._fill_add_menu)
        self.wrap_menu = QMenu("Wrap &In", parent)
        self.wrap_menu.setObjectName("wrapMenu")
        self.wrap_menu.aboutToShow.connect(self._fill_wrap_menu)

    def menu_entries(self) -> list[QAction | QMenu | None]:
        """Edit-menu order (None is a separator); undo/redo come from the window."""
        a = self.actions
        return [self.add_menu, None, a["cut"], a["copy"], a["paste"], a["delete"], a["duplicate"], None,
                a["wrap_group"], self.wrap_menu, a["move_up"], a["move_down"]]

    def context_actions(self) -> list[QAction]:
        """For the object tree's context menu (separators are QActions too)."""
        out: list[QAction] = []
        for entry in self.menu_entries():
            if entry is None:
                sep = QAction(self.parent())
                sep.setSeparator(True)
                out.append(sep)
            else:
                out.append(entry.menuAction() if isinstance(entry, QMenu) else entry)
        return out

    def _selection_changed(self, added, removed) -> None:
        self.update_enabled()

    def update_enabled(self) -> None:
        has = bool(len(self.session.selection))
        for name in ("cut", "copy", "delete", "duplicate", "wrap_group", "move_up", "move_down"):
            self.actions[name].setEnabled(has)
        self.wrap_menu.menuAction().setEnabled(has)

    def _fill_add_menu(self) -> None:
        self.add_menu.clear()
        for target in self.targets():
            sub = self.add_menu.addMenu(target.label)
            for category, types in insertion.by_category(target.types).items():
                cat_menu = sub.addMenu(category.replace("-", " ").capitalize())
                for t in types:
                    act = cat_menu.addAction(t.name)
                    act.triggered.connect(lambda _=False, n=t.name, k=target.kind: self.add(n, k))

    def _fill_wrap_menu(self) -> None:
        self.wrap_menu.clear()
        groups, containers = insertion.wrapper_types(self.session.doc, self.session.selection.paths)
        for t in groups:
            self.wrap_menu.addAction(t.name).triggered.connect(lambda _=False, n=t.name: self.wrap(n))
        if groups and containers:
            self.wrap_menu.addSeparator()
        for t in containers:
            self.wrap_menu.addAction(f"Container of {t.name}").triggered.connect(lambda _=False, n=t.name: self.wrap(n))
        if not groups and not containers:
            self.wrap_menu.addAction("(select consecutive siblings)").setEnabled(False)

    # -- helpers ------------------------------------------------------------------------------
    def _selected(self) -> list[Path]:
        return top_most(self.session.selection.paths)

    def _push(self, make: Callable[[], Command]) -> bool:
        """Build and push a command; a CommandError while building it is refused like one while doing it."""
        try:
            command = make()
        except (CommandError, IndexError, KeyError) as exc:
            self.session.refused.emit(str(exc))
            return False
        return self.session.push(command)

    def _select_nodes(self, nodes: Iterable[Node]) -> None:
        self.session.select(paths_of(self.session.doc, nodes))

    @staticmethod
    def _batch(commands: list[Command], text: str) -> Command:
        return commands[0] if len(commands) == 1 and commands[0].text == text else Batch(commands, text)

    # -- operations (each one undo step) ----------------------------------------------------
    def targets(self) -> list[insertion.Target]:
        return insertion.insertion_targets(self.session.doc, self.session.selection.current)

    def add(self, type_name: str, kind: str | None = None) -> bool:
        """Add a new object of a catalogue type at the first (or the ``kind``) place the selection allows it."""
        targets = [t for t in self.targets() if kind is None or t.kind == kind]
        for target in targets:
            if any(t.name == type_name for t in target.types):
                node = new(type_name)
                command = Insert(target.parent, target.slot, target.index, node, text=f"Add {type_name}")
                if self.session.push(command):
                    self._select_nodes([node])
                    return True
                return False
        reason = None
        if targets:  # the rule book's reason for the first place asked about
            reason = rules.refusal(self.session.doc, targets[0].parent, targets[0].slot, new(type_name))
        self.session.refused.emit(reason or f"a {type_name} cannot be added there")
        return False

    def delete(self, text: str = "Delete") -> bool:
        picked = self.session.selection.parts
        if text == "Delete" and any(part.kind == "face" for part in picked):  # picked faces go, not their object
            faces = part_edit.delete_picked_faces(self.session.doc, picked)
            if faces is not None:
                if self._push(lambda: faces):
                    self.session.selection.set_parts(())
                    return True
                return False
        paths = sorted(self._selected(), key=path_key, reverse=True)  # later siblings first: earlier paths stay valid
        if not paths:
            return False
        return self._push(lambda: self._batch([Delete(p, text=text) for p in paths], text))

    def duplicate(self) -> bool:
        paths = sorted(self._selected(), key=path_key, reverse=True)
        if not paths:
            return False
        try:
            commands = [duplicate(self.session.doc, p) for p in paths]
        except (CommandError, IndexError, KeyError) as exc:
            self.session.refused.emit(str(exc))
            return False
        ok = self.session.push(self._batch(list(commands), "Duplicate"))
        if ok:
            self._select_nodes([n for c in reversed(commands) for n in c.nodes])
        return ok

    def copy(self) -> str | None:
        """Put the selection on the clipboard as 3DMF text; returns the text."""
        paths = self._selected()
        if not paths:
            return None
        return self.clipboard.copy(self.session.doc, paths)

    def cut(self) -> bool:
        return self.copy() is not None and self.delete("Cut")

    def paste(self, text: str | None = None) -> bool:
        """Insert 3DMF text (default: the clipboard) into the selected group, after the selection, or at the end."""
        from .clipboard import text_to_nodes

        try:
            nodes = text_to_nodes(self.clipboard.text() if text is None else text)
        except NotThreeDMF as exc:
            self.session.refused.emit(str(exc))
            self.notify("Paste", str(exc))
            return False
        parent, slot, index = insertion.paste_target(self.session.doc, self.session.selection.current)
        if self._push(lambda: paste(parent, slot, index, nodes)):
            self._select_nodes(nodes)
            return True
        return False

    def wrap(self, type_name: str | None = None) -> bool:
        """Wrap the selected consecutive siblings in a new group (default: a DisplayGroup where allowed) or container."""
        doc, paths = self.session.doc, self._selected()
        run = insertion.sibling_run(paths) if paths else None
        if run is None:
            self.session.refused.emit("select consecutive objects with one parent to wrap them")
            return False
        if type_name is None:
            groups, _ = insertion.wrapper_types(doc, paths)
            names = [t.name for t in groups]
            type_name = "DisplayGroup" if "DisplayGroup" in names else (groups[0].name if groups else None)
        if type_name is None:
            self.session.refused.emit("no kind of group can hold the selection here")
            return False
        wrapper = new(type_name)  # any other refusal comes from the Wrap command, with the rule book's reason
        if self._push(lambda: Wrap(run[0], run[1], wrapper)):
            self._select_nodes([wrapper])
            return True
        return False

    def move(self, delta: int) -> bool:
        """Move the selected siblings one place up (-1) or down (+1) among their siblings."""
        paths = self._selected()
        if not paths:
            return False
        try:
            places = [split_path(p) for p in paths]
        except CommandError as exc:
            self.session.refused.emit(str(exc))
            return False
        if len({(parent, slot) for parent, slot, _ in places}) != 1:
            self.session.refused.emit("only objects with the same parent can be moved together")
            return False
        parent, slot, _ = places[0]
        indices = sorted(i for _, _, i in places)
        size = len(self._slot_list(parent, slot))
        if (delta < 0 and indices[0] == 0) or (delta > 0 and indices[-1] == size - 1):
            self.session.refused.emit(f"already at the {'top' if delta < 0 else 'bottom'}")
            return False
        nodes = [self.session.node_or_none(p) for p in paths]
        order = indices if delta < 0 else indices[::-1]
        from threedmf.model.commands import join_path

        text = "Move Up" if delta < 0 else "Move Down"
        commands = [Move(join_path(parent, slot, i), parent, slot, i + delta, text=text) for i in order]
        if self._push(lambda: self._batch(commands, text)):
            self._select_nodes([n for n in nodes if n is not None])
            return True
        return False

    def _slot_list(self, parent: Path, slot: str) -> list:
        if slot == "roots":
            return self.session.doc.roots
        node = self.session.doc.node_at(parent)
        node = getattr(node, "target", None) or node
        return node.members if slot == "members" else node.children

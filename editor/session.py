"""One open document with its undo stack, selection and view-only state, as Qt signals.

Every widget gets the Session and nothing else: it reads ``session.doc``,
pushes model commands with :meth:`Session.push`, and re-reads the objects a
``changed`` signal names.  No widget keeps its own copy of model state.
"""
from __future__ import annotations

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoStack

from threedmf.model.commands import Change, Command, CommandError
from threedmf.model.document import Document, Path
from threedmf.model.selection import PartRef, Selection

from .undo import UndoCommand


class Session(QObject):
    changed = Signal(object)  # model.commands.Change, after every do / undo / redo
    replaced = Signal()  # a different document (New, Open, Revert): views rebuild everything
    selection_changed = Signal(object, object)  # (added paths, removed paths)
    part_changed = Signal(object)  # PartRef | None
    refused = Signal(str)  # why an edit was not made (status bar)
    visibility_changed = Signal()  # view-only hidden set changed

    def __init__(self, doc: Document | None = None, parent: QObject | None = None):
        super().__init__(parent)
        self.doc = doc if doc is not None else Document()
        self.undo_stack = QUndoStack(self)
        self.selection = Selection()
        self._selected_nodes: dict[Path, object] = {}  # path -> node, to drop paths that now name another object
        self.selection.connect(self._on_selection)
        self.selection.connect_part(self.part_changed.emit)
        self.hidden: set[Path] = set()

    # -- editing ------------------------------------------------------------------
    def push(self, command: Command) -> bool:
        """Do ``command`` and put it on the undo stack; a refused edit emits ``refused`` and returns False."""
        try:
            change = command.do(self.doc)
        except CommandError as exc:
            self.refused.emit(str(exc))
            return False
        self.undo_stack.push(UndoCommand(command, self._apply))
        self._after(change)
        return True

    def undo(self) -> None:
        self.undo_stack.undo()

    def redo(self) -> None:
        self.undo_stack.redo()

    def _apply(self, run) -> None:
        self._after(run(self.doc))

    def _on_selection(self, added, removed) -> None:
        for path in removed:
            self._selected_nodes.pop(path, None)
        for path in added:
            self._selected_nodes[path] = self.node_or_none(path)
        self.selection_changed.emit(added, removed)

    def _after(self, change: Change) -> None:
        if change.structure:
            self.selection.retain(lambda p: self.node_or_none(p) is self._selected_nodes.get(p, False))
            self.hidden = {p for p in self.hidden if self.exists(p)}
        self.changed.emit(change)

    # -- documents ------------------------------------------------------------------
    def set_document(self, doc: Document) -> None:
        """Replace the document: history, selection and hidden objects start afresh."""
        self.selection.clear()
        self.undo_stack.clear()
        self.hidden = set()
        self.doc = doc
        self.replaced.emit()

    @property
    def modified(self) -> bool:
        return not self.undo_stack.isClean()

    def mark_saved(self) -> None:
        self.undo_stack.setClean()

    # -- queries ----------------------------------------------------------------------
    def exists(self, path: Path) -> bool:
        return self.node_or_none(path) is not None

    def node_or_none(self, path: Path):
        try:
            return self.doc.node_at(path)
        except (KeyError, IndexError, ValueError):
            return None

    def select(self, paths, part: PartRef | None = None) -> None:
        self.selection.set(paths)
        self.selection.set_part(part)

    # -- view-only visibility ---------------------------------------------------------
    def set_hidden(self, path: Path, hidden: bool = True) -> None:
        path = tuple(path)
        if hidden == (path in self.hidden):
            return
        (self.hidden.add if hidden else self.hidden.discard)(path)
        self.visibility_changed.emit()

    def is_hidden(self, path: Path) -> bool:
        """Hidden itself or under a hidden object (the view skips it; the file is unchanged)."""
        if not self.hidden:
            return False
        path = tuple(path)
        return any(path[:i] in self.hidden for i in range(1, len(path) + 1))

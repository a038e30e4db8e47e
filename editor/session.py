"""One open document with its history, selection and view-only state, as Qt signals.

Every widget gets the Session and nothing else: it reads ``session.doc``,
pushes model commands with :meth:`Session.push`, and re-reads the objects a
``changed`` signal names.  No widget keeps its own copy of model state.

The model decides: ``history`` is the model's :class:`History` (the same
class scripts use), the document announces its changes itself
(``Document.subscribe``) and the selection batches its own reports; the
Session only turns those into Qt signals.  ``undo_stack`` is a QUndoStack
mirroring the history for QUndoView and the Edit menu (see :mod:`.undo`).
"""
from __future__ import annotations

from PySide6.QtCore import QObject, Signal

from threedmf.model.commands import Change, Command, CommandError
from threedmf.model.document import Document, Path
from threedmf.model.history import History
from threedmf.model.selection import PartRef, Selection

from threedmf.model.tree_index import forget_texts, isolating_hidden

from .undo import HistoryStack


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
        self.history = History(self.doc)
        self.undo_stack = HistoryStack(self.history, self)
        self.doc.subscribe(self._after)
        self.selection = Selection(self.node_or_none)
        self.selection.connect(self.selection_changed.emit)
        self.selection.connect_part(self.part_changed.emit)
        self.hidden: set[Path] = set()
        self.isolated: list[Path] | None = None  # what Isolate showed (None: not isolating)
        # each edit passes through these before it is done (the Skeleton panel's "Keep skeleton valid" wraps it)
        self.command_filters: list = []

    # -- editing ------------------------------------------------------------------
    def push(self, command: Command) -> bool:
        """Do ``command`` and record it in the history; a refused edit emits ``refused`` and returns False."""
        try:
            for wrap in self.command_filters:
                command = wrap(command)
            self.history.push(command)
        except CommandError as exc:
            self.refused.emit(str(exc))
            return False
        return True

    def undo(self) -> None:
        self.history.undo()

    def redo(self) -> None:
        self.history.redo()

    def _after(self, change: Change) -> None:
        """The document changed (through any History on it): fix the selection and hidden set, then tell the views."""
        if change.structure:
            self.selection.drop_stale()
            self.hidden = {p for p in self.hidden if self.exists(p)}
        forget_texts(self.doc, [*change.fields, *change.structure])  # group rows sum their subtrees
        self.changed.emit(change)

    # -- documents ------------------------------------------------------------------
    def set_document(self, doc: Document) -> None:
        """Replace the document: history, selection and hidden objects start afresh."""
        self.selection.clear()
        self.doc.unsubscribe(self._after)
        self.hidden = set()
        self.isolated = None
        forget_texts()
        self.doc = doc
        self.history = History(doc)
        self.undo_stack.attach(self.history)
        doc.subscribe(self._after)
        self.replaced.emit()

    @property
    def modified(self) -> bool:
        return not self.history.is_clean

    def mark_saved(self) -> None:
        self.history.set_clean()

    # -- queries ----------------------------------------------------------------------
    def exists(self, path: Path) -> bool:
        return self.node_or_none(path) is not None

    def node_or_none(self, path: Path):
        try:
            return self.doc.node_at(path)
        except (KeyError, IndexError, ValueError):
            return None

    def select(self, paths, part: PartRef | None = None) -> None:
        """Select ``paths`` (and a picked part): one ``selection_changed`` at most."""
        with self.selection.batch():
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

    def hide(self, paths) -> None:
        """Hide every object of ``paths`` (view only: the file is unchanged); one ``visibility_changed``."""
        new = {tuple(p) for p in paths} - self.hidden
        if new:
            self.hidden |= new
            self.visibility_changed.emit()

    def isolate(self, paths) -> None:
        """Show only ``paths`` (and what they contain): everything else is hidden, view only.

        Isolating hides the siblings along each path's ancestry, so the
        hidden set stays as small as the tree is wide; :meth:`show_all`
        forgets it again.
        """
        paths = [tuple(p) for p in paths if self.exists(p)]
        if not paths:
            return
        self.isolated = paths
        self.hidden = isolating_hidden(self.doc, paths)
        self.visibility_changed.emit()

    def show_all(self) -> None:
        """Show every object again (ends Isolate and every Hide)."""
        if not self.hidden and self.isolated is None:
            return
        self.hidden = set()
        self.isolated = None
        self.visibility_changed.emit()

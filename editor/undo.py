"""A QUndoStack that mirrors the model's :class:`~threedmf.model.history.History`.

The History decides everything (what merges, what is clean, that a refused
edit leaves no trace); this stack only shows it, so ``QUndoView``, the Edit
menu's undo/redo actions and their texts, ``cleanChanged`` and ``index()``
work as Qt code expects.  Two directions:

* History → stack.  Every :class:`HistoryEvent` is replayed on the stack
  with ``_following`` set, so the mirror entries' ``redo``/``undo`` do
  nothing: a push adds one entry, a merge renames the top one, undo/redo
  move the index, the clean state is copied.
* Stack → History.  Qt's own callers (the undo/redo actions, a click on a
  QUndoView row, which steps through ``setIndex``) call an entry's
  ``undo``/``redo``; the entry forwards to ``History.undo``/``redo``
  with ``_forwarding`` set, so the resulting event is not replayed a second
  time.  Python callers of ``push`` (model commands only), ``undo``,
  ``redo``, ``setIndex``, ``setClean``, ``resetClean`` and ``clear`` reach
  the overrides below, which ask the History directly.

The stack never merges on its own (entries have no ``id()``), so its index,
count and clean index always equal the History's.
"""
from __future__ import annotations

from PySide6.QtCore import QObject
from PySide6.QtGui import QUndoCommand, QUndoStack

from threedmf.model.commands import Command
from threedmf.model.history import History, HistoryEvent


class MirrorEntry(QUndoCommand):
    """One History entry as a row of the stack: undo and redo forward to the History."""

    def __init__(self, stack: HistoryStack, text: str):
        super().__init__(text)
        self._stack = stack

    def redo(self) -> None:
        self._stack._forward(self._stack.history.redo)

    def undo(self) -> None:
        self._stack._forward(self._stack.history.undo)


class HistoryStack(QUndoStack):
    """The Qt face of a model History (see the module docstring for who drives whom)."""

    def __init__(self, history: History, parent: QObject | None = None):
        super().__init__(parent)
        self.history = history
        self._following = False  # replaying a History event: entries must not forward
        self._forwarding = False  # an entry is forwarding to the History: its event must not be replayed
        history.subscribe(self._on_event)

    def attach(self, history: History) -> None:
        """Mirror another History (a new document): the stack is rebuilt from its entries."""
        self.history.unsubscribe(self._on_event)
        self.history = history
        self._replay(self._rebuild)
        history.subscribe(self._on_event)

    # -- History -> stack ------------------------------------------------------------
    def _on_event(self, event: HistoryEvent) -> None:
        if self._forwarding:
            return  # Qt is in the middle of this very undo/redo; it moves its own index
        self._replay(lambda: self._mirror(event))

    def _replay(self, action) -> None:
        self._following = True
        try:
            action()
            self._copy_clean()
        finally:
            self._following = False

    def _mirror(self, event: HistoryEvent) -> None:
        history = self.history
        if event.kind == "push":
            super().push(MirrorEntry(self, history.entries[event.index - 1].text))
        elif event.kind == "merge":
            if self.count() != len(history.entries):  # the merge followed an undo: the redo rows are gone too
                self._rebuild()
                return
            entry = self.command(self.index() - 1)
            text = history.entries[event.index - 1].text
            if entry is not None and entry.text() != text:
                entry.setText(text)
        elif event.kind == "undo":
            super().undo()
        elif event.kind == "redo":
            super().redo()
        elif event.kind == "reset":
            self._rebuild()

    def _rebuild(self) -> None:
        """Rows, index and clean index afresh from the History (a new document, or rows Qt cannot drop itself)."""
        super().clear()
        history = self.history
        if history.clean_index != 0:
            super().resetClean()
        for k, entry in enumerate(history.entries, 1):
            super().push(MirrorEntry(self, entry.text))
            if k == history.clean_index:
                super().setClean()
        while self.index() > history.index:
            super().undo()

    def _copy_clean(self) -> None:
        wanted = self.history.clean_index
        if wanted == self.cleanIndex():
            return
        if wanted == self.index():
            super().setClean()
        else:  # -1, or a state the stack cannot name without moving: nothing it shows is the saved one
            super().resetClean()

    # -- stack -> History --------------------------------------------------------------
    def _forward(self, step) -> None:
        if self._following:
            return  # the History already did this; the stack is only catching up
        self._forwarding = True  # undo and redo never change the clean index, so nothing else to copy
        try:
            step()
        finally:
            self._forwarding = False

    # Python callers get the History's answer directly (Qt's own signals and slots reach the entries above).
    def push(self, command) -> None:
        """Push a *model* command through the History; a QUndoCommand of its own would bypass the model."""
        if not isinstance(command, Command):
            raise TypeError("push model commands (threedmf.model.commands) through Session.push or History.push")
        self.history.push(command)

    def undo(self) -> None:
        self.history.undo()

    def redo(self) -> None:
        self.history.redo()

    def setIndex(self, idx: int) -> None:  # noqa: N802 - Qt's name
        self.history.undo_to(idx)

    def setClean(self) -> None:  # noqa: N802 - Qt's name
        self.history.set_clean()

    def resetClean(self) -> None:  # noqa: N802 - Qt's name
        self.history.reset_clean()

    def clear(self) -> None:
        self.history.clear()

    def isClean(self) -> bool:  # noqa: N802 - Qt's name
        return self.history.is_clean

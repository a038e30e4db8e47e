"""The undo history: the one place that decides what undo, redo, merging and "saved" mean.

Scripts, tests and the editor all use this class; the editor's QUndoStack
only mirrors it (so QUndoView and the Edit menu show it) and forwards its
clicks back here.  Rules, in one place:

* A command is done *before* it is recorded: a refused command raises
  :class:`~threedmf.model.commands.CommandError` and leaves no trace (the
  document, the entries, the redo list and the clean state are unchanged).
* A new command merges into the top entry when both have the same
  ``merge_key()`` (one control dragged continuously) and the top entry is
  not the saved state: a saved state is never merged away.
* Pushing drops the redo list; if the saved state was in it, the saved
  state can no longer be reached (``clean_index`` becomes -1) and the
  document stays modified until it is saved again.
* Every do, undo and redo reports its :class:`Change` to the document
  (``Document.notify``) so views listening to the document update the same
  way whoever made the edit; observers of the history get a
  :class:`HistoryEvent` for entries, the index and the clean state.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # commands imports this module to re-export History
    from .commands import Change, Command
    from .document import Document


@dataclass(frozen=True)
class HistoryEvent:
    """What happened to a history.

    ``kind`` is ``"push"`` (a new entry at ``index - 1``), ``"merge"`` (the
    top entry absorbed a command; its text may have changed), ``"undo"``,
    ``"redo"``, ``"clean"`` (only the clean state changed) or ``"reset"``
    (every entry dropped).  ``index`` is the number of done entries after it,
    ``clean`` whether that is the saved state, ``change`` what the document
    reported (None for "clean" and "reset").
    """

    kind: str
    index: int
    clean: bool
    change: Any = None


Observer = Callable[[HistoryEvent], None]


class History:
    """Undo and redo of model commands on one document, with merging and a saved ("clean") state.

    ``entries[:index]`` are done, ``entries[index:]`` can be redone.
    ``on_change(change)`` (kept for scripts written before observers) is
    called after every do, undo and redo, like the document's subscribers.
    """

    def __init__(self, doc: Document, on_change: Callable[[Change], None] | None = None):
        self.doc = doc
        self.entries: list[Command] = []
        self.index = 0
        self.clean_index = 0  # -1: the saved state is no longer reachable
        self.on_change = on_change
        self._observers: list[Observer] = []

    # -- reading ----------------------------------------------------------------------
    @property
    def done(self) -> list[Command]:
        """Entries that are done, oldest first."""
        return self.entries[:self.index]

    @property
    def undone(self) -> list[Command]:
        """Entries that can be redone, the next one to redo *last* (a stack, as before this class)."""
        return self.entries[self.index:][::-1]

    @property
    def is_clean(self) -> bool:
        """Whether the document is as it was when last saved (or opened)."""
        return self.index == self.clean_index

    @property
    def can_undo(self) -> bool:
        return self.index > 0

    @property
    def can_redo(self) -> bool:
        return self.index < len(self.entries)

    @property
    def undo_text(self) -> str:
        return self.entries[self.index - 1].text if self.can_undo else ""

    @property
    def redo_text(self) -> str:
        return self.entries[self.index].text if self.can_redo else ""

    def __len__(self) -> int:
        return len(self.entries)

    # -- editing ----------------------------------------------------------------------
    def push(self, command: Command) -> Change:
        """Do ``command`` and record it (merged into the top entry when allowed); a refusal raises and leaves no trace."""
        change = command.do(self.doc)  # CommandError propagates before anything here changed
        del self.entries[self.index:]  # the redo list is gone, as in every editor
        if self.clean_index > self.index:
            self.clean_index = -1  # the saved state was undone and is now replaced
        top = self.entries[-1] if self.entries else None
        merged = (top is not None and self.index != self.clean_index and top.merge_key() is not None
                  and command.merge_key() == top.merge_key() and top.merge(command))
        if not merged:
            self.entries.append(command)
            self.index += 1
        self._report(change)
        self._emit("merge" if merged else "push", change)
        return change

    def undo(self) -> Change | None:
        """Undo the top done entry (None if there is none)."""
        if not self.can_undo:
            return None
        self.index -= 1
        change = self.entries[self.index].undo(self.doc)
        self._report(change)
        self._emit("undo", change)
        return change

    def redo(self) -> Change | None:
        """Redo the next undone entry (None if there is none)."""
        if not self.can_redo:
            return None
        change = self.entries[self.index].do(self.doc)
        self.index += 1
        self._report(change)
        self._emit("redo", change)
        return change

    def undo_to(self, index: int) -> None:
        """Undo or redo until ``index`` entries are done (a click on a row of the history list)."""
        index = max(0, min(index, len(self.entries)))
        while self.index > index:
            self.undo()
        while self.index < index:
            self.redo()

    def set_clean(self) -> None:
        """The document was saved: the current state is the clean one."""
        if self.clean_index != self.index:
            self.clean_index = self.index
            self._emit("clean")

    def reset_clean(self) -> None:
        """No state is the saved one (unsaved work restored from an autosave): modified until saved."""
        if self.clean_index != -1:
            self.clean_index = -1
            self._emit("clean")

    def clear(self) -> None:
        """Forget every entry (a new document); the current state is clean."""
        self.entries.clear()
        self.index = self.clean_index = 0
        self._emit("reset")

    # -- observing --------------------------------------------------------------------
    def subscribe(self, observer: Observer) -> None:
        """``observer(event)`` after every push, merge, undo, redo, clean-state change and reset."""
        self._observers.append(observer)

    def unsubscribe(self, observer: Observer) -> None:
        self._observers.remove(observer)

    @contextmanager
    def observing(self, observer: Observer) -> Iterator[None]:
        """Subscribe for the duration of a ``with`` block (scripts, tests)."""
        self.subscribe(observer)
        try:
            yield
        finally:
            self.unsubscribe(observer)

    def _report(self, change: Change) -> None:
        self.doc.notify(change)
        if self.on_change is not None:
            self.on_change(change)

    def _emit(self, kind: str, change: Change | None = None) -> None:
        event = HistoryEvent(kind, self.index, self.is_clean, change)
        for observer in list(self._observers):
            observer(event)

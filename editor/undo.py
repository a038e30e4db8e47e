"""Model commands on a QUndoStack.

The model's commands know how to do, undo and merge themselves; this adapter
only gives them Qt's stack (QUndoView history, clean state, undo/redo
actions).  A command is done *before* it is pushed, so a refused edit
(:class:`CommandError`) never reaches the stack, and QUndoStack's immediate
``redo()`` on push is skipped.
"""
from __future__ import annotations

from typing import Callable

from PySide6.QtGui import QUndoCommand

from threedmf.model.commands import Change, Command


class UndoCommand(QUndoCommand):
    def __init__(self, command: Command, apply: Callable[[Callable[[], Change]], None]):
        super().__init__(command.text)
        self.command = command
        self._apply = apply  # runs do/undo against the document and broadcasts the Change
        self._pushed = False

    def redo(self) -> None:
        if not self._pushed:  # QUndoStack.push calls redo(); the command was already done
            self._pushed = True
            return
        self._apply(self.command.redo_change)

    def undo(self) -> None:
        self._apply(self.command.undo_change)

    def id(self) -> int:  # noqa: A003 - Qt's name
        key = self.command.merge_key()
        return -1 if key is None else hash(key) & 0x3FFFFFFF

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 - Qt's name
        return isinstance(other, UndoCommand) and self.command.merge(other.command)

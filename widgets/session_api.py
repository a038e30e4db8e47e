"""The small part of the editor's Session that widgets use, as a typing Protocol.

Widgets never import the editor (the editor ties widgets together, not the
other way round); they are handed an object with exactly these members.
The editor's ``Session`` provides them, and a test can pass any stand-in
that does.  Keep this list to what widgets really call: a widget that needs
more asks the model, not the session.
"""
from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol, runtime_checkable

from PySide6.QtCore import SignalInstance

from threedmf.model.commands import Command
from threedmf.model.document import Document
from threedmf.model.history import History
from threedmf.model.node import Node
from threedmf.model.paths import Path
from threedmf.model.selection import PartRef, Selection


@runtime_checkable
class SessionAPI(Protocol):
    """What a widget may read, call and listen to on the session."""

    doc: Document  # the open document (replaced on New, Open, Revert)
    history: History  # its undo history (the model's; read ``index`` to tell whether an edit was the last one)
    selection: Selection  # selected paths and parts (model; batch() for one report)
    hidden: set[Path]  # view-only hidden objects

    # signals
    changed: SignalInstance  # (Change) after every do / undo / redo
    replaced: SignalInstance  # () a different document
    selection_changed: SignalInstance  # (added paths, removed paths)
    part_changed: SignalInstance  # (PartRef | None)
    refused: SignalInstance  # (reason) an edit was not made
    visibility_changed: SignalInstance  # () the hidden set changed

    def push(self, command: Command) -> bool:
        """Do a model command as one undo step; False (and ``refused``) when the model refuses it."""

    def undo(self) -> None: ...

    def select(self, paths: Iterable[Path], part: PartRef | None = None) -> None:
        """Replace the selection (one ``selection_changed``)."""

    def node_or_none(self, path: Path) -> Node | None:
        """The object at ``path``, or None when the path names nothing (now)."""

    def is_hidden(self, path: Path) -> bool: ...

    def set_hidden(self, path: Path, hidden: bool = True) -> None: ...

    def isolate(self, paths: Iterable[Path]) -> None:
        """Show only ``paths`` in the view (the siblings along their ancestry join ``hidden``); view only."""

"""The in-memory document: header, object tree in file order, and read metadata.

Paths name a place in the tree, not an object: a referenced object is reached
at several paths.  A path is a tuple of steps: ``3`` (fourth top-level object),
``c1`` (second child of the node), ``m5`` (sixth member of a group); through a
reference the step ``r`` enters its target.  String form: ``3/m5/c1``.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Iterator

from .findings import Finding
from .node import Node, Ref
from .paths import CHILD_FMT, MEMBER_FMT, ROOT_FMT, Path, format_path, parse_path, step

FLAG_STREAM = 1

ChangeListener = Callable[[Any], None]  # receives a model.commands.Change


@dataclass
class TocInfo:
    """What the file's table of contents looked like, so a save can reproduce it."""

    entry_type: int = 1
    ref_seed: int | None = None
    type_seed: int = -1
    position: int | None = None  # index among top-level objects; None = last
    chained: int = 1  # number of TOC objects in the chain


@dataclass
class Document:
    version: tuple[int, int] = (1, 6)
    flags: int = 0
    roots: list[Node] = field(default_factory=list)
    findings: list[Finding] = field(default_factory=list)
    toc: TocInfo | None = None
    trailing: bytes = b""
    path: str | None = None
    encoding: str = "binary"  # how it was read: "binary" or "text"
    byteorder: str = "big"
    _listeners: list[ChangeListener] = field(default_factory=list, repr=False, compare=False)

    # -- change events ---------------------------------------------------------------
    def subscribe(self, listener: ChangeListener) -> None:
        """``listener(change)`` after every command done, undone or redone through a History on this document.

        The document announces its own changes, so every view (the editor's
        panels, a script's cache) hears the same events whoever made the edit.
        """
        self._listeners.append(listener)

    def unsubscribe(self, listener: ChangeListener) -> None:
        if listener in self._listeners:
            self._listeners.remove(listener)

    def notify(self, change: Any) -> None:
        """Tell every subscriber what a command changed (a History calls this; scripts that edit nodes directly may too)."""
        for listener in list(self._listeners):
            listener(change)

    # -- traversal -------------------------------------------------------
    def walk(self, follow_refs: bool = False) -> Iterator[tuple[Path, Node]]:
        """Every node with its path, in file order (depth first)."""
        stack: list[tuple[Path, Node, frozenset]] = [((ROOT_FMT % i,), n, frozenset()) for i, n in enumerate(self.roots)]
        stack.reverse()
        while stack:
            path, node, seen = stack.pop()
            yield path, node
            pushed: list[tuple[Path, Node, frozenset]] = []
            if follow_refs and isinstance(node, Ref) and node.target is not None and id(node.target) not in seen:
                pushed.append((path + ("r",), node.target, seen | {id(node.target)}))
            pushed.extend((path + (CHILD_FMT % i,), c, seen) for i, c in enumerate(node.children))
            if node.members:
                pushed.extend((path + (MEMBER_FMT % i,), m, seen) for i, m in enumerate(node.members))
            stack.extend(reversed(pushed))

    def nodes(self) -> Iterator[Node]:
        """Every node (references not followed), depth first in file order."""
        stack = list(reversed(self.roots))
        pop, extend = stack.pop, stack.extend
        while stack:
            node = pop()
            yield node
            if node.members:
                extend(reversed(node.members))
            if node.children:
                extend(reversed(node.children))

    def node_at(self, path: Path | str) -> Node:
        path = parse_path(path)
        node = self.roots[int(path[0])]
        for step in path[1:]:
            if step == "r":
                if not isinstance(node, Ref) or node.target is None:
                    raise KeyError(f"step 'r' at a non-reference in {path}")
                node = node.target
            elif step[0] == "c":
                node = node.children[int(step[1:])]
            elif step[0] == "m":
                if node.members is None:
                    raise KeyError(f"members of a non-group in {path}")
                node = node.members[int(step[1:])]
            else:
                raise KeyError(f"bad path step {step!r}")
        return node

    def describe_path(self, path: Path) -> str:
        """Human-readable path with type names: ``3:DisplayGroup/m5:TriMesh``."""
        parts = []
        for i in range(1, len(path) + 1):
            try:
                parts.append(f"{path[i - 1]}:{self.node_at(path[:i]).type_name}")
            except (KeyError, IndexError, ValueError):
                parts.append(path[i - 1])
        return format_path(parts)

    # -- summaries ---------------------------------------------------------
    def type_counts(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for node in self.nodes():
            counts[node.type_name] = counts.get(node.type_name, 0) + 1
        return counts

    @property
    def is_stream(self) -> bool:
        return bool(self.flags & FLAG_STREAM)

    @property
    def errors(self) -> list[Finding]:
        return [f for f in self.findings if f.severity == "error"]

    def __eq__(self, other: object) -> bool:
        from .compare import documents_equal

        if not isinstance(other, Document):
            return NotImplemented
        return documents_equal(self, other)

    __hash__ = None  # type: ignore[assignment]


def child_path(scope: Path, index: int, in_group: bool, top: bool) -> Path:
    """Path of the ``index``-th object read in a scope, as :meth:`Document.walk` names it.

    In a container (or BeginGroup) the first object is the root itself and the
    rest are its children; inside a group the objects are members.
    """
    if in_group:
        return scope + (step("members", index),)
    if top:
        return scope + (step("roots", index),)
    return scope if index == 0 else scope + (step("children", index - 1),)

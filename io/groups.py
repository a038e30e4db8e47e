"""Folding a flat object sequence into groups: BeginGroup ... EndGroup become a group node with members.

Both readers meet the same structure (format digest §1.4): a BeginGroup wrapper holds the group
object, the objects after it up to the matching EndGroup are its members, and groups nest.  The
readers differ only in how they find the next object, so this one builder keeps the nesting, the
paths of the objects it places, and the findings and repairs the digest asks for:

* an EndGroup without a BeginGroup is kept verbatim (a save writes it back in a carrier);
* groups still open at the end of the file or of their container are marked ``closed = False``
  (a save writes no EndGroup for them), with one finding each;
* an EndGroup inside a container, for groups open around it, closes the container (text only:
  :meth:`GroupSequence.end_closes_scope`).
"""
from __future__ import annotations

from typing import Callable

from threedmf.model.catalogue import fourcc
from threedmf.model.document import child_path
from threedmf.model.findings import WARNING
from threedmf.model.node import Node, UnknownNode

_ENDG = fourcc("endg")

Note = Callable[..., None]  # note(severity, message, offset, path)


class GroupSequence:
    """Objects of one scope (the file, or one container's contents) with their groups nested."""

    __slots__ = ("roots", "_lists", "_paths", "_open", "_top", "_note")

    def __init__(self, path: tuple, top: bool, note: Note):
        self.roots: list[Node] = []
        self._lists = [self.roots]  # lists[-1] receives the next object: the scope, or the innermost open group
        self._paths = [path]  # path of the group whose members lists[-1] holds (the scope's own path at first)
        self._open: list[tuple[Node, int]] = []  # open groups with the offset of their BeginGroup
        self._top = top
        self._note = note

    @property
    def target(self) -> list[Node]:
        """The list the next object goes into."""
        return self._lists[-1]

    @property
    def open_groups(self) -> int:
        return len(self._open)

    def next_path(self) -> tuple:
        """The path the next object placed will have."""
        return child_path(self._paths[-1], len(self._lists[-1]), len(self._lists) > 1, self._top)

    def add(self, node: Node) -> None:
        self._lists[-1].append(node)

    def extend(self, nodes: list[Node]) -> None:
        self._lists[-1].extend(nodes)

    def begin(self, group: Node, at: int) -> None:
        """Place the node a BeginGroup wrapper read as; a group's members follow until its EndGroup."""
        path = self.next_path()
        self._lists[-1].append(group)
        if group.members is not None:
            group.closed = True  # until the end of this scope says otherwise (an inner scope may have said so)
            self._open.append((group, at))
            self._lists.append(group.members)
            self._paths.append(path)

    def end_closes_scope(self, outer_open: int) -> bool:
        """Whether an EndGroup met here means this scope lacks its end (text: a container's missing ``)``).

        True inside a container that opened no group of its own while groups are open around it:
        the EndGroup is theirs.  A real Quesa sample (WriteSwitchStyle) omits a ``)`` this way; the
        text reader then closes the container there and leaves the EndGroup for the group.  Binary
        sizes leave no such doubt, so only the text reader asks.
        """
        return not self._open and not self._top and outer_open > 0

    def end(self, at: int, data: bytes = b"", byteorder: str = "big") -> bool:
        """An EndGroup: closes the innermost open group (True), or is kept verbatim with a finding (False).

        A stray EndGroup is file structure, not an object: it is kept as a verbatim object of type
        'endg' (with any data bytes it had), so that a save carries it in an UnknownBinary wherever
        it stands, instead of writing an EndGroup that would close some group on the next read.
        """
        if self._open:
            self._open.pop()
            self._lists.pop()
            self._paths.pop()
            return True
        path = self.next_path()
        self._note(WARNING, "EndGroup without a matching BeginGroup (kept verbatim)", at, path)
        self._lists[-1].append(UnknownNode(code=_ENDG, raw=bytes(data), byteorder=byteorder, loc=at))
        return False

    def finish(self) -> list[Node]:
        """The scope's objects; groups left open are marked unclosed and reported where they began."""
        where = "file" if self._top else "container"
        for group, at in self._open:
            group.closed = False
            self._note(WARNING, f"group not closed by EndGroup before the end of the {where}", at, self._paths[0])
        self._open.clear()
        del self._lists[1:], self._paths[1:]
        return self.roots

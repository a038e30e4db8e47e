"""Drag-and-drop planning: which Move commands put dragged objects at a drop position, and whether the rules allow it.

A drop names a target object and a row among its rows (children, then a
group's members; row < 0 means "onto it": into a group's members, else its
children; the empty path is the top level).  :func:`plan_drop` checks every
dragged object against the rule book (:func:`threedmf.model.rules.refusal`,
the same answer the Add, Paste and Wrap menus get), then works out the
moves.  Each ``Move`` takes paths valid at its own turn, after the earlier
ones, so the plan is found by doing the moves on the document and undoing
them again; the caller pushes :attr:`DropPlan.command` as one undo step.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from . import rules
from .commands import Batch, Command, CommandError, Move
from .document import Document
from .node import Node, Ref
from .paths import CHILDREN, MEMBERS, ROOTS, Path, format_path, outermost, step
from .tree_index import position

# A chain is a path held as (slot, list, node) per level: the lists and nodes are stable objects,
# so after earlier moves the current path is found again with list.index (identity, in C).
Chain = list[tuple[str, list, Node]]


@dataclass
class DropPlan:
    """The moves of one drop (already undone again) and where each dragged object ends up."""

    moves: list[Move]
    landed: list[Chain]

    @property
    def command(self) -> Command | None:
        """One undo step for the whole drop (None when nothing would move)."""
        if not self.moves:
            return None
        if len(self.moves) == 1:
            return self.moves[0]
        return Batch(self.moves, text=f"Move {len(self.landed)} objects")

    def landed_paths(self) -> list[Path]:
        """Where the dragged objects are now (call after the command is done: what to select)."""
        return [locate(c) for c in self.landed]


def drop_place(doc: Document, parent: Path, row: int) -> tuple[str, int]:
    """(slot, index) a drop at ``row`` of ``parent``'s rows means; raises CommandError onto a reference."""
    if not parent:
        return ROOTS, (len(doc.roots) if row < 0 else row)
    try:
        owner = doc.node_at(parent)
    except (KeyError, IndexError, ValueError):
        raise CommandError(f"nothing at {format_path(parent)}") from None
    if isinstance(owner, Ref):
        raise CommandError("a Reference holds no objects; drop onto its definition instead")
    nc = len(owner.children)
    if row < 0:
        return (MEMBERS, len(owner.members)) if owner.members is not None else (CHILDREN, nc)
    if row < nc or owner.members is None:
        return CHILDREN, min(row, nc)
    return MEMBERS, row - nc


def plan_drop(doc: Document, paths: Iterable[Path], parent: Path, row: int) -> DropPlan:
    """The moves putting the objects at ``paths`` at a drop position; raises CommandError with the reason.

    Objects inside another dragged object travel with it; paths through a
    reference and paths that name nothing are ignored.  The document is left
    as it was.
    """
    parent = tuple(parent)
    sources, slot, pos = _checked(doc, paths, parent, row)
    dest_list = doc.roots if slot == ROOTS else getattr(doc.node_at(parent), slot)
    chains = [chain_of(doc, p) for p in sources]
    dest_chain = chain_of(doc, parent)
    moving = {id(c[-1][2]) for c in chains}
    anchor = next((n for n in dest_list[pos:] if id(n) not in moving), None)
    done: list[Move] = []
    try:
        for chain in chains:
            _moves_for(doc, chain, dest_chain, slot, dest_list, anchor, done)
    finally:
        for move in reversed(done):
            move.undo(doc)
    return DropPlan(done, [dest_chain + [(slot, dest_list, c[-1][2])] for c in chains])


def drop_refusal(doc: Document, paths: Iterable[Path], parent: Path, row: int) -> str | None:
    """Why a drop is refused, without working out its moves (cheap enough for every drag-move event); None: allowed."""
    try:
        _checked(doc, paths, tuple(parent), row)
    except CommandError as exc:
        return str(exc)
    return None


def _checked(doc: Document, paths: Iterable[Path], parent: Path, row: int) -> tuple[list[Path], str, int]:
    """(outermost dragged paths, slot, index) of a drop the rules allow; raises CommandError with the reason."""
    sources = outermost(p for p in paths if p and "r" not in p and _exists(doc, p))
    if not sources:
        raise CommandError("nothing to move")
    slot, pos = drop_place(doc, parent, row)
    for source in sources:
        if parent[:len(source)] == source:
            raise CommandError("an object cannot be moved into itself")
        node = doc.node_at(source)
        reason = rules.refusal(doc, parent, slot, node)
        if reason is not None:
            where = "the top level" if not parent else f"{format_path(parent)} ({slot})"
            raise CommandError(f"cannot drop the {node.type_name} at {format_path(source)} into {where}: {reason}")
    return sources, slot, pos


def _exists(doc: Document, path: Path) -> bool:
    try:
        doc.node_at(path)
    except (KeyError, IndexError, ValueError):
        return False
    return True


def chain_of(doc: Document, path: Path) -> Chain:
    """The (slot, list, node) steps of a path, which still find the object after other objects moved."""
    chain: Chain = []
    for k, s in enumerate(path):
        if k == 0:
            slot, lst = ROOTS, doc.roots
        else:
            node = chain[-1][2]
            slot, lst = (MEMBERS, node.members) if s[0] == "m" else (CHILDREN, node.children)
        chain.append((slot, lst, lst[int(s.lstrip("cm"))]))
    return chain


def locate(chain: Chain) -> Path:
    """The current path of a chain's last object."""
    return tuple(step(slot, position(lst, node)) for slot, lst, node in chain)


def _moves_for(doc: Document, chain: Chain, dest_chain: Chain, slot: str, dest_list: list,
               anchor: Node | None, done: list[Move]) -> None:
    """Do the Move (and, if needed, a preparatory reorder) putting one source before ``anchor``; append each to ``done``.

    ``Move`` checks its destination before taking the source out and inserts
    after, so the destination path must be the same in both states.  When
    the source precedes an ancestor of the destination in the same list,
    it is first moved to just after that ancestor (one more step in the
    same undo entry), which removes the ambiguity.  Each move joins ``done``
    as soon as it is done, so a refusal half-way is undone completely.
    """
    src_slot, src_list, node = chain[-1]
    for _, lst, ancestor in dest_chain:
        if lst is src_list:
            j = position(lst, ancestor)
            if ancestor is not node and position(lst, node) < j:
                first = Move(locate(chain), locate(chain[:-1]), src_slot, j)
                first.do(doc)
                done.append(first)
            break
    index = len(dest_list) if anchor is None else position(dest_list, anchor)
    if src_list is dest_list:
        i = position(src_list, node)
        if i < index:
            index -= 1
        if i == index:
            return
    move = Move(locate(chain), locate(dest_chain), slot, index)
    move.do(doc)
    done.append(move)

"""Object paths: the one place that parses, formats and orders them.

A path names one object in the tree as a tuple of steps, e.g. ``("3", "m5",
"c1")`` (written ``"3/m5/c1"``): the 4th top-level object, its 6th group
member, that member's 2nd child.  ``"r"`` steps through a Reference to its
target (paths from ``Document.walk(follow_refs=True)``).  Every module that
turns paths into strings, strings into paths, or a place ``(parent, slot,
index)`` into a path calls these functions, so the spelling of a step lives
here only.
"""
from __future__ import annotations

from collections.abc import Iterable

Path = tuple[str, ...]

ROOTS, CHILDREN, MEMBERS = "roots", "children", "members"
REF = "r"  # the step from a Reference to its target
_PREFIX = {CHILDREN: "c", MEMBERS: "m"}
# %-formats of the steps, for loops over many objects where a call per step would show
ROOT_FMT, CHILD_FMT, MEMBER_FMT = "%d", "c%d", "m%d"
STEP_FMT = {ROOTS: ROOT_FMT, CHILDREN: CHILD_FMT, MEMBERS: MEMBER_FMT}
_SLOT = {"c": CHILDREN, "m": MEMBERS}


class PathError(ValueError):
    """A path or step that names no place (empty, ``"x3"``, a reference step where a place is needed)."""


def parse_path(path: Path | str | Iterable[str]) -> Path:
    """A path from its text ``"3/m5/c1"`` (empty parts ignored) or any sequence of steps."""
    if isinstance(path, str):
        return tuple(p for p in path.split("/") if p)
    return tuple(path)


def format_path(path: Iterable[str]) -> str:
    """The text of a path: ``"3/m5/c1"`` (the empty path gives ``""``)."""
    return "/".join(path)


def step(slot: str, index: int) -> str:
    """The step naming the ``index``-th object of a slot (``"roots"``, ``"children"`` or ``"members"``)."""
    if slot == ROOTS:
        return str(index)
    return f"{_PREFIX[slot]}{index}"


def parse_step(s: str) -> tuple[str, int]:
    """(slot, index) of one step; ``"r"`` gives ``("r", 0)``; anything else raises :class:`PathError`."""
    if s.isdigit():
        return ROOTS, int(s)
    if s == REF:
        return REF, 0
    if len(s) > 1 and s[0] in _SLOT and s[1:].isdigit():
        return _SLOT[s[0]], int(s[1:])
    raise PathError(f"bad path step {s!r}")


def join_path(parent: Path, slot: str, index: int) -> Path:
    """The path of the ``index``-th object of ``parent``'s ``slot`` (``"roots"``: top level, parent ignored)."""
    if slot == ROOTS:
        return (str(index),)
    return tuple(parent) + (step(slot, index),)


def split_path(path: Path) -> tuple[Path, str, int]:
    """(parent path, slot, index) of the place a path names; raises :class:`PathError` for no place."""
    if not path:
        raise PathError("the empty path names no object")
    last = path[-1]
    try:
        slot, index = parse_step(last)
    except PathError:
        raise PathError(f"cannot edit through the step {last!r}") from None
    if slot == REF:
        raise PathError(f"cannot edit through the step {last!r}")
    return (() if slot == ROOTS else tuple(path[:-1])), slot, index


def order_key(path: Iterable[str]) -> tuple:
    """Sort key putting paths in document order: parents first, children before members, numbers numerically.

    A malformed step sorts after every good one rather than raising, so a
    stale path from elsewhere never breaks a sort.
    """
    out = []
    for s in path:
        if s.isdigit():
            out.append((0, int(s)))
        elif len(s) > 1 and s[0] in _SLOT and s[1:].isdigit():
            out.append((0 if s[0] == "c" else 1, int(s[1:])))
        else:
            out.append((2, 0) if s == REF else (3, 0))
    return tuple(out)


def sort_paths(paths: Iterable[Iterable[str]], reverse: bool = False) -> list[Path]:
    """Distinct paths in document order (``reverse``: later objects first, so earlier paths stay valid)."""
    return sorted({tuple(p) for p in paths}, key=order_key, reverse=reverse)


def is_within(path: Path, ancestor: Path) -> bool:
    """Whether ``path`` is ``ancestor`` itself or lies inside its subtree."""
    return len(path) >= len(ancestor) and tuple(path[:len(ancestor)]) == tuple(ancestor)


def outermost(paths: Iterable[Iterable[str]]) -> list[Path]:
    """Distinct paths in document order without those inside another (they come along with it)."""
    out: list[Path] = []
    for p in sort_paths(paths):
        if not out or not is_within(p, out[-1]):  # sorted: an ancestor comes right before its subtree
            out.append(p)
    return out

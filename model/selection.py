"""What the user has selected, as a data model that reports differences.

Selection is by *path* (an instance in the tree), not by node: a referenced
object drawn at two places can be selected at one of them.  Listeners get the
paths added and removed by each change, so the tree and the 3D view update
only what changed (usdview's selection model works the same way).  A selected
*part* (face, edge or vertex of one object) rides along for picking.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterable

Path = tuple[str, ...]
Listener = Callable[[tuple[Path, ...], tuple[Path, ...]], None]


@dataclass(frozen=True)
class PartRef:
    """One face, edge or vertex of the object at ``path`` (3DMF numbering)."""

    path: Path
    kind: str  # "face" | "edge" | "vertex"
    index: int


class Selection:
    def __init__(self) -> None:
        self._paths: list[Path] = []
        self._parts: tuple[PartRef, ...] = ()
        self._listeners: list[Listener] = []
        self._part_listeners: list[Callable[[PartRef | None], None]] = []

    # -- reading ---------------------------------------------------------------------
    @property
    def paths(self) -> tuple[Path, ...]:
        """Selected paths in the order they were selected."""
        return tuple(self._paths)

    @property
    def current(self) -> Path | None:
        """The most recently selected path (what the property panel shows first)."""
        return self._paths[-1] if self._paths else None

    @property
    def part(self) -> PartRef | None:
        """The picked part (the first, when a box selected several)."""
        return self._parts[0] if self._parts else None

    @property
    def parts(self) -> tuple[PartRef, ...]:
        return self._parts

    def __contains__(self, path: Path) -> bool:
        return tuple(path) in self._paths

    def __len__(self) -> int:
        return len(self._paths)

    def __iter__(self):
        return iter(tuple(self._paths))

    # -- changing ------------------------------------------------------------------
    def set(self, paths: Iterable[Path]) -> None:
        new = _unique(paths)
        old = self._paths
        if new == old:
            return
        self._paths = new
        old_set, new_set = set(old), set(new)
        self._emit(tuple(p for p in new if p not in old_set), tuple(p for p in old if p not in new_set))

    def add(self, paths: Iterable[Path]) -> None:
        self.set(self._paths + [tuple(p) for p in paths])

    def remove(self, paths: Iterable[Path]) -> None:
        gone = {tuple(p) for p in paths}
        self.set([p for p in self._paths if p not in gone])

    def toggle(self, path: Path) -> None:
        path = tuple(path)
        self.remove([path]) if path in self._paths else self.add([path])

    def clear(self) -> None:
        self.set([])
        self.set_part(None)

    def retain(self, keep: Callable[[Path], bool]) -> None:
        """Drop paths that no longer name an object (after a delete or move)."""
        self.set([p for p in self._paths if keep(p)])
        if self._parts and not all(keep(p.path) for p in self._parts):
            self.set_parts([p for p in self._parts if keep(p.path)])

    def set_part(self, part: PartRef | None) -> None:
        self.set_parts(() if part is None else (part,))

    def set_parts(self, parts) -> None:
        """Faces, edges or vertices picked (a click gives one, a box several); listeners get the first."""
        parts = tuple(parts)
        if parts == self._parts:
            return
        self._parts = parts
        for listener in list(self._part_listeners):
            listener(self.part)

    # -- listening --------------------------------------------------------------------
    def connect(self, listener: Listener) -> None:
        """``listener(added, removed)`` after every change."""
        self._listeners.append(listener)

    def disconnect(self, listener: Listener) -> None:
        self._listeners.remove(listener)

    def connect_part(self, listener: Callable[[PartRef | None], None]) -> None:
        self._part_listeners.append(listener)

    def _emit(self, added: tuple[Path, ...], removed: tuple[Path, ...]) -> None:
        for listener in list(self._listeners):
            listener(added, removed)


def _unique(paths: Iterable[Path]) -> list[Path]:
    seen: set[Path] = set()
    out: list[Path] = []
    for p in paths:
        p = tuple(p)
        if p not in seen:
            seen.add(p)
            out.append(p)
    return out

"""What the user has selected, as a data model that reports differences.

Selection is by *path* (an instance in the tree), not by node: a referenced
object drawn at two places can be selected at one of them.  Listeners get the
paths added and removed by each change, so the tree and the 3D view update
only what changed (usdview's selection model works the same way).  A selected
*part* (face, edge or vertex of one object) rides along for picking.

Changes made inside :meth:`Selection.batch` are reported once, at the end,
as one (added, removed) difference against the state before the batch, so
a click that sets paths and a part is one signal, not two or three.  The
click rules (Ctrl toggles, Shift adds, a plain click replaces, empty space
clears) live here too, as :func:`click_result`, so every view applies the
same ones and they are tested without Qt.
"""
from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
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


_MISSING = object()


class Selection:
    """Selected paths (ordered, unique) and parts, reporting (added, removed) differences to listeners.

    ``resolve(path)`` (the object a path names now, or None) lets the
    selection remember which object each path named when it was selected,
    so :meth:`drop_stale` can tell, after a structural edit, a path that
    still names its object from one that now names another.
    """

    def __init__(self, resolve: Callable[[Path], object] | None = None) -> None:
        self._resolve = resolve
        self._nodes: dict[Path, object] = {}  # path -> what it named when selected
        self._paths: list[Path] = []
        self._parts: tuple[PartRef, ...] = ()
        self._listeners: list[Listener] = []
        self._part_listeners: list[Callable[[PartRef | None], None]] = []
        self._depth = 0  # open batch() blocks
        self._before: tuple[list[Path], tuple[PartRef, ...]] | None = None  # state when the outer batch opened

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
        added, removed = tuple(p for p in new if p not in old_set), tuple(p for p in old if p not in new_set)
        for path in removed:
            self._nodes.pop(path, None)
        if self._resolve is not None:
            for path in added:
                self._nodes[path] = self._resolve(path)
        self._emit(added, removed)

    def add(self, paths: Iterable[Path]) -> None:
        self.set(self._paths + [tuple(p) for p in paths])

    def remove(self, paths: Iterable[Path]) -> None:
        gone = {tuple(p) for p in paths}
        self.set([p for p in self._paths if p not in gone])

    def toggle(self, path: Path) -> None:
        path = tuple(path)
        self.remove([path]) if path in self._paths else self.add([path])

    def clear(self) -> None:
        with self.batch():
            self.set([])
            self.set_part(None)

    def retain(self, keep: Callable[[Path], bool]) -> None:
        """Drop paths that no longer name an object (after a delete or move)."""
        self.set([p for p in self._paths if keep(p)])
        if self._parts and not all(keep(p.path) for p in self._parts):
            self.set_parts([p for p in self._parts if keep(p.path)])

    def drop_stale(self) -> None:
        """After a structural edit: drop paths (and parts) that now name another object or nothing.

        A path that merely kept naming its object stays, even though other
        paths shifted around it; without ``resolve`` nothing is dropped.
        """
        if self._resolve is None:
            return
        resolve, nodes = self._resolve, self._nodes
        with self.batch():
            self.retain(lambda p: resolve(p) is nodes.get(p, _MISSING))

    def set_part(self, part: PartRef | None) -> None:
        self.set_parts(() if part is None else (part,))

    def set_parts(self, parts) -> None:
        """Faces, edges or vertices picked (a click gives one, a box several); listeners get the first."""
        parts = tuple(parts)
        if parts == self._parts:
            return
        self._parts = parts
        self._emit_part()

    # -- listening --------------------------------------------------------------------
    def connect(self, listener: Listener) -> None:
        """``listener(added, removed)`` after every change."""
        self._listeners.append(listener)

    def disconnect(self, listener: Listener) -> None:
        self._listeners.remove(listener)

    def connect_part(self, listener: Callable[[PartRef | None], None]) -> None:
        self._part_listeners.append(listener)

    @contextmanager
    def batch(self) -> Iterator[Selection]:
        """Report every change made in the block as one (added, removed) diff and one parts change at its end.

        Blocks nest; only the outermost reports.  Nothing is reported when the
        block ends where it began.
        """
        if self._depth == 0:
            self._before = (list(self._paths), self._parts)
        self._depth += 1
        try:
            yield self
        finally:
            self._depth -= 1
            if self._depth == 0:
                old, old_parts = self._before
                self._before = None
                old_set, new_set = set(old), set(self._paths)
                added = tuple(p for p in self._paths if p not in old_set)
                removed = tuple(p for p in old if p not in new_set)
                if added or removed:
                    self._emit(added, removed)
                if self._parts != old_parts:
                    self._emit_part()

    def click(self, path: Path | None, part: PartRef | None = None, toggle: bool = False, extend: bool = False) -> None:
        """Apply a click on ``path`` (None: empty space) with Ctrl (``toggle``) or Shift (``extend``) held: one report."""
        paths, parts = click_result(self._paths, self._parts, path, part, toggle, extend)
        with self.batch():
            self.set(paths)
            self.set_parts(parts)

    def select_box(self, paths: Iterable[Path], parts: Iterable[PartRef] = (), extend: bool = False) -> None:
        """What a rubber band caught (Shift: added to the selection); one report."""
        with self.batch():
            self.set([*self._paths, *paths] if extend else paths)
            self.set_parts(parts)

    def _emit(self, added: tuple[Path, ...], removed: tuple[Path, ...]) -> None:
        if self._depth:
            return  # the batch reports the whole difference when it ends
        for listener in list(self._listeners):
            listener(added, removed)

    def _emit_part(self) -> None:
        if self._depth:
            return
        for listener in list(self._part_listeners):
            listener(self.part)


def click_result(paths: Iterable[Path], parts: Iterable[PartRef], path: Path | None, part: PartRef | None,
                 toggle: bool = False, extend: bool = False) -> tuple[list[Path], list[PartRef]]:
    """The (paths, parts) a click leaves selected, given what was selected before.

    * empty space (``path`` None): clears, unless Ctrl or Shift is held;
    * a part with Ctrl: toggles it among the selected parts; with Shift: adds
      it; its object joins the selection while any part is selected;
    * an object with Ctrl: toggles it; with Shift: adds it (parts dropped);
    * a plain click: just that object, with its part.
    """
    paths, parts = [tuple(p) for p in paths], list(parts)
    if path is None:
        return (paths, parts) if toggle or extend else ([], [])
    path = tuple(path)
    if part is not None and (toggle or extend):
        if part in parts and toggle:
            parts.remove(part)
        elif part not in parts:
            parts.append(part)
        if parts and path not in paths:
            paths.append(path)
        return paths, parts
    if toggle:
        return ([p for p in paths if p != path] if path in paths else [*paths, path]), []
    if extend:
        return [*paths, path], []
    return [path], [] if part is None else [part]


def _unique(paths: Iterable[Path]) -> list[Path]:
    seen: set[Path] = set()
    out: list[Path] = []
    for p in paths:
        p = tuple(p)
        if p not in seen:
            seen.add(p)
            out.append(p)
    return out

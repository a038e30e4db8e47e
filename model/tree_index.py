"""The object tree as rows, and a flat index of it for searching: what the tree view shows, without Qt.

Rows under a parent are the node's ``children`` followed by a group's
``members`` (top level: ``doc.roots``), exactly the steps of a path; a
reference is a leaf (its target is shown where it is defined).  The flat
index lists every object in file order with its parent's position, so a
search over 100k objects costs a few milliseconds and paths are only made
for the matches someone looks at.
"""
from __future__ import annotations

from itertools import repeat
from operator import attrgetter

import numpy as np

from .document import Document
from .node import Node, Ref
from .paths import CHILD_FMT, MEMBER_FMT, ROOT_FMT, Path


def rows_of(node: Node | None) -> list[Node]:
    """The rows under a node: its children, then a group's members (a reference is a leaf)."""
    if isinstance(node, Ref):
        return []
    if node.members is not None:
        return node.children + node.members
    return list(node.children)


def row_step(node: Node | None, row: int) -> str:
    """The path step of the ``row``-th row under ``node`` (None: the top level)."""
    if node is None:
        return ROOT_FMT % row
    nc = len(node.children)
    return CHILD_FMT % row if row < nc else MEMBER_FMT % (row - nc)


def position(lst: list, node: Node) -> int:
    """Index of ``node`` itself in ``lst`` (by identity, even when an equal node comes first); ValueError if absent."""
    i = lst.index(node)
    if lst[i] is node:
        return i
    for k, n in enumerate(lst):
        if n is node:
            return k
    raise ValueError("node is not in the list")


def find_definition(doc: Document, target: Node) -> Path | None:
    """Where ``target`` itself (not a reference to it) sits in the tree.

    A node object lives in exactly one list, so the first list holding it is
    its definition; ``list.index`` compares by identity in C, which keeps a
    100k-member group cheap.
    """
    stack: list[tuple[Path, list[Node], str]] = [((), doc.roots, ROOT_FMT)]
    while stack:
        prefix, nodes, fmt = stack.pop()
        try:
            i = nodes.index(target)
        except ValueError:
            pass
        else:
            if nodes[i] is target:
                return prefix + (fmt % i,)
        for i, n in enumerate(nodes):
            if (n.children or n.members) and not isinstance(n, Ref):
                p = prefix + (fmt % i,)
                if n.children:
                    stack.append((p, n.children, CHILD_FMT))
                if n.members:
                    stack.append((p, n.members, MEMBER_FMT))
    return None


class FlatIndex:
    """Every object of a document in file order, with its parent's position, for the filter.

    Runs of objects without children are copied in bulk, and paths are only
    made for the matches the user looks at, so indexing 100k objects takes
    tens of milliseconds and each search a few.  The index is a snapshot:
    make a new one after the document's structure changes.
    """

    def __init__(self, doc: Document):
        nodes: list[Node] = []
        parents: list[int] = []  # position of the parent object, -1 at the top level
        rows: list[int] = []  # row under the parent (children, then members)
        self.nodes, self.parents, self.rows = nodes, parents, rows
        self._paths: dict[int, Path] = {}
        self._where: dict[int, int] | None = None
        self._codes: np.ndarray | None = None

        def scan(lst: list[Node], parent: int) -> None:
            prev = 0
            for b in [i for i, n in enumerate(lst) if (n.children or n.members) and not isinstance(n, Ref)]:
                base = len(nodes) - prev
                nodes.extend(lst[prev:b + 1])
                parents.extend(repeat(parent, b + 1 - prev))
                rows.extend(range(prev, b + 1))
                scan(rows_of(lst[b]), base + b)
                prev = b + 1
            nodes.extend(lst[prev:])
            parents.extend(repeat(parent, len(lst) - prev))
            rows.extend(range(prev, len(lst)))

        scan(doc.roots, -1)

    def __len__(self) -> int:
        return len(self.nodes)

    def path(self, i: int) -> Path:
        """The path of the ``i``-th object (made on first request, then kept)."""
        cached = self._paths.get(i)
        if cached is not None:
            return cached
        steps = []
        k = i
        while k >= 0:
            parent = self.parents[k]
            steps.append(row_step(None if parent < 0 else self.nodes[parent], self.rows[k]))
            k = parent
        path = self._paths[i] = tuple(reversed(steps))
        return path

    def position(self, node: Node) -> int | None:
        """Where an object is in the flat list (None if not indexed)."""
        if self._where is None:
            self._where = {id(n): i for i, n in enumerate(self.nodes)}
        return self._where.get(id(node))

    def _tables(self) -> None:
        """Type code per object (numpy) plus the few labelled and unknown objects, made at the first search."""
        kinds = list(map(attrgetter("type"), self.nodes))  # C loops: ~10 ms per 100k objects
        types = {t: code for code, t in enumerate(dict.fromkeys(kinds))}
        self._codes = np.fromiter(map(types.__getitem__, kinds), np.int32, len(kinds))
        self._types = types
        labels = list(map(attrgetter("label"), self.nodes))
        self._labels = [(i, text.lower()) for i, text in enumerate(labels) if text]
        unknown = types.get(None)
        self._unknown = [] if unknown is None else [
            (i, self.nodes[i].type_name.lower()) for i in np.flatnonzero(self._codes == unknown).tolist()]

    def search(self, needle: str) -> list[int]:
        """Positions of objects whose type name or label contains ``needle`` (case-insensitive), in file order."""
        needle = needle.strip().lower()
        if not needle:
            return []
        if self._codes is None:
            self._tables()
        codes = [c for t, c in self._types.items() if t is not None and needle in t.name.lower()]
        hits = np.flatnonzero(np.isin(self._codes, codes)) if codes else np.empty(0, np.intp)
        extra = [i for i, text in self._labels if needle in text] + [i for i, text in self._unknown if needle in text]
        if extra:
            hits = np.union1d(hits, np.asarray(extra, np.intp))
        return hits.tolist()

    def search_paths(self, needle: str) -> list[Path]:
        """Paths of the matches of :meth:`search` (for scripts; the tree makes only the paths it shows)."""
        return [self.path(i) for i in self.search(needle)]

"""The object tree as rows, and a flat index of it for searching: what the tree view shows, without Qt.

Rows under a parent are the node's ``children`` followed by a group's
``members`` (top level: ``doc.roots``), exactly the steps of a path; a
reference is a leaf (its target is shown where it is defined).  The flat
index lists every object in file order with its parent's position, so a
search over 100k objects costs a few milliseconds and paths are only made
for the matches someone looks at.
"""
from __future__ import annotations

from dataclasses import dataclass
from collections import Counter
from itertools import repeat
from operator import attrgetter

import numpy as np

from .document import Document
from .node import Node, Ref
from .paths import CHILD_FMT, MEMBER_FMT, ROOT_FMT, Path, format_path
from .summary import describe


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


def node_text(node: Node, definition: Path | None = None) -> str:
    """What a row shows: type, label, a short summary; a reference names its target and where it is defined."""
    if isinstance(node, Ref):
        t = node.target
        if t is None:
            return f"Reference → unresolved #{node.ref_id}"
        where = f"defined at {format_path(definition)}" if definition else "not defined in this document"
        return f"Reference → {t.type_name}{_label(t)} ({where})"
    if node.members is not None:
        cached = _TEXTS.get(id(node))
        if cached is not None and cached[0] is node:
            return cached[1]
        text, via_ref = _group_text(node)
        _TEXTS[id(node)] = (node, text, via_ref)
        return text
    summary = describe(node)
    return f"{node.type_name}{_label(node)}" + (f" — {summary}" if summary else "")


def _label(node: Node) -> str:
    return f" '{node.label}'" if node.label else ""


#: id(group) -> (group, row text): a group's text sums its whole subtree, so it is made once per node and
#: kept until :func:`forget_texts` (the Session calls it on every change event and on a new document).
_TEXTS: dict[int, tuple[Node, str, bool]] = {}  # (group, text, reaches geometry through a Reference)
NAME_ELEMENT = "Apple Computer, Inc.:NameElement"


def forget_texts(doc: Document | None = None, paths=None) -> None:
    """Drop cached group row texts: all of them, or (``doc`` and changed ``paths``) those a change can alter.

    A change alters the counts of the groups along its path, and of any
    group that reaches geometry through a Reference (those are dropped too,
    since what they reach is not on the path).
    """
    if doc is None or paths is None or len(paths) > 1000:
        _TEXTS.clear()
        return
    for path in paths:
        for i in range(1, len(path) + 1):
            try:
                _TEXTS.pop(id(doc.node_at(path[:i])), None)
            except (KeyError, IndexError, ValueError):
                break
    for key in [k for k, (_, _, via_ref) in _TEXTS.items() if via_ref]:
        del _TEXTS[key]


def name_of(node: Node) -> str | None:
    """The name a person gave ``node``: its NameElement's string (UTF-8, else Mac Roman), else None."""
    for child in node.children:
        if child.type is None or child.type.name != NAME_ELEMENT:
            continue
        for s in child.children:
            value = s.fields.get("string") if s.type is not None else None
            if isinstance(value, (bytes, bytearray)):
                raw = bytes(value).split(b"\0", 1)[0]
                try:
                    return raw.decode("utf-8")
                except UnicodeDecodeError:
                    return raw.decode("mac_roman")
            if isinstance(value, str):
                return value
    return None


def geometry_counts(node: Node) -> tuple[dict[str, int], int]:
    """(geometries by type name, triangles) under a group, references followed once (see :func:`_counts`)."""
    kinds, triangles, _ = _counts(node)
    return kinds, triangles


def _counts(node: Node) -> tuple[dict[str, int], int, bool]:
    """(geometries by type name, triangles) under a group, references followed once.

    Triangles are the TriMeshes' ``numTriangles`` plus one per Triangle: the
    numbers a modder compares with the game's budget; other geometry is
    counted but not tessellated here (that would cost a scene evaluation).
    Each member list is tallied by type in C (``Counter`` over the types), so
    a group of 100k meshes costs tens of milliseconds, once per node.
    """
    kinds: dict[str, int] = {}
    triangles = 0
    via_ref = False
    seen: set[int] = set()
    # (list, positions of its nested groups and references, next such position, start of the next run):
    # the runs between them are tallied in bulk, nested ones entered in file order (the first geometry comes first)
    work: list[tuple[list[Node], list[int], int, int]] = []

    def nested(lst: list[Node]) -> list[int]:
        return [k for k, m in enumerate(lst) if m.members or isinstance(m, Ref)]

    if node.members:
        work.append((node.members, nested(node.members), 0, 0))
    while work:
        lst, nests, k, start = work.pop()
        end = nests[k] if k < len(nests) else len(lst)
        triangles += _tally(lst[start:end], kinds)
        if k >= len(nests):
            continue
        work.append((lst, nests, k + 1, end + 1))
        m = lst[end]
        if isinstance(m, Ref):
            via_ref = True
            m = m.target
            if m is None or id(m) in seen:
                continue
            seen.add(id(m))
            triangles += _tally([m], kinds)
        if m.members:
            work.append((m.members, nested(m.members), 0, 0))
    return kinds, triangles, via_ref


def _tally(run: list[Node], kinds: dict[str, int]) -> int:
    """Add a run of objects' geometry to ``kinds`` by type (counted in C); returns their triangles."""
    triangles = 0
    if len(run) < 16:  # a model's few meshes: a plain loop beats making a Counter
        for m in run:
            t = m.type
            if t is not None and t.category == "geometry":
                kinds[t.name] = kinds.get(t.name, 0) + 1
                if t.name in ("TriMesh", "Triangle"):
                    triangles += _triangles([m])
        return triangles
    for t, c in Counter(map(attrgetter("type"), run)).items():
        if t is not None and t.category == "geometry":
            kinds[t.name] = kinds.get(t.name, 0) + c
            if t.name in ("TriMesh", "Triangle"):
                triangles += _triangles([m for m in run if m.type is t])
    return triangles


def _triangles(nodes: list[Node]) -> int:
    """Triangles of TriMeshes (their ``numTriangles``) and Triangles (one each) among ``nodes``."""
    total = 0
    for n in nodes:
        if n.type is None:
            continue
        if n.type.name == "Triangle":
            total += 1
        elif n.type.name == "TriMesh":
            count = n.fields.get("numTriangles")
            total += int(count) if isinstance(count, (int, np.integer)) else 0
    return total


def _plural(word: str, n: int) -> str:
    if n == 1:
        return word
    return word + ("es" if word.endswith(("s", "sh", "ch", "x")) else "s")


def _group_text(node: Node) -> tuple[str, bool]:
    """``DisplayGroup 'Ant' — 3 TriMeshes, 1,204 triangles`` or ``DisplayGroup — TriMesh ×3, 1,204 triangles``.

    Named (NameElement, else label): the name and how many geometries;
    unnamed: named by its first geometry type (and the next one), so a bank
    of models reads as a list of what each model is.
    """
    kinds, triangles, via_ref = _counts(node)
    name = name_of(node) or node.label
    head = f"{node.type_name} '{name}'" if name else node.type_name
    if not kinds:
        summary = describe(node)
        return head + (f" — {summary}" if summary else (" — empty" if not node.members else "")), via_ref
    total = sum(kinds.values())
    if name:
        only = next(iter(kinds)) if len(kinds) == 1 else None
        parts = [f"{total:,} {_plural(only, total) if only else ('geometry' if total == 1 else 'geometries')}"]
    else:
        listed = list(kinds.items())
        parts = [", ".join(f"{k} ×{v:,}" for k, v in listed[:2])]
        rest = sum(v for _, v in listed[2:])
        if rest:
            parts[0] += f" + {rest:,} more"
    if triangles:
        parts.append(f"{triangles:,} {_plural('triangle', triangles)}")
    return f"{head} — {', '.join(parts)}", via_ref


_DRAWN = frozenset({"geometry", "group"})


def isolating_hidden(doc: Document, paths: list[Path]) -> set[Path]:
    """The hidden set that shows only ``paths`` (and what is inside them): every sibling along their ancestry.

    Only the rows next to the kept paths are listed (a model bank of N
    models isolating one hides N-1 paths), never the whole tree.
    """
    keep = {tuple(p) for p in paths}
    ancestors: set[Path] = set()
    for p in keep:
        for i in range(len(p)):
            a = p[:i]
            if not any(a[:k] in keep for k in range(1, len(a) + 1)):
                ancestors.add(a)
    hidden: set[Path] = set()
    for a in ancestors:
        if a:
            node = doc.node_at(a)
            rows = rows_of(node)
        else:
            node, rows = None, doc.roots
        for r, row in enumerate(rows):
            if not (isinstance(row, Ref) or (row.type is not None and row.type.category in _DRAWN)):
                continue  # a transform, style or attribute draws nothing itself: hiding it would only mislead the tree
            child = a + (row_step(node, r),)
            if child not in keep and child not in ancestors:
                hidden.add(child)
    return hidden


@dataclass(frozen=True)
class RowDiff:
    """How a list of rows changed, as a view can announce it: one row moved, or one run removed and one inserted.

    ``move`` is (old row, destination row as Qt counts it: before the move)
    or None; otherwise ``removed`` (start, stop) of old rows go and then
    ``inserted`` (start, stop) of new rows come.
    """

    move: tuple[int, int] | None
    removed: tuple[int, int]
    inserted: tuple[int, int]


def row_diff(old: list, new: list) -> RowDiff:
    """The smallest announcement turning rows ``old`` into ``new`` (compared by identity).

    The common head and tail are kept; a single row moving within the
    changed run is a move (its subtree stays expanded); a chunk window that
    slid along its list removes and inserts only the few rows at its ends.
    """
    n_old, n_new = len(old), len(new)
    lim = min(n_old, n_new)
    p = 0
    while p < lim and old[p] is new[p]:
        p += 1
    s = 0
    while s < lim - p and old[n_old - 1 - s] is new[n_new - 1 - s]:
        s += 1
    old_mid, new_mid = old[p:n_old - s], new[p:n_new - s]
    if n_old == n_new and len(old_mid) >= 2:
        if old_mid[0] is new_mid[-1] and old_mid[1:] == new_mid[:-1]:
            return RowDiff((p, n_old - s), (p, p), (p, p))  # row p went to the end of the changed run
        if old_mid[-1] is new_mid[0] and old_mid[:-1] == new_mid[1:]:
            return RowDiff((n_old - s - 1, p), (p, p), (p, p))
    shifted = _shift(old, new) if len(old_mid) > 2 else None
    if shifted is not None:
        return RowDiff(None, *shifted)
    return RowDiff(None, (p, n_old - s), (p, n_new - s))


def _shift(old: list, new: list) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """(removed old rows, inserted new rows) when ``new`` is ``old`` slid along by a few rows, else None.

    Inserting at the front of a long group shifts every chunk after it by
    one object; this says "one row out at the end, one in at the start"
    instead of replacing the whole chunk (which would lose its expanded rows).
    """
    n_old, n_new = len(old), len(new)
    if not old or not new:
        return None
    try:
        d = position(new, old[0])  # rows came in at the front
    except ValueError:
        d = -1
    if 0 < d and n_new - d <= n_old and new[d:] == old[:n_new - d]:
        return (n_new - d, n_old), (0, d)
    try:
        d = position(old, new[0])  # rows went out at the front
    except ValueError:
        d = -1
    if 0 < d and n_old - d <= n_new and old[d:] == new[:n_old - d]:
        return (0, d), (n_old - d, n_new)
    return None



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

"""The document's object tree as a lazy Qt item model (plus a flat model for filter results).

Rows under a parent are the node's ``children`` followed by a group's
``members`` (top level: ``doc.roots``), exactly the steps of a model path.
Nothing is computed up front: a parent's rows are looked at the first time
Qt asks for them, and only the rows Qt paints are formatted.

Index ids.  Every index carries, as ``internalId``, the key of an *entry* for
its parent: the parent node, the entry of its own parent, and a snapshot of
the rows as Qt last saw them.  Rows themselves need no entry, so a group with
100k members costs one entry and one list copy.  Entries are keyed by node
identity (not by path), so rows that merely shift when a sibling is inserted
keep their expanded and selected state.

Long lists.  QTreeView asks the model three or four questions per row it
lays out (about 25 µs from Python), so a list of more than ``CHUNK`` objects
shows as rows standing for ``CHUNK`` objects each ("m0 … m999  (1000
objects)"): expanding a 100k-member group lays out 100 rows, and revealing
any member lays out one chunk.

Updates.  A command changes the document first and tells us afterwards, so the
snapshots are what Qt believes; :meth:`DocumentTreeModel.sync` compares every
snapshot with the document and emits the matching remove/insert/move
signals.  Drops never move Qt rows: the model plans them
(:func:`threedmf.model.drop.plan_drop`, which asks the rule book) and the
tree pushes the planned ``Move`` commands.  The rows, the flat search index
and path order are model code too (:mod:`threedmf.model.tree_index`,
:mod:`threedmf.model.paths`); this module only adapts them to Qt.
"""
from __future__ import annotations

import json
import os
from bisect import bisect_left
from collections.abc import Iterable
from typing import Any

from PySide6.QtCore import QAbstractItemModel, QAbstractTableModel, QByteArray, QMimeData, QModelIndex, QObject, Qt
from PySide6.QtGui import QBrush, QColor

from threedmf.model.commands import CommandError
from threedmf.model.drop import drop_refusal, plan_drop
from threedmf.model.node import Node, Ref
from threedmf.model.paths import CHILD_FMT, MEMBER_FMT, ROOT_FMT, Path, format_path, order_key, parse_path, parse_step
from threedmf.model.tree_index import (FlatIndex, find_definition, node_text, position, row_diff, row_step,  # noqa: F401
                                       rows_of)

from .icons import category_icon
from .session_api import SessionAPI

MIME_TYPE = "application/x-3dmf-studio-paths"
PATH_ROLE = Qt.ItemDataRole.UserRole + 1  # the row's path as "0/m3/c1"
NAME, VISIBLE = 0, 1
CHUNK = 1000  # a longer list shows as rows of CHUNK objects each
_HEADERS = ("Object", "Shown")
_DISPLAY, _DECORATION, _TOOLTIP, _FOREGROUND, _CHECK = (
    Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.DecorationRole, Qt.ItemDataRole.ToolTipRole,
    Qt.ItemDataRole.ForegroundRole, Qt.ItemDataRole.CheckStateRole)
_F = Qt.ItemFlag


class _Bucket:
    """A stand-in row for ``CHUNK`` consecutive rows of a long list (the same object on every sync)."""

    __slots__ = ("k",)

    def __init__(self, k: int):
        self.k = k


class _Entry:
    """A parent whose rows Qt has seen: the snapshot Qt believes in, and where the parent sits.

    ``node`` is a Node, None for the top level, or a :class:`_Bucket` for a
    slice of its parent's rows.  A node entry with more than ``CHUNK`` rows
    shows buckets as its rows (``bucketed``).
    """

    __slots__ = ("bucketed", "dead", "hint", "key", "nc", "node", "parent", "rows", "tokens")

    def __init__(self, key: int, node, parent: _Entry | None, hint: int):
        self.key = key
        self.node = node
        self.parent = parent
        self.rows: list = []
        self.nc = len(node.children) if isinstance(node, Node) and not isinstance(node, Ref) else 0
        self.hint = hint  # last known row of node under parent
        self.dead = False
        self.tokens: list[_Bucket] = []
        self.bucketed = False

    @property
    def is_bucket(self) -> bool:
        return isinstance(self.node, _Bucket)

    def set_rows(self, rows: list) -> None:
        self.rows = rows
        self.bucketed = bool(rows) and isinstance(rows[0], _Bucket)

    def full_step(self, i: int) -> str:
        """Path step of the ``i``-th object under this node (children, then members)."""
        if self.parent is None:
            return ROOT_FMT % i
        return CHILD_FMT % i if i < self.nc else MEMBER_FMT % (i - self.nc)

    def full_row(self, step: str) -> int | None:
        """The row (children, then members) a path step names under this node; None if it names none."""
        try:
            slot, i = parse_step(step)
        except ValueError:
            return None
        if self.parent is None:
            return i if slot == "roots" else None
        if slot == "children":
            return i if i < self.nc else None
        return self.nc + i if slot == "members" else None


class DocumentTreeModel(QAbstractItemModel):
    """``session.doc`` as rows: name (column 0) and a view-only visibility check box (column 1).

    A list longer than ``CHUNK`` objects (a 100k-member group, 100k top-level
    objects) shows as rows of ``CHUNK`` objects each ("m0 … m999"): QTreeView
    calls the model three or four times per row it lays out, about 25 µs
    from Python, so expanding 100k rows at once would take seconds.
    """

    def __init__(self, session: SessionAPI, parent: QObject | None = None):
        super().__init__(parent)
        self.session = session
        self._defs: dict[int, Path | None] = {}
        self._hover_reason: str | None = None  # last refusal shown while dragging
        self._hover_key: tuple | None = None  # (mime data, drop target) last judged, and its answer
        self._hover_ok = False
        self._clear()
        session.changed.connect(self._on_changed)
        session.replaced.connect(self.reset)
        session.visibility_changed.connect(self._on_visibility)

    # -- entries -------------------------------------------------------------------------
    def _clear(self) -> None:
        self._next_key = 1
        self._hover_key = None
        self._root = _Entry(0, None, None, 0)
        self._entries: dict[int, _Entry] = {0: self._root}
        self._by_node: dict[int, _Entry] = {}
        self._defs.clear()
        self._root.set_rows(self._current_rows(self._root))

    def _full_rows(self, e: _Entry, start: int = 0, stop: int | None = None) -> list[Node]:
        """Objects ``start:stop`` under a node entry as the document has them now (a copy)."""
        if e.parent is None:
            return self.session.doc.roots[start:stop]
        node = e.node
        if isinstance(node, Ref):
            return []
        children, members = node.children, node.members
        if not members:
            return children[start:stop]
        nc = len(children)
        if stop is not None and stop <= nc:
            return children[start:stop]
        if start >= nc:
            return members[start - nc:None if stop is None else stop - nc]
        return children[start:] + members[:None if stop is None else stop - nc]

    def _current_rows(self, e: _Entry) -> list:
        if e.is_bucket:
            k = e.node.k
            return self._full_rows(e.parent, k * CHUNK, (k + 1) * CHUNK)
        count = self._full_count(e)
        if count <= CHUNK:
            return self._full_rows(e)
        n = -(-count // CHUNK)
        while len(e.tokens) < n:
            e.tokens.append(_Bucket(len(e.tokens)))
        return e.tokens[:n]

    def _full_count(self, e: _Entry) -> int:
        if e.parent is None:
            return len(self.session.doc.roots)
        if isinstance(e.node, Ref):
            return 0
        return len(e.node.children) + len(e.node.members or ())

    def _child_entry(self, pe: _Entry, row: int) -> _Entry:
        node = pe.rows[row]
        e = self._by_node.get(id(node))
        if e is None or e.parent is not pe or e.node is not node or e.dead:
            if e is not None:
                e.dead = True  # an old entry from before the node moved; Qt dropped its indexes then
            e = _Entry(self._next_key, node, pe, row)
            self._next_key += 1
            e.set_rows(self._current_rows(e))
            self._entries[e.key] = e
            self._by_node[id(node)] = e
        e.hint = row
        return e

    def _row_in(self, pe: _Entry, e: _Entry) -> int:
        h = e.hint
        rows = pe.rows
        if h < len(rows) and rows[h] is e.node:
            return h
        try:
            h = position(rows, e.node)
        except ValueError:
            return -1
        e.hint = h
        return h

    def _step(self, e: _Entry, row: int) -> str | None:
        """Path step of a row of ``e`` (None for a bucket row, which is no object)."""
        if e.is_bucket:
            return e.parent.full_step(e.node.k * CHUNK + row)
        return None if e.bucketed else e.full_step(row)

    def _entry_index(self, e: _Entry) -> QModelIndex:
        if e.parent is None:
            return QModelIndex()
        row = self._row_in(e.parent, e)
        return self.createIndex(row, 0, e.parent.key) if row >= 0 else QModelIndex()

    def _entry_path(self, e: _Entry) -> Path | None:
        """Path of the object an entry stands for (a bucket: its owner's)."""
        steps = []
        while e.parent is not None:
            row = self._row_in(e.parent, e)
            if row < 0:
                return None
            step = self._step(e.parent, row)
            if step is not None:
                steps.append(step)
            e = e.parent
        return tuple(reversed(steps))

    def _parent_entry(self, index: QModelIndex) -> _Entry | None:
        if not index.isValid():
            return None
        pe = self._entries.get(index.internalId())
        return pe if pe is not None and 0 <= index.row() < len(pe.rows) else None

    def _entry_of(self, index: QModelIndex) -> _Entry | None:
        """The entry whose rows are ``index``'s children (root for an invalid index)."""
        if not index.isValid():
            return self._root
        pe = self._parent_entry(index)
        return None if pe is None else self._child_entry(pe, index.row())

    # -- public queries ----------------------------------------------------------------
    def node_of(self, index: QModelIndex) -> Node | None:
        """The object on a row (None for a "m0 … m999" row)."""
        pe = self._parent_entry(index)
        if pe is None:
            return None
        item = pe.rows[index.row()]
        return None if isinstance(item, _Bucket) else item

    def path_of(self, index: QModelIndex) -> Path | None:
        pe = self._parent_entry(index)
        if pe is None:
            return None
        step = self._step(pe, index.row())
        prefix = self._entry_path(pe) if step is not None else None
        return None if prefix is None else prefix + (step,)

    def index_of(self, path: Path, column: int = 0) -> QModelIndex:
        """The row of a path; a path through a reference (``…/r/…``) gives the Reference row."""
        path = tuple(path)
        if "r" in path:
            path = path[:path.index("r")]
        e, index = self._root, QModelIndex()
        last = len(path) - 1
        for k, s in enumerate(path):
            row = e.full_row(s)
            if row is None:
                return QModelIndex()
            if e.bucketed:
                b, row = divmod(row, CHUNK)
                if b >= len(e.rows):
                    return QModelIndex()
                e = self._child_entry(e, b)
            if not 0 <= row < len(e.rows):
                return QModelIndex()
            index = self.createIndex(row, column if k == last else 0, e.key)
            if k < last:
                e = self._child_entry(e, row)
        return index

    def definition_path(self, path: Path) -> Path | None:
        """Where the target of the Reference at ``path`` is defined (None if ``path`` is no resolved reference)."""
        node = self.session.node_or_none(tuple(path))
        if not isinstance(node, Ref) or node.target is None:
            return None
        return self._definition(node.target)

    def _definition(self, target: Node) -> Path | None:
        key = id(target)
        if key not in self._defs:
            self._defs[key] = find_definition(self.session.doc, target)
        return self._defs[key]

    # -- Qt model interface ------------------------------------------------------------
    def index(self, row: int, column: int, parent: QModelIndex = QModelIndex()) -> QModelIndex:  # noqa: B008
        pe = self._entry_of(parent)
        if pe is None or not 0 <= row < len(pe.rows) or not 0 <= column < 2:
            return QModelIndex()
        return self.createIndex(row, column, pe.key)

    def parent(self, index: QModelIndex = QModelIndex()) -> QModelIndex:  # noqa: B008
        if not index.isValid():
            return QModelIndex()
        pe = self._entries.get(index.internalId())
        return QModelIndex() if pe is None else self._entry_index(pe)

    def rowCount(self, parent: QModelIndex = QModelIndex()) -> int:  # noqa: B008
        if parent.column() > 0:
            return 0
        e = self._entry_of(parent)
        return 0 if e is None else len(e.rows)

    def columnCount(self, parent: QModelIndex = QModelIndex()) -> int:  # noqa: B008
        return 2

    def hasChildren(self, parent: QModelIndex = QModelIndex()) -> bool:  # noqa: B008
        """Answered from the node without making an entry (the view asks this for every row it lays out)."""
        if not parent.isValid():
            return bool(self._root.rows)
        if parent.column() > 0:
            return False
        pe = self._parent_entry(parent)
        if pe is None:
            return False
        node = pe.rows[parent.row()]
        if isinstance(node, _Bucket):
            return True
        e = self._by_node.get(id(node))
        if e is not None and e.parent is pe and not e.dead:
            return bool(e.rows)
        return not isinstance(node, Ref) and bool(node.children or node.members)

    def headerData(self, section: int, orientation, role: int = _DISPLAY) -> Any:
        if orientation == Qt.Orientation.Horizontal and role == _DISPLAY and 0 <= section < 2:
            return _HEADERS[section]
        return None

    def flags(self, index: QModelIndex):
        if not index.isValid():
            return _F.ItemIsDropEnabled
        pe = self._parent_entry(index)
        if pe is None:
            return _F.NoItemFlags
        node = pe.rows[index.row()]
        if isinstance(node, _Bucket):
            return _F.ItemIsEnabled | _F.ItemIsDropEnabled if index.column() == NAME else _F.NoItemFlags
        if index.column() == VISIBLE:
            return _F.ItemIsEnabled | _F.ItemIsSelectable | _F.ItemIsUserCheckable | _F.ItemNeverHasChildren
        flags = _F.ItemIsEnabled | _F.ItemIsSelectable | _F.ItemIsDragEnabled
        if not isinstance(node, Ref):
            flags |= _F.ItemIsDropEnabled
        return flags

    def data(self, index: QModelIndex, role: int = _DISPLAY) -> Any:
        pe = self._parent_entry(index)
        if pe is None:
            return None
        node = pe.rows[index.row()]
        column = index.column()
        if isinstance(node, _Bucket):
            return self._bucket_text(pe, node.k) if role == _DISPLAY and column == NAME else None
        if column == NAME:
            if role == _DISPLAY:
                return node_text(node, self._definition(node.target) if isinstance(node, Ref) and node.target is not None else None)
            if role == _DECORATION:
                return category_icon("reference" if isinstance(node, Ref) else node.category)
            if role == _FOREGROUND:
                return self._hidden_brush(index)
            if role == _TOOLTIP:
                path = self.path_of(index)
                return f"{self.session.doc.describe_path(path)}\n{node_text(node)}" if path else None
            if role == PATH_ROLE:
                path = self.path_of(index)
                return format_path(path) if path else None
            return None
        if role == _CHECK:
            hidden = getattr(self.session, "hidden", None)
            path = self.path_of(index) if hidden else None
            own = path in hidden if path else False
            return Qt.CheckState.Unchecked if own else Qt.CheckState.Checked
        if role == _TOOLTIP:
            return "Shown in the 3D view (view only; the file is not changed)"
        if role == _FOREGROUND:
            return self._hidden_brush(index)
        return None

    def _bucket_text(self, owner: _Entry, k: int) -> str:
        first = k * CHUNK
        last = min(self._full_count(owner), first + CHUNK) - 1
        return f"{owner.full_step(first)} … {owner.full_step(last)}  ({last - first + 1} objects)"

    def _hidden_brush(self, index: QModelIndex):
        if not getattr(self.session, "hidden", True):
            return None  # nothing hidden: skip making a path for every painted row
        path = self.path_of(index)
        if path and self.session.is_hidden(path):
            return QBrush(QColor(150, 150, 150))
        return None

    def setData(self, index: QModelIndex, value: Any, role: int = Qt.ItemDataRole.EditRole) -> bool:
        if role != _CHECK or index.column() != VISIBLE:
            return False
        path = self.path_of(index)
        if path is None:
            return False
        state = value.value if hasattr(value, "value") else int(value)
        self.session.set_hidden(path, state != Qt.CheckState.Checked.value)
        return True

    # -- drag and drop -----------------------------------------------------------------
    def supportedDropActions(self):
        return Qt.DropAction.MoveAction

    def supportedDragActions(self):
        return Qt.DropAction.MoveAction

    def mimeTypes(self) -> list[str]:
        return [MIME_TYPE]

    def _doc_token(self) -> str:
        return f"{os.getpid()}:{id(self.session.doc)}"

    def mime_for_paths(self, paths: Iterable[Path]) -> QMimeData:
        """Drag data naming objects of this document by path."""
        data = QMimeData()
        payload = {"doc": self._doc_token(), "paths": [format_path(p) for p in paths]}
        data.setData(MIME_TYPE, QByteArray(json.dumps(payload).encode()))
        return data

    def mimeData(self, indexes) -> QMimeData:
        paths = {self.path_of(i) for i in indexes if i.isValid()}
        return self.mime_for_paths(sorted((p for p in paths if p), key=order_key))

    def _decode(self, data: QMimeData) -> list[Path] | None:
        if data is None or not data.hasFormat(MIME_TYPE):
            return None
        try:
            payload = json.loads(bytes(data.data(MIME_TYPE)).decode())
        except ValueError:
            return None
        if payload.get("doc") != self._doc_token():
            return None  # dragged from another document: paths would name other objects
        return [parse_path(p) for p in payload.get("paths", []) if isinstance(p, str)]

    def canDropMimeData(self, data, action, row, column, parent) -> bool:
        """Whether the drag may land here: the rule book's answer, so the view offers no drop the rules refuse.

        The reason for a refusal goes to ``session.refused`` (the status bar)
        once per place hovered, so the user sees why while dragging.
        """
        target = self.drop_target(parent, row)
        payload = bytes(data.data(MIME_TYPE)) if data is not None and data.hasFormat(MIME_TYPE) else None
        key = (payload, target)
        if key == self._hover_key:  # the view asks on every mouse move; a drag of 100k paths is decoded once per place
            return self._hover_ok
        paths = self._decode(data) if target is not None else None
        reason = None if paths is None else self.drop_refusal(paths, *target)
        if reason is not None and reason != self._hover_reason:
            self.session.refused.emit(reason)
        self._hover_reason = reason
        self._hover_key, self._hover_ok = key, paths is not None and reason is None
        return self._hover_ok

    def drop_refusal(self, paths: Iterable[Path], parent_path: Path, row: int) -> str | None:
        """Why dropping ``paths`` at ``row`` of ``parent_path`` is refused (None: the rules allow it)."""
        self.sync()
        return drop_refusal(self.session.doc, paths, tuple(parent_path), row)

    def drop_target(self, parent: QModelIndex, row: int) -> tuple[Path, int] | None:
        """(object path, row among its children + members, -1 = onto it) for a Qt drop position."""
        if parent.isValid():
            parent = parent.siblingAtColumn(0)
        e = self._entry_of(parent)
        if e is None:
            return None
        if e.is_bucket:  # between the rows of a bucket, or onto the bucket itself
            owner, row = e.parent, (e.node.k * CHUNK + row if row >= 0 else -1)
        elif e.bucketed:  # between bucket rows
            owner, row = e, (min(row * CHUNK, self._full_count(e)) if row >= 0 else -1)
        else:
            owner = e
        path = self._entry_path(owner)
        return None if path is None else (path, row)

    def dropMimeData(self, data, action, row, column, parent) -> bool:
        if action == Qt.DropAction.IgnoreAction:
            return True
        paths = self._decode(data)
        target = self.drop_target(parent, row)
        if paths is None or target is None:
            return False
        return self.drop_paths(paths, *target)

    def removeRows(self, row: int, count: int, parent: QModelIndex = QModelIndex()) -> bool:  # noqa: B008
        """Qt removes dragged rows after a move drop; the drop's Move command already did that."""
        return False

    def drop_paths(self, paths: Iterable[Path], parent_path: Path, row: int) -> bool:
        """Move the objects at ``paths`` onto ``parent_path`` (``row`` < 0) or before its ``row``-th object.

        ``row`` counts children, then members.  Onto an object means into a
        group's members, else its children.  The moves are tried on the
        document first (each ``Move`` takes paths valid at its own turn,
        after the earlier ones), undone, and pushed as one undoable step; a
        drop the rule book refuses is refused through ``session.refused``
        with its reason.
        """
        self.sync()
        self._hover_reason = self._hover_key = None  # the drag is over: the next one is judged afresh
        try:
            plan = plan_drop(self.session.doc, paths, tuple(parent_path), row)
        except CommandError as exc:
            self.session.refused.emit(str(exc))
            return False
        command = plan.command
        if command is None or not self.session.push(command):
            return False
        self.session.select(plan.landed_paths())
        return True

    # -- updates -----------------------------------------------------------------------
    def reset(self) -> None:
        """A different document: start again from nothing."""
        self.beginResetModel()
        self._clear()
        self.endResetModel()

    def _on_changed(self, change) -> None:
        if change.structure:
            self._hover_key = None  # what a hovered drop means may have changed
            self.sync()
            for path in change.structure:  # parents Qt never expanded: let the view re-ask for an arrow
                index = self.index_of(path) if path else QModelIndex()
                if index.isValid():
                    self.dataChanged.emit(index, index)
        for path in change.fields:
            self._row_changed(tuple(path))

    def _row_changed(self, path: Path) -> None:
        index = self.index_of(path)
        if index.isValid():
            self.dataChanged.emit(index, index.siblingAtColumn(VISIBLE))
        if "r" in path:  # the shared target changed: its definition row too
            i = path.index("r")
            definition = self.definition_path(path[:i])
            if definition:
                self._row_changed(definition + path[i + 1:])

    def _on_visibility(self) -> None:
        self._all_rows_changed()

    def _all_rows_changed(self) -> None:
        for e in list(self._entries.values()):
            if e.rows and not e.dead:
                parent = self._entry_index(e)
                if e.parent is None or parent.isValid():
                    self.dataChanged.emit(self.index(0, 0, parent), self.index(len(e.rows) - 1, 1, parent))

    def sync(self) -> bool:
        """Bring Qt's view of every seen parent in line with the document; True if rows changed."""
        alive = [e for e in self._entries.values() if _alive(e)]
        alive.sort(key=_depth)
        changed = False
        for e in alive:
            if _alive(e) and self._sync_entry(e):
                changed = True
        for key, e in list(self._entries.items()):
            if not _alive(e):
                del self._entries[key]
                if self._by_node.get(id(e.node)) is e:
                    del self._by_node[id(e.node)]
        if changed:
            self._defs.clear()
            self._all_rows_changed()
        return changed

    def _sync_entry(self, e: _Entry) -> bool:
        old, new = e.rows, self._current_rows(e)
        new_nc = len(e.node.children) if isinstance(e.node, Node) and not isinstance(e.node, Ref) else 0
        if len(old) == len(new) and old == new:
            e.nc = new_nc
            return False
        parent = self._entry_index(e)
        if e.parent is not None and not parent.isValid():
            e.dead = True
            return False
        diff = row_diff(old, new)
        if diff.move is not None:
            self.beginMoveRows(parent, diff.move[0], diff.move[0], parent, diff.move[1])
            e.set_rows(new)
            e.nc = new_nc
            self.endMoveRows()
            return True
        (r0, r1), (i0, i1) = diff.removed, diff.inserted
        if r1 > r0:
            self.beginRemoveRows(parent, r0, r1 - 1)
            for node in old[r0:r1]:
                child = self._by_node.get(id(node))
                if child is not None and child.parent is e:
                    child.dead = True
                    del self._by_node[id(node)]
            e.set_rows(old[:r0] + old[r1:])
            self.endRemoveRows()
        if i1 > i0:
            self.beginInsertRows(parent, i0, i1 - 1)
            e.set_rows(new)
            e.nc = new_nc
            self.endInsertRows()
        e.set_rows(new)
        e.nc = new_nc
        return True


def _alive(e: _Entry | None) -> bool:
    while e is not None:
        if e.dead:
            return False
        e = e.parent
    return True


def _depth(e: _Entry) -> int:
    d = 0
    while e.parent is not None:
        d += 1
        e = e.parent
    return d


# -- flat search results --------------------------------------------------------------------
class FilterResultsModel(QAbstractTableModel):
    """Matches of the filter as a flat list: name (with icon) and path."""

    def __init__(self, session: SessionAPI, parent: QObject | None = None):
        super().__init__(parent)
        self.session = session
        self._flat: FlatIndex | None = None
        self._hits: list[int] = []
        self.needle = ""

    def invalidate(self) -> None:
        """The document's structure changed: rebuild the index at the next search."""
        self._flat = None

    def set_filter(self, needle: str) -> None:
        self.beginResetModel()
        self.needle = needle
        if needle.strip():
            if self._flat is None:
                self._flat = FlatIndex(self.session.doc)
            self._hits = self._flat.search(needle)
        else:
            self._hits = []
        self.endResetModel()

    def path_at(self, row: int) -> Path | None:
        return self._flat.path(self._hits[row]) if 0 <= row < len(self._hits) and self._flat else None

    def row_of(self, path: Path) -> int | None:
        """The result row showing the object at ``path`` (None if it is not a match)."""
        node = self.session.node_or_none(tuple(path))
        if node is None or self._flat is None:
            return None
        i = self._flat.position(node)
        if i is None:
            return None
        row = bisect_left(self._hits, i)
        return row if row < len(self._hits) and self._hits[row] == i else None

    def rowCount(self, parent: QModelIndex = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(self._hits)

    def columnCount(self, parent: QModelIndex = QModelIndex()) -> int:  # noqa: B008
        return 2

    def headerData(self, section: int, orientation, role: int = _DISPLAY) -> Any:
        if orientation == Qt.Orientation.Horizontal and role == _DISPLAY:
            return ("Match", "Path")[section]
        return None

    def data(self, index: QModelIndex, role: int = _DISPLAY) -> Any:
        if not index.isValid() or self._flat is None:
            return None
        i = self._hits[index.row()]
        node = self._flat.nodes[i]
        if index.column() == 0:
            if role == _DISPLAY:
                return node_text(node)
            if role == _DECORATION:
                return category_icon("reference" if isinstance(node, Ref) else node.category)
        elif role == _DISPLAY:
            return format_path(self._flat.path(i))
        if role == PATH_ROLE:
            return format_path(self._flat.path(i))
        return None

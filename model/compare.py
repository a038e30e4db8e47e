"""Structural equality of documents, used by round-trip tests and the editor.

Two documents are equal when their object trees hold the same types, field
values (floats compared bit for bit), children, members and reference
structure.  Encoding artefacts are ignored: labels, reference IDs, layout
choices, container-versus-bare spelling of childless objects, type codes, and
``Type`` declarations (binary needs them, text names custom types directly).
"""
from __future__ import annotations

import struct
from typing import Any

import numpy as np

from .node import Node, Ref, UnknownNode
from .values import Ragged


def documents_equal(a, b) -> bool:
    return first_difference(a, b) is None


def first_difference(a, b) -> str | None:
    """A description of the first difference between two documents, or None."""
    if tuple(a.version) != tuple(b.version):
        return f"version {a.version} != {b.version}"
    if a.flags != b.flags:
        return f"flags {a.flags} != {b.flags}"
    return _diff_lists(_content(a.roots), _content(b.roots), "", {})


def nodes_equal(a: Node, b: Node) -> bool:
    return _diff_node(a, b, "", {}) is None


def _content(nodes: list[Node]) -> list[Node]:
    return [n for n in nodes if not (n.type is not None and n.type.name == "Type")]


def _diff_lists(a: list[Node], b: list[Node], where: str, memo: dict) -> str | None:
    if len(a) != len(b):
        names_a = [n.type_name for n in a][:8]
        names_b = [n.type_name for n in b][:8]
        return f"{where or '/'}: {len(a)} objects != {len(b)} ({names_a} vs {names_b})"
    for i, (x, y) in enumerate(zip(a, b)):
        d = _diff_node(x, y, f"{where}/{i}", memo)
        if d:
            return d
    return None


def _diff_node(a: Node, b: Node, where: str, memo: dict) -> str | None:
    key = (id(a), id(b))
    if key in memo:
        return None
    memo[key] = True
    if type(a) is not type(b):
        return f"{where}: {a!r} != {b!r}"
    if isinstance(a, Ref):
        if (a.target is None) != (b.target is None):
            return f"{where}: reference resolution differs"
        if a.target is None:
            return None if a.ref_id == b.ref_id else f"{where}: unresolved refs {a.ref_id} != {b.ref_id}"
        return _diff_node(a.target, b.target, where + "/r", memo)
    if isinstance(a, UnknownNode):
        for attr in ("name", "raw", "text"):
            if getattr(a, attr) != getattr(b, attr):
                return f"{where}: unknown object {attr} differs ({a!r} vs {b!r})"
        if a.raw is not None and (a.code != b.code or a.byteorder != b.byteorder):
            return f"{where}: unknown object code/byte order differs"
    elif a.type is not b.type:
        return f"{where}: type {a.type_name} != {b.type_name}"
    elif (a.raw is None) != (b.raw is None) or (a.raw is not None and a.raw != b.raw):
        return f"{where}: verbatim data of {a.type_name} differs"
    else:
        for name in sorted(set(a.fields) | set(b.fields)):
            if name not in a.fields or name not in b.fields:
                return f"{where}: {a.type_name}.{name} present on one side only"
            if not values_equal(a.fields[name], b.fields[name]):
                return f"{where}: {a.type_name}.{name}: {_short(a.fields[name])} != {_short(b.fields[name])}"
    d = _diff_lists(a.children, b.children, where + "/c", memo)
    if d:
        return d
    if (a.members is None) != (b.members is None):
        return f"{where}: group-ness differs"
    if a.members is not None:
        if a.closed != b.closed:
            return f"{where}: EndGroup presence differs"
        return _diff_lists(a.members, b.members, where + "/m", memo)
    return None


def values_equal(x: Any, y: Any) -> bool:
    """Field value equality; floats bit for bit (so -0.0 != 0.0), arrays by value whatever their byte order."""
    if isinstance(x, Ragged) or isinstance(y, Ragged):
        if not (isinstance(x, Ragged) and isinstance(y, Ragged)):
            return False
        return (values_equal(np.asarray(x.counts, np.int64), np.asarray(y.counts, np.int64))
                and values_equal(x.values, y.values)
                and set(x.heads) == set(y.heads)
                and all(values_equal(x.heads[k], y.heads[k]) for k in x.heads))
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        ax, ay = np.asarray(x), np.asarray(y)
        if ax.size == 0 and ay.size == 0:
            return True
        if ax.shape != ay.shape:
            return False
        if ax.dtype.kind == "f" or ay.dtype.kind == "f":
            return bool(np.array_equal(_float_bits(ax), _float_bits(ay)))
        return bool(np.array_equal(ax.astype(np.int64), ay.astype(np.int64)))
    if isinstance(x, tuple) or isinstance(y, tuple):
        if not (isinstance(x, tuple) and isinstance(y, tuple)) or len(x) != len(y):
            return False
        return all(values_equal(p, q) for p, q in zip(x, y))
    if isinstance(x, float) or isinstance(y, float):
        try:
            return struct.pack("<d", float(x)) == struct.pack("<d", float(y))
        except (TypeError, ValueError):
            return False
    return x == y


def _float_bits(a: np.ndarray) -> np.ndarray:
    native = a.astype(np.float32) if a.dtype.kind in "fiu" else a
    return native.view(np.uint32)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) < 80 else text[:77] + "..."

"""Stored values that are computed from other fields, kept true when those fields change.

The catalogue declares them (``ObjectType.derived``: derived field -> the
field it comes from; ``ObjectType.boxes``: stored bounding boxes such as a
TriMesh's ``bBoxMin``/``bBoxMax``/``bBoxEmpty`` over its ``points``).  Edits
call :func:`refresh` with the fields they changed and keep what it returns
for undo, so an undone edit gives back the stored values exactly; readers
never call it (a file's own stored values are kept as read, and
:mod:`threedmf.model.validate` reports a box that is not true).
"""
from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from .catalogue import BoxSpec, ObjectType

Box = tuple[tuple[float, float, float], tuple[float, float, float], bool]


def box_of(points: Any) -> Box:
    """(min, max, empty) of an (n, 3) array of points.

    NaN coordinates are left out (they bound nothing); a box of no points,
    or of points with no number in some axis, is empty with zero corners.
    Corners are float32 values, as the file stores them.
    """
    p = np.asarray(points, np.float32).reshape(-1, 3) if np.size(points) else np.zeros((0, 3), np.float32)
    if len(p) == 0:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), True
    with np.errstate(invalid="ignore"):
        lo = np.fmin.reduce(p, axis=0)
        hi = np.fmax.reduce(p, axis=0)
    if np.isnan(lo).any() or np.isnan(hi).any():
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), True
    return tuple(float(v) for v in lo), tuple(float(v) for v in hi), False  # type: ignore[return-value]


def box_values(spec: BoxSpec, points: Any) -> dict[str, Any]:
    """The stored fields of one declared box for these points."""
    lo, hi, empty = box_of(points)
    values: dict[str, Any] = {spec.min: lo, spec.max: hi}
    if spec.empty:
        values[spec.empty] = int(empty)
    return values


def stale_box(t: ObjectType, fields: dict[str, Any]) -> tuple[BoxSpec, dict[str, Any]] | None:
    """The first declared box whose stored value is not the box of its points: (spec, true values); else None.

    An empty box is true whatever its corners hold (the flag says they mean
    nothing); a box of a type with no empty flag cannot say "empty", so its
    points decide alone.
    """
    for spec in t.boxes:
        if spec.points not in fields or any(name not in fields for name in spec.fields):
            continue
        true = box_values(spec, fields[spec.points])
        if spec.empty and bool(true[spec.empty]) and bool(fields[spec.empty]):
            continue
        if spec.empty and bool(true[spec.empty]) != bool(fields[spec.empty]):
            return spec, true
        for name in (spec.min, spec.max):
            stored = np.asarray(fields[name], np.float64).reshape(-1)
            if stored.shape != (3,) or not np.array_equal(stored, np.asarray(true[name], np.float64)):
                return spec, true
    return None


def refresh(node: Any, changed: Iterable[str]) -> dict[str, Any]:
    """Recompute the node's fields derived from any of ``changed``; returns their previous values.

    Previous values are None for fields the node did not hold.  Only fields
    the node already holds are set (an object read in a short layout gains
    no fields).  Counts become the length of the array they count; boxes
    become the box of their points.
    """
    t: ObjectType | None = node.type
    if t is None or not t.derived:
        return {}
    changed = set(changed)
    fields = node.fields
    updates: dict[str, Any] = {}
    for name, source in t.derived.items():
        if source in changed and name in fields and not any(name in spec.fields for spec in t.boxes):
            value = fields.get(source)
            if value is not None and hasattr(value, "__len__"):
                updates[name] = len(value)
    for spec in t.boxes:
        if spec.points in changed and spec.points in fields:
            updates.update({k: v for k, v in box_values(spec, fields[spec.points]).items() if k in fields})
    old = {name: fields.get(name) for name in updates}
    fields.update(updates)
    return old


def refresh_all(node: Any) -> dict[str, Any]:
    """Make every derived field of the node true (a new object); returns the previous values."""
    t: ObjectType | None = node.type
    if t is None:
        return {}
    return refresh(node, set(t.derived.values()))

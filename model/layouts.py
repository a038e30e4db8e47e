"""Which layout a node is written in.

Both writers ask this so that an unmodified object keeps the form it was read
in (a zero-size default Box stays zero-size, a 1.0 cone stays 48 bytes) and an
edited one moves to a form that can hold its values.
"""
from __future__ import annotations

import numpy as np

from .catalogue import Field, Layout, ObjectType, default_value
from .compare import values_equal

_INT_LIMITS = {"u1": 0xFF, "u2": 0xFFFF, "u4": 0xFFFFFFFF}


def choose_layout(t: ObjectType, fields: dict, previous: str | None) -> Layout | None:
    """The read layout when it still fits the values, else the first layout that does."""
    if not t.layouts:
        return None
    prev = t.layout(previous)
    if prev is not None and layout_fits(t, prev, fields):
        return prev
    for layout in t.layouts:  # a form that holds exactly the node's fields drops none of them
        if layout.fields and set(layout.field_names) == fields.keys() and layout_fits(t, layout, fields):
            return layout
    for layout in t.layouts:
        if layout.fields and layout_fits(t, layout, fields):
            return layout
    for layout in t.layouts:
        if layout_fits(t, layout, fields):
            return layout
    return None


def layout_fits(t: ObjectType, layout: Layout, fields: dict) -> bool:
    names = layout.field_names
    if not set(names) <= fields.keys():
        return False
    all_fields = t.all_fields
    for name in fields.keys() - set(names):
        f = all_fields.get(name)
        if f is not None and not values_equal(fields[name], default_value(f)):
            return False
    for f in layout.fields:
        if f.is_array and not _array_fits(f, fields[f.name]):
            return False
        if not f.is_array and f.primitive.components > 1 and np.size(fields[f.name]) != f.primitive.components:
            return False  # an RGB colour does not fit an ARGB layout
    try:
        return layout.accepts(fields)
    except Exception:  # a predicate over a missing or odd value: not this layout
        return False


def _array_fits(f: Field, value) -> bool:
    limit = _INT_LIMITS.get(f.primitive.scalar)
    if limit is None or not isinstance(value, np.ndarray) or value.size == 0:
        return True
    return bool(value.min() >= 0 and value.max() <= limit)


def derive_counts(layout: Layout, fields: dict) -> dict:
    """Field values with every count field set from the array it counts (edits change arrays, not counts)."""
    values = dict(fields)
    for f in layout.fields:
        if f.is_array and f.count and f.count.isidentifier() and f.count in values and f.primitive.scalar != "attrvalues":
            values[f.count] = len(values[f.name])
    return values


def complete_fields(t: ObjectType, layout: Layout, values: dict) -> dict:
    """Give an object read in an older or shorter layout the fields of the full one.

    A 1.0 cone has no u/v limits and a zero-size Box no data at all; the model
    always holds the full set (with the spec's defaults), so evaluation and the
    property panels never see a partial object.  Only layouts whose fields are
    a subset of the first layout's are completed (not PointLight's two
    attenuation forms, which are alternatives).
    """
    full = t.layouts[0]
    if layout is full or not set(layout.field_names) <= set(full.field_names):
        return values
    if layout.when is not None or full.when is not None:
        return values  # forms chosen by a predicate are alternatives (SubdivisionStyle's c1 is Uns32 or Float32)
    out = {f.name: values[f.name] if f.name in values else default_value(f) for f in full.fields}
    return out

"""Text encoding of catalogue fields: decoding from :class:`Values`, formatting for the writer.

The field list of a layout fixes what each value means (§2.4: "a value's kind
is fixed by the object's field list, not by its spelling"), so the same
catalogue drives this codec and the binary one.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from threedmf.model.catalogue import RAGGED, Field, Layout
from threedmf.model.primitives import ENUM_LOOKUP, ENUM_NAMES, FLAG_TABLES, PRIMITIVES, flag_keywords
from threedmf.model.values import Ragged

from threedmf.model.attribute_arrays import UnsizedAttributeArray, attribute_array_shape

from .binary_codec import index_width, split_records
from .text_lex import Mismatch, Tok, Values, quote, token_number, unescape

F32_OVERFLOW = float.fromhex("0x1.ffffffp+127")  # the smallest magnitude that rounds to infinity in float32
_INT_RANGES = {"u1": (0, 0xFF), "i1": (-0x80, 0x7F), "u2": (0, 0xFFFF), "i2": (-0x8000, 0x7FFF),
               "u4": (0, 0xFFFFFFFF), "i4": (-0x80000000, 0x7FFFFFFF), "u8": (0, 2**64 - 1), "i8": (-2**63, 2**63 - 1)}


def decode_layout_text(layout: Layout, values: Values, parent=None) -> dict[str, Any]:
    """Decode the values with ``layout``; Mismatch unless every value is used."""
    out: dict[str, Any] = {}
    for f in layout.fields:
        out[f.name] = _decode_field(f, values, out, parent)
    if not values.at_end():
        raise Mismatch
    if layout.when is not None and not layout.accepts(out):
        raise Mismatch
    return out


def _decode_field(f: Field, values: Values, out: dict, parent) -> Any:
    prim = f.primitive
    kind = prim.scalar
    if kind == "string":
        tok = values.next()
        if not isinstance(tok, Tok) or not tok.startswith('"'):
            raise Mismatch
        return unescape(tok)
    if kind == "raw":
        return _decode_hex(values, f.count_of(out))
    if kind == "ragged":
        return _decode_ragged(f, values, out)
    if kind == "attrvalues":
        try:
            n, comps, vkind = attribute_array_shape(out["attributeType"], out["positionOfArray"], parent)
        except UnsizedAttributeArray:
            raise Mismatch from None
        arr = _to_dtype(values.take_numbers(n * comps), vkind)
        if out.get("useArrayFlag"):
            out["useArray"] = _to_dtype(values.take_numbers(n), "u1")
        return arr.reshape(n, comps) if comps > 1 else arr
    if kind in ("index", "tmedges"):
        n = f.count_of(out)
        arr = _to_dtype(values.take_numbers(n * prim.components), "u4").reshape(n, prim.components)
        if kind == "tmedges":
            # "none" is the all-ones value of the binary width (255 for < 256 triangles); hold it as 0xFFFFFFFF
            # as the binary reader does, whichever spelling the text used
            for cols, count_field in ((slice(0, 2), f.width_from[0]), (slice(2, 4), f.width_from[1])):
                width = index_width(int(out[count_field]))
                if width < 4:
                    part = arr[:, cols]
                    part[part == (1 << (8 * width)) - 1] = 0xFFFFFFFF
                    if part.size and int(part[part != 0xFFFFFFFF].max(initial=0)) >= 1 << (8 * width):
                        raise Mismatch  # wider than the binary index: not representable, so kept verbatim
        else:
            width = index_width(int(out[f.width_from[0]]))
            if width < 4 and arr.size and int(arr.max()) >= 1 << (8 * width):
                raise Mismatch  # an index wider than its binary field (sized by the count) would be cut on save
        return arr
    if f.is_array:
        n = f.count_of(out)
        if n < 0:
            raise Mismatch
        arr = _to_dtype(values.take_numbers(n * prim.components), kind)
        return arr if prim.components == 1 else arr.reshape(n, prim.components)
    if prim.components > 1:
        return tuple(_scalar(values.next(), kind, None) for _ in range(prim.components))
    if prim.semantic == "flags" or f.enum in FLAG_TABLES:
        return _decode_flags(values, f.enum)
    return _scalar(values.next(), kind, f.enum)


def _scalar(value, kind: str, enum: str | None):
    if isinstance(value, Tok):
        if enum is not None:
            v = ENUM_LOOKUP[enum].get(value.lower())
            if v is not None:
                return v
        number = token_number(value)
    else:
        number = value
    if kind[0] == "f":
        if kind == "f4":
            if F32_OVERFLOW <= abs(number) < float("inf"):
                raise Mismatch  # not a Float32: keep the object verbatim rather than turn it into infinity
            return float(np.float32(number))
        return float(number)
    if number != number or number in (float("inf"), float("-inf")) or number != int(number):
        raise Mismatch
    lo, hi = _INT_RANGES[kind]
    iv = int(number)
    if not lo <= iv <= hi:
        raise Mismatch
    return iv


def _decode_flags(values: Values, table: str) -> int:
    """``A | B`` (any spacing), a single keyword, or a number."""
    parts = [values.next()]
    while True:
        nxt = values.peek()
        if isinstance(parts[-1], Tok) and parts[-1] == "|" or (isinstance(nxt, Tok) and nxt == "|"):
            if nxt is None:
                raise Mismatch
            parts.append(values.next())
            continue
        break
    total = 0
    for p in parts:
        if isinstance(p, Tok) and p == "|":
            continue
        total |= _scalar(p, "u4", table)
    return total


def _to_dtype(arr: np.ndarray, kind: str) -> np.ndarray:
    if kind[0] == "f":
        if kind == "f4" and arr.size:
            magnitude = np.abs(arr)
            if np.any((magnitude >= F32_OVERFLOW) & np.isfinite(magnitude)):
                raise Mismatch  # beyond Float32: kept verbatim, not silently made infinite
        return arr.astype(np.dtype(kind))
    if arr.size:
        if not np.all(np.isfinite(arr)) or not np.array_equal(arr, np.floor(arr)):
            raise Mismatch
        lo, hi = _INT_RANGES[kind]
        if arr.min() < lo or arr.max() > hi:
            raise Mismatch
    return arr.astype(np.dtype(kind))


def _decode_hex(values: Values, n: int) -> np.ndarray:
    chunks = []
    have = 0
    while have < n:
        tok = values.peek()
        if not isinstance(tok, Tok) or not tok[:2].lower() == "0x":
            raise Mismatch
        values.next()
        digits = tok[2:]
        if len(digits) % 2:
            raise Mismatch
        try:
            chunk = bytes.fromhex(digits)
        except ValueError:
            raise Mismatch from None
        chunks.append(chunk)
        have += len(chunk)
    # a padded blob (Quesa asks for the padded length) may carry up to 3 extra zero bytes
    while True:
        tok = values.peek()
        if isinstance(tok, Tok) and tok[:2].lower() == "0x" and have - n < 4:
            try:
                chunk = bytes.fromhex(tok[2:])
            except ValueError:
                break
            values.next()
            chunks.append(chunk)
            have += len(chunk)
            continue
        break
    data = b"".join(chunks)
    if len(data) > n and (len(data) > ((n + 3) & ~3) or any(data[n:])):
        raise Mismatch
    return np.frombuffer(data[:n], np.uint8)


def _values_left(values: Values) -> int:
    """How many values remain after the cursor (each record of a ragged field takes at least one)."""
    items = values.items[values.i:]
    return sum(1 if isinstance(it, Tok) else len(it) for it in items) - (values.j if items else 0)


def _decode_ragged(f: Field, values: Values, out: dict) -> Ragged:
    spec = RAGGED[f.ragged]
    elem = PRIMITIVES[spec.element]
    n = f.count_of(out)
    if n < 0 or n * (len(spec.heads) + 1) > _values_left(values):  # a lying count: reject before allocating
        raise Mismatch
    count_kind = "i4" if spec.count_signed else "u4"
    if not spec.heads and elem.components == 1:
        # Mesh faces: try the fast path over one numeric run
        mark = values.mark()
        if values.i < len(values.items) and not isinstance(values.items[values.i], Tok):
            run = values.items[values.i][values.j:]
            try:
                counts, flat, used = split_records(run, n)
                values._advance(used) if used else None
                counts_i = _to_dtype(counts.astype(np.float64), count_kind).astype(np.int64)
                return Ragged(counts_i, _to_dtype(np.asarray(flat, np.float64), elem.scalar), {})
            except (ValueError, Mismatch):
                values.reset(mark)
    counts = np.empty(n, np.int64)
    heads = {h: np.empty(n, np.uint32) for h in spec.heads}
    pieces = []
    for i in range(n):
        for h in spec.heads:
            heads[h][i] = _scalar(values.next(), "u4", None)
        c = _scalar(values.next(), count_kind, None)
        counts[i] = c
        pieces.append(values.take_numbers(abs(c) * elem.components))
    flat = np.concatenate(pieces) if pieces else np.zeros(0)
    flat = _to_dtype(flat, elem.scalar)
    if elem.components > 1:
        flat = flat.reshape(-1, elem.components)
    return Ragged(counts, flat, heads)


# ---------------------------------------------------------------------------------------
# formatting

def format_scalar(value: Any, f: Field) -> str:
    prim = f.primitive
    kind = prim.scalar
    if kind == "string":
        return quote(value)
    if prim.components > 1:
        return " ".join(format_number(v, kind) for v in value)
    if f.enum is not None:
        if f.enum in FLAG_TABLES:
            words = flag_keywords(f.enum, int(value))
            if words is not None:
                return words
        else:
            name = ENUM_NAMES[f.enum].get(int(value))
            if name is not None:
                return name
        return str(int(value))
    return format_number(value, kind)


def format_number(value: Any, kind: str) -> str:
    if kind[0] != "f":
        return str(int(value))
    return format_float(float(value), kind)


def format_float(x: float, kind: str = "f4") -> str:
    """Shortest text that reads back to the same float32 (or float64) bits."""
    if x != x:
        return "nan"
    if x in (float("inf"), float("-inf")):
        return "inf" if x > 0 else "-inf"
    text = str(np.float32(x)) if kind == "f4" else repr(float(x))
    if "e" in text:
        mant, exp = text.split("e")
        if mant.endswith(".0"):
            mant = mant[:-2]
        sign = "-" if exp.startswith("-") else "+"
        digits = exp.lstrip("+-").lstrip("0") or "0"
        return f"{mant}e{sign}{digits.zfill(2)}"
    if text.endswith(".0"):
        text = text[:-2]
    return text

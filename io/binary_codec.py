"""Binary encoding of catalogue fields (format digest §3).

``decode_layout`` turns an object's data bytes into field values following a
catalogue layout; ``encode_layout`` does the reverse.  Bulk arrays are numpy
views on the file buffer (``frombuffer``), so reading a 44 MB mesh copies
almost nothing; the writer emits them with one ``astype``/``tobytes`` each.
"""
from __future__ import annotations

import struct
from typing import Any, Callable

import numpy as np

from threedmf.model.catalogue import RAGGED, Field, Layout
from threedmf.model.attribute_arrays import UnsizedAttributeArray, attribute_array_shape
from threedmf.model.layouts import derive_counts
from threedmf.model.primitives import PRIMITIVES
from threedmf.model.values import Ragged


class Mismatch(Exception):
    """The bytes do not fit this layout (try another, or keep the object verbatim)."""


def pad4(n: int) -> int:
    return (n + 3) & ~3


def index_width(count: int) -> int:
    """Byte width of TriMesh indices addressing ``count`` items (all-ones = none, §3.7)."""
    if count <= 0xFF:
        return 1
    if count <= 0xFFFF:
        return 2
    return 4


# ----------------------------------------------------------------------------------------
# decoding

#: How an unknown text object whose strings hold a NUL (which a C string cannot) begins the data of the
#: UnknownBinary of type 'uktx' that carries it: then the name's length (Uns32, big-endian), name, contents.
UKTX_CARRIED = b"3DMF Studio: UnknownText\0"


class Context:
    """What a field decoder may need beyond its own bytes: the parent node (AttributeArray)."""

    __slots__ = ("parent",)

    def __init__(self, parent=None):
        self.parent = parent


_STRUCT_CACHE: dict[str, struct.Struct] = {}


def _struct(fmt: str) -> struct.Struct:
    s = _STRUCT_CACHE.get(fmt)
    if s is None:
        s = _STRUCT_CACHE[fmt] = struct.Struct(fmt)
    return s


def decode_layout(layout: Layout, buf: bytes, pos: int, end: int, bo: str, ctx: Context | None = None) -> dict[str, Any]:
    """Decode ``buf[pos:end]`` with ``layout``; raise Mismatch unless it consumes the bytes exactly."""
    plan = _plan(layout, bo)
    values: dict[str, Any] = {}
    if plan.fixed is not None:
        if end - pos != plan.fixed.size:
            raise Mismatch
        plan.unpack_fixed(buf, pos, values)
        pos = end
    else:
        for decoder in plan.decoders:
            pos = decoder(buf, pos, end, values, ctx)
        if pos != end:
            raise Mismatch
    if layout.when is not None and not layout.accepts(values):
        raise Mismatch
    return values


def fixed_size(layout: Layout) -> int | None:
    """Data size of a layout whose every field has a fixed width and count, else None."""
    total = 0
    for f in layout.fields:
        width = f.primitive.fixed_size
        if width is None or (f.count is not None and not f.count.isdigit()):
            return None
        total += width * (int(f.count) if f.count else 1)
    return total


def record_dtype(layout: Layout, bo: str) -> np.dtype:
    """A numpy record type for header + data of a fixed layout, to decode runs of objects at once."""
    parts = [("_code", bo + "u4"), ("_size", bo + "u4")]
    for f in layout.fields:
        prim = f.primitive
        shape = tuple(s for s in ((int(f.count) if f.count else 0), prim.components if prim.components > 1 else 0) if s)
        parts.append((f.name, bo + prim.scalar, shape) if shape else (f.name, bo + prim.scalar))
    return np.dtype(parts)


class _Plan:
    """Decoders for one layout and byte order, built once."""

    __slots__ = ("fixed", "unpack_fixed", "decoders")

    def __init__(self, layout: Layout, bo: str):
        self.fixed = None
        self.unpack_fixed = None
        self.decoders = [_field_decoder(f, bo) for f in layout.fields]
        if all(f.primitive.fixed_size is not None and (f.count is None or f.count.isdigit()) for f in layout.fields):
            self._build_fixed(layout, bo)

    def _build_fixed(self, layout: Layout, bo: str) -> None:
        fmt = bo
        slices: list[tuple[str, int, int, Callable]] = []
        i = 0
        for f in layout.fields:
            prim = f.primitive
            n = prim.components * (int(f.count) if f.count else 1)
            fmt += f"{n}{_STRUCT_CHAR[prim.scalar]}"
            if f.is_array:
                dtype = np.dtype(prim.scalar)
                shape = (int(f.count),) if prim.components == 1 else (int(f.count), prim.components)
                conv = (lambda vals, dtype=dtype, shape=shape: np.array(vals, dtype).reshape(shape))
            elif prim.components > 1:
                conv = tuple
            else:
                conv = None
            slices.append((f.name, i, i + n, conv))
            i += n
        st = _struct(fmt)
        self.fixed = st
        if all(conv is None for *_, conv in slices):
            names = [s[0] for s in slices]

            def unpack(buf, pos, values, st=st, names=names):
                values.update(zip(names, st.unpack_from(buf, pos)))
        else:
            def unpack(buf, pos, values, st=st, slices=slices):
                flat = st.unpack_from(buf, pos)
                for name, a, b, conv in slices:
                    values[name] = flat[a] if conv is None else conv(flat[a:b])
        self.unpack_fixed = unpack


_STRUCT_CHAR = {"u1": "B", "i1": "b", "u2": "H", "i2": "h", "u4": "I", "i4": "i", "u8": "Q", "i8": "q", "f4": "f", "f8": "d"}
_PLANS: dict[tuple[int, str], _Plan] = {}


def _plan(layout: Layout, bo: str) -> _Plan:
    key = (id(layout), bo)
    plan = _PLANS.get(key)
    if plan is None:
        plan = _PLANS[key] = _Plan(layout, bo)
    return plan


def _field_decoder(f: Field, bo: str) -> Callable:
    prim = f.primitive
    kind = prim.scalar
    name = f.name
    if kind == "string":
        def dec_string(buf, pos, end, values, ctx):
            nul = buf.find(b"\0", pos, end)
            if nul < 0:
                raise Mismatch
            values[name] = bytes(buf[pos:nul])
            nxt = pos + pad4(nul - pos + 1)
            if nxt > end:
                raise Mismatch
            return nxt
        return dec_string
    if kind == "raw":
        def dec_raw(buf, pos, end, values, ctx):
            n = f.count_of(values)
            padded = pad4(n)
            if n < 0 or pos + padded > end:
                raise Mismatch
            values[name] = np.frombuffer(buf, np.uint8, n, pos)
            return pos + padded
        return dec_raw
    if kind == "index":
        def dec_index(buf, pos, end, values, ctx):
            n = f.count_of(values)
            w = index_width(int(values[f.width_from[0]]))
            nbytes = n * 3 * w
            if n < 0 or pos + nbytes > end:
                raise Mismatch
            values[name] = np.frombuffer(buf, f"{bo}u{w}", n * 3, pos).reshape(n, 3)
            return pos + nbytes
        return dec_index
    if kind == "tmedges":
        def dec_edges(buf, pos, end, values, ctx):
            n = f.count_of(values)
            pw = index_width(int(values[f.width_from[0]]))
            tw = index_width(int(values[f.width_from[1]]))
            nbytes = n * 2 * (pw + tw)
            if n < 0 or pos + nbytes > end:
                raise Mismatch
            rec = np.frombuffer(buf, np.dtype([("p", f"{bo}u{pw}", 2), ("t", f"{bo}u{tw}", 2)]), n, pos)
            out = np.empty((n, 4), np.uint32)
            out[:, :2] = rec["p"]
            out[:, 2:] = rec["t"]
            if tw < 4:
                tcols = out[:, 2:]
                tcols[tcols == (1 << (8 * tw)) - 1] = 0xFFFFFFFF
            if pw < 4:
                pcols = out[:, :2]
                pcols[pcols == (1 << (8 * pw)) - 1] = 0xFFFFFFFF
            values[name] = out
            return pos + nbytes
        return dec_edges
    if kind == "ragged":
        return _ragged_decoder(f, bo)
    if kind == "attrvalues":
        return _attr_values_decoder(f, bo)
    # fixed-width scalars and compounds
    dtype = np.dtype(bo + kind)
    comps = prim.components
    width = dtype.itemsize * comps
    if f.is_array:
        def dec_array(buf, pos, end, values, ctx):
            n = f.count_of(values)
            nbytes = n * width
            if n < 0 or pos + nbytes > end:
                raise Mismatch
            arr = np.frombuffer(buf, dtype, n * comps, pos)
            values[name] = arr if comps == 1 else arr.reshape(n, comps)
            return pos + nbytes
        return dec_array
    st = _struct(bo + f"{comps}{_STRUCT_CHAR[kind]}")

    if comps == 1:
        def dec_scalar(buf, pos, end, values, ctx):
            if pos + width > end:
                raise Mismatch
            values[name] = st.unpack_from(buf, pos)[0]
            return pos + width
        return dec_scalar

    def dec_compound(buf, pos, end, values, ctx):
        if pos + width > end:
            raise Mismatch
        values[name] = st.unpack_from(buf, pos)
        return pos + width
    return dec_compound


def _ragged_decoder(f: Field, bo: str) -> Callable:
    spec = RAGGED[f.ragged]
    elem = PRIMITIVES[spec.element]
    edtype = np.dtype(bo + elem.scalar)
    ewidth = edtype.itemsize * elem.components
    nheads = len(spec.heads)
    count_fmt = "i" if spec.count_signed else "I"
    head_st = _struct(bo + "I" * nheads + count_fmt)
    name = f.name

    def dec_ragged(buf, pos, end, values, ctx):
        n = f.count_of(values)
        if n < 0 or n * head_st.size > end - pos:
            raise Mismatch
        if nheads == 0 and elem.components == 1 and ewidth == 4:
            counts, flat, pos = _uniform_u32_records(buf, pos, end, n, bo, spec.count_signed)
            values[name] = Ragged(counts, flat, {})
            return pos
        counts = np.empty(n, np.int64)
        heads = [np.empty(n, np.uint32) for _ in range(nheads)]
        pieces = []
        for i in range(n):
            if pos + head_st.size > end:
                raise Mismatch
            rec = head_st.unpack_from(buf, pos)
            pos += head_st.size
            c = rec[-1]
            for h in range(nheads):
                heads[h][i] = rec[h]
            counts[i] = c
            k = abs(c)
            if pos + k * ewidth > end:
                raise Mismatch
            pieces.append(np.frombuffer(buf, edtype, k * elem.components, pos))
            pos += k * ewidth
        flat = np.concatenate(pieces) if pieces else np.zeros(0, edtype)
        if elem.components > 1:
            flat = flat.reshape(-1, elem.components)
        values[name] = Ragged(counts, flat, dict(zip(spec.heads, heads)))
        return pos

    return dec_ragged


def _uniform_u32_records(buf, pos: int, end: int, n: int, bo: str, signed: bool):
    """Decode ``n`` records of (count, count × Uns32) from the buffer."""
    words = np.frombuffer(buf, bo + ("i4" if signed else "u4"), (end - pos) // 4, pos)
    try:
        counts, flat, used = split_records(words, n)
    except ValueError:
        raise Mismatch from None
    if signed:  # the same bits as unsigned indices, in whatever byte order concatenation left them
        flat = np.ascontiguousarray(flat)
        flat = flat.view(flat.dtype.str.replace("i", "u"))
    return counts, flat, pos + 4 * used


def split_records(words: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Split ``n`` records of (count, |count| elements) off the front of a 1-D array.

    Runs of records with the same count (all triangles, all quads) are sliced
    out of one 2-D view, so only a change of count costs a Python step.
    Returns (counts, flat elements, number of words used); ValueError when the
    array ends early.  Shared by the binary and the text reader.
    """
    counts_out = []
    flat_out = []
    i = 0
    remaining = n
    block = 64
    total = len(words)
    while remaining:
        if i >= total:
            raise ValueError("records run past the end of the data")
        c = int(words[i])
        if words[i] != c:  # a fractional count (text): not records; the careful path reports it
            raise ValueError("record count is not a whole number")
        length = 1 + abs(c)
        k = min(remaining, (total - i) // length, block)
        if k <= 0:
            raise ValueError("records run past the end of the data")
        rows = words[i:i + k * length].reshape(k, length)
        bad = np.flatnonzero(rows[:, 0] != c)
        run = int(bad[0]) if bad.size else k
        counts_out.append(np.full(run, c, np.int32))
        flat_out.append(rows[:run, 1:].reshape(-1))
        i += run * length
        remaining -= run
        block = block * 4 if run == k else 64
    counts = np.concatenate(counts_out) if counts_out else np.zeros(0, np.int32)
    if len(flat_out) == 1:
        flat = flat_out[0]
    else:
        flat = np.concatenate(flat_out) if flat_out else words[:0]
    return counts, flat, i


def _attr_values_decoder(f: Field, bo: str) -> Callable:
    name = f.name

    def dec_values(buf, pos, end, values, ctx):
        try:
            n, comps, kind = attribute_array_shape(values["attributeType"], values["positionOfArray"], ctx.parent if ctx else None)
        except UnsizedAttributeArray:
            raise Mismatch from None
        count = n * comps
        nbytes = 4 * count
        if pos + nbytes > end:
            raise Mismatch
        arr = np.frombuffer(buf, bo + kind, count, pos)
        values[name] = arr.reshape(n, comps) if comps > 1 else arr
        pos += nbytes
        if values["useArrayFlag"]:
            if pos + n > end:
                raise Mismatch
            values["useArray"] = np.frombuffer(buf, np.uint8, n, pos)
            pos += n
        return pos

    return dec_values


# ----------------------------------------------------------------------------------------
# encoding

class EncodeError(ValueError):
    """Field values that cannot be written (an array longer than its count says, say)."""


def encode_layout(layout: Layout, fields: dict[str, Any], bo: str, parent=None) -> list[bytes]:
    """Encode field values; count fields that count an array are taken from the array."""
    try:
        values = derive_counts(layout, fields)
    except (KeyError, TypeError) as exc:
        raise EncodeError(f"missing or malformed field {exc}") from None
    out: list[bytes] = []
    for f in layout.fields:
        prim = f.primitive
        kind = prim.scalar
        value = values.get(f.name)
        if value is None:
            raise EncodeError(f"missing field {f.name}")
        if kind == "string":
            data = bytes(value) + b"\0"
            out.append(data + b"\0" * (pad4(len(data)) - len(data)))
        elif kind == "raw":
            data = as_bytes(value, np.uint8)
            n = f.count_of(values)
            if len(data) != n:
                raise EncodeError(f"{f.name} holds {len(data)} bytes, its count says {n}")
            out.append(data)
            if pad4(n) != n:
                out.append(b"\0" * (pad4(n) - n))
        elif kind == "index":
            w = index_width(int(values[f.width_from[0]]))
            arr = np.asarray(value).reshape(-1, 3)
            _check_count(f, values, len(arr))
            check_index_widths(f, values, arr)
            out.append(as_bytes(arr, f"{bo}u{w}"))
        elif kind == "tmedges":
            pw = index_width(int(values[f.width_from[0]]))
            tw = index_width(int(values[f.width_from[1]]))
            arr = np.asarray(value, np.uint32).reshape(-1, 4)
            _check_count(f, values, len(arr))
            check_index_widths(f, values, arr)
            rec = np.empty(len(arr), np.dtype([("p", f"{bo}u{pw}", 2), ("t", f"{bo}u{tw}", 2)]))
            rec["p"] = arr[:, :2] & ((1 << (8 * pw)) - 1) if pw < 4 else arr[:, :2]
            rec["t"] = arr[:, 2:] & ((1 << (8 * tw)) - 1) if tw < 4 else arr[:, 2:]
            out.append(rec.tobytes())
        elif kind == "ragged":
            _check_count(f, values, len(value))
            out.append(_encode_ragged(RAGGED[f.ragged], value, bo))
        elif kind == "attrvalues":
            try:
                n, comps, vkind = attribute_array_shape(values["attributeType"], values["positionOfArray"], parent)
            except UnsizedAttributeArray:
                n, comps, vkind = (len(value), 1 if np.ndim(value) < 2 else np.shape(value)[1], "f4")
            arr = np.asarray(value)
            if arr.size != n * comps:
                raise EncodeError(f"AttributeArray holds {arr.size} values, its TriMesh needs {n * comps}")
            out.append(as_bytes(arr, bo + vkind))
            if values.get("useArrayFlag"):
                use = np.asarray(values.get("useArray", np.ones(n, np.uint8)), np.uint8)
                if len(use) != n:
                    raise EncodeError("AttributeArray use array has the wrong length")
                out.append(use.tobytes())
        else:
            dtype = np.dtype(bo + kind)
            if f.is_array:
                arr = np.asarray(value)
                n = f.count_of(values)
                if arr.size != n * prim.components:
                    raise EncodeError(f"{f.name} holds {arr.size // max(prim.components, 1)} elements, its count says {n}")
                out.append(as_bytes(arr, dtype))
            else:
                flat = value if isinstance(value, (tuple, list)) else (value,)
                if len(flat) != prim.components:
                    raise EncodeError(f"{f.name} needs {prim.components} components")
                try:
                    out.append(_struct(bo + f"{prim.components}{_STRUCT_CHAR[kind]}").pack(*flat))
                except struct.error as exc:
                    raise EncodeError(f"{f.name}: {exc}") from None
    return out


def as_bytes(arr: np.ndarray, dtype) -> np.ndarray:
    """The array's bytes in ``dtype`` as a flat uint8 array: no copy when it already is that type.

    Writers hand these straight to ``writelines``, so a 44 MB mesh is not copied
    into a bytes object on its way to the file.
    """
    src = np.asarray(arr)
    target = np.dtype(dtype)
    if target.kind in "iu" and src.dtype != target and src.size:
        check_integer_range(src, target)
    converted = np.ascontiguousarray(src.astype(target, copy=False))
    return converted.reshape(-1).view(np.uint8)


def check_integer_range(src: np.ndarray, target: np.dtype) -> None:
    """Refuse values the binary integer type cannot hold: a cast would wrap them silently."""
    info = np.iinfo(target)
    if src.dtype.kind == "f":
        if not np.all(np.isfinite(src)) or not np.array_equal(src, np.floor(src)):
            raise EncodeError(f"non-integer value where {target.name} integers belong")
    elif src.dtype.kind not in "iub":
        return
    lo, hi = src.min(), src.max()
    if lo < info.min or hi > info.max:
        raise EncodeError(f"value {hi if hi > info.max else lo} does not fit {target.name}")


def check_index_widths(f: Field, values: dict, arr: np.ndarray) -> None:
    """Refuse TriMesh indices wider than the binary field their counts imply (a save would cut them).

    Both writers ask this, so that text never holds an index a binary save could not, and the
    readers refuse the same indices (the object is then kept verbatim).  Edge indices may be
    "none" (0xFFFFFFFF); a real one must stay below the all-ones value of its width.
    """
    if not arr.size:
        return
    if f.primitive.scalar == "index":
        parts = ((arr, index_width(int(values[f.width_from[0]])), 0),)
    else:
        parts = ((arr[:, :2], index_width(int(values[f.width_from[0]])), 1),
                 (arr[:, 2:], index_width(int(values[f.width_from[1]])), 1))
    for cols, width, none in parts:
        real = cols[cols != 0xFFFFFFFF] if none else cols
        if real.size and (int(real.min()) < 0 or (width < 4 and int(real.max()) >= (1 << (8 * width)) - none)):
            raise EncodeError(f"{f.name}: index {int(real.max())} does not fit the {width}-byte indices its counts imply")


def _check_count(f: Field, values: dict, actual: int) -> None:
    expected = f.count_of(values)
    if expected != actual:
        raise EncodeError(f"{f.name} holds {actual} elements, its count says {expected}")


def _encode_ragged(spec, value: Ragged, bo: str):
    elem = PRIMITIVES[spec.element]
    counts = np.asarray(value.counts, np.int64)
    lengths = np.abs(counts)
    flat = np.asarray(value.values)
    if elem.components > 1:
        flat = flat.reshape(-1, elem.components)
    if len(flat) != int(lengths.sum()):
        raise EncodeError("ragged values do not match their counts")
    nheads = len(spec.heads)
    if not nheads and elem.components == 1 and len(counts) and np.all(counts == counts[0]):
        # every record has the same count (all triangles): one 2-D array, no masks
        c = int(counts[0])
        words = np.empty((len(counts), 1 + abs(c)), bo + ("i4" if spec.count_signed else "u4"))
        words[:, 0] = c
        words[:, 1:] = flat.reshape(len(counts), abs(c)) if c else flat.reshape(len(counts), 0)
        return words.reshape(-1).view(np.uint8)
    if elem.components == 1 and np.dtype(elem.scalar).itemsize == 4:
        # One word array: [heads..., count, elements...] per record.
        n = len(counts)
        rec_len = nheads + 1 + lengths
        starts = np.zeros(n, np.int64)
        if n:
            np.cumsum(rec_len[:-1], out=starts[1:])
        total = int(rec_len.sum())
        words = np.empty(total, bo + ("i4" if spec.count_signed else "u4"))
        is_elem = np.ones(total, bool)
        for h, head in enumerate(spec.heads):
            words[starts + h] = np.asarray(value.heads[head], np.int64)
            is_elem[starts + h] = False
        words[starts + nheads] = counts
        is_elem[starts + nheads] = False
        if spec.count_signed:
            words[is_elem] = flat.astype(np.int64).astype(np.uint32).view(np.int32)
        else:
            words[is_elem] = flat
        return words.view(np.uint8)
    parts = []
    head_st = _struct(bo + "I" * nheads + ("i" if spec.count_signed else "I"))
    edtype = np.dtype(bo + elem.scalar)
    off = 0
    for i, c in enumerate(counts.tolist()):
        heads = [int(value.heads[h][i]) for h in spec.heads]
        parts.append(head_st.pack(*heads, c))
        k = abs(c)
        parts.append(flat[off:off + k].astype(edtype).tobytes())
        off += k
    return b"".join(parts)

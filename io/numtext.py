"""Fast conversion between numbers and the ASCII text of 3DMF files.

3DMF text files are mostly long runs of numbers (vertex positions, normals,
colours, face indices).  Python-level loops (``float(tok)``, ``str(x)``) and
even numpy's own text routines (``np.fromstring``, ``astype(str)``) cost about
one microsecond per number, which dominates reading and writing large meshes.
This module does the same work with vectorised numpy operations on ``uint8``
byte arrays, so the per-number cost is a few nanoseconds, while giving exactly
the results of the slow reference routines:

* :func:`parse_numbers` returns, for every token, exactly ``float(token)``
  (correct rounding, signed zeros, ``nan``/``inf``).
* :func:`format_numbers` / :func:`format_float32` write float32 values with
  the *shortest* digit string that reads back (through ``float()`` and a cast
  to float32) to the identical bit pattern, and integers in plain decimal.

The vectorised paths only handle cases that can be proven exact with float64
arithmetic (see the notes at each step); the few elements outside them are
sent to a per-element path built on Python's own correctly rounded
conversions, so correctness never depends on the fast path being complete.

Everything is processed in blocks of a few hundred kilobytes: the temporaries
stay in the CPU cache (which matters more than the operation count here) and
the peak extra memory is independent of the input size.
"""

from __future__ import annotations

import re
from collections.abc import Iterator

import numpy as np

__all__ = [
    "NumberSyntaxError",
    "parse_numbers",
    "format_float32",
    "format_numbers",
]


class NumberSyntaxError(ValueError):
    """A token that is not a valid number.

    ``offset`` is the byte offset of the bad token inside the buffer given to
    :func:`parse_numbers` (an absolute index, not relative to ``start``) and
    ``token`` is the token text.
    """

    def __init__(self, offset: int, token: str) -> None:
        super().__init__(f"invalid number {token!r} at byte offset {offset}")
        self.offset = offset
        self.token = token


# ---------------------------------------------------------------------------
# Shared tables and bit tricks
# ---------------------------------------------------------------------------

_U64 = np.uint64
_ASCII_ZEROS = 0x3030303030303030  # b'00000000' read as a little-endian uint64

# Exact float64 powers of ten: 10**k is exactly representable for k <= 22
# (5**22 < 2**53), which is what makes single multiply/divide steps correctly
# rounded (Clinger's fast path).
_EXACT_POW10 = np.array([10.0**k for k in range(23)])
_MAX_EXACT_K = 22

# Nearest float64 to 10**e, used only for estimates and for comparisons whose
# exactness is checked by the test-suite (no float32 lies between 10**e and
# its float64 rounding for the exponents of float32 values).
_POW10_LO = -60
_NEAR_POW10 = np.array([float(f"1e{e}") for e in range(_POW10_LO, 61)])

# Exact integer powers of ten for the formatter.
_INT_POW10 = np.array([10**k for k in range(20)], dtype=np.uint64)

# _BYTE_MASK[c] is a 16-byte little-endian mask (two uint64 words) whose first
# c bytes are 0xFF: "columns < c" of a 16-byte token window.
_BYTE_MASK = np.zeros((17, 2), dtype=np.uint64)
for _c in range(17):
    _m = (1 << (8 * _c)) - 1
    _BYTE_MASK[_c, 0] = _m & 0xFFFFFFFFFFFFFFFF
    _BYTE_MASK[_c, 1] = _m >> 64
del _c, _m

# _TOKEN_MASK[L] has the low L bits set (L = 17 marks over-long tokens).
_TOKEN_MASK = np.array([(1 << k) - 1 for k in range(18)], dtype=np.uint32)


def _swar_8digits_to_int(words: np.ndarray) -> np.ndarray:
    """Value of 8 decimal digits held one per byte (first byte most significant).

    ``words`` are uint64 whose bytes are digit values 0..9.  This is the well
    known SWAR reduction (pairs, then quads, then the 8-digit number), which
    replaces a 16-iteration Horner loop by a handful of whole-array ops.
    """
    v = words * _U64(10) + (words >> _U64(8))
    lo = (v & _U64(0x000000FF000000FF)) * _U64(100 + (1000000 << 32))
    hi = ((v >> _U64(16)) & _U64(0x000000FF000000FF)) * _U64(1 + (10000 << 32))
    lo += hi
    lo >>= _U64(32)
    return lo


def _swar_int_to_8digits(v: np.ndarray) -> np.ndarray:
    """Inverse of :func:`_swar_8digits_to_int` for uint64 ``v < 10**8``.

    Splits the number into 4+4, then 2+2, then 1+1 digit lanes inside one
    uint64 using exact multiply-shift divisions (valid for these ranges:
    v < 4.9e8 for /10**4, x < 43699 for /100, y < 179 for /10), so the result
    holds the 8 digits (with leading zeros) in text order, one per byte.
    """
    hi = (v * _U64(109951163)) >> _U64(40)  # v // 10**4
    x = v - hi * _U64(10000)
    x <<= _U64(32)
    x |= hi
    h = ((x * _U64(5243)) >> _U64(19)) & _U64(0x0000007F0000007F)  # // 100
    x -= h * _U64(100)
    x <<= _U64(16)
    x |= h
    h = ((x * _U64(103)) >> _U64(10)) & _U64(0x000F000F000F000F)  # // 10
    x -= h * _U64(10)
    x <<= _U64(8)
    x |= h
    return x


def _leading_zero_bytes(words: np.ndarray) -> np.ndarray:
    """Number of leading (text order = low-order) zero bytes of each uint64.

    Uses count-trailing-zeros computed as popcount((w - 1) & ~w); gives 8 for 0.
    """
    t = (words - _U64(1)) & ~words
    return np.bitwise_count(t) >> np.uint8(3)


# ---------------------------------------------------------------------------
# Parsing
# ---------------------------------------------------------------------------

_BLOCK_BYTES = 1 << 18  # text per block: keeps all temporaries cache resident
_FRONT_PAD = 16  # lets 16-byte windows ending inside the first token be read
_BACK_PAD = 32  # lets 16-byte windows start at the last token

_TOKEN_RE = re.compile(
    rb"[+-]?(?:(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
    rb"|(?i:inf|infinity|nan))"
)


def _separator_mask(b: np.ndarray) -> np.ndarray:
    """Separator bytes: every byte <= 0x20 (space and controls), DEL and ','."""
    m = b <= 32
    m |= b == 44
    m |= b == 127
    return m


def _as_byte_array(buf) -> np.ndarray:
    """View ``buf`` (bytes-like or 1-D uint8 array) as a 1-D uint8 array."""
    if isinstance(buf, np.ndarray):
        if buf.dtype != np.uint8 or buf.ndim != 1:
            raise TypeError("parse_numbers needs a 1-D uint8 array")
        return buf
    if isinstance(buf, str):
        raise TypeError("parse_numbers needs bytes, not str (encode it first)")
    mv = memoryview(buf)
    if mv.format != "B" or mv.ndim != 1:
        mv = mv.cast("B")
    return np.frombuffer(mv, dtype=np.uint8)


def _cut_point(data: np.ndarray, pos: int, stop: int, end: int) -> int:
    """End of a block starting at ``pos`` that does not split a token.

    Returns the index just after the last separator before ``stop``; if the
    block holds no separator at all (a huge token), searches forward instead.
    """
    lo = max(pos, stop - 4096)
    hits = np.flatnonzero(_separator_mask(data[lo:stop]))
    if hits.size == 0 and lo > pos:
        lo = pos
        hits = np.flatnonzero(_separator_mask(data[lo:stop]))
    if hits.size:
        return lo + int(hits[-1]) + 1
    step = max(stop - pos, 1)
    i = stop
    while i < end:
        seg = data[i : min(end, i + step)]
        hits = np.flatnonzero(_separator_mask(seg))
        if hits.size:
            return i + int(hits[0]) + 1
        i += seg.size
        step *= 2
    return end


def _blocks(data: np.ndarray, start: int, end: int) -> Iterator[tuple[int, int]]:
    """Split ``data[start:end]`` into blocks that end at a separator."""
    pos = start
    while pos < end:
        stop = min(pos + _BLOCK_BYTES, end)
        if stop < end:
            stop = _cut_point(data, pos, stop, end)
        yield pos, stop
        pos = stop


def _parse_token_slow(tok: bytes, offset: int) -> float:
    """Reference conversion of one token (validated against the grammar)."""
    if _TOKEN_RE.fullmatch(tok) is None:
        raise NumberSyntaxError(offset, tok.decode("utf-8", "backslashreplace"))
    return float(tok)


def _pack_columns(mask: np.ndarray) -> np.ndarray:
    """Pack an (N, 16) bool matrix into one uint16 bit mask per row (bit j = col j)."""
    return np.packbits(mask.reshape(-1), bitorder="little").view("<u2")


def _parse_block(block: np.ndarray, base: int) -> np.ndarray:
    """Parse one block of text (which does not end inside a token).

    Fast path, per token of at most 16 bytes:

    1. token boundaries from the separator mask (edges of separator runs);
    2. each token's 16-byte window is gathered into an (N, 16) matrix; byte
       classes (digit, '.', 'e/E', sign) become 16-bit masks per token, from
       which grammar validity and the positions of '.' and 'e' follow with a
       few bit operations (popcount / lowest set bit);
    3. the mantissa digits are isolated in the window (the '.' is squeezed
       out by a 128-bit byte shift) and turned into an integer with SWAR
       arithmetic; exponents come from the last <= 3 bytes of the token;
    4. value = mantissa * 10**k or mantissa / 10**-k with mantissa < 2**53
       and |k| <= 22, which is one correctly rounded IEEE operation on exact
       operands, hence bit-identical to ``float(token)``.

    Tokens outside those limits (long, many digits, big exponents, nan/inf,
    garbage) go through :func:`_parse_token_slow` in text order, so the first
    invalid token is the one reported.
    """
    n = block.size
    buf = np.empty(_FRONT_PAD + n + _BACK_PAD, dtype=np.uint8)
    buf[:_FRONT_PAD] = 32
    buf[_FRONT_PAD : _FRONT_PAD + n] = block
    buf[_FRONT_PAD + n :] = 32

    sep = _separator_mask(buf)
    edges = np.not_equal(sep[1:], sep[:-1]).nonzero()[0]
    starts = edges[0::2] + 1
    ends = edges[1::2] + 1
    ntok = starts.size
    if ntok == 0:
        return np.empty(0)
    length = ends - starts

    windows = np.ndarray((buf.size - 15,), dtype="V16", buffer=buf, strides=(1,))
    win = windows[starts]
    chars = win.view(np.uint8).reshape(ntok, 16)

    tmask = np.take(_TOKEN_MASK, np.minimum(length, 17)).astype(np.uint16)
    dig = _pack_columns((chars - np.uint8(48)) < np.uint8(10)) & tmask
    dot = _pack_columns(chars == 46) & tmask
    exp = _pack_columns((chars | np.uint8(32)) == 101) & tmask
    sgn = _pack_columns((chars == 43) | (chars == 45)) & tmask

    # Grammar checks: anything set in `bad` breaks  [+-]? mant ([eE] [+-]? D+)?
    exp_m1 = exp - np.uint16(1)
    dot_m1 = dot - np.uint16(1)
    mant = exp_m1 & tmask  # bits before the 'e' (all token bits if none)
    bad = tmask & ~(dig | dot | exp | sgn)  # other characters
    bad |= exp & exp_m1  # two 'e'
    bad |= dot & dot_m1  # two '.'
    bad |= dot & ~mant  # '.' in the exponent
    bad |= sgn & ~(np.uint16(1) | (exp << np.uint16(1)))  # misplaced sign
    ok = bad == 0
    ok &= (dig & mant) != 0  # mantissa has a digit
    has_exp = exp != 0
    ok &= ~has_exp | ((dig & ~mant) != 0)  # exponent has a digit
    ok &= length <= 16

    p_exp = np.minimum(np.bitwise_count(exp_m1), length).astype(np.intp)
    p_dot = np.bitwise_count(dot_m1).astype(np.intp)  # 16 if no '.'
    has_dot = dot != 0
    lead = (sgn & np.uint16(1)).astype(np.intp)
    nfrac = np.where(has_dot, p_exp - p_dot - 1, 0)

    mantissa, mant_ok = _window_mantissa(win, p_exp, p_dot, has_dot, lead)
    ok &= mant_ok

    k = -nfrac
    _apply_exponents(buf, starts, ends, length, p_exp, has_exp & ok, k, ok)
    ok &= np.abs(k) <= _MAX_EXACT_K
    kk = np.clip(k, -_MAX_EXACT_K, _MAX_EXACT_K)
    values = mantissa * np.take(_EXACT_POW10, np.maximum(kk, 0))
    values /= np.take(_EXACT_POW10, np.maximum(-kk, 0))
    np.negative(values, out=values, where=chars[:, 0] == 45)

    slow = np.flatnonzero(~ok)
    for i in slow.tolist():
        s, e = int(starts[i]), int(ends[i])
        values[i] = _parse_token_slow(buf[s:e].tobytes(), base + s - _FRONT_PAD)
    return values


def _window_mantissa(
    win: np.ndarray,
    p_exp: np.ndarray,
    p_dot: np.ndarray,
    has_dot: np.ndarray,
    lead: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Mantissa digits of each token window as an exact float64 integer.

    Returns (mantissa, ok); ok is False where the digits do not fit the fast
    path (value >= 2**53 with 16 digits).  The window is treated as a 128-bit
    little-endian number whose byte j is column j of the token.
    """
    w = win.view(np.uint64).reshape(-1, 2) ^ _U64(_ASCII_ZEROS)  # digit values
    # Squeeze out the '.': columns 0..p_dot take the byte to their left.
    shifted = w << _U64(8)
    shifted[:, 1] |= w[:, 0] >> _U64(56)
    prefix = np.take(_BYTE_MASK, np.where(has_dot, p_dot + 1, 0), axis=0)
    shifted ^= w
    shifted &= prefix
    w ^= shifted
    # Keep only mantissa columns [lead + has_dot, p_exp).
    keep = np.take(_BYTE_MASK, p_exp, axis=0)
    keep ^= np.take(_BYTE_MASK, lead + has_dot, axis=0)
    w &= keep
    v = _swar_8digits_to_int(w)
    full = v[:, 0] * _U64(100000000) + v[:, 1]  # = mantissa * 10**(16 - p_exp)
    ok = (p_exp < 16) | (full < _U64(1 << 53))
    # full is exact in float64 (it is < 2**53, or its odd part is), and so is
    # the quotient, an integer < 2**53.
    mantissa = full.astype(np.float64)
    mantissa /= np.take(_EXACT_POW10, 16 - p_exp)
    return mantissa, ok


def _apply_exponents(
    buf: np.ndarray,
    starts: np.ndarray,
    ends: np.ndarray,
    length: np.ndarray,
    p_exp: np.ndarray,
    sel: np.ndarray,
    k: np.ndarray,
    ok: np.ndarray,
) -> None:
    """Add the explicit exponent of tokens ``sel`` to ``k`` (in place).

    Exponents with more than 3 digits are left to the slow path (``ok``).
    """
    idx = np.flatnonzero(sel)
    if idx.size == 0:
        return
    e = ends[idx]
    sign_ch = buf[starts[idx] + p_exp[idx] + 1]
    neg = sign_ch == 45
    ndig = length[idx] - p_exp[idx] - 1 - (neg | (sign_ch == 43))
    d1 = buf[e - 1].astype(np.intp) - 48
    d2 = buf[e - 2].astype(np.intp) - 48
    d3 = buf[e - 3].astype(np.intp) - 48
    val = d1 + (ndig >= 2) * 10 * d2 + (ndig >= 3) * 100 * d3
    k[idx] += np.where(neg, -val, val)
    ok[idx] &= ndig <= 3


class _GrowingArray:
    """float64 output buffer grown in place (realloc), avoiding a final concat."""

    def __init__(self, capacity: int) -> None:
        self.data = np.empty(max(capacity, 16))
        self.size = 0

    def extend(self, values: np.ndarray) -> None:
        need = self.size + values.size
        if need > self.data.size:
            self.data.resize(max(need, self.data.size + self.data.size // 4), refcheck=False)
        self.data[self.size : need] = values
        self.size = need

    def finish(self) -> np.ndarray:
        self.data.resize(self.size, refcheck=False)
        return self.data


def parse_numbers(buf, start: int = 0, end: int | None = None) -> np.ndarray:
    """Parse every number token in ``buf[start:end]`` into a float64 array.

    ``buf`` is bytes / bytearray / memoryview / a 1-D ``np.uint8`` array.
    Separators are every byte <= 0x20, 0x7F and ','.  Tokens follow
    ``[+-]? (D+ ['.' D*] | '.' D+) ([eE] [+-]? D+)?`` or are (case-insensitive,
    optionally signed) ``nan``, ``inf``, ``infinity``; each result equals
    ``float(token)`` bit for bit.  The first invalid token raises
    :class:`NumberSyntaxError` with its absolute offset in ``buf``.
    """
    data = _as_byte_array(buf)
    start, end, _ = slice(start, end).indices(data.size)
    if end <= start:
        return np.empty(0)
    out = _GrowingArray((end - start) // 6 + 64)
    for pos, stop in _blocks(data, start, end):
        out.extend(_parse_block(data[pos:stop], pos))
    return out.finish()


# ---------------------------------------------------------------------------
# Formatting: layout shared by integers and floats
# ---------------------------------------------------------------------------

_FORMAT_BLOCK = 1 << 15  # values per block


class _Layout:
    """Line layout: ``per_line`` values per line, joined by one space.

    Each value becomes a row of a byte matrix: [indent][body][separator].
    The indent bytes are kept only on the first value of a line, the
    separator is ' ' inside a line and ``line_end`` after the last value.
    """

    def __init__(self, total: int, per_line: int, indent: str, line_end: str) -> None:
        if per_line < 0:
            raise ValueError("per_line must be >= 0")
        self.total = total
        self.per_line = per_line if per_line > 0 else max(total, 1)
        self.indent = np.frombuffer(indent.encode("utf-8"), dtype=np.uint8)
        self.line_end = np.frombuffer(line_end.encode("utf-8"), dtype=np.uint8)
        self.sep_width = max(1, self.line_end.size)

    def rows(self, first: int, count: int, body_width: int):
        """Allocate rows for values ``first .. first+count-1``.

        Returns (cells, keep, body, body_keep): the body views are for the
        caller to fill; indent and separator columns are already done.
        """
        ni, ns = self.indent.size, self.sep_width
        width = ni + body_width + ns
        cells = np.empty((count, width), dtype=np.uint8)
        keep = np.empty((count, width), dtype=bool)
        pos = np.arange(first, first + count) % self.per_line
        line_first = pos == 0
        line_last = pos == self.per_line - 1
        if first + count == self.total:
            line_last[-1] = True
        if ni:
            cells[:, :ni] = self.indent
            keep[:, :ni] = line_first[:, None]
        sep_cells = cells[:, width - ns :]
        sep_keep = keep[:, width - ns :]
        sep_cells[:] = 32
        sep_keep[:, 0] = True
        sep_keep[:, 1:] = False
        if self.line_end.size:
            sep_cells[line_last, : self.line_end.size] = self.line_end
            sep_keep[line_last, : self.line_end.size] = True
        else:
            sep_keep[line_last, 0] = False
        body = cells[:, ni : ni + body_width]
        body_keep = keep[:, ni : ni + body_width]
        return cells, keep, body, body_keep


def _compact(cells: np.ndarray, keep: np.ndarray) -> bytes:
    """Concatenate the kept bytes of all rows, in row-major order."""
    return cells[keep].tobytes()


def _digit_matrix(a: np.ndarray, ndigits: int) -> tuple[np.ndarray, np.ndarray]:
    """ASCII digits of uint64 ``a`` right-aligned in ``ndigits`` columns.

    Returns (digits (N, ndigits) uint8 view, number of significant digits
    (at least 1)).  ``ndigits`` must be large enough for max(a) (<= 24).
    """
    groups = (ndigits + 7) // 8
    words = np.empty((a.size, groups), dtype=np.uint64)
    rest = a
    for g in range(groups - 1, -1, -1):
        if g:
            q = rest // _U64(100000000)
            words[:, g] = rest - q * _U64(100000000)
            rest = q
        else:
            words[:, 0] = rest
    lz = np.zeros(a.size, dtype=np.intp)
    all_zero = np.ones(a.size, dtype=bool)
    for g in range(groups):
        digits = _swar_int_to_8digits(words[:, g])
        words[:, g] = digits
        z = _leading_zero_bytes(digits)
        lz += np.where(all_zero, z, 0)
        all_zero &= z == 8
    nsig = np.maximum(groups * 8 - lz, 1)
    words |= _U64(_ASCII_ZEROS)
    mat = words.view(np.uint8).reshape(a.size, groups * 8)
    return mat[:, groups * 8 - ndigits :], nsig


def _ndigits_for(max_value: int) -> int:
    """Number of decimal digits of a non-negative Python int (>= 1)."""
    return max(1, len(str(max_value)))


def _keep_right(keep: np.ndarray, count: np.ndarray) -> None:
    """keep[i, j] = j >= width - count[i]  (right-aligned run of count[i] columns)."""
    width = keep.shape[1]
    np.greater_equal(np.arange(width), (width - count)[:, None], out=keep)


def _keep_left(keep: np.ndarray, count: np.ndarray) -> None:
    """keep[i, j] = j < count[i]  (left-aligned run of count[i] columns)."""
    np.less(np.arange(keep.shape[1]), count[:, None], out=keep)


# ---------------------------------------------------------------------------
# Integers
# ---------------------------------------------------------------------------


def _as_int64(values) -> np.ndarray:
    """Values as a flat int64 array; integral floats are accepted, others refused."""
    arr = np.asarray(values)
    if arr.dtype.kind == "b":
        arr = arr.astype(np.int64)
    if arr.dtype.kind == "u":
        if arr.size and arr.max() > np.iinfo(np.int64).max:
            raise OverflowError("integer out of int64 range")
        return arr.astype(np.int64).reshape(-1)
    if arr.dtype.kind == "i":
        return arr.astype(np.int64, copy=False).reshape(-1)
    if arr.dtype.kind == "f":
        flat = arr.reshape(-1)
        if not np.all(np.isfinite(flat)) or not np.all(flat == np.round(flat)):
            raise ValueError("kind 'int' needs integral values")
        if flat.size and (flat.min() < -(2.0**63) or flat.max() >= 2.0**63):
            raise OverflowError("integer out of int64 range")
        return flat.astype(np.int64)
    raise TypeError(f"cannot format {arr.dtype} values as integers")


def _format_int_block(v: np.ndarray, layout: _Layout, first: int) -> bytes:
    """Text of one block of int64 values (digits via SWAR, see _digit_matrix)."""
    neg = v < 0
    a = v.view(np.uint64).copy()
    np.negative(a, out=a, where=neg)  # two's complement: exact even for int64 min
    ndig = _ndigits_for(int(a.max()))
    has_sign = bool(neg.any())
    digits, nsig = _digit_matrix(a, ndig)
    cells, keep, body, body_keep = layout.rows(first, v.size, ndig + has_sign)
    if has_sign:
        body[:, 0] = 45
        body_keep[:, 0] = neg
    body[:, int(has_sign) :] = digits
    _keep_right(body_keep[:, int(has_sign) :], nsig)
    return _compact(cells, keep)


# ---------------------------------------------------------------------------
# Float32: shortest round-trip digits
# ---------------------------------------------------------------------------

# Decimal exponents of finite non-zero float32 values lie in [-45, 38].
_F32_E_MIN, _F32_E_MAX = -45, 38


def _decimal_exponent(ax: np.ndarray) -> np.ndarray:
    """floor(log10(ax)) exactly, for positive finite float32 values held in float64.

    log10 gives an estimate that may be off by one next to powers of ten; it is
    corrected by comparing with the (nearest float64 to) 10**e, which is exact
    for float32 inputs (checked exhaustively in the tests).
    """
    e = np.floor(np.log10(ax)).astype(np.intp)
    e += ax >= np.take(_NEAR_POW10, e + 1 - _POW10_LO)
    e -= ax < np.take(_NEAR_POW10, e - _POW10_LO)
    return e


def _scale_tables() -> tuple[np.ndarray, ...]:
    """Factors to evaluate m * 10**q as float64 for q in [-53, 38].

    For |q| <= 22 the product is c * 10**q or c / 10**-q: one correctly
    rounded operation on exact operands, i.e. exactly float(f"{m}e{q}").
    Outside that range several exact factors are applied (<= 3 roundings).
    """
    qs = range(_F32_E_MIN - 8, _F32_E_MAX + 1)
    mul1, mul2, div1, div2, div3 = ([] for _ in range(5))
    for q in qs:
        m1 = m2 = d1 = d2 = d3 = 1.0
        if 0 <= q <= 22:
            m1 = 10.0**q
        elif q > 22:
            m1, m2 = 10.0 ** (q - 22), 1e22
        elif q >= -22:
            d1 = 10.0**-q
        elif q >= -44:
            d1, d2 = 1e22, 10.0 ** (-q - 22)
        else:
            d1, d2, d3 = 1e22, 1e22, 10.0 ** (-q - 44)
        mul1.append(m1)
        mul2.append(m2)
        div1.append(d1)
        div2.append(d2)
        div3.append(d3)
    return tuple(np.array(t) for t in (mul1, mul2, div1, div2, div3))


def _inverse_scale_tables() -> tuple[np.ndarray, np.ndarray]:
    """Factors to evaluate t = x / 10**q for q in [-53, 38].

    For |q| <= 22 it is x * 10**-q or x / 10**q, one correctly rounded
    operation, so an exact tie t = k + 0.5 is computed exactly and rint()
    breaks it to even like numpy's Dragon4 (ties only occur for
    -13 <= q <= 10).  Elsewhere an approximation is enough: the candidates
    m0 - 1 .. m0 + 1 always contain both integers next to the true t.
    """
    mul, div = [], []
    for q in range(_F32_E_MIN - 8, _F32_E_MAX + 1):
        if 0 <= q <= 22:
            mul.append(1.0)
            div.append(10.0**q)
        elif -22 <= q < 0:
            mul.append(10.0**-q)
            div.append(1.0)
        else:
            mul.append(1.0)
            div.append(float(f"1e{q}"))
    return np.array(mul), np.array(div)


_Q_LO = _F32_E_MIN - 8
_SCALES = _scale_tables()
_INV_SCALES = _inverse_scale_tables()


class _Candidates:
    """Vectorised test of P-significant-digit decimals for float32 values.

    For positive float32 ``x`` (held exactly in float64 ``ax``) and a digit
    count P per element, with q = e - P + 1, the nearest P-digit decimals are
    round(ax / 10**q) and its neighbours; a decimal m*10**q "round-trips" when
    float32(float64(m*10**q)) == x, exactly the reader's semantics.
    Elements whose scale needs more than one rounding (|q| > 22) are decided
    with a bracket of +-2**-50 (far above the <= 2**-51 evaluation error);
    if the bracket straddles a float32 rounding boundary the element is
    flagged ``unsure`` and resolved by the exact per-element fallback.
    """

    def __init__(self, x32: np.ndarray) -> None:
        self.x32 = x32
        self.ax = x32.astype(np.float64)
        self.e = _decimal_exponent(self.ax)
        self.unsure = np.zeros(x32.size, dtype=bool)

    def _value(self, m: np.ndarray, qi: np.ndarray, inexact: np.ndarray | None) -> np.ndarray:
        """float64 of m * 10**q (exact rounding where ``inexact`` is False)."""
        mul1, mul2, div1, div2, div3 = _SCALES
        v = m * np.take(mul1, qi)
        v /= np.take(div1, qi)
        if inexact is not None:
            sel = np.flatnonzero(inexact)
            w = v[sel]
            w *= np.take(mul2, qi[sel])
            w /= np.take(div2, qi[sel])
            w /= np.take(div3, qi[sel])
            v[sel] = w
        return v

    def _round_trips(self, m: np.ndarray, qi: np.ndarray, inexact: np.ndarray | None) -> np.ndarray:
        """float32(float64(m * 10**q)) == x, per element."""
        v = self._value(m, qi, inexact)
        ok = v.astype(np.float32) == self.x32
        if inexact is not None:
            sel = np.flatnonzero(inexact)
            w = v[sel]
            lo = (w * (1.0 - 2.0**-50)).astype(np.float32)
            hi = (w * (1.0 + 2.0**-50)).astype(np.float32)
            self.unsure[sel] |= lo != hi
            ok[sel] = lo == self.x32[sel]
        return ok

    def best(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(found, m, q): a round-tripping P-digit decimal nearest x, if any."""
        q = self.e - p + 1
        qi = q - _Q_LO
        inexact = np.abs(q) > _MAX_EXACT_K
        if not inexact.any():
            inexact = None
        t = self.ax * np.take(_INV_SCALES[0], qi)
        t /= np.take(_INV_SCALES[1], qi)
        m0 = np.rint(t)
        step = np.where(t >= m0, 1.0, -1.0)
        found = np.zeros(p.size, dtype=bool)
        m = m0.copy()
        # Nearest first, then the other bracket, then the far side (only
        # needed when t's rounding error picked the wrong nearest).
        for cand in (m0, m0 + step, m0 - step):
            ok = self._round_trips(cand, qi, inexact) & ~found & (cand > 0)
            m[ok] = cand[ok]
            found |= ok
        return found, m, q


def _shortest_fallback(x: float) -> tuple[int, int]:
    """(m, q) with the fewest digits such that float32(float(f'{m}e{q}')) == x.

    Per-element reference used where the vectorised test cannot decide.
    Python's '%.*e' gives the correctly rounded P-digit decimal; its
    neighbours are tried as well, like in the vectorised path.
    """
    x32 = np.float32(x)
    for p in range(1, 10):
        digits, _, exp = (f"%.{p - 1}e" % float(x)).partition("e")
        m0 = int(digits.replace(".", ""))
        q = int(exp) - p + 1
        for m in (m0, m0 + 1, m0 - 1):
            if m > 0 and np.float32(float(f"{m}e{q}")) == x32:
                return m, q
    raise AssertionError(f"no round-trip decimal for {x!r}")  # pragma: no cover


def _shortest_digits(x32: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shortest round-trip decimal m * 10**q for positive finite float32 ``x32``.

    Binary search on the digit count P (round-tripping is monotone in P: if a
    P-digit decimal round-trips, the nearest (P+1)-digit ones on its side are
    at least as close); P = 9 always works for float32.  Returns uint64 m
    without trailing zeros and int q.
    """
    with np.errstate(over="ignore"):  # candidates above FLT_MAX become inf
        return _shortest_digits_impl(x32)


def _shortest_digits_impl(x32: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    cands = _Candidates(x32)
    size = x32.size
    lo = np.ones(size, dtype=np.intp)
    hi = np.full(size, 9, dtype=np.intp)
    found, m, q = cands.best(hi)
    best_m, best_q = m, q
    pending = np.flatnonzero(~found)
    while True:
        active = lo < hi
        if not active.any():
            break
        mid = (lo + hi) // 2
        found, m, q = cands.best(mid)
        good = found & active
        hi = np.where(good, mid, hi)
        lo = np.where(active & ~found, mid + 1, lo)
        best_m = np.where(good, m, best_m)
        best_q = np.where(good, q, best_q)
    mi = best_m.astype(np.uint64)
    qi = best_q.astype(np.intp)
    redo = np.union1d(pending, np.flatnonzero(cands.unsure))
    for i in redo.tolist():
        mv, qv = _shortest_fallback(float(x32[i]))
        mi[i], qi[i] = mv, qv
    _strip_trailing_zeros(mi, qi)
    return mi, qi


def _strip_trailing_zeros(m: np.ndarray, q: np.ndarray) -> None:
    """Divide m by 10 while it ends in 0 (in place), adjusting q."""
    sel = np.flatnonzero(m % _U64(10) == 0)
    while sel.size:
        m[sel] //= _U64(10)
        q[sel] += 1
        sel = sel[m[sel] % _U64(10) == 0]


def _as_float32(values) -> np.ndarray:
    """Flat float32 array of ``values`` (float64 etc. are rounded to float32)."""
    return np.asarray(values).astype(np.float32, copy=False).reshape(-1)


def _format_f32_block(x32: np.ndarray, layout: _Layout, first: int) -> bytes:
    """Text of one block of float32 values.

    Every value is described by an integer part I (ni digits, right-aligned),
    a fraction F (nf digits, left-aligned: F is scaled by 10**(WF - nf)) and
    an optional exponent; each field is rendered with the SWAR digit writer
    and unused columns are masked out.
    """
    size = x32.size
    neg = np.signbit(x32)
    fin = np.isfinite(x32)
    reg = fin & (x32 != 0)
    idx = np.flatnonzero(reg)
    m = np.zeros(size, dtype=np.uint64)
    q = np.zeros(size, dtype=np.intp)
    if idx.size:
        m[idx], q[idx] = _shortest_digits(np.abs(x32[idx]))
    nd = np.ones(size, dtype=np.intp)
    for k in range(1, 10):
        nd += m >= _INT_POW10[k]
    e10 = nd - 1 + q
    sci = reg & ((e10 < -4) | (e10 >= 15))
    pos = ~sci
    # Digits of m that go before the '.' and leading zeros after it.
    split = np.where(sci, 1, np.clip(e10 + 1, 0, nd))
    ni = np.where(sci, 1, np.maximum(e10 + 1, 1))
    lead0 = np.where(pos, np.maximum(-e10 - 1, 0), 0)
    low = nd - split
    pw_low = np.take(_INT_POW10, low)
    ipart = m // pw_low
    fpart = m - ipart * pw_low
    ipart *= np.take(_INT_POW10, ni - split) * (split > 0)
    nf = low + lead0
    nf[~reg] = 0
    special = ~fin
    ni[special] = 3
    wi = int(ni.max())
    wf = int(nf.max())
    fpart *= np.take(_INT_POW10, wf - nf)
    has_sign = bool(neg[~np.isnan(x32)].any())
    any_sci = bool(sci.any())
    width = has_sign + wi + (wf > 0) * (1 + wf) + any_sci * 4
    cells, keep, body, body_keep = layout.rows(first, size, width)
    col = 0
    if has_sign:
        body[:, 0] = 45
        body_keep[:, 0] = neg & ~np.isnan(x32)
        col = 1
    idig, _ = _digit_matrix(ipart, wi)
    body[:, col : col + wi] = idig
    _keep_right(body_keep[:, col : col + wi], ni)
    if special.any():
        sp = np.flatnonzero(special)
        text = np.where(np.isnan(x32[sp]), 0, 1)
        letters = np.array([list(b"nan"), list(b"inf")], dtype=np.uint8)
        body[sp, col + wi - 3 : col + wi] = letters[text]
    col += wi
    if wf:
        body[:, col] = 46
        body_keep[:, col] = nf > 0
        fdig, _ = _digit_matrix(fpart, wf)
        body[:, col + 1 : col + 1 + wf] = fdig
        _keep_left(body_keep[:, col + 1 : col + 1 + wf], nf)
        col += 1 + wf
    if any_sci:
        ae = np.abs(e10)
        body[:, col] = 101
        body[:, col + 1] = np.where(e10 < 0, 45, 43)
        body[:, col + 2] = 48 + ae // 10
        body[:, col + 3] = 48 + ae % 10
        body_keep[:, col : col + 4] = sci[:, None]
    return _compact(cells, keep)


def _format_blocks(flat: np.ndarray, layout: _Layout, block_fn) -> str:
    parts = []
    for first in range(0, flat.size, _FORMAT_BLOCK):
        parts.append(block_fn(flat[first : first + _FORMAT_BLOCK], layout, first))
    return b"".join(parts).decode("utf-8")


def format_numbers(
    values,
    kind: str,
    per_line: int,
    indent: str = "",
    line_end: str = "\n",
) -> str:
    """Format a 1-D or 2-D array of numbers as text lines.

    ``kind`` is ``'f32'`` (shortest round-trip float32 text, see
    :func:`format_float32`) or ``'int'`` (plain decimal, int64 range).
    Values are laid out row-major, ``per_line`` per line (0: all on one
    line), separated by one space; each line starts with ``indent`` and ends
    with ``line_end``.  No values give an empty string.
    """
    if kind == "int":
        flat = _as_int64(values)
        block_fn = _format_int_block
    elif kind == "f32":
        flat = _as_float32(values)
        block_fn = _format_f32_block
    else:
        raise ValueError(f"unknown kind {kind!r} (expected 'f32' or 'int')")
    if flat.size == 0:
        return ""
    layout = _Layout(flat.size, per_line, indent, line_end)
    return _format_blocks(flat, layout, block_fn)


def format_float32(values) -> list[str]:
    """Shortest round-trip text of each float32 value (flattened, row-major).

    The digits are the fewest such that ``np.float32(float(s))`` gives back the
    identical bit pattern (nearest such digits when several exist).  Style is
    C's %g without trailing zeros: positional for decimal exponents -4..14
    ('1', '-32', '0.5', '0.0001', '123456.7'), otherwise scientific with at
    least two exponent digits ('1e-05', '1e+16', '-3.4028235e+38');
    '-0' for negative zero, 'nan', 'inf', '-inf'.
    """
    flat = _as_float32(values)
    if flat.size == 0:
        return []
    return format_numbers(flat, "f32", per_line=1, line_end="\n").split("\n")[:-1]

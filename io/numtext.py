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
  to float32) to the identical bit pattern -- the digits numpy's
  ``repr(np.float32(x))`` picks -- in %g style (positional for decimal
  exponents -4..14, so 0.0001 but 1e-05), and integers in plain decimal.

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

# ---------------------------------------------------------------------------
# Parsing
# ---------------------------------------------------------------------------

_BLOCK_BYTES = 1 << 18  # text per block: keeps the work arrays cache resident
_FRONT_PAD = 16  # room before the first token (windows may start there)
_BACK_PAD = 32  # room for the 16-byte window of the last token

_TOKEN_RE = re.compile(
    rb"[+-]?(?:(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
    rb"|(?i:inf|infinity|nan))"
)

# Byte masks "columns < c" of a 16-byte window, as two little-endian uint64.
_BYTES_BELOW = np.tri(17, 16, -1, dtype=np.uint8).__mul__(255).view(np.uint64).reshape(17, 2)

# Reading the '.' at column p_dot as a 0 digit gives R = M*10**z + 9*I*10**(15-p_dot)
# (M mantissa, I its integer part, z = 16 - p_exp).  I = floor(R / 10**(16-p_dot))
# exactly (the quotient's fraction is < 0.1); p_dot = 16 (no '.') makes I = 0.
_INT_DIV = np.array([10.0 ** (16 - p) for p in range(16)] + [1e17])
_INT_FIX = np.array([9.0 * 10.0 ** (15 - p) for p in range(16)] + [0.0])

# Entry 2*k + neg is +-10**k (k <= 22): dividing by it rounds once and is
# symmetric, so the sign (also of a zero) comes out right.
_SIGNED_POW10 = np.array([sgn * 10.0**k for k in range(_MAX_EXACT_K + 1) for sgn in (1.0, -1.0)])


def _separator_mask(b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Separator bytes: every byte <= 0x20 (space and controls), DEL and ','."""
    m = np.less_equal(b, 32, out=out)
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


class _Scratch:
    """Named work arrays reused from block to block.

    Each block needs a few MB of temporaries.  Allocating them afresh makes
    the C allocator return and re-fetch the pages from the OS every block;
    the resulting page faults cost more than the arithmetic, so the big
    temporaries are views of buffers kept for the whole call.
    """

    def __init__(self) -> None:
        self._store: dict[str, np.ndarray] = {}

    def __call__(self, name: str, shape: int | tuple[int, ...], dtype) -> np.ndarray:
        shape = (shape,) if isinstance(shape, int) else shape
        size = int(np.prod(shape))
        buf = self._store.get(name)
        if buf is None or buf.size < size:
            buf = np.empty(size + size // 4 + 16, dtype=dtype)
            self._store[name] = buf
        return buf[:size].reshape(shape)


class _BlockParser:
    """Vectorised parser for one block of text that does not split a token.

    Fast path, per token of at most 16 bytes:

    1. token boundaries are the edges of separator runs;
    2. each token's 16-byte window is gathered into an (N, 16) matrix; byte
       classes (digit, '.', and for the few tokens with other characters
       also 'e/E' and sign) become 16-bit masks per token, from which grammar
       validity and the columns of '.' and 'e' follow with a few bit
       operations (popcount(b - 1) is the column of a single bit b);
    3. the digits left of the 'e' are read as one integer R (the '.' as a 0
       digit) with SWAR arithmetic: R = M * 10**z + 9 * I * 10**(15 - p_dot)
       where M is the mantissa, I its integer part and z = 16 - p_exp;
       removing the second term is exact in float64 (all terms < 2**53);
    4. value = (M * 10**z) * 10**k or / 10**-k with |k| <= 22: one correctly
       rounded IEEE operation on exact operands (M * 10**z < 2**53 or its
       odd part is), hence bit-identical to ``float(token)``; tokens with
       k < -22 are retried as M * 10**(k + z) (Clinger's fast path).

    Tokens outside those limits (long, many digits, big exponents, nan/inf,
    garbage) go through :func:`_parse_token_slow` in text order, so the first
    invalid token is the one reported.
    """

    def __init__(self) -> None:
        self.s = _Scratch()

    def parse(self, block: np.ndarray, base: int) -> np.ndarray:
        """Values of the tokens of ``block`` (whose first byte is ``base``)."""
        buf = self._load(block)
        starts, ends = self._tokens(buf)
        ntok = starts.size
        if ntok == 0:
            return np.empty(0)
        s = self.s
        windows = np.ndarray((buf.size - 15,), dtype="V16", buffer=buf, strides=(1,))
        win = windows[starts]  # fancy indexing beats np.take(out=) here
        chars = win.view(np.uint8).reshape(ntok, 16)
        length = np.subtract(ends, starts, out=s("length", ntok, np.int32), casting="unsafe")
        len8 = np.minimum(length, 17, out=s("len8", ntok, np.uint8), casting="unsafe")
        tmask = _token_masks(len8)
        first = buf[starts]
        neg = first == 45

        digits = s("digits", (ntok, 16), np.uint8)
        dig, dot = self._digit_dot_masks(chars, tmask, digits)
        ok = self._check_plain(dig, dot, tmask, len8, first, neg)
        p_exp = len8.copy()
        other = np.flatnonzero(~ok & (len8 <= 16))
        if other.size:
            k_exp = self._check_exponent_tokens(buf, starts, ends, win, other, dig, dot, tmask, len8, ok, p_exp)

        r = self._digits(digits, p_exp, ok)
        p_dot = np.bitwise_count(dot - np.uint16(1))  # 16 without '.'
        p_dot_i = p_dot.astype(np.intp)
        ip = np.divide(r, np.take(_INT_DIV, p_dot_i), out=s("ip", ntok, np.float64))
        np.floor(ip, out=ip)
        ip *= np.take(_INT_FIX, p_dot_i)
        r -= ip  # now M * 10**z exactly

        # k = exponent - nfrac - z:  p_dot - 15 with a '.', else p_exp - 16.
        k = np.subtract(p_exp, 16, out=s("k", ntok, np.int16), dtype=np.int16)
        k += (dot != 0) * (p_dot.astype(np.int16) + 1 - p_exp)
        if other.size:
            k[other] += k_exp

        values = s("values", ntok, np.float64)
        fast = self._scale(r, k, neg, values)
        fast &= ok
        retry = np.flatnonzero(ok & ~fast)
        if retry.size:
            self._scale_other(r, k, p_exp, neg, retry, values, fast)
        for i in np.flatnonzero(~fast).tolist():
            a, b = int(starts[i]), int(ends[i])
            values[i] = _parse_token_slow(buf[a:b].tobytes(), base + a - _FRONT_PAD)
        return values

    def _load(self, block: np.ndarray) -> np.ndarray:
        """Copy the block between separator paddings."""
        n = block.size
        buf = self.s("buf", _FRONT_PAD + n + _BACK_PAD, np.uint8)
        buf[:_FRONT_PAD] = 32
        buf[_FRONT_PAD : _FRONT_PAD + n] = block
        buf[_FRONT_PAD + n :] = 32
        return buf

    def _tokens(self, buf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(starts, ends) of the tokens: the edges of the separator runs."""
        s = self.s
        sep = s("sep", buf.size, bool)
        tmp = s("tmp", buf.size, bool)
        np.less_equal(buf, 32, out=sep)
        sep |= np.equal(buf, 44, out=tmp)
        sep |= np.equal(buf, 127, out=tmp)
        tmp[0] = False
        np.not_equal(sep[1:], sep[:-1], out=tmp[1:])  # tmp[i]: sep[i-1] != sep[i]
        edges = tmp.nonzero()[0]  # the padding makes them start/end pairs
        return edges[0::2], edges[1::2]

    def _digit_dot_masks(self, chars, tmask, digits) -> np.ndarray:
        """16-bit masks (bit j = column j) of the digits and dots of each token.

        ``digits`` receives the (N, 16) digit values of all window bytes, 0
        for non-digits.  np.packbits packs "non-zero", so the dots are packed
        inverted from ``chars ^ '.'`` (one operation instead of two).
        """
        ntok = chars.shape[0]
        cls = self.s("classes", (2, ntok, 16), np.uint8)
        np.subtract(chars, 48, out=digits)
        np.less(digits, 10, out=cls[0].view(bool))
        np.bitwise_xor(chars, 46, out=cls[1])
        masks = np.packbits(cls.reshape(-1), bitorder="little").view("<u2").reshape(2, ntok)
        np.bitwise_not(masks[1], out=masks[1])
        masks &= tmask
        digits *= cls[0]
        return masks

    @staticmethod
    def _check_plain(dig, dot, tmask, len8, first, neg) -> np.ndarray:
        """Tokens  [+-]? (D+ ['.' D*] | '.' D+)  of at most 16 bytes."""
        rest = dig | dot
        rest ^= tmask  # columns that are neither digit nor '.'
        lead_sign = neg | (first == 43)
        ok = rest == 0
        ok |= (rest == 1) & lead_sign
        ok &= (dot & (dot - np.uint16(1))) == 0  # at most one '.'
        ok &= dig != 0
        ok &= len8 <= 16
        return ok

    def _check_exponent_tokens(self, buf, starts, ends, win, idx, dig, dot, tmask, len8, ok, p_exp) -> np.ndarray:
        """Grammar check of the tokens ``idx`` that have other characters.

        Valid means  [+-]? (D+ ['.' D*] | '.' D+) [eE] [+-]? D{1,3}  (longer
        exponents are left to the slow path).  Updates ``ok`` and ``p_exp``
        and returns the exponent values.  A single-bit mask b gives b - 1 =
        the bits below it.
        """
        c = win[idx].view(np.uint8).reshape(idx.size, 16)
        tm, dg, dt = tmask[idx], dig[idx], dot[idx]
        cls = np.empty((2,) + c.shape, dtype=np.uint8)
        np.bitwise_or(c, 32, out=cls[0])
        cls[0] ^= np.uint8(101)  # 0 at 'e'/'E'
        np.subtract(c, 43, out=cls[1])  # '+' -> 0, '-' -> 2
        cls[1] &= np.uint8(0xFD)
        masks = np.packbits(cls.reshape(-1), bitorder="little").view("<u2").reshape(2, idx.size)
        np.bitwise_not(masks, out=masks)
        masks &= tm
        exp, sgn = masks
        one = np.uint16(1)
        exp_m1 = exp - one
        mant = exp_m1 & tm  # columns before the 'e'
        bad = dg | dt
        bad |= exp
        bad |= sgn
        bad ^= tm  # other characters
        bad |= exp & exp_m1  # two 'e'
        bad |= dt & (dt - one)  # two '.'
        bad |= dt & ~mant  # '.' in the exponent
        bad |= sgn & ~(one | (exp << one))  # sign not first nor right after 'e'
        good = bad == 0
        good &= exp != 0
        good &= (dg & mant) != 0  # a mantissa digit
        good &= dg > mant  # an exponent digit (above the 'e')
        pe = np.bitwise_count(exp_m1)
        p_exp[idx] = np.minimum(pe, len8[idx])
        kexp = self._exponent_values(buf, starts[idx], ends[idx], pe, good)
        ok[idx] = good
        return kexp

    @staticmethod
    def _exponent_values(buf, starts, ends, p_exp, good) -> np.ndarray:
        """Values of exponents of at most 3 digits (``good`` cleared otherwise)."""
        e = ends
        at = starts + p_exp + 1  # first byte after the 'e'
        sign_ch = buf[at]
        eneg = sign_ch == 45
        ndig = e - at - (eneg | (sign_ch == 43))
        d1 = buf[e - 1].astype(np.int16) - 48
        d2 = buf[e - 2].astype(np.int16) - 48
        d3 = buf[e - 3].astype(np.int16) - 48
        val = d1 + (ndig >= 2) * 10 * d2 + (ndig >= 3) * 100 * d3
        good &= ndig <= 3
        val[~good] = 0
        return np.where(eneg, -val, val).astype(np.int16)

    def _digits(self, digits, p_exp, ok) -> np.ndarray:
        """R: the digits left of the 'e' as one 16-digit number, in float64.

        The digit matrix is read as two little-endian uint64 (byte j = column
        j), columns from the 'e' on are masked to 0 and SWAR turns the 16
        digit bytes into R = sum d_j 10**(15 - j).  Sets ok = False where
        R >= 2**53 with a full 16-column mantissa (not exact in float64).
        """
        s = self.s
        ntok = p_exp.size
        w = digits.view(np.uint64).reshape(ntok, 2)
        w &= np.take(_BYTES_BELOW, p_exp.astype(np.intp), axis=0, mode="clip")
        _swar_8digits_to_int_inplace(w)
        r = np.multiply(w[:, 0], _U64(100000000), out=s("r", ntok, np.uint64))
        r += w[:, 1]
        ok &= (p_exp < 16) | (r < _U64(1 << 53))
        rf = s("rf", ntok, np.float64)
        np.copyto(rf, r, casting="unsafe")
        return rf

    def _scale(self, r, k, neg, values) -> np.ndarray:
        """values = +-r / 10**-k where -22 <= k <= 0 (one rounding); returns that mask.

        Without an explicit exponent k is always in that range.
        """
        ki = np.negative(k, out=self.s("ki", k.size, np.int16))
        fast = ki.view(np.uint16) <= np.uint16(_MAX_EXACT_K)
        np.clip(ki, 0, _MAX_EXACT_K, out=ki)
        ki <<= 1
        ki |= neg
        np.divide(r, np.take(_SIGNED_POW10, ki), out=values)
        return fast

    @staticmethod
    def _scale_other(r, k, p_exp, neg, idx, values, fast) -> None:
        """The remaining exponents, still with exactly one rounding.

        r * 10**k for 0 < k <= 22; otherwise with M = r / 10**z (exact) and
        k2 = k + z: M * 10**k2 or M / 10**-k2 for |k2| <= 22, or
        (M * 10**(k2 - 22)) * 10**22 when the first product is < 2**53
        (hence exact).  Elements still left are kept for the slow path.
        """
        r, k = r[idx], k[idx].astype(np.intp)
        z = 16 - p_exp[idx].astype(np.intp)
        direct = (k > 0) & (k <= _MAX_EXACT_K)
        mant = np.where(direct, r, r / np.take(_EXACT_POW10, z))
        k = np.where(direct, k, k + z)
        big = k > _MAX_EXACT_K
        pre = np.take(_EXACT_POW10, np.clip(k - _MAX_EXACT_K, 0, _MAX_EXACT_K))
        mant = np.where(big, mant * pre, mant)
        good = np.where(big, (mant < 2.0**53) & (k <= 2 * _MAX_EXACT_K), np.abs(k) <= _MAX_EXACT_K)
        k = np.where(big, _MAX_EXACT_K, np.clip(k, -_MAX_EXACT_K, _MAX_EXACT_K))
        mant *= np.take(_EXACT_POW10, np.maximum(k, 0))
        mant /= np.take(_EXACT_POW10, np.maximum(-k, 0))
        np.negative(mant, out=mant, where=neg[idx])
        values[idx[good]] = mant[good]
        fast[idx[good]] = True


def _blend(cond: np.ndarray, a, b):
    """np.where(cond, a, b) as b + cond * (a - b).

    np.where branches per element and costs ~5 ns each on unpredictable
    masks; the arithmetic form vectorises (exact for integers and for the
    integral floats it is used on).
    """
    return b + cond * (np.asarray(a) - b)


def _token_masks(len8: np.ndarray) -> np.ndarray:
    """(1 << length) - 1 as uint16 (all ones for length >= 16)."""
    t = np.left_shift(np.uint16(1), len8, dtype=np.uint16)
    t -= np.uint16(1)
    return t


def _swar_8digits_to_int_inplace(w: np.ndarray) -> None:
    """In place: uint64 words of 8 digit bytes (first byte most significant) -> value.

    Three multiply-shift rounds merge digits into pairs, pairs into quads and
    quads into the 8-digit number (each partial fits its lane, so no carries
    cross lanes; the top lane's overflow past bit 63 is never needed).
    """
    w *= _U64(10 * 256 + 1)  # byte 2i+1: 10*d[2i] + d[2i+1]
    w >>= _U64(8)
    w &= _U64(0x00FF00FF00FF00FF)
    w *= _U64(100 * 65536 + 1)  # 16-bit lane 2i+1: 100*pair[2i] + pair[2i+1]
    w >>= _U64(16)
    w &= _U64(0x0000FFFF0000FFFF)
    w *= _U64(10000 * (1 << 32) + 1)
    w >>= _U64(32)


class _GrowingArray:
    """Output buffer grown in place (realloc), avoiding a final concatenation."""

    def __init__(self, capacity: int, dtype=np.float64) -> None:
        self.data = np.empty(max(capacity, 16), dtype=dtype)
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
    parser = _BlockParser()
    for pos, stop in _blocks(data, start, end):
        out.extend(parser.parse(data[pos:stop], pos))
    return out.finish()


# ---------------------------------------------------------------------------
# Formatting: text assembled from 4-byte pieces
# ---------------------------------------------------------------------------
#
# Every value becomes a row of "slots", each an index into one table of
# 4-byte pieces (NUL padded): groups of 4 digits in several styles, signs,
# exponents, the indent and the line end.  One np.take turns all rows into
# bytes and the NULs are squeezed out at the end.  A lookup per 4 digits
# replaces per-digit division, and no Python-level work is done per value.

_FORMAT_BLOCK = 1 << 15  # values per block (keeps the work arrays in cache)
_PAGE = 10000  # table pages hold one piece per 4-digit group value
# Pages: FULL '0042', LEAD '\0\0' '42' (no leading zeros, '0' for 0), BLANK,
# STRIP '42' for 4200 (no trailing zeros), NEGLEAD '-42' (g < 1000),
# DOTFULL '.042' and DOTSTRIP '.04' for 40 (g < 1000, 3 digits after '.').
_P_FULL, _P_LEAD, _P_BLANK, _P_STRIP, _P_NEGLEAD, _P_DOTFULL, _P_DOTSTRIP = range(7)
_T_BLANK = _P_BLANK * _PAGE
_T_NAN, _T_INF, _T_NEGINF, _T_MINUS, _T_SPACE = range(7 * _PAGE, 7 * _PAGE + 5)
_EXP_LO = -50
_T_EXP = 7 * _PAGE + 5  # + e10 - _EXP_LO:  'e-45' .. 'e+38'
_TABLE_SIZE = _T_EXP + 100


def _piece(text: bytes) -> int:
    """Up to 4 bytes, NUL padded, as a little-endian uint32."""
    return int.from_bytes(text.ljust(4, b"\0"), "little")


def _build_piece_table() -> np.ndarray:
    """The static part of the piece table (see the page list above)."""
    g = np.arange(_PAGE)
    digits = np.stack([g // 1000, g // 100 % 10, g // 10 % 10, g % 10], axis=1) + 48
    col = np.arange(4)
    ndig = 1 + (g >= 10).astype(int) + (g >= 100) + (g >= 1000)
    nz = digits != 48
    # trailing zeros of the 4-digit text (4 for 0) and of its last 3 digits
    tz4 = np.where(nz.any(axis=1), np.argmax(nz[:, ::-1], axis=1), 4)
    nz3 = nz[:, 1:]
    tz3 = np.where(nz3.any(axis=1), np.argmax(nz3[:, ::-1], axis=1), 3)
    full = digits
    lead = np.where(col >= 4 - ndig[:, None], digits, 0)
    strip = np.where(col < 4 - tz4[:, None], digits, 0)
    neglead = np.where(col == 3 - ndig[:, None], 45, lead)
    neglead[g >= 1000] = 0
    dot3 = np.concatenate([np.full((_PAGE, 1), 46), digits[:, 1:]], axis=1)
    dotfull = np.where(g[:, None] < 1000, dot3, 0)
    dotstrip = np.where(col < 4 - tz3[:, None], dot3, 0)
    dotstrip[g >= 1000] = 0
    blank = np.zeros_like(digits)
    pages = np.stack([full, lead, blank, strip, neglead, dotfull, dotstrip]).astype(np.uint8)
    pieces = pages.reshape(-1, 4).copy().view("<u4").reshape(-1)
    special = [b"nan", b"inf", b"-inf", b"-", b" "]
    special += [b"e%+03d" % e for e in range(_EXP_LO, _EXP_LO + 100)]
    extra = np.array([_piece(p) for p in special], dtype=np.uint32)
    return np.concatenate([pieces, extra])


_PIECES = _build_piece_table()


class _RowLayout:
    """Line layout of value rows:  [indent][value slots][separator].

    ``per_line`` values per line (<= 0: all on one line), separated by one
    space; each line starts with ``indent`` and ends with ``line_end``.
    Blocks of rows start at line starts, so line starts and ends are
    strided row slices.

    Integers save a slot by ending in a "tail" piece: their last 3 digits
    and the first separator byte (' ' or line_end[0]); the rest of line_end
    follows in separator slots.
    """

    def __init__(self, total: int, per_line: int, indent: str, line_end: str) -> None:
        ind = indent.encode("utf-8")
        end = line_end.encode("utf-8")
        if b"\0" in ind or b"\0" in end:
            raise ValueError("indent and line_end must not contain NUL characters")
        ind_pieces = [_piece(ind[i : i + 4]) for i in range(0, len(ind), 4)]
        end_pieces = [_piece(end[i : i + 4]) for i in range(0, len(end), 4)]
        self.table = np.concatenate([_PIECES, np.array(ind_pieces + end_pieces, dtype=np.uint32)])
        self.ind_ids = _TABLE_SIZE + np.arange(len(ind_pieces))
        self.end_ids = _TABLE_SIZE + len(ind_pieces) + np.arange(len(end_pieces))
        self.n_ind = len(ind_pieces)
        self.n_sep = max(1, len(end_pieces))
        # tails: [FULL ' ', LEAD ' ', FULL end0, LEAD end0] x 1000 (see _tail_pieces)
        self.tail_base = self.table.size
        self.table = np.concatenate([self.table, _tail_pieces(end[:1])])
        rest = end[1:]
        rest_pieces = [_piece(rest[i : i + 4]) for i in range(0, len(rest), 4)]
        self.rest_ids = self.table.size + np.arange(len(rest_pieces))
        self.table = np.concatenate([self.table, np.array(rest_pieces, dtype=np.uint32)])
        self.total = total
        self.single_line = per_line <= 0 or per_line >= total
        self.per_line = total if self.single_line else per_line
        if self.single_line:
            self.block = _FORMAT_BLOCK
        else:
            self.block = max(1, _FORMAT_BLOCK // per_line) * per_line
        self.scratch = _Scratch()

    def rows(self, first: int, count: int, body_slots: int, tail: bool = False):
        """Slot index matrix for values first..first+count-1 and its body part.

        Indent and separator slots are filled in; the caller fills the body
        (with ``tail``, its last slot is a tail piece: see the class doc).
        Returns (idx, body, line_last) with line_last 1 for rows ending a line.
        """
        end_ids = self.rest_ids if tail else self.end_ids
        n_sep = end_ids.size if tail else self.n_sep
        ncols = self.n_ind + body_slots + n_sep
        idx = self.scratch("idx", (count, ncols), np.intp)
        ind = idx[:, : self.n_ind]
        sep = idx[:, ncols - n_sep :]
        line_last = np.zeros(count, dtype=np.int8)
        ind[:] = _T_BLANK
        if self.single_line:
            if first == 0:
                ind[0] = self.ind_ids
        else:
            ind[0 :: self.per_line] = self.ind_ids
            line_last[self.per_line - 1 :: self.per_line] = 1
        if first + count == self.total:
            line_last[-1] = 1
        if n_sep:
            sep[:] = _T_BLANK
            if not tail:
                sep[:, 0] = _T_SPACE
            ends = np.flatnonzero(line_last)
            sep[ends, : end_ids.size] = end_ids
        return idx, idx[:, self.n_ind : self.n_ind + body_slots], line_last

    def render(self, idx: np.ndarray) -> np.ndarray:
        """The text of the rows: their pieces without the NUL padding."""
        cells = np.take(self.table, idx, out=self.scratch("cells", idx.shape, np.uint32), mode="clip")
        b = cells.view(np.uint8).reshape(-1)
        keep = np.not_equal(b, 0, out=self.scratch("keep", b.size, bool))
        return b[keep]


def _tail_pieces(sep: bytes) -> np.ndarray:
    """Pieces of 3 digits + a separator byte: FULL ' ', LEAD ' ', FULL sep, LEAD sep.

    LEAD has no leading zeros ('0' for 0); an empty ``sep`` leaves a NUL.
    """
    g = np.arange(1000)
    digits = np.stack([g // 100, g // 10 % 10, g % 10], axis=1) + 48
    ndig = 1 + (g >= 10).astype(int) + (g >= 100)
    lead = np.where(np.arange(3) >= 3 - ndig[:, None], digits, 0)
    out = []
    for ch in (32, sep[0] if sep else 0):
        for d in (digits, lead):
            out.append(np.concatenate([d, np.full((1000, 1), ch)], axis=1))
    return np.concatenate(out).astype(np.uint8).view("<u4").reshape(-1)


def _group_slots(a: np.ndarray, out: np.ndarray, zero_blank: bool = False) -> None:
    """Slot indices of the digits of ``a`` (no leading zeros; '0' for 0).

    ``out`` has one column per group of 4 digits, most significant first,
    and must be wide enough for max(a).  With n = the number of non-zero
    groups above the last one, the group at level L (0 = last) is FULL when
    n > L, LEAD when n == L and BLANK when n < L.  ``zero_blank`` leaves 0
    empty instead of '0' (n = -1).
    """
    ngroups = out.shape[1]
    amax = int(a.max())
    level_count = np.zeros(a.size, dtype=np.int8)
    if zero_blank:
        level_count -= a == 0
    for k in range(1, ngroups):
        if 10 ** (4 * k) <= amax:
            level_count += a >= a.dtype.type(10 ** (4 * k))
    page = np.empty(a.size, dtype=np.intp)
    rest = a
    ten4 = a.dtype.type(_PAGE)
    for j in range(ngroups - 1, -1, -1):
        level = ngroups - 1 - j
        if j:
            q = rest // ten4
            g = rest - q * ten4
            rest = q
        else:
            g = rest
        # page number = BLANK - [n >= level] - [n > level]
        np.greater_equal(level_count, level, out=page, casting="unsafe")
        page += level_count > level
        page *= -_PAGE
        page += g.view(np.int64) if g.dtype == np.uint64 else g
        np.add(page, _T_BLANK, out=out[:, j])


def _ngroups(max_value: int) -> int:
    """Groups of 4 digits needed for a non-negative int."""
    return (len(str(max_value)) + 3) // 4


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


def _format_int_block(v: np.ndarray, layout: _RowLayout, first: int) -> np.ndarray:
    """Text of one block of int64 values."""
    neg = v < 0
    flip = -neg.astype(np.int64)  # all ones where negative
    a = ((v ^ flip) - flip).view(np.uint64)  # |v| (wraps to 2**63 for int64 min)
    amax = int(a.max())
    if amax < 1 << 32:
        a = a.astype(np.uint32)  # cheaper arithmetic
    has_sign = bool(neg.any())
    n_upper = _ngroups(amax // 1000) if amax >= 1000 else 0
    idx, body, line_last = layout.rows(first, v.size, has_sign + n_upper + 1, tail=True)
    if has_sign:
        body[:, 0] = _blend(neg, _T_MINUS, _T_BLANK)
    thousand = a.dtype.type(1000)
    upper, last3 = np.divmod(a, thousand)
    if n_upper:
        _group_slots(upper, body[:, int(has_sign) : -1], zero_blank=True)
    # tail piece: last 3 digits (LEAD if a < 1000) + ' ' or the line end
    tail = body[:, -1]
    np.add(last3.view(np.int64) if last3.dtype == np.uint64 else last3, layout.tail_base, out=tail)
    tail += (a < thousand) * 1000
    tail += line_last * np.intp(2000)
    return layout.render(idx)


# ---------------------------------------------------------------------------
# Float32: shortest round-trip digits
# ---------------------------------------------------------------------------

# Decimal exponents of finite non-zero float32 values lie in [-45, 38].
_F32_E_MIN, _F32_E_MAX = -45, 38
_Q_LO = _F32_E_MIN - 8  # smallest q = e - P + 1 (P <= 9)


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
    """Factors to evaluate m * 10**q as float64, for q in [-53, 38].

    Returns (mul, div, mul2, div2, div3).  For |q| <= 22 the value is
    m * mul / div with one of them 1: one correctly rounded operation on
    exact operands, i.e. exactly float(f"{m}e{q}").  Beyond, the extra
    exact factors are applied too (<= 3 roundings, "inexact").
    """
    rows = []
    for q in range(_Q_LO, _F32_E_MAX + 1):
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
        rows.append((m1, d1, m2, d2, d3))
    return tuple(np.array(col) for col in zip(*rows))


def _inverse_scale_tables() -> tuple[np.ndarray, np.ndarray]:
    """Factors to evaluate t = x / 10**q, for q in [-53, 38].

    For |q| <= 22 it is x * 10**-q or x / 10**q, one correctly rounded
    operation, so an exact tie t = k + 0.5 is computed exactly and rint()
    breaks it to even like numpy's Dragon4 (ties only occur for
    -13 <= q <= 10).  Elsewhere an approximation is enough: the candidates
    m0 - 1 .. m0 + 1 always contain both integers next to the true t.
    """
    mul, div = [], []
    for q in range(_Q_LO, _F32_E_MAX + 1):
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


_SCALES = _scale_tables()
_INV_SCALES = _inverse_scale_tables()


class _Probe:
    """Test P-significant-digit decimals for positive finite float32 values.

    With e = floor(log10(x)) and q = e - P + 1 the nearest P-digit decimal is
    m0 = round(x / 10**q).  A decimal m * 10**q round-trips when
    float32(float64(m * 10**q)) == x, exactly the reader's semantics
    (float() then a cast).

    The round-trip set is an interval around x that is symmetric up to
    2**-53 * x, except when x is a power of two.  So if m0 fails, the other
    neighbour m0 +- 1 can only pass when x is a power of two or when
    x / 10**q is within 1e-6 of a half-integer (which also covers the
    rounding error of that quotient, < 3e-7 for quotients below 10**9 even
    with the approximate scales used when |q| > 22); only those few elements
    test m0 - 1 and m0 + 1.

    Elements whose scale needs more than one rounding (|q| > 22) are decided
    with a bracket of +-2**-50 (far above the <= 2**-51 evaluation error); if
    it straddles a float32 rounding boundary they are flagged in ``unsure``
    for the exact per-element fallback.
    """

    def __init__(self, x: np.ndarray) -> None:
        self.x = x
        self.ax = x.astype(np.float64)
        self.qi_base = _decimal_exponent(self.ax) + (1 - _Q_LO)  # qi = qi_base - P
        self.pow2 = (x.view(np.uint32) & np.uint32(0x7FFFFF)) == 0
        # all of q = e - P + 1 (P = 1..9) in the single-rounding range?
        self.exact = bool(self.qi_base.min() - 9 >= _EXACT_QI_LO and self.qi_base.max() - 1 <= _EXACT_QI_HI)
        self.unsure = np.zeros(x.size, dtype=bool)

    def __call__(self, p: np.ndarray, sel: np.ndarray | None = None):
        """(found, m, qi) for digit counts ``p`` (of the elements ``sel``).

        m is float64, qi = q - _Q_LO.
        """
        x, ax, qi = self.x, self.ax, self.qi_base
        if sel is not None:
            x, ax, qi = x[sel], ax[sel], qi[sel]
        qi = qi - p
        mul, div = np.take(_SCALES[0], qi), np.take(_SCALES[1], qi)
        if self.exact:  # then x / 10**q = x * div / mul, also one rounding
            t = ax * div
            t /= mul
            inexact = None
        else:
            t = ax * np.take(_INV_SCALES[0], qi)
            t /= np.take(_INV_SCALES[1], qi)
            inexact = np.flatnonzero((qi < _EXACT_QI_LO) | (qi > _EXACT_QI_HI))
        m = np.rint(t)
        unsure = np.zeros(x.size, dtype=bool)
        found = _round_trips(m, x, mul, div, qi, inexact, unsure)
        t -= m
        retry = np.abs(t, out=t) > 0.5 - 1e-6
        retry |= self.pow2 if sel is None else self.pow2[sel]
        retry &= ~found
        idx = np.flatnonzero(retry)
        if idx.size:
            sub_inexact = None if inexact is None else np.flatnonzero(np.isin(idx, inexact))
            uns = np.zeros(idx.size, dtype=bool)
            for step in (1.0, -1.0):
                cand = m[idx] + step
                ok = _round_trips(cand, x[idx], mul[idx], div[idx], qi[idx], sub_inexact, uns)
                ok &= ~found[idx]
                m[idx[ok]] = cand[ok]
                found[idx[ok]] = True
            unsure[idx] |= uns
        if inexact is not None:
            self.unsure[inexact if sel is None else sel[inexact]] |= unsure[inexact]
        return found, m, qi


def _round_trips(m, x, mul, div, qi, inexact, unsure) -> np.ndarray:
    """float32(float64(m * 10**q)) == x, per element (see _Probe)."""
    v = m * mul
    v /= div
    ok = v.astype(np.float32) == x
    if inexact is not None and inexact.size:
        w = v[inexact] * np.take(_SCALES[2], qi[inexact])
        w /= np.take(_SCALES[3], qi[inexact])
        w /= np.take(_SCALES[4], qi[inexact])
        lo = (w * (1.0 - 2.0**-50)).astype(np.float32)
        hi = (w * (1.0 + 2.0**-50)).astype(np.float32)
        unsure[inexact] |= lo != hi
        ok[inexact] = lo == x[inexact]
    return ok


_EXACT_QI_LO = -_MAX_EXACT_K - _Q_LO
_EXACT_QI_HI = _MAX_EXACT_K - _Q_LO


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


def _shortest_digits(x32: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shortest round-trip decimal m * 10**q for positive finite float32 ``x32``.

    Round-tripping is monotone in the digit count P (if a P-digit decimal
    round-trips, the nearest (P+1)-digit one on its side is at least as
    close) and P = 9 always works for float32, so P is searched for.  The
    first guess is the P whose decimal spacing just fits the float32 gap
    (a P-digit decimal then surely exists): most values need that P or one
    less, which two probes over all elements settle; the rest are bisected.
    Returns uint64 m without trailing zeros, q, and the number of digits of m.
    """
    probe = _Probe(x32)
    # float32 gap 2**(E - 150) for biased exponent E (subnormals: E = 1)
    biased = np.maximum((x32.view(np.uint32) >> np.uint32(23)).astype(np.int16), 1)
    guess = np.ceil((150 - biased) * np.log10(2.0)).astype(np.int16)
    guess += probe.qi_base.astype(np.int16) + _Q_LO  # + e + 1
    np.clip(guess, 2, 9, out=guess)
    with np.errstate(over="ignore"):  # candidates above FLT_MAX become inf
        found1, m1, qi1 = probe(guess - 1)
        p2 = guess - 2 * found1.view(np.int8)
        np.maximum(p2, 1, out=p2)
        found2, m2, qi2 = probe(p2)
        # found1 & ~found2: guess - 1 digits;  ~found1 & found2: guess digits
        best_m = _blend(found2, m2, m1)
        best_qi = _blend(found2, qi2, qi1)
        best_p = _blend(found2, p2, guess - 1).astype(np.intp)  # digits of best_m
        lo = _blend(found1, 1, guess + 1)
        hi = _blend(found1, p2, 9)  # p2 = guess - 2 passed too, else guess - 1 is kept
        hi += found1 & ~found2
        done = found1 != found2
        done |= found1 & (guess == 2)  # 1 digit
        best_m *= found1 | found2  # 0: no candidate
        rest = np.flatnonzero(~done)
        if rest.size:
            _bisect(probe, rest, lo[rest], hi[rest], best_m, best_qi, best_p)
        need = np.flatnonzero(best_m == 0)  # 9 digits, no candidate kept yet
        found, m, qi = probe(np.full(need.size, 9), need)
    best_m[need] = m
    best_qi[need] = qi
    best_p[need] = 9
    mi = best_m.astype(np.uint64)
    q = best_qi + _Q_LO
    redo = np.flatnonzero(probe.unsure)
    if need.size and not found.all():
        redo = np.union1d(redo, need[~found])
    for i in redo.tolist():
        mi[i], q[i] = _shortest_fallback(float(x32[i]))
        best_p[i] = len(str(mi[i]))
    nd = best_p + (mi >= np.take(_INT_POW10, best_p))  # 10**P has P + 1 digits
    nd -= _strip_trailing_zeros(mi, q)
    return mi, q, nd


def _bisect(probe: "_Probe", idx, lo, hi, best_m, best_qi, best_p) -> None:
    """Bisect the digit count of elements ``idx`` with the answer in [lo, hi].

    best_m/best_qi/best_p hold a candidate with hi digits (or best_m = 0).
    """
    while idx.size:
        p = lo + hi
        p >>= 1
        found, m, qi = probe(p, idx)
        best_m[idx[found]] = m[found]
        best_qi[idx[found]] = qi[found]
        best_p[idx[found]] = p[found]
        hi = _blend(found, p, hi)
        lo = _blend(found, lo, p + 1)
        left = lo < hi
        idx, lo, hi = idx[left], lo[left], hi[left]


def _strip_trailing_zeros(m: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Divide m by 10 while it ends in 0 (in place), adjusting q.

    Returns the number of digits removed per element.
    """
    removed = np.zeros(m.size, dtype=np.intp)
    sel = np.flatnonzero(m.astype(np.uint32) % np.uint32(10) == 0)  # m <= 10**9
    sel = sel[m[sel] != 0]
    while sel.size:
        m[sel] //= _U64(10)
        q[sel] += 1
        removed[sel] += 1
        sel = sel[m[sel] % _U64(10) == 0]
    return removed


def _as_float32(values) -> np.ndarray:
    """Flat float32 array of ``values`` (float64 etc. are rounded to float32)."""
    return np.asarray(values).astype(np.float32, copy=False).reshape(-1)


def _float_fields(x32: np.ndarray):
    """Integer part, fraction digits and exponent of each float32 value.

    Returns (ipart, fpart, nf, e10, sci): the text is ipart, then '.' and
    fpart as nf digits (with leading zeros) when nf > 0, then 'e' e10 when
    sci.  Non-finite values and zeros get ipart = 0, nf = 0.
    """
    size = x32.size
    reg = np.isfinite(x32) & (x32 != 0)
    idx = np.flatnonzero(reg)
    m = np.zeros(size, dtype=np.uint64)
    q = np.zeros(size, dtype=np.intp)
    nd = np.ones(size, dtype=np.intp)
    if idx.size == size:
        m, q, nd = _shortest_digits(np.abs(x32))
    elif idx.size:
        m[idx], q[idx], nd[idx] = _shortest_digits(np.abs(x32[idx]))
    e10 = nd - 1 + q
    sci = (e10 < -4) | (e10 >= 15)
    sci &= reg
    # s digits before the '.' (positional), of which m supplies min(s, nd)
    s = e10 + 1
    s[sci] = 1
    low = nd - np.clip(s, 0, nd)  # digits of m after the '.'
    pw_low = np.take(_INT_POW10, low)
    ipart = m // pw_low
    fpart = m - ipart * pw_low
    ipart *= np.take(_INT_POW10, np.maximum(s - nd, 0))  # zero padding
    nf = low + np.maximum(-s, 0)  # plus zeros between '.' and the digits
    return ipart, fpart, nf, e10, sci


def _fraction_slots(fpart: np.ndarray, nf: np.ndarray, out: np.ndarray) -> None:
    """Slot indices of '.' + nf fraction digits (nothing when nf == 0).

    The first slot holds '.' and 3 digits, the others 4 digits; the group
    holding the last digit uses a STRIP page (the last fraction digit is
    never 0, so this drops exactly the padding), later groups are BLANK.
    """
    ngroups = out.shape[1]
    width = 3 + 4 * (ngroups - 1)
    f = fpart * np.take(_INT_POW10, width - nf)
    last = nf // 4 - (nf == 0)  # group of the last digit (-1: none)
    for j in range(ngroups - 1, -1, -1):
        if j:
            q = f // _U64(_PAGE)
            g = f - q * _U64(_PAGE)
            f = q
        else:
            g = f
        p_full, p_strip = (_P_DOTFULL, _P_DOTSTRIP) if j == 0 else (_P_FULL, _P_STRIP)
        page = (last > j) * ((p_full - _P_BLANK) * _PAGE) + (last == j) * ((p_strip - _P_BLANK) * _PAGE)
        page += _T_BLANK
        np.add(page, g.view(np.int64), out=out[:, j])


def _format_f32_block(x32: np.ndarray, layout: _RowLayout, first: int) -> np.ndarray:
    """Text of one block of float32 values (see _float_fields for the parts)."""
    ipart, fpart, nf, e10, sci = _float_fields(x32)
    nan = np.isnan(x32)
    special = ~np.isfinite(x32)
    neg = np.signbit(x32) & ~nan
    n_int = _ngroups(int(ipart.max()))
    nf_max = int(nf.max())
    n_frac = 0 if nf_max == 0 else 1 + max(0, (nf_max - 3 + 3) // 4)
    any_sci = bool(sci.any())
    # The '-' goes into the integer piece ('-42') when that has < 4 digits.
    merge_sign = n_int == 1 and int(ipart[neg].max(initial=0)) < 1000
    own_sign = bool(neg.any()) and not merge_sign
    idx, body, _ = layout.rows(first, x32.size, own_sign + n_int + n_frac + any_sci)
    col = 0
    if own_sign:
        body[:, 0] = _blend(neg, _T_MINUS, _T_BLANK)
        col = 1
    ints = body[:, col : col + n_int]
    _group_slots(ipart, ints)
    if merge_sign:
        ints[:, 0] += neg * ((_P_NEGLEAD - _P_LEAD) * _PAGE)
    if special.any():
        sp = np.flatnonzero(special)
        ints[sp] = _T_BLANK
        name = np.where(nan[sp], _T_NAN, np.where(neg[sp] & merge_sign, _T_NEGINF, _T_INF))
        ints[sp, n_int - 1] = name
    col += n_int
    if n_frac:
        _fraction_slots(fpart, nf, body[:, col : col + n_frac])
        col += n_frac
    if any_sci:
        body[:, col] = _blend(sci, _T_EXP - _EXP_LO + e10, _T_BLANK)
    return layout.render(idx)


def _format_blocks(flat: np.ndarray, layout: _RowLayout, block_fn, as_bytes: bool = False):
    """Format all values block by block into one growing byte buffer."""
    out = None
    for first in range(0, flat.size, layout.block):
        count = min(layout.block, flat.size - first)
        text = block_fn(flat[first : first + count], layout, first)
        if out is None:  # size the buffer from the first block (+5%)
            out = _GrowingArray(int(text.size * 1.05 * flat.size / count) + 64, np.uint8)
        out.extend(text)
    buffer = out.finish()
    return buffer if as_bytes else str(memoryview(buffer), "utf-8")


def format_numbers(
    values,
    kind: str,
    per_line: int,
    indent: str = "",
    line_end: str = "\n",
    as_bytes: bool = False,
):
    """Format a 1-D or 2-D array of numbers as text lines.

    ``kind`` is ``'f32'`` (shortest round-trip float32 text, see
    :func:`format_float32`) or ``'int'`` (plain decimal, int64 range).
    Values are laid out row-major, ``per_line`` per line (0: all on one
    line), separated by one space; each line starts with ``indent`` and ends
    with ``line_end`` (neither may contain NUL).  No values give ''.
    With ``as_bytes`` the text comes back as a uint8 array (ASCII), which a
    writer can send to a file without decoding and re-encoding it.
    """
    if kind == "int":
        flat = _as_int64(values)
        block_fn = _format_int_block
    elif kind == "f32":
        flat = _as_float32(values)
        block_fn = _format_f32_block
    else:
        raise ValueError(f"unknown kind {kind!r} (expected 'f32' or 'int')")
    if per_line < 0:
        raise ValueError("per_line must be >= 0")
    layout = _RowLayout(flat.size, per_line, indent, line_end)
    if flat.size == 0:
        return np.zeros(0, np.uint8) if as_bytes else ""
    return _format_blocks(flat, layout, block_fn, as_bytes)


def format_float32(values) -> list[str]:
    """Shortest round-trip text of each float32 value (flattened, row-major).

    The digits are the fewest such that ``np.float32(float(s))`` gives back the
    identical bit pattern (the nearest such digits when several exist, as
    ``repr(np.float32(x))`` picks them).  Style is C's %g without trailing
    zeros: positional for decimal exponents -4..14 ('1', '-32', '0.5',
    '0.0001', '123456.7'), otherwise scientific with at least two exponent
    digits ('1e-05', '1e+16', '-3.4028235e+38'); '-0' for negative zero,
    'nan', 'inf', '-inf'.
    """
    flat = _as_float32(values)
    if flat.size == 0:
        return []
    return format_numbers(flat, "f32", per_line=1, line_end="\n").split("\n")[:-1]

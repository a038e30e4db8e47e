"""Lexical layer of the text encoding (format digest §2).

The reader works on structure (names, parentheses, labels) with small regular
expressions, and hands each plain object's data span to :class:`Values`, which
splits it into runs of numbers (parsed in bulk with numpy) and the few other
tokens (keywords, strings, hex blobs, label references).  A 70 MB mesh thus
costs a handful of numpy passes, not millions of Python tokens.
"""
from __future__ import annotations

import re

import numpy as np

WS = " \t\r\n\f\v,"
try:  # possessive (Python 3.11+): the plain form keeps a backtracking entry per comment line (~400 bytes each)
    SKIP_RE = re.compile(r"(?:[\s,]+|#[^\r\n]*)*+")
except re.error:  # pragma: no cover - Python 3.10
    SKIP_RE = re.compile(r"(?:[\s,]+|#[^\r\n]*)*")
NAME_CHUNK_RE = re.compile(r"[^()#\"]*")
TOKEN_RE = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"?|#[^\r\n]*|\||[^\s,"#|()]+', re.S)
NUMBER_RE = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?\Z")
LEAF_STOP_RE = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"|#[^\r\n]*|[()]', re.S)
COMMENT_RE = re.compile(r"#[^\r\n]*")
COMMENT_B_RE = re.compile(rb"#[^\r\n]*")
SPECIAL_CHAR_RE = re.compile(rb"[^\s,0-9eE+.\-]")  # a byte no number contains
SPECIAL_CHAR_S_RE = re.compile(r"[^\s,0-9eE+.\-]")
TOKEN_END_RE = re.compile(rb"[^\s,]*")
WORD_RE = re.compile(r"[^\s,]+")
_SEPARATORS = frozenset(b" \t\r\n\f\v,")
SMALL_SPAN = 512

from .numtext import NumberSyntaxError, parse_numbers as _parse_numbers  # vectorised number parser


class Tok(str):
    """A non-numeric token with its offset in the source."""

    __slots__ = ("pos",)

    def __new__(cls, text: str, pos: int):
        obj = super().__new__(cls, text)
        obj.pos = pos
        return obj


class Mismatch(Exception):
    """The values do not fit a layout."""


class BadNumber(Exception):
    def __init__(self, pos: int, token: str):
        super().__init__(token)
        self.pos = pos
        self.token = token


def parse_number_span(data: bytes, start: int, end: int) -> np.ndarray:
    """All numbers in ``data[start:end]`` (separators: whitespace and commas) as float64."""
    if end - start < SMALL_SPAN:
        text = data[start:end].decode("latin-1")
        out = []
        for m in re.finditer(r"[^\s,]+", text):
            tok = m.group()
            if not NUMBER_RE.match(tok):
                raise BadNumber(start + m.start(), tok)
            out.append(float(tok))
        return np.array(out, np.float64)
    try:
        return _parse_numbers(data, start, end)
    except NumberSyntaxError as exc:
        raise BadNumber(exc.offset, exc.token) from None


def _numbers(buf: bytes, base: int, start: int, end: int) -> np.ndarray:
    try:
        return parse_number_span(buf, start - base, end - base)
    except BadNumber as exc:
        raise BadNumber(exc.pos + base, exc.token) from None


class Values:
    """Cursor over the values of one object: numpy runs of numbers and single tokens."""

    __slots__ = ("items", "i", "j")

    def __init__(self, items: list):
        self.items = items
        self.i = 0
        self.j = 0

    @classmethod
    def from_span(cls, data: bytes, text: str, start: int, end: int) -> "Values":
        """Split ``data[start:end]`` into number runs and tokens.

        Non-numeric tokens are found by searching for a character no number
        contains (a fast C scan), so a 70 MB run of numbers is handed to the
        vectorised parser in large pieces without any per-number Python step.
        """
        if end - start < SMALL_SPAN:
            return cls._small(data, text, start, end)
        items: list = []
        if data.find(b'"', start, end) >= 0:
            _tokens_slow(data, text, start, end, items)
            return cls(items)
        buf, base = data, 0
        if data.find(b"#", start, end) >= 0:
            # comments become blanks of the same length so offsets stay true
            buf = COMMENT_B_RE.sub(lambda m: b" " * len(m.group()), data[start:end])
            base = start
        last = start
        for tok_start, tok_end in _special_tokens(buf, start - base, end - base):
            tok_start += base
            tok_end += base
            if tok_start > last:
                items.append(_numbers(buf, base, last, tok_start))
            tok = text[tok_start:tok_end]
            if "|" in tok and tok != "|":
                _split_bars(tok, tok_start, items)
            else:
                items.append(Tok(tok, tok_start))
            last = tok_end
        if last < end:
            items.append(_numbers(buf, base, last, end))
        return cls([it for it in items if not (isinstance(it, np.ndarray) and it.size == 0)])

    @classmethod
    def _small(cls, data: bytes, text: str, start: int, end: int) -> "Values":
        """Short spans (most objects): str.split and float(), cheaper than any numpy call."""
        span = text[start:end]
        if '"' in span:
            items: list = []
            _tokens_slow(data, text, start, end, items)
            return cls(items)
        if "#" in span:
            span = COMMENT_RE.sub(lambda m: " " * len(m.group()), span)
        if "," in span:
            span = span.replace(",", " ")
        if not SPECIAL_CHAR_S_RE.search(span):
            words = span.split()
            if "_" not in span:
                try:
                    return cls([np.array(list(map(float, words)), np.float64)] if words else [])
                except ValueError:
                    pass
        items = []
        run: list[float] = []
        for m in WORD_RE.finditer(span):
            tok = m.group()
            if NUMBER_RE.match(tok):
                run.append(float(tok))
                continue
            if not SPECIAL_CHAR_S_RE.search(tok):
                raise BadNumber(start + m.start(), tok)
            if run:
                items.append(np.array(run, np.float64))
                run = []
            if "|" in tok and tok != "|":
                _split_bars(tok, start + m.start(), items)
            else:
                items.append(Tok(tok, start + m.start()))
        if run:
            items.append(np.array(run, np.float64))
        return cls(items)

    # -- cursor ---------------------------------------------------------------
    def mark(self) -> tuple[int, int]:
        return self.i, self.j

    def reset(self, mark: tuple[int, int]) -> None:
        self.i, self.j = mark

    def at_end(self) -> bool:
        return self.i >= len(self.items)

    def _advance(self, k: int) -> None:
        item = self.items[self.i]
        self.j += k
        if self.j >= len(item):
            self.i += 1
            self.j = 0

    def peek(self):
        if self.i >= len(self.items):
            return None
        item = self.items[self.i]
        if isinstance(item, Tok):
            return item
        return float(item[self.j])

    def next(self):
        if self.i >= len(self.items):
            raise Mismatch
        item = self.items[self.i]
        if isinstance(item, Tok):
            self.i += 1
            return item
        value = float(item[self.j])
        self._advance(1)
        return value

    def next_number(self) -> float:
        value = self.next()
        if isinstance(value, Tok):
            return token_number(value)
        return value

    def take_numbers(self, n: int, convert=None) -> np.ndarray:
        """The next ``n`` numbers as one float64 array (a view when they lie in one run)."""
        if n == 0:
            return np.zeros(0, np.float64)
        if self.i < len(self.items):
            item = self.items[self.i]
            if not isinstance(item, Tok) and len(item) - self.j >= n:
                out = item[self.j:self.j + n]
                self._advance(n)
                return out
        parts = []
        need = n
        while need:
            if self.i >= len(self.items):
                raise Mismatch
            item = self.items[self.i]
            if isinstance(item, Tok):
                parts.append(np.array([convert(item) if convert else token_number(item)], np.float64))
                self.i += 1
                need -= 1
                continue
            k = min(need, len(item) - self.j)
            parts.append(item[self.j:self.j + k])
            self._advance(k)
            need -= k
        return np.concatenate(parts)

    def position(self) -> int | None:
        """Source offset of the next value when known (tokens only)."""
        for item in self.items[self.i:]:
            if isinstance(item, Tok):
                return item.pos
        return None


def token_number(tok: str) -> float:
    """A number spelled as a keyword-like token: hex integers, inf/nan."""
    low = tok.lower()
    if low.startswith(("0x", "-0x", "+0x")):
        try:
            return float(int(low, 16))
        except ValueError:
            raise Mismatch from None
    if low.lstrip("+-") in ("inf", "infinity", "nan"):
        return float(low)
    raise Mismatch


_SPECIAL_LUT = np.ones(256, bool)
_SPECIAL_LUT[np.frombuffer(b"0123456789eE+-. \t\r\n\f\v,", np.uint8)] = False


def _special_tokens(buf: bytes, start: int, end: int):
    """(start, end) of each whitespace-delimited token in ``buf[start:end]`` that cannot be a number.

    The bytes no number contains are found with one numpy lookup over the
    span (a regex scan of 70 MB costs half a second); tokens are then grown
    around the few hits.
    """
    hits = np.flatnonzero(_SPECIAL_LUT[np.frombuffer(buf, np.uint8, end - start, start)])
    match_end = TOKEN_END_RE.match
    last = start
    for h in hits.tolist():
        p = start + h
        if p < last:
            continue  # inside the token found before
        s = p
        while s > start and buf[s - 1] not in _SEPARATORS:
            s -= 1
        e = match_end(buf, p, end).end()
        yield s, e
        last = e


def _split_bars(tok: str, pos: int, items: list) -> None:
    offset = 0
    for part in re.split(r"(\|)", tok):
        if part:
            items.append(Tok(part, pos + offset))
        offset += len(part)


def _tokens_slow(data: bytes, text: str, start: int, end: int, items: list) -> None:
    """Tokenise a span that holds strings; numbers are grouped into runs."""
    run: list[float] = []
    for m in TOKEN_RE.finditer(text, start, end):
        tok = m.group()
        if tok.startswith("#"):
            continue
        if NUMBER_RE.match(tok):
            run.append(float(tok))
            continue
        if run:
            items.append(np.array(run, np.float64))
            run = []
        items.append(Tok(tok, m.start()))
    if run:
        items.append(np.array(run, np.float64))


# ---- strings ----------------------------------------------------------------------

_ESCAPES = {"n": "\n", "r": "\r", "t": "\t", "a": "\a", "b": "\b", "f": "\f", "v": "\v", "\\": "\\", '"': '"', "'": "'"}
_UNESCAPE_RE = re.compile(r"\\(.)", re.S)


def unescape(tok: str) -> bytes:
    """The bytes of a quoted string token (unknown escapes give the character itself)."""
    if len(tok) < 2 or not tok.endswith('"') or tok.endswith('\\"') and not tok.endswith('\\\\"'):
        raise Mismatch
    body = tok[1:-1]
    if "\\" in body:
        body = _UNESCAPE_RE.sub(lambda m: _ESCAPES.get(m.group(1), m.group(1)), body)
    return body.encode("latin-1")


_ESCAPE_OUT = {"\\": "\\\\", '"': '\\"', "\n": "\\n", "\r": "\\r", "\t": "\\t", "\a": "\\a", "\b": "\\b", "\f": "\\f", "\v": "\\v"}
_ESCAPE_OUT_RE = re.compile(r'[\\"\n\r\t\a\b\f\v]')


def quote(value: bytes) -> str:
    text = value.decode("latin-1")
    return '"' + _ESCAPE_OUT_RE.sub(lambda m: _ESCAPE_OUT[m.group()], text) + '"'


# ---- line and column ------------------------------------------------------------------

class LineMap:
    """Offset -> (line, column), built only when a finding needs it. CR, LF and CRLF each end a line."""

    def __init__(self, data: bytes):
        self.data = data
        self._starts: np.ndarray | None = None

    def locate(self, offset: int) -> tuple[int, int]:
        if self._starts is None:
            b = np.frombuffer(self.data, np.uint8)
            lf = b == 10
            cr = b == 13
            cr_alone = cr.copy()
            cr_alone[:-1] &= ~lf[1:]
            ends = np.flatnonzero(lf | cr_alone)
            self._starts = np.concatenate(([0], ends + 1))
        line = int(np.searchsorted(self._starts, offset, side="right"))
        return line, offset - int(self._starts[line - 1]) + 1

"""Line-oriented text formats (OBJ, ASCII PLY and STL) read with numpy, not a Python loop per line.

:class:`Lines` finds every line's first token (its keyword) in one pass over the bytes; :meth:`Lines.numbers`
parses the rest of all lines with one keyword at once (through :func:`threedmf.io.numtext.parse_numbers`)
and says how many numbers each line held, so a reader checks shapes instead of trusting the file.
"""
from __future__ import annotations

import numpy as np

from .interop import InteropError
from .numtext import NumberSyntaxError, parse_numbers


def _is_space(b: np.ndarray) -> np.ndarray:
    return (b <= 32) | (b == 127)


class Lines:
    """The lines of a text file: start, end (exclusive, before the line break) and first token of each."""

    def __init__(self, data: bytes, what: str):
        self.what = what
        buf = np.frombuffer(data, np.uint8).copy()
        buf[buf == 13] = 10  # CR and CRLF line ends (classic Mac files) as LF; empty lines are harmless
        if not len(buf) or buf[-1] != 10:
            buf = np.append(buf, np.uint8(10))
        self.buf = buf
        nl = np.flatnonzero(buf == 10)
        self.ends = nl
        self.starts = np.r_[0, nl[:-1] + 1]
        space = _is_space(buf)  # LF counts as space, so every scan below stops at its line's end
        moving = space & (buf != 10)  # skip an indent, but never past the line's LF
        self.tok_start = _advance(moving, self.starts)
        self.blank = self.tok_start >= self.ends
        self.tok_end = _advance(~space, self.tok_start)
        self.tok_len = self.tok_end - self.tok_start

    def __len__(self) -> int:
        return len(self.starts)

    def keyword(self, word: bytes) -> np.ndarray:
        """Boolean mask of the lines whose first token is ``word`` (exact, case-sensitive)."""
        mask = self.tok_len == len(word)
        idx = np.flatnonzero(mask)
        for j, ch in enumerate(word):
            ok = self.buf[np.minimum(self.tok_start[idx] + j, len(self.buf) - 1)] == ch
            mask[idx[~ok]] = False
        return mask

    def rest(self, i: int) -> str:
        """The text after the keyword of line ``i`` (for the few lines read one by one: names, materials)."""
        return bytes(self.buf[self.tok_end[i]:self.ends[i]]).decode("utf-8", "replace").strip()

    def gather(self, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The bytes after the keyword of the selected lines, each ending in LF; and each line's start in them."""
        sel = np.flatnonzero(mask)
        lo = self.tok_end[sel]
        hi = self.ends[sel] + 1  # with its LF
        lengths = hi - lo
        offsets = np.cumsum(lengths) - lengths
        if len(sel) == len(self.starts) and (lo == self.starts).all():
            return self.buf, offsets  # every line, whole (ASCII PLY bodies): no copy
        # one byte mask from +1/-1 marks (the ranges never overlap), then one boolean take
        marks = np.zeros(len(self.buf) + 1, np.int8)
        marks[lo] += 1
        marks[hi] -= 1
        inside = np.cumsum(marks[:-1], dtype=np.int8).view(bool)
        return self.buf[inside], offsets

    def numbers(self, mask: np.ndarray, slash: bool = False,
                gathered: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """All numbers after the keyword of the selected lines (flat float64) and how many each line holds.

        With ``slash``, ``/`` separates numbers too (OBJ face corners); ``gathered`` is a
        :meth:`gather` result to reuse."""
        text, offsets = gathered if gathered is not None else self.gather(mask)
        if slash:
            text = text.copy()
            text[text == ord("/")] = 32
        counts = token_counts(text, offsets)
        try:
            values = parse_numbers(text)
        except NumberSyntaxError as exc:
            line = self.line_of(mask, offsets, exc.offset)
            raise InteropError(f"{self.what} line {line}: {exc.token!r} is not a number") from None
        if len(values) != counts.sum():  # a separator numtext knows (',') that we do not count
            raise InteropError(f"{self.what}: numbers could not be told apart (commas in number lines?)")
        return values, counts

    def line_of(self, mask: np.ndarray, offsets: np.ndarray, pos: int) -> int:
        """1-based line number in the file of byte ``pos`` of a :meth:`gather` result."""
        k = int(np.searchsorted(offsets, pos, side="right")) - 1
        return int(np.flatnonzero(mask)[max(k, 0)]) + 1


def _advance(moving: np.ndarray, pos: np.ndarray, steps: int = 64) -> np.ndarray:
    """From each position, the first byte not flagged ``moving`` (every scan ends at a line's LF, never flagged).

    Indents and keywords are short, so a few vectorised steps settle almost every line; the rare
    position still moving after ``steps`` steps is finished with a search of its own.
    """
    pos = pos.copy()
    active = np.flatnonzero(moving[pos])
    for _ in range(steps):
        if not active.size:
            return pos
        pos[active] += 1
        active = active[moving[pos[active]]]
    for i in active:  # very long first tokens (names): one search each
        hit = np.flatnonzero(~moving[pos[i]:])
        pos[i] += int(hit[0])
    return pos


def token_counts(text: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Whitespace-separated tokens of each line of ``text`` (lines start at ``offsets``)."""
    if not len(offsets):
        return np.zeros(0, np.int64)
    sep = _is_space(text) | (text == ord(","))
    start = ~sep & np.r_[True, sep[:-1]]
    return np.add.reduceat(start, offsets, dtype=np.int64)

"""Runs of same-named small objects in text, decoded in one numpy pass.

A text file of 100k ``Triangle ( 9 numbers )`` spends nearly all its time in
per-object Python steps: a head, a data span, a cursor over the values, a
layout trial, checks and a node.  Most such files are long runs of one type
whose layouts are a fixed number of numbers, so a run is read the way the
binary reader reads a run of identical headers:

* one regular expression finds how far the run goes; it accepts only objects
  whose data are valid number tokens (the syntax of the text reader's
  ``NUMBER_RE``) separated by blanks and commas, so nothing in a run can be a
  finding of the lexical layer, and it stops at the first object that is not
  such an object (a label, a comment inside it, a string, a bad number);
* all numbers of the run are parsed at once by :mod:`.numtext` (bit for bit
  ``float(token)``, as the per-object path) and the number of tokens of each
  object is counted with numpy;
* the objects of each value count are decoded by the first layout of that
  count, a whole column at a time, with the checks of :mod:`.text_codec`
  (Float32 range, integer range and integrality) applied per object.

Objects that fail a check, or whose count fits no layout, are handed back to
the reader's ordinary path (``None`` in :attr:`Run.nodes`), which reports them
exactly as before.  A run is only taken when it holds at least
:data:`MIN_RUN` objects, so short mixtures cost one failed match each.
"""
from __future__ import annotations

import re
from typing import Any, Callable

import numpy as np

from threedmf.model.catalogue import Layout, ObjectType
from threedmf.model.catalogue_data import CATALOGUE
from threedmf.model.layouts import complete_fields
from threedmf.model.node import Node
from threedmf.model.primitives import FLAG_TABLES

from .numtext import NumberSyntaxError, parse_numbers

MIN_RUN = 8  # fewer objects in a row are read one by one (the set-up costs about as much as 3 objects)
MAX_RUN = 4096  # objects decoded per pass: bounds the temporary arrays (a run continues in the next pass)

# types whose reading does more than decode values (links to other objects, state of the reader)
_EXCLUDED = frozenset({"container", "reference", "3dmetafile", "begingroup", "endgroup", "tableofcontents",
                       "unknownbinary", "unknowntext", "attributearray", "trimesh", "type"})
_SIMPLE_NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
_F32_OVERFLOW = float.fromhex("0x1.ffffffp+127")
_INT_RANGES = {"u1": (0, 0xFF), "i1": (-0x80, 0x7F), "u2": (0, 0xFFFF), "i2": (-0x8000, 0x7FFF),
               "u4": (0, 0xFFFFFFFF), "i4": (-0x80000000, 0x7FFFFFFF)}  # exact in float64 (8-byte ints are not)
_KINDS = frozenset({"f4", "f8"}) | frozenset(_INT_RANGES)

_SEP = r"[ \t\r\n\f\v,]"  # blanks both the number parser and str.split() agree on
_NUM = r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?"  # text_lex.NUMBER_RE, ASCII digits
try:  # possessive (Python 3.11+): no backtracking state kept per object or per number
    re.compile(r"a*+")
    _P = "+"
except re.error:  # pragma: no cover - Python 3.10: plain quantifiers (runs are capped at MAX_RUN objects)
    _P = ""
_BODY = rf"{_SEP}*{_P}(?:(?:{_NUM})(?=[ \t\r\n\f\v,)]){_SEP}*{_P})*{_P}"
_BETWEEN = r"(?:[\s,]+|#[^\r\n]*)*" + _P  # what skip() passes over (comments are blanked before parentheses are counted)
_LABEL = r"(?:[A-Za-z0-9_.\-]+:[ \t\r\n\f\v]+)?" + _P  # one plain label word (odd labels end the run)
_LABEL_B_RE = re.compile(rb"([A-Za-z0-9_.\-]+):")


class _FieldPlan:
    """One field of a fixed layout: ``width`` numbers, decoded as ``kind``."""

    __slots__ = ("name", "kind", "width", "shape", "components")

    def __init__(self, name: str, kind: str, width: int, shape: tuple[int, ...] | None, components: int):
        self.name = name
        self.kind = kind
        self.width = width
        self.shape = shape  # per-object array shape, None for a tuple or a scalar
        self.components = components


class _LayoutPlan:
    """A layout chosen by value count, with what completes its fields to the full layout's."""

    __slots__ = ("layout", "fields", "complete")

    def __init__(self, layout: Layout, fields: list[_FieldPlan], complete: Callable[[dict], dict] | None):
        self.layout = layout
        self.fields = fields
        self.complete = complete  # None: the full layout itself


class Plan:
    """How runs of one type name are read: the pattern of a run and a layout per value count."""

    __slots__ = ("type", "run_re", "name_length", "by_count")

    def __init__(self, t: ObjectType, run_re: re.Pattern, name_length: int, by_count: dict[int, _LayoutPlan | None]):
        self.type = t
        self.run_re = run_re
        self.name_length = name_length
        self.by_count = by_count


class Run:
    """The objects of one run: decoded nodes, or None where the ordinary path must read the object."""

    __slots__ = ("end", "locs", "names", "labels", "bodies", "nodes", "stacked")

    def __init__(self, end: int, locs: list[int], names: list[int], labels: dict[int, str], bodies: list[int],
                 nodes: list[Node | None]):
        self.end = end  # just past the last object's ')'
        self.locs = locs  # offset of each object (its label, else its name), as the reader's heads give
        self.names = names  # offset of each object's name
        self.labels = labels  # object index -> its label
        self.bodies = bodies  # offset just after each object's '('
        self.nodes = nodes
        self.stacked: list[tuple[list[Node], dict[str, np.ndarray]]] = []  # decoded arrays, for validation


def _field_plan(f) -> _FieldPlan | None:
    prim = f.primitive
    kind = prim.scalar
    comps = prim.components
    if not f.is_array and comps == 1 and (prim.semantic == "flags" or f.enum in FLAG_TABLES):
        kind = "u4"  # a flags value is read as Uns32 whatever its width (text_codec._decode_flags)
    if kind not in _KINDS:
        return None
    if f.is_array:
        if not f.count.isdigit():
            return None  # sized by another field: only a real decode can tell
        n = int(f.count)
        return _FieldPlan(f.name, kind, n * comps, (n, comps) if comps > 1 else (n,), comps)
    return _FieldPlan(f.name, kind, comps, None, comps)


def _immutable(value: Any) -> bool:
    if isinstance(value, tuple):
        return all(isinstance(v, (int, float)) for v in value)
    return isinstance(value, (int, float, str, bytes)) or value is None


def completer(t: ObjectType, layout: Layout) -> Callable[[dict], dict] | None:
    """What gives fields read in ``layout`` the full layout's (``complete_fields``); None for the full layout.

    An empty layout's defaults are made once and copied when they are all immutable values (a Box ( )
    per line is common), otherwise ``complete_fields`` runs per object as it always did.
    """
    if layout is t.layouts[0]:
        return None
    if not layout.fields:
        template = complete_fields(t, layout, {})
        if all(_immutable(v) for v in template.values()):
            return lambda _fields: dict(template)  # the defaults are shared values either way
    return lambda fields: complete_fields(t, layout, fields)


def build_plan(name: str) -> Plan | None:
    """The run plan of a type name as spelled (None: objects of this name are read one by one)."""
    if not _SIMPLE_NAME_RE.match(name) or name.lower() in _EXCLUDED:
        return None
    t = CATALOGUE.lookup_name(name)
    if t is None or t.structural or t.custom or not t.layouts or t.name.lower() in _EXCLUDED:
        return None
    by_count: dict[int, _LayoutPlan | None] = {}
    for layout in t.layouts:
        plans = [_field_plan(f) for f in layout.fields]
        if any(p is None for p in plans):
            break  # what this layout accepts is known only by trying it: the layouts after it cannot be chosen by count
        count = sum(p.width for p in plans)
        if count in by_count:
            continue  # the first layout of a count wins (a later one is tried by the ordinary path)
        by_count[count] = _LayoutPlan(layout, plans, completer(t, layout)) if layout.when is None else None
    if not any(by_count.values()):
        return None
    word = re.escape(name)
    obj = rf"{_LABEL}(?i:{word})[ \t\r\n\f\v]*{_P}\({_BODY}\)"
    # ASCII: the name matches its own spellings only, and the blanks are those both number parsers agree on
    run_re = re.compile(rf"(?:{obj}{_BETWEEN}){{0,{MAX_RUN}}}{_P}", re.ASCII)
    return Plan(t, run_re, len(name), by_count)


def _blank_comments(buf: np.ndarray) -> None:
    """Blank every ``#`` comment (to the line end) in ``buf``, in a few numpy passes."""
    hashes = np.flatnonzero(buf == 35)
    line_ends = np.flatnonzero((buf == 10) | (buf == 13))
    at = np.searchsorted(line_ends, hashes)
    ends = np.append(line_ends, len(buf))[at]
    delta = np.zeros(len(buf) + 1, np.int32)
    np.add.at(delta, hashes, 1)
    np.add.at(delta, ends, -1)
    buf[np.cumsum(delta[:-1]) > 0] = 32


class RunReader:
    """Finds and decodes runs for one text reader (plans are kept per lower-case name)."""

    def __init__(self, data: bytes, text: str):
        self.data = data
        self.text = text
        self._plans: dict[str, Plan | None] = {}
        self.no_run_until = -1  # objects before this offset were found not to start a run

    def read(self, name: str, start: int) -> Run | None:
        """The run of objects named ``name`` starting at ``start`` (the first object's label or name), or None."""
        if start < self.no_run_until:
            return None
        key = name.lower()
        plan = self._plans.get(key, False)
        if plan is False:
            plan = self._plans[key] = build_plan(name)
        if plan is None:
            return None
        m = plan.run_re.match(self.text, start)
        end = m.end()
        if self.text.count(")", start, end) < MIN_RUN:  # objects hold no other ')' (comments may: a guess)
            self.no_run_until = end
            return None
        run = self._decode(plan, start, end)
        if run is None:
            self.no_run_until = end
        return run

    def _decode(self, plan: Plan, start: int, end: int) -> Run | None:
        data = self.data
        buf = np.frombuffer(data, np.uint8, end - start, start).copy()
        if data.find(b"#", start, end) >= 0:  # comments between objects (none inside: the pattern allows none)
            _blank_comments(buf)
        opens = np.flatnonzero(buf == 40)
        closes = np.flatnonzero(buf == 41)
        n = len(closes)
        if len(opens) != n or n < MIN_RUN:
            return None  # not the shape the pattern promises, or too short: leave it to the ordinary path
        # each name ends at the last byte before its '(' that is not a blank (only blanks lie between them)
        solid = np.flatnonzero((buf > 32) & (buf != 40))
        names = (solid[np.searchsorted(solid, opens) - 1] + (start + 1 - plan.name_length)).tolist()
        locs = names
        labels: dict[int, str] = {}
        if data.find(b":", start, end) >= 0:  # labels: the only ':' outside comments
            found = [(m.start(), m.group(1)) for m in _LABEL_B_RE.finditer(buf.tobytes())]
            if found:
                locs = list(names)
                owners = np.searchsorted(opens, [at for at, _ in found]).tolist()  # the object whose '(' follows
                for i, (at, label) in zip(owners, found):
                    labels[i] = label.decode("latin-1")
                    locs[i] = start + at
        end = start + int(closes[-1]) + 1
        delta = np.zeros(len(buf) + 1, np.int8)
        delta[opens + 1] = 1
        delta[closes] -= 1
        inside = np.cumsum(delta[:-1], dtype=np.int8).astype(bool)
        buf[~inside] = 32  # names, parentheses and what lies between objects become blanks
        sep = (buf <= 32) | (buf == 44)
        token_starts = np.flatnonzero(sep[:-1] & ~sep[1:]) + 1
        counts = np.searchsorted(token_starts, closes) - np.searchsorted(token_starts, opens)
        try:
            numbers = parse_numbers(buf)
        except NumberSyntaxError:
            return None
        if len(numbers) != int(counts.sum()):
            return None
        first = np.concatenate(([0], np.cumsum(counts)[:-1]))
        nodes: list[Node | None] = [None] * n
        run = Run(end, locs, names, labels, (opens + start + 1).tolist(), nodes)
        t = plan.type
        for count in np.unique(counts).tolist():
            lp = plan.by_count.get(count)
            if lp is None:
                continue
            which = np.flatnonzero(counts == count)
            if len(which) == n:
                matrix = numbers.reshape(n, count)
            else:
                matrix = numbers[first[which][:, None] + np.arange(count)]
            self._decode_group(t, lp, matrix, which, locs, run)
        return run

    @staticmethod
    def _decode_group(t: ObjectType, lp: _LayoutPlan, matrix: np.ndarray, which: np.ndarray, locs: list[int],
                      run: Run) -> None:
        """Decode objects ``which`` of the run (one row of ``matrix`` each) with one layout."""
        rows = len(which)
        bad = np.zeros(rows, bool)
        columns: list = []
        arrays: dict[str, np.ndarray] = {}
        off = 0
        for fp in lp.fields:
            block = matrix[:, off:off + fp.width]
            off += fp.width
            if fp.kind[0] == "f":
                if fp.kind == "f4":
                    magnitude = np.abs(block)
                    bad |= ((magnitude >= _F32_OVERFLOW) & np.isfinite(magnitude)).any(axis=1)
            else:
                lo, hi = _INT_RANGES[fp.kind]
                with np.errstate(invalid="ignore"):
                    ok = (np.isfinite(block) & (block == np.floor(block)) & (block >= lo) & (block <= hi)).all(axis=1)
                bad |= ~ok
            columns.append((fp, block))
        good = np.flatnonzero(~bad)
        if not len(good):
            return
        if len(good) < rows:
            which = which[good]
            columns = [(fp, block[good]) for fp, block in columns]
        values = []
        for fp, block in columns:
            if fp.shape is not None:
                arr = block.astype(np.dtype(fp.kind)).reshape((len(which),) + fp.shape)
                arrays[fp.name] = arr
                values.append(arr)  # row i is object i's array (a view, as the binary run reader gives)
                continue
            if fp.kind == "f4":
                block = block.astype(np.float32).astype(np.float64)
            parts = block.tolist() if fp.kind[0] == "f" else block.astype(np.int64).tolist()
            values.append([tuple(p) for p in parts] if fp.components > 1 else [p[0] for p in parts])
        names = [fp.name for fp in lp.fields]
        layout_name = lp.layout.name
        complete = lp.complete
        group = t.category == "group"
        new = object.__new__
        made: list[Node] = []
        append = made.append
        nodes = run.nodes
        idx = which.tolist()
        if len(values) == 1 and complete is None and not group:
            only = names[0]
            for i, value in zip(idx, values[0]):  # the hot loop: 100k Triangles in a row are common
                node = new(Node)
                node.type = t
                node.fields = {only: value}
                node.children = []
                node.layout = layout_name
                node.loc = locs[i]
                nodes[i] = node
                append(node)
        else:
            rows_of_values = zip(*values) if values else ((),) * len(idx)
            for i, vals in zip(idx, rows_of_values):
                fields = dict(zip(names, vals))
                node = new(Node)
                node.type = t
                node.fields = complete(fields) if complete is not None else fields
                node.children = []
                node.layout = layout_name
                node.loc = locs[i]
                if group:
                    node.members = []
                nodes[i] = node
                append(node)
        if arrays:
            run.stacked.append((made, arrays))

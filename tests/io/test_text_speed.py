"""The text reader stays linear, and its run decoder reads exactly what the one-by-one path reads.

Speed is checked through what the reader does, not through timings: how many objects take the
per-object path, how much text the run pattern scans, how many objects are decoded in runs, for a
file of N objects against one of 2N.  Exactness is checked by reading the same text twice, with runs
and with runs switched off (``text_runs.MIN_RUN`` beyond any file), and comparing every node, field
bit, location and finding (with its line:column).
"""
from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from threedmf.io import read_bytes, text_reader, text_runs
from threedmf.model import Node, UnknownNode

HEADER = "3DMetafile ( 1 6 Normal toc> )\n"
SCALE = max(float(os.environ.get("THREEDMF_FUZZ_SCALE", "1")), 0.01)
SETTINGS = settings(max_examples=max(1, int(60 * SCALE)), deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# ---- comparing two reads ---------------------------------------------------------------

def _value(v):
    if isinstance(v, np.ndarray):
        return ("array", v.dtype.str, v.shape, v.tobytes())
    if isinstance(v, float):
        return ("float", v.hex() if v == v else "nan")
    if isinstance(v, tuple):
        return ("tuple",) + tuple(_value(x) for x in v)
    return (type(v).__name__, repr(v))


def _node(n: Node):
    fields = tuple((k, _value(v)) for k, v in n.fields.items())
    extra = (n.name, n.text) if isinstance(n, UnknownNode) else ()
    return (type(n).__name__, n.type_name, n.layout, n.loc, n.label, n.boxed, fields, extra,
            tuple(_node(c) for c in n.children),
            None if n.members is None else tuple(_node(c) for c in n.members))


def _doc(doc):
    return (tuple(_node(n) for n in doc.roots),
            tuple((f.severity, f.message, f.path, f.location.offset, f.location.line, f.location.column)
                  for f in doc.findings))


def _without_runs(data: bytes):
    with pytest.MonkeyPatch.context() as m:
        m.setattr(text_runs, "MIN_RUN", 10 ** 9)
        return read_bytes(data)


def _read_both(text: str):
    data = text.encode("latin-1")
    return read_bytes(data), _without_runs(data)


# ---- objects to build files from -----------------------------------------------------------

GOOD_NUMBER = st.one_of(
    st.integers(-5, 300).map(str),
    st.floats(-1e6, 1e6, allow_nan=False, width=32).map(lambda x: repr(float(x))),
    st.sampled_from(["0", "-0", "1.", ".5", "+2", "1e3", "-2.5E-3", "4294967295", "4294967296", "3.4e38", "3.5e38",
                     "1e999", "-1e999", "0.5", "255", "256", "-1", "1e-50"]),
)
BAD_TOKEN = st.sampled_from(["1e", "--1", "1.2.3", "x", "e", ".", "+", "0x1F", "inf", "nan", "1_0", "Normal",
                             '"s"', "1)", "(", "#c\n"])
NAMES = ["Triangle", "Box", "Point", "Line", "DiffuseColor", "Translate", "Matrix", "Ellipsoid", "Torus", "Rotate",
         "FillStyle", "DisplayGroup", "PointLight", "AntiAliasStyle", "Marker", "Polygon"]
COUNTS = {"Triangle": 9, "Box": 12, "Point": 3, "Line": 6, "DiffuseColor": 3, "Translate": 3, "Matrix": 16,
          "Ellipsoid": 16, "Torus": 13, "Rotate": 2, "FillStyle": 1, "DisplayGroup": 0, "PointLight": 5,
          "AntiAliasStyle": 3, "Marker": 12, "Polygon": 7}
SEPS = st.sampled_from([" ", "  ", "\n", "\t", ", ", "\r\n", " ,", "\x0b", " \xa0", "\x85 ", "\x1c", "\x7f"])


@st.composite
def small_object(draw, name: str) -> str:
    n = COUNTS[name]
    n = draw(st.sampled_from([n, n, n, n, 0, n - 1, n + 1, 12, 16, 4])) if draw(st.booleans()) else n
    tokens = [draw(GOOD_NUMBER) for _ in range(max(n, 0))]
    if tokens and draw(st.integers(0, 9)) == 0:
        tokens[draw(st.integers(0, len(tokens) - 1))] = draw(BAD_TOKEN)
    spelled = draw(st.sampled_from([name, name, name, name.lower(), name.upper()]))
    label = draw(st.sampled_from(["", "", "", "", "", "", "lab: "]))
    gap = draw(st.sampled_from([" ", "", "\n", "  "]))
    body = "".join(draw(SEPS) + t for t in tokens)
    return f"{label}{spelled}{gap}({body}{draw(SEPS)})"


@st.composite
def object_file(draw) -> str:
    parts = [HEADER]
    for _ in range(draw(st.integers(1, 6))):
        name = draw(st.sampled_from(NAMES))
        for _ in range(draw(st.integers(1, 30))):
            parts.append(draw(small_object(name if draw(st.integers(0, 7)) else draw(st.sampled_from(NAMES)))))
            parts.append(draw(st.sampled_from(["\n", " ", "\n\n", ",", "\n# note (x)\n", "\t", "\xa0", "\r"])))
    if draw(st.booleans()):
        cut = draw(st.integers(len(HEADER), sum(map(len, parts))))
        return "".join(parts)[:cut]
    return "".join(parts)


@SETTINGS
@given(object_file())
def test_runs_read_exactly_what_the_one_by_one_path_reads(text):
    try:
        with_runs, without = _read_both(text)
    except Exception as exc:  # a refused file must be refused the same way with and without runs
        with pytest.raises(type(exc)) as again:
            _without_runs(text.encode("latin-1"))
        assert str(again.value) == str(exc)
        return
    assert _doc(with_runs) == _doc(without)


def _triangles(n: int, bad_every: int = 0) -> str:
    rows = []
    for i in range(n):
        values = " ".join(f"{(i * 9 + k) % 97 * 0.25}" for k in range(9 if not bad_every or i % bad_every else 8))
        rows.append(f"Triangle ( {values} )\n")
    return HEADER + "".join(rows)


@pytest.mark.parametrize("text", [
    _triangles(100),
    _triangles(100, bad_every=3),  # every third has 8 values: kept verbatim with a warning each
    HEADER + "Box ( )\n" * 50 + "Box ( 1 0 0 0 1 0 0 0 1 0 0 0 )\n" * 20 + "Box ( 1 0 0 2 0 0 0 0 1 0 0 0 )\n" * 10,
    HEADER + "Triangle ( 0 0 0 1 1 1 2 2 2 )\n" * 20,  # degenerate: 20 validation warnings with line:column
    HEADER + "BeginGroup ( DisplayGroup ( ) )\n" + "Point ( 1 2 3 )\n" * 30 + "EndGroup ( )\n",
    HEADER + "Container ( Triangle ( 0 0 0 1 0 0 0 1 0 )\n" + "DiffuseColor ( 1 0 0 )\n" * 20 + ")\n",
    HEADER + "FillStyle ( 0 )\n" * 10 + "FillStyle ( 4294967296 )\n" + "FillStyle ( 1.5 )\n" + "FillStyle ( 2 )\n" * 10,
    HEADER + "Translate ( 1 2 3 )\n" * 10 + "Translate ( 1 2 3e39 )\n" + "Translate ( 1 2 1e999 )\n" * 9,
    # labels (a TOC and a Reference resolve through them; a label defined twice is a finding) and comments
    HEADER + "".join(f"t{i}: Point ( {i} 0 0 )\n" for i in range(30)) + "t3: Point ( 1 1 1 )\nReference ( 1 )\n"
    "toc: TableOfContents ( next> 3 0 1 16 1 1 t7> )\n",
    HEADER + "Box ( ) # ) ( x: y # z\n" * 20 + "Box ( )#\r" * 10 + "Box ( 1 0 0 0 1 0 0 0 1 0 0 0 ) # (\r\n" * 10,
    HEADER + "a,b: Box ( )\n" * 10 + "a: b: Box ( )\n" * 10 + "-1: Box ( )\n" * 10 + "a:Box ( )\n" * 10
    + "x.y-z_0: Box ( )\n" * 10 + "l: \n Box\n( )\n" * 10,
])
def test_runs_match_the_one_by_one_path_on_typical_files(text):
    with_runs, without = _read_both(text)
    assert _doc(with_runs) == _doc(without)


def test_a_run_of_triangles_is_not_read_object_by_object(monkeypatch):
    """100 good Triangles take no per-object step; in a run with bad ones only the bad ones do."""
    calls = []
    original = text_reader.TextReader.read_object

    def counting(self, *args, **kwargs):
        calls.append(args[2])
        return original(self, *args, **kwargs)

    monkeypatch.setattr(text_reader.TextReader, "read_object", counting)
    doc = read_bytes(_triangles(100).encode())
    assert len(doc.roots) == 100 and calls == []
    doc = read_bytes(_triangles(99, bad_every=3).encode())
    assert len(calls) == 33
    assert sum(isinstance(n, UnknownNode) for n in doc.roots) == 33
    assert [f.line for f in doc.findings if "could not be decoded" in f.message][:3] == [2, 5, 8]


class _Work:
    """Counts the per-object steps of a read and the text the run pattern looks at."""

    def __init__(self, monkeypatch):
        self.objects = 0
        self.heads = 0
        self.scanned = 0
        self.decoded = 0
        reader = text_reader.TextReader
        read_object, read_head = reader.read_object, reader.read_head
        runs_read = text_runs.RunReader.read
        work = self

        def count_object(self, *args, **kwargs):
            work.objects += 1
            return read_object(self, *args, **kwargs)

        def count_head(self):
            work.heads += 1
            return read_head(self)

        def count_run(self, name, start):
            skipped = start < self.no_run_until  # known not to start a run: nothing is scanned
            run = runs_read(self, name, start)
            if run is not None:
                work.scanned += run.end - start
                work.decoded += sum(node is not None for node in run.nodes)
            elif not skipped:
                work.scanned += max(self.no_run_until - start, 0)
            return run

        monkeypatch.setattr(reader, "read_object", count_object)
        monkeypatch.setattr(reader, "read_head", count_head)
        monkeypatch.setattr(text_runs.RunReader, "read", count_run)

    def total(self) -> int:
        return self.objects + self.heads


def _work(monkeypatch, text: str) -> _Work:
    with monkeypatch.context() as m:
        work = _Work(m)
        read_bytes(text.encode("latin-1"))
    return work


@pytest.mark.parametrize("make", [
    lambda n: _triangles(n),
    lambda n: _triangles(n, bad_every=2),  # every other object fails its layout
    lambda n: HEADER + "Box ( )\n" * n,
    lambda n: HEADER + "Triangle ( 1 2 x 4 5 6 7 8 9 )\nTriangle ( 0 0 0 1 0 0 0 1 0 )\n" * (n // 2),  # runs of one
    lambda n: HEADER + ("Point ( 1 2 3 )\n" * 7 + "Box ( )\n") * (n // 8),  # runs just too short
    lambda n: HEADER + "Foo ( 1 2 3 )\n" * n,  # unknown: a finding each, listed up to 100
    lambda n: HEADER + ")\n" * n,
])
def test_work_grows_linearly_with_the_number_of_objects(monkeypatch, make):
    small, large = _work(monkeypatch, make(4000)), _work(monkeypatch, make(8000))
    assert large.total() <= 2 * small.total() + 8
    size = len(make(8000))
    assert large.scanned <= 2 * size  # the run pattern looks at each object at most about twice


def test_long_runs_are_decoded_in_passes(monkeypatch):
    work = _work(monkeypatch, HEADER + "Box ( )\n" * 20000)
    assert work.decoded == 20000
    assert work.objects == 0 and work.heads <= 20000 // text_runs.MAX_RUN + 3


def test_run_nodes_carry_locations_and_validation_findings_lines():
    text = HEADER + "Triangle ( 0 0 0 1 0 0 0 1 0 )\n" * 10 + "  Triangle ( 1 1 1 1 1 1 1 1 1 )\n" + \
        "Triangle ( 0 0 0 1 0 0 0 1 0 )\n" * 10
    doc = read_bytes(text.encode())
    assert len(doc.roots) == 21
    assert doc.roots[10].loc == text.index("  Triangle (") + 2
    degenerate = [f for f in doc.findings if "degenerate" in f.message]
    assert [(f.line, f.column) for f in degenerate] == [(12, 3)]


def test_run_arrays_are_per_object_and_writable():
    doc = read_bytes(_triangles(20).encode())
    a, b = doc.roots[0].fields["vertices"], doc.roots[1].fields["vertices"]
    assert a.shape == (3, 3) and a.dtype == np.float32
    a[0, 0] = 42.0
    assert b[0, 0] != 42.0 and doc.roots[0].fields["vertices"][0, 0] == 42.0

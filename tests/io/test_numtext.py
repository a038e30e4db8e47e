"""Tests for io/numtext.py: vectorised number parsing and formatting.

The reference for parsing is ``float(token)`` (bit for bit), for float32
formatting ``np.float32(float(text))`` giving back the same bits with the
digits that ``repr(np.float32(x))`` picks, and for integers ``str``.
"""

from __future__ import annotations

import math
import re
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from threedmf.io import numtext

parse_numbers = numtext.parse_numbers
format_numbers = numtext.format_numbers
format_float32 = numtext.format_float32
NumberSyntaxError = numtext.NumberSyntaxError

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def bits64(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).view(np.uint64)


def assert_same_floats(got: np.ndarray, tokens: list[str]) -> None:
    """Bit-identical to float(token); any NaN matches any NaN."""
    want = np.array([float(t) for t in tokens], dtype=np.float64)
    assert got.dtype == np.float64 and got.shape == want.shape
    nan = np.isnan(want)
    assert np.array_equal(np.isnan(got), nan)
    bad = np.flatnonzero(bits64(got[~nan]) != bits64(want[~nan]))
    assert bad.size == 0, [(tokens[int(np.flatnonzero(~nan)[i])], got[~nan][i]) for i in bad[:5]]


# ---------------------------------------------------------------------------
# Token strategies
# ---------------------------------------------------------------------------

finite64 = st.floats(allow_nan=False, allow_infinity=False)
float32s = st.floats(width=32, allow_nan=False, allow_infinity=False)


@st.composite
def number_tokens(draw) -> str:
    """Valid tokens in the styles writers produce, plus odd but legal ones."""
    x = draw(st.one_of(finite64, float32s.map(float), st.floats(-1e4, 1e4)))
    style = draw(st.sampled_from(["repr", "g7", "g9", "e", "E3", "f", "int", "lead_dot", "trail_dot", "exp"]))
    if style == "repr":
        tok = repr(x)
    elif style == "g7":
        tok = "%.7g" % x
    elif style == "g9":
        tok = "%.9g" % x
    elif style == "e":
        tok = "%e" % x
    elif style == "E3":
        tok = "%.3E" % x
    elif style == "f":
        tok = ("%." + str(draw(st.integers(0, 12))) + "f") % max(min(x, 1e15), -1e15)
    elif style == "int":
        tok = str(draw(st.integers(-(10**20), 10**20)))
    elif style == "lead_dot":
        tok = "." + draw(st.text("0123456789", min_size=1, max_size=12))
    elif style == "trail_dot":
        tok = draw(st.text("0123456789", min_size=1, max_size=12)) + "."
    else:
        mant = draw(st.text("0123456789", min_size=1, max_size=8))
        if draw(st.booleans()):
            mant += "." + draw(st.text("0123456789", max_size=8))
        tok = mant + draw(st.sampled_from("eE")) + draw(st.sampled_from(["", "+", "-"]))
        tok += draw(st.text("0123456789", min_size=1, max_size=4))
    if tok[0] not in "+-" and draw(st.integers(0, 9)) == 0:
        tok = draw(st.sampled_from("+-")) + tok
    return tok


separators = st.sampled_from([" ", "  ", "\t", "\n", "\r\n", "\r", ",", " , ", "\x0b\x0c", "\x00", "\x7f", ",,"])
specials = st.sampled_from(["nan", "NaN", "inf", "-inf", "+inf", "Infinity", "-INFINITY", "+nan"])


def join_tokens(tokens: list[str], seps: list[str], lead: str = "") -> bytes:
    return (lead + "".join(t + s for t, s in zip(tokens, seps))).encode("ascii")


@st.composite
def token_texts(draw, tokens=number_tokens()):
    toks = draw(st.lists(st.one_of(tokens, specials) if draw(st.booleans()) else tokens, max_size=60))
    seps = draw(st.lists(separators, min_size=len(toks), max_size=len(toks)))
    if seps and draw(st.booleans()):
        seps[-1] = ""  # no separator after the last token
    lead = draw(st.sampled_from(["", " ", "\n\t"]))
    return toks, join_tokens(toks, seps, lead)


# ---------------------------------------------------------------------------
# parse_numbers
# ---------------------------------------------------------------------------


@SETTINGS
@given(token_texts())
def test_parse_matches_float(case):
    tokens, text = case
    assert_same_floats(parse_numbers(text), tokens)


@SETTINGS
@given(token_texts(), st.sampled_from([8, 40, 300]))
def test_parse_matches_float_across_small_blocks(case, block):
    """Tiny blocks: tokens straddle block boundaries, some are longer than a block."""
    tokens, text = case
    saved, numtext._BLOCK_BYTES = numtext._BLOCK_BYTES, block
    try:
        got = parse_numbers(text)
    finally:
        numtext._BLOCK_BYTES = saved
    assert_same_floats(got, tokens)


@pytest.mark.parametrize(
    "token",
    [
        "1", "-0.7", ".33", "0.5000001", "1e-05", "-32", "6.", "+4E+2", "-0", "+0", "0.0", "-.0", "00012",
        "1.e5", "9007199254740993", "9999999999999999", "123456789012345678901234567890", "0.1234567",
        "1e22", "1e23", "1e-22", "1e-23", "123e25", "5e-30", "1.5e-10", "3.4028235e+38", "1.4e-45",
        "2.2250738585072014e-308", "4.9e-324", "1e-400", "-1e400", "1e0005", "1e-0005", "0e999",
        "179769313486231580793728971405303415079934132710037826936173778980444968292764750946649017977587207096330286416692887910946555547851940402630657488671505820681908902000708383676273854845817711531764475730270069855571366959622842914819860834936475292719074168444365510704342711559699508093042880177904174497791.9999999999999999999999999999999999999999999999999999999999999999999999",
        "nan", "-nan", "inf", "-inf", "+inf", "infinity", "INF", "NaN", "-Infinity",
    ],
)
def test_parse_examples(token):
    assert_same_floats(parse_numbers(token.encode()), [token])
    assert_same_floats(parse_numbers(f"  {token},{token}\n".encode()), [token, token])


@given(st.integers(0, 2**53 + 10) | st.integers(0, 10**17), st.integers(-30, 30), st.integers(0, 17))
@SETTINGS
def test_parse_decimal_shapes(mant, exp, point):
    """Mantissas around 2**53 and 16-17 digits, '.' anywhere, exponents near +-22."""
    digits = str(mant)
    point = min(point, len(digits))
    tok = digits[:point] + "." + digits[point:] + f"e{exp}"
    assert_same_floats(parse_numbers(tok.encode()), [tok])


def test_parse_input_types_and_range():
    text = b"xx 1 2.5 -3e2 yy"
    want = [1.0, 2.5, -300.0]
    for buf in (text, bytearray(text), memoryview(text), np.frombuffer(text, dtype=np.uint8)):
        assert parse_numbers(buf, 3, len(text) - 3).tolist() == want
    assert parse_numbers(text, 3, 11).tolist() == [1.0, 2.5, -3.0]  # end cuts a token
    assert parse_numbers(b"").size == 0
    assert parse_numbers(b" \n\t, ").size == 0
    assert parse_numbers(text, 5, 5).size == 0
    with pytest.raises(TypeError):
        parse_numbers("1 2 3")


def test_parse_long_text():
    rng = np.random.default_rng(7)
    values = rng.standard_normal(200_000).astype(np.float32)
    ints = rng.integers(-100_000, 100_000, 100_000)
    tokens = ["%.7g" % v for v in values.tolist()] + [str(i) for i in ints.tolist()]
    rng.shuffle(tokens)
    text = "\n".join(" ".join(tokens[i : i + 3]) for i in range(0, len(tokens), 3)).encode()
    assert_same_floats(parse_numbers(text), tokens)


INVALID = [
    "1.2.3", "--4", "e5", "1e", "abc", "0x10", "1e+", "-", "+", ".", "+.e1", "1-2", "1e5.0", "1ee5",
    "1e5e5", "1.5e", "nanx", "infinit", "1_000", "..1", "1+", "1e-+5", "++1", "-.", "5e", "\xbd", "\u00e9t\u00e9",
]
_SPEC_TOKEN = re.compile(rb"[+-]?(?:(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|(?i:inf|infinity|nan))")


def first_invalid(text: bytes) -> tuple[int, bytes] | None:
    """Reference: offset and bytes of the first token outside the spec's grammar."""
    for m in re.finditer(rb"[^\x00-\x20\x7f,]+", text):
        if not _SPEC_TOKEN.fullmatch(m.group()):
            return m.start(), m.group()
    return None


@pytest.mark.parametrize("bad", INVALID)
def test_invalid_token_offset(bad):
    text = f"1 2.5\n  -3 {bad} 7 oops".encode("utf-8")
    offset, token = first_invalid(text)
    assert offset == 11
    with pytest.raises(NumberSyntaxError) as info:
        parse_numbers(text)
    assert isinstance(info.value, ValueError)
    assert info.value.offset == offset
    assert info.value.token == token.decode("utf-8")


@SETTINGS
@given(st.lists(number_tokens(), max_size=30), st.sampled_from(INVALID), st.data(), st.sampled_from([10**6, 24]))
def test_invalid_token_offset_random(tokens, bad, data, block):
    pos = data.draw(st.integers(0, len(tokens)))
    toks = tokens[:pos] + [bad] + tokens[pos:] + ["zz"]  # 'zz' is a later error
    seps = data.draw(st.lists(separators, min_size=len(toks), max_size=len(toks)))
    text = "".join(t + s for t, s in zip(toks, seps)).encode("utf-8")
    offset, token = first_invalid(text)
    saved, numtext._BLOCK_BYTES = numtext._BLOCK_BYTES, block
    try:
        with pytest.raises(NumberSyntaxError) as info:
            parse_numbers(text)
    finally:
        numtext._BLOCK_BYTES = saved
    assert info.value.offset == offset
    assert info.value.token == token.decode("utf-8")


def test_error_offset_is_absolute_with_start():
    text = b"abc 1 2 x3"
    with pytest.raises(NumberSyntaxError) as info:
        parse_numbers(text, 4)
    assert info.value.offset == 8 and info.value.token == "x3"


# ---------------------------------------------------------------------------
# format_numbers('f32') / format_float32
# ---------------------------------------------------------------------------


def repr_digits(x: np.float32) -> tuple[str, int]:
    """(significant digits, decimal exponent of the first digit) of repr(np.float32(x))."""
    d = Decimal(np.format_float_scientific(np.float32(x), unique=True, trim="-"))
    sign, digits, exp = d.as_tuple()
    text = "".join(map(str, digits)).rstrip("0") or "0"
    return text, len(digits) - 1 + exp


def expected_text(x: np.float32) -> str:
    """The spec's style applied to numpy's shortest digits."""
    x = np.float32(x)
    if np.isnan(x):
        return "nan"
    if np.isinf(x):
        return "-inf" if x < 0 else "inf"
    sign = "-" if np.signbit(x) else ""
    if x == 0:
        return sign + "0"
    digits, e = repr_digits(abs(x))
    if -4 <= e < 15:
        if e >= 0:
            whole = (digits + "0" * (e + 1))[: e + 1]
            frac = digits[e + 1 :]
        else:
            whole, frac = "0", "0" * (-e - 1) + digits
        return sign + whole + ("." + frac if frac else "")
    mant = digits[0] + ("." + digits[1:] if len(digits) > 1 else "")
    return f"{sign}{mant}e{e:+03d}"


def significant(text: str) -> str:
    mant = text.lstrip("-").split("e")[0].replace(".", "")
    return mant.strip("0") or "0"


F32_EXTREMES = [
    0.0, -0.0, 1.0, -1.0, 0.1, 1e-05, 0.5000001, 100.0, 16777216.0, 16777217.0, 1e15, 1e16, 0.0001,
    float(np.finfo(np.float32).max), -float(np.finfo(np.float32).max), float(np.finfo(np.float32).tiny),
    float(np.finfo(np.float32).smallest_subnormal), 2.0**-149 * 3, 2.0**-127, 2.0**127, 123456.7,
    1.234568e20, 3.4028235e38, 9.999999e-5, 9.9999999e14,
]


@SETTINGS
@given(st.lists(float32s, min_size=1, max_size=40))
@example(F32_EXTREMES)
def test_f32_round_trip_and_shortest(values):
    x = np.array(values, dtype=np.float32)
    texts = format_float32(x)
    assert len(texts) == x.size
    back = np.array([np.float32(float(t)) for t in texts], dtype=np.float32)
    assert np.array_equal(back.view(np.uint32), x.view(np.uint32)), list(zip(values, texts))
    parsed = parse_numbers(" ".join(texts).encode()).astype(np.float32)
    assert np.array_equal(parsed.view(np.uint32), x.view(np.uint32))
    for v, t in zip(x, texts):
        assert len(significant(t)) <= len(repr_digits(abs(v))[0]), (v, t)


@SETTINGS
@given(st.lists(float32s | st.sampled_from([math.nan, math.inf, -math.inf]), min_size=1, max_size=40))
@example(F32_EXTREMES)
def test_f32_style_matches_spec_with_numpy_digits(values):
    """Exact text: numpy's shortest digits in the %g-like style of the spec."""
    x = np.array(values, dtype=np.float32)
    assert format_float32(x) == [expected_text(v) for v in x]


@pytest.mark.parametrize(
    "value, text",
    [
        (0.1, "0.1"), (1.0, "1"), (-0.0, "-0"), (0.0, "0"), (1e-05, "1e-05"), (0.5000001, "0.5000001"),
        (100.0, "100"), (-32.0, "-32"), (0.33, "0.33"), (0.0001, "0.0001"), (123456.7, "123456.7"),
        (1e16, "1e+16"), (1.234568e20, "1.234568e+20"), (-3.4028235e38, "-3.4028235e+38"),
        (math.nan, "nan"), (math.inf, "inf"), (-math.inf, "-inf"), (1e14, "100000000000000"),
        (2.0**-149, "1e-45"), (1.5, "1.5"), (-0.001, "-0.001"),
    ],
)
def test_f32_examples(value, text):
    assert format_float32([value]) == [text]
    assert format_numbers(np.array([value], dtype=np.float32), "f32", 1) == text + "\n"


def test_f32_dense_ranges_match_numpy():
    """Powers of two (asymmetric intervals), values next to powers of ten, subnormals."""
    e = np.arange(1, 255, dtype=np.uint32) << np.uint32(23)
    p10 = np.array([10.0**k for k in range(-45, 39)], dtype=np.float32).view(np.uint32)
    bits = np.concatenate(
        [e, e - 1, e + 1, (p10[:, None] + np.arange(-3, 4)).ravel().astype(np.uint32), np.arange(0, 3000, dtype=np.uint32)]
    )
    x = np.concatenate([bits, bits | np.uint32(1 << 31)]).view(np.float32)
    x = x[np.isfinite(x)]
    assert format_float32(x) == [expected_text(v) for v in x]


def test_f32_random_bits_match_numpy():
    rng = np.random.default_rng(11)
    x = rng.integers(0, 2**32, 60_000, dtype=np.uint64).astype(np.uint32).view(np.float32)
    x = x[np.isfinite(x)]
    got = format_float32(x)
    assert got == [expected_text(v) for v in x]


def test_f32_accepts_float64_and_2d():
    vals = np.array([[0.1, 0.2, 0.3], [1e-7, 2.5, -7.0]])
    assert format_numbers(vals, "f32", 3) == "0.1 0.2 0.3\n1e-07 2.5 -7\n"


def test_decimal_exponent_exact_next_to_powers_of_ten():
    """floor(log10 x) for the float32 values around every power of ten they reach."""
    xs = []
    for k in range(-46, 40):
        x = np.float32(10.0**k) if -45 <= k <= 38 else np.float32(2.0**-149 if k < 0 else np.finfo(np.float32).max)
        for _ in range(4):
            x = np.nextafter(x, np.float32(0))
        for _ in range(9):
            if np.isfinite(x) and x > 0:
                xs.append(x)
            with np.errstate(over="ignore"):  # past FLT_MAX: inf, skipped
                x = np.nextafter(x, np.float32(np.inf))
    xs = np.array(xs, dtype=np.float32)
    got = numtext._decimal_exponent(xs.astype(np.float64))
    for x, e in zip(xs.tolist(), got.tolist()):
        f = Fraction(x)
        assert Fraction(10) ** e <= f < Fraction(10) ** (e + 1), (x, e)


# ---------------------------------------------------------------------------
# format_numbers('int') and layout
# ---------------------------------------------------------------------------


def reference_layout(strs: list[str], per_line: int, indent: str, line_end: str) -> str:
    if not strs:
        return ""
    step = per_line if per_line > 0 else len(strs)
    return "".join(indent + " ".join(strs[i : i + step]) + line_end for i in range(0, len(strs), step))


int64s = st.integers(-(2**63), 2**63 - 1)


@SETTINGS
@given(
    st.lists(int64s | st.integers(-10**5, 10**5) | st.sampled_from([0, -1, 9999, 10000, 10**8, -(10**12)]), max_size=80),
    st.integers(0, 7),
    st.sampled_from(["", "  ", "\t", "abcdefghi"]),
    st.sampled_from(["\n", "\r\n", "", " ;\n"]),
)
def test_int_exact_with_layout(values, per_line, indent, line_end):
    arr = np.array(values, dtype=np.int64)
    want = reference_layout([str(v) for v in values], per_line, indent, line_end)
    assert format_numbers(arr, "int", per_line, indent, line_end) == want


@SETTINGS
@given(st.lists(float32s | st.sampled_from([math.nan, -math.inf]), max_size=50), st.integers(0, 5),
       st.sampled_from(["", "    "]), st.sampled_from(["\n", "\r\n"]))
def test_f32_layout(values, per_line, indent, line_end):
    x = np.array(values, dtype=np.float32)
    want = reference_layout([expected_text(v) for v in x], per_line, indent, line_end)
    assert format_numbers(x, "f32", per_line, indent, line_end) == want


@pytest.mark.parametrize("per_line", [0, 1, 3, 7, 100])
def test_layout_across_blocks(monkeypatch, per_line):
    monkeypatch.setattr(numtext, "_FORMAT_BLOCK", 16)
    rng = np.random.default_rng(3)
    ints = rng.integers(-(2**40), 2**40, 1003)
    assert format_numbers(ints, "int", per_line, "  ", "\n") == reference_layout(
        [str(v) for v in ints.tolist()], per_line, "  ", "\n"
    )
    x = (rng.standard_normal(1003) * 100).astype(np.float32)
    assert format_numbers(x, "f32", per_line, "", "\r\n") == reference_layout(
        [expected_text(v) for v in x], per_line, "", "\r\n"
    )


def test_int_large_random_and_2d():
    rng = np.random.default_rng(5)
    v = np.concatenate([rng.integers(-(2**63), 2**63 - 1, 50_000, dtype=np.int64), rng.integers(0, 2**32, 50_000)])
    assert format_numbers(v, "int", 4) == reference_layout([str(x) for x in v.tolist()], 4, "", "\n")
    grid = np.arange(12, dtype=np.uint32).reshape(3, 4)
    assert format_numbers(grid, "int", 5, "", "\n") == "0 1 2 3 4\n5 6 7 8 9\n10 11\n"


def test_int_input_checks():
    assert format_numbers(np.array([1.0, -2.0]), "int", 2) == "1 -2\n"
    assert format_numbers(np.array([True, False]), "int", 0) == "1 0\n"
    assert format_numbers(np.array([2**63 - 1], dtype=np.uint64), "int", 1) == f"{2**63 - 1}\n"
    with pytest.raises(ValueError):
        format_numbers(np.array([1.5]), "int", 1)
    with pytest.raises(OverflowError):
        format_numbers(np.array([2**64 - 1], dtype=np.uint64), "int", 1)
    with pytest.raises(ValueError):
        format_numbers([1], "f64", 1)
    with pytest.raises(ValueError):
        format_numbers([1], "int", -1)
    with pytest.raises(ValueError):
        format_numbers([1], "int", 1, indent="\0")
    assert format_numbers([], "int", 3) == ""
    assert format_float32([]) == []


def test_swar_digit_reduction():
    rng = np.random.default_rng(2)
    v = np.concatenate([np.arange(0, 20000), rng.integers(0, 10**8, 200_000), [10**8 - 1]]).astype(np.uint64)
    text = "".join(str(x).zfill(8) for x in v.tolist()).encode()
    words = (np.frombuffer(text, dtype=np.uint8) - 48).view(np.uint64).copy()
    numtext._swar_8digits_to_int_inplace(words)
    assert np.array_equal(words, v)

"""Benchmark io/numtext.py against the naive numpy / Python baselines.

Run from the repository root:

    python3 bench/numtext_bench.py            # full size (about 1 minute)
    python3 bench/numtext_bench.py --scale 0.1

Workloads (at --scale 1):

* parse: ~72 MB of text, 3M floats in %.7g style ('0.1234567 -12.5 3e-05',
  5% of them tiny enough for exponent notation) mixed with 8M small ints,
  3 floats or 4 ints per line;  baseline np.fromstring(text, sep=' ').
  Also the peak memory allocated during the call (tracemalloc, which numpy
  reports its buffers to), minus the returned array.
* format f32: 3M random float32 (rng.random, [0, 1)), 3 per line;  baseline
  array.astype(str) (which does not even lay out lines).  Also 3M normal
  (sigma 100, like coordinates) and 3M uniformly random bit patterns
  (exponents over the whole range: mostly scientific notation and the
  multi-rounding scale path).
* format int: 8M uint32, 4 per line;  baseline ' '.join(map(str, ints)).

Times are the best of --repeat runs, wall clock and process CPU time (the
machine may be shared: CPU time is the steadier number).  Outputs are
checked against the baselines' values.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

try:
    from threedmf.io import numtext
except ImportError:  # plain checkout: load the file itself
    _path = Path(__file__).resolve().parents[1] / "io" / "numtext.py"
    _spec = importlib.util.spec_from_file_location("threedmf_numtext", _path)
    numtext = importlib.util.module_from_spec(_spec)
    sys.modules[_spec.name] = numtext
    _spec.loader.exec_module(numtext)


def best_of(fn, repeat: int):
    """(wall seconds, cpu seconds, result) of the fastest of ``repeat`` runs."""
    wall = cpu = float("inf")
    result = None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        result = fn()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu, result


def report(name: str, ours, base) -> None:
    print(
        f"{name:34s} numtext {ours[0]:6.3f} s (cpu {ours[1]:6.3f})   "
        f"baseline {base[0]:6.3f} s (cpu {base[1]:6.3f})   speed-up x{base[0] / ours[0]:5.1f}"
    )


def make_parse_text(scale: float, seed: int = 0) -> bytes:
    """Interleaved runs of float lines and int lines (see module docstring)."""
    rng = np.random.default_rng(seed)
    n_float, n_int = int(3_000_000 * scale), int(8_000_000 * scale)
    f = (rng.standard_normal(n_float) * 20).astype(np.float32)
    f[rng.random(n_float) < 0.05] *= 1e-6
    floats = ["%.7g" % v for v in f.tolist()]
    ints = [str(v) for v in rng.integers(0, 60000, n_int).tolist()]
    float_lines = [" ".join(floats[i : i + 3]) for i in range(0, len(floats), 3)]
    int_lines = [" ".join(ints[i : i + 4]) for i in range(0, len(ints), 4)]
    lines: list[str] = []
    a = b = 0
    while a < len(float_lines) or b < len(int_lines):
        lines += float_lines[a : a + 1000]
        lines += int_lines[b : b + 2000]
        a, b = a + 1000, b + 2000
    return ("\n".join(lines) + "\n").encode("ascii")


def bench_parse(scale: float, repeat: int) -> None:
    text = make_parse_text(scale)
    ours = best_of(lambda: numtext.parse_numbers(text), repeat)
    decoded = text.decode("ascii")
    base = best_of(lambda: np.fromstring(decoded, sep=" "), repeat)
    assert np.array_equal(ours[2], base[2]), "parse result differs from np.fromstring"
    report(f"parse {len(text) / 1e6:.0f} MB, {ours[2].size / 1e6:.1f}M nums", ours, base)
    tracemalloc.start()
    tracemalloc.reset_peak()
    values = numtext.parse_numbers(text)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    extra = peak - values.nbytes
    print(f"{'':34s} peak memory during parse: {peak / 1e6:.0f} MB = result {values.nbytes / 1e6:.0f} MB + {extra / 1e6:.0f} MB work")


def f32_samples(kind: str, n: int) -> np.ndarray:
    """uniform: rng.random in [0, 1);  normal: sigma 100;  bits: uniformly random bit patterns."""
    rng = np.random.default_rng({"uniform": 1, "normal": 2, "bits": 3}[kind])
    if kind == "uniform":
        return rng.random(n).astype(np.float32)
    if kind == "normal":
        return (rng.standard_normal(n) * 100).astype(np.float32)
    x = rng.integers(0, 2**32, n + n // 10 + 16, dtype=np.uint64).astype(np.uint32).view(np.float32)
    return x[np.isfinite(x)][:n]


def bench_format_f32(scale: float, repeat: int, kind: str = "uniform") -> None:
    x = f32_samples(kind, int(3_000_000 * scale))
    ours = best_of(lambda: numtext.format_numbers(x, "f32", 3), repeat)
    base = best_of(lambda: x.astype(str), repeat)
    back = np.array(ours[2].split(), dtype=np.float64).astype(np.float32)
    assert np.array_equal(back.view(np.uint32), x.view(np.uint32)), "f32 text does not round-trip"
    report(f"format f32 {x.size / 1e6:.1f}M {kind}, 3/line", ours, base)


def bench_format_int(scale: float, repeat: int) -> None:
    rng = np.random.default_rng(2)
    v = rng.integers(0, 2**32, int(8_000_000 * scale), dtype=np.uint64).astype(np.uint32)
    ours = best_of(lambda: numtext.format_numbers(v, "int", 4), repeat)
    base = best_of(lambda: " ".join(map(str, v.tolist())), repeat)
    assert ours[2].split() == base[2].split(), "int text differs"
    report(f"format int {v.size / 1e6:.1f}M, 4/line", ours, base)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scale", type=float, default=1.0, help="workload size factor (1 = sizes in the docstring)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per measurement (best is reported)")
    ap.add_argument("--only", choices=["parse", "f32", "f32normal", "f32bits", "int"], help="run a single workload")
    args = ap.parse_args(argv)
    benches = {
        "parse": bench_parse,
        "f32": bench_format_f32,
        "f32normal": lambda s, r: bench_format_f32(s, r, "normal"),
        "f32bits": lambda s, r: bench_format_f32(s, r, "bits"),
        "int": bench_format_int,
    }
    for name, fn in benches.items():
        if args.only in (None, name):
            fn(args.scale, args.repeat)


if __name__ == "__main__":
    main()

"""I/O benchmark: read, write and convert large synthetic 3DMF files (not part of the test suite).

    python bench/io_bench.py [--quick] [--keep DIR] [--only WORD]

Generates its own files (a Mesh of 1M vertices and 2M triangles, a TriMesh of
1M points with vertex normals, a 1000x1000 TriGrid, 100k top-level Triangles;
each as text and binary), then measures every step in a fresh interpreter so
that wall time includes start-up and peak memory is the process's own.  Each
line is printed next to a same-run raw baseline: a process that reads and
writes the same bytes without parsing them.

The text reader's cost per object is measured apart ("many small objects"):
100k text Triangles, 125,000 ``Box ( )`` and 500,000 stray ``)``, each read
in a fresh process and printed with the ratio to the binary read of the same
document (the stray ``)`` have no binary form: their baseline is 125,000
``Box ( )`` in binary, a file of the same size).
"""
from __future__ import annotations

import argparse
import gc
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

TARGETS = {
    # name: (seconds, peak MB or None), from the C reference parser measured on this machine kind.
    # Converts are wall time of a fresh process (interpreter start included, as the targets say);
    # the read target is the read itself, timed inside the process.
    "convert mesh.bin binary->binary": (0.45, 200),
    "convert mesh.txt text->text": (3.0, None),
    "read-only triangles.bin": (0.25, None),
    # a third of Apple's C parser on the same 100k text Triangles (2.8 s on this machine)
    "small objects: 100k text Triangles": (1.0, None),
}


def make_documents(scale: float):
    from threedmf.model import CATALOGUE, Document, Node, Ragged, new

    rng = np.random.default_rng(7)
    n_vert = int(1_000_000 * scale)
    n_face = 2 * n_vert
    verts = rng.random((n_vert, 3), dtype=np.float32) * 100
    faces = rng.integers(0, n_vert, (n_face, 3), dtype=np.uint32)
    mesh = new("Mesh", nVertices=n_vert, vertices=verts, nFaces=n_face, nContours=0,
               faces=Ragged(np.full(n_face, 3, np.int64), faces.reshape(-1), {}))

    n_pts = int(1_000_000 * scale)
    pts = rng.random((n_pts, 3), dtype=np.float32)
    tris = rng.integers(0, n_pts, (n_pts * 2, 3), dtype=np.uint32)
    normals = rng.standard_normal((n_pts, 3)).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    trimesh = new("TriMesh", numTriangles=len(tris), numPoints=n_pts, numVertexAttributeTypes=1, triangles=tris, points=pts,
                  bBoxMin=tuple(float(v) for v in pts.min(0)), bBoxMax=tuple(float(v) for v in pts.max(0)))
    trimesh.children.append(new("AttributeArray", attributeType=3, positionOfArray=2, values=normals))

    side = int(1000 * scale ** 0.5)
    grid = new("TriGrid", numRows=side, numColumns=side, vertices=rng.random((side * side, 3), dtype=np.float32))

    n_tri = int(100_000 * scale)
    tri_verts = rng.random((n_tri, 3, 3), dtype=np.float32)
    triangles = [Node(CATALOGUE["Triangle"], {"vertices": tri_verts[i]}) for i in range(n_tri)]
    return {
        "mesh": Document(roots=[mesh]),
        "trimesh": Document(roots=[trimesh]),
        "trigrid": Document(roots=[grid]),
        "triangles": Document(roots=triangles),
    }


def small_object_files(folder: Path, scale: float) -> list[tuple[str, Path, Path]]:
    """(label, text file, binary file of the same document) for the per-object cost of the text reader."""
    from threedmf.io import read, write

    header = "3DMetafile ( 1 6 Normal toc> )\n"
    n_box = int(125_000 * scale)
    n_close = int(500_000 * scale)
    boxes = folder / "boxes.txt"
    boxes.write_text(header + "Box ( )\n" * n_box)
    closes = folder / "closes.txt"
    closes.write_text(header + ")\n" * n_close)
    boxes_bin = folder / "boxes.bin"
    write(read(boxes), boxes_bin, encoding="binary")
    n_tri = int(100_000 * scale)
    return [(f"{n_tri // 1000}k text Triangles", folder / "triangles.txt", folder / "triangles.bin"),
            (f"{n_box:,} Box ( )", boxes, boxes_bin),
            (f"{n_close:,} stray )", closes, boxes_bin)]


def read_seconds(path: Path, repeat: int = 3) -> float:
    """Median of ``repeat`` fresh processes of the read alone (interpreter start and imports excluded)."""
    times = []
    for _ in range(repeat):
        proc = subprocess.run([sys.executable, "-c",
                               f"from threedmf.io import read\nimport time\nt = time.perf_counter()\nread({str(path)!r})\n"
                               f"print(time.perf_counter() - t)"], capture_output=True, text=True, cwd=ROOT)
        if proc.returncode:
            raise SystemExit(f"reading {path} failed:\n{proc.stderr}")
        times.append(float(proc.stdout.split()[0]))
    return sorted(times)[len(times) // 2]


def run_child(code: str) -> tuple[float, float]:
    """Wall seconds and peak RSS (MB) of a fresh interpreter running ``code``."""
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t
    if proc.returncode:
        raise SystemExit(f"benchmark step failed:\n{code}\n{proc.stderr}")
    return wall, float(proc.stdout.strip().splitlines()[-1])  # the child prints its own peak RSS last


# VmHWM is the peak resident size of this process image; ru_maxrss would include the parent's size at fork
PEAK = "print(int(next(l for l in open('/proc/self/status') if l.startswith('VmHWM')).split()[1]) / 1024)"


def measure(label: str, code: str, baseline_code: str, size: int, rows: list) -> None:
    wall, peak = run_child(code + "\n" + PEAK)
    base_wall, base_peak = run_child(baseline_code + "\n" + PEAK)
    mb = size / 1e6
    target = TARGETS.get(label)
    verdict = ""
    if target:
        ok = wall <= target[0] and (target[1] is None or peak <= target[1])
        verdict = f"target <= {target[0]} s" + (f", <= {target[1]} MB" if target[1] else "") + (": MET" if ok else ": MISSED")
    rows.append((label, wall, mb / wall if wall else 0, peak, base_wall, wall / base_wall if base_wall else 0, verdict))
    print(f"{label:<40} {wall:7.3f} s {mb / wall:8.1f} MB/s {peak:7.0f} MB peak | raw {base_wall:6.3f} s {base_peak:5.0f} MB"
          f" | x{wall / base_wall:5.1f} {verdict}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="a tenth of the sizes (smoke run)")
    ap.add_argument("--keep", metavar="DIR", help="write the generated files here and keep them")
    ap.add_argument("--only", metavar="WORD", help="measure only the steps whose label contains WORD "
                                                   "(e.g. 'small' for the many-small-objects lines)")
    args = ap.parse_args()
    wanted = (lambda label: args.only.lower() in label.lower()) if args.only else (lambda label: True)
    sys.path.insert(0, str(ROOT))
    from threedmf.io import write

    folder = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="3dmf-bench-"))
    folder.mkdir(parents=True, exist_ok=True)
    print(f"generating files in {folder} ...", flush=True)
    t = time.perf_counter()
    files = {}
    scale = 0.1 if args.quick else 1.0
    docs = make_documents(scale)
    if args.only and "small" in args.only.lower():
        docs = {"triangles": docs["triangles"]}  # the small-object lines need only these files
    for name, doc in docs.items():
        for enc, ext in (("binary", "bin"), ("text", "txt")):
            path = folder / f"{name}.{ext}"
            write(doc, path, encoding=enc)
            files[(name, enc)] = path
    del docs, doc  # keep this process small: the children are measured
    gc.collect()
    print(f"generated in {time.perf_counter() - t:.1f} s: " +
          ", ".join(f"{p.name} {p.stat().st_size / 1e6:.1f} MB" for p in files.values()), flush=True)
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, {os.cpu_count()} cpus\n", flush=True)

    rows: list = []
    print("many small objects (text reader cost per object; read only, median of 3 fresh processes):", flush=True)
    for label, text_path, bin_path in small_object_files(folder, scale):
        label = f"small objects: {label}"
        if not wanted(label):
            continue
        secs = read_seconds(text_path)
        base = read_seconds(bin_path)
        target = TARGETS.get(label)
        verdict = ""
        if target:
            verdict = f"target <= {target[0]} s: " + ("MET" if secs <= target[0] else "MISSED")
            rows.append((label, secs, 0, 0, 0, 0, verdict))
        print(f"  {label:<40} {secs:6.3f} s | binary {bin_path.name} {base:6.3f} s | x{secs / base:5.1f}  {verdict}",
              flush=True)
    if args.only and "small" in args.only.lower():
        files = {}
    raw_read = "data = open({p!r}, 'rb').read()"
    raw_copy = "data = open({p!r}, 'rb').read(); open({o!r}, 'wb').write(data)"
    files = {key: path for key, path in files.items() if wanted(f"read {path.name}") or wanted(f"convert {path.name}")}
    for (name, enc), path in files.items():
        out = folder / f"out-{name}.{'bin' if enc == 'binary' else 'txt'}"
        size = path.stat().st_size
        p, o = str(path), str(out)
        measure(f"read {path.name}", f"from threedmf.io import read; doc = read({p!r})", raw_read.format(p=p), size, rows)
        measure(f"convert {path.name} {enc}->{enc}",
                f"import sys; from threedmf.editor.cli import main; assert main(['convert', {p!r}, {o!r}, '--{enc}']) == 0",
                raw_copy.format(p=p, o=o), size, rows)
    # the read-only time, from the child's own clock (median of three processes)
    print("\nread-only seconds (inside the process, interpreter start and imports excluded):", flush=True)
    for (name, enc), path in files.items():
        p = str(path)
        times = []
        for _ in range(3):
            proc = subprocess.run([sys.executable, "-c",
                                   f"from threedmf.io import read\nimport time\nt = time.perf_counter()\nread({p!r})\n"
                                   f"print(time.perf_counter() - t)"], capture_output=True, text=True, cwd=ROOT)
            times.append(float(proc.stdout.split()[0]))
        secs = sorted(times)[1]
        label = f"read-only {path.name}"
        target = TARGETS.get(label)
        verdict = ""
        if target:
            verdict = f"target <= {target[0]} s: " + ("MET" if secs <= target[0] else "MISSED")
            rows.append((label, secs, 0, 0, 0, 0, verdict))
        print(f"  {path.name:<16} {secs:6.3f} s  {path.stat().st_size / 1e6 / secs:7.1f} MB/s  {verdict}", flush=True)
    # the write-only time, from the child's own clock
    print("\nwrite-only seconds (inside the process, after reading):", flush=True)
    for (name, enc), path in files.items():
        p, o = str(path), str(folder / "w.tmp")
        proc = subprocess.run([sys.executable, "-c",
                               f"from threedmf.io import read, write\nimport time\ndoc = read({p!r})\nt = time.perf_counter()\n"
                               f"write(doc, {o!r}, encoding={enc!r})\nprint(time.perf_counter() - t)"],
                              capture_output=True, text=True, cwd=ROOT)
        secs = float(proc.stdout.split()[0])
        print(f"  {path.name:<16} {secs:6.3f} s  {path.stat().st_size / 1e6 / secs:7.1f} MB/s", flush=True)
    missed = [r for r in rows if r[-1].endswith("MISSED")]
    print(f"\n{len([r for r in rows if r[-1]])} targets checked, {len(missed)} missed")
    if not args.keep:
        for f in folder.iterdir():
            f.unlink()
        folder.rmdir()


if __name__ == "__main__":
    main()

"""Interop benchmark: export/import of a 1M-triangle TriMesh, and batch export of the corpus (not a test).

    python bench/interop_bench.py [--scale S] [--only WORD] [--corpus DIR]

1. A TriMesh of 1M triangles (a 708 x 708 grid of points, gently waved) with vertex normals and UVs is
   written as binary 3DMF.  Each export (GLB, glTF, OBJ, PLY, STL) runs in a fresh interpreter that reads
   the 3DMF, converts it in memory and writes the files; the conversion itself is timed inside the
   process (seconds and MB/s of output) and the peak resident size is the process's own.  The same-run
   baseline writes the same arrays (points, normals, UVs, triangles) with plain numpy ``tofile``; a second
   one writes the same bytes through the safe writer (fsync included, as every export does), and the scene
   evaluation every exporter starts from is timed alone.
2. Import of the GLB (and the other formats, where an importer exists) back to a 3DMF Document, next to
   reading the same arrays back with ``numpy.fromfile``.
3. ``3dmf export`` of the whole corpus to GLB with ``--jobs 1`` and ``--jobs 2`` (wall time of the command,
   start-up included) and the speed-up.

Run it on a quiet machine; every figure is from this run only.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable


def make_trimesh(path: Path, scale: float) -> int:
    """Write the benchmark TriMesh; returns its triangle count."""
    from threedmf.io import write
    from threedmf.model import Document, new

    side = max(2, int(round(708 * scale ** 0.5)))
    u, v = np.meshgrid(np.linspace(0, 1, side, dtype=np.float32), np.linspace(0, 1, side, dtype=np.float32))
    z = (0.05 * np.sin(12 * u) * np.cos(9 * v)).astype(np.float32)
    points = np.column_stack([u.ravel() * 100, v.ravel() * 100, z.ravel() * 100]).astype(np.float32)
    uvs = np.column_stack([u.ravel(), v.ravel()]).astype(np.float32)
    dzdu = (0.05 * 12 * np.cos(12 * u) * np.cos(9 * v)).ravel()
    dzdv = (-0.05 * 9 * np.sin(12 * u) * np.sin(9 * v)).ravel()
    normals = np.column_stack([-dzdu, -dzdv, np.ones_like(dzdu)]).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    idx = np.arange(side * side, dtype=np.uint32).reshape(side, side)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    tris = np.concatenate([np.column_stack([a, b, d]), np.column_stack([a, d, c])]).astype(np.uint32)
    mesh = new("TriMesh", numTriangles=len(tris), numPoints=len(points), numVertexAttributeTypes=2, triangles=tris,
               points=points, bBoxMin=tuple(float(x) for x in points.min(0)),
               bBoxMax=tuple(float(x) for x in points.max(0)))
    mesh.children.append(new("AttributeArray", attributeType=3, positionOfArray=2, positionInArray=0, values=normals))
    mesh.children.append(new("AttributeArray", attributeType=1, positionOfArray=2, positionInArray=1, values=uvs))
    write(Document(roots=[mesh]), path, encoding="binary")
    return len(tris)


_PEAK = """
def _peak_mb():
    for line in open('/proc/self/status'):
        if line.startswith('VmHWM:'):
            return int(line.split()[1]) / 1024
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
"""


def run_child(code: str) -> dict:
    """Run ``code`` in a fresh interpreter; it prints one JSON line (seconds, bytes); peak MB is added."""
    script = _PEAK + code + "\nimport json as _j\n_r['peak_mb'] = _peak_mb()\nprint(_j.dumps(_r))\n"
    done = subprocess.run([PY, "-c", script], capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        return {"error": (done.stderr.strip().splitlines() or ["failed"])[-1]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def export_code(src: Path, fmt: str, out: Path) -> str:
    return f"""
import time
from pathlib import Path
from threedmf.io import read
from threedmf.io.interop import export_document
from threedmf.io.safe_write import safe_write
doc = read({str(src)!r})
t = time.perf_counter()
res = export_document(doc, {fmt!r}, 'bench')
n = 0
for name, data in res.files.items():
    safe_write(Path({str(out)!r}) / name, data)
    n += len(data)
_r = {{'seconds': time.perf_counter() - t, 'bytes': n}}
"""


def baseline_write_code(src: Path, out: Path) -> str:
    return f"""
import time, numpy as np
from threedmf.io import read
doc = read({str(src)!r})
m = doc.roots[0]
arrays = [np.ascontiguousarray(m['points']), np.ascontiguousarray(m.children[0]['values']),
          np.ascontiguousarray(m.children[1]['values']), np.ascontiguousarray(m['triangles'])]
t = time.perf_counter()
n = 0
for i, a in enumerate(arrays):
    a.tofile({str(out)!r} + f'.{{i}}')
    n += a.nbytes
_r = {{'seconds': time.perf_counter() - t, 'bytes': n}}
"""


def baseline_safe_code(src: Path, out: Path) -> str:
    """The same arrays through the project's safe writer (temporary file, fsync, rename), as exports are."""
    return f"""
import time, numpy as np
from threedmf.io import read
from threedmf.io.safe_write import safe_write
doc = read({str(src)!r})
m = doc.roots[0]
arrays = [m['points'], m.children[0]['values'], m.children[1]['values'], m['triangles']]
t = time.perf_counter()
safe_write({str(out)!r} + '.safe', [np.ascontiguousarray(a).tobytes() for a in arrays])
_r = {{'seconds': time.perf_counter() - t, 'bytes': sum(a.nbytes for a in arrays)}}
"""


def evaluate_code(src: Path) -> str:
    """Scene evaluation alone: the part of every export that is not the format's own."""
    return f"""
import time
from threedmf.io import read
from threedmf.model.scene import evaluate
doc = read({str(src)!r})
t = time.perf_counter()
scene = evaluate(doc)
_r = {{'seconds': time.perf_counter() - t, 'bytes': sum(it.points.nbytes + it.cells.nbytes for it in scene.items)}}
"""


def import_code(path: Path) -> str:
    return f"""
import time, os
from threedmf.io.interop import import_path
t = time.perf_counter()
doc, rep = import_path({str(path)!r})
_r = {{'seconds': time.perf_counter() - t, 'bytes': os.path.getsize({str(path)!r}),
      'triangles': sum(int(n.fields.get('numTriangles', 0)) for _, n in doc.walk() if n.type_name == 'TriMesh')}}
"""


def baseline_read_code(out: Path) -> str:
    return f"""
import time, numpy as np
t = time.perf_counter()
a = [np.fromfile({str(out)!r} + '.0', np.float32), np.fromfile({str(out)!r} + '.1', np.float32),
     np.fromfile({str(out)!r} + '.2', np.float32), np.fromfile({str(out)!r} + '.3', np.uint32)]
_r = {{'seconds': time.perf_counter() - t, 'bytes': sum(x.nbytes for x in a)}}
"""


def line(label: str, r: dict, base: dict | None = None) -> str:
    if "error" in r:
        return f"  {label:<34} failed: {r['error']}"
    mbs = r["bytes"] / 1e6 / r["seconds"] if r["seconds"] > 0 else float("inf")
    text = f"  {label:<34} {r['seconds']:7.3f} s  {r['bytes'] / 1e6:8.1f} MB  {mbs:8.1f} MB/s  peak {r['peak_mb']:7.0f} MB"
    if base is not None and "error" not in base and base["seconds"] > 0:
        text += f"  ({r['seconds'] / base['seconds']:.1f}x baseline)"
    return text


def batch_seconds(corpus: Path, jobs: int, out: Path) -> tuple[float, int]:
    t = time.perf_counter()
    done = subprocess.run([PY, "-m", "threedmf.editor.cli", "export", str(corpus), "-o", str(out), "--format", "glb",
                           "--jobs", str(jobs)], capture_output=True, text=True, cwd=ROOT)
    return time.perf_counter() - t, done.returncode


def batch_work_code(corpus: Path, jobs: int, out: Path) -> str:
    """The batch without interpreter start-up and imports: plan + convert + write, timed inside."""
    return f"""
import time, os
from threedmf.editor import batch
batch._preload('glb')
jobs = batch.plan([{str(corpus)!r}], {str(out)!r}, 'glb')
os.makedirs({str(out)!r}, exist_ok=True)
t = time.perf_counter()
reports = batch.run(jobs, {jobs})
_r = {{'seconds': time.perf_counter() - t, 'bytes': sum(os.path.getsize(r['output']) for r in reports if r['status'] == 'ok')}}
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scale", type=float, default=1.0, help="mesh size relative to 1M triangles")
    ap.add_argument("--only", default=None, help="run only the sections whose name holds WORD (export, import, batch)")
    ap.add_argument("--corpus", default=str(ROOT.parent / "shared" / "corpus"))
    args = ap.parse_args()
    want = (lambda name: args.only is None or args.only in name)
    with tempfile.TemporaryDirectory(prefix="interop-bench-") as tmp:
        tmp = Path(tmp)
        src = tmp / "mesh.3dmf"
        n = make_trimesh(src, args.scale)
        print(f"TriMesh: {n:,} triangles, vertex normals and UVs ({src.stat().st_size / 1e6:.1f} MB binary 3DMF)")
        base_w = run_child(baseline_write_code(src, tmp / "raw"))
        if want("export"):
            print("export (in memory + safe write; the 3DMF read is not timed):")
            print(line("baseline: numpy tofile", base_w))
            print(line("baseline: same bytes, safe_write", run_child(baseline_safe_code(src, tmp / "raw"))))
            print(line("scene evaluation alone", run_child(evaluate_code(src))))
            for fmt in ("glb", "gltf", "obj", "ply", "stl"):
                out = tmp / fmt
                out.mkdir()
                print(line(f"export {fmt}", run_child(export_code(src, fmt, out)), base_w), flush=True)
        if want("import"):
            print("import (to a 3DMF Document):")
            print(line("baseline: numpy fromfile", run_child(baseline_read_code(tmp / "raw"))))
            for fmt in ("glb", "obj", "ply", "stl"):
                out = tmp / f"{fmt}-in"
                out.mkdir(exist_ok=True)
                made = run_child(export_code(src, fmt, out))
                if "error" in made:
                    print(f"  import {fmt:<27} skipped: the export failed")
                    continue
                r = run_child(import_code(out / f"bench.{fmt}"))
                extra = f"  [{r.get('triangles', 0):,} triangles]" if "error" not in r else ""
                print(line(f"import {fmt}", r) + extra, flush=True)
        corpus = Path(args.corpus)
        if want("batch") and corpus.is_dir():
            files = [p for p in corpus.rglob("*") if p.is_file() and p.suffix.lower() in (".3dmf", ".3dm")]
            print(f"batch: 3dmf export of the corpus ({len(files)} files, {sum(p.stat().st_size for p in files) / 1e6:.1f} MB) to GLB:")
            one, rc1 = batch_seconds(corpus, 1, tmp / "batch1")
            two, rc2 = batch_seconds(corpus, 2, tmp / "batch2")
            print(f"  --jobs 1  {one:7.2f} s  (exit {rc1})")
            print(f"  --jobs 2  {two:7.2f} s  (exit {rc2})  speed-up {one / two:.2f}x on {os.cpu_count()} core(s)")
            w1 = run_child(batch_work_code(corpus, 1, tmp / "work1"))
            w2 = run_child(batch_work_code(corpus, 2, tmp / "work2"))
            if "error" not in w1 and "error" not in w2:
                print(f"  conversion alone (no start-up/imports): --jobs 1 {w1['seconds']:.2f} s, --jobs 2 "
                      f"{w2['seconds']:.2f} s, speed-up {w1['seconds'] / w2['seconds']:.2f}x")


if __name__ == "__main__":
    main()

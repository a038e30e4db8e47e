"""Batch conversion for ``3dmf export``: plan output names, convert in worker processes, report.

Archivists convert whole CD-ROM collections, so one bad file must never stop the others: every file is
converted in a worker process of a :class:`~concurrent.futures.ProcessPoolExecutor`, its failures (an
unreadable file, a scene with nothing to export, a full disk) come back as a failed
:class:`~threedmf.io.interop.LossReport`, and the two failures a worker cannot report itself are handled
here:

* a worker that dies (a crash in a native library, the OOM killer) breaks the whole pool, so every file
  that was in flight is suspect; the suspects are converted again one at a time in a fresh pool, where the
  one that crashes is known for certain (and the innocent ones simply convert);
* a file that runs past ``timeout`` seconds has its worker killed (the pool is rebuilt); the other files in
  flight are queued again, not blamed.

At most ``jobs`` files are in flight at once, so a file's submission time is (nearly) its start time and the
timeout measures the file's own work.  Every output file is written by the project's safe writer
(temporary file, fsync, rename), so a failed or killed conversion leaves no partial output behind.

No Qt, no VTK: the CLI imports this without a display.
"""
from __future__ import annotations

import json
import multiprocessing
import os
import sys
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, TextIO

#: Extensions taken as 3DMF when a folder is given as input (compared case-insensitively).
THREEDMF_EXTENSIONS = (".3dmf", ".3dm", ".b3d", ".q3d", ".qd3d")

#: Seconds one file may take by default before its worker is killed.
DEFAULT_TIMEOUT = 600.0


class UsageError(ValueError):
    """The command line asks for something impossible (exit 2); the message is one line."""


@dataclass(frozen=True)
class Job:
    """One conversion: read ``input``, write ``output`` (the main file; side files go beside it)."""

    input: str
    output: str
    fmt: str


# --------------------------------------------------------------------------------------------------
# Planning: which inputs, which outputs


def expand_inputs(inputs: Iterable[str]) -> tuple[list[str], bool]:
    """The files to convert (folders expanded to the 3DMF files below them, by extension or by their first
    bytes, in sorted order) and whether the
    command is a batch (several inputs or any folder).  A missing path is kept: it fails as its own file."""
    files: list[str] = []
    batch = False
    for name in inputs:
        if os.path.isdir(name):
            batch = True
            found = sorted(str(p) for p in Path(name).rglob("*") if p.is_file() and _looks_3dmf(p))
            files.extend(found)
        else:
            files.append(name)
    seen: set[str] = set()
    unique = []
    for f in files:  # the same file named twice is converted once
        key = os.path.realpath(f)
        if key not in seen:
            seen.add(key)
            unique.append(f)
    return unique, batch or len(unique) > 1


def _looks_3dmf(path: Path) -> bool:
    """A 3DMF extension, or 3DMF's first bytes (classic Mac files on a CD-ROM often have no extension)."""
    if path.suffix.lower() in THREEDMF_EXTENSIONS:
        return True
    from threedmf.io.files import detect_encoding

    try:
        with open(path, "rb") as f:
            return detect_encoding(f.read(4096)) is not None
    except OSError:
        return False


def format_of(path: str) -> str | None:
    """The export format an output name asks for by its extension (None when it names none)."""
    from threedmf.io.interop import EXPORT_FORMATS

    ext = os.path.splitext(path)[1].lower().lstrip(".")
    return ext if ext in EXPORT_FORMATS else None


def output_names(inputs: list[str], fmt: str) -> list[str]:
    """One distinct output file name per input, named after the input's stem.

    Inputs whose stems clash (``a/Ant.3dmf`` and ``b/Ant.3dmf``; compared without case, since output
    folders may be on case-insensitive disks) are told apart by the folders above them (``a_Ant.glb``,
    ``b_Ant.glb``), and by a number when even the folders agree; no output ever overwrites another."""
    parts = [Path(os.path.abspath(p)).parts for p in inputs]
    stems = [Path(p).stem or "unnamed" for p in inputs]
    names = list(stems)
    depth = {i: 0 for i in range(len(inputs))}
    for _ in range(64):
        groups: dict[str, list[int]] = {}
        for i, n in enumerate(names):
            groups.setdefault(n.lower(), []).append(i)
        clashes = [g for g in groups.values() if len(g) > 1]
        if not clashes:
            break
        progressed = False
        for group in clashes:
            for i in group:
                folders = parts[i][:-1]
                if depth[i] < len(folders) - 1:  # never the filesystem root itself
                    depth[i] += 1
                    progressed = True
                used = [f for f in folders[len(folders) - depth[i]:] if f not in ("/", "\\")]
                names[i] = "_".join(used + [stems[i]])
        if not progressed:
            break
    counts: dict[str, int] = {}
    final = []
    taken = {n.lower() for n in names}
    for n in names:
        key = n.lower()
        counts[key] = counts.get(key, 0) + 1
        if counts[key] == 1:
            final.append(n)
            continue
        k = counts[key]
        while f"{n}-{k}".lower() in taken:
            k += 1
        taken.add(f"{n}-{k}".lower())
        final.append(f"{n}-{k}")
    return [f"{n}.{fmt}" for n in final]


def plan(inputs: list[str], out: str, fmt: str | None) -> list[Job]:
    """The jobs of ``3dmf export IN... -o OUT [--format F]``; raises :class:`UsageError` (exit 2).

    One input file: the format comes from OUT's extension (``--format``, if given, must agree), unless OUT
    is an existing folder.  Several inputs (or a folder): OUT is a folder, created if missing, and
    ``--format`` is required."""
    from threedmf.io.interop import EXPORT_FORMATS

    if fmt is not None:
        fmt = fmt.lower().lstrip(".")
        if fmt not in EXPORT_FORMATS:
            raise UsageError(f"unknown format {fmt!r} (expected one of {', '.join(EXPORT_FORMATS)})")
    files, batch = expand_inputs(inputs)
    if not files:
        raise UsageError("no 3DMF files found in the input folder(s)")
    if not batch and not os.path.isdir(out):
        by_ext = format_of(out)
        if by_ext is None:
            if fmt is None:
                raise UsageError(f"cannot tell the format from {out!r}: give an extension "
                                 f"({', '.join('.' + f for f in EXPORT_FORMATS)}) or --format")
            raise UsageError(f"{out!r} does not end in .{fmt}")
        if fmt is not None and fmt != by_ext:
            raise UsageError(f"--format {fmt} disagrees with the output name {out!r}")
        return [Job(files[0], out, by_ext)]
    if fmt is None:
        raise UsageError("--format is required when converting several files (OUT is a folder)")
    if os.path.exists(out) and not os.path.isdir(out):
        raise UsageError(f"{out!r} is not a folder (several inputs are converted into a folder)")
    return [Job(src, os.path.join(out, name), fmt) for src, name in zip(files, output_names(files, fmt))]


# --------------------------------------------------------------------------------------------------
# One file (runs in a worker process)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


#: Read-time error findings copied into a report at most (the rest are counted in one loss).
MAX_READ_LOSSES = 20


def convert(job: Job) -> dict:
    """Convert one file and write its outputs; return its LossReport as a dict (never raises).

    The read's error findings (damage kept verbatim) go into the report as losses; the export's own
    losses come from the exporter.  Side files (``.bin``, PNGs) are written before the main file, so a
    main file never names a side file that is missing."""
    from threedmf.io.interop import LossReport

    report = LossReport(input=job.input, output=job.output)
    try:
        _convert_into(job, report)
    except MemoryError:
        report.status, report.error = "failed", "out of memory"
    except Exception as exc:  # noqa: BLE001 - one line per failed file, never a traceback
        report.status, report.error = "failed", _describe(exc, job)
    return report.to_dict()


def _describe(exc: BaseException, job: Job) -> str:
    from threedmf.io import ThreeDMFError
    from threedmf.io.interop import InteropError

    if isinstance(exc, ThreeDMFError):
        where = str(exc.location)
        msg = exc.message
        if msg.startswith(f"{job.input}: "):
            msg = msg[len(job.input) + 2:]
        return f"{msg}{' (at ' + where + ')' if where else ''}"
    if isinstance(exc, InteropError):
        return _one_line(exc)
    if isinstance(exc, OSError):
        reason = exc.strerror or _one_line(exc)
        return f"{reason}{': ' + exc.filename if exc.filename else ''}"
    return f"internal error ({type(exc).__name__}: {_one_line(exc)})"


def _convert_into(job: Job, report) -> None:
    from threedmf.io import read
    from threedmf.io.interop import export_document
    from threedmf.io.safe_write import check_output, safe_write
    from threedmf.model.findings import ERROR

    target = Path(job.output)
    check_output(target, (job.input,))  # a refused output costs no reading
    doc = read(job.input)
    name = target.stem
    result = export_document(doc, job.fmt, name)
    errors = [f for f in doc.findings if f.severity == ERROR]
    for f in errors[:MAX_READ_LOSSES]:
        report.add("read-damage", f.path or "", f.message)
    if len(errors) > MAX_READ_LOSSES:
        report.add("read-damage", "", f"... and {len(errors) - MAX_READ_LOSSES} more error finding(s) on reading")
    exported = result.report
    report.counts = dict(exported.counts)
    report.losses[:0] = list(exported.losses)
    if exported.status != "ok":
        report.status, report.error = "failed", exported.error or "the exporter failed"
        return
    names = list(result.files)
    main = names[0]
    folder = target.parent
    for side in names[1:]:
        safe_write(folder / side, result.files[side], inputs=(job.input,))
    safe_write(target, result.files[main], inputs=(job.input,))
    report.status = "ok"


# --------------------------------------------------------------------------------------------------
# Many files


class Progress:
    """A progress bar on a terminal (redrawn in place), plain lines otherwise.

    Summary lines (stdout) and failure lines (stderr) are printed through :meth:`line`, which clears the
    bar first, so the bar never garbles them."""

    def __init__(self, total: int, stream: TextIO | None = None, tty: bool | None = None):
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.done = 0
        self.failed = 0
        self._shown = False

    def _bar(self) -> str:
        width = 30
        filled = int(width * self.done / self.total) if self.total else width
        failed = f", {self.failed} failed" if self.failed else ""
        return f"\r[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} files{failed}"

    def _clear(self) -> None:
        if self.tty and self._shown:
            self.stream.write("\r\x1b[K")
            self._shown = False

    def line(self, text: str, stream: TextIO) -> None:
        self._clear()
        stream.write(text + "\n")
        stream.flush()
        self._draw()

    def _draw(self) -> None:
        if self.tty and self.total > 1:
            self.stream.write(self._bar())
            self.stream.flush()
            self._shown = True

    def step(self, ok: bool) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        self._draw()

    def finish(self) -> None:
        self._clear()
        self.stream.flush()


def _context():
    """Fork where the platform has it (workers start at once and inherit the loaded modules)."""
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods else methods[0])


def _preload(fmt: str) -> None:
    """Import the reader and the exporter once in the parent: forked workers then start with them loaded
    instead of each importing pygltflib, Pillow and the codecs again."""
    import importlib

    for name in ("threedmf.io", "threedmf.model.scene",
                 "threedmf.io.gltf_export" if fmt in ("glb", "gltf") else "threedmf.io.mesh_export"):
        try:
            importlib.import_module(name)
        except Exception:  # noqa: BLE001 - a missing exporter fails per file, with its own message
            pass


def _size(path: str) -> int:
    try:
        return os.path.getsize(path)
    except OSError:
        return 0


def _kill_pool(pool: ProcessPoolExecutor) -> None:
    """Stop a pool at once, its running workers included (a timed-out file never ends by itself)."""
    for proc in list(getattr(pool, "_processes", {}).values()):
        try:
            proc.kill()
        except Exception:  # noqa: BLE001 - already gone
            pass
    pool.shutdown(wait=True, cancel_futures=True)


def run(jobs: list[Job], workers: int, timeout: float | None = DEFAULT_TIMEOUT,
        on_done: Callable[[Job, dict], None] | None = None, worker: Callable[[Job], dict] = convert) -> list[dict]:
    """Convert every job in ``workers`` processes; return the report dicts in job order (never raises for a file).

    ``on_done(job, report)`` is called in the parent as each file finishes (for progress and summaries)."""
    results: dict[int, dict] = {}
    queue: deque[int] = deque(sorted(range(len(jobs)), key=lambda i: -_size(jobs[i].input)))  # largest first:
    # a big file started last would leave the other workers idle at the end
    suspects: deque[int] = deque()

    def finish(i: int, report: dict) -> None:
        results[i] = report
        if on_done is not None:
            on_done(jobs[i], report)

    def failed(i: int, error: str) -> dict:
        return {"input": jobs[i].input, "output": jobs[i].output, "status": "failed", "counts": {},
                "losses": [], "error": error}

    def stage(pending: deque[int], width: int, isolated: bool) -> None:
        # ``width`` files run and up to ``width`` more wait in the pool's queue, so a worker that finishes
        # starts its next file at once.  The pool starts files in submission order, so the first ``width``
        # unfinished ones are the running ones: a file's clock starts when it becomes one of them.
        depth = 1 if isolated else 2 * width
        while pending:
            pool = ProcessPoolExecutor(max_workers=width, mp_context=_context())
            flight: dict[Future, list] = {}  # submission order: [job index, start time or None]
            broken = False

            def clock() -> None:
                now = time.monotonic()
                for entry in list(flight.values())[:width]:
                    if entry[1] is None:
                        entry[1] = now

            try:
                while (pending or flight) and not broken:
                    while pending and len(flight) < depth:
                        i = pending.popleft()
                        flight[pool.submit(worker, jobs[i])] = [i, None]
                    clock()
                    wait_for = None
                    started = [e[1] for e in flight.values() if e[1] is not None]
                    if timeout is not None and started:
                        wait_for = max(0.0, min(started) + timeout - time.monotonic())
                    done, _ = wait(list(flight), timeout=wait_for, return_when=FIRST_COMPLETED)
                    for fut in done:
                        i, began = flight.pop(fut)
                        try:
                            finish(i, fut.result())
                        except BrokenProcessPool:
                            broken = True
                            if isolated:
                                finish(i, failed(i, "the conversion crashed (its worker process died)"))
                            else:
                                suspects.append(i)
                        except Exception as exc:  # noqa: BLE001 - e.g. a result that cannot be pickled
                            finish(i, failed(i, f"internal error ({type(exc).__name__}: {_one_line(exc)})"))
                    if broken:  # the files that were running are suspect too; the queued ones never started
                        for i, began in reversed(list(flight.values())):
                            if began is not None and not isolated:
                                suspects.append(i)
                            else:
                                pending.appendleft(i)
                        flight.clear()
                        break
                    if timeout is not None and not done:
                        now = time.monotonic()
                        late = [f for f, (_, began) in flight.items() if began is not None and now - began >= timeout]
                        if late:
                            for fut in late:
                                i, _began = flight.pop(fut)
                                finish(i, failed(i, f"timed out after {timeout:g} s"))
                            for i, _began in reversed(list(flight.values())):  # innocent: run them again
                                pending.appendleft(i)
                            flight.clear()
                            broken = True  # the pool must go: its workers are busy with the late files
            except BaseException:  # Ctrl-C: stop the workers now (their safe writes remove their temporary files)
                _kill_pool(pool)
                raise
            if broken:
                _kill_pool(pool)
            else:
                pool.shutdown(wait=True)

    stage(queue, max(1, workers), isolated=False)
    stage(suspects, 1, isolated=True)
    return [results[i] for i in range(len(jobs))]


def write_report(path: str, reports: list[dict], fmt: str) -> None:
    """The ``--report`` JSON: one entry per input (LossReport.to_dict()) and the totals, written safely."""
    from threedmf.io.safe_write import safe_write

    ok = sum(1 for r in reports if r["status"] == "ok")
    doc = {"format": fmt, "inputs": len(reports), "converted": ok, "failed": len(reports) - ok, "files": reports}
    safe_write(path, (json.dumps(doc, indent=2, ensure_ascii=False) + "\n").encode("utf-8"))


def summary_line(report: dict) -> str:
    """The one-line summary of a file (LossReport.summary())."""
    from threedmf.io.interop import Loss, LossReport

    r = LossReport(input=report["input"], output=report["output"], status=report["status"],
                   counts=dict(report.get("counts") or {}),
                   losses=[Loss(**loss) for loss in report.get("losses") or []], error=report.get("error"))
    return r.summary()


# --------------------------------------------------------------------------------------------------
# The command


def export_command(inputs: list[str], out: str, fmt: str | None, jobs: int | None, report: str | None,
                   timeout: float | None = DEFAULT_TIMEOUT, stdout: TextIO | None = None,
                   stderr: TextIO | None = None) -> int:
    """``3dmf export``: exit 0 when every file converted, 1 when some failed, 2 on usage errors."""
    stdout = stdout if stdout is not None else sys.stdout
    stderr = stderr if stderr is not None else sys.stderr
    if jobs is not None and jobs < 1:
        stderr.write("3dmf: error: --jobs must be 1 or more\n")
        return 2
    if timeout is not None and timeout <= 0:
        stderr.write("3dmf: error: --timeout must be more than 0 seconds\n")
        return 2
    try:
        planned = plan(inputs, out, fmt)
    except UsageError as exc:
        stderr.write(f"3dmf: error: {exc}\n")
        return 2
    if report is not None:
        from threedmf.io.safe_write import OutputRefused, check_output

        try:
            check_output(report, [j.input for j in planned])
        except OutputRefused as exc:
            stderr.write(f"3dmf: error: --report: {exc}\n")
            return 2 if exc.usage else 1
    if len(planned) > 1 or any(os.path.isdir(i) for i in inputs):  # a batch: OUT is a folder, made if missing
        try:
            os.makedirs(out, exist_ok=True)
        except OSError as exc:
            stderr.write(f"3dmf: error: cannot create the folder {out}: {exc.strerror or exc}\n")
            return 1
    workers = min(jobs or os.cpu_count() or 1, len(planned))
    _preload(planned[0].fmt)
    progress = Progress(len(planned), stderr)

    def on_done(job: Job, rep: dict) -> None:
        ok = rep["status"] == "ok"
        if ok:
            progress.line(summary_line(rep), stdout)
        else:
            progress.line(f"3dmf: {job.input}: error: {rep.get('error') or 'failed'}", stderr)
        progress.step(ok)

    try:
        reports = run(planned, workers, timeout, on_done)
    finally:
        progress.finish()
    failed = sum(1 for r in reports if r["status"] != "ok")
    if len(planned) > 1:
        stderr.write(f"3dmf: {len(planned) - failed} of {len(planned)} file(s) converted"
                     f"{f', {failed} failed' if failed else ''}\n")
    if report is not None:
        try:
            write_report(report, reports, planned[0].fmt)
        except OSError as exc:
            stderr.write(f"3dmf: error: cannot write the report {report}: {exc.strerror or exc}\n")
            return 1
    return 1 if failed else 0


def _fail(stderr: TextIO, text: str, code: int = 1) -> int:
    stderr.write(f"3dmf: {text}\n")
    return code


def import_command(src: str, out: str, encoding: str = "binary", little_endian: bool = False,
                   stdout: TextIO | None = None, stderr: TextIO | None = None) -> int:
    """``3dmf import IN -o OUT.3dmf``: one line on failure (exit 1; 2 for usage), nothing half-written."""
    from threedmf.io import WriteError, write
    from threedmf.io.interop import InteropError, import_path
    from threedmf.io.safe_write import OutputRefused, check_output

    stdout = stdout if stdout is not None else sys.stdout
    stderr = stderr if stderr is not None else sys.stderr
    if little_endian and encoding != "binary":
        return _fail(stderr, "error: --little-endian applies to --binary output only", 2)
    try:
        check_output(out, (src,))
    except OutputRefused as exc:
        return _fail(stderr, f"error: {exc}", 2 if exc.usage else 1)
    if not os.path.isfile(src):
        return _fail(stderr, f"{src}: error: no such file")
    try:
        doc, report = import_path(src)
    except InteropError as exc:
        return _fail(stderr, f"{src}: error: {_one_line(exc)}", 2 if "unknown extension" in str(exc) else 1)
    except MemoryError:
        return _fail(stderr, f"{src}: error: out of memory")
    except Exception as exc:  # noqa: BLE001 - malformed input must be one line, never a traceback
        return _fail(stderr, f"{src}: error: cannot import ({type(exc).__name__}: {_one_line(exc)})")
    try:
        notes = write(doc, out, encoding=encoding, byteorder="little" if little_endian else "big", inputs=(src,))
    except (WriteError, OSError) as exc:
        return _fail(stderr, f"error: cannot write {out}: {_one_line(exc)}")
    for f in notes:
        stderr.write(f"3dmf: {out}: {f.severity}: {f.message}\n")
    report.input, report.output = src, out
    stdout.write(report.summary() + "\n")
    return 0


def merge_command(original: str, edited: str, out: str, report_path: str | None = None,
                  stdout: TextIO | None = None, stderr: TextIO | None = None) -> int:
    """``3dmf merge ORIGINAL.3dmf EDITED.glb -o OUT.3dmf`` (see :mod:`threedmf.io.merge`)."""
    from threedmf.io import ThreeDMFError, WriteError, read
    from threedmf.io.interop import InteropError
    from threedmf.io.merge import merge_into
    from threedmf.io.safe_write import OutputRefused, check_output, safe_write

    stdout = stdout if stdout is not None else sys.stdout
    stderr = stderr if stderr is not None else sys.stderr
    try:
        check_output(out, (original, edited))
        if report_path is not None:
            check_output(report_path, (original, edited))
    except OutputRefused as exc:
        return _fail(stderr, f"error: {exc}", 2 if exc.usage else 1)
    try:
        doc = read(original)
    except ThreeDMFError as exc:
        return _fail(stderr, f"{original}: error: {_describe(exc, Job(original, out, ''))}")
    try:
        report = merge_into(doc, edited)
    except InteropError as exc:
        return _fail(stderr, f"{edited}: error: {_one_line(exc)}")
    except MemoryError:
        return _fail(stderr, f"{edited}: error: out of memory")
    except Exception as exc:  # noqa: BLE001 - one line, never a traceback
        return _fail(stderr, f"{edited}: error: cannot merge ({type(exc).__name__}: {_one_line(exc)})")
    from threedmf.io import write

    try:
        write(doc, out, inputs=(original, edited))
    except (WriteError, OSError) as exc:
        return _fail(stderr, f"error: cannot write {out}: {_one_line(exc)}")
    report.input, report.output = edited, out
    stdout.write(report.summary() + "\n")
    for loss in report.losses:
        stderr.write(f"3dmf: {edited}: note: {loss.feature}: {loss.detail}{' [' + loss.path + ']' if loss.path else ''}\n")
    if report_path is not None:
        try:
            safe_write(report_path, (json.dumps(report.to_dict(), indent=2, ensure_ascii=False) + "\n").encode())
        except OSError as exc:
            return _fail(stderr, f"error: cannot write the report {report_path}: {exc.strerror or exc}")
    return 0

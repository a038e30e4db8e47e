"""The ``3dmf`` command line: info, tree, validate, convert, render, pick, export, import, merge, edit.

Non-GUI commands import only the model and io layers (no Qt, no VTK), so they
start fast and run on machines without a display.  Every failure is one line
on stderr, never a traceback: exit 1 for unreadable or invalid input, 2 for
usage problems.

A file that reads but with error findings (a damaged object kept verbatim, an
unclosed container, ...) is not silently accepted: ``info``, ``convert`` and
``render`` print those findings on stderr and exit 1, and ``convert`` and
``render`` then write nothing - a command that fails leaves no output behind.
``--force`` writes anyway (the findings are still printed) and exits 0.

Every output goes through the one safe writer (:mod:`threedmf.io.safe_write`):
it is checked before the input is read - a folder, device, FIFO, socket or the
input itself under any spelling (symlink, hard link, ``./``...) is refused,
exit 2; a file with other hard links too, unless ``--force`` - then written to
a temporary file beside the target, synced and renamed over it (a symlink's
final target is replaced, the link kept).  A full disk or a read-only file
system is one line and exit 1, with an existing output untouched.  Inputs
that are not regular files (``/dev/zero``, a FIFO) are refused at once.

``info``, ``render`` and ``pick`` also evaluate the scene (what would be
drawn).  What evaluation could not draw faithfully (subdivision clipped to its
triangle budget, values that are not finite, set lists naming parts the object
lacks, references expanding past their bound...) is printed on stderr as
findings, ``3dmf: FILE: warning: message [path]``, like the reader's: they
never change the exit code, since the output is still made from everything
else.  Evaluation is total, so an exception escaping it is a defect; it is
still one line on stderr (``FILE: error: the scene could not be evaluated
...``) and exit 1, never a traceback.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

EXIT_OK, EXIT_ERRORS, EXIT_USAGE = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="3dmf", description="Inspect, validate and convert QuickDraw 3D Metafiles (3DMF).")
    p.add_argument("--version", action=_VersionAction)
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    s = sub.add_parser("info", help="header, encoding, object counts, bounds and findings of a file")
    s.add_argument("file")
    s.add_argument("--json", action="store_true", help="one JSON object (schema 3dmf-info/1, see editor/cli_json.py)")

    s = sub.add_parser("tree", help="the object tree, indented")
    s.add_argument("file")
    s.add_argument("--depth", type=_non_negative, default=None, metavar="N", help="show N levels below the top (0 = top level only)")
    s.add_argument("--json", action="store_true", help="one JSON object (schema 3dmf-tree/1, see editor/cli_json.py)")

    s = sub.add_parser("validate", help="report findings as FILE:LINE:COL: severity: message (exit 1 on errors)")
    s.add_argument("files", nargs="+", metavar="FILE")
    s.add_argument("--quiet", "-q", action="store_true", help="report errors only")
    s.add_argument("--target", choices=sorted(_target_names()), default=None,
                   help="check what a game's loader accepts instead (exit 1 when it would refuse a file)")
    s.add_argument("--json", action="store_true",
                   help="one JSON object for all files (schema 3dmf-validate/1, see editor/cli_json.py)")

    s = sub.add_parser("convert", help="write a file as text or binary 3DMF (atomically; the input is never touched)")
    s.add_argument("input", metavar="IN")
    s.add_argument("output", metavar="OUT")
    enc = s.add_mutually_exclusive_group(required=True)
    enc.add_argument("--text", dest="encoding", action="store_const", const="text")
    enc.add_argument("--binary", dest="encoding", action="store_const", const="binary")
    enc.add_argument("--profile", metavar="TARGET", default=None,
                     help="write what the game target loads (pomme: the Pangea ports); a file it loads already is copied byte-identical")
    s.add_argument("--report", metavar="FILE.json", default=None, help="with --profile: every change, with paths, as JSON")
    s.add_argument("--little-endian", action="store_true", help="binary only: write byte-swapped (FMD3) little-endian")
    s.add_argument("--force", action="store_true",
                   help="write even when IN reads with error findings (exit 0), or when OUT has other hard links")

    s = sub.add_parser("render", help="render files to PNG images (headless; no X server needed)")
    s.add_argument("file", nargs="+", help="one file, or several rendered in one process (then -o is a folder)")
    s.add_argument("-o", "--output", required=True, metavar="IMAGE.png|FOLDER/",
                   help="the image; with several files (or a name ending in /) a folder, created if missing, gets NAME.png per file")
    s.add_argument("--size", type=_size, default=None, metavar="WxH", help="image size (default: the file's ImageDimensions, else 800x600)")
    s.add_argument("--view", default="file", choices=["file", "iso", "front", "back", "left", "right", "top", "bottom"],
                   help="the file's camera (default; falls back to iso when it has none) or a standard view fitted to the scene")
    s.add_argument("--aa", action="store_true", help="8x multisampling (slower on CPU renderers)")
    s.add_argument("--force", action="store_true",
                   help="render even when FILE reads with error findings (exit 0), or when the image has other hard links")

    s = sub.add_parser("pick", help="what is under a pixel of the image the file's camera shows, nearest first")
    s.add_argument("file")
    s.add_argument("--at", required=True, type=_point, metavar="X,Y", help="pixel, 0,0 = top left")
    s.add_argument("--size", type=_size, default=None, metavar="WxH", help="image size (default: the file's ImageDimensions, else 800x600)")
    s.add_argument("--pick-id", type=_non_negative, default=None, metavar="N", help="only objects with this PickIDStyle id")
    s.add_argument("--mode", default="file", choices=["file", "object", "face", "edge", "vertex"],
                   help="file: parts as the file's PickPartsStyle says (default); or force one part kind")
    s.add_argument("--view", default="file", choices=["file", "iso", "front", "back", "left", "right", "top", "bottom"],
                   help="camera, as for render")
    s.add_argument("--json", action="store_true", help="one JSON object per hit")

    _add_interop_commands(sub)

    s = sub.add_parser("edit", help="open the editor window (on FILE, or on the bundled sample)")
    s.add_argument("file", nargs="?", help="3DMF file to open (default: the bundled sample)")
    return p


def _add_interop_commands(sub) -> None:
    """``export``, ``import`` and ``merge``: 3DMF to and from glTF/GLB, OBJ, PLY and STL (issue 10)."""
    formats = ("glb", "gltf", "obj", "ply", "stl")
    s = sub.add_parser("export", help="convert 3DMF files to glTF/GLB, OBJ, PLY or STL (batch, in parallel, with a loss report)")
    s.add_argument("inputs", nargs="+", metavar="IN", help="3DMF files, or folders (every 3DMF file below: by extension or by its first bytes)")
    s.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="the output file (one input: its extension gives the format), or a folder (several inputs)")
    s.add_argument("--format", choices=formats, type=str.lower, default=None, help="required with several inputs")
    s.add_argument("--jobs", "-j", type=_non_negative, default=None, metavar="N", help="worker processes (default: the number of cores)")
    s.add_argument("--report", default=None, metavar="REPORT.json", help="write the loss report of every input as JSON")
    s.add_argument("--timeout", type=float, default=None, metavar="SECONDS", help="give up on one file after this long (default 600)")

    s = sub.add_parser("import", help="convert a glTF/GLB, OBJ, PLY or STL file to 3DMF")
    s.add_argument("input", metavar="IN")
    s.add_argument("-o", "--output", required=True, metavar="OUT.3dmf")
    enc = s.add_mutually_exclusive_group()
    enc.add_argument("--text", dest="encoding", action="store_const", const="text")
    enc.add_argument("--binary", dest="encoding", action="store_const", const="binary", help="(the default)")
    s.add_argument("--little-endian", action="store_true", help="binary only: write byte-swapped (FMD3) little-endian")

    s = sub.add_parser("merge", help="write the meshes and textures of an edited glTF/GLB export back into the original 3DMF")
    s.add_argument("original", metavar="ORIGINAL.3dmf")
    s.add_argument("edited", metavar="EDITED.glb")
    s.add_argument("-o", "--output", required=True, metavar="OUT.3dmf")
    s.add_argument("--report", default=None, metavar="REPORT.json", help="write what was merged and what was not as JSON")


def _target_names() -> list[str]:
    from threedmf.model.targets import PROFILES

    return list(PROFILES)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 800x600, got {text!r}") from None
    if not (0 < w <= 16384 and 0 < h <= 16384):
        raise argparse.ArgumentTypeError("width and height must be between 1 and 16384")
    return w, h


def _point(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y such as 400,300, got {text!r}") from None
    return x, y


def _non_negative(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError("must be 0 or more")
    return value


class _VersionAction(argparse.Action):
    """``--version``: looked up only when asked (reading the package metadata costs every other run ~50 ms)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0,
                         help=help or "show the program's version and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        import threedmf

        print(f"{parser.prog} {threedmf.__version__}")
        parser.exit(EXIT_OK)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    handler = {"info": cmd_info, "tree": cmd_tree, "validate": cmd_validate, "convert": cmd_convert,
               "render": cmd_render, "pick": cmd_pick, "edit": cmd_edit,
               "export": cmd_export, "import": cmd_import, "merge": cmd_merge}[args.command]
    try:
        return handler(args)
    except KeyboardInterrupt:
        print("3dmf: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `3dmf tree big.3dmf | head`
        try:
            sys.stdout.close()
        except Exception:
            pass
        return EXIT_OK


def _load(path: str):
    """Read a file or print one line and return None."""
    from threedmf.io import ThreeDMFError, read

    try:
        return read(path)
    except ThreeDMFError as exc:
        where = str(exc.location)
        message = exc.message[len(path) + 2:] if exc.message.startswith(f"{path}: ") else exc.message
        print(f"3dmf: {path}{':' + where if where else ''}: error: {message}", file=sys.stderr)
        return None


def _error_findings(doc) -> list:
    from threedmf.model.findings import ERROR

    return [f for f in doc.findings if f.severity == ERROR]


def _report_errors(doc, path: str) -> int:
    """Print the document's error findings on stderr (as ``validate`` formats them); return how many."""
    errors = _error_findings(doc)
    for f in errors:
        print(f"3dmf: {f.format(path)}", file=sys.stderr)
    return len(errors)


def _refuse_damaged(doc, path: str, force: bool, what: str) -> int | None:
    """Before writing output from ``doc``: None to go on, or the exit code when it reads with errors.

    The error findings are printed either way; with ``force`` the command goes on (and exits 0)."""
    errors = _report_errors(doc, path)
    if not errors or force:
        return None
    print(f"3dmf: {path}: {errors} error finding(s): {what} not written (--force writes it anyway)", file=sys.stderr)
    return EXIT_ERRORS


#: Evaluation findings printed at most per command; the rest are counted in one line (a flood of damaged
#: objects must not bury the output).
MAX_EVALUATION_LINES = 100


def _evaluate(doc, path: str):
    """The document's scene, or None after printing one line (evaluation is total: this is a defect)."""
    try:
        from threedmf.model import scene as scene_module

        return scene_module.evaluate(doc)
    except Exception as exc:  # noqa: BLE001 - MemoryError, RecursionError, a bug: one line, never a traceback
        print(f"3dmf: {path}: error: the scene could not be evaluated ({_one_line(exc)})", file=sys.stderr)
        return None


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _report_evaluation(scene, path: str) -> int:
    """Print the scene's findings on stderr, formatted as reading findings are; return how many there are."""
    findings = scene.findings
    for f in findings[:MAX_EVALUATION_LINES]:
        print(f"3dmf: {f.format(path)}", file=sys.stderr)
    if len(findings) > MAX_EVALUATION_LINES:
        print(f"3dmf: {path}: ... and {len(findings) - MAX_EVALUATION_LINES:,} more evaluation finding(s)", file=sys.stderr)
    return len(findings)


def cmd_info(args) -> int:
    doc = _load(args.file)
    if doc is None:
        return EXIT_ERRORS
    from threedmf.model.primitives import flag_keywords
    from threedmf.model.summary import document_bounds

    size = os.path.getsize(args.file)
    if getattr(args, "json", False):
        from threedmf.editor.cli_json import info_json

        scene = _evaluate(doc, args.file)
        print(json.dumps(info_json(doc, args.file, size, scene)), flush=True)
        return EXIT_ERRORS if _error_findings(doc) or scene is None else EXIT_OK
    out = [f"file:      {args.file} ({size:,} bytes)",
           f"encoding:  {doc.encoding}" + (f", {doc.byteorder}-endian" if doc.encoding == "binary" else ""),
           f"version:   {doc.version[0]}.{doc.version[1]}",
           f"flags:     {flag_keywords('MetafileFlags', doc.flags) or doc.flags}"]
    counts = doc.type_counts()
    total = sum(counts.values())
    refs = counts.get("Reference", 0)
    out.append(f"objects:   {total:,} ({len(doc.roots)} at top level, {refs} references)")
    if doc.toc is not None:
        out.append(f"toc:       entry type {doc.toc.entry_type}, {doc.toc.chained} table(s)")
    if doc.trailing:
        out.append(f"trailing:  {len(doc.trailing):,} bytes after the last object (kept on binary save)")
    if doc.encoding == "binary":  # the game ports' numbering (binary is all they read): what a modder edits
        from threedmf.model.targets import models as game_models

        numbered = game_models(doc)
        if numbered:
            shown = ", ".join(f"{m.index}={m.path}" for m in numbered[:8]) + (", …" if len(numbered) > 8 else "")
            out.append(f"models:    {len(numbered)} as the Pangea game ports number them ({shown})")
    scene = _evaluate(doc, args.file)
    world = scene.bounds() if scene is not None else None  # what is drawn, transforms applied
    bounds = world or document_bounds(doc)
    if bounds is not None:
        lo, hi = bounds
        where = "world coordinates, as drawn" if world is not None else "object coordinates: nothing is drawn"
        out.append("bounds:    min (" + " ".join(f"{v:.6g}" for v in lo) + ")  max (" + " ".join(f"{v:.6g}" for v in hi) + ")"
                   f"  [{where}]")
    out.append("types:")
    width = max((len(k) for k in counts), default=0)
    for name, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])):
        out.append(f"  {name:<{width}}  {n:>8,}")
    errors = len(_error_findings(doc))
    warnings = sum(1 for f in doc.findings if f.severity == "warning")
    out.append(f"findings:  {errors} error(s){' (on stderr)' if errors else ''}, {warnings} warning(s), "
               f"{len(doc.findings) - errors - warnings} note(s)")
    for f in doc.findings:
        if f.severity != "error":  # the errors go to stderr, once
            out.append("  " + f.format(args.file))
    if scene is None:
        out.append("scene:     not evaluated (on stderr)")
    else:
        n = len(scene.findings)
        out.append(f"scene:     {len(scene.items):,} draw item(s), {n} evaluation finding(s){' (on stderr)' if n else ''}")
    print("\n".join(out), flush=True)
    errors = _report_errors(doc, args.file)
    if scene is not None:
        _report_evaluation(scene, args.file)
    return EXIT_ERRORS if errors or scene is None else EXIT_OK


def cmd_tree(args) -> int:
    doc = _load(args.file)
    if doc is None:
        return EXIT_ERRORS
    from threedmf.model.paths import parse_step
    from threedmf.model.summary import describe

    if getattr(args, "json", False):
        from threedmf.editor.cli_json import tree_json

        print(json.dumps(tree_json(doc, args.file, args.depth)), flush=True)
        return EXIT_OK
    lines = []
    for path, node in doc.walk():
        depth = len(path) - 1
        if args.depth is not None and depth > args.depth:
            continue
        step = path[-1]
        role = "member " if parse_step(step)[0] == "members" else ""
        label = f"{node.label}: " if node.label else ""
        summary = describe(node)
        lines.append(f"{'  ' * depth}{role}{label}{node.type_name}{'  ' + summary if summary else ''}")
        if len(lines) >= 4096:
            sys.stdout.write("\n".join(lines) + "\n")
            lines.clear()
    sys.stdout.write("\n".join(lines) + ("\n" if lines else ""))
    return EXIT_OK


def cmd_validate(args) -> int:
    from threedmf.io import ThreeDMFError, read
    from threedmf.model.findings import ERROR, Finding, Location
    from threedmf.model.paths import format_path
    from threedmf.model.validate import validate

    from threedmf.editor import cli_json

    target = getattr(args, "target", None)
    as_json = getattr(args, "json", False)
    entries = []
    any_errors = False
    for path in args.files:
        try:
            doc = read(path)
        except ThreeDMFError as exc:
            if as_json:
                entries.append(cli_json.validate_entry(path, None, [(exc.as_finding(), "read")], target, readable=False))
            else:
                print(exc.as_finding().format(path))
            any_errors = True
            continue
        if target is not None or as_json:  # --target: what the game's loader would say, not general validity
            if target is not None:
                tagged = cli_json.tagged_target_findings(doc, target)
            else:
                tagged = [(f, "read") for f in doc.findings]
                tagged += [(f, "validate") for f in _validation_extra(doc)]
            if any(f.severity == ERROR for f, _ in tagged):
                any_errors = True
            if as_json:
                entries.append(cli_json.validate_entry(path, doc, tagged, target))
            else:
                for f, _ in tagged:
                    if not args.quiet or f.severity == ERROR:
                        print(f.format(path))
            continue
        findings = list(doc.findings)
        seen = {(f.path, f.message) for f in findings}
        for p, node, severity, message in validate(doc, deep=True):
            key = (format_path(p), message)
            if key not in seen:  # checks skipped on open because the mesh is large
                loc = _location_of(doc, node)
                findings.append(Finding(severity, message, key[0], loc if loc is not None else Location()))
        for f in findings:
            if f.severity == ERROR:
                any_errors = True
            if not args.quiet or f.severity == ERROR:
                print(f.format(path))
    if as_json:
        print(json.dumps(cli_json.validate_json(entries, target)), flush=True)
    return EXIT_ERRORS if any_errors else EXIT_OK


def _validation_extra(doc) -> list:
    """Deep validation findings not already among the reader's (as plain ``validate`` adds them)."""
    from threedmf.model.findings import Finding, Location
    from threedmf.model.paths import format_path
    from threedmf.model.validate import validate

    seen = {(f.path, f.message) for f in doc.findings}
    extra = []
    for p, node, severity, message in validate(doc, deep=True):
        key = (format_path(p), message)
        if key not in seen:
            loc = _location_of(doc, node)
            extra.append(Finding(severity, message, key[0], loc if loc is not None else Location()))
            seen.add(key)
    return extra


def _location_of(doc, node):
    from threedmf.model.findings import Location

    if node.loc is None:
        return None
    if doc.encoding == "binary":
        return Location(offset=node.loc)
    if doc.path:
        from threedmf.io.text_lex import LineMap

        line, col = LineMap(Path(doc.path).read_bytes()).locate(node.loc)
        return Location(offset=node.loc, line=line, column=col)
    return None


def _unwritable(target: Path, inputs: tuple = (), force: bool = False) -> int | None:
    """Say in one line why ``target`` cannot be an output file (and return the exit code), or None.

    The safe writer's own check (:func:`threedmf.io.safe_write.check_output`), run before any reading or
    encoding: a folder, device, FIFO, socket, the input under any spelling (compared by file identity) or a
    file with other hard links (unless ``--force``) is refused with exit 2; a missing folder with exit 1."""
    from threedmf.io.safe_write import OutputRefused, check_output

    try:
        check_output(target, inputs, force)
    except OutputRefused as exc:
        print(f"3dmf: error: {exc}", file=sys.stderr)
        return EXIT_USAGE if exc.usage else EXIT_ERRORS
    return None


def _write_failed(target: Path, exc: BaseException) -> int:
    """One line for an output that could not be written (the old file, if any, is untouched)."""
    from threedmf.io.safe_write import OutputRefused

    if isinstance(exc, OutputRefused):
        print(f"3dmf: error: {exc}", file=sys.stderr)
        return EXIT_USAGE if exc.usage else EXIT_ERRORS
    reason = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
    kept = "; the existing file is unchanged" if target.exists() else ""
    print(f"3dmf: error: cannot write {target}: {reason}{kept}", file=sys.stderr)
    return EXIT_ERRORS


def cmd_convert(args) -> int:
    if args.profile is not None or args.report is not None:
        return _convert_for_profile(args)
    if args.little_endian and args.encoding != "binary":
        print("3dmf: error: --little-endian applies to --binary output only", file=sys.stderr)
        return EXIT_USAGE
    dst = Path(args.output)
    problem = _unwritable(dst, (args.input,), args.force)
    if problem is not None:
        return problem
    doc = _load(args.input)
    if doc is None:
        return EXIT_ERRORS
    refused = _refuse_damaged(doc, args.input, args.force, str(dst))
    if refused is not None:
        return refused
    from threedmf.io import write

    failed = _written(dst, lambda: write(doc, dst, encoding=args.encoding,
                                         byteorder="little" if args.little_endian else "big",
                                         inputs=(args.input,), force=args.force))
    return EXIT_OK if failed is None else failed


def _written(dst: Path, write) -> int | None:
    """Run ``write()`` (it returns the writer's findings) and print them; a failure is one line and its exit code."""
    from threedmf.io import WriteError

    try:
        notes = write()
    except WriteError as exc:
        print(f"3dmf: error: cannot write {dst}: {exc}", file=sys.stderr)
        return EXIT_ERRORS
    except OSError as exc:
        return _write_failed(dst, exc)
    for f in notes:
        print(f"3dmf: {dst}: {f.severity}: {f.message}", file=sys.stderr)
    return None


def _convert_for_profile(args) -> int:
    """``convert --profile``: the game's subset (model/target_convert.py), a summary on stdout, ``--report`` JSON."""
    from threedmf.model.targets import PROFILES

    if args.profile is None:
        print("3dmf: error: --report applies to --profile conversions only", file=sys.stderr)
        return EXIT_USAGE
    if args.little_endian:
        print("3dmf: error: --little-endian does not apply to --profile (game targets read big-endian)", file=sys.stderr)
        return EXIT_USAGE
    profile = PROFILES.get(args.profile.lower())
    if profile is None:
        print(f"3dmf: error: unknown profile {args.profile!r} (known: {', '.join(sorted(PROFILES))})", file=sys.stderr)
        return EXIT_USAGE
    dst = Path(args.output)
    for target in (dst, Path(args.report)) if args.report else (dst,):
        problem = _unwritable(target, (args.input,), args.force)
        if problem is not None:
            return problem
    doc = _load(args.input)
    if doc is None:
        return EXIT_ERRORS
    refused = _refuse_damaged(doc, args.input, args.force, str(dst))
    if refused is not None:
        return refused
    from threedmf.io import write
    from threedmf.model.target_convert import TargetConversionError, convert_for_target

    try:
        out, report = convert_for_target(doc, profile, source=args.input)
    except TargetConversionError as exc:
        print(f"3dmf: error: {args.input}: {exc}", file=sys.stderr)
        return EXIT_ERRORS
    except Exception as exc:  # a defect to report, still one line
        print(f"3dmf: error: {args.input}: the conversion for {profile.name} failed ({type(exc).__name__}: {exc})",
              file=sys.stderr)
        return EXIT_ERRORS
    report.output = str(dst)

    def write_both() -> list:
        notes = write(out, dst, encoding="binary", byteorder="big", inputs=(args.input,), force=args.force)
        if args.report:
            from threedmf.io.safe_write import safe_write

            text = json.dumps(report.to_dict(), indent=2) + "\n"
            safe_write(Path(args.report), text.encode("utf-8"), inputs=(args.input,), force=args.force)
        return notes

    failed = _written(dst, write_both)
    if failed is not None:
        return failed
    print(report.summary())
    for change in report.changes:
        print(f"  {change.kind}: {change.path or '(file)'}: {change.detail}")
    return EXIT_OK


def cmd_render(args) -> int:
    files = args.file if isinstance(args.file, list) else [args.file]
    # a single file's -o naming an existing folder stays refused (it names the image), unless spelled FOLDER/
    folder = len(files) > 1 or args.output.endswith(("/", os.sep))
    if folder:
        try:
            Path(args.output).mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            return _write_failed(Path(args.output), exc)
    worst = EXIT_OK
    for name in files:  # one process: VTK and the model load once for all of them
        out = Path(args.output) / (Path(name).stem + ".png") if folder else Path(args.output)
        worst = max(worst, _render_one(args, name, out))
    return worst


def _render_one(args, file: str, out: Path) -> int:
    problem = _unwritable(out, (file,), args.force)
    if problem is not None:
        return problem
    doc = _load(file)
    if doc is None:
        return EXIT_ERRORS
    refused = _refuse_damaged(doc, file, args.force, str(out))
    if refused is not None:
        return refused
    try:
        from threedmf.widgets.offscreen import png_bytes, render
    except ImportError as exc:
        print(f"3dmf: error: rendering needs VTK and pyvista ({exc})", file=sys.stderr)
        return EXIT_ERRORS
    scene = _evaluate(doc, file)
    if scene is None:
        return EXIT_ERRORS
    _report_evaluation(scene, file)  # warnings: the image is still made from everything else
    try:
        image, scene = render(doc, args.size, args.view, args.aa, scene=scene)
        encoded = png_bytes(image)
    except Exception as exc:  # a VTK/driver failure must still be one line (and is a bug to report)
        print(f"3dmf: error: rendering {file} failed ({type(exc).__name__}: {exc})", file=sys.stderr)
        return EXIT_ERRORS
    from threedmf.io.safe_write import safe_write

    try:
        safe_write(out, encoded, inputs=(file,), force=args.force)
    except OSError as exc:
        return _write_failed(out, exc)
    return EXIT_OK


def cmd_pick(args) -> int:
    doc = _load(args.file)
    if doc is None:
        return EXIT_ERRORS
    try:
        from threedmf.widgets.offscreen import pick
    except ImportError as exc:
        print(f"3dmf: error: picking needs VTK and pyvista ({exc})", file=sys.stderr)
        return EXIT_ERRORS
    scene = _evaluate(doc, args.file)
    if scene is None:
        return EXIT_ERRORS
    _report_evaluation(scene, args.file)
    x, y = args.at
    try:
        hits = pick(doc, x, y, args.size, args.view, args.pick_id, args.mode, scene=scene)
    except ValueError as exc:
        print(f"3dmf: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:  # a VTK/driver failure must still be one line
        print(f"3dmf: error: picking in {args.file} failed ({type(exc).__name__}: {exc})", file=sys.stderr)
        return EXIT_ERRORS
    for hit in hits:
        if args.json:
            print(json.dumps(hit.as_dict()))
        else:
            print(format_hit(hit))
    return EXIT_OK


def format_hit(hit) -> str:
    """One readable line: path, type, pick ID, part, its vertices, where and how far."""
    part = "object" if hit.index is None else f"{hit.part} {hit.index}"
    vertices = f" vertices {','.join(map(str, hit.vertices))}" if hit.vertices else ""
    pid = "-" if hit.pick_id is None else str(hit.pick_id)
    x, y, z = hit.position
    from threedmf.model.paths import format_path

    return f"{format_path(hit.path)}\t{hit.type_name}\tpick_id {pid}\t{part}{vertices}\tat {x:.6g} {y:.6g} {z:.6g}\tdistance {hit.distance:.6g}"


def cmd_export(args) -> int:
    from threedmf.editor.batch import DEFAULT_TIMEOUT, export_command

    return export_command(args.inputs, args.output, args.format, args.jobs, args.report,
                          DEFAULT_TIMEOUT if args.timeout is None else args.timeout)


def cmd_import(args) -> int:
    from threedmf.editor.batch import import_command

    return import_command(args.input, args.output, args.encoding or "binary", args.little_endian)


def cmd_merge(args) -> int:
    from threedmf.editor.batch import merge_command

    return merge_command(args.original, args.edited, args.output, args.report)


def cmd_edit(args) -> int:
    if (sys.platform.startswith("linux") and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY")
            and not os.environ.get("QT_QPA_PLATFORM")):
        print("3dmf: error: the editor needs a display (DISPLAY is not set); try '3dmf info' or '3dmf render'", file=sys.stderr)
        return EXIT_ERRORS
    if args.file is not None and not Path(args.file).is_file():
        print(f"3dmf: error: {args.file}: no such file", file=sys.stderr)
        return EXIT_ERRORS
    try:
        from threedmf.editor.app import main as edit_main
    except ImportError as exc:
        print(f"3dmf: error: the editor needs PySide6, VTK and pyvistaqt ({exc})", file=sys.stderr)
        return EXIT_ERRORS
    return edit_main([args.file] if args.file else [])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""The ``3dmf`` command line, run as a user runs it (a subprocess), plus in-process checks."""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import REPO_ROOT, corpus_root
from threedmf.io import read
from threedmf.model import first_difference

SAMPLE = REPO_ROOT / "editor" / "samples" / "sample.3dmf"
CORPUS = corpus_root()


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "threedmf.editor.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


def corpus(name: str) -> Path:
    path = CORPUS / name
    if not path.exists():
        pytest.skip(f"3DMF corpus not found at {CORPUS} (set THREEDMF_CORPUS)")
    return path


def assert_clean_failure(result: subprocess.CompletedProcess, code: int) -> None:
    assert result.returncode == code, (result.returncode, result.stderr)
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_info_on_the_sample():
    result = run("info", SAMPLE)
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "encoding:  text" in out and "version:   1.6" in out
    assert "TriMesh" in out and "bounds:" in out and "findings:  0 error(s)" in out


def test_info_on_a_binary_file_counts_types():
    result = run("info", corpus("jwwalker_Quesa__nurb.3DMF"))
    assert result.returncode == 0
    assert "binary, big-endian" in result.stdout
    lines = {line.split()[0]: line.split()[-1] for line in result.stdout.splitlines() if line.startswith("  ") and len(line.split()) == 2}
    assert lines["Marker"] == "9" and lines["Reference"] == "8"


def test_tree_depth():
    full = run("tree", SAMPLE).stdout.splitlines()
    top = run("tree", SAMPLE, "--depth", "0").stdout.splitlines()
    assert top == ["ViewHints", "DisplayGroup"]
    assert len(full) > 20 and any(line.startswith("    ") for line in full)
    assert any("Reference  -> AttributeSet shinyred" in line for line in full)


def test_validate_formats_and_exit_codes(tmp_path: Path):
    ok = run("validate", SAMPLE)
    assert ok.returncode == 0 and ok.stdout == ""
    bad_text = corpus("jwwalker_Quesa__WriteSwitchStyle.3dmf")
    result = run("validate", bad_text, corpus("jorio_Nanosaur__Diloph.3dmf"))
    assert result.returncode == 1
    lines = result.stdout.splitlines()
    assert any(line.startswith(f"{bad_text}:122:2: error: Container not closed") for line in lines), lines
    assert any(":@82483: warning:" in line for line in lines), lines
    warn_only = run("validate", corpus("quesa-test-models/jwwalker_Quesa__Geometry_Box_GeoWarn0.3dmf"))
    assert warn_only.returncode == 0 and ": warning: Box is degenerate" in warn_only.stdout
    garbage = tmp_path / "junk.3dmf"
    garbage.write_bytes(b"not a metafile")
    result = run("validate", garbage)
    assert result.returncode == 1 and result.stdout.startswith(f"{garbage}:1:1: error: not a 3DMF file")


def test_convert_is_atomic_and_never_touches_the_input(tmp_path: Path):
    src = corpus("jorio_Bugdom__Foot.3dmf")
    before = hashlib.sha256(src.read_bytes()).hexdigest()
    out_text = tmp_path / "foot.txt.3dmf"
    out_bin = tmp_path / "foot.le.3dmf"
    assert run("convert", src, out_text, "--text").returncode == 0
    assert run("convert", out_text, out_bin, "--binary", "--little-endian").returncode == 0
    assert out_bin.read_bytes()[:4] == b"FMD3"
    assert first_difference(read(src), read(out_bin)) is None
    assert run("convert", out_bin, tmp_path / "foot.3dmf", "--binary").returncode == 0
    assert (tmp_path / "foot.3dmf").read_bytes() == src.read_bytes(), "LE -> BE restores the original bytes"
    assert hashlib.sha256(src.read_bytes()).hexdigest() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["foot.3dmf", "foot.le.3dmf", "foot.txt.3dmf"], "no temp files left"


def test_convert_refuses_to_overwrite_its_input(tmp_path: Path):
    copy = tmp_path / "a.3dmf"
    copy.write_bytes(SAMPLE.read_bytes())
    assert_clean_failure(run("convert", copy, copy, "--binary"), 2)
    assert copy.read_bytes() == SAMPLE.read_bytes()


def test_failed_convert_keeps_an_existing_output(tmp_path: Path):
    target = tmp_path / "out.3dmf"
    target.write_bytes(b"precious")
    bad = tmp_path / "bad.3dmf"
    bad.write_bytes(b"3DMF\x00\x00")
    assert_clean_failure(run("convert", bad, target, "--binary"), 1)
    assert target.read_bytes() == b"precious"


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write into read-only folders")
def test_convert_into_a_read_only_folder_fails_cleanly(tmp_path: Path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        assert_clean_failure(run("convert", SAMPLE, folder / "x.3dmf", "--binary"), 1)
    finally:
        folder.chmod(0o700)


@pytest.mark.parametrize("args, code", [
    (("info", "/no/such/file.3dmf"), 1),
    (("tree", "/"), 1),
    (("convert", "a.3dmf", "b.3dmf"), 2),
    (("convert", "a.3dmf", "b.3dmf", "--text", "--little-endian"), 2),
    (("tree", "x", "--depth", "-1"), 2),
    (("frobnicate",), 2),
    ((), 2),
])
def test_bad_paths_and_arguments_give_one_line(args, code):
    assert_clean_failure(run(*args), code)


def test_non_gui_commands_do_not_import_qt_or_vtk():
    code = ("import sys, io, contextlib\n"
            "from threedmf.editor.cli import main\n"
            f"with contextlib.redirect_stdout(io.StringIO()): main(['info', {str(SAMPLE)!r}])\n"
            "bad = [m for m in sys.modules if m.startswith(('PySide6', 'vtk', 'pyvista', 'qtpy'))]\n"
            "assert not bad, bad\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr


def test_convert_below_a_file_fails_cleanly(tmp_path: Path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert_clean_failure(run("convert", SAMPLE, blocker / "x.3dmf", "--binary"), 1)


# -- files that read, but with error findings: honest exit codes, no output without --force ---------------------

def _damaged_text(folder: Path) -> Path:
    path = folder / "unclosed.3dmf"  # reads: the Box is kept, the open Container is an error finding
    path.write_text("3DMetafile ( 1 6 Normal toc> )\nContainer ( Box ( ) \n")
    return path


def _damaged_binary(folder: Path) -> Path:
    from threedmf.io import read_bytes, write_bytes

    doc = read_bytes(b"3DMetafile ( 1 6 Normal toc> )\nBox ( 1 0 0 0 1 0 0 0 1 0 0 0 )\nBox ( 1 0 0 0 1 0 0 0 1 2 0 0 )\n")
    path = folder / "truncated.3dmf"  # the second Box claims more bytes than the file has left
    path.write_bytes(write_bytes(doc, encoding="binary")[:-10])
    return path


@pytest.fixture(params=["text", "binary"])
def damaged(request, tmp_path: Path) -> Path:
    path = (_damaged_text if request.param == "text" else _damaged_binary)(tmp_path)
    errors = [f for f in read(path).findings if f.severity == "error"]
    assert errors, "the input must read with an error finding"
    return path


def _error_lines(stderr: str, path: Path) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith(f"3dmf: {path}:") and ": error: " in line]


def test_info_of_a_file_with_error_findings_reports_them_on_stderr_and_exits_1(damaged: Path):
    result = run("info", damaged)
    assert result.returncode == 1, result.stderr
    assert "findings:  1 error(s) (on stderr)" in result.stdout and "types:" in result.stdout  # the report is whole
    assert len(_error_lines(result.stderr, damaged)) == 1, result.stderr
    assert ": error: " not in result.stdout  # printed once, on stderr
    assert "Traceback" not in result.stderr


def test_info_of_a_clean_file_says_nothing_on_stderr():
    result = run("info", SAMPLE)
    assert (result.returncode, result.stderr) == (0, "")


def test_convert_refuses_a_file_with_error_findings_without_force(damaged: Path, tmp_path: Path):
    out = tmp_path / "out.3dmf"
    result = run("convert", damaged, out, "--text")
    assert result.returncode == 1, result.stderr
    assert _error_lines(result.stderr, damaged), result.stderr
    assert "not written (--force writes it anyway)" in result.stderr
    assert not out.exists()
    out.write_bytes(b"precious")  # an existing OUT is left as it was
    assert run("convert", damaged, out, "--binary").returncode == 1
    assert out.read_bytes() == b"precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([damaged.name, "out.3dmf"]), "no temp files left"


def test_convert_with_force_writes_and_exits_0_still_printing_the_findings(damaged: Path, tmp_path: Path):
    out = tmp_path / "out.3dmf"
    result = run("convert", damaged, out, "--text", "--force")
    assert result.returncode == 0, result.stderr
    assert _error_lines(result.stderr, damaged), "the findings are printed even when forced"
    assert out.is_file() and read(out).roots, "the forced output is a readable file with the objects that read"


def test_render_of_a_file_with_error_findings(damaged: Path, tmp_path: Path):
    pytest.importorskip("vtk")
    pytest.importorskip("pyvista")
    png = tmp_path / "out.png"
    refused = run("render", damaged, "-o", png, "--size", "64x48")
    assert refused.returncode == 1, refused.stderr
    assert _error_lines(refused.stderr, damaged) and not png.exists()
    forced = run("render", damaged, "-o", png, "--size", "64x48", "--force")
    assert forced.returncode == 0, forced.stderr
    assert _error_lines(forced.stderr, damaged) and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_version_option_prints_the_installed_version():
    from importlib.metadata import version

    result = run("--version")
    assert (result.returncode, result.stdout.strip()) == (0, f"3dmf {version('threedmf-studio')}")


# -- evaluation problems are findings, never a traceback (issue 13, point 4) ---------------------------------

HEADER = "3DMetafile ( 1 6 Normal toc> )\n"
#: The Why list's set list (4294967295 objects, Exclude none) attached to a Triangle, with four attribute sets:
#: one more than the Triangle has vertices, which evaluation reports. It once took 23 s and 3.7 GB.
SET_LIST = (HEADER + "Container ( Triangle ( 0 0 0 1 0 0 0 1 0 )\nContainer ( VertexAttributeSetList ( 4294967295 Exclude 0 )\n"
            + "".join(f"Container ( AttributeSet ( ) DiffuseColor ( {c} ) ) " for c in ("1 0 0", "0 1 0", "0 0 1", "1 1 0"))
            + ") )\n")
#: The Why list's Torus subdivided 4096 x 4096 (98 bytes once; 20 s and 4.5 GB), clipped to the per-object budget.
SUBDIVIDED = HEADER + "SubdivisionStyle ( Constant 4096 4096 )\nTorus ( )\n"
REPROS = {"set_list": (SET_LIST, "names vertices up to 3 but the object has 3", "0"),
          "subdivision": (SUBDIVIDED, "clipped to 724 x 724", "1")}
#: The repros once took 20 s and more; now the evaluation is a fraction of a second and the rest is starting
#: Python and VTK (about 1.2 s for a one-triangle render on the 2-core CI machine), measured per command.
REPRO_SECONDS = 6.0


@pytest.fixture(params=sorted(REPROS))
def repro(request, tmp_path: Path) -> tuple[Path, str, str]:
    text, message, path = REPROS[request.param]
    file = tmp_path / f"{request.param}.3dmf"
    file.write_text(text)
    return file, message, path


def timed_run(*args) -> tuple[subprocess.CompletedProcess, float]:
    import time

    t0 = time.perf_counter()
    result = run(*args)
    return result, time.perf_counter() - t0


def evaluation_lines(stderr: str, path: Path, message: str, object_path: str) -> list[str]:
    return [line for line in stderr.splitlines()
            if line.startswith(f"3dmf: {path}: warning: ") and message in line and line.endswith(f" [{object_path}]")]


def test_info_reports_evaluation_findings_on_stderr_and_exits_0(repro):
    path, message, object_path = repro
    result, seconds = timed_run("info", path)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr and seconds < REPRO_SECONDS
    assert len(evaluation_lines(result.stderr, path, message, object_path)) == 1, result.stderr
    assert "1 evaluation finding(s) (on stderr)" in result.stdout and "bounds:" in result.stdout


def test_render_reports_evaluation_findings_and_writes_the_image(repro, tmp_path: Path):
    pytest.importorskip("vtk")
    pytest.importorskip("pyvista")
    path, message, object_path = repro
    png = tmp_path / "out.png"
    result, seconds = timed_run("render", path, "-o", png, "--size", "64x48")
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr and seconds < REPRO_SECONDS
    assert len(evaluation_lines(result.stderr, path, message, object_path)) == 1, result.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_pick_reports_evaluation_findings_and_still_picks(repro):
    pytest.importorskip("vtk")
    pytest.importorskip("pyvista")
    path, message, object_path = repro
    result, seconds = timed_run("pick", path, "--at", "32,24", "--size", "64x48", "--view", "front")
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr and seconds < REPRO_SECONDS
    assert len(evaluation_lines(result.stderr, path, message, object_path)) == 1, result.stderr
    assert result.stdout.split("\t")[0] == object_path, "the clipped object is still drawn and picked"


def test_a_clean_file_prints_no_evaluation_lines():
    result = run("info", SAMPLE)
    assert "0 evaluation finding(s)" in result.stdout and result.stderr == ""


def _failing_evaluation(monkeypatch):
    import threedmf.model.scene as scene_module

    def boom(doc):
        raise MemoryError("no room for 4294967295 colours\nsecond line")

    monkeypatch.setattr(scene_module, "evaluate", boom)


@pytest.mark.parametrize("command", ["info", "render", "pick"])
def test_an_exception_in_evaluation_is_one_line_and_exit_1(command, monkeypatch, tmp_path: Path, capsys):
    from threedmf.editor import cli

    _failing_evaluation(monkeypatch)
    path = tmp_path / "box.3dmf"
    path.write_text(HEADER + "Box ( )\n")
    extra = {"info": [], "render": ["-o", str(tmp_path / "out.png"), "--size", "64x48"],
             "pick": ["--at", "1,1", "--size", "64x48"]}[command]
    code = cli.main([command, str(path), *extra])
    err = capsys.readouterr().err
    assert code == 1
    assert err.splitlines() == [f"3dmf: {path}: error: the scene could not be evaluated "
                                "(MemoryError: no room for 4294967295 colours)"], err
    assert not (tmp_path / "out.png").exists()


def test_info_still_reports_the_file_when_evaluation_fails(monkeypatch, tmp_path: Path, capsys):
    from threedmf.editor import cli

    _failing_evaluation(monkeypatch)
    path = tmp_path / "box.3dmf"
    path.write_text(HEADER + "Box ( )\n")
    assert cli.main(["info", str(path)]) == 1
    out = capsys.readouterr().out
    assert "types:" in out and "scene:     not evaluated (on stderr)" in out
    assert "bounds:" in out and "object coordinates" in out, "the stored bounds stand in for the drawn ones"


def test_evaluation_findings_past_the_listing_limit_are_counted(tmp_path: Path, capsys):
    from threedmf.editor import cli

    path = tmp_path / "many.3dmf"  # every set list names a vertex 7 its Triangle lacks: one finding each
    path.write_text(HEADER + "".join("Container ( Triangle ( 0 0 0 1 0 0 0 1 0 ) Container ( VertexAttributeSetList ( 3 Include 1 7 )"
                              " Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) ) )\n" for _ in range(cli.MAX_EVALUATION_LINES + 5)))
    assert cli.main(["info", str(path)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == cli.MAX_EVALUATION_LINES + 1, err[-3:]
    assert err[-1] == f"3dmf: {path}: ... and 5 more evaluation finding(s)"

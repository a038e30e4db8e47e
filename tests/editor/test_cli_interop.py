"""``3dmf export`` / ``import`` / ``merge``: planning, batch behaviour, failures, the report.

The batch plumbing is tested with a small fake exporter (monkeypatched into threedmf.io.interop; the
workers are forked, so they inherit it) that writes a file naming the input's object count, so these tests
check the CLI's own behaviour fast and independently of the exporters; one test per real exporter runs
when it exists.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np
import pytest

from threedmf.editor import batch
from threedmf.editor.cli import main
from threedmf.io import write
from threedmf.io.interop import ExportResult, InteropError, LossReport
from threedmf.model import new
from threedmf.model.document import Document


def _doc(*nodes) -> Document:
    doc = Document()
    doc.roots.extend(nodes)
    return doc


def make_3dmf(path: Path, n: int = 1, kind: str = "Box") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    extra = {"vertices": np.array([[0, 0, 0], [1, 1, 1]], np.float32)} if kind == "Line" else {}
    write(_doc(*[new(kind, **extra) for _ in range(n)]), path, encoding="binary")
    return path


def fake_export(doc, fmt: str, name: str) -> ExportResult:
    """Writes "FMT OBJECTS TYPES"; Lines-only scenes fail as STL does; a Cone sleeps, a Torus kills its worker."""
    types = [n.type_name for n in doc.roots]
    if "Torus" in types:
        os._exit(3)
    if "Cone" in types:
        time.sleep(30)
    if fmt == "stl" and set(types) == {"Line"}:
        raise InteropError("nothing to triangulate for STL: the scene has only lines and markers")
    report = LossReport(counts={"objects": len(types), "triangles": 12 * types.count("Box")})
    if "Line" in types:
        report.add("lines-as-LINES", "0", "a Line exported as a LINES primitive")
    files = {f"{name}.{fmt}": f"{fmt} {len(types)} {','.join(types)}".encode()}
    if fmt == "gltf":
        files = {f"{name}.gltf": files[f"{name}.gltf"], f"{name}.bin": b"\0" * 8}
    return ExportResult(files, report)


@pytest.fixture
def fake(monkeypatch):
    monkeypatch.setattr("threedmf.io.interop.export_document", fake_export)


def run(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_single_input_takes_the_format_from_the_extension(tmp_path, capsys, fake):
    src = make_3dmf(tmp_path / "in" / "Ant.3dmf", 2)
    code, out, err = run(capsys, "export", src, "-o", tmp_path / "Ant.obj")
    assert code == 0, err
    assert (tmp_path / "Ant.obj").read_bytes() == b"obj 2 Box,Box"
    assert out.strip() == "Ant.3dmf -> Ant.obj: 2 objects, 24 triangles; no losses"


def test_single_input_side_files_go_beside_the_main_file(tmp_path, capsys, fake):
    src = make_3dmf(tmp_path / "Ant.3dmf")
    code, _, err = run(capsys, "export", src, "-o", tmp_path / "out.gltf")
    assert code == 0, err
    assert (tmp_path / "out.gltf").read_bytes().startswith(b"gltf 1") and (tmp_path / "out.bin").exists()


@pytest.mark.parametrize("args, needle", [
    (["-o", "{t}/x.xyz"], "cannot tell the format"),
    (["-o", "{t}/x.glb", "--format", "obj"], "disagrees"),
    (["-o", "{t}/x.glb", "--jobs", "0"], "--jobs"),
    (["{t}/b.3dmf", "-o", "{t}/folder"], "--format is required"),
    (["{t}/b.3dmf", "-o", "{t}/file.txt", "--format", "glb"], "not a folder"),
])
def test_usage_errors_exit_2_with_one_line(tmp_path, capsys, fake, args, needle):
    make_3dmf(tmp_path / "a.3dmf")
    make_3dmf(tmp_path / "b.3dmf")
    (tmp_path / "file.txt").write_text("x")
    code, out, err = run(capsys, "export", tmp_path / "a.3dmf", *[a.format(t=tmp_path) for a in args])
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "folder").exists() and not (tmp_path / "x.glb").exists()


def test_unknown_format_is_a_usage_error(tmp_path, capsys):
    make_3dmf(tmp_path / "a.3dmf")
    with pytest.raises(SystemExit) as exc:
        main(["export", str(tmp_path / "a.3dmf"), "-o", str(tmp_path / "o"), "--format", "fbx"])
    assert exc.value.code == 2


def test_several_inputs_go_into_a_created_folder_named_after_the_inputs(tmp_path, capsys, fake):
    srcs = [make_3dmf(tmp_path / f"{stem}.3dmf", n) for n, stem in enumerate(["One", "Two", "Three"], 1)]
    code, out, err = run(capsys, "export", *srcs, "-o", tmp_path / "new" / "deep", "--format", "ply", "--jobs", "2")
    assert code == 0, err
    folder = tmp_path / "new" / "deep"
    assert sorted(p.name for p in folder.iterdir()) == ["One.ply", "Three.ply", "Two.ply"]
    assert (folder / "Three.ply").read_bytes() == b"ply 3 Box,Box,Box"
    assert len(out.strip().splitlines()) == 3 and "3 of 3 file(s) converted" in err


def test_same_stems_in_different_folders_never_overwrite_each_other(tmp_path, capsys, fake):
    a = make_3dmf(tmp_path / "a" / "Ant.3dmf", 1)
    b = make_3dmf(tmp_path / "b" / "Ant.3dmf", 2)
    c = make_3dmf(tmp_path / "c" / "ant.3DMF", 3)  # differs only by case: a case-insensitive disk would clash
    code, _, err = run(capsys, "export", a, b, c, "-o", tmp_path / "out", "--format", "stl")
    assert code == 0, err
    files = {p.name: p.read_bytes() for p in (tmp_path / "out").iterdir()}
    assert files == {"a_Ant.stl": b"stl 1 Box", "b_Ant.stl": b"stl 2 Box,Box", "c_ant.stl": b"stl 3 Box,Box,Box"}


def test_output_names_fall_back_to_numbers():
    assert batch.output_names(["/x/A.3dmf", "/y/B.3dmf"], "glb") == ["A.glb", "B.glb"]
    names = batch.output_names(["/p/x/A.3dmf", "/q/x/A.3dmf", "/q/x/A.3DM"], "glb")
    assert len({n.lower() for n in names}) == 3, names


def test_a_folder_input_converts_its_3dmf_files(tmp_path, capsys, fake):
    make_3dmf(tmp_path / "cd" / "a.3dmf")
    make_3dmf(tmp_path / "cd" / "sub" / "b.3dm")
    make_3dmf(tmp_path / "cd" / "sub" / "NOEXT")  # a classic Mac file: found by its first bytes
    (tmp_path / "cd" / "readme.txt").write_text("not a model")
    code, _, err = run(capsys, "export", tmp_path / "cd", "-o", tmp_path / "out", "--format", "glb")
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["NOEXT.glb", "a.glb", "b.glb"]


def test_a_bad_file_among_good_ones_fails_alone_with_one_line(tmp_path, capsys, fake):
    good = [make_3dmf(tmp_path / f"g{i}.3dmf") for i in range(3)]
    bad = tmp_path / "bad.3dmf"
    bad.write_bytes(b"3DMF\0\0\0\x10garbage")
    lines = make_3dmf(tmp_path / "lines.3dmf", 2, "Line")
    missing = tmp_path / "missing.3dmf"
    report = tmp_path / "report.json"
    code, out, err = run(capsys, "export", good[0], bad, good[1], lines, missing, good[2], "-o", tmp_path / "out",
                         "--format", "stl", "--jobs", "2", "--report", report)
    assert code == 1
    assert "Traceback" not in err
    failures = [line for line in err.splitlines() if ": error: " in line]
    assert len(failures) == 3, err
    assert any(str(bad) in f for f in failures) and any(str(missing) in f for f in failures)
    assert any("nothing to triangulate" in f for f in failures)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["g0.stl", "g1.stl", "g2.stl"]
    data = json.loads(report.read_text())
    assert data["inputs"] == 6 and data["converted"] == 3 and data["failed"] == 3 and data["format"] == "stl"
    entries = data["files"]
    assert [e["input"] for e in entries] == [str(p) for p in (good[0], bad, good[1], lines, missing, good[2])]
    assert [e["status"] for e in entries] == ["ok", "failed", "ok", "failed", "failed", "ok"]
    assert entries[0]["output"] == str(tmp_path / "out" / "g0.stl")
    assert entries[0]["counts"] == {"objects": 1, "triangles": 12} and entries[0]["losses"] == []
    assert entries[0]["error"] is None and "triangulate" in entries[3]["error"]


def test_report_lists_losses_with_paths(tmp_path, capsys, fake):
    src = make_3dmf(tmp_path / "lines.3dmf", 1, "Line")
    report = tmp_path / "r.json"
    code, out, _ = run(capsys, "export", src, "-o", tmp_path / "lines.glb", "--report", report)
    assert code == 0 and "1 loss (1 lines-as-LINES)" in out
    entry = json.loads(report.read_text())["files"][0]
    assert entry["losses"] == [{"feature": "lines-as-LINES", "path": "0", "detail": "a Line exported as a LINES primitive"}]


def test_a_crashing_worker_fails_only_its_file(tmp_path, capsys, fake):
    srcs = [make_3dmf(tmp_path / "a.3dmf"), make_3dmf(tmp_path / "crash.3dmf", 1, "Torus"), make_3dmf(tmp_path / "b.3dmf"),
            make_3dmf(tmp_path / "c.3dmf")]
    code, out, err = run(capsys, "export", *srcs, "-o", tmp_path / "out", "--format", "glb", "--jobs", "2")
    assert code == 1
    failures = [line for line in err.splitlines() if ": error: " in line]
    assert failures == [f"3dmf: {srcs[1]}: error: the conversion crashed (its worker process died)"]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a.glb", "b.glb", "c.glb"]


def test_a_file_past_the_timeout_is_stopped_and_the_others_convert(tmp_path, capsys, fake):
    srcs = [make_3dmf(tmp_path / "slow.3dmf", 1, "Cone"), make_3dmf(tmp_path / "a.3dmf"), make_3dmf(tmp_path / "b.3dmf")]
    started = time.monotonic()
    code, out, err = run(capsys, "export", *srcs, "-o", tmp_path / "out", "--format", "obj", "--jobs", "2",
                         "--timeout", "1.5")
    assert time.monotonic() - started < 20
    assert code == 1
    assert [line for line in err.splitlines() if ": error: " in line] == [f"3dmf: {srcs[0]}: error: timed out after 1.5 s"]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a.obj", "b.obj"]


def test_progress_bar_on_a_terminal_plain_lines_otherwise():
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty, out = Tty(), io.StringIO()
    progress = batch.Progress(2, tty)
    progress.line("first", out)
    progress.step(True)
    progress.step(False)
    progress.finish()
    assert "[###############...............] 1/2 files" in tty.getvalue()
    assert "2/2 files, 1 failed" in tty.getvalue() and tty.getvalue().endswith("\r\x1b[K")
    plain = io.StringIO()
    progress = batch.Progress(2, plain)
    progress.step(True)
    progress.line("a failure", plain)
    assert plain.getvalue() == "a failure\n"


def test_an_existing_output_is_replaced_atomically_and_the_input_is_refused(tmp_path, capsys, fake):
    src = make_3dmf(tmp_path / "Ant.3dmf")
    dst = tmp_path / "Ant.glb"
    dst.write_bytes(b"old")
    assert run(capsys, "export", src, "-o", dst)[0] == 0 and dst.read_bytes() == b"glb 1 Box"
    assert not [p for p in tmp_path.iterdir() if ".3dmf-tmp." in p.name]
    link = tmp_path / "same.glb"
    os.symlink(src, link)  # the input under another name: never overwritten
    code, _, err = run(capsys, "export", src, "-o", link)
    assert code == 1 and "error" in err
    assert src.read_bytes()[:4] == b"3DMF"


# ------------------------------------------------------------------------------------------------
# import and merge


def _needs(module: str):
    import importlib.util

    if importlib.util.find_spec(module) is None:
        pytest.skip(f"{module} is not built yet")


def test_import_usage_and_bad_input(tmp_path, capsys):
    code, _, err = run(capsys, "import", tmp_path / "x.glb", "-o", tmp_path / "x.3dmf", "--text", "--little-endian")
    assert code == 2 and "--little-endian" in err
    code, _, err = run(capsys, "import", tmp_path / "x.fbx", "-o", tmp_path / "x.3dmf")
    assert code in (1, 2) and len(err.strip().splitlines()) == 1
    (tmp_path / "bad.glb").write_bytes(b"glTF\2\0\0\0garbage")
    code, _, err = run(capsys, "import", tmp_path / "bad.glb", "-o", tmp_path / "bad.3dmf")
    assert code == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "bad.3dmf").exists()


def test_import_writes_3dmf_through_the_importer(tmp_path, capsys, monkeypatch):
    def fake_import(path):
        return _doc(new("Box"), new("Box")), LossReport(counts={"objects": 2})

    monkeypatch.setattr("threedmf.io.interop.import_path", fake_import)
    src = tmp_path / "in.glb"
    src.write_bytes(b"whatever")
    for flags, head in ((["--text"], b"3DMetafile"), (["--binary"], b"3DMD"), (["--little-endian"], b"FMD3")):
        out = tmp_path / f"out{flags[0]}.3dmf"
        code, stdout, err = run(capsys, "import", src, "-o", out, *flags)
        assert code == 0, err
        assert out.read_bytes().startswith(head if head != b"3DMD" else b"3DMF")
        assert stdout.strip() == f"in.glb -> {out.name}: 2 objects; no losses"
        from threedmf.io import read

        assert [n.type_name for n in read(out).roots] == ["Box", "Box"]


def test_real_exporters_round_trip_through_import(tmp_path, capsys):
    _needs("threedmf.io.gltf_export")
    _needs("threedmf.io.importers")
    from threedmf.io import read

    src = make_3dmf(tmp_path / "box.3dmf")
    assert run(capsys, "export", src, "-o", tmp_path / "box.glb")[0] == 0
    code, _, err = run(capsys, "import", tmp_path / "box.glb", "-o", tmp_path / "back.3dmf")
    assert code == 0, err
    from threedmf.model.scene import evaluate

    assert sum(len(i.cells) for i in evaluate(read(tmp_path / "back.3dmf")).items) == 12


@pytest.mark.parametrize("fmt", ["obj", "ply", "stl", "gltf"])
def test_real_exporters_in_a_batch(tmp_path, capsys, fmt):
    _needs("threedmf.io.mesh_export" if fmt != "gltf" else "threedmf.io.gltf_export")
    srcs = [make_3dmf(tmp_path / "a.3dmf"), make_3dmf(tmp_path / "b.3dmf", 2)]
    code, out, err = run(capsys, "export", *srcs, "-o", tmp_path / "out", "--format", fmt, "--jobs", "2")
    assert code == 0, err
    assert (tmp_path / "out" / f"a.{fmt}").stat().st_size > 0 and (tmp_path / "out" / f"b.{fmt}").stat().st_size > 0
    assert "a.3dmf -> a." in out and "triangles" in out

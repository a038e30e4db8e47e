"""The README's Python example runs as written (on the bundled sample instead of a game file)."""
from __future__ import annotations

import os
import re
import shutil

from tests.conftest import REPO_ROOT


def test_readme_python_example_runs(tmp_path):
    readme = (REPO_ROOT / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", readme, re.S).group(1)
    shutil.copy(REPO_ROOT / "editor" / "samples" / "sample.3dmf", tmp_path / "Ant.3dmf")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(block, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    import threedmf.io

    out = threedmf.io.read(tmp_path / "out.3dmf")
    again = threedmf.io.read(tmp_path / "out.txt.3dmf")
    assert out == again
    assert out.roots[-1].type_name == "Reference" and out.roots[-1].target is out.roots[-2]


def test_readme_opens_with_the_two_setup_commands():
    readme = (REPO_ROOT / "README.md").read_text()
    first_block = re.search(r"```sh\n(.*?)```", readme, re.S).group(1).strip().splitlines()
    assert [line.split("#")[0].strip() for line in first_block] == ["bash scripts/setup-run.sh", "bash scripts/setup-test.sh"]
    ci = (REPO_ROOT / ".ci" / "run").read_text()
    assert "scripts/setup-test.sh" in ci


def _editing_scene(path) -> None:
    """The scene the README's editing example describes: a display group (attribute set, TriMesh) and a Box."""
    import numpy as np

    import threedmf.io
    from threedmf.model import new
    from threedmf.model.document import Document

    colour = new("AttributeSet", children=[new("DiffuseColor", diffuseColor=(0.2, 0.4, 0.6))])
    mesh = new("TriMesh", triangles=np.array([[0, 1, 2]], np.uint32),
               points=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32))
    doc = Document(roots=[new("DisplayGroup", members=[colour, mesh]), new("Box")])
    threedmf.io.write(doc, path, encoding="text")


def test_readme_editing_example_runs(tmp_path, capsys):
    """The editing example does what its comments say, on the scene it names."""
    import numpy as np

    import threedmf.io

    readme = (REPO_ROOT / "README.md").read_text()
    block = next(b for b in re.findall(r"```python\n(.*?)```", readme, re.S) if "History(doc)" in b)
    _editing_scene(tmp_path / "scene.3dmf")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(block, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    printed = capsys.readouterr().out
    assert "a PointLight cannot be a member of a DisplayGroup" in printed
    assert "a Caps cannot be at the top level" in printed
    out = threedmf.io.read(tmp_path / "scene-edited.3dmf")
    assert [n.type_name for n in out.roots] == ["Box", "DisplayGroup"]
    group = out.roots[1]
    assert [m.type_name for m in group.members] == ["DisplayGroup"]  # the Translate was deleted by "Tidy"
    inner = group.members[0]
    assert [m.type_name for m in inner.members] == ["AttributeSet", "TriMesh"]
    assert inner.members[0].children[0]["diffuseColor"] == (1.0, 0.5, 0.0)
    mesh = inner.members[1]
    assert np.array_equal(mesh["points"][0], [0, 5, 0])
    assert tuple(mesh["bBoxMax"]) == (1.0, 5.0, 0.0)

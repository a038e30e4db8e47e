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

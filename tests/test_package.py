"""The installed package: ``threedmf.__version__``, the PEP 561 markers, and a package list that wheels can trust."""
from __future__ import annotations

import importlib.metadata
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import REPO_ROOT

PACKAGES = ("threedmf", "threedmf.editor", "threedmf.model", "threedmf.io", "threedmf.widgets")


def _folder(package: str) -> Path:
    """Where an installed package's files are, without importing it (widgets would load Qt)."""
    spec = importlib.util.find_spec(package)
    assert spec is not None and spec.submodule_search_locations, f"{package} is not an installed package"
    (folder,) = spec.submodule_search_locations  # a regular package: one folder
    return Path(folder)


def _pyproject() -> dict:
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    return tomllib.loads((REPO_ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_version_is_the_installed_distributions():
    import threedmf

    assert threedmf.__version__ == importlib.metadata.version("threedmf-studio")
    from threedmf import __version__

    assert __version__ == threedmf.__version__
    with pytest.raises(AttributeError):
        threedmf.no_such_attribute  # noqa: B018


def test_the_fallback_version_is_pyprojects():
    import threedmf

    assert threedmf.SOURCE_VERSION == _pyproject()["project"]["version"]


def test_threedmf_is_a_regular_package_and_its_import_is_cheap(tmp_path):
    code = ("import sys, threedmf\n"
            "assert threedmf.__file__ and threedmf.__file__.endswith('__init__.py'), threedmf.__file__\n"
            "heavy = [m for m in ('importlib.metadata', 'numpy', 'PySide6', 'vtk') if m in sys.modules]\n"
            "assert not heavy, heavy\n"
            "print(threedmf.__version__)\n")
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == importlib.metadata.version("threedmf-studio")


def test_from_the_checkout_io_is_still_the_standard_librarys():
    # The checkout's io/ folder is threedmf.io only; running from the checkout must not shadow the stdlib module.
    code = "import threedmf.io, io, sys; io.BytesIO(b'x'); assert io.__name__ == 'io' and hasattr(io, 'TextIOWrapper')"
    result = subprocess.run([sys.executable, "-c", code], cwd=REPO_ROOT, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("package", PACKAGES)
def test_every_package_ships_py_typed(package):
    assert (_folder(package) / "py.typed").is_file(), f"{package} lacks its PEP 561 py.typed marker"


def test_pyproject_lists_every_package_folder():
    """setuptools packages only what ``packages`` lists: a subpackage left out is silently missing from wheels."""
    config = _pyproject()["tool"]["setuptools"]
    listed, mapping = set(config["packages"]), config["package-dir"]
    found = set()
    for package, folder in mapping.items():
        root = REPO_ROOT / folder
        for init in root.rglob("__init__.py"):
            if "__pycache__" in init.parts:
                continue
            rel = init.parent.relative_to(root).parts
            found.add(".".join((package, *rel)))
    assert found == listed, f"folders with __init__.py but not in packages: {sorted(found - listed)}; " \
                            f"listed without a folder: {sorted(listed - found)}"
    assert set(PACKAGES) <= listed
    assert not any(Path(folder).name == "threedmf" for folder in mapping.values()), \
        "a threedmf/ folder in the checkout would shadow a non-editable install when Python runs from the checkout"

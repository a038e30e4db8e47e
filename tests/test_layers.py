"""The layering rules, checked for every module rather than for the package entry points only.

* ``threedmf.model`` and ``threedmf.io`` are pure Python + numpy: no module of theirs imports Qt
  (PySide6, shiboken6, qtpy, pyvistaqt, pytest-qt) or VTK (vtk, vtkmodules, pyvista) - not at import
  time (checked in a fresh interpreter per package, importing every module and then looking at
  ``sys.modules``) and not lazily inside a function either (checked on the source with ``ast``).
* ``threedmf.widgets`` never imports ``threedmf.editor``: the editor ties widgets together, never the
  other way round (checked on the source of every widgets module and at runtime).

The modules are discovered from the installed packages, so a new module is checked without
touching this file.
"""
from __future__ import annotations

import ast
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

GUI_ROOTS = ("PySide6", "shiboken6", "qtpy", "pyvistaqt", "pytestqt", "vtk", "vtkmodules", "pyvista")
PURE_PACKAGES = ("threedmf.model", "threedmf.io")

# Run in a fresh interpreter: imports every module of a package one by one and reports, for each module,
# the forbidden packages (given as dotted roots) that appeared in sys.modules while importing it.
_PROBE = r"""
import importlib, json, pkgutil, sys
package, roots = sys.argv[1], sys.argv[2].split(",")
pkg = importlib.import_module(package)
names = [package] + sorted(m.name for m in pkgutil.walk_packages(pkg.__path__, package + "."))
def loaded():  # a None entry is an import that was blocked, not a loaded module
    present = [m for m, mod in list(sys.modules.items()) if mod is not None]
    return {r for r in roots for m in present if m == r or m.startswith(r + ".")}
report, before = {}, loaded()
for name in names:
    importlib.import_module(name)
    now = loaded()
    if now - before:
        report[name] = sorted(now - before)
    before = now
print(json.dumps({"modules": names, "pulled_in": report, "all": sorted(before)}))
"""


def _probe(package: str, roots: tuple[str, ...], tmp_path: Path) -> dict:
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    # cwd outside the repo: the source folders (io/, model/) must not shadow anything through sys.path[0]
    result = subprocess.run([sys.executable, "-c", _PROBE, package, ",".join(roots)], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=180)
    assert result.returncode == 0, f"importing every module of {package} failed:\n{result.stderr}"
    return json.loads(result.stdout.splitlines()[-1])


def _package_files(package: str) -> list[Path]:
    spec = importlib.util.find_spec(package)
    assert spec is not None and spec.submodule_search_locations, f"{package} is not installed"
    files = sorted(p for folder in spec.submodule_search_locations for p in Path(folder).rglob("*.py"))
    assert files, f"no modules found for {package}"
    return files


def _imports(path: Path, package: str) -> list[tuple[int, str]]:
    """Every module a file of ``package`` imports anywhere (functions included), as absolute dotted names."""
    spec = importlib.util.find_spec(package)
    base = next(Path(f) for f in spec.submodule_search_locations if path.is_relative_to(f))
    here = [*package.split("."), *path.parent.relative_to(base).parts]
    return _imports_in(path.read_text(encoding="utf-8"), ".".join(here), str(path))


def _imports_in(source: str, here: str, filename: str = "<source>") -> list[tuple[int, str]]:
    """The imports of ``source``, a module of package ``here``; relative imports are made absolute."""
    tree = ast.parse(source, filename=filename)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the module's own package
                parts = here.split(".")
                parent = parts[: len(parts) - (node.level - 1)]
                target = ".".join(parent + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.append((node.lineno, target))
            found += [(node.lineno, f"{target}.{alias.name}") for alias in node.names]
    return found


@pytest.mark.parametrize("package", PURE_PACKAGES)
def test_no_module_of_the_pure_packages_loads_qt_or_vtk(package, tmp_path):
    report = _probe(package, GUI_ROOTS, tmp_path)
    assert len(report["modules"]) > 3, report["modules"]  # the walk really found the modules
    assert not report["pulled_in"], f"{package} modules import the GUI stack: {report['pulled_in']}"
    assert report["all"] == []


@pytest.mark.parametrize("package", PURE_PACKAGES)
def test_no_module_of_the_pure_packages_imports_qt_or_vtk_even_lazily(package):
    bad = [f"{path.name}:{line}: {name}" for path in _package_files(package) for line, name in _imports(path, package)
           if name.split(".")[0] in GUI_ROOTS]
    assert not bad, f"{package} imports the GUI stack: {bad}"


def test_pure_packages_import_no_widgets_or_editor():
    allowed = {"threedmf.model": ("threedmf.model",), "threedmf.io": ("threedmf.model", "threedmf.io")}
    bad = []
    for package, ok in allowed.items():
        for path in _package_files(package):
            for line, name in _imports(path, package):
                if name.startswith("threedmf.") and not name.startswith(ok):
                    bad.append(f"{package}: {path.name}:{line}: {name}")
    assert not bad, bad


def test_widgets_sources_never_import_the_editor():
    files = _package_files("threedmf.widgets")
    bad = [f"{path.name}:{line}: {name}" for path in files for line, name in _imports(path, "threedmf.widgets")
           if name == "threedmf.editor" or name.startswith("threedmf.editor.")]
    assert not bad, f"widgets import the editor: {bad}"


def test_the_import_scan_sees_relative_and_lazy_imports():
    """The scanner itself: relative imports one and two levels up and an import inside a function are found."""
    source = "from . import icons\ndef f():\n    from ..editor import session\n    import vtk.util\n"
    names = [name for _, name in _imports_in(source, "threedmf.widgets")]
    assert {"threedmf.widgets.icons", "threedmf.editor.session", "vtk.util"} <= set(names), names
    nested = [name for _, name in _imports_in("from ..values import Ragged\n", "threedmf.model.scene")]
    assert "threedmf.model.values.Ragged" in nested, nested


def test_importing_every_widgets_module_leaves_the_editor_unloaded(tmp_path):
    pytest.importorskip("PySide6.QtWidgets")
    pytest.importorskip("pyvistaqt")
    report = _probe("threedmf.widgets", ("threedmf.editor",), tmp_path)
    assert len(report["modules"]) > 5, report["modules"]
    assert not report["pulled_in"], f"widgets modules load the editor: {report['pulled_in']}"

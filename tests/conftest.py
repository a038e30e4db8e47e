"""Shared test fixtures and markers for 3DMF Studio.

Corpus of real 3DMF files (``../shared/corpus`` beside the repo; ``THREEDMF_CORPUS`` overrides):

* ``corpus_dir`` fixture: the corpus folder as a ``Path``; the test is skipped when it is absent.
* ``corpus_file`` fixture: a test that takes it runs once per corpus file (ids are the file names);
  without a corpus it is collected once and skipped.
* ``@pytest.mark.corpus``: skip a test that reads the corpus some other way when it is absent.
* ``corpus_files()``: the sorted list of corpus files (``[]`` without a corpus). Under
  ``--import-mode=importlib`` import it as ``from tests.conftest import corpus_files`` (``from conftest``
  fails), or take the ``corpus_file_list`` fixture, which also skips when the corpus is absent.

GUI tests: mark them ``@pytest.mark.gui``; they are skipped (with the reason) when there is no
``DISPLAY`` or PySide6 cannot be imported. ``bash scripts/setup-test.sh`` provides a display (Xvfb).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
_NOT_3DMF = {"MANIFEST.tsv", "OBJECT_TYPES.tsv"}


def corpus_root() -> Path:
    """The corpus folder: ``$THREEDMF_CORPUS`` if set, else ``<repo>/../shared/corpus``."""
    env = os.environ.get("THREEDMF_CORPUS")
    return Path(env).expanduser().resolve() if env else REPO_ROOT.parent / "shared" / "corpus"


def _corpus_skip_reason() -> str | None:
    root = corpus_root()
    if root.is_dir():
        return None
    return f"3DMF corpus not found at {root} (set THREEDMF_CORPUS)"


def _is_3dmf(path: Path) -> bool:
    # Extensions vary (.3dmf, .3DMF, .3dm, ...), so exclude the bookkeeping files instead.
    return path.is_file() and path.name not in _NOT_3DMF and not path.name.startswith("README")


def corpus_files(root: Path | None = None) -> list[Path]:
    """All 3DMF files of the corpus, sorted: the top-level ones plus quesa-test-models/.

    Returns ``[]`` when the corpus folder does not exist.
    """
    root = corpus_root() if root is None else root
    if not root.is_dir():
        return []
    files = [p for p in root.iterdir() if _is_3dmf(p)]
    quesa = root / "quesa-test-models"
    if quesa.is_dir():
        files += [p for p in quesa.rglob("*") if _is_3dmf(p)]
    return sorted(files)


@pytest.fixture(scope="session")
def corpus_dir() -> Path:
    reason = _corpus_skip_reason()
    if reason:
        pytest.skip(reason)
    return corpus_root()


@pytest.fixture(scope="session")
def corpus_file_list(corpus_dir: Path) -> list[Path]:
    return corpus_files(corpus_dir)


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "corpus_file" not in metafunc.fixturenames:
        return
    files = corpus_files()
    if files:
        root = corpus_root()
        ids = [p.relative_to(root).as_posix() for p in files]
        metafunc.parametrize("corpus_file", files, ids=ids)
    else:
        reason = _corpus_skip_reason() or f"no 3DMF files in {corpus_root()}"
        metafunc.parametrize("corpus_file", [pytest.param(None, marks=pytest.mark.skip(reason=reason))])


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "gui: needs a display and PySide6 (skipped otherwise)")
    config.addinivalue_line("markers", "corpus: reads the 3DMF corpus (skipped when it is absent)")


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config: pytest.Config) -> None:
    """On a machine without a working Qt, switch pytest-qt off before it configures itself.

    pytest-qt imports the Qt binding in its own ``pytest_configure`` and aborts the whole session when that
    fails, which would stop ``pytest tests/model tests/io`` (pure Python) from running at all. The GUI test
    modules skip themselves with ``pytest.importorskip`` instead.
    """
    plugin = config.pluginmanager.get_plugin("pytest-qt")
    if plugin is None or _qt_import_error() is None:
        return
    config.pluginmanager.unregister(plugin)


def _qt_import_error() -> str | None:
    """Why the Qt modules pytest-qt needs cannot be imported, or None when they can."""
    try:
        import PySide6.QtTest  # noqa: F401
        import PySide6.QtWidgets  # noqa: F401
    except Exception as exc:  # ImportError, or OSError for a missing system library
        return f"{type(exc).__name__}: {exc}"
    return None


def _gui_skip_reason() -> str | None:
    if not os.environ.get("DISPLAY"):
        return "no DISPLAY set (run the suite with: bash scripts/setup-test.sh)"
    error = _qt_import_error()
    return None if error is None else f"PySide6 is not importable: {error}"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    gui_reason: str | None = None
    gui_checked = False
    for item in items:
        if item.get_closest_marker("corpus"):
            reason = _corpus_skip_reason()
            if reason:
                item.add_marker(pytest.mark.skip(reason=reason))
        if item.get_closest_marker("gui"):
            if not gui_checked:
                gui_reason, gui_checked = _gui_skip_reason(), True
            if gui_reason:
                item.add_marker(pytest.mark.skip(reason=gui_reason))


def main_window(tmp_path: Path, ini: Path | None = None, autosave_dir: Path | None = None):
    """A MainWindow on temporary settings and recovery folder (never the user's own)."""
    from PySide6.QtCore import QSettings, QStandardPaths

    QStandardPaths.setTestModeEnabled(True)
    from threedmf.editor.main_window import MainWindow
    from threedmf.editor.settings import Settings

    settings = Settings(QSettings(str(ini or tmp_path / "settings.ini"), QSettings.Format.IniFormat))
    return MainWindow(settings=settings, autosave_dir=autosave_dir or tmp_path / "recovery")


def open_and_wait(qtbot, window, path) -> None:
    """Open ``path`` in ``window`` the way the File menu does, and wait until it is shown."""
    with qtbot.waitSignal(window.file_ops.opened, timeout=20000):
        window.file_ops.open_path(path, ask=False)


# Hypothesis: random exploration on developers' machines; in CI (CI=true) the same examples every run,
# so that a landing is decided by the code, not by the draw. (Run with THREEDMF_FUZZ_SCALE=N locally to
# search harder.)
try:
    from hypothesis import settings as _hypothesis_settings

    _hypothesis_settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
    if os.environ.get("CI"):
        _hypothesis_settings.load_profile("ci")
except ImportError:  # pragma: no cover - hypothesis is a test dependency
    pass

"""3DMF Studio: a library, command line and desktop editor for QuickDraw 3D Metafiles (3DMF).

The work is done by the subpackages, each in its own top-level folder of the source tree:

* :mod:`threedmf.model` (``model/``): catalogue, nodes, documents, commands, scene evaluation - pure Python + numpy;
* :mod:`threedmf.io` (``io/``): reading and writing text and binary 3DMF - imports the model only;
* :mod:`threedmf.widgets` (``widgets/``): Qt and VTK views of a document;
* :mod:`threedmf.editor` (``editor/``): the editor application and the ``3dmf`` command.

``threedmf.__version__`` is the installed distribution's version (``[project] version`` of pyproject.toml). It is
looked up on first use, not on import: every ``import threedmf.model`` runs this file, and importing
``importlib.metadata`` costs tens of milliseconds that a ``3dmf info`` should not pay.

This file lives in ``package/`` because the top-level package needs a folder of its own, and a folder named
``threedmf`` in a checkout would, after a non-editable install, shadow the installed package whenever Python runs
from the checkout (``python -m pytest`` puts the current folder first on ``sys.path``).
"""
from __future__ import annotations

#: The version a copy that is not installed reports (kept equal to pyproject.toml's by tests/test_package.py).
SOURCE_VERSION = "0.1.0"

__version__: str  # provided by __getattr__ below

__all__ = ["__version__"]


def __getattr__(name: str) -> str:
    """``__version__``, read from the installed metadata once (PEP 562 module attribute)."""
    if name != "__version__":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        found = version("threedmf-studio")
    except PackageNotFoundError:  # the files are importable without being installed (e.g. copied onto sys.path)
        found = SOURCE_VERSION
    globals()["__version__"] = found
    return found

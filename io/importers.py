"""Import glTF/GLB, OBJ (+MTL), PLY and STL files as new 3DMF documents.

``import_file(path) -> (Document, LossReport)`` (reached through
:func:`threedmf.io.interop.import_path`).  Each mesh primitive becomes a TriMesh with per-point
AttributeArrays (Normal, SurfaceUV with v in 3DMF's convention, DiffuseColor), materials become
AttributeSets (DiffuseColor, SpecularColor, SpecularControl, TransparencyColor, EmissiveColor) with a
TextureShader (Shader wrap modes + PixmapTexture) for a texture, node hierarchies become DisplayGroups
with Translate/Quaternion/Scale or Matrix transforms, names become NameElements.  The document
validates (its findings are the validator's); what could not be kept is in the report.

Bad input never escapes as anything but :class:`~threedmf.io.interop.InteropError` with one line:
damaged files, impossible counts (refused before allocating), missing buffers.  Missing textures and
unsupported primitive modes are losses, and the import goes on without them.
"""
from __future__ import annotations

import os

import numpy as np

from ..model.document import Document
from .interop import InteropError, LossReport

__all__ = ["import_file", "IMPORTERS"]


def _gltf(path, report):
    from .import_gltf import import_gltf
    return import_gltf(path, report)


def _obj(path, report):
    from .import_obj import import_obj
    return import_obj(path, report)


def _ply(path, report):
    from .import_ply import import_ply
    return import_ply(path, report)


def _stl(path, report):
    from .import_stl import import_stl
    return import_stl(path, report)


IMPORTERS = {"glb": _gltf, "gltf": _gltf, "obj": _obj, "ply": _ply, "stl": _stl}


def import_file(path: str | os.PathLike) -> tuple[Document, LossReport]:
    """The file at ``path`` as a new Document, and the report of what was not carried over."""
    from . import import_build as build

    path = os.fspath(path)
    name = os.path.basename(path)
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    importer = IMPORTERS.get(ext)
    if importer is None:
        raise InteropError(f"cannot import {name!r}: unknown extension (expected one of "
                           f"{', '.join('.' + k for k in IMPORTERS)})")
    if not os.path.isfile(path):
        raise InteropError(f"cannot import {name!r}: no such file")
    report = LossReport(input=path)
    try:
        with np.errstate(all="ignore"):  # NaN (even signalling) and huge values are data: validation reports them
            roots = importer(path, report)
    except InteropError:
        raise
    except MemoryError:
        raise InteropError(f"{name}: too large to import in the memory available") from None
    except OSError as exc:
        raise InteropError(f"cannot read {name}: {exc.strerror or exc}") from None
    except (ValueError, KeyError, IndexError, TypeError, AttributeError, OverflowError, UnicodeError) as exc:
        # the readers check what they know; anything they did not foresee is still one line
        raise InteropError(f"{name}: malformed {ext.upper()} file ({type(exc).__name__}: {exc})"[:400]) from None
    return build.document(roots, report, path), report

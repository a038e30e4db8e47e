"""One entry point for converting 3DMF to and from today's mesh formats, and the loss report they share.

Exporters (glTF/GLB in :mod:`.gltf_export`, OBJ/PLY/STL in :mod:`.mesh_export`) and importers
(:mod:`.importers`) are loaded lazily: a caller that only reads 3DMF never pays for pygltflib or Pillow.
Every exporter takes the scene as the renderer evaluates it and reports, in a :class:`LossReport`, each
3DMF feature it could not carry over, so nothing is lost silently.

Pure Python + numpy; no Qt, no VTK.  Writing the bytes to disk is the caller's job (the CLI uses the
project's safe writer), so an exporter never leaves a partial file behind.
"""
from __future__ import annotations

import os
from collections import Counter
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - typing only
    from threedmf.model.document import Document

__all__ = ["Loss", "LossReport", "ExportResult", "InteropError", "EXPORT_FORMATS", "IMPORT_FORMATS",
           "export_document", "import_path"]

EXPORT_FORMATS = ("glb", "gltf", "obj", "ply", "stl")
IMPORT_FORMATS = ("glb", "gltf", "obj", "ply", "stl")


class InteropError(ValueError):
    """A conversion that cannot be done, in one user-facing line (no traceback is shown for it)."""


@dataclass
class Loss:
    """One 3DMF feature that could not be carried over to (or back from) the other format."""

    feature: str  # short kind: "nurbs-tessellated", "marker-as-point", "style-dropped", ...
    path: str     # 3DMF object path, e.g. "3/m5" ("" for the whole file)
    detail: str   # human text: "NURBPatch tessellated at 10x10 subdivisions"

    def to_dict(self) -> dict:
        return {"feature": self.feature, "path": self.path, "detail": self.detail}


@dataclass
class LossReport:
    """What one conversion produced and what it could not keep; JSON-ready for ``--report``."""

    input: str = ""
    output: str = ""
    status: str = "ok"  # "ok" | "failed"
    counts: dict[str, int] = field(default_factory=dict)
    losses: list[Loss] = field(default_factory=list)
    error: str | None = None

    def add(self, feature: str, path: str, detail: str) -> None:
        """Record one feature not carried over."""
        self.losses.append(Loss(feature, path, detail))

    def summary(self) -> str:
        """One line for a terminal: names, counts, and the losses by kind."""
        src = os.path.basename(self.input) if self.input else "?"
        dst = os.path.basename(self.output) if self.output else "?"
        head = f"{src} -> {dst}"
        if self.status != "ok":
            return f"{head}: failed: {self.error or 'unknown error'}"
        parts = []
        for key in ("objects", "triangles", "textures"):
            if key in self.counts:
                n = self.counts[key]
                word = key if n != 1 else key[:-1]
                parts.append(f"{n:,} {word}")
        for key, n in self.counts.items():
            if key not in ("objects", "triangles", "textures"):
                parts.append(f"{n:,} {key}")
        text = f"{head}: {', '.join(parts) if parts else 'nothing converted'}"
        if self.losses:
            kinds = Counter(loss.feature for loss in self.losses)
            listing = ", ".join(f"{n} {k}" for k, n in kinds.most_common())
            n = len(self.losses)
            text += f"; {n} loss{'es' if n != 1 else ''} ({listing})"
        else:
            text += "; no losses"
        return text

    def to_dict(self) -> dict:
        return {"input": self.input, "output": self.output, "status": self.status,
                "counts": dict(self.counts), "losses": [loss.to_dict() for loss in self.losses],
                "error": self.error}


@dataclass
class ExportResult:
    """The bytes of every output file (the first key is the main output) and the loss report."""

    files: dict[str, bytes]
    report: LossReport

    @property
    def main_name(self) -> str:
        return next(iter(self.files))


def export_document(doc: "Document", fmt: str, name: str) -> ExportResult:
    """Convert ``doc`` to ``fmt`` (one of :data:`EXPORT_FORMATS`); ``name`` is the output base name
    without extension (it names the main file and the files beside it: ``name.bin``, ``name_tex0.png``)."""
    fmt = fmt.lower().lstrip(".")
    if fmt in ("glb", "gltf"):
        from .gltf_export import export_gltf
        return export_gltf(doc, name, binary=(fmt == "glb"))
    if fmt in ("obj", "ply", "stl"):
        from . import mesh_export
        return mesh_export.export_mesh(doc, fmt, name)
    raise InteropError(f"unknown export format {fmt!r} (expected one of {', '.join(EXPORT_FORMATS)})")


def import_path(path: str | os.PathLike) -> "tuple[Document, LossReport]":
    """Read a glTF/GLB, OBJ, PLY or STL file into a new 3DMF Document, with a report of what was not kept."""
    ext = os.path.splitext(os.fspath(path))[1].lower().lstrip(".")
    if ext not in IMPORT_FORMATS:
        raise InteropError(f"cannot import {os.path.basename(os.fspath(path))!r}: unknown extension "
                           f"(expected one of {', '.join('.' + f for f in IMPORT_FORMATS)})")
    from .importers import import_file
    return import_file(path)

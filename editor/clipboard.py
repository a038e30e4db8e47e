"""Copy and paste as 3DMF text, so objects travel between windows, programs and text editors.

Copy puts the selected objects, cloned into a document of their own, on the
system clipboard as a complete text 3DMF file.  A reference whose target is
not part of the copy would dangle in that file; the text writer writes such a
target in full at its first reference ("first use inline"), so the copy
carries its own copy of the shared object and pastes as a self-contained
tree.  Paste parses the clipboard text with the ordinary reader.
"""
from __future__ import annotations

from collections.abc import Iterable

from PySide6.QtGui import QGuiApplication
from threedmf.io import ThreeDMFError, read_bytes, write_bytes
from threedmf.model.commands import clone
from threedmf.model.document import Document, Path
from threedmf.model.node import Ref
from threedmf.model.paths import order_key, outermost

MIME_TYPE = "text/plain"


class NotThreeDMF(ValueError):
    """The clipboard holds something that is not 3DMF text; the message says what a user should know."""


def top_most(paths: Iterable[Path]) -> list[Path]:
    """The paths without those inside another selected path (copying a group copies its members already)."""
    return outermost(paths)


path_key = order_key  # document order ("m10" after "m9"), as everywhere: model.paths


def nodes_to_text(doc: Document, paths: Iterable[Path]) -> str:
    """The objects at ``paths`` (outermost only, in document order) as a text 3DMF file."""
    nodes = [clone(doc.node_at(p)) for p in top_most(paths)]
    copy = Document(version=doc.version, roots=nodes)
    return write_bytes(copy, "text").decode("latin-1")


def text_to_nodes(text: str) -> list:
    """Top-level objects of 3DMF text; :class:`NotThreeDMF` with a readable reason otherwise."""
    if not text.strip():
        raise NotThreeDMF("The clipboard is empty.")
    try:
        doc = read_bytes(text.encode("latin-1", errors="replace"), "clipboard")
    except ThreeDMFError as exc:
        where = str(exc.location)
        raise NotThreeDMF(f"The clipboard does not hold 3DMF text ({where + ': ' if where else ''}{exc.message}).") from None
    if not doc.roots:
        raise NotThreeDMF("The clipboard holds a 3DMF header but no objects.")
    for node in doc.nodes():
        _forget_source(node)
    return doc.roots


def _forget_source(node) -> None:
    """Drop what only made sense in the clipboard text: its offsets, TOC entries and reference IDs."""
    node.loc = None
    if not isinstance(node, Ref):
        node.in_toc = False
        node.ref_id = None


class Clipboard:
    """The system clipboard, as 3DMF text (a thin layer so tests and scripts can use it directly)."""

    def __init__(self, clipboard=None):
        self._clipboard = clipboard if clipboard is not None else QGuiApplication.clipboard()

    def copy(self, doc: Document, paths: Iterable[Path]) -> str:
        text = nodes_to_text(doc, paths)
        self._clipboard.setText(text)
        return text

    def text(self) -> str:
        return self._clipboard.text()

    def nodes(self) -> list:
        return text_to_nodes(self.text())

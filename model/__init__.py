"""The 3DMF object model: catalogue, nodes, documents. Pure Python + numpy."""
from __future__ import annotations

from .catalogue import Field, Layout, ObjectType, code_to_tag, fourcc
from .catalogue_data import CATALOGUE
from .compare import first_difference, nodes_equal, values_equal
from .document import Document, TocInfo
from .findings import ERROR, INFO, WARNING, Finding, Location, ThreeDMFError
from .node import Node, Ref, UnknownNode, new
from .values import Ragged

__all__ = [
    "CATALOGUE", "Document", "ERROR", "Field", "Finding", "INFO", "Layout", "Location", "Node", "ObjectType", "Ragged",
    "Ref", "ThreeDMFError", "TocInfo", "UnknownNode", "WARNING", "code_to_tag", "first_difference", "fourcc", "new",
    "nodes_equal", "values_equal",
]

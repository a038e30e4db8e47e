"""Reading and writing 3DMF files (text and binary, both byte orders).

    doc = threedmf.io.read("Ant.3dmf")        # Document, with doc.findings
    threedmf.io.write(doc, "Ant.txt.3dmf", encoding="text")
    threedmf.io.safe_write.safe_write("notes.txt", b"...")  # every other output: checked, atomic, symlinks kept

Pure Python + numpy: importing this never loads Qt or VTK.
"""
from __future__ import annotations

from threedmf.model.findings import Finding, ThreeDMFError

from .errors import WriteError
from .files import ReadCancelled, read, read_bytes, write, write_bytes, encode, detect_encoding
from . import safe_write  # the module (its function: threedmf.io.safe_write.safe_write), so patching and imports stay plain
from .safe_write import HardLinked, OutputRefused, check_output
from . import resource_fork  # installs the resource-fork reader the model's skeleton check uses

__all__ = ["WriteError", "ReadCancelled", "read", "read_bytes", "write", "write_bytes", "encode", "detect_encoding", "ThreeDMFError", "Finding",
           "safe_write", "check_output", "OutputRefused", "HardLinked"]

"""Errors the writers raise (readers raise only :class:`threedmf.model.findings.ThreeDMFError`)."""
from __future__ import annotations


class WriteError(ValueError):
    """The document holds something that cannot be written; the message names the object's path.

    Raised by ``threedmf.io.write``, ``write_bytes`` and ``encode`` before anything reaches the
    file (a write is atomic), e.g. an edited array whose length disagrees with its count, or an
    index wider than the binary field its count implies.  A document as read never raises it.
    """

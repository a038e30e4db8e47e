"""Diagnostics produced while reading, validating or writing a document.

Recoverable problems become :class:`Finding` objects so a user sees every one
of them; only input that cannot be turned into a document at all raises the
single :class:`ThreeDMFError`, which carries the same kind of location.
"""
from __future__ import annotations

from dataclasses import dataclass

ERROR = "error"
WARNING = "warning"
INFO = "info"


@dataclass(frozen=True)
class Location:
    """Where in the source a problem is: line/column for text, byte offset for binary."""

    offset: int | None = None
    line: int | None = None
    column: int | None = None

    def __str__(self) -> str:
        if self.line is not None:
            return f"{self.line}:{self.column or 1}"
        if self.offset is not None:
            return f"@{self.offset}"
        return ""


@dataclass(frozen=True)
class Finding:
    severity: str
    message: str
    path: str = ""
    location: Location = Location()

    @property
    def line(self) -> int | None:
        return self.location.line

    @property
    def column(self) -> int | None:
        return self.location.column

    @property
    def offset(self) -> int | None:
        return self.location.offset

    def format(self, filename: str = "") -> str:
        """``FILE:LINE:COL: severity: message`` (text) or ``FILE:@OFFSET: ...`` (binary)."""
        where = str(self.location)
        prefix = ":".join(p for p in (filename, where) if p)
        path = f" [{self.path}]" if self.path else ""
        return f"{prefix}: {self.severity}: {self.message}{path}" if prefix else f"{self.severity}: {self.message}{path}"

    def __str__(self) -> str:
        return self.format()


class ThreeDMFError(Exception):
    """The one exception a reader raises: the input cannot be read as 3DMF at all."""

    def __init__(self, message: str, location: Location | None = None, path: str = ""):
        self.message = message
        self.location = location or Location()
        self.path = path
        where = str(self.location)
        super().__init__(f"{where}: {message}" if where else message)

    def as_finding(self) -> Finding:
        return Finding(ERROR, self.message, self.path, self.location)

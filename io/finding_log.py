"""The findings of one read, bounded: at most ``PER_KIND`` of each kind, then one summary.

A damaged file can hold a million stray ``)`` or 125,000 objects of an unknown type; a finding
each would cost more memory than the document (about 400 bytes apiece, and a line/column lookup
in text) and bury the first, useful ones.  Findings of one kind are those whose messages differ
only in numbers and quoted names; past the limit they are counted, and the read ends with one
finding per kind saying how many more there were, located where the first unlisted one was.
"""
from __future__ import annotations

import re
from typing import Callable

from threedmf.model.findings import Finding, Location

PER_KIND = 100
_VARIABLE_RE = re.compile(r"'[^']*'|\"[^\"]*\"|\d+")


class FindingLog:
    """Collects findings for a reader; ``note`` decides what is listed."""

    __slots__ = ("findings", "_listed", "_dropped")

    def __init__(self) -> None:
        self.findings: list[Finding] = []
        self._listed: dict[tuple[str, str], int] = {}
        self._dropped: dict[tuple[str, str], list] = {}  # kind -> [count, first message, its location]

    def note(self, severity: str, message: str, path: str, locate: Callable[[], Location]) -> None:
        """Record a finding (``locate`` is called only when its location is needed)."""
        kind = (severity, _VARIABLE_RE.sub("#", message))
        listed = self._listed.get(kind, 0)
        if listed < PER_KIND:
            self._listed[kind] = listed + 1
            self.findings.append(Finding(severity, message, path, locate()))
            return
        dropped = self._dropped.get(kind)
        if dropped is None:
            self._dropped[kind] = [1, message, locate()]
        else:
            dropped[0] += 1

    def finish(self) -> list[Finding]:
        """The listed findings plus one summary per kind that went past the limit."""
        for (severity, _), (count, message, location) in self._dropped.items():
            self.findings.append(Finding(severity, f"{count} more finding(s) like the {PER_KIND} above are not listed "
                                                   f"(the first: {message})", "", location))
        self._dropped.clear()
        return self.findings

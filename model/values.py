"""Value containers for fields that are not plain scalars or rectangular arrays."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(eq=False)
class Ragged:
    """Count-prefixed variable-length records kept as flat numpy arrays.

    ``counts`` holds each record's count as stored (negative for Mesh hole
    contours), ``values`` all elements back to back, ``heads`` any per-record
    fields that precede the count (MeshCorners' vertexIndex).  Flat arrays keep
    a 2M-face mesh at three arrays instead of two million Python lists.
    """

    counts: np.ndarray
    values: np.ndarray
    heads: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def empty(cls, spec) -> "Ragged":
        from .primitives import PRIMITIVES

        prim = PRIMITIVES[spec.element]
        shape = (0,) if prim.components == 1 else (0, prim.components)
        return cls(np.zeros(0, np.int64), np.zeros(shape, np.dtype(prim.scalar)), {h: np.zeros(0, np.uint32) for h in spec.heads})

    @classmethod
    def from_lists(cls, records: list, heads: dict[str, list] | None = None, signs: list[int] | None = None) -> "Ragged":
        """Build from a list of element lists (convenient for tests and small edits)."""
        counts = np.array([len(r) * (signs[i] if signs else 1) for i, r in enumerate(records)], np.int64)
        flat = [v for r in records for v in r]
        values = np.array(flat) if flat else np.zeros(0)
        return cls(counts, values, {k: np.asarray(v, np.uint32) for k, v in (heads or {}).items()})

    def __len__(self) -> int:
        return len(self.counts)

    @property
    def lengths(self) -> np.ndarray:
        return np.abs(np.asarray(self.counts, np.int64))

    @property
    def offsets(self) -> np.ndarray:
        """Start of each record in ``values`` (length n + 1)."""
        out = np.zeros(len(self.counts) + 1, np.int64)
        np.cumsum(self.lengths, out=out[1:])
        return out

    def record(self, i: int) -> np.ndarray:
        off = self.offsets
        return self.values[off[i]:off[i + 1]]

    def records(self) -> list[np.ndarray]:
        off = self.offsets
        return [self.values[off[i]:off[i + 1]] for i in range(len(self.counts))]

    def __repr__(self) -> str:
        return f"Ragged({len(self.counts)} records, {len(self.values)} values)"

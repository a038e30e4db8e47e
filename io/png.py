"""A small PNG encoder for exported textures (8-bit RGB or RGBA, top row first), numpy + zlib only.

Exporters need PNG bytes that are the same on every run and machine (a batch conversion of an archive
can then be compared file by file), without pulling an imaging library into the pure-Python ``io``
layer's hot path.  Rows are written with the Up filter, which suits the flat colour areas of game
textures; zlib does the rest.
"""
from __future__ import annotations

import struct
import zlib

import numpy as np

__all__ = ["encode_png"]

_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def encode_png(pixels: np.ndarray, level: int = 6) -> bytes:
    """PNG bytes of ``pixels``: (height, width, 3) RGB or (height, width, 4) RGBA uint8, top row first."""
    px = np.ascontiguousarray(pixels, np.uint8)
    if px.ndim != 3 or px.shape[2] not in (3, 4) or px.shape[0] == 0 or px.shape[1] == 0:
        raise ValueError(f"a PNG image must be height x width x 3 or 4 bytes, not {px.shape}")
    height, width, channels = px.shape
    rows = px.reshape(height, width * channels)
    up = rows.copy()
    up[1:] -= rows[:-1]  # filter 2 (Up): each byte minus the byte above it, modulo 256
    filtered = np.empty((height, width * channels + 1), np.uint8)
    filtered[:, 0] = 2
    filtered[0, 0] = 0  # the first row has nothing above it: filter None
    filtered[:, 1:] = up
    filtered[0, 1:] = rows[0]
    color_type = 6 if channels == 4 else 2
    header = struct.pack(">IIBBBBB", width, height, 8, color_type, 0, 0, 0)
    return (_SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", zlib.compress(filtered.tobytes(), level))
            + _chunk(b"IEND", b""))

"""Texture and marker images decoded to RGBA uint8 arrays (top row first), vectorised.

Pixel types are QuickDraw 3D 1.5+'s (format digest §4.16): RGB32 (xRGB), ARGB32,
RGB16 (x1-5-5-5), ARGB16 (1-5-5-5), RGB16_565 and RGB24, each in the byte
order the object states, with rows ``rowBytes`` apart.
"""
from __future__ import annotations

import numpy as np

from ..catalogue_data import CATALOGUE
from ..node import Node

#: Types whose image :func:`decode_image` reads: an ``image`` of ``rowBytes`` rows in a stated ``pixelType``
#: (PixmapTexture, MipmapTexture, PixmapMarker).
PIXMAP_TYPES: tuple[str, ...] = tuple(
    t.name for t in CATALOGUE if {"image", "pixelType", "width", "height", "rowBytes"} <= t.all_fields.keys())
#: Texture types with a layout (CompressedPixmapTexture has none: it is kept verbatim, never decoded or replaced).
TEXTURE_TYPES: tuple[str, ...] = tuple(t.name for t in CATALOGUE if t.category == "texture" and t.layouts)

BYTES_PER_PIXEL = {0: 4, 1: 4, 2: 2, 3: 2, 4: 2, 5: 3}


class PixelError(ValueError):
    pass


def decode_image(node: Node) -> np.ndarray:
    """(height, width, 4) uint8 RGBA of a PixmapTexture, MipmapTexture or PixmapMarker."""
    f = node.fields
    width, height, row_bytes = int(f["width"]), int(f["height"]), int(f["rowBytes"])
    kind = int(f["pixelType"])
    bpp = BYTES_PER_PIXEL.get(kind)
    if bpp is None:
        raise PixelError(f"unknown pixel type {kind}")
    if f.get("useMipmapping"):
        raise PixelError("mipmapped textures are not decoded")
    data = np.asarray(f["image"], np.uint8)
    if row_bytes < width * bpp or len(data) < row_bytes * height or width == 0 or height == 0:
        raise PixelError(f"image of {len(data)} bytes does not hold {width}x{height} pixels of {bpp} bytes (rowBytes {row_bytes})")
    rows = data[:row_bytes * height].reshape(height, row_bytes)[:, :width * bpp]
    little = int(f.get("byteOrder", 0)) == 1
    out = np.empty((height, width, 4), np.uint8)
    if bpp == 4:
        px = rows.reshape(height, width, 4)
        if little:
            px = px[..., ::-1]  # stored B G R A/x -> A/x R G B
        out[..., 0:3] = px[..., 1:4]
        out[..., 3] = px[..., 0] if kind == 1 else 255
    elif bpp == 3:
        px = rows.reshape(height, width, 3)
        out[..., 0:3] = px[..., ::-1] if little else px
        out[..., 3] = 255
    else:
        words = rows.reshape(height, width, 2).astype(np.uint16)
        v = (words[..., 1] << 8 | words[..., 0]) if little else (words[..., 0] << 8 | words[..., 1])
        if kind == 4:  # 5-6-5
            r, g, b = (v >> 11) & 31, (v >> 5) & 63, v & 31
            out[..., 0], out[..., 1], out[..., 2] = _expand(r, 5), _expand(g, 6), _expand(b, 5)
            out[..., 3] = 255
        else:  # x/a 1-5-5-5
            r, g, b = (v >> 10) & 31, (v >> 5) & 31, v & 31
            out[..., 0], out[..., 1], out[..., 2] = _expand(r, 5), _expand(g, 5), _expand(b, 5)
            out[..., 3] = np.where((v >> 15) & 1, 255, 0) if kind == 3 else 255
    return out


def _expand(channel: np.ndarray, bits: int) -> np.ndarray:
    top = (1 << bits) - 1
    return ((channel.astype(np.uint32) * 255 + top // 2) // top).astype(np.uint8)


def decode_bitmap(node: Node, color: tuple[float, float, float]) -> np.ndarray:
    """(height, width, 4) RGBA of a Marker's 1-bit image: set bits in ``color``, the rest transparent."""
    f = node.fields
    width, height, row_bytes = int(f["width"]), int(f["height"]), int(f["rowBytes"])
    data = np.asarray(f["image"], np.uint8)
    if width == 0 or height == 0 or row_bytes * 8 < width or len(data) < row_bytes * height:
        raise PixelError(f"bitmap of {len(data)} bytes does not hold {width}x{height} bits (rowBytes {row_bytes})")
    rows = data[:row_bytes * height].reshape(height, row_bytes)
    little = int(f.get("bitOrder", 0)) == 1  # LittleEndian: the least significant bit is the leftmost pixel
    bits = np.unpackbits(rows, axis=1, bitorder="little" if little else "big")[:, :width].astype(bool)
    out = np.zeros((height, width, 4), np.uint8)
    out[bits, :3] = np.clip(np.asarray(color) * 255, 0, 255).astype(np.uint8)
    out[bits, 3] = 255
    return out


def encode_image(rgba: np.ndarray) -> dict:
    """Fields of a big-endian ARGB32 (or RGB32 when fully opaque) pixmap holding ``rgba`` (top row first).

    The inverse of :func:`decode_image` for textures replaced from a PNG or JPEG:
    32-bit pixels are what every 3DMF reader decodes, whatever the original type.
    """
    rgba = np.asarray(rgba, np.uint8)
    if rgba.ndim != 3 or rgba.shape[2] not in (3, 4) or rgba.shape[0] == 0 or rgba.shape[1] == 0:
        raise PixelError(f"an image must be height x width x 3 or 4 bytes, not {rgba.shape}")
    height, width = rgba.shape[:2]
    opaque = rgba.shape[2] == 3 or bool((rgba[..., 3] == 255).all())
    px = np.empty((height, width, 4), np.uint8)
    px[..., 0] = 255 if rgba.shape[2] == 3 else rgba[..., 3]
    px[..., 1:4] = rgba[..., :3]
    return {"width": width, "height": height, "rowBytes": width * 4, "pixelSize": 32,
            "pixelType": 0 if opaque else 1, "bitOrder": 0, "byteOrder": 0, "image": px.reshape(-1)}

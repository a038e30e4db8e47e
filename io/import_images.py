"""Texture images for importers: PNG/JPEG (anything Pillow reads) to RGBA arrays, top row first.

A texture that is missing or unreadable is a loss, never a failed import: the mesh comes in without it.
"""
from __future__ import annotations

import io
import os
import warnings

import numpy as np

from .interop import LossReport

#: Largest texture accepted (pixels): a decompression bomb is refused before decoding.
MAX_PIXELS = 64 * 1024 * 1024


def decode_image_bytes(data: bytes, report: LossReport, what: str) -> np.ndarray | None:
    """(h, w, 3 or 4) uint8 of an encoded image, or None with a loss recorded."""
    from PIL import Image

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data)) as im:
                if im.width * im.height > MAX_PIXELS or im.width == 0 or im.height == 0:
                    report.add("texture-skipped", "", f"{what}: {im.width}x{im.height} pixels is too large")
                    return None
                has_alpha = im.mode in ("RGBA", "LA", "PA") or (im.mode == "P" and "transparency" in im.info)
                rgb = im.convert("RGBA" if has_alpha else "RGB")
                return np.asarray(rgb, np.uint8).copy()
    except Exception as exc:  # Pillow raises many kinds for damaged images; each is one loss
        report.add("texture-skipped", "", f"{what}: not a readable image ({type(exc).__name__}: {exc})"[:300])
        return None


def load_image_file(path: str, report: LossReport, what: str) -> np.ndarray | None:
    """The image at ``path``; a missing file is a loss ("texture-missing") and None."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError:
        report.add("texture-missing", "", f"{what}: {os.path.basename(path)} not found; imported without it")
        return None
    return decode_image_bytes(data, report, what)

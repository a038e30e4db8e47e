"""Texture edits in the game ports' native pixel formats, as undoable commands (pure numpy, no Qt).

The Pangea ports (Pomme's loader) read PixmapTexture/MipmapTexture images only
in RGB16, ARGB16, RGB32 and ARGB32; the port maintainer switched pixel types
by hand to give a texture an alpha bit.  Everything here works on the decoded
RGBA image (:func:`~threedmf.model.scene.pixels.decode_image`) and writes it
back re-encoded, so every edit is one :class:`SetFields` of the image fields
(undo restores the exact old bytes) and the writer needs nothing special.

Decisions, stated once:

* **Byte order is kept.**  A little-endian texture stays little-endian; the
  workbench changes only what the user asked for (the target converter,
  ``model.target_convert``, normalises to big-endian for the game).
* **rowBytes is recomputed** as ``width * bytes per pixel`` (no row padding),
  and ``pixelSize`` (PixmapTexture only) follows the type: 16 or 32.
* **Quantisation** to 5 bits rounds to nearest (``(c*31 + 127) // 255``), the
  inverse of the decoder's expansion, so 16-bit colours survive any number of
  switches exactly; a 1-bit alpha is set where alpha >= 128.  RGB types store
  an opaque pad (0xFF byte / set top bit) so a later switch to an alpha type
  keeps the texture opaque.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .commands import Change, Command, CommandError, Insert, SetFields, _target
from .document import Document, Path
from .node import Node, new
from .paths import parse_path
from .primitives import ENUM_NAMES, ENUMS
from .scene.pixels import TEXTURE_TYPES, PixelError, decode_image

#: The pixel types Pomme's loader reads, in the order the workbench offers them.
PIXEL_TYPES: tuple[str, ...] = ("RGB16", "ARGB16", "RGB32", "ARGB32")
PIXEL_CODES: dict[str, int] = {name: ENUMS["PixelType"][name] for name in PIXEL_TYPES}
_ALPHA_TWIN = {"RGB16": "ARGB16", "ARGB16": "ARGB16", "RGB32": "ARGB32", "ARGB32": "ARGB32"}
BOUNDARIES: dict[str, int] = {"Wrap": 0, "Clamp": 1, "Mirror": 2}


def _code(type_name: str) -> int:
    if type_name not in PIXEL_CODES:
        raise CommandError(f"pixel type {type_name!r} is not one of {', '.join(PIXEL_TYPES)}")
    return PIXEL_CODES[type_name]


def pixel_type_name(node: Node) -> str:
    """The texture's pixel type by name ("RGB24" etc. for types the workbench does not write)."""
    return ENUM_NAMES["PixelType"].get(int(node.fields.get("pixelType", -1)), "?")


def has_alpha(type_name: str) -> bool:
    return type_name.startswith("A")


# -- encoding -------------------------------------------------------------------------------------
def encode_pixels(rgba: np.ndarray, type_name: str, byte_order: int = 0) -> dict[str, Any]:
    """Image fields (width, height, rowBytes, pixelSize, pixelType, byteOrder, image) of ``rgba`` in ``type_name``.

    ``rgba`` is (height, width, 3 or 4) uint8, top row first; ``byte_order`` 0 big, 1 little endian.
    """
    rgba = np.asarray(rgba, np.uint8)
    if rgba.ndim != 3 or rgba.shape[2] not in (3, 4) or 0 in rgba.shape[:2]:
        raise PixelError(f"an image must be height x width x 3 or 4 bytes, not {rgba.shape}")
    if rgba.shape[2] == 3:
        rgba = np.concatenate([rgba, np.full(rgba.shape[:2] + (1,), 255, np.uint8)], axis=2)
    kind = _code(type_name)
    height, width = rgba.shape[:2]
    little = int(byte_order) == 1
    if type_name.endswith("32"):
        px = np.empty((height, width, 4), np.uint8)
        px[..., 0] = rgba[..., 3] if has_alpha(type_name) else 255
        px[..., 1:4] = rgba[..., :3]
        if little:
            px = px[..., ::-1]
        bpp = 4
    else:
        c = (rgba[..., :3].astype(np.uint32) * 31 + 127) // 255
        top = (rgba[..., 3] >= 128) if has_alpha(type_name) else np.ones((height, width), bool)
        v = (top.astype(np.uint32) << 15) | (c[..., 0] << 10) | (c[..., 1] << 5) | c[..., 2]
        hi, lo = (v >> 8).astype(np.uint8), (v & 0xFF).astype(np.uint8)
        px = np.stack([lo, hi] if little else [hi, lo], axis=-1)
        bpp = 2
    return {"width": width, "height": height, "rowBytes": width * bpp, "pixelSize": 8 * bpp, "pixelType": kind,
            "byteOrder": int(byte_order), "image": np.ascontiguousarray(px).reshape(-1)}


def decode_fields(fields: dict[str, Any]) -> np.ndarray:
    """RGBA of image fields (as :func:`encode_pixels` returns them), through the model's one decoder."""
    return decode_image(Node("PixmapTexture", dict(fields)))


def quantise(rgba: np.ndarray, type_name: str) -> np.ndarray:
    """What ``rgba`` looks like once stored as ``type_name`` (the import preview)."""
    return decode_fields(encode_pixels(rgba, type_name))


def quantise_import(rgba: np.ndarray, type_name: str, byte_order: int = 0) -> tuple[np.ndarray, dict[str, Any]]:
    """(preview RGBA, encoded fields) of an imported PNG/JPEG image in ``type_name``; the preview is decoded from the fields."""
    fields = encode_pixels(rgba, type_name, byte_order)
    return decode_fields(fields), fields


# -- commands ---------------------------------------------------------------------------------------
class TextureFields(SetFields):
    """Set a texture's image fields: refuses non-textures and mipmap chains, fits the fields to the texture type."""

    def __init__(self, path: Path | str, fields: dict[str, Any], text: str, control: str | None = None):
        super().__init__(path, fields, control=control, text=text)

    def do(self, doc: Document) -> Change:
        node = _target(doc.node_at(self.path))
        if node.type_name not in TEXTURE_TYPES:
            raise CommandError(f"a {node.type_name} is not a texture")
        if node.fields.get("useMipmapping"):
            raise CommandError("a mipmapped texture (a chain of images) is not edited here")
        new_fields = dict(self.new)
        if node.type_name == "MipmapTexture":
            new_fields.pop("pixelSize", None)
            new_fields.setdefault("offset", 0)
        self.new = new_fields
        return super().do(doc)


def texture_node(doc: Document, path: Path | str) -> Node:
    """The texture at ``path`` (through a reference), refused with a reason when it is not an editable texture."""
    try:
        node = _target(doc.node_at(parse_path(path)))
    except (KeyError, IndexError, ValueError):
        raise CommandError(f"nothing at {path}") from None
    if node.type_name not in TEXTURE_TYPES:
        raise CommandError(f"a {node.type_name} is not a texture")
    return node


def texture_rgba(doc: Document, path: Path | str) -> np.ndarray:
    """The texture's decoded RGBA image (what Export PNG writes)."""
    try:
        return decode_image(texture_node(doc, path))
    except PixelError as exc:
        raise CommandError(str(exc)) from None


def _byte_order(node: Node) -> int:
    return int(node.fields.get("byteOrder", 0) or 0)


def _writable_type(node: Node) -> str:
    """The node's type when the workbench writes it, else the nearest one (RGB24 -> RGB32, RGB16_565 -> RGB16)."""
    name = pixel_type_name(node)
    return {"RGB24": "RGB32", "RGB16_565": "RGB16"}.get(name, name) if name not in PIXEL_TYPES else name


def set_pixel_type(doc: Document, path: Path | str, type_name: str) -> TextureFields:
    """Re-encode the texture in ``type_name`` keeping its image (quantised when narrower) and byte order."""
    node = texture_node(doc, path)
    return TextureFields(path, encode_pixels(texture_rgba(doc, path), type_name, _byte_order(node)),
                         text=f"Pixel type {type_name}")


def set_image(doc: Document, path: Path | str, rgba: np.ndarray, type_name: str | None = None,
              text: str = "Edit texture", control: str | None = None) -> TextureFields:
    """Replace the image with ``rgba`` in ``type_name`` (default: the texture's own type), keeping the byte order."""
    node = texture_node(doc, path)
    return TextureFields(path, encode_pixels(rgba, type_name or _writable_type(node), _byte_order(node)),
                         text=text, control=control)


def import_image(doc: Document, path: Path | str, rgba: np.ndarray, type_name: str) -> TextureFields:
    """Import a PNG/JPEG image quantised to ``type_name``: exactly the fields :func:`quantise_import` previewed."""
    node = texture_node(doc, path)
    _, fields = quantise_import(rgba, type_name, _byte_order(node))
    return TextureFields(path, fields, text=f"Import image as {type_name}")


def threshold_alpha(doc: Document, path: Path | str, level: int = 128, *, source: str = "alpha",
                    to: str = "ARGB16") -> TextureFields:
    """A 1-bit alpha: opaque where ``source`` ("alpha" or "luminance") >= ``level`` (0..256), stored as ``to``."""
    if not has_alpha(to):
        raise CommandError(f"{to} has no alpha")
    rgba = texture_rgba(doc, path).copy()
    if source == "alpha":
        value = rgba[..., 3].astype(np.int32)
    elif source == "luminance":
        value = (rgba[..., :3].astype(np.int32) * np.array([299, 587, 114])).sum(-1) // 1000
    else:
        raise CommandError(f"threshold source {source!r} is not alpha or luminance")
    rgba[..., 3] = np.where(value >= int(level), 255, 0).astype(np.uint8)
    return set_image(doc, path, rgba, to, text=f"Threshold alpha at {level}")


def set_alpha_mask(doc: Document, path: Path | str, mask: np.ndarray, opaque: bool, *,
                   control: str | None = None, text: str | None = None) -> TextureFields:
    """Set (``opaque``) or clear the alpha where ``mask`` (height x width bool) is true.

    An RGB texture becomes its alpha twin (RGB16 -> ARGB16, RGB32 -> ARGB32) so the alpha is stored.
    Commands with the same ``control`` merge (one undo step per paint drag).
    """
    node = texture_node(doc, path)
    rgba = texture_rgba(doc, path).copy()
    mask = np.asarray(mask, bool)
    if mask.shape != rgba.shape[:2]:
        raise CommandError(f"mask of shape {mask.shape} does not fit a {rgba.shape[1]}x{rgba.shape[0]} texture")
    rgba[mask, 3] = 255 if opaque else 0
    return set_image(doc, path, rgba, _ALPHA_TWIN[_writable_type(node)], control=control,
                     text=text or ("Paint alpha" if opaque else "Erase alpha"))


def rect_mask(shape: tuple[int, int], x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
    """Bool (height, width) mask of the pixels in columns x0..x1 and rows y0..y1 (inclusive, clipped)."""
    h, w = shape
    ys, xs = np.arange(h)[:, None], np.arange(w)[None, :]
    return (xs >= min(x0, x1)) & (xs <= max(x0, x1)) & (ys >= min(y0, y1)) & (ys <= max(y0, y1))


def brush_mask(shape: tuple[int, int], x: float, y: float, radius: float = 0.5) -> np.ndarray:
    """Bool mask of the pixels whose centres lie within ``radius`` of (x, y) in pixel units; radius 0.5 is one pixel."""
    h, w = shape
    ys, xs = np.arange(h)[:, None] + 0.5, np.arange(w)[None, :] + 0.5
    hit = (xs - (np.floor(x) + 0.5)) ** 2 + (ys - (np.floor(y) + 0.5)) ** 2 <= max(radius, 0.5) ** 2
    return hit


# -- UV boundaries ----------------------------------------------------------------------------------
def texture_shader_path(doc: Document, path: Path | str) -> Path:
    """The TextureShader owning a texture at ``path`` (or ``path`` itself when it names a TextureShader)."""
    path = parse_path(path)
    node = _target(doc.node_at(path))
    if node.type_name == "TextureShader":
        return path
    if len(path) > 1:
        parent = _target(doc.node_at(path[:-1]))
        if parent.type_name == "TextureShader":
            return path[:-1]
    raise CommandError("the texture is not inside a TextureShader; there is no shader to clamp")


def boundaries(doc: Document, path: Path | str) -> tuple[int, int]:
    """(uBoundary, vBoundary) the texture is drawn with: its TextureShader's Shader child, or Wrap Wrap."""
    shader = _target(doc.node_at(texture_shader_path(doc, path)))
    child = next((c for c in shader.children if _target(c).type_name == "Shader"), None)
    if child is None:
        return 0, 0
    f = _target(child).fields
    return int(f.get("uBoundary", 0)), int(f.get("vBoundary", 0))


class _AddShader(Command):
    """Insert a Shader child into a TextureShader through the rule book (an :class:`Insert`), as one step."""

    def __init__(self, parent: Path, index: int, node: Node, text: str):
        self.insert = Insert(parent, "children", index, node, text=text)
        self.text = text

    def do(self, doc: Document) -> Change:
        return self.insert.do(doc)

    def undo(self, doc: Document) -> Change:
        return self.insert.undo(doc)


def set_clamp(doc: Document, path: Path | str, u: bool | None = None, v: bool | None = None) -> Command:
    """Clamp (True) or wrap (False) the texture in U and/or V (None: unchanged), one undo step.

    Edits the TextureShader's Shader child, or appends one (through
    :mod:`model.rules`) when the shader has none: appended after the texture
    so the texture's path, which the workbench and the selection hold, stays
    valid (readers take a shader's children in any order).
    """
    shader_path = texture_shader_path(doc, path)
    shader = _target(doc.node_at(shader_path))
    old_u, old_v = boundaries(doc, path)
    new_u = old_u if u is None else (1 if u else 0)
    new_v = old_v if v is None else (1 if v else 0)
    what = ", ".join(f"{axis} {'clamp' if on else 'wrap'}" for axis, on in (("U", u), ("V", v)) if on is not None)
    text = f"Texture {what or 'boundaries'}"
    for i, child in enumerate(shader.children):
        if _target(child).type_name == "Shader":
            return SetFields(shader_path + (f"c{i}",), {"uBoundary": new_u, "vBoundary": new_v}, text=text)
    return _AddShader(shader_path, len(shader.children), new("Shader", uBoundary=new_u, vBoundary=new_v), text)

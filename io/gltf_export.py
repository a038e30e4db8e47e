"""glTF 2.0 / GLB export of a 3DMF document as the renderer draws it, with its 3DMF meaning kept.

The input is the evaluated scene (:func:`threedmf.model.scene.walk`): every geometry type tessellated,
references drawn at each use, attributes inherited, transforms applied.  What this module adds is the
mapping to glTF's vocabulary, and a :class:`~threedmf.io.interop.LossReport` entry for everything that
has no glTF counterpart, so a batch conversion of an archive loses nothing silently:

* one glTF node per drawn object (a Cone and its caps are one node with several primitives), named from
  the file (NameElement string, else the text label, else type and path), with ``extras``
  ``{"3dmf_path", "3dmf_type"}`` on the node and on its mesh (what ``3dmf merge`` matches on);
* an object drawn at several places through references gets ONE mesh, in the object's own coordinates,
  and one node per use carrying that use's matrix, when every use draws the same local geometry with the
  same look and the matrices are rigid-plus-scale (glTF nodes must be TRS); otherwise each use is written
  in world space (nothing is lost, only the sharing);
* positions, the file's normals or the renderer's 40-degree crease rule (flat shading: none, as glTF
  viewers then shade flat), UVs with v flipped (glTF's v runs down the image), vertex colours as
  ``COLOR_0`` (per-face colours split the vertices of each face);
* materials: diffuse -> baseColorFactor, transparency -> alpha + BLEND, emissive, Phong specular as
  KHR_materials_specular with a roughness from the specular exponent, Lambert as fully rough, NULL and
  Nondirectional illumination as KHR_materials_unlit; BackfacingStyle Remove -> single-sided;
* textures as PNG: ARGB16 (1-bit alpha) -> alphaMode MASK, ARGB32 with real alpha -> BLEND; samplers
  wrap/clamp per axis from the TextureShader's boundaries; ShaderUVTransform -> KHR_texture_transform
  (baked into the UVs when it shears, which the extension cannot say);
* lines and polylines (and edge-filled objects) as LINES primitives, points and markers as POINTS;
* the file's cameras as glTF cameras, its lights as KHR_lights_punctual (ambient light has no glTF form).

``.glb`` holds everything in one file; ``.gltf`` refers to ``NAME.bin`` and ``NAME_texN.png`` beside it.
"""
from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass, field

import numpy as np
import pygltflib as g

from threedmf.model.findings import INFO
from threedmf.model.node import Node, Ref, UnknownNode
from threedmf.model.paths import format_path
from threedmf.model.scene import CameraItem, DrawItem, Hooks, LightItem, walk
from threedmf.model.scene.pixels import PixelError, decode_image
from threedmf.model.scene.tessellate import TESSELLATORS
from threedmf.model.scene.transforms import apply, apply_vectors

from .interop import ExportResult, LossReport
from .png import encode_png

__all__ = ["export_gltf", "crease_normals", "CREASE_ANGLE", "EXTRAS_PATH", "EXTRAS_TYPE"]

#: Edges sharper than this stay creased when the file gives no normals (the renderer's rule, scene_vtk.py).
CREASE_ANGLE = 40.0
#: Keys of a node's and a mesh's ``extras`` naming the 3DMF object drawn.
EXTRAS_PATH, EXTRAS_TYPE = "3dmf_path", "3dmf_type"
#: Corner pairs the crease rule may compare (sum over vertices of valence squared) before falling back
#: to smooth normals: a fan of a million triangles around one vertex would otherwise need 10^12.
MAX_CREASE_PAIRS = 20_000_000

#: Distinct looks of one referenced object compared before the rest of its uses are left in world space.
MAX_INSTANCE_GROUPS = 16
PIXEL_TYPE_NAMES = {0: "RGB32", 1: "ARGB32", 2: "RGB16", 3: "ARGB16", 4: "RGB16_565", 5: "RGB24"}
REPEAT, CLAMP_TO_EDGE, LINEAR = 10497, 33071, 9729
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
FLOAT, UNSIGNED_SHORT, UNSIGNED_INT = 5126, 5123, 5125
MODE = {"triangles": 4, "lines": 1, "points": 0}
#: Styles whose effect has no glTF counterpart (reported once per object met).
DROPPED_STYLES = {"FogStyle": "fog", "AntiAliasStyle": "anti-aliasing", "LineWidthStyle": "line width",
                  "DepthRangeStyle": "depth range", "WriteSwitchStyle": "write switch",
                  "CastShadowsStyle": "shadow casting", "ReceiveShadowsStyle": "shadow receiving",
                  "PickIDStyle": "pick id", "PickPartsStyle": "pick parts"}


# ----------------------------------------------------------------------------------------------------------
# collecting what was drawn, with the matrix it was drawn with
@dataclass
class _Use:
    """One drawn object at one place: its items (pieces) and the matrix in force."""

    node: Node
    path: tuple
    matrix: np.ndarray
    items: list[DrawItem] = field(default_factory=list)


class _Collector(Hooks):
    """Records, per drawn geometry, its node and matrix (for instancing), and what styles are met."""

    def __init__(self, report: LossReport):
        self.report = report
        self.uses: list[_Use] = []
        self._matrix: dict[int, np.ndarray] = {}
        self.hot_angle: dict[int, float] = {}  # id(spot LightItem) -> its hotAngle (LightItem keeps only the outer)

    def enter(self, node, path, state) -> bool:
        if isinstance(node, Ref):
            return True
        if isinstance(node, UnknownNode) or getattr(node, "type", None) is None:
            self.report.add("unknown-skipped", format_path(path), f"unknown object {node.type_name!r} skipped")
            return True
        cat = node.type.category
        if cat == "geometry" and node.members is None:
            self._matrix[id(node)] = state.matrix
        elif cat == "style":
            name = node.type.name
            if name in DROPPED_STYLES:
                self.report.add("style-dropped", format_path(path), f"{name} dropped ({DROPPED_STYLES[name]} has no glTF form)")
            elif name == "HighlightStyle":
                self.report.add("style-dropped", format_path(path), "HighlightStyle dropped (glTF has no highlight)")
        return True

    def drawn(self, item, node, path) -> None:
        if isinstance(item, LightItem) and node.type.name == "SpotLight":
            try:
                self.hot_angle[id(item)] = float(node.fields.get("hotAngle", 0.0))
            except (TypeError, ValueError):
                pass
        if not isinstance(item, DrawItem):
            return
        last = self.uses[-1] if self.uses else None
        if last is not None and last.node is node and last.path == path:
            last.items.append(item)
            return
        self.uses.append(_Use(node, path, self._matrix.get(id(node), np.eye(4)), [item]))


# ----------------------------------------------------------------------------------------------------------
# normals
def crease_normals(points: np.ndarray, cells: np.ndarray, angle: float = CREASE_ANGLE
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Vertex normals with edges sharper than ``angle`` degrees kept creased, as the renderer shades.

    Each corner (a face at a vertex) averages the unit normals of the faces around its vertex that lie
    within ``angle`` of its own face; corners of one vertex that end up with the same normal share one
    output point.  A vertex whose faces all lie within ``angle / 2`` of their mean is smooth (every pair
    is then within ``angle``) and costs no pairwise comparison, so a smooth million-triangle mesh takes
    linear time; only the vertices on creases compare their corners pairwise.  Returns (source point of
    each output point, unit normals, new triangles), or None when the creased vertices have too many
    corner pairs to compare (:data:`MAX_CREASE_PAIRS`).
    """
    cells = np.asarray(cells, np.int64).reshape(-1, 3)
    p = np.asarray(points, np.float64)
    tri = p[cells]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(face, axis=1, keepdims=True)
    unit = face / np.where(length == 0, 1.0, length)
    vert = cells.reshape(-1)
    corner_face = np.repeat(np.arange(len(cells)), 3)
    corner_unit = unit[corner_face]
    total = np.zeros((len(p), 3))
    for k in range(3):
        total[:, k] = np.bincount(vert, weights=corner_unit[:, k], minlength=len(p))
    mean = _unit_normals(total)
    half = math.cos(math.radians(angle / 2)) - 1e-9
    corner_ok = np.einsum("ij,ij->i", corner_unit, mean[vert]) >= half
    smooth_vertex = np.bincount(vert, weights=(~corner_ok).astype(np.float64), minlength=len(p)) == 0
    corner_normal = mean[vert]
    key = vert.copy()
    sharp = np.flatnonzero(~smooth_vertex[vert])
    if len(sharp):
        sv = vert[sharp]
        order = np.argsort(sv, kind="stable")
        sorted_vert = sv[order]
        starts = np.flatnonzero(np.r_[True, sorted_vert[1:] != sorted_vert[:-1]])
        sizes = np.diff(np.r_[starts, len(sorted_vert)])
        if int((sizes.astype(np.int64) ** 2).sum()) > MAX_CREASE_PAIRS:
            return None
        # every (corner, other corner of the same vertex) pair among the creased vertices' corners
        size_of = np.repeat(sizes, sizes)
        start_of = np.repeat(starts, sizes)
        first = np.repeat(np.arange(len(sorted_vert)), size_of)
        run_start = np.repeat(np.cumsum(np.r_[0, size_of[:-1]]), size_of)
        second = np.repeat(start_of, size_of) + (np.arange(len(first)) - run_start)
        fa, fb = corner_face[sharp[order[first]]], corner_face[sharp[order[second]]]
        close = np.einsum("ij,ij->i", unit[fa], unit[fb]) >= math.cos(math.radians(angle)) - 1e-9
        acc = np.zeros((len(sorted_vert), 3))
        for k in range(3):
            acc[:, k] = np.bincount(first[close], weights=unit[fb[close], k], minlength=len(sorted_vert))
        norm = np.linalg.norm(acc, axis=1, keepdims=True)
        sharp_normal = np.empty((len(sharp), 3))
        sharp_normal[order] = acc / np.where(norm == 0, 1.0, norm)
        corner_normal = corner_normal.copy()
        corner_normal[sharp] = sharp_normal
        rows = np.column_stack([sv.astype(np.float64), np.round(sharp_normal, 6)])
        _, which = np.unique(rows, axis=0, return_inverse=True)
        key[sharp] = len(p) + which.reshape(-1)
    bad = np.linalg.norm(corner_normal, axis=1) < 0.5
    if bad.any():
        # degenerate faces (a sphere's poles): borrow the smooth normal of every face at the same place,
        # points compared by position since tessellators repeat pole and seam points
        _, place = np.unique(p, axis=0, return_inverse=True)
        place = place.reshape(-1)
        smooth = np.zeros((int(place.max()) + 1, 3))
        for k in range(3):
            smooth[:, k] = np.bincount(place[vert], weights=np.repeat(face[:, k], 3), minlength=len(smooth))
        corner_normal[bad] = _unit_normals(smooth)[place[vert[bad]]]
    uniq, first_corner, inverse = np.unique(key, return_index=True, return_inverse=True)
    return vert[first_corner], corner_normal[first_corner], inverse.reshape(-1, 3).astype(np.int64)


def _unit_normals(n: np.ndarray) -> np.ndarray:
    """Unit vectors (the validator rejects others); zero or non-finite ones become +Z."""
    n = np.asarray(n, np.float64)
    if not np.isfinite(n).all():
        n = np.where(np.isfinite(n), n, 0.0)
    length = np.sqrt(np.einsum("ij,ij->i", n, n))[:, None]
    out = n / np.where(length == 0, 1.0, length)
    out[length[:, 0] < 1e-12] = (0.0, 0.0, 1.0)
    return out


# ----------------------------------------------------------------------------------------------------------
# matrices
def _is_trs(m: np.ndarray) -> bool:
    """Whether a 3DMF (row-vector) matrix is a glTF node matrix: no projection, no shear, not singular."""
    if not np.all(np.isfinite(m)) or not np.allclose(m[:, 3], (0, 0, 0, 1), atol=1e-12):
        return False
    a = m[:3, :3]
    lengths = np.linalg.norm(a, axis=1)
    if lengths.min() < 1e-9 * max(lengths.max(), 1e-300):
        return False
    rows = a / lengths[:, None]
    return bool(np.allclose(rows @ rows.T, np.eye(3), atol=1e-6))


def _node_matrix(m: np.ndarray) -> list[float]:
    """glTF's column-major list for a 3DMF row-vector matrix (world = [p 1] @ m): m's rows in order."""
    return [float(v) for v in np.asarray(m, np.float64).reshape(-1)]


def _frame(origin, forward, up) -> list[float] | None:
    """Node matrix putting the local -Z axis along ``forward`` and +Y near ``up`` (cameras, lights)."""
    f = np.asarray(forward, np.float64)
    if not np.all(np.isfinite(f)) or np.linalg.norm(f) == 0:
        return None
    z = -f / np.linalg.norm(f)
    u = np.asarray(up, np.float64) if up is not None else np.array([0.0, 1.0, 0.0])
    x = np.cross(u, z)
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0]), z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = x, y, z
    m[3, :3] = np.asarray(origin, np.float64)
    if not np.all(np.isfinite(m)):
        return None
    return _node_matrix(m)


# ----------------------------------------------------------------------------------------------------------
# names
def object_name(node: Node, path: tuple) -> str:
    """The name a person gave the object: its NameElement string, else its text label, else type and path."""
    for child in node.children or ():
        if child.type_name.endswith("NameElement"):
            for s in child.children or ():
                value = s.fields.get("string", s.fields.get("value")) if hasattr(s, "fields") else None
                if isinstance(value, (bytes, bytearray)):
                    value = _decode_text(bytes(value))
                if value:
                    return str(value)
    if getattr(node, "label", None):
        return str(node.label)
    return f"{node.type_name} {format_path(path)}"


def _decode_text(b: bytes) -> str:
    b = b.split(b"\0", 1)[0]
    try:
        return b.decode("utf-8")
    except UnicodeDecodeError:
        return b.decode("mac_roman")


# ----------------------------------------------------------------------------------------------------------
# the writer
class _Writer:
    """Accumulates the binary buffer and the glTF objects of one export."""

    def __init__(self, name: str, binary: bool, report: LossReport):
        self.name, self.binary, self.report = name, binary, report
        self.gltf = g.GLTF2(asset=g.Asset(version="2.0", generator="3DMF Studio"))
        self.chunks: list = []  # the binary buffer as bytes-like pieces, joined once at the end
        self.size = 0
        self.extensions: set[str] = set()
        self.materials: dict[tuple, int] = {}
        self.images: dict[int, tuple[int, str]] = {}  # id(texture node) -> (image index, alpha kind)
        self.samplers: dict[tuple[int, int], int] = {}
        self.textures: dict[tuple[int, int], int] = {}
        self.png_files: dict[str, bytes] = {}
        self.triangles = 0
        self.segments = 0
        self.points = 0

    # -- buffers -----------------------------------------------------------------------------------------
    def view(self, data, target: int | None = None) -> int:
        """A buffer view of ``data`` (bytes, or a C-contiguous array: kept as it is, copied once at the end)."""
        pad = (-self.size) % 4
        if pad:
            self.chunks.append(b"\0" * pad)
        offset = self.size + pad
        size = data.nbytes if isinstance(data, np.ndarray) else len(data)
        self.chunks.append(data)
        self.size = offset + size
        self.gltf.bufferViews.append(g.BufferView(buffer=0, byteOffset=offset, byteLength=size, target=target))
        return len(self.gltf.bufferViews) - 1

    def accessor(self, array: np.ndarray, kind: str, indices: bool = False, minmax: bool = False,
                 normalized: bool = False) -> int:
        a = np.ascontiguousarray(array)
        if indices:
            comp = UNSIGNED_SHORT if a.size == 0 or a.max() < 65535 else UNSIGNED_INT
            a = a.astype(np.uint16 if comp == UNSIGNED_SHORT else np.uint32)
        else:
            comp = FLOAT
            a = _float32(a)
        view = self.view(np.ascontiguousarray(a), ELEMENT_ARRAY_BUFFER if indices else ARRAY_BUFFER)
        count = len(a) if a.ndim > 1 else a.size
        acc = g.Accessor(bufferView=view, componentType=comp, count=int(count), type=kind)
        if minmax:
            acc.min = [float(v) for v in a.min(axis=0)]
            acc.max = [float(v) for v in a.max(axis=0)]
        self.gltf.accessors.append(acc)
        return len(self.gltf.accessors) - 1

    # -- textures ----------------------------------------------------------------------------------------
    def image(self, texture: Node, path: str) -> tuple[int, str] | None:
        """Image index and alpha kind ("opaque" | "mask" | "blend") of a texture node, written once."""
        key = id(texture)
        if key in self.images:
            return self.images[key]
        try:
            rgba = decode_image(texture)
        except (PixelError, KeyError, ValueError, MemoryError) as exc:
            self.report.add("texture-dropped", path, f"texture {texture.type_name} not decoded ({exc})")
            return None
        kind = int(texture.fields.get("pixelType", 0))
        type_name = PIXEL_TYPE_NAMES.get(kind, str(kind))
        opaque = bool((rgba[..., 3] == 255).all())
        alpha = "opaque" if opaque else ("mask" if kind == 3 else "blend")
        if kind in (2, 3, 4):
            self.report.add("pixel-type-converted", path, f"{type_name} texture expanded to 8 bits per channel "
                                                          f"({'RGBA' if not opaque else 'RGB'} PNG)")
        elif kind == 1 and opaque:
            self.report.add("pixel-type-converted", path, "ARGB32 texture with all pixels opaque written as RGB PNG")
        png = encode_png(rgba[..., :3] if opaque else rgba)
        index = len(self.gltf.images)
        if self.binary:
            self.gltf.images.append(g.Image(bufferView=self.view(png), mimeType="image/png"))
        else:
            fname = f"{self.name}_tex{index}.png"
            self.png_files[fname] = png
            self.gltf.images.append(g.Image(uri=fname))
        self.images[key] = (index, alpha)
        return self.images[key]

    def texture(self, image: int, wrap: tuple[int, int]) -> int:
        wrap = (int(wrap[0]), int(wrap[1]))
        if wrap not in self.samplers:
            self.gltf.samplers.append(g.Sampler(magFilter=LINEAR, minFilter=LINEAR,
                                                wrapS=CLAMP_TO_EDGE if wrap[0] == 1 else REPEAT,
                                                wrapT=CLAMP_TO_EDGE if wrap[1] == 1 else REPEAT))
            self.samplers[wrap] = len(self.gltf.samplers) - 1
        key = (image, self.samplers[wrap])
        if key not in self.textures:
            self.gltf.textures.append(g.Texture(source=image, sampler=self.samplers[wrap]))
            self.textures[key] = len(self.gltf.textures) - 1
        return self.textures[key]

    # -- materials ---------------------------------------------------------------------------------------
    def material(self, item: DrawItem, path: str, tex: tuple[int, str] | None, transform: dict | None,
                 vertex_alpha: bool) -> int:
        m = item.material
        unlit = m.illumination in ("NULL", "Nondirectional") or item.kind != "triangles"
        tex_index = self.texture(tex[0], item.wrap) if tex is not None else None
        opacity = float(np.clip(m.opacity, 0.0, 1.0)) if math.isfinite(m.opacity) else 1.0
        if opacity < 1.0 or vertex_alpha or (tex is not None and tex[1] == "blend"):
            mode = "BLEND"
        elif tex is not None and tex[1] == "mask":
            mode = "MASK"
        else:
            mode = "OPAQUE"
        diffuse = tuple(float(np.clip(c, 0.0, 1.0)) if math.isfinite(c) else 1.0 for c in m.diffuse)
        if tex is not None:
            diffuse = (1.0, 1.0, 1.0)  # the renderer shows the texture's own colours (scene_vtk.py)
        specular = tuple(float(np.clip(c, 0.0, 1.0)) if math.isfinite(c) else 0.0 for c in m.specular)
        emissive = tuple(float(np.clip(c, 0.0, 1.0)) if math.isfinite(c) else 0.0 for c in m.emissive)
        phong = m.illumination == "Phong" and not unlit
        exponent = max(float(m.specular_control), 0.0) if math.isfinite(m.specular_control) else 4.0
        roughness = math.sqrt(2.0 / (exponent + 2.0)) if phong else 1.0
        double = item.backfacing != 1
        key = (diffuse, opacity, mode, specular if phong else None, round(roughness, 6), emissive, unlit,
               tex_index, json.dumps(transform, sort_keys=True) if transform else None, double)
        if key in self.materials:
            return self.materials[key]
        info = None
        if tex_index is not None:
            info = g.TextureInfo(index=tex_index)
            if transform:
                info.extensions = {"KHR_texture_transform": transform}
                self.extensions.add("KHR_texture_transform")
        pbr = g.PbrMetallicRoughness(baseColorFactor=[*diffuse, opacity], metallicFactor=0.0,
                                     roughnessFactor=roughness, baseColorTexture=info)
        mat = g.Material(name=f"material{len(self.gltf.materials)}", pbrMetallicRoughness=pbr, alphaMode=mode,
                         doubleSided=double, alphaCutoff=0.5 if mode == "MASK" else None)
        if any(emissive):
            mat.emissiveFactor = list(emissive)
        ext = {}
        if unlit:
            ext["KHR_materials_unlit"] = {}
        elif phong:
            ext["KHR_materials_specular"] = {"specularFactor": 1.0, "specularColorFactor": list(specular)}
        if ext:
            mat.extensions = ext
            self.extensions.update(ext)
        self.gltf.materials.append(mat)
        self.materials[key] = len(self.gltf.materials) - 1
        return self.materials[key]

    # -- primitives --------------------------------------------------------------------------------------
    def primitive(self, item: DrawItem, points: np.ndarray, normals: np.ndarray | None, path: str) -> g.Primitive | None:
        """One glTF primitive of an item whose ``points`` (world or local) and ``normals`` are given."""
        kind = item.kind
        cells = np.asarray(item.cells, np.int64)
        if not len(cells) or not len(points):
            return None
        uvs = np.asarray(item.uvs, np.float64) if item.uvs is not None and len(item.uvs) == len(points) else None
        colors = None
        if item.point_colors is not None and len(item.point_colors) == len(points):
            colors = np.asarray(item.point_colors, np.float64)
        alpha = None
        if item.point_opacity is not None and len(item.point_opacity) == len(points):
            alpha = np.asarray(item.point_opacity, np.float64).reshape(-1)
        per_cell = [(name, getattr(item, name)) for name in ("cell_colors", "cell_opacity")
                    if getattr(item, name) is not None and len(getattr(item, name)) == len(cells)]
        cells2 = cells.reshape(len(cells), -1)
        if per_cell:  # glTF colours are per vertex: give every cell its own vertices
            src = cells2.reshape(-1)
            points = points[src]
            normals = normals[src] if normals is not None else None
            uvs = uvs[src] if uvs is not None else None
            colors = colors[src] if colors is not None else None
            alpha = alpha[src] if alpha is not None else None
            width = cells2.shape[1]
            for name, values in per_cell:
                values = np.repeat(np.asarray(values, np.float64), width, axis=0)
                if name == "cell_colors":
                    colors = values
                else:
                    alpha = values.reshape(-1)
            cells2 = np.arange(len(src)).reshape(-1, width)
        elif kind == "triangles" and normals is None and item.interpolation != 0:
            split = crease_normals(points, cells2)
            if split is None:
                self.report.add("normals-smoothed", path, "too dense around a vertex for the crease rule; "
                                                          "smooth normals written")
                normals = _smooth_normals(points, cells2)
            else:
                src, normals, cells2 = split
                points = points[src]
                uvs = uvs[src] if uvs is not None else None
                colors = colors[src] if colors is not None else None
                alpha = alpha[src] if alpha is not None else None
        if kind == "points":  # POINTS draw every vertex: write just the drawn ones, in order
            src = cells2.reshape(-1)
            points = points[src]
            normals = normals[src] if normals is not None else None
            uvs = uvs[src] if uvs is not None else None
            colors = colors[src] if colors is not None else None
            alpha = alpha[src] if alpha is not None else None
            cells2 = None
        finite = np.isfinite(points).all(axis=1)
        if not finite.all():  # evaluation gave stand-ins already; this is only a guard for the validator
            points = np.where(finite[:, None], points, 0.0)
        if len(points) and float(np.abs(points).max()) > F32_MAX:
            self.report.add("out-of-range-clamped", path, "coordinates beyond float32's range clamped to it")
        attrs = g.Attributes(POSITION=self.accessor(points, "VEC3", minmax=True))
        if normals is not None and kind == "triangles":
            attrs.NORMAL = self.accessor(_unit_normals(normals), "VEC3")
        tex = None
        transform = None
        if item.texture is not None and uvs is not None and kind == "triangles":
            tex = self.image(item.texture, path)
        if tex is not None:
            gl_uv = np.column_stack([uvs[:, 0], 1.0 - uvs[:, 1]])
            if item.uv_transform is not None:
                transform, gl_uv = _uv_transform(np.asarray(item.uv_transform, np.float64), gl_uv)
                if transform is None:
                    self.report.add("uv-transform-baked", path, "ShaderUVTransform shears, which "
                                    "KHR_texture_transform cannot say: applied to the UVs instead")
            gl_uv = np.where(np.isfinite(gl_uv), gl_uv, 0.0)
            attrs.TEXCOORD_0 = self.accessor(gl_uv, "VEC2")
        elif item.texture is not None and kind == "triangles":
            self.report.add("texture-dropped", path, "textured object without UVs: texture not written")
        if colors is not None or alpha is not None:
            rgb = colors if colors is not None else np.ones((len(points), 3))
            rgb = np.clip(np.where(np.isfinite(rgb), rgb, 1.0), 0.0, 1.0)
            if alpha is not None:
                a = np.clip(np.where(np.isfinite(alpha), alpha, 1.0), 0.0, 1.0)
                attrs.COLOR_0 = self.accessor(np.column_stack([rgb, a]), "VEC4")
            else:
                attrs.COLOR_0 = self.accessor(rgb, "VEC3")
        vertex_alpha = alpha is not None and bool((alpha < 1.0).any())
        prim = g.Primitive(attributes=attrs, mode=MODE[kind],
                           material=self.material(item, path, tex, transform, vertex_alpha))
        if cells2 is not None:
            prim.indices = self.accessor(cells2.reshape(-1), "SCALAR", indices=True)
        n = len(item.cells)
        if kind == "triangles":
            self.triangles += n
        elif kind == "lines":
            self.segments += n
        else:
            self.points += n
        return prim


F32_MAX = float(np.finfo(np.float32).max)


def _float32(a: np.ndarray) -> np.ndarray:
    """float32 copy with values past float32's range clamped to it and NaN as 0 (glTF floats are finite)."""
    a = np.asarray(a, np.float64)
    if not np.isfinite(a).all() or (a.size and float(np.abs(a).max()) > F32_MAX):
        a = np.clip(np.nan_to_num(a, nan=0.0, posinf=F32_MAX, neginf=-F32_MAX), -F32_MAX, F32_MAX)
    return a.astype(np.float32)


def _smooth_normals(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    tri = points[cells]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    out = np.zeros((len(points), 3))
    for k in range(3):
        out[:, k] = np.bincount(cells.reshape(-1), weights=np.repeat(face[:, k], 3), minlength=len(points))
    return _unit_normals(out)


_FLIP = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 1.0]])  # (u, v, 1) @ F = (u, 1 - v, 1)


def _uv_transform(t: np.ndarray, gl_uv: np.ndarray) -> tuple[dict | None, np.ndarray]:
    """KHR_texture_transform for a 3DMF ShaderUVTransform ``t`` (row vectors, 3DMF uv space).

    In glTF's flipped space the transform is F t F; its linear part must be a rotation times a scale,
    [[c sx, s sy], [-s sx, c sy]].  Otherwise (shear) the transform is applied to the UVs here and
    (None, transformed UVs) is returned.
    """
    gt = (_FLIP @ t @ _FLIP).T  # column-vector form
    lin, off = gt[:2, :2], gt[:2, 2]
    col0, col1 = lin[:, 0], lin[:, 1]
    sy = float(np.linalg.norm(col1))
    ok = np.all(np.isfinite(gt)) and sy > 1e-12 and np.allclose(gt[2], (0, 0, 1), atol=1e-9)
    if ok:
        s, c = col1 / sy
        sx = float(col0 @ np.array([c, -s]))
        ok = np.allclose(col0, sx * np.array([c, -s]), atol=1e-7 * max(1.0, abs(sx))) and abs(sx) > 1e-12
    if not ok:
        homo = np.column_stack([gl_uv, np.ones(len(gl_uv))]) @ gt.T
        w = np.where(homo[:, 2] == 0, 1.0, homo[:, 2])
        return None, homo[:, :2] / w[:, None]
    ext: dict = {}
    if abs(off[0]) > 0 or abs(off[1]) > 0:
        ext["offset"] = [float(off[0]), float(off[1])]
    rotation = math.atan2(float(s), float(c))
    if abs(rotation) > 0:
        ext["rotation"] = rotation
    if sx != 1.0 or sy != 1.0:
        ext["scale"] = [sx, sy]
    return ext, gl_uv


# ----------------------------------------------------------------------------------------------------------
def _same_look(a: DrawItem, b: DrawItem) -> bool:
    """Whether two uses of one object draw alike apart from where (materials, UVs, colours, texture)."""
    if a.kind != b.kind or a.material != b.material or a.texture is not b.texture or a.wrap != b.wrap:
        return False
    if a.fill != b.fill or a.backfacing != b.backfacing or a.interpolation != b.interpolation:
        return False
    for name in ("cells", "uvs", "point_colors", "cell_colors", "point_opacity", "cell_opacity", "uv_transform"):
        x, y = getattr(a, name), getattr(b, name)
        if (x is None) != (y is None) or (x is not None and (np.shape(x) != np.shape(y) or not np.array_equal(x, y))):
            return False
    return (a.normals is None) == (b.normals is None)


def _local(item: DrawItem, inv: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    pts = apply(inv, item.points)
    nrm = apply_vectors(inv, item.normals) if item.normals is not None else None
    return pts, nrm


def _instances(uses: list[_Use]) -> dict[int, list[int]]:
    """Index of a representative use -> indices of the uses sharing its mesh (itself first)."""
    by_node: dict[int, list[int]] = {}
    for i, use in enumerate(uses):
        by_node.setdefault(id(use.node), []).append(i)
    shared: dict[int, list[int]] = {}
    for members in by_node.values():
        if len(members) < 2:
            continue
        groups: list[list[int]] = []
        for i in members:
            use = uses[i]
            if not _is_trs(use.matrix) or np.linalg.det(use.matrix[:3, :3]) < 0:
                continue
            if len(groups) >= MAX_INSTANCE_GROUPS and not any(len(grp) > 1 for grp in groups):
                break  # uses that keep differing (inherited colours, say): world space, without quadratic work
            for grp in groups:
                ref = uses[grp[0]]
                if len(ref.items) == len(use.items) and all(_same_look(a, b) for a, b in zip(ref.items, use.items)) \
                        and _same_local(ref, use):
                    grp.append(i)
                    break
            else:
                groups.append([i])
        for grp in groups:
            if len(grp) > 1:
                shared[grp[0]] = grp
    return shared


def _same_local(a: _Use, b: _Use) -> bool:
    inv_a, inv_b = np.linalg.inv(a.matrix), np.linalg.inv(b.matrix)
    for x, y in zip(a.items, b.items):
        px, py = apply(inv_a, x.points), apply(inv_b, y.points)
        scale = max(float(np.abs(px).max(initial=0.0)), 1e-30)
        if px.shape != py.shape or not np.allclose(px, py, rtol=0, atol=1e-5 * scale):
            return False
    return True


def export_gltf(doc, name: str, binary: bool = True) -> ExportResult:
    """The document as glTF 2.0: ``{name}.glb`` (everything embedded) or ``{name}.gltf`` + ``.bin`` + PNGs.

    Total like evaluation: damaged numbers (NaN, overflow) are clamped or left out and reported, never raised.
    """
    with np.errstate(all="ignore"):
        return _export(doc, name, binary)


def _export(doc, name: str, binary: bool) -> ExportResult:
    report = LossReport(input=str(getattr(doc, "path", None) or ""), output=f"{name}.{'glb' if binary else 'gltf'}")
    collector = _Collector(report)
    scene = walk(doc, collector)
    w = _Writer(name, binary, report)
    gl = w.gltf
    for f in scene.findings:
        if f.severity != INFO or "not drawn" in f.message or "cannot be shown" in f.message:
            report.add("evaluation-finding", f.path, f.message)
    uses = collector.uses
    shared = _instances(uses)
    skip = {i for grp in shared.values() for i in grp[1:]}
    roots: list[int] = []
    objects = 0
    for i, use in enumerate(uses):
        if i in skip:
            continue
        path = format_path(use.path)
        _note_use(use, path, report)
        group = shared.get(i)
        if group:
            inv = np.linalg.inv(use.matrix)
            pieces = [_local(it, inv) for it in use.items]
        else:
            pieces = [(it.points, it.normals) for it in use.items]
        prims = [p for p in (w.primitive(it, pts, nrm, path) for it, (pts, nrm) in zip(use.items, pieces)) if p is not None]
        if not prims:
            report.add("empty-skipped", path, f"{use.node.type_name} draws nothing; not written")
            continue
        extras = {EXTRAS_PATH: path, EXTRAS_TYPE: use.node.type_name}
        gl.meshes.append(g.Mesh(name=object_name(use.node, use.path), primitives=prims, extras=dict(extras)))
        mesh = len(gl.meshes) - 1
        for j in (group or [i]):
            other = uses[j]
            node = g.Node(name=object_name(other.node, other.path), mesh=mesh,
                          extras={EXTRAS_PATH: format_path(other.path), EXTRAS_TYPE: other.node.type_name})
            if group:
                if not np.array_equal(other.matrix, np.eye(4)):  # the identity is glTF's default
                    node.matrix = _node_matrix(other.matrix)
                # the other uses' primitives are the representative's; count what they draw too
                if j != i:
                    for it in other.items:
                        if it.kind == "triangles":
                            w.triangles += len(it.cells)
                        elif it.kind == "lines":
                            w.segments += len(it.cells)
                        else:
                            w.points += len(it.cells)
            gl.nodes.append(node)
            roots.append(len(gl.nodes) - 1)
            objects += 1
    for cam in scene.cameras:
        index = _camera(w, cam, report)
        if index is not None:
            roots.append(index)
    for light in scene.lights:
        index = _light(w, light, report, collector.hot_angle.get(id(light), 0.0))
        if index is not None:
            roots.append(index)
    gl.scenes = [g.Scene(name=name, nodes=roots or None)]
    gl.scene = 0
    if w.extensions:
        gl.extensionsUsed = sorted(w.extensions)
    report.counts = {"objects": objects, "triangles": w.triangles, "textures": len(gl.images)}
    if w.segments:
        report.counts["segments"] = w.segments
    if w.points:
        report.counts["points"] = w.points
    if scene.clear_color is not None:
        report.add("background-dropped", "", "the ViewHints background colour has no glTF form")
    return ExportResult(_serialise(w), report)


def _note_use(use: _Use, path: str, report: LossReport) -> None:
    """Loss entries for what one drawn object does that glTF cannot say."""
    name = use.node.type_name
    make = TESSELLATORS.get(name)
    if make is not None and not getattr(make, "faceted", True):
        n = sum(len(it.cells) for it in use.items)
        unit = "triangles" if any(it.kind == "triangles" for it in use.items) else "segments"
        report.add("tessellated", path, f"{name} tessellated into {n:,} {unit}")
    first = use.items[0]
    if name in ("Marker", "PixmapMarker"):
        report.add("marker-as-point", path, f"{name} exported as a point (its image is not carried)")
    elif first.kind == "points":
        report.add("points-as-POINTS", path, f"{name} exported as POINTS")
    elif first.kind == "lines":
        report.add("lines-as-LINES", path, f"{name} exported as LINES (1 pixel wide in glTF viewers)")
    if any(it.fill == 1 for it in use.items) and first.kind == "triangles":
        report.add("style-dropped", path, "FillStyle Edges dropped: exported filled")
    if any(it.fill == 2 for it in use.items) and first.kind == "triangles":
        report.add("style-dropped", path, "FillStyle Points dropped: exported filled")
    if any(it.backfacing == 2 for it in use.items):
        report.add("style-dropped", path, "BackfacingStyle Flip exported as double-sided")
    if any(it.material.ambient != 1.0 for it in use.items if it.kind == "triangles"):
        report.add("attribute-dropped", path, "AmbientCoefficient dropped (glTF has no ambient term)")
    if any(it.highlighted for it in use.items):
        report.add("style-dropped", path, "HighlightState dropped (glTF has no highlight)")


def _camera(w: _Writer, cam: CameraItem, report: LossReport) -> int | None:
    path = format_path(cam.path)
    hither = cam.hither if math.isfinite(cam.hither) and cam.hither > 0 else 0.001
    yon = cam.yon if math.isfinite(cam.yon) and cam.yon > hither else hither * 1e6
    if cam.kind == "orthographic" and cam.ortho is not None:
        left, top, right, bottom = (float(v) for v in cam.ortho)
        xmag, ymag = abs(right - left) / 2 or 1.0, abs(top - bottom) / 2 or 1.0
        if not (math.isfinite(xmag) and math.isfinite(ymag)):
            xmag = ymag = 1.0
        camera = g.Camera(type="orthographic", orthographic=g.Orthographic(xmag=xmag, ymag=ymag, znear=max(cam.hither, 0.0)
                                                                           if math.isfinite(cam.hither) else 0.0, zfar=yon))
        if abs(left + right) > 1e-9 or abs(top + bottom) > 1e-9:
            report.add("camera-approximated", path, "off-centre orthographic bounds centred (glTF has xmag/ymag only)")
    else:
        fov = cam.field_of_view if math.isfinite(cam.field_of_view) and 0 < cam.field_of_view < math.pi else math.pi / 4
        aspect = cam.aspect if math.isfinite(cam.aspect) and cam.aspect > 0 else None
        camera = g.Camera(type="perspective", perspective=g.Perspective(yfov=fov, aspectRatio=aspect, znear=hither, zfar=yon))
        if cam.kind == "viewplane":
            report.add("camera-approximated", path, "ViewPlaneCamera exported as a perspective camera of the same angle")
    forward = np.asarray(cam.point_of_interest, np.float64) - np.asarray(cam.location, np.float64)
    matrix = _frame(cam.location, forward, cam.up)
    if matrix is None:
        report.add("camera-dropped", path, "camera placement is degenerate (location = point of interest)")
        return None
    w.gltf.cameras.append(camera)
    w.gltf.nodes.append(g.Node(name=f"camera {path}", camera=len(w.gltf.cameras) - 1, matrix=matrix,
                               extras={EXTRAS_PATH: path, EXTRAS_TYPE: "camera"}))
    return len(w.gltf.nodes) - 1


def _light(w: _Writer, light: LightItem, report: LossReport, hot_angle: float = 0.0) -> int | None:
    path = format_path(light.path)
    if light.kind == "ambient":
        report.add("light-dropped", path, "AmbientLight has no glTF form")
        return None
    if not light.on:
        report.add("light-dropped", path, f"{light.kind} light is off; not written")
        return None
    color = [float(np.clip(c, 0, 1)) if math.isfinite(c) else 1.0 for c in light.color]
    intensity = float(light.intensity) if math.isfinite(light.intensity) and light.intensity >= 0 else 1.0
    spec: dict = {"type": light.kind, "color": color, "intensity": intensity}
    origin = light.position if light.position is not None else (0.0, 0.0, 0.0)
    direction = light.direction
    if light.kind == "spot":
        outer = float(light.outer_angle) if math.isfinite(float(light.outer_angle)) else math.pi / 4
        outer = min(max(outer, 1e-4), math.pi / 2)
        inner = hot_angle if math.isfinite(hot_angle) and 0.0 <= hot_angle < outer else 0.0
        spec["spot"] = {"innerConeAngle": inner, "outerConeAngle": outer}
        if light.falloff:
            report.add("light-approximated", path, "spot light fall-off curve replaced by glTF's smooth fall-off")
    if light.kind in ("point", "spot") and tuple(light.attenuation) != (0.0, 0.0, 1.0):
        report.add("light-approximated", path, f"attenuation {tuple(light.attenuation)} replaced by glTF's inverse square")
    if light.kind not in ("directional", "point", "spot"):
        report.add("light-dropped", path, f"{light.kind} light has no glTF form")
        return None
    if direction is None:
        direction = (0.0, 0.0, -1.0)
    matrix = _frame(origin, direction, None)
    if matrix is None:
        report.add("light-dropped", path, "light direction is degenerate")
        return None
    ext = w.gltf.extensions.setdefault("KHR_lights_punctual", {"lights": []})
    ext["lights"].append(spec)
    w.extensions.add("KHR_lights_punctual")
    w.gltf.nodes.append(g.Node(name=f"{light.kind} light {path}", matrix=matrix,
                               extensions={"KHR_lights_punctual": {"light": len(ext["lights"]) - 1}},
                               extras={EXTRAS_PATH: path, EXTRAS_TYPE: f"{light.kind} light"}))
    return len(w.gltf.nodes) - 1


def _serialise(w: _Writer) -> dict[str, bytes]:
    gl = w.gltf
    chunks = list(w.chunks)
    tail = (-w.size) % 4
    if tail:
        chunks.append(b"\0" * tail)
    size = w.size + tail
    if size:
        gl.buffers = [g.Buffer(byteLength=size, uri=None if w.binary else f"{w.name}.bin")]
    else:
        gl.bufferViews = []
    text = gl.gltf_to_json(separators=(",", ":"), indent=None)
    if w.binary:
        js = text.encode("utf-8")
        js += b" " * ((-len(js)) % 4)
        total = 12 + 8 + len(js) + (8 + size if size else 0)
        head = [struct.pack("<4sII", b"glTF", 2, total), struct.pack("<I4s", len(js), b"JSON"), js]
        if size:
            head.append(struct.pack("<I4s", size, b"BIN\0"))
        return {f"{w.name}.glb": b"".join(head + chunks)}
    files = {f"{w.name}.gltf": json.dumps(json.loads(text), indent=1).encode("utf-8")}
    if size:
        files[f"{w.name}.bin"] = b"".join(chunks)
    files.update(w.png_files)
    return files

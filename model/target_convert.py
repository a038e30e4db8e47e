"""Converting any 3DMF document into the subset a game target's loader reads (issue 11, item 2).

A document that :func:`threedmf.model.targets.check` already accepts is returned as it is, so the
writer saves it byte-identical.  Anything else is rebuilt from the scene *as the renderer evaluates it*
(:func:`threedmf.model.scene.evaluate`): every drawn triangle item becomes one TriMesh in world space
(transforms baked into points and normals, quadrics, NURBS, Mesh and polygons tessellated exactly as
the 3D view draws them), with the attributes it inherits written onto it, because the game's loader
reads no transforms, no other geometry and no inherited state.  The meshes are grouped per model (a
top-level object, or a member of the file's one outer group) inside one outer DisplayGroup, since the
game addresses models by their position in that group.

Every change is recorded in a :class:`ConversionReport` (kind, object path, detail).
"""
from __future__ import annotations

import os
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from .catalogue_data import ATTRIBUTE_ARRAY_TYPES, CATALOGUE
from .document import Document
from .node import Node, Ref, new
from .paths import format_path
from .scene import DrawItem
from .scene.evaluate import Hooks, State, vertex_normals, walk
from .scene.transforms import apply_vectors
from .scene.pixels import BYTES_PER_PIXEL, PixelError, decode_image
from .targets import Profile, check, refuses

__all__ = ["convert_for_target", "ConversionReport", "Change", "TargetConversionError", "PIXEL_TYPE_NAMES"]

#: pixelType numbers of QuickDraw 3D 1.5+ (format digest §4.16) and the names profiles use.
PIXEL_TYPE_NAMES = {0: "RGB32", 1: "ARGB32", 2: "RGB16", 3: "ARGB16", 4: "RGB16_565", 5: "RGB24"}
_PIXEL_TYPE_CODES = {v: k for k, v in PIXEL_TYPE_NAMES.items()}
#: The nearest pixel type a loader may read instead (same bits kept; alpha kept where there is any).
_NEAREST = {"RGB24": ("RGB32", "ARGB32"), "RGB16_565": ("RGB16", "ARGB16", "RGB32", "ARGB32"),
            "RGB32": ("ARGB32",), "ARGB32": ("ARGB16",), "RGB16": ("ARGB16", "RGB32"), "ARGB16": ("ARGB32",)}
_ARRAY_CODE = {name: code for code, (name, _) in ATTRIBUTE_ARRAY_TYPES.items()}
_FACE, _VERTEX = 0, 2  # AttributeArray positionOfArray: triangles, vertices
#: What the game files themselves use, for a profile that does not list its array kinds.
_DEFAULT_ARRAYS = frozenset({(_ARRAY_CODE["ShadingUV"], _VERTEX), (_ARRAY_CODE["SurfaceUV"], _VERTEX),
                             (_ARRAY_CODE["Normal"], _VERTEX), (_ARRAY_CODE["DiffuseColor"], _VERTEX),
                             (_ARRAY_CODE["Normal"], _FACE)})
#: Node categories and the change kind recorded when an object of it is not written.
_DROPPED_KIND = {"transform": "transform-baked", "geometry": "geometry", "string": "name-dropped",
                 "element": "element-dropped", "style": "style-dropped", "light": "light-dropped",
                 "light-part": "light-dropped", "camera": "camera-dropped", "camera-part": "camera-dropped",
                 "unknown": "unknown-dropped", "renderer": "renderer-dropped", "view": "view-dropped",
                 "attribute": "attribute-pushed-down", "group-state": "group-state-dropped"}


class TargetConversionError(ValueError):
    """The document cannot become a file for the target (nothing drawable as triangles); one line."""


@dataclass
class Change:
    """One thing the conversion changed: ``kind`` (short tag), the input object's ``path``, human ``detail``."""

    kind: str
    path: str
    detail: str

    def to_dict(self) -> dict:
        return {"kind": self.kind, "path": self.path, "detail": self.detail}


@dataclass
class ConversionReport:
    """What :func:`convert_for_target` did, JSON-ready (``3dmf convert --report``)."""

    profile: str
    input: str = ""
    output: str = ""
    unchanged: bool = False
    counts: dict[str, int] = field(default_factory=dict)
    changes: list[Change] = field(default_factory=list)

    def add(self, kind: str, path: str, detail: str) -> None:
        self.changes.append(Change(kind, path, detail))

    def summary(self) -> str:
        """One line for a terminal: the counts written and the changes by kind."""
        src = os.path.basename(self.input) if self.input else "input"
        head = f"{src} -> {self.profile}"
        if self.unchanged:
            return f"{head}: already loads in {self.profile}; written unchanged"
        parts = [f"{n:,} {k}" for k, n in self.counts.items()]
        kinds = Counter(c.kind for c in self.changes)
        listing = ", ".join(f"{n} {k}" for k, n in kinds.most_common())
        n = len(self.changes)
        return f"{head}: {', '.join(parts)}; {n} change{'s' if n != 1 else ''} ({listing})"

    def to_dict(self) -> dict:
        return {"profile": self.profile, "input": self.input, "output": self.output, "unchanged": self.unchanged,
                "counts": dict(self.counts), "changes": [c.to_dict() for c in self.changes]}


def convert_for_target(doc: Document, profile: Profile, *, source: str = "") -> tuple[Document, ConversionReport]:
    """``doc`` itself when the target already loads it, else a new document the target loads, and the report.

    Raises :class:`TargetConversionError` when the scene draws no triangles at all (a lines-only or
    empty file): the game would load an empty model, which is never what the user meant.
    """
    report = ConversionReport(profile=profile.name, input=source or (doc.path or ""))
    if not refuses(check(doc, profile, source_path=doc.path)):
        report.unchanged = True
        return doc, report
    sources = _Sources()
    scene = walk(doc, sources)  # the renderer's own traversal, noting which TriMesh drew each item
    tri_items = [it for it in scene.items if it.kind == "triangles" and len(it.cells)]
    if not tri_items:
        kinds = sorted({it.kind for it in scene.items if len(it.cells)})
        what = f"only {' and '.join(kinds)}" if kinds else "nothing"
        raise TargetConversionError(f"nothing drawable as triangles for {profile.name} (the file draws {what})")
    _header_changes(doc, report)
    drawn = {tuple(it.path) for it in scene.items}
    _document_changes(doc, profile, report, drawn)
    tessellated: set[tuple[str, ...]] = set()
    for item in scene.items:
        if item.kind != "triangles":
            report.add(f"{item.kind}-dropped", _p(item.path), f"{item.type_name} draws {item.kind}, which the game does not read")
        elif item.type_name != "TriMesh" and tuple(item.path) not in tessellated:
            tessellated.add(tuple(item.path))
            report.add("tessellated", _p(item.path), f"{item.type_name} written as the renderer's triangles")
    builder = _Builder(profile, report, sources)
    assign, n_models = _model_index(doc)
    models: list[list[Node]] = [[] for _ in range(n_models)]
    for item in tri_items:
        mesh = builder.trimesh(item)
        if mesh is not None:
            models[_model_of(item, doc, assign)].append(mesh)
    while models and not models[-1]:
        models.pop()  # trailing models without triangles: nothing to address
    outer = new("DisplayGroup", members=[])
    for k, meshes in enumerate(models):  # the game addresses models by position: empty ones keep their place
        if not meshes:
            report.add("empty-model", "", f"model {k} draws no triangles; kept as an empty group so later models keep their numbers")
        # a mesh with children is a container, which starts a model; a bare one would join the model before it
        single = len(meshes) == 1 and meshes[0].children
        outer.members.append(meshes[0] if single else new("DisplayGroup", members=meshes))
    out = Document(path=None)
    out.version, out.flags, out.encoding, out.byteorder = (1, 6), 0, "binary", "big"
    out.roots.append(outer)
    report.counts["models"] = len(models)
    report.counts["meshes"] = sum(len(m) for m in models)
    report.counts["triangles"] = builder.triangles
    report.counts["textures"] = len(builder.textures)
    return out, report


# ----------------------------------------------------------------------------- report helpers

def _p(path: tuple[str, ...]) -> str:
    return format_path(path) if path else ""


def _header_changes(doc: Document, report: ConversionReport) -> None:
    if doc.encoding != "binary":
        report.add("encoding", "", f"{doc.encoding} file written as binary")
    if doc.byteorder != "big":
        report.add("byteorder", "", f"{doc.byteorder}-endian file written big-endian")
    if tuple(doc.version) != (1, 6):
        report.add("version", "", f"version {doc.version[0]}.{doc.version[1]} written as 1.6")
    if doc.flags:
        report.add("flags", "", f"flags {doc.flags} written as Normal (0)")


def _document_changes(doc: Document, profile: Profile, report: ConversionReport, drawn: set[tuple[str, ...]]) -> None:
    """Every object of the input the output does not carry as it is, by its category (geometry the scene
    draws is listed from the scene: tessellated, or dropped as lines/points)."""
    dropped: list[tuple[str, ...]] = []
    for path, node in doc.walk():
        if dropped and path[:len(dropped[-1])] == dropped[-1]:
            continue  # a part of an object already listed (a camera's placement, a light's data)
        name = node.type_name
        if name == "AttributeSet" and (len(path) == 1 or path[-1].startswith("m")):
            lost = sorted({c.type_name for c in node.children} - set(profile.attribute_set_children))
            report.add("attribute-pushed-down", _p(path), "AttributeSet of a group or sequence written onto each mesh it applies to"
                       + (f" ({', '.join(lost)} not read by {profile.name})" if lost else ""))
            dropped.append(tuple(path))
            continue
        if name in ("TriMesh", "AttributeArray", "AttributeSet", "Reference") or name in profile.attribute_set_children:
            continue
        if name == "ShaderUVTransform":
            report.add("uv-transform-baked", _p(path), "ShaderUVTransform baked into the UVs")
            continue
        if name in ("TextureShader", "Shader") or node.category == "texture":
            continue  # rebuilt with the mesh that uses it (converted where needed)
        category = "unknown" if node.type is None else node.category
        kind = _DROPPED_KIND.get(category)
        if kind is None:
            if category == "group" or name in profile.objects:
                continue  # groups are rebuilt per model
            kind = "dropped"
        if category == "geometry":
            if name != "TriMesh" and tuple(path) not in drawn and not any(
                    d[:len(path)] == tuple(path) for d in drawn):
                report.add("geometry-dropped", _p(path), f"{name} draws nothing (empty, damaged or hidden)")
            dropped.append(tuple(path))  # its parts (a Cone's Caps, a Mesh's corners) go with it
            continue
        detail = {"transform-baked": f"{name} baked into points and normals",
                  "attribute-pushed-down": f"{name} not read by the game; kept only where it shows as colour",
                  }.get(kind, f"{name} dropped")
        report.add(kind, _p(path), detail)
        if kind != "view-dropped":  # a ViewHints' camera and lights are listed on their own
            dropped.append(tuple(path))


#: Containers one level down that start a model in the loader and survive the conversion (a camera's or a
#: light's container starts one too in the loader, but they are dropped, so they do not number models here).
_STARTS_MODEL = frozenset({"attribute-set", "group", "geometry", "shader"})


def _deref(node: Node | None) -> Node | None:
    while isinstance(node, Ref):
        node = node.target
    return node


def _model_index(doc: Document) -> tuple[dict[tuple[int, ...], int], int]:
    """Which model each top-level object (or member of a top-level group) belongs to, as the game groups them.

    Pomme's loader starts a new model at every container or group one level below the top (the members
    of the file's outer group, or the children of a top-level object that have children of their own, such
    as a TriMesh's AttributeSet with its colour); anything else joins the model before it (or the first one).  Returns
    {(root,) or (root, member): model number} and the number of models.
    """
    assign: dict[tuple[int, ...], int] = {}
    model = -1
    for i, root in enumerate(doc.roots):
        node = _deref(root)
        if node is not None and node.members is not None:
            for j, member in enumerate(node.members):
                m = _deref(member)
                if m is not None and (m.members is not None or m.children) and m.category in _STARTS_MODEL:
                    model += 1
                model = max(model, 0)
                assign[(i, j)] = model
        else:  # a top-level object: joins the current model; a container among its children starts the next
            model = max(model, 0)
            assign[(i,)] = model
            for child in getattr(node, "children", None) or ():
                c = _deref(child)
                if c is not None and c.category in _STARTS_MODEL and (c.children or c.members is not None):
                    model += 1
    return assign, model + 1


def _model_of(item: DrawItem, doc: Document, assign: dict[tuple[int, ...], int]) -> int:
    steps = [s for s in item.path[1:] if s != "r"]
    i = int(item.path[0])
    if steps and steps[0].startswith("m") and (i, int(steps[0][1:])) in assign:
        return assign[(i, int(steps[0][1:]))]
    return assign.get((i,), 0)


# ----------------------------------------------------------------------------- building meshes

class _Sources(Hooks):
    """Remembers, for each item a TriMesh drew, the TriMesh and the matrix in effect there.

    The draw item has the vertex normals normalised and no per-face normals; the game reads both from
    the file, so a TriMesh's own arrays are carried over (transformed when a matrix applies) rather than
    the renderer's derived ones.
    """

    def __init__(self) -> None:
        self._matrix: dict[tuple, np.ndarray] = {}
        self.of: dict[int, tuple[Node, np.ndarray]] = {}

    def enter(self, node: Node, path: tuple, state: State) -> bool:
        if node.type_name == "TriMesh":
            self._matrix[path] = state.matrix.copy()
        return True

    def drawn(self, item, node: Node, path: tuple) -> None:
        if node.type_name == "TriMesh" and path in self._matrix:
            self.of[id(item)] = (node, self._matrix[path])


def _own_arrays(node: Node) -> dict[tuple[int, int], np.ndarray]:
    """A TriMesh's AttributeArrays by (attributeType, positionOfArray); damaged ones are left out."""
    out: dict[tuple[int, int], np.ndarray] = {}
    for child in node.children:
        if child.type_name == "AttributeArray":
            try:
                out.setdefault((int(child.fields["attributeType"]), int(child.fields["positionOfArray"])),
                               np.asarray(child.fields["values"], np.float64))
            except (KeyError, TypeError, ValueError):
                continue
    return out


class _Builder:
    """Makes TriMeshes for one target, sharing each converted texture between the meshes that use it."""

    def __init__(self, profile: Profile, report: ConversionReport, sources: _Sources):
        self.profile, self.report, self.sources = profile, report, sources
        self.arrays = profile.attribute_array_types or _DEFAULT_ARRAYS
        self.textures: dict[tuple[int, tuple[int, int]], Node] = {}
        self.triangles = 0

    def allowed(self, attr: str, position: int) -> bool:
        return (_ARRAY_CODE[attr], position) in self.arrays

    def trimesh(self, item: DrawItem) -> Node | None:
        path = _p(item.path)
        pts = np.asarray(item.points, np.float64)
        cells = np.asarray(item.cells, np.int64).reshape(-1, 3)
        rows = np.arange(len(cells))
        finite = np.isfinite(pts).all(axis=1)
        if not finite.all():
            rows = np.flatnonzero(finite[cells].all(axis=1))
            self.report.add("nonfinite-dropped", path, f"{len(cells) - len(rows)} triangle(s) with non-finite points left out")
            cells = cells[rows]
        if not len(cells):
            return None
        n = len(pts)
        normals = _rows(item.normals, n)
        uvs = _rows(item.uvs, n)
        if uvs is not None and item.uv_transform is not None:
            uvs = (np.hstack([uvs, np.ones((n, 1))]) @ np.asarray(item.uv_transform, np.float64))[:, :2]
        colors = _rows(item.point_colors, n)
        face_colors = item.cell_colors is not None and len(item.cell_colors) == len(item.cells)
        if _rows(item.point_opacity, n) is not None or (item.cell_opacity is not None and len(item.cell_opacity)):
            self.report.add("transparency-averaged", path, "per-vertex/per-face transparency written as one TransparencyColor")
        face_normals = None
        uv_kind = "ShadingUV"
        source = self.sources.of.get(id(item))
        if source is not None:
            node, matrix = source
            own = _own_arrays(node)
            identity = bool(np.array_equal(matrix, np.eye(4)))
            plain = item.point_parts is not None and np.array_equal(np.asarray(item.point_parts), np.arange(n))
            vn = own.get((_ARRAY_CODE["Normal"], _VERTEX))
            if plain and identity and normals is not None and vn is not None and vn.shape == (n, 3):
                normals = vn  # the file's own values (the renderer normalises them)
            fnorm = own.get((_ARRAY_CODE["Normal"], _FACE))
            parts = np.asarray(item.cell_parts, np.int64)[rows] if item.cell_parts is not None else None
            if fnorm is not None and fnorm.ndim == 2 and fnorm.shape[1] == 3 and parts is not None \
                    and len(parts) and 0 <= parts.min() and parts.max() < len(fnorm) and self.allowed("Normal", _FACE):
                face_normals = fnorm[parts] if identity else apply_vectors(matrix, fnorm[parts])
            if (_ARRAY_CODE["SurfaceUV"], _VERTEX) in own and (_ARRAY_CODE["ShadingUV"], _VERTEX) not in own:
                uv_kind = "SurfaceUV"
        corner_normals = None
        if normals is None and face_normals is None and self.allowed("Normal", _VERTEX):
            if item.interpolation == 0:  # flat shading: every corner takes its triangle's normal
                corner_normals = np.repeat(_face_normals(pts, cells), 3, axis=0)
                self.report.add("normals-computed", path, "flat shading: each triangle's normal written on its own vertices")
            else:
                normals = vertex_normals(pts, cells)
                self.report.add("normals-computed", path, "smooth vertex normals written (the file gives none)")
        corner_colors = None
        if face_colors:
            if not self.allowed("DiffuseColor", _VERTEX):
                self.report.add("attribute-dropped", path, "per-face DiffuseColor dropped")
            else:
                corner_colors = np.repeat(np.asarray(item.cell_colors, np.float64)[rows], 3, axis=0)
                self.report.add("face-attributes-split", path, "per-face DiffuseColor made per-vertex (vertices split)")
        if corner_normals is not None or corner_colors is not None:
            pts, cells, normals, uvs, colors, corner_normals, corner_colors = _split(
                pts, cells, normals, uvs, colors, corner_normals, corner_colors)
            normals = corner_normals if corner_normals is not None else normals
            colors = corner_colors if corner_colors is not None else colors
        if len(pts) > 0xFFFF_FFFF:
            raise TargetConversionError(f"{path}: {len(pts)} points are more than a TriMesh holds")
        arrays: list[Node] = []
        if face_normals is not None:
            arrays.append(_array("Normal", _FACE, face_normals))
        for attr, values in (("Normal", normals), ("DiffuseColor", colors), (uv_kind, uvs)):
            if values is None:
                continue
            if not self.allowed(attr, _VERTEX):
                self.report.add("attribute-dropped", path, f"per-vertex {attr} not read by {self.profile.name}")
                continue
            if attr == "DiffuseColor":
                values = np.clip(values, 0.0, 1.0)
            arrays.append(_array(attr, _VERTEX, values))
        vertex_arrays = [a for a in arrays if a.fields["positionOfArray"] == _VERTEX]
        n_vertex = len(vertex_arrays)
        fixed = dict(getattr(self.profile, "attribute_position_in_array", {}) or {})
        free = (i for i in range(n_vertex + len(fixed)) if i not in fixed.values())
        for a in vertex_arrays:  # the loader demands some slots (Normal at 0); the rest take the next free one
            code = int(a.fields["attributeType"])
            a.fields["positionInArray"] = fixed[code] if code in fixed else next(free)
        tris = np.ascontiguousarray(cells.astype(np.uint32))
        mesh = new("TriMesh", triangles=tris, points=np.ascontiguousarray(pts.astype(np.float32)),
                   numVertexAttributeTypes=n_vertex,
                   numTriangleAttributeTypes=int(face_normals is not None))
        mesh.children.extend(arrays)
        aset = self.attribute_set(item, path)
        if aset is not None:
            mesh.children.append(aset)
        self.triangles += len(cells)
        return mesh

    def attribute_set(self, item: DrawItem, path: str) -> Node | None:
        """DiffuseColor, grey TransparencyColor and the (converted) texture: what the mesh inherits, as its own."""
        kids: list[Node] = []
        allowed = self.profile.attribute_set_children
        if "DiffuseColor" in allowed:
            kids.append(new("DiffuseColor", diffuseColor=tuple(float(np.clip(v, 0, 1)) for v in item.material.diffuse)))
        if "TransparencyColor" in allowed:
            opacity = item.material.opacity
            op = _rows(item.point_opacity, len(item.points))
            if op is not None:
                opacity = float(np.mean(op))
            elif item.cell_opacity is not None and len(item.cell_opacity):
                opacity = float(np.mean(item.cell_opacity))
            if np.isfinite(opacity) and opacity < 1.0:
                a = float(np.clip(opacity, 0.0, 1.0))
                kids.append(new("TransparencyColor", transparency=(a, a, a)))
        if item.texture is not None and item.uvs is not None:
            shader = self.texture_shader(item, path)
            if shader is not None:
                kids.append(shader)
        elif item.texture is not None:
            self.report.add("texture-dropped", path, "textured object without UVs: texture dropped")
        return new("AttributeSet", children=kids) if kids else None

    def texture_shader(self, item: DrawItem, path: str) -> Node | None:
        wrap = (int(item.wrap[0]), int(item.wrap[1]))
        key = (id(item.texture), wrap)
        known = self.textures.get(key)
        if known is not None:
            return Ref(known)
        texture = _target_texture(item.texture, self.profile, self.report, path)
        if texture is None:
            return None
        shader = new("TextureShader", children=[texture])
        if "Shader" in self.profile.objects and wrap != (0, 0):
            shader.children.append(new("Shader", uBoundary=wrap[0], vBoundary=wrap[1]))
        self.textures[key] = shader
        return shader


def _rows(values, n: int) -> np.ndarray | None:
    """``values`` as float64 when it has one row per point (a draw item's optional per-point data), else None."""
    if values is None:
        return None
    a = np.asarray(values, np.float64)
    return a if a.ndim in (1, 2) and len(a) == n else None


def _face_normals(pts: np.ndarray, cells: np.ndarray) -> np.ndarray:
    tri = pts[cells]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(fn, axis=1, keepdims=True)
    return fn / np.where(length == 0, 1.0, length)


def _split(pts, cells, normals, uvs, colors, corner_normals, corner_colors):
    """Per-corner values made per-vertex: a vertex is duplicated once per distinct value it is used with.

    Vertices keep the file's order (first use wins), so an unsplit vertex keeps its index.  Returns the new
    points, triangles, per-vertex normals/uvs/colours, and the per-corner values as per-vertex ones.
    """
    flat = cells.reshape(-1)
    extra = [c for c in (corner_normals, corner_colors) if c is not None]
    key = np.column_stack([flat.astype(np.float64)] + extra)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    corner = first[order]
    pick = flat[corner]
    cells = rank[np.asarray(inverse).reshape(-1)].reshape(-1, 3)

    def take(values, index):
        return values[index] if values is not None else None

    return (pts[pick], cells, take(normals, pick), take(uvs, pick), take(colors, pick),
            take(corner_normals, corner), take(corner_colors, corner))


def _array(attr: str, position: int, values: np.ndarray) -> Node:
    width = ATTRIBUTE_ARRAY_TYPES[_ARRAY_CODE[attr]][1]
    v = np.ascontiguousarray(np.asarray(values, np.float32)[:, :width])
    return new("AttributeArray", attributeType=_ARRAY_CODE[attr], reserved=0, positionOfArray=position,
               positionInArray=0, useArrayFlag=0, values=v)


# ----------------------------------------------------------------------------- textures

def _target_texture(node: Node, profile: Profile, report: ConversionReport, path: str) -> Node | None:
    """The texture as the target reads it: an allowed pixel type, big-endian, one level, rowBytes = width x bpp."""
    name = node.type_name
    if name not in ("PixmapTexture", "MipmapTexture") or name not in profile.objects:
        kind = "PixmapTexture" if "PixmapTexture" in profile.objects else None
        if kind is None:
            report.add("texture-dropped", path, f"{name} not read by {profile.name}")
            return None
        name = kind
    f = node.fields
    try:
        if f.get("useMipmapping"):
            first = dict(f, useMipmapping=0)
            first["image"] = np.asarray(f["image"], np.uint8)[:int(f["rowBytes"]) * int(f["height"])]
            report.add("mipmaps-dropped", path, "mipmap chain dropped (the game reads the first level)")
            rgba = decode_image(Node(node.type, first))
        else:
            rgba = decode_image(node)
    except (PixelError, KeyError, ValueError, TypeError) as exc:
        report.add("texture-dropped", path, f"{name} could not be decoded ({exc}); texture dropped")
        return None
    source = PIXEL_TYPE_NAMES.get(int(f.get("pixelType", -1)), "?")
    target = source if source in profile.pixel_types else next(
        (t for t in _NEAREST.get(source, ()) if t in profile.pixel_types),
        next((t for t in ("ARGB32", "RGB32", "ARGB16", "RGB16") if t in profile.pixel_types), None))
    if target is None:
        report.add("texture-dropped", path, f"no pixel type of {profile.name} holds a {source} texture")
        return None
    if target.startswith("RGB") and (rgba[..., 3] < 255).any() and ("A" + target) in profile.pixel_types:
        target = "A" + target  # alpha kept
    t = CATALOGUE.lookup_name(name)
    if target == source and int(f.get("byteOrder", 0)) == 0 and int(f.get("bitOrder", 0)) == 0 and name == node.type_name:
        # already what the loader reads: the file's own bytes (unused bits and row padding as they were)
        keep = {k: v for k, v in f.items() if k in t.all_fields}
        if f.get("useMipmapping"):
            keep["useMipmapping"] = 0
            keep["image"] = np.asarray(f["image"], np.uint8)[:int(f["rowBytes"]) * int(f["height"])].copy()
        return new(name, **keep)
    fields = _encode(rgba, target)
    if target != source:
        report.add("texture-converted", path, f"{source} texture converted to {target} (rowBytes {fields['rowBytes']})")
    elif int(f.get("byteOrder", 0)) != 0:
        report.add("texture-converted", path, f"little-endian {source} texture written big-endian")
    keep = {k: v for k, v in fields.items() if k in t.all_fields}
    if name == "MipmapTexture":
        keep["useMipmapping"] = 0
    return new(name, **keep)


def _encode(rgba: np.ndarray, target: str) -> dict:
    """Big-endian pixels of ``target`` for (h, w, 4) RGBA (top row first), rows exactly width x bpp apart."""
    h, w = rgba.shape[:2]
    code = _PIXEL_TYPE_CODES[target]
    bpp = BYTES_PER_PIXEL[code]
    rgb = rgba[..., :3].astype(np.uint16)
    if bpp == 4:
        px = np.empty((h, w, 4), np.uint8)
        px[..., 0] = rgba[..., 3] if target == "ARGB32" else 255
        px[..., 1:4] = rgba[..., :3]
        image = px.reshape(-1)
    else:
        r, g, b = (rgb[..., 0] * 31 + 127) // 255, (rgb[..., 1] * 31 + 127) // 255, (rgb[..., 2] * 31 + 127) // 255
        v = (r << 10) | (g << 5) | b
        if target == "ARGB16":
            v |= np.where(rgba[..., 3] >= 128, 0x8000, 0).astype(np.uint16)
        image = v.astype(">u2").view(np.uint8).reshape(-1)
    return {"width": w, "height": h, "rowBytes": w * bpp, "pixelSize": bpp * 8, "pixelType": code,
            "bitOrder": 0, "byteOrder": 0, "image": np.ascontiguousarray(image)}

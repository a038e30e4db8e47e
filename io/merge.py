"""Merge an edited glTF/GLB export back into the 3DMF file it came from (``3dmf merge``).

The Blender round trip: export a game model, edit a mesh or a texture, and bring the edit back with the
rest of the file exactly as it was.  Every node the exporter wrote names its 3DMF object in ``extras``
(``{"3dmf_path": "0/m3", "3dmf_type": "TriMesh"}``).  What counts as an edit is decided against a fresh
export of the original made by the same exporter, not against the file's own values, so exporter
conventions (world-space positions or node matrices, v flipped, computed normals, colours, PNG pixels) need
no restating here and nothing the user did not touch is rewritten: a vertex whose exported values are
unchanged keeps its original float32 values bit for bit, and an object with no changed value is not
touched at all, so its bytes in the output are the original's.

Changed values go back through the model's commands (:class:`~threedmf.model.commands.SetArrayElements`,
``SetFields``, ``replace_texture``) pushed as one step on a :class:`~threedmf.model.history.History`, so
stored bounding boxes and counts stay true and the editor can undo a merge.  Positions are mapped from the
glTF world (the node's matrix chain times its positions) back into the object's own coordinates with the
inverse of the 3DMF transform in force where it is drawn; normals by the inverse transpose.  Same topology
(same vertex count and triangles as the export): edited in place.  Different topology: the TriMesh's
points, triangles and vertex attribute arrays are replaced, and the report says so.  Only TriMesh
geometry is merged; an edit of another type is reported as a loss ("not-merged").

Pure Python + numpy (+ pygltflib and Pillow, loaded when called); no Qt, no VTK.
"""
from __future__ import annotations

import base64
import io as _io
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .interop import InteropError, LossReport

if TYPE_CHECKING:  # pragma: no cover
    from threedmf.model.document import Document
    from threedmf.model.history import History

__all__ = ["merge_into", "merge_file", "GltfData", "load_gltf"]

_COMPONENTS = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_TRIANGLES = 4

# AttributeArray attributeType codes (catalogue ATTRIBUTE_ARRAY_TYPES) that a glTF vertex attribute maps to
_SURFACE_UV, _SHADING_UV, _NORMAL, _DIFFUSE = 1, 2, 3, 5
_VERTEX = 2  # positionOfArray of vertex arrays


# ------------------------------------------------------------------------------------------------------
# Reading glTF: just what a merge needs, every bound checked (an edited file may come from any tool)


@dataclass
class Primitive:
    """One triangle primitive of a node, decoded: positions in the node's space, indices, attributes."""

    positions: np.ndarray  # (n, 3) float32 as stored
    indices: np.ndarray  # (m, 3) int64
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None  # as stored (v down, glTF's convention)
    colors: np.ndarray | None = None  # (n, 3 or 4) float
    image: int | None = None  # index of the base colour texture's image


@dataclass
class GltfData:
    """A parsed glTF/GLB: node world matrices (row-vector convention, ``p @ M``) and the nodes by 3DMF path."""

    gltf: Any
    folder: str
    blob: bytes | None
    world: dict[int, np.ndarray] = field(default_factory=dict)
    by_path: dict[str, list[int]] = field(default_factory=dict)
    _buffers: dict[int, bytes] = field(default_factory=dict)
    _images: dict[int, np.ndarray] = field(default_factory=dict)

    # -- raw data
    def buffer(self, index: int) -> bytes:
        if index not in self._buffers:
            buffers = self.gltf.buffers or []
            if not 0 <= index < len(buffers):
                raise InteropError(f"buffer {index} does not exist")
            uri = buffers[index].uri
            if uri is None:
                if self.blob is None:
                    raise InteropError(f"buffer {index} has no data (no uri and no GLB binary chunk)")
                data = self.blob
            else:
                data = self._uri(uri)
            self._buffers[index] = data
        return self._buffers[index]

    def _uri(self, uri: str) -> bytes:
        if uri.startswith("data:"):
            try:
                return base64.b64decode(uri.split(",", 1)[1])
            except (IndexError, ValueError):
                raise InteropError("a data: URI is not valid base64") from None
        from urllib.parse import unquote

        path = os.path.join(self.folder, unquote(uri))
        try:
            with open(path, "rb") as f:
                return f.read()
        except OSError as exc:
            raise InteropError(f"cannot read {uri!r} beside the glTF file ({exc.strerror or exc})") from None

    def view(self, index: int) -> tuple[bytes, int, int, int | None]:
        views = self.gltf.bufferViews or []
        if not 0 <= index < len(views):
            raise InteropError(f"bufferView {index} does not exist")
        v = views[index]
        data = self.buffer(v.buffer)
        start, length = v.byteOffset or 0, v.byteLength or 0
        if start < 0 or length < 0 or start + length > len(data):
            raise InteropError(f"bufferView {index} lies outside its buffer")
        return data, start, length, v.byteStride

    def accessor(self, index: int) -> np.ndarray:
        accessors = self.gltf.accessors or []
        if not 0 <= index < len(accessors):
            raise InteropError(f"accessor {index} does not exist")
        a = accessors[index]
        kind, width, count = _COMPONENTS.get(a.componentType), _WIDTH.get(a.type), int(a.count or 0)
        if kind is None or width is None:
            raise InteropError(f"accessor {index} has an unknown component type or shape")
        if getattr(a, "sparse", None) is not None:
            raise InteropError(f"accessor {index} is sparse (not supported for merging)")
        dtype = np.dtype(kind)
        if a.bufferView is None:
            return np.zeros((count, width), dtype)
        data, start, length, stride = self.view(a.bufferView)
        offset = start + (a.byteOffset or 0)
        stride = stride or width * dtype.itemsize
        end = offset + (stride * (count - 1) + width * dtype.itemsize if count else 0)
        if count < 0 or end > start + length:
            raise InteropError(f"accessor {index} reads past its bufferView")
        out = np.ndarray((count, width), dtype, buffer=data, offset=offset, strides=(stride, dtype.itemsize)).copy()
        if a.normalized and dtype.kind in "iu":
            info = np.iinfo(dtype)
            out = np.maximum(out.astype(np.float64) / info.max, -1.0).astype(np.float32)
        return out

    def image(self, index: int) -> np.ndarray:
        """The image as RGBA uint8 (top row first)."""
        if index not in self._images:
            images = self.gltf.images or []
            if not 0 <= index < len(images):
                raise InteropError(f"image {index} does not exist")
            im = images[index]
            if im.bufferView is not None:
                data, start, length, _ = self.view(im.bufferView)
                raw = data[start:start + length]
            elif im.uri:
                raw = self._uri(im.uri)
            else:
                raise InteropError(f"image {index} has no data")
            from PIL import Image

            try:
                with Image.open(_io.BytesIO(raw)) as pic:
                    self._images[index] = np.asarray(pic.convert("RGBA"), np.uint8)
            except Exception as exc:  # noqa: BLE001 - a damaged PNG is one line
                raise InteropError(f"image {index} cannot be decoded ({type(exc).__name__}: {exc})") from None
        return self._images[index]

    # -- meshes
    def primitive(self, node_index: int) -> Primitive | None:
        """The node's one triangle primitive (None when it has no mesh or none of triangles)."""
        node = self.gltf.nodes[node_index]
        meshes = self.gltf.meshes or []
        if node.mesh is None or not 0 <= node.mesh < len(meshes):
            return None
        prims = [p for p in meshes[node.mesh].primitives if (p.mode if p.mode is not None else _TRIANGLES) == _TRIANGLES]
        if len(prims) != 1:
            return None
        p = prims[0]
        attrs = p.attributes
        if attrs.POSITION is None:
            return None
        positions = self.accessor(attrs.POSITION).astype(np.float32, copy=False)
        n = len(positions)
        if p.indices is not None:
            flat = self.accessor(p.indices).reshape(-1).astype(np.int64)
        else:
            flat = np.arange(n, dtype=np.int64)
        if len(flat) % 3 or (len(flat) and (flat.min() < 0 or flat.max() >= n)):
            raise InteropError(f"node {node_index}: triangle indices are not whole triangles of its vertices")

        def optional(index):
            if index is None:
                return None
            arr = self.accessor(index)
            if len(arr) != n:
                raise InteropError(f"node {node_index}: an attribute holds {len(arr)} values for {n} vertices")
            return arr.astype(np.float32, copy=False)

        image = None
        materials = self.gltf.materials or []
        if p.material is not None and 0 <= p.material < len(materials):
            pbr = materials[p.material].pbrMetallicRoughness
            tex = getattr(pbr, "baseColorTexture", None) if pbr is not None else None
            textures = self.gltf.textures or []
            if tex is not None and 0 <= tex.index < len(textures):
                image = textures[tex.index].source
        return Primitive(positions, flat.reshape(-1, 3), optional(attrs.NORMAL), optional(attrs.TEXCOORD_0),
                         optional(attrs.COLOR_0), image)


def _node_matrix(node) -> np.ndarray:
    """The node's local matrix, column-vector convention (glTF's)."""
    if node.matrix is not None and len(node.matrix) == 16:
        return np.asarray(node.matrix, np.float64).reshape(4, 4).T  # stored column-major
    m = np.eye(4)
    if node.scale is not None:
        m = np.diag([*map(float, node.scale), 1.0]) @ m
    if node.rotation is not None:
        x, y, z, w = map(float, node.rotation)
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        rot = np.eye(4)
        rot[:3, :3] = r
        m = rot @ m
    if node.translation is not None:
        t = np.eye(4)
        t[:3, 3] = [float(v) for v in node.translation]
        m = t @ m
    return m


def load_gltf(source: str | os.PathLike | bytes, folder: str = "") -> GltfData:
    """Parse a .glb/.gltf file (or GLB bytes) and work out every node's world matrix and 3DMF path."""
    import pygltflib

    try:
        if isinstance(source, (bytes, bytearray)):
            gltf = pygltflib.GLTF2.load_from_bytes(bytes(source))
        else:
            path = os.fspath(source)
            folder = os.path.dirname(os.path.abspath(path))
            with open(path, "rb") as f:
                head = f.read(4)
            gltf = pygltflib.GLTF2.load_binary(path) if head == b"glTF" else pygltflib.GLTF2.load(path)
    except OSError as exc:
        raise InteropError(f"cannot read {source!s}: {exc.strerror or exc}") from None
    except Exception as exc:  # noqa: BLE001 - malformed JSON or chunks: one line
        raise InteropError(f"not a readable glTF/GLB file ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})") from None
    if gltf is None:
        raise InteropError("not a readable glTF/GLB file")
    blob = gltf.binary_blob() if hasattr(gltf, "binary_blob") else None
    data = GltfData(gltf, folder, blob)
    nodes = gltf.nodes or []
    parent: dict[int, int] = {}
    for i, n in enumerate(nodes):
        for c in n.children or []:
            if 0 <= c < len(nodes) and c != i:
                parent.setdefault(c, i)

    def world(i: int, depth: int = 0) -> np.ndarray:
        if i in data.world:
            return data.world[i]
        if depth > 256:
            raise InteropError("the node hierarchy is cyclic or too deep")
        local = _node_matrix(nodes[i])
        col = world(parent[i], depth + 1).T @ local if i in parent else local
        data.world[i] = col.T  # row-vector convention, as threedmf.model.scene.transforms uses
        return data.world[i]

    for i, n in enumerate(nodes):
        world(i)
        extras = n.extras if isinstance(n.extras, dict) else {}
        path = extras.get("3dmf_path")
        if isinstance(path, str):
            data.by_path.setdefault(path, []).append(i)
    return data


# ------------------------------------------------------------------------------------------------------
# The merge


def _apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    from threedmf.model.scene.transforms import apply

    return apply(matrix, np.asarray(points, np.float64))


def _apply_vectors(matrix: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    from threedmf.model.scene.transforms import apply_vectors

    return apply_vectors(matrix, np.asarray(vectors, np.float64))


def _rows_changed(a: np.ndarray | None, b: np.ndarray | None) -> np.ndarray | None:
    """Rows where b's values differ from a's, bit for bit (None when b has no such attribute)."""
    if b is None:
        return None
    if a is None or a.shape != b.shape:
        return np.arange(len(b))
    return np.nonzero(np.any(a.view(np.uint32) != b.view(np.uint32), axis=1))[0] if a.dtype == np.float32 == b.dtype \
        else np.nonzero(np.any(a != b, axis=1))[0]


def _last_per_vertex(vertices: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unique vertex numbers, the last glTF row naming each): duplicated vertices take the last value."""
    rev_v = vertices[::-1]
    uniq, first = np.unique(rev_v, return_index=True)
    return uniq, rows[::-1][first]


class _Context:
    """What the merge works with: the 3DMF document, its scene and transforms, the two exports."""

    def __init__(self, doc: "Document", edited: GltfData, reference: GltfData):
        from threedmf.model.paths import format_path
        from threedmf.model.scene import Hooks, walk

        matrices: dict[tuple, np.ndarray] = {}

        class _Matrices(Hooks):
            def enter(self, node, path, state):
                matrices[tuple(path)] = state.matrix.copy()
                return True

        self.doc = doc
        self.scene = walk(doc, _Matrices())
        self.matrices = matrices
        self.items = {}
        for item in self.scene.items:
            self.items.setdefault(format_path(item.path), item)
        self.edited = edited
        self.reference = reference
        self.commands: list = []
        self.merged_objects: dict[int, tuple] = {}  # id(node) -> (the path that merged it, its glTF mesh)
        self.textures: dict[int, np.ndarray] = {}  # id(texture node) -> the pixels given to it
        self._texture_paths: dict[int, tuple] | None = None

    def texture_path(self, texture) -> tuple | None:
        if self._texture_paths is None:
            self._texture_paths = {}
            for path, node in self.doc.walk():
                self._texture_paths.setdefault(id(node), tuple(path))
        return self._texture_paths.get(id(texture))


def merge_into(doc: "Document", edited: str | os.PathLike | GltfData, history: "History | None" = None,
               name: str | None = None) -> LossReport:
    """Write the edits of ``edited`` (a glTF/GLB exported from ``doc`` and changed elsewhere) into ``doc``.

    The changes are one step on ``history`` (a new History when None).  Returns the report: counts of
    merged objects, replaced meshes and textures, and a loss for every edit that could not be merged.
    Raises :class:`InteropError` (one line) for a file that cannot be read."""
    from threedmf.model.commands import Batch, CommandError
    from threedmf.model.history import History

    from .interop import export_document

    data = edited if isinstance(edited, GltfData) else load_gltf(edited)
    if not data.by_path:
        raise InteropError("the glTF file names no 3DMF objects (no node extras with 3dmf_path): "
                           "was it exported by 3dmf export?")
    base = name or (os.path.splitext(os.path.basename(doc.path))[0] if getattr(doc, "path", None) else "original")
    ref_export = export_document(doc, "glb", base)
    reference = load_gltf(ref_export.files[ref_export.main_name])
    ctx = _Context(doc, data, reference)
    report = LossReport(input=str(edited) if not isinstance(edited, GltfData) else "", counts={})
    counts = {"objects": 0, "textures": 0, "replaced": 0}
    for path in sorted(data.by_path):
        _merge_path(ctx, path, report, counts)
    if ctx.commands:
        history = history if history is not None else History(doc)
        try:
            history.push(Batch(ctx.commands, text="Merge edited glTF"))
        except CommandError as exc:
            raise InteropError(f"the merge was refused ({exc}); nothing was changed") from None
    report.counts = {"objects": counts["objects"], "textures": counts["textures"]}
    if counts["replaced"]:
        report.counts["replaced meshes"] = counts["replaced"]
    return report


def merge_file(original: str | os.PathLike, edited: str | os.PathLike, output: str | os.PathLike) -> LossReport:
    """Read ``original``, merge ``edited`` into it and write ``output`` safely (in the original's encoding)."""
    from . import read, write

    doc = read(original)
    report = merge_into(doc, edited)
    write(doc, output, inputs=(original, edited))
    report.output = os.fspath(output)
    return report


def _merge_path(ctx: _Context, path: str, report: LossReport, counts: dict) -> None:
    edited_nodes = ctx.edited.by_path[path]
    ref_nodes = ctx.reference.by_path.get(path)
    item = ctx.items.get(path)
    if not ref_nodes or item is None:
        report.add("not-merged", path, "names no drawn object of the original file")
        return
    ref_node, edit_node = ref_nodes[0], edited_nodes[0]
    if len(edited_nodes) > 1:
        report.add("not-merged", path, f"{len(edited_nodes)} nodes name this object; only the first is merged")
    a = ctx.reference.primitive(ref_node)
    b = ctx.edited.primitive(edit_node)
    if a is None or b is None:
        if (a is None) != (b is None):
            report.add("not-merged", path, "its triangle mesh was removed or added in the edit")
        return
    from threedmf.model.commands import _target

    obj = _target(ctx.doc.node_at(item.path))
    na, nb = ctx.reference.world[ref_node], ctx.edited.world[edit_node]
    moved = not np.array_equal(na, nb)
    same_topology = len(a.positions) == len(b.positions) and np.array_equal(a.indices, b.indices)
    changed = {
        "positions": np.arange(len(b.positions)) if moved or not same_topology else _rows_changed(a.positions, b.positions),
        "normals": _rows_changed(a.normals, b.normals) if not moved else (None if b.normals is None else np.arange(len(b.positions))),
        "uvs": _rows_changed(a.uvs, b.uvs),
        "colors": _rows_changed(a.colors, b.colors),
    }
    geometry_changed = not same_topology or any(r is not None and len(r) for r in changed.values())
    texture_rgba = _edited_texture(ctx, a, b)
    if not geometry_changed and texture_rgba is None:
        return
    if obj.type_name != "TriMesh":
        report.add("not-merged", path, f"edits of a {obj.type_name} are not merged (only TriMesh geometry is)")
        return
    mesh_b = ctx.edited.gltf.nodes[edit_node].mesh
    if id(obj) in ctx.merged_objects:
        first_path, first_mesh = ctx.merged_objects[id(obj)]
        if first_mesh == mesh_b and not moved:
            return  # another use of the same shared mesh: merged once already
        report.add("not-merged", path, f"the same TriMesh is drawn at {first_path}, which was "
                                       "merged first; this instance's edits are left out")
        return
    matrix = ctx.matrices.get(tuple(item.path))
    if matrix is None or not np.all(np.isfinite(matrix)) or abs(np.linalg.det(matrix[:3, :3])) < 1e-300:
        report.add("not-merged", path, "its 3DMF transform cannot be inverted")
        return
    if moved and sum(1 for n in ctx.edited.gltf.nodes if n.mesh == mesh_b) > 1:
        report.add("not-merged", path, "a node sharing its mesh with others was moved; transforms are not merged")
        return
    if geometry_changed:
        # how the export relates to the file: its world positions must be the 3DMF world positions
        vmap = _vertex_map(item, a)
        if vmap is None or not _export_matches(item, a, na, vmap):
            report.add("not-merged", path, "the export's coordinates do not match the file's drawn points "
                                           "(was it exported from this file?)")
            return
        inverse = np.linalg.inv(matrix)
        if same_topology:
            ok = _merge_in_place(ctx, path, item, obj, a, b, nb, inverse, changed, vmap, report)
        else:
            ok = _replace_mesh(ctx, path, item, obj, b, nb, inverse, report)
            if ok:
                counts["replaced"] += 1
        if not ok:
            return
    if texture_rgba is not None:
        _merge_texture(ctx, path, item, texture_rgba, report, counts)
    ctx.merged_objects[id(obj)] = (path, mesh_b)
    counts["objects"] += 1


def _vertex_map(item, a: Primitive) -> np.ndarray | None:
    """For each vertex of the reference export, the draw item's point it was written from (-1: none).

    The exporter writes an item's triangles in order, corner by corner, but may give faces their own
    vertices (crease normals, per-face colours), so the map comes from the two triangle lists."""
    cells = np.asarray(item.cells, np.int64)
    if item.kind != "triangles" or cells.shape != a.indices.shape:
        return None
    out = np.full(len(a.positions), -1, np.int64)
    out[a.indices.reshape(-1)] = cells.reshape(-1)
    return out


def _export_matches(item, a: Primitive, na: np.ndarray, vmap: np.ndarray) -> bool:
    """Whether the reference export's vertices are the draw item's points in world space."""
    used = vmap >= 0
    world = _apply(na, a.positions[used])
    points = np.asarray(item.points, np.float64)[vmap[used]]
    scale = max(1.0, float(np.abs(points).max()) if len(points) else 1.0)
    return bool(np.allclose(world, points, rtol=0, atol=1e-5 * scale, equal_nan=True))


def _vertex_array(obj, attribute_types: tuple[int, ...]) -> int | None:
    """Index in ``obj.children`` of its vertex AttributeArray of one of these types."""
    for i, child in enumerate(obj.children):
        if (child.type_name == "AttributeArray" and child.fields.get("positionOfArray") == _VERTEX
                and child.fields.get("attributeType") in attribute_types):
            return i
    return None


def _merge_in_place(ctx, path, item, obj, a: Primitive, b: Primitive, nb, inverse, changed, vmap, report) -> bool:
    from threedmf.model.commands import SetArrayElements

    point_parts = np.asarray(item.point_parts, np.int64)
    parts = np.where(vmap >= 0, point_parts[np.maximum(vmap, 0)], -1)  # export vertex -> TriMesh vertex
    n_points = int(obj.fields.get("numPoints", len(obj.fields.get("points", ()))))
    if len(parts) and parts.max() >= n_points:
        report.add("not-merged", path, "its exported vertices cannot be traced back to the TriMesh's points")
        return False
    obj_path = tuple(item.path)

    def traced(rows: np.ndarray) -> np.ndarray:
        return rows[parts[rows] >= 0]  # vertices no triangle uses were written from nothing of the file

    rows = changed["positions"]
    if rows is not None and len(rows):
        rows = traced(rows)
        vertices, rows = _last_per_vertex(parts[rows], rows)
        local = _apply(inverse, _apply(nb, b.positions[rows]))
        ctx.commands.append(SetArrayElements(obj_path, "points", vertices, local.astype(np.float32)))
    for key, types, convert in (("normals", (_NORMAL,), lambda r: _normals_back(nb, inverse, b.normals[r])),
                                ("uvs", (_SURFACE_UV, _SHADING_UV), lambda r: _uvs_back(b.uvs[r])),
                                ("colors", (_DIFFUSE,), lambda r: np.clip(b.colors[r, :3], 0.0, 1.0))):
        rows = changed[key]
        if rows is None or not len(rows):
            continue
        rows = traced(rows)
        index = _vertex_array(obj, types)
        if index is None:
            report.add("not-merged", path, f"edited {key} are not merged: the TriMesh has no vertex {key} array")
            continue
        if key != "normals" and not _exported_from_vertices(key, item, a, vmap):
            what = "a baked ShaderUVTransform" if key == "uvs" else "face colours or inherited attributes"
            report.add("not-merged", path, f"edited {key} are not merged: the export's {key} come from {what}, "
                                           "not from the TriMesh's vertex array")
            continue
        vertices, rows = _last_per_vertex(parts[rows], rows)
        values = convert(rows).astype(np.float32)
        before, after = getattr(a, key), getattr(b, key)
        stored = obj.children[index].fields.get("values")
        if key != "normals" and before is not None and before.shape == after.shape and isinstance(stored, np.ndarray):
            # a component the edit left alone (u of a v-only edit, red of a blue-only one) keeps its file value
            width = min(values.shape[1], stored.shape[1] if stored.ndim == 2 else 0)
            same = (before[rows, :width].view(np.uint32) == after[rows, :width].view(np.uint32))
            values[:, :width] = np.where(same, stored[vertices, :width], values[:, :width])
        ctx.commands.append(SetArrayElements(obj_path + (f"c{index}",), "values", vertices, values))
    return True


def _exported_from_vertices(key: str, item, a: Primitive, vmap: np.ndarray) -> bool:
    """Whether the reference export's UVs/colours are the draw item's per-point values (v flipped for UVs)."""
    used = vmap >= 0
    if key == "uvs":
        source, exported = item.uvs, None if a.uvs is None else _uvs_back(a.uvs[used])
    else:
        source, exported = item.point_colors, None if a.colors is None else a.colors[used, :3]
    if source is None or exported is None or getattr(item, "cell_colors", None) is not None and key == "colors":
        return False
    expected = np.asarray(source, np.float64)[vmap[used]][:, :exported.shape[1]]
    return bool(np.allclose(exported, expected, rtol=0, atol=1e-5, equal_nan=True))


def _normals_back(nb: np.ndarray, inverse: np.ndarray, normals: np.ndarray) -> np.ndarray:
    world = _apply_vectors(nb, normals)
    local = _apply_vectors(inverse, world)
    length = np.linalg.norm(local, axis=1, keepdims=True)
    return np.divide(local, length, out=np.zeros_like(local), where=length > 0)


def _uvs_back(uvs: np.ndarray) -> np.ndarray:
    out = np.asarray(uvs, np.float64)[:, :2].copy()
    out[:, 1] = 1.0 - out[:, 1]  # glTF's v runs down the image, 3DMF's up
    return out


def _replace_mesh(ctx, path, item, obj, b: Primitive, nb, inverse, report) -> bool:
    """A different topology: new points and triangles, vertex arrays refilled, triangle/edge arrays dropped."""
    from threedmf.model.commands import Delete, SetFields

    obj_path = tuple(item.path)
    local = _apply(inverse, _apply(nb, b.positions)).astype(np.float32)
    n = len(local)
    commands = [SetFields(obj_path, {"points": local, "numPoints": n, "triangles": b.indices.astype(np.uint32),
                                     "numTriangles": len(b.indices),
                                     "edges": np.zeros((0, 4), np.uint32) if "edges" in obj.fields else obj.fields.get("edges"),
                                     "numEdges": 0}, text="Replace mesh")]
    drop: list[int] = []
    kept_vertex = 0
    values = {_NORMAL: None if b.normals is None else _normals_back(nb, inverse, b.normals),
              _SURFACE_UV: None if b.uvs is None else _uvs_back(b.uvs),
              _DIFFUSE: None if b.colors is None else np.clip(b.colors[:, :3], 0.0, 1.0)}
    values[_SHADING_UV] = values[_SURFACE_UV]
    for i, child in enumerate(obj.children):
        if child.type_name != "AttributeArray":
            continue
        kind, where = child.fields.get("attributeType"), child.fields.get("positionOfArray")
        new = values.get(kind) if where == _VERTEX else None
        if new is None:
            drop.append(i)
            what = {0: "triangle", 1: "edge", 2: "vertex"}.get(where, "?")
            report.add("attribute-dropped", path, f"a {what} attribute array (type {kind}) does not fit the new topology")
        else:
            commands.append(SetFields(obj_path + (f"c{i}",), {"values": new.astype(np.float32), "positionInArray": kept_vertex}))
            kept_vertex += 1
    for i in reversed(drop):
        commands.append(Delete(obj_path + (f"c{i}",)))
    counts = {"numTriangleAttributeTypes": 0, "numEdgeAttributeTypes": 0, "numVertexAttributeTypes": kept_vertex}
    commands.append(SetFields(obj_path, {k: v for k, v in counts.items() if k in obj.fields}))
    ctx.commands.extend(commands)
    report.add("mesh-replaced", path, f"the topology changed ({len(item.points):,} -> {n:,} vertices, "
                                      f"{len(b.indices):,} triangles): the TriMesh was replaced")
    return True


def _edited_texture(ctx: _Context, a: Primitive, b: Primitive) -> np.ndarray | None:
    """The edited base colour image when its pixels differ from the reference export's (else None)."""
    if b.image is None or a.image is None:
        return None
    new = ctx.edited.image(b.image)
    old = ctx.reference.image(a.image)
    if new.shape == old.shape and np.array_equal(new, old):
        return None
    return new


def _merge_texture(ctx: _Context, path: str, item, rgba: np.ndarray, report: LossReport, counts: dict) -> None:
    from threedmf.model.commands import replace_texture

    texture = item.texture
    where = ctx.texture_path(texture) if texture is not None else None
    if where is None:
        report.add("not-merged", path, "its edited texture has no PixmapTexture/MipmapTexture to go into")
        return
    done = ctx.textures.get(id(texture))
    if done is not None:
        if not (done.shape == rgba.shape and np.array_equal(done, rgba)):
            report.add("not-merged", path, "its texture is shared with an object merged first, which edited it differently")
        return
    ctx.textures[id(texture)] = rgba
    opaque = bool((rgba[..., 3] == 255).all())
    ctx.commands.append(replace_texture(where, rgba[..., :3] if opaque else rgba))
    counts["textures"] += 1

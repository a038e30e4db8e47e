"""glTF 2.0 / GLB to 3DMF: nodes become DisplayGroups with transforms, primitives TriMeshes.

pygltflib parses the JSON (and the GLB container); accessors are decoded here with numpy, with every
offset, stride and count checked against the buffer before a view is made, so a damaged file is a
one-line :class:`~threedmf.io.interop.InteropError`, not a traceback or a huge allocation.

Conventions undone: glTF's v = 0 is the image's top row, 3DMF's the bottom row, so v becomes 1 - v;
glTF matrices are column-major column-vector matrices, which read row-major are exactly 3DMF's
row-vector Matrix; a node's T * R * S becomes Translate, Quaternion, Scale in file order (3DMF applies
the last transform first).  Materials: baseColorFactor -> DiffuseColor (+ alpha -> TransparencyColor),
KHR_materials_specular -> SpecularColor (roughness -> SpecularControl, inverting the exporter's rule),
emissiveFactor -> EmissiveColor, baseColorTexture -> TextureShader with the sampler's wrap modes and
KHR_texture_transform as a ShaderUVTransform.
"""
from __future__ import annotations

import base64
import math
import os
import struct
import urllib.parse
import warnings

import numpy as np

from . import import_build as build
from .import_images import decode_image_bytes, load_image_file
from .interop import InteropError, LossReport

_COMPONENT = {5120: "i1", 5121: "u1", 5122: "i2", 5123: "u2", 5125: "u4", 5126: "f4"}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_WRAP = {10497: 0, 33071: 1, 33648: 2, None: 0}  # REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT -> Shader boundary
_MODES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP", 4: "TRIANGLES", 5: "TRIANGLE_STRIP", 6: "TRIANGLE_FAN"}
MAX_NODE_DEPTH = 200


class _Reader:
    def __init__(self, path: str, report: LossReport):
        import pygltflib

        self.path, self.report = path, report
        self.name = os.path.basename(path)
        self.folder = os.path.dirname(os.path.abspath(path))
        with open(path, "rb") as fh:
            head = fh.read(12)
        if head[:4] == b"glTF":
            version, length = struct.unpack_from("<II", head.ljust(12, b"\0"), 4)
            if version != 2:
                raise InteropError(f"{self.name}: GLB container version {version} (only glTF 2.0 is read)")
            if length != os.path.getsize(path):
                raise InteropError(f"{self.name}: GLB header says {length:,} bytes, the file has {os.path.getsize(path):,}")
        try:
            with warnings.catch_warnings(record=True) as said:
                warnings.simplefilter("always")
                if head[:4] == b"glTF":
                    self.gl = pygltflib.GLTF2().load_binary(path)
                else:
                    self.gl = pygltflib.GLTF2().load_json(path)
        except Exception as exc:  # pygltflib reports damage with many exception kinds
            raise InteropError(f"{self.name}: not a readable glTF file ({type(exc).__name__}: {exc})"[:400]) from None
        for w in said[:20]:
            report.add("gltf-warning", "", str(w.message).split(". Please open an issue")[0][:200])
        _check_types(self.gl, self.name)
        if self.gl is None:
            raise InteropError(f"{self.name}: not a readable glTF file")
        self.buffers: dict[int, bytes] = {}
        self.materials: dict[int, build.Material | None] = {}
        self.images: dict[int, np.ndarray | None] = {}

    # -- data --------------------------------------------------------------------------------------
    def buffer(self, i: int) -> bytes:
        if i in self.buffers:
            return self.buffers[i]
        bufs = self.gl.buffers or []
        if not 0 <= i < len(bufs):
            raise InteropError(f"{self.name}: buffer {i} does not exist")
        b = bufs[i]
        if b.uri is None:
            data = self.gl.binary_blob() or b""
        else:
            data = self.uri_bytes(b.uri, f"buffer {i}")
            if data is None:
                raise InteropError(f"{self.name}: buffer {i} ({b.uri[:60]}) not found")
        self.buffers[i] = data
        return data

    def uri_bytes(self, uri: str, what: str) -> bytes | None:
        if uri.startswith("data:"):
            head, _, payload = uri.partition(",")
            try:
                return base64.b64decode(payload, validate=False) if head.endswith(";base64") else \
                    urllib.parse.unquote_to_bytes(payload)
            except ValueError:
                raise InteropError(f"{self.name}: {what} has a damaged data: URI") from None
        rel = urllib.parse.unquote(uri)
        full = os.path.normpath(os.path.join(self.folder, rel))
        try:
            with open(full, "rb") as fh:
                return fh.read()
        except OSError:
            return None

    def view(self, i: int) -> tuple[bytes, int, int, int | None]:
        views = self.gl.bufferViews or []
        if not 0 <= i < len(views):
            raise InteropError(f"{self.name}: bufferView {i} does not exist")
        v = views[i]
        data = self.buffer(int(v.buffer))
        off, length = int(v.byteOffset or 0), int(v.byteLength or 0)
        if off < 0 or length < 0 or off + length > len(data):
            raise InteropError(f"{self.name}: bufferView {i} ({off}+{length}) runs past its buffer ({len(data)} bytes)")
        return data, off, length, v.byteStride

    def accessor(self, i: int | None, what: str) -> np.ndarray:
        accs = self.gl.accessors or []
        if i is None or not 0 <= int(i) < len(accs):
            raise InteropError(f"{self.name}: {what} names accessor {i}, which does not exist")
        a = accs[int(i)]
        kind = _COMPONENT.get(a.componentType)
        width = _WIDTH.get(a.type)
        if kind is None or width is None:
            raise InteropError(f"{self.name}: accessor {i} has component type {a.componentType} / type {a.type}")
        count = build.check_count(int(a.count or 0), f"{self.name}: accessor {i}")
        if a.sparse is not None:
            raise InteropError(f"{self.name}: accessor {i} is sparse (not supported)")
        dt = np.dtype("<" + kind)
        if a.bufferView is None:
            return np.zeros((count, width), dt)
        data, off, length, stride = self.view(int(a.bufferView))
        elem = dt.itemsize * width
        stride = int(stride or elem)
        start = int(a.byteOffset or 0)
        if stride < elem or start < 0:
            raise InteropError(f"{self.name}: accessor {i} has stride {stride} for {elem}-byte elements")
        need = start + (stride * (count - 1) + elem if count else 0)
        if need > length:
            raise InteropError(f"{self.name}: accessor {i} needs {need} bytes of its {length}-byte bufferView")
        if not count:
            return np.zeros((0, width), dt)
        raw = np.frombuffer(data, np.uint8, need - start, off + start)
        rows = np.lib.stride_tricks.as_strided(raw, shape=(count, elem), strides=(stride, 1))
        out = np.ascontiguousarray(rows).view(dt).reshape(count, width)
        if a.normalized and kind != "f4":
            top = float(np.iinfo(dt).max)
            out = np.maximum(out.astype(np.float64) / top, -1.0)
        return out

    # -- materials -----------------------------------------------------------------------------------
    def image(self, i: int) -> np.ndarray | None:
        if i in self.images:
            return self.images[i]
        imgs = self.gl.images or []
        result = None
        if not 0 <= i < len(imgs):
            self.report.add("texture-missing", "", f"image {i} does not exist")
        else:
            im = imgs[i]
            if im.bufferView is not None:
                data, off, length, _ = self.view(int(im.bufferView))
                result = decode_image_bytes(data[off:off + length], self.report, f"image {i}")
            elif im.uri:
                if im.uri.startswith("data:"):
                    data = self.uri_bytes(im.uri, f"image {i}")
                    result = decode_image_bytes(data or b"", self.report, f"image {i}")
                else:
                    result = load_image_file(os.path.join(self.folder, urllib.parse.unquote(im.uri)), self.report,
                                             f"image {i}")
        self.images[i] = result
        return result

    def material(self, i: int | None) -> build.Material | None:
        if i is None:
            return None
        if i in self.materials:
            return self.materials[i]
        mats = self.gl.materials or []
        if not 0 <= i < len(mats):
            self.report.add("material-missing", "", f"material {i} does not exist")
            self.materials[i] = None
            return None
        m = mats[i]
        out = build.Material()
        pbr = m.pbrMetallicRoughness
        factor = list(pbr.baseColorFactor) if pbr is not None and pbr.baseColorFactor else [1.0, 1.0, 1.0, 1.0]
        if len(factor) == 4 and all(isinstance(c, (int, float)) and math.isfinite(c) for c in factor):
            out.diffuse = (float(factor[0]), float(factor[1]), float(factor[2]))
            out.opacity = float(factor[3]) if m.alphaMode == "BLEND" else None
        ext = m.extensions or {}
        if isinstance(ext, dict) and "KHR_materials_unlit" in ext:
            self.report.add("unlit-dropped", "", f"material {i}: KHR_materials_unlit imported as a lit material")
        spec = ext.get("KHR_materials_specular") if isinstance(ext, dict) else None
        if isinstance(spec, dict):
            col = spec.get("specularColorFactor", [1.0, 1.0, 1.0])
            if isinstance(col, list) and len(col) == 3:
                out.specular = tuple(float(c) for c in col)  # type: ignore[assignment]
            rough = pbr.roughnessFactor if pbr is not None and pbr.roughnessFactor is not None else 1.0
            if isinstance(rough, (int, float)) and 0 < rough <= 1:
                out.specular_control = float(2.0 / (rough * rough) - 2.0)
        if m.emissiveFactor and len(m.emissiveFactor) == 3:
            out.emissive = tuple(float(c) for c in m.emissiveFactor)  # type: ignore[assignment]
        tex_info = pbr.baseColorTexture if pbr is not None else None
        if tex_info is not None:
            self.texture(tex_info, out, i)
        self.materials[i] = out
        return out

    def texture(self, info, out: build.Material, mat_index: int) -> None:
        texs = self.gl.textures or []
        ti = info.index
        if ti is None or not 0 <= ti < len(texs):
            self.report.add("texture-missing", "", f"material {mat_index}: texture {ti} does not exist")
            return
        tex = texs[ti]
        if tex.source is None:
            self.report.add("texture-missing", "", f"texture {ti} has no image")
            return
        rgba = self.image(int(tex.source))
        if rgba is None:
            return
        out.texture = rgba
        samplers = self.gl.samplers or []
        if tex.sampler is not None and 0 <= tex.sampler < len(samplers):
            s = samplers[tex.sampler]
            out.wrap = (_WRAP.get(s.wrapS, 0), _WRAP.get(s.wrapT, 0))
        if (info.texCoord or 0) != 0:
            self.report.add("texcoord-set-changed", "", f"texture {ti} uses TEXCOORD_{info.texCoord}; TEXCOORD_0 imported")
        ext = info.extensions or {}
        tt = ext.get("KHR_texture_transform") if isinstance(ext, dict) else None
        if isinstance(tt, dict):
            out.uv_transform = _uv_matrix(tt)

    # -- structure -----------------------------------------------------------------------------------
    def primitives(self, mesh_index: int, path: str) -> list:
        meshes = self.gl.meshes or []
        if not 0 <= mesh_index < len(meshes):
            raise InteropError(f"{self.name}: mesh {mesh_index} does not exist")
        mesh = meshes[mesh_index]
        out = []
        for k, prim in enumerate(mesh.primitives or []):
            mode = 4 if prim.mode is None else prim.mode
            where = f"mesh {mesh_index} ({mesh.name or 'unnamed'}) primitive {k}"
            if mode not in (4, 5, 6):
                self.report.add("primitive-skipped", path, f"{where}: {_MODES.get(mode, mode)} primitive not imported "
                                                           "(only triangles become TriMeshes)")
                continue
            attrs = prim.attributes
            if attrs is None or attrs.POSITION is None:
                raise InteropError(f"{self.name}: {where} has no POSITION")
            pos = self.accessor(attrs.POSITION, f"{where} POSITION")
            if pos.shape[1] != 3:
                raise InteropError(f"{self.name}: {where} POSITION is not VEC3")
            n = len(pos)
            idx = self.accessor(prim.indices, f"{where} indices").reshape(-1).astype(np.int64) \
                if prim.indices is not None else np.arange(n, dtype=np.int64)
            tris = _triangles(idx, mode)
            normals = self.optional(attrs.NORMAL, n, 3, where, "NORMAL")
            uv = self.optional(attrs.TEXCOORD_0, n, 2, where, "TEXCOORD_0")
            if uv is not None:
                uv = uv.astype(np.float32)
                uv[:, 1] = np.float32(1.0) - uv[:, 1]
            color = self.optional(attrs.COLOR_0, n, None, where, "COLOR_0")
            if color is not None and color.shape[1] == 4 and (color[:, 3] < 1).any():
                self.report.add("vertex-alpha-dropped", path, f"{where}: COLOR_0 alpha not kept (3DMF vertex colours are RGB)")
            name = mesh.name if len(mesh.primitives) == 1 else f"{mesh.name or 'mesh'}_{k}"
            out.append(build.trimesh(pos, tris, normals=normals, uvs=uv, colors=color[:, :3] if color is not None else None,
                                     material=self.material(prim.material), name=name or None))
            if mode != 4:
                self.report.add("strip-converted", path, f"{where}: {_MODES[mode]} converted to triangles")
            if prim.targets:
                self.report.add("morph-targets-dropped", path, f"{where}: morph targets not imported")
        return out

    def optional(self, acc, n: int, width: int | None, where: str, what: str) -> np.ndarray | None:
        if acc is None:
            return None
        a = self.accessor(acc, f"{where} {what}")
        if len(a) != n or (width is not None and a.shape[1] != width) or (width is None and a.shape[1] not in (3, 4)):
            raise InteropError(f"{self.name}: {where} {what} has shape {a.shape}, expected {n} x {width or '3/4'}")
        return a.astype(np.float64) if a.dtype != np.float32 else a

    def node(self, i: int, depth: int, seen: frozenset) -> list:
        nodes = self.gl.nodes or []
        if not 0 <= i < len(nodes):
            raise InteropError(f"{self.name}: node {i} does not exist")
        if i in seen or depth > MAX_NODE_DEPTH:
            raise InteropError(f"{self.name}: node {i} is its own ancestor (or the hierarchy is deeper than {MAX_NODE_DEPTH})")
        nd = nodes[i]
        path = f"node {i}"
        members = _transforms(nd, self.name, i)
        geometry = self.primitives(int(nd.mesh), path) if nd.mesh is not None else []
        if nd.skin is not None:
            self.report.add("skin-dropped", path, f"node {i}: skinning not imported")
        if nd.camera is not None:
            self.report.add("camera-dropped", path, f"node {i}: camera not imported")
        if isinstance(nd.extensions, dict) and "KHR_lights_punctual" in nd.extensions:
            self.report.add("light-dropped", path, f"node {i}: KHR_lights_punctual light not imported")
        kids = []
        for c in nd.children or []:
            kids.extend(self.node(int(c), depth + 1, seen | {i}))
        if not geometry and not kids:
            return []
        if not members and not kids and len(geometry) == 1 and (not nd.name or nd.mesh is not None):
            return geometry  # a lone mesh node: the TriMesh itself, named from its mesh
        return [build.group(members + geometry + kids, name=nd.name or None)]

    def scene_roots(self) -> list:
        scenes = self.gl.scenes or []
        index = self.gl.scene if self.gl.scene is not None else 0
        if scenes and 0 <= index < len(scenes):
            top = list(scenes[index].nodes or [])
            if len(scenes) > 1:
                self.report.add("scenes-dropped", "", f"{len(scenes) - 1} other scene(s) not imported")
        else:  # no scene: every node that is nobody's child
            nodes = self.gl.nodes or []
            children = {int(c) for nd in nodes for c in (nd.children or [])}
            top = [k for k in range(len(nodes)) if k not in children]
        roots = []
        for k in top:
            roots.extend(self.node(int(k), 0, frozenset()))
        if self.gl.animations:
            self.report.add("animations-dropped", "", f"{len(self.gl.animations)} animation(s) not imported")
        return roots


_INTS = {  # glTF fields that must be non-negative integers when present (JSON lets a file put anything there)
    "bufferViews": ("buffer", "byteOffset", "byteLength", "byteStride"),
    "accessors": ("bufferView", "byteOffset", "componentType", "count"),
    "images": ("bufferView",), "textures": ("source", "sampler"), "samplers": ("wrapS", "wrapT"),
    "nodes": ("mesh", "skin", "camera"), "buffers": ("byteLength",),
}
_REQUIRED = {"bufferViews": ("buffer", "byteLength"), "accessors": ("componentType", "count", "type")}
_STRS = {"accessors": ("type",), "images": ("uri", "mimeType"), "buffers": ("uri",), "materials": ("alphaMode",)}


def _is_index(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and 0 <= v < 2**53


def _check_types(gl, name: str) -> None:
    """Refuse, in one line, a glTF whose JSON puts the wrong kind of value where an index or name goes."""
    def bad(where: str) -> InteropError:
        return InteropError(f"{name}: {where} has a value of the wrong type")

    if gl.scene is not None and not _is_index(gl.scene):
        raise bad("scene")
    for key in ("accessors", "bufferViews", "buffers", "images", "textures", "samplers", "nodes", "meshes",
                "materials", "scenes", "animations"):
        items = getattr(gl, key, None)
        if items is None:
            continue
        if not isinstance(items, list):
            raise bad(key)
        for k, obj in enumerate(items):
            for f in _REQUIRED.get(key, ()):
                if getattr(obj, f, None) is None:
                    raise InteropError(f"{name}: {key}[{k}] has no {f}")
            for f in _INTS.get(key, ()):
                v = getattr(obj, f, None)
                if v is not None and not _is_index(v):
                    raise bad(f"{key}[{k}].{f}")
            for f in _STRS.get(key, ()):
                v = getattr(obj, f, None)
                if v is not None and not isinstance(v, str):
                    raise bad(f"{key}[{k}].{f}")
            if key in ("nodes", "scenes"):
                lst = getattr(obj, "children" if key == "nodes" else "nodes", None)
                if lst is not None and (not isinstance(lst, list) or not all(_is_index(c) for c in lst)):
                    raise bad(f"{key}[{k}] children")
            if key in ("nodes", "meshes", "materials") and getattr(obj, "name", None) is not None \
                    and not isinstance(obj.name, str):
                raise bad(f"{key}[{k}].name")
            if key == "meshes":
                prims = obj.primitives
                if prims is not None and not isinstance(prims, list):
                    raise bad(f"meshes[{k}].primitives")
                for j, prim in enumerate(prims or []):
                    for f in ("indices", "material", "mode"):
                        v = getattr(prim, f, None)
                        if v is not None and not _is_index(v):
                            raise bad(f"meshes[{k}].primitives[{j}].{f}")
                    attrs = prim.attributes
                    for f in ("POSITION", "NORMAL", "TEXCOORD_0", "COLOR_0"):
                        v = getattr(attrs, f, None) if attrs is not None else None
                        if v is not None and not _is_index(v):
                            raise bad(f"meshes[{k}].primitives[{j}].attributes.{f}")
            if key == "materials":
                pbr = obj.pbrMetallicRoughness
                info = getattr(pbr, "baseColorTexture", None) if pbr is not None else None
                if info is not None:
                    for f in ("index", "texCoord"):
                        v = getattr(info, f, None)
                        if v is not None and not _is_index(v):
                            raise bad(f"materials[{k}].baseColorTexture.{f}")
                for f in ("baseColorFactor",):
                    v = getattr(pbr, f, None) if pbr is not None else None
                    if v is not None and not (isinstance(v, list) and all(_is_number(c) for c in v)):
                        raise bad(f"materials[{k}].{f}")
                v = obj.emissiveFactor
                if v is not None and not (isinstance(v, list) and all(_is_number(c) for c in v)):
                    raise bad(f"materials[{k}].emissiveFactor")
                r = getattr(pbr, "roughnessFactor", None) if pbr is not None else None
                if r is not None and not _is_number(r):
                    raise bad(f"materials[{k}].roughnessFactor")


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _uv_matrix(tt: dict) -> np.ndarray | None:
    """3DMF ShaderUVTransform (row vectors, 3DMF uv space) of a KHR_texture_transform."""
    try:
        ox, oy = (float(v) for v in tt.get("offset", [0.0, 0.0]))
        r = float(tt.get("rotation", 0.0))
        sx, sy = (float(v) for v in tt.get("scale", [1.0, 1.0]))
    except (TypeError, ValueError):
        return None
    c, s = math.cos(r), math.sin(r)
    gt = np.array([[1, 0, ox], [0, 1, oy], [0, 0, 1.0]]) @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1.0]]) \
        @ np.diag([sx, sy, 1.0])
    flip = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 1.0]])
    t = flip @ gt.T @ flip
    return t if np.all(np.isfinite(t)) else None


def _triangles(idx: np.ndarray, mode: int) -> np.ndarray:
    if mode == 4:
        if len(idx) % 3:
            raise InteropError(f"{len(idx)} triangle indices are not a multiple of 3")
        return idx.reshape(-1, 3)
    if len(idx) < 3:
        return np.zeros((0, 3), np.int64)
    k = np.arange(len(idx) - 2)
    if mode == 5:  # strip: every other triangle reversed to keep the winding
        even = (k % 2) == 0
        return np.column_stack([idx[k], np.where(even, idx[k + 1], idx[k + 2]), np.where(even, idx[k + 2], idx[k + 1])])
    return np.column_stack([np.full(len(k), idx[0]), idx[k + 1], idx[k + 2]])  # fan


def _transforms(nd, name: str, i: int) -> list:
    """The node's transform as 3DMF transforms (outermost first)."""
    from ..model.node import new

    def nums(v, n):
        if v is None:
            return None
        if len(v) != n or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in v):
            raise InteropError(f"{name}: node {i} has a malformed transform")
        return [float(x) for x in v]

    m = nums(nd.matrix, 16)
    if m is not None and m != [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0]:
        return [new("Matrix", matrix=tuple(m))]
    out = []
    t = nums(nd.translation, 3)
    if t is not None and any(t):
        out.append(new("Translate", translate=tuple(t)))
    q = nums(nd.rotation, 4)
    if q is not None and q != [0.0, 0.0, 0.0, 1.0]:
        out.append(new("Quaternion", quaternion=(q[3], q[0], q[1], q[2])))
    s = nums(nd.scale, 3)
    if s is not None and s != [1.0, 1.0, 1.0]:
        out.append(new("Scale", scale=tuple(s)))
    return out


def import_gltf(path: str, report: LossReport) -> list:
    reader = _Reader(path, report)
    roots = reader.scene_roots()
    if not roots:
        raise InteropError(f"{reader.name}: no triangle meshes in the scene (nothing to import)")
    return roots

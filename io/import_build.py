"""Building legal 3DMF objects from imported meshes: TriMesh + AttributeArrays, AttributeSets, groups, names.

Every importer (glTF, OBJ, PLY, STL) describes what it read with :class:`Material` and plain numpy
arrays and lets this module make the nodes, so the structure rules are applied in one place and checked
with the editing rule book (:func:`threedmf.model.rules.refusal_in`) as the nodes are made: an importer
cannot produce an object that the editor would refuse to put there.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.catalogue_data import ATTRIBUTE_ARRAY_TYPES
from ..model.document import Document
from ..model.findings import Finding
from ..model.node import Node, Ref, new
from ..model.paths import format_path
from ..model.rules import refusal_in
from ..model.scene.pixels import encode_image
from ..model.validate import validate
from .interop import InteropError, LossReport

#: attribute name -> AttributeArray attributeType number (from the catalogue's one table)
ARRAY_TYPE = {name: code for code, (name, _) in ATTRIBUTE_ARRAY_TYPES.items()}
VERTEX_POSITION = 2  # positionOfArray of per-point arrays
NAME_ELEMENT = "Apple Computer, Inc.:NameElement"

#: Largest mesh an import makes (points or triangles): beyond it the file is refused before allocating.
MAX_ELEMENTS = 50_000_000
#: Concave polygons with more corners than this are fanned, not ear-clipped (the clipper is O(k^3) Python).
MAX_EAR_CLIP = 64


@dataclass
class Material:
    """What an imported material says, in 3DMF terms (None: the format does not say)."""

    diffuse: tuple[float, float, float] | None = None
    specular: tuple[float, float, float] | None = None
    specular_control: float | None = None
    emissive: tuple[float, float, float] | None = None
    opacity: float | None = None
    texture: np.ndarray | None = None  # (h, w, 3 or 4) uint8, top row first
    wrap: tuple[int, int] = (0, 0)  # Shader boundaries: Wrap 0, Clamp 1, Mirror 2
    uv_transform: np.ndarray | None = None  # 3x3 ShaderUVTransform (row vectors, 3DMF uv space)
    #: the TextureShader made for this material's first mesh; later meshes refer to it (one texture in the file)
    shader: Node | None = field(default=None, repr=False, compare=False)

    def is_empty(self) -> bool:
        return all(v is None for v in (self.diffuse, self.specular, self.specular_control, self.emissive,
                                       self.opacity, self.texture))


def check_count(n: int, what: str, limit: int = MAX_ELEMENTS) -> int:
    """``n`` when it is a sane element count; a one-line InteropError otherwise (before any allocation)."""
    if not isinstance(n, (int, np.integer)) or n < 0 or n > limit:
        raise InteropError(f"{what} count {n} is out of range (0..{limit:,})")
    return int(n)


def _legal(owner: Node | None, slot: str, node: Node) -> Node:
    why = refusal_in(owner, slot, node)
    if why is not None:  # a bug in an importer, never the input's fault
        raise AssertionError(f"importer built an illegal structure: {why}")
    return node


def add_child(owner: Node, child: Node) -> None:
    owner.children.append(_legal(owner, "children", child))


def add_member(group: Node, member: Node) -> None:
    assert group.members is not None
    group.members.append(_legal(group, "members", member))


def name_element(name: str) -> Node:
    """A NameElement with its CString child, as the catalogue declares it."""
    element = new(NAME_ELEMENT)
    add_child(element, new("CString", string=str(name).encode("utf-8")))  # 3DMF strings are bytes
    return element


def _rgb(v) -> tuple[float, float, float]:
    a = np.clip(np.asarray(v, np.float64).reshape(-1)[:3], 0.0, 1.0)
    return (float(a[0]), float(a[1]), float(a[2]))


def attribute_set(mat: Material | None) -> Node | None:
    """An AttributeSet with DiffuseColor, SpecularColor, SpecularControl, TransparencyColor, EmissiveColor
    and a TextureShader (Shader boundaries + PixmapTexture), or None for an empty material."""
    if mat is None or mat.is_empty():
        return None
    aset = new("AttributeSet")
    if mat.diffuse is not None:
        add_child(aset, new("DiffuseColor", diffuseColor=_rgb(mat.diffuse)))
    if mat.specular is not None:
        add_child(aset, new("SpecularColor", specularColor=_rgb(mat.specular)))
    if mat.specular_control is not None and np.isfinite(mat.specular_control):
        add_child(aset, new("SpecularControl", specularControl=float(mat.specular_control)))
    if mat.opacity is not None and np.isfinite(mat.opacity) and mat.opacity < 1.0:
        a = float(np.clip(mat.opacity, 0.0, 1.0))
        add_child(aset, new("TransparencyColor", transparency=(a, a, a)))
    if mat.emissive is not None and any(_rgb(mat.emissive)):
        add_child(aset, new("Quesa:EmissiveColor", emissiveColor=_rgb(mat.emissive)))
    if mat.texture is not None:
        if mat.shader is None:
            mat.shader = texture_shader(mat.texture, mat.wrap, mat.uv_transform)
            add_child(aset, mat.shader)
        else:  # a Reference: the image is stored once however many meshes use the material
            add_child(aset, Ref(mat.shader))
    return aset


def texture_shader(rgba: np.ndarray, wrap: tuple[int, int] = (0, 0), uv_transform: np.ndarray | None = None) -> Node:
    """TextureShader ( Shader (boundaries) [ShaderUVTransform] PixmapTexture (ARGB32, or RGB32 when opaque) )."""
    shader = new("TextureShader")
    add_child(shader, new("Shader", uBoundary=int(wrap[0]), vBoundary=int(wrap[1])))
    if uv_transform is not None and not np.allclose(uv_transform, np.eye(3)):
        add_child(shader, new("ShaderUVTransform", matrix=tuple(float(v) for v in np.asarray(uv_transform).reshape(9))))
    add_child(shader, new("PixmapTexture", **encode_image(rgba)))
    return shader


def trimesh(points: np.ndarray, triangles: np.ndarray, *, normals: np.ndarray | None = None,
            uvs: np.ndarray | None = None, colors: np.ndarray | None = None, material: Material | None = None,
            name: str | None = None) -> Node:
    """A TriMesh with per-point AttributeArrays (SurfaceUV, Normal, DiffuseColor), its AttributeSet and name.

    ``uvs`` are already in 3DMF's convention (v = 0 at the image's bottom row).  Index and shape errors
    are the input's fault and come back as InteropError.
    """
    pts = np.ascontiguousarray(np.asarray(points, np.float32).reshape(-1, 3))
    tris = np.asarray(triangles)
    if tris.size % 3:
        raise InteropError(f"{tris.size} triangle indices are not a multiple of 3")
    tris = tris.reshape(-1, 3)
    if len(tris) and (int(tris.min()) < 0 or int(tris.max()) >= len(pts)):
        raise InteropError(f"a triangle names vertex {int(tris.max()) if int(tris.max()) >= len(pts) else int(tris.min())}, "
                           f"but the mesh has {len(pts)} vertices")
    arrays: list[Node] = []
    for attr, values, width in (("SurfaceUV", uvs, 2), ("Normal", normals, 3), ("DiffuseColor", colors, 3)):
        if values is None:
            continue
        v = np.asarray(values, np.float32)
        if v.ndim != 2 or v.shape[0] != len(pts) or v.shape[1] < width:
            raise InteropError(f"{attr} values have shape {v.shape}, expected ({len(pts)}, {width})")
        v = np.ascontiguousarray(v[:, :width])
        if attr == "DiffuseColor":
            v = np.clip(v, 0.0, 1.0)
        arrays.append(new("AttributeArray", attributeType=ARRAY_TYPE[attr], reserved=0, positionOfArray=VERTEX_POSITION,
                          positionInArray=len(arrays), useArrayFlag=0, values=v))
    node = new("TriMesh", triangles=np.ascontiguousarray(tris.astype(np.uint32)), points=pts,
               numVertexAttributeTypes=len(arrays))
    for a in arrays:
        add_child(node, a)
    aset = attribute_set(material)
    if aset is not None:
        add_child(node, aset)
    if name:
        add_child(node, name_element(name))
    return node


def group(members: list[Node], name: str | None = None) -> Node:
    """A DisplayGroup holding ``members`` (transforms first, then geometry and subgroups), with its name."""
    g = new("DisplayGroup")
    if name:
        add_child(g, name_element(name))
    for m in members:
        add_member(g, m)
    return g


def document(roots: list[Node], report: LossReport, source: str) -> Document:
    """The finished Document: top-level objects checked against the rules, validated, counted."""
    doc = Document(path=None)
    for r in roots:
        doc.roots.append(_legal(None, "roots", r))
    for path, _node, severity, message in validate(doc, deep=True):
        doc.findings.append(Finding(severity, message, format_path(path)))
    meshes = [n for n in doc.nodes() if n.type is not None and n.type.name == "TriMesh"]
    report.input = source
    report.counts["objects"] = len(meshes)
    report.counts["triangles"] = int(sum(int(n.fields["numTriangles"]) for n in meshes))
    report.counts["textures"] = sum(1 for n in doc.nodes() if n.type is not None and n.type.name == "PixmapTexture")
    return doc


def triangulate(points: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, int]:
    """(t, 3) corner indices triangulating polygons given as consecutive corners, and how many were concave.

    ``points`` holds every polygon's corners back to back (``counts`` corners each).  Convex polygons
    (tested for all at once) are fanned; the few concave ones are ear-clipped one by one in the plane
    of their Newell normal, so the triangles cover exactly the polygon's area.
    """
    counts = np.asarray(counts, np.int64)
    ntri = np.maximum(counts - 2, 0)
    first = np.cumsum(counts) - counts
    base = np.repeat(first, ntri)
    j = np.arange(int(ntri.sum())) - np.repeat(np.cumsum(ntri) - ntri, ntri)
    tris = np.column_stack([base, base + j + 1, base + j + 2])
    big = np.flatnonzero(counts > 3)
    if not big.size:
        return tris, 0
    p = np.asarray(points, np.float64)
    owner = np.repeat(np.arange(len(counts)), counts)
    nxt = np.arange(len(p)) + 1
    nxt[first + counts - 1] = first  # cyclic successor of each corner
    with np.errstate(all="ignore"):
        q = p[nxt]
        terms = np.stack([(p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2]), (p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0]),
                          (p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1])], axis=1)
        normal = np.stack([np.bincount(owner, terms[:, k], len(counts)) for k in range(3)], axis=1)
        edge = q - p
        turn = np.einsum("ij,ij->i", np.cross(edge, edge[nxt]), normal[owner])
        scale = np.linalg.norm(edge, axis=1) * np.linalg.norm(edge[nxt], axis=1) * np.linalg.norm(normal[owner], axis=1)
    concave = np.zeros(len(counts), bool)
    np.logical_or.at(concave, owner, turn < -1e-12 * np.where(np.isfinite(scale), scale, 0))
    concave &= counts > 3
    bad = np.flatnonzero(concave)
    if not bad.size:
        return tris, 0
    tri_start = np.cumsum(ntri) - ntri
    for f in bad:  # only concave polygons, which are rare: clip ears one polygon at a time
        if counts[f] > MAX_EAR_CLIP:
            continue  # O(k^3) in Python: a huge concave polygon keeps its fan
        local = _ear_clip(p[first[f]:first[f] + counts[f]], normal[f])
        if local is not None:
            tris[tri_start[f]:tri_start[f] + ntri[f]] = local + first[f]
    return tris, int(bad.size)


def _ear_clip(poly: np.ndarray, normal: np.ndarray) -> np.ndarray | None:
    """Ear clipping of one simple polygon (k corners) in 3-D; None when it is not simple (keep the fan)."""
    axis = int(np.argmax(np.abs(normal)))
    uv = np.delete(poly, axis, axis=1)
    if normal[axis] < 0:
        uv = uv[:, ::-1]  # counter-clockwise as seen along the normal
    remaining = list(range(len(poly)))
    out: list[tuple[int, int, int]] = []

    def cross(o, a, b) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    guard = 0
    while len(remaining) > 3 and guard < 4 * len(poly) ** 2:
        guard += 1
        n = len(remaining)
        for k in range(n):
            i0, i1, i2 = remaining[k - 1], remaining[k], remaining[(k + 1) % n]
            a, b, c = uv[i0], uv[i1], uv[i2]
            if cross(a, b, c) <= 0:
                continue  # reflex corner: not an ear
            if any(cross(a, b, uv[m]) >= 0 and cross(b, c, uv[m]) >= 0 and cross(c, a, uv[m]) >= 0
                   for m in remaining if m not in (i0, i1, i2)):
                continue  # another corner inside
            out.append((i0, i1, i2))
            del remaining[k]
            break
        else:
            return None
    if len(remaining) != 3:
        return None
    out.append(tuple(remaining))  # type: ignore[arg-type]
    return np.asarray(out, np.int64)


def weld(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first index of each distinct row, inverse) of an (n, k) array.

    Integer rows (OBJ's v/vt/vn corners) come sorted, so points keep the file's ``v`` order; float rows
    (STL corners) in the order they are first seen.

    ``np.unique(axis=0)`` sorts rows as byte records, which costs seconds for the 3M corners of a
    1M-triangle OBJ or STL; small integer rows are packed into one int64 key and float rows are
    compared by their bit patterns with a lexsort instead.
    """
    rows = np.ascontiguousarray(rows)
    n = len(rows)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    if rows.dtype.kind in "iu":
        r = rows.astype(np.int64) - rows.min(axis=0).astype(np.int64)
        span = r.max(axis=0) + 1
        if float(np.prod(span.astype(np.float64))) < 2.0**62:
            key = np.zeros(n, np.int64)
            for k in range(rows.shape[1]):
                key = key * int(span[k]) + r[:, k]
            _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
            return first, inverse.reshape(-1)  # in row order: OBJ points keep the file's v order
    bits = rows.view(np.uint32 if rows.dtype.itemsize == 4 else np.uint64).reshape(n, -1) if rows.dtype.kind == "f" \
        else rows.reshape(n, -1)
    order = np.lexsort(bits.T[::-1])
    s = bits[order]
    start = np.r_[True, np.any(s[1:] != s[:-1], axis=1)]
    group = np.cumsum(start) - 1
    inverse = np.empty(n, np.int64)
    inverse[order] = group
    first = order[np.flatnonzero(start)]  # lexsort is stable: the first row of each group in file order
    return _first_seen(first, inverse)


def _first_seen(first: np.ndarray, inverse: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Renumber groups so that they come in the order their first rows appear."""
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return first[order], rank[inverse]

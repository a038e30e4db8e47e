"""OBJ (+MTL, PNG textures), PLY and STL from the scene as the renderer draws it.

The input is :func:`threedmf.model.scene.evaluate` of the document: every geometry type already
tessellated, references drawn at each use, transforms applied, attributes inherited.  So an OBJ, PLY or
STL file shows what the 3D view shows, with the same triangle count.  What a format cannot carry is
listed in the :class:`~threedmf.io.interop.LossReport` with the object's path.

UV convention: 3DMF (like OpenGL and OBJ) puts v = 0 at the image's bottom row, so OBJ ``vt`` lines
carry the file's UVs as they are (glTF, whose v = 0 is the top row, flips them; OBJ does not).

All bulk work is numpy: OBJ text through :func:`threedmf.io.numtext.format_numbers`, PLY and STL
records through structured arrays and ``tobytes``.
"""
from __future__ import annotations

import io
import re

import numpy as np

from ..model.document import Document
from ..model.node import Node, Ref
from ..model.paths import format_path
from ..model.scene import DrawItem, Scene, evaluate
from ..model.scene.pixels import PixelError, decode_image
from .gltf_export import CREASE_ANGLE, _smooth_normals
from .gltf_export import crease_normals as _shared_crease_normals
from .interop import ExportResult, InteropError, LossReport
from .numtext import format_numbers
from .png import encode_png

__all__ = ["export_mesh", "export_obj", "export_ply", "export_stl", "object_name", "crease_normals"]

#: The renderer's crease angle (widgets/scene_vtk.py): edges sharper than this stay creased.
CREASE_DEGREES = CREASE_ANGLE
#: Geometry types drawn through a tessellation whose density the target format cannot keep.
_TESSELLATED = {"NURBPatch", "NURBCurve", "Box", "Cone", "Cylinder", "Disk", "Ellipse", "Ellipsoid", "Torus"}


def export_mesh(doc: Document, fmt: str, name: str) -> ExportResult:
    """``fmt`` is "obj", "ply" or "stl"; ``name`` the output base name without extension."""
    fmt = fmt.lower().lstrip(".")
    if fmt == "obj":
        return export_obj(doc, name)
    if fmt == "ply":
        return export_ply(doc, name)
    if fmt == "stl":
        return export_stl(doc, name)
    raise InteropError(f"unknown mesh format {fmt!r} (expected obj, ply or stl)")


# ----------------------------------------------------------------------------- shared preparation

class _Mesh:
    """One drawn item as triangles with per-vertex attributes (vertices unshared where colours are per face)."""

    def __init__(self, item: DrawItem, points: np.ndarray, cells: np.ndarray, normals: np.ndarray | None,
                 uvs: np.ndarray | None, colors: np.ndarray | None, opacity: np.ndarray | None):
        self.item, self.points, self.cells = item, points, cells
        self.normals, self.uvs, self.colors, self.opacity = normals, uvs, colors, opacity


def _pstr(path: tuple[str, ...]) -> str:
    return format_path(path) if path else ""


def object_name(doc: Document, path: tuple[str, ...]) -> str:
    """The name the file gives the object drawn at ``path``: its NameElement's CString, else its label.

    The nearest named object on the path wins (a TriMesh's own name before its group's); an
    object the file does not name is called by its type and path ("TriMesh 3/m5").
    """
    nodes: list[Node] = []
    try:
        node = doc.roots[int(path[0])]
        nodes.append(node)
        for step in path[1:]:
            if step == "r":
                node = node.target if isinstance(node, Ref) and node.target is not None else node
            elif step[0] == "c":
                node = node.children[int(step[1:])]
            elif step[0] == "m":
                node = (node.members or [])[int(step[1:])]
            nodes.append(node)
    except (IndexError, ValueError, KeyError, TypeError):
        pass
    for node in reversed(nodes):
        found = _name_element(node)
        if found:
            return found
    for node in reversed(nodes):
        if node.label:
            return node.label
    kind = nodes[-1].type_name if nodes else "object"
    return f"{kind} {_pstr(path)}"


def _name_element(node: Node) -> str | None:
    for child in node.children:
        if child.type is not None and child.type.name == "Apple Computer, Inc.:NameElement":
            for s in child.children:
                value = s.fields.get("string") if s.type is not None and s.type.name == "CString" else None
                if isinstance(value, (bytes, bytearray)):
                    try:
                        return bytes(value).decode("utf-8")
                    except UnicodeDecodeError:
                        return bytes(value).decode("mac_roman")
                if isinstance(value, str):
                    return value
    return None


def crease_normals(points: np.ndarray, cells: np.ndarray, degrees: float = CREASE_DEGREES) -> np.ndarray:
    """(m, 3, 3) corner normals as the renderer shades a mesh without normals of its own.

    The one crease rule of the exporters (:func:`threedmf.io.gltf_export.crease_normals`, linear in
    the smooth parts), given per corner because OBJ and PLY index normals per corner; where the
    creased vertices are too dense to compare, the smooth vertex normals are used, as glTF does.
    """
    t = np.asarray(cells, np.int64).reshape(-1, 3)
    if len(t) == 0:
        return np.zeros((0, 3, 3))
    split = _shared_crease_normals(points, t, degrees)
    if split is None:
        return _smooth_normals(np.asarray(points, np.float64), t)[t]
    _, normals, triangles = split
    return np.asarray(normals, np.float64)[triangles]


def _prepare(doc: Document, report: LossReport, want_normals: bool) -> tuple[Scene, list[_Mesh], list[DrawItem]]:
    """The scene's triangle items as :class:`_Mesh` objects, and its line/point items, with their losses."""
    scene = evaluate(doc)
    meshes: list[_Mesh] = []
    others: list[DrawItem] = []
    for item in scene.items:
        path = _pstr(item.path)
        if item.type_name in _TESSELLATED:
            report.add("tessellated", path, f"{item.type_name} exported as the renderer's tessellation "
                                            f"({item.n_cells:,} {item.kind})")
        if item.fill != 0:
            report.add("style-dropped", path, "FillStyle " + ("Edges" if item.fill == 1 else "Points") + " not kept")
        if item.kind != "triangles":
            others.append(item)
            continue
        pts = np.asarray(item.points, np.float64)
        cells = np.asarray(item.cells, np.int64).reshape(-1, 3)
        finite = np.isfinite(pts).all(axis=1)
        if not finite.all():
            good = finite[cells].all(axis=1)
            report.add("nonfinite-dropped", path, f"{int((~good).sum())} triangle(s) with non-finite points left out")
            cells = cells[good]
        if not len(cells):
            continue
        normals = item.normals if item.normals is not None and len(item.normals) == len(pts) else None
        uvs = item.uvs if item.uvs is not None and len(item.uvs) == len(pts) else None
        if uvs is not None and item.uv_transform is not None:
            uvs = (np.hstack([uvs, np.ones((len(uvs), 1))]) @ item.uv_transform)[:, :2]
        colors = item.point_colors if item.point_colors is not None and len(item.point_colors) == len(pts) else None
        opacity = item.point_opacity if item.point_opacity is not None and len(item.point_opacity) == len(pts) else None
        corner_normals = None
        if normals is None and want_normals:
            if item.interpolation == 0:  # flat shading: each triangle's own normal
                with np.errstate(all="ignore"):
                    tri = pts[cells]
                    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
                    fn /= np.where(np.linalg.norm(fn, axis=1) == 0, 1.0, np.linalg.norm(fn, axis=1))[:, None]
                corner_normals = np.repeat(fn, 3, axis=0)
            else:
                corner_normals = crease_normals(pts, cells).reshape(-1, 3)
        face_colors = item.cell_colors is not None and len(item.cell_colors) == len(item.cells)
        face_opacity = item.cell_opacity is not None and len(item.cell_opacity) == len(item.cells)
        if face_colors or face_opacity or corner_normals is not None:
            # per-corner values: every corner its own vertex, then equal corners welded again
            flat = cells.reshape(-1)
            rows = _kept_rows(item, cells)
            corner_cols = [pts[flat]]
            if corner_normals is not None:
                corner_cols.append(corner_normals)
            if face_colors:
                corner_cols.append(np.repeat(np.asarray(item.cell_colors, np.float64)[rows], 3, axis=0))
            if face_opacity:
                corner_cols.append(np.repeat(np.asarray(item.cell_opacity, np.float64)[rows], 3)[:, None])
            key = np.column_stack([flat.astype(np.float64)] + corner_cols[1:])
            _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
            order = np.argsort(first, kind="stable")  # keep the file's vertex order
            rank = np.empty_like(order)
            rank[order] = np.arange(len(order))
            pick = flat[first[order]]
            corner = first[order]
            cells = rank[np.asarray(inverse).reshape(-1)].reshape(-1, 3)
            pts = pts[pick]
            normals = corner_normals[corner] if corner_normals is not None else (normals[pick] if normals is not None else None)
            uvs = uvs[pick] if uvs is not None else None
            colors = corner_cols[2 if corner_normals is not None else 1][corner] if face_colors else \
                (colors[pick] if colors is not None else None)
            opacity = corner_cols[-1][corner, 0] if face_opacity else (opacity[pick] if opacity is not None else None)
        meshes.append(_Mesh(item, pts, cells, normals, uvs, colors, opacity))
    for light in scene.lights:
        report.add("light-dropped", _pstr(light.path), f"{light.kind} light not kept")
    for cam in scene.cameras:
        report.add("camera-dropped", _pstr(cam.path), f"{cam.kind} camera not kept")
    _document_losses(doc, report)
    return scene, meshes, others


def _kept_rows(item: DrawItem, cells: np.ndarray) -> np.ndarray:
    """Indices of ``cells`` among the item's own cells (non-finite triangles may have been removed)."""
    full = np.asarray(item.cells, np.int64).reshape(-1, 3)
    if len(full) == len(cells):
        return np.arange(len(cells))
    finite = np.isfinite(np.asarray(item.points, np.float64)).all(axis=1)
    return np.flatnonzero(finite[full].all(axis=1))


def _document_losses(doc: Document, report: LossReport) -> None:
    """Features of the file that no mesh format carries: fog, highlight styles, unknown objects."""
    for path, node in doc.walk():
        name = node.type_name
        if node.category == "unknown":
            report.add("unknown-skipped", _pstr(path), f"unknown object {name} skipped")
        elif name == "FogStyle" and node.fields.get("state"):
            report.add("style-dropped", _pstr(path), "FogStyle (fog) dropped")
        elif name == "HighlightStyle":
            report.add("style-dropped", _pstr(path), "HighlightStyle dropped")


def _finish(report: LossReport, meshes: list[_Mesh], objects: int, textures: int) -> None:
    report.counts["objects"] = objects
    report.counts["triangles"] = int(sum(len(m.cells) for m in meshes))
    report.counts["textures"] = textures


def _safe_name(text: str) -> str:
    """An OBJ/MTL name: one token of printable characters."""
    text = re.sub(r"\s+", "_", text.strip()) or "object"
    return "".join(ch if ch.isprintable() else "_" for ch in text)


# ----------------------------------------------------------------------------- OBJ

def export_obj(doc: Document, name: str) -> ExportResult:
    """OBJ + MTL + PNG textures: one ``o``/``g`` per drawn object, with ``vn``, ``vt`` and vertex colours."""
    report = LossReport(input=doc.path or "", output=f"{name}.obj")
    scene, meshes, others = _prepare(doc, report, want_normals=True)
    if not meshes and not others:
        raise InteropError("nothing to export: the scene draws no geometry")
    mtl_name = f"{name}.mtl"
    obj = io.BytesIO()
    mtl = io.StringIO()
    obj.write(f"# exported by 3DMF Studio\nmtllib {mtl_name}\n".encode())
    files: dict[str, bytes] = {}
    textures: dict[int, str] = {}
    materials: dict[tuple, str] = {}
    nv = nt = nn = 0
    used_names: dict[str, int] = {}
    pieces = _Pieces()
    for mesh in meshes:
        item = mesh.item
        label = _unique(_safe_name(object_name(doc, item.path)), used_names)
        tex_file = _texture_png(item, name, textures, files, report)
        mat = _material_name(item, tex_file, materials, mtl)
        pieces.text(f"o {label}\ng {label}\nusemtl {mat}\n".encode())
        pts = np.asarray(mesh.points, np.float32)
        if mesh.colors is not None:
            pieces.block(("f32", 6, "v "), np.hstack([pts, np.clip(np.asarray(mesh.colors, np.float32), 0, 1)]))
            if mesh.opacity is not None and np.any(np.asarray(mesh.opacity) < 1):
                report.add("vertex-opacity-dropped", _pstr(item.path), "per-vertex transparency not kept in OBJ")
        else:
            pieces.block(("f32", 3, "v "), pts)
        slots = [mesh.cells + 1 + nv]
        if mesh.uvs is not None:
            pieces.block(("f32", 2, "vt "), np.asarray(mesh.uvs, np.float32))
            slots.append(mesh.cells + 1 + nt)
            nt += len(mesh.uvs)
        if mesh.normals is not None:
            pieces.block(("f32", 3, "vn "), np.asarray(mesh.normals, np.float32))
            if mesh.uvs is None:
                slots.append(np.full_like(mesh.cells, -1))  # v//vn
            slots.append(mesh.cells + 1 + nn)
            nn += len(mesh.normals)
        pieces.block(("faces", len(slots)), np.stack(slots, axis=2).reshape(len(mesh.cells), 3 * len(slots)))
        nv += len(pts)
    n_objects = len(meshes)
    for item in others:
        pts = np.asarray(item.points, np.float32)
        if not len(pts) or not len(item.cells):
            continue
        label = _unique(_safe_name(object_name(doc, item.path)), used_names)
        mat = _material_name(item, None, materials, mtl)
        pieces.text(f"o {label}\ng {label}\nusemtl {mat}\n".encode())
        pieces.block(("f32", 3, "v "), pts)
        cells = np.asarray(item.cells, np.int64)
        if item.kind == "lines":
            pieces.block(("int", 2, "l "), cells.reshape(-1, 2) + 1 + nv)
        else:
            pieces.block(("int", 1, "p "), cells.reshape(-1, 1) + 1 + nv)
            if item.image is not None:
                report.add("marker-as-point", _pstr(item.path), f"{item.type_name} exported as a point (its image is not kept)")
        nv += len(pts)
        n_objects += 1
    pieces.write(obj)
    out = {f"{name}.obj": obj.getvalue(), mtl_name: mtl.getvalue().encode()}
    out.update(files)
    _finish(report, meshes, n_objects, len(files))
    return ExportResult(out, report)


def _unique(label: str, used: dict[str, int]) -> str:
    n = used.get(label, 0)
    used[label] = n + 1
    return label if n == 0 else f"{label}_{n}"


class _Pieces:
    """The OBJ text in file order, with every run of numbers of one kind formatted in one numtext call.

    Formatting per object would pay numtext's set-up once per object (a corpus file has up to a
    hundred); one call per kind, cut back into per-object line ranges, keeps the work in numpy.
    """

    def __init__(self) -> None:
        self.parts: list[tuple] = []  # ("text", bytes) | ("block", key, index in its kind)
        self.blocks: dict[tuple, list[np.ndarray]] = {}

    def text(self, data: bytes) -> None:
        self.parts.append(("text", data))

    def block(self, key: tuple, rows: np.ndarray) -> None:
        if len(rows):
            self.blocks.setdefault(key, []).append(rows)
            self.parts.append(("block", key, len(self.blocks[key]) - 1))

    def write(self, out: io.BytesIO) -> None:
        cut: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        for key, arrays in self.blocks.items():
            rows = np.concatenate(arrays)
            if key[0] == "faces":
                text = _face_lines(rows, key[1], "f ")
            else:
                text = format_numbers(rows, key[0], key[1], key[2], as_bytes=True)
            ends = np.flatnonzero(text == 10) + 1
            line_ends = np.cumsum([len(a) for a in arrays])
            stops = ends[line_ends - 1]
            cut[key] = (text, np.r_[0, stops])
        for part in self.parts:
            if part[0] == "text":
                out.write(part[1])
            else:
                text, bounds = cut[part[1]]
                out.write(text[bounds[part[2]]:bounds[part[2] + 1]].tobytes())


def _face_lines(stacked: np.ndarray, g: int, head: str) -> np.ndarray:
    """``f a/b/c ...`` lines for (m, 3 g) corner indices (g slots per corner); -1 slots stay empty (``a//c``)."""
    empty = stacked < 0
    text = format_numbers(np.where(empty, 0, stacked), "int", 3 * g, head, as_bytes=True).copy()
    if g == 1:
        return text
    spaces = np.flatnonzero(text == 32)  # per line: one after the head, then 3g-1 separators
    k = np.arange(len(spaces)) % (3 * g)
    text[spaces[(k % g) != 0]] = ord("/")
    if empty.any():  # drop the placeholder 0 of an empty slot ("1/0/2" -> "1//2")
        zeros = np.flatnonzero((text == ord("0")) & (np.r_[0, text[:-1]] == ord("/")) & (np.r_[text[1:], 0] == ord("/")))
        keep = np.ones(len(text), bool)
        keep[zeros] = False
        text = text[keep]
    return text


def _texture_png(item: DrawItem, name: str, textures: dict[int, str], files: dict[str, bytes],
                 report: LossReport) -> str | None:
    """The PNG file name of the item's texture (written once per texture object)."""
    tex = item.texture
    if tex is None or item.uvs is None:
        return None
    key = id(tex)
    if key in textures:
        return textures[key]
    try:
        rgba = decode_image(tex)
    except (PixelError, KeyError, ValueError, TypeError) as exc:
        report.add("texture-dropped", _pstr(item.path), f"texture not decoded ({exc})")
        textures[key] = None  # type: ignore[assignment]
        return None
    kind = int(tex.fields.get("pixelType", 0))
    if kind not in (0, 1):
        report.add("pixel-type-converted", _pstr(item.path),
                   f"{tex.type_name} pixel type {kind} written as 8-bit RGBA PNG")
    opaque = bool((rgba[..., 3] == 255).all())
    fname = f"{name}_tex{len([v for v in textures.values() if v])}.png"
    files[fname] = encode_png(rgba[..., :3] if opaque else rgba)  # the glTF exporter's encoder: same bytes
    textures[key] = fname
    if item.wrap[0] != item.wrap[1]:
        report.add("wrap-mode-changed", _pstr(item.path), "different u and v boundaries: OBJ has one clamp flag")
    return fname


def _material_name(item: DrawItem, tex_file: str | None, materials: dict[tuple, str], mtl: io.StringIO) -> str:
    """The MTL material of an item's look (shared by items that look alike)."""
    m = item.material
    clamp = bool(item.wrap[0] == 1 and item.wrap[1] == 1)
    key = (m.diffuse, m.specular, m.specular_control, m.emissive, m.opacity, m.illumination, tex_file, clamp)
    if key in materials:
        return materials[key]
    mat = f"material{len(materials)}"
    materials[key] = mat
    illum = {"Phong": 2, "Lambert": 1}.get(m.illumination, 0)

    def rgb(v) -> str:
        return " ".join(f"{float(c):.7g}" for c in v)
    mtl.write(f"newmtl {mat}\nKa 0 0 0\nKd {rgb(m.diffuse)}\nKs {rgb(m.specular)}\nNs {float(m.specular_control):.7g}\n"
              f"Ke {rgb(m.emissive)}\nd {float(m.opacity):.7g}\nillum {illum}\n")
    if tex_file:
        mtl.write(f"map_Kd {'-clamp on ' if clamp else ''}{tex_file}\n")
    mtl.write("\n")
    return mat


# ----------------------------------------------------------------------------- PLY and STL

def _merged(meshes: list[_Mesh]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """All meshes as one: points, triangles, normals, RGBA uint8 colours."""
    pts = np.concatenate([m.points for m in meshes]).astype(np.float32)
    offsets = np.cumsum([0] + [len(m.points) for m in meshes])[:-1]
    tris = np.concatenate([m.cells + off for m, off in zip(meshes, offsets)])
    normals = np.concatenate([np.asarray(m.normals, np.float32) for m in meshes])
    rgba = []
    for m in meshes:
        n = len(m.points)
        col = np.asarray(m.colors, np.float64) if m.colors is not None else np.tile(m.item.material.diffuse, (n, 1))
        alpha = np.asarray(m.opacity, np.float64) if m.opacity is not None else np.full(n, m.item.material.opacity)
        rgba.append(np.clip(np.round(np.column_stack([col, alpha]) * 255), 0, 255).astype(np.uint8))
    return pts, tris, normals, np.concatenate(rgba), offsets


def _drop_non_mesh(report: LossReport, meshes: list[_Mesh], others: list[DrawItem], fmt: str) -> None:
    for item in others:
        what = "lines" if item.kind == "lines" else "points"
        report.add(f"{what}-dropped", _pstr(item.path), f"{item.type_name} ({item.n_cells:,} {what}) not kept in {fmt}")
    for m in meshes:
        if m.item.texture is not None and m.uvs is not None:
            report.add("texture-dropped", _pstr(m.item.path), f"texture not kept in {fmt}")


def export_ply(doc: Document, name: str) -> ExportResult:
    """Binary little-endian PLY: one merged mesh with normals and RGBA vertex colours."""
    report = LossReport(input=doc.path or "", output=f"{name}.ply")
    _, meshes, others = _prepare(doc, report, want_normals=True)
    if not meshes:
        raise InteropError("nothing to triangulate for PLY: the scene has only lines and markers" if others
                           else "nothing to export: the scene draws no geometry")
    _drop_non_mesh(report, meshes, others, "PLY")
    pts, tris, normals, rgba, _ = _merged(meshes)
    vdt = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4"),
                    ("red", "u1"), ("green", "u1"), ("blue", "u1"), ("alpha", "u1")])
    verts = np.empty(len(pts), vdt)
    for i, k in enumerate("xyz"):
        verts[k] = pts[:, i]
        verts["n" + k] = normals[:, i]
    for i, k in enumerate(("red", "green", "blue", "alpha")):
        verts[k] = rgba[:, i]
    fdt = np.dtype([("n", "u1"), ("i", "<i4", (3,))])
    faces = np.empty(len(tris), fdt)
    faces["n"] = 3
    faces["i"] = tris
    header = ("ply\nformat binary_little_endian 1.0\ncomment exported by 3DMF Studio\n"
              f"element vertex {len(pts)}\n"
              "property float x\nproperty float y\nproperty float z\n"
              "property float nx\nproperty float ny\nproperty float nz\n"
              "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n"
              f"element face {len(tris)}\nproperty list uchar int vertex_indices\nend_header\n")
    _finish(report, meshes, len(meshes), 0)
    return ExportResult({f"{name}.ply": header.encode() + verts.tobytes() + faces.tobytes()}, report)


def export_stl(doc: Document, name: str) -> ExportResult:
    """Binary STL: one merged triangle soup with facet normals (colours, UVs and textures are not kept)."""
    report = LossReport(input=doc.path or "", output=f"{name}.stl")
    _, meshes, others = _prepare(doc, report, want_normals=False)
    if not meshes:
        raise InteropError("nothing to triangulate for STL: the scene has only lines and markers" if others
                           else "nothing to triangulate for STL: the scene draws no geometry")
    _drop_non_mesh(report, meshes, others, "STL")
    if any(m.colors is not None or m.item.material.diffuse != (1.0, 1.0, 1.0) for m in meshes):
        report.add("colors-dropped", "", "STL keeps no colours")
    pts = np.concatenate([np.asarray(m.points, np.float32)[m.cells] for m in meshes])  # (m, 3, 3)
    with np.errstate(all="ignore"):
        p = pts.astype(np.float64)
        fn = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        length = np.linalg.norm(fn, axis=1)
        fn = fn / np.where(length == 0, 1.0, length)[:, None]
    rec = np.zeros(len(pts), np.dtype([("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("attr", "<u2")]))
    rec["n"] = fn
    rec["v"] = pts
    head = b"binary STL exported by 3DMF Studio".ljust(80, b" ")
    _finish(report, meshes, len(meshes), 0)
    return ExportResult({f"{name}.stl": head + np.uint32(len(rec)).astype("<u4").tobytes() + rec.tobytes()}, report)

"""Scene evaluation: the document traversed as QuickDraw 3D would draw it.

Transforms accumulate in file order; groups push and pop state (unless
their DisplayGroupState says Inline); attribute sets, styles and shaders met
in a group apply to the objects after them; a geometry's own attribute set,
then its face/vertex set lists and TriMesh attribute arrays, override what it
inherits.  References are drawn at each place they occur, with the instance
path (``.../r``) so that each instance can be picked on its own.

These rules live here only.  Code that needs to know what the traversal does
(the property panel's effective attributes, incremental re-evaluation) runs
a :class:`Traversal` with :class:`Hooks` instead of restating them::

    class Hooks:                                   # every method is optional
        enter(node, path, state) -> bool           # about to take effect; False skips it (raise StopTraversal to end)
        applied(node, path, state)                 # a transform, style, attribute set or shader changed ``state``
        push(group, path, state) / pop(...)        # a group began / ended a scope of its own (not for Inline groups)
        enter_hidden(group, path, state) -> bool   # walk a group that is not drawn (DoNotDraw, InfoGroup, unused IOProxy representations)?
        drawn(item, node, path)                    # a DrawItem, LightItem or CameraItem was added to the scene

    scene = walk(doc, MyHooks())                   # or Traversal(hooks).run(doc.roots)

Evaluation is total: whatever a readable document holds, it returns a scene
and raises nothing.  What it cannot draw faithfully becomes a
:class:`~threedmf.model.findings.Finding` in ``Scene.findings`` with the
object's path: parametric subdivision clipped to :data:`TRIANGLE_BUDGET`
triangles per object (and :data:`SCENE_BUDGET` for all of them), references
that expand past :data:`MAX_INSTANCED` objects, non-finite subdivision values, non-finite transforms
(skipped), points that are not finite (their cells are not drawn and they are
left out of the bounds), set lists and attribute arrays that name parts the
object does not have, and anything that could not be tessellated.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Iterator

import numpy as np

from ..attribute_arrays import ARRAY_POSITIONS
from ..catalogue_data import ATTRIBUTE_ARRAY_TYPES
from ..findings import ERROR, INFO, WARNING, Finding
from ..node import Node, Ref, UnknownNode
from ..paths import format_path
from .drawitem import CameraItem, DrawItem, LightItem, Material, Scene
from .pixels import PixelError, decode_bitmap, decode_image
from .tessellate import TESSELLATORS, TRIANGLE_BUDGET, Piece, Subdivision, cap_pieces, trimesh_edges
from .transforms import IDENTITY, MATRIX_OF, apply, apply_vectors

#: TriMesh AttributeArray attributes the renderer draws (the others are kept, not drawn).
DRAWN_ARRAY_ATTRIBUTES = frozenset({"DiffuseColor", "TransparencyColor", "Normal", "SurfaceUV", "ShadingUV"})

INLINE, DO_NOT_DRAW, DO_NOT_PICK = 0x01, 0x02, 0x10
ORDERED = ["transform", "style", "attribute-set", "shader", "geometry", "group"]
MAX_DEPTH = 256  # nested groups and references deeper than this are not drawn (a cycle, or a hostile file)
MAX_REF_DEPTH = 64
#: Objects drawn through references at most (a file whose references nest and branch would otherwise
#: expand exponentially: ten levels of groups that each reference the next twice draw 1024 copies).
MAX_INSTANCED = 200_000
#: Triangles (or segments) all parametric objects together may generate; past it each object gets a coarse
#: :data:`MIN_OBJECT_BUDGET`, still above every display default, so only absurd subdivisions notice.
SCENE_BUDGET = 4 * TRIANGLE_BUDGET
MIN_OBJECT_BUDGET = 2048

Path = tuple  # of str steps, as in threedmf.model.paths

__all__ = ["DO_NOT_DRAW", "DO_NOT_PICK", "Hooks", "INLINE", "ORDERED", "State", "SCENE_BUDGET", "StopTraversal", "TRIANGLE_BUDGET",
           "Traversal", "attribute_entries", "attribute_layers", "attribute_value", "attributes_of", "deref", "evaluate",
           "highlight_entries", "material_of", "own_attribute_sets", "resolve_set_list", "set_list_members", "walk"]


@dataclass
class State:
    """What the objects met so far pass on to the ones after them (copied on a group's entry)."""

    matrix: np.ndarray = field(default_factory=lambda: IDENTITY.copy())
    attrs: dict = field(default_factory=dict)
    fill: int = 0
    backfacing: int = 0
    interpolation: int = 1
    orientation: int = 0
    subdivision: tuple = (2, 20.0, 0)  # QD3D's view default; only an explicit style is honoured in pixels
    subdivision_set: bool = False
    highlight: dict | None = None
    pick_id: int | None = None
    pick_parts: int = 0
    pickable: bool = True
    cast_shadows: bool = True
    receive_shadows: bool = True
    shader: Node | None = None
    illumination: str = "Phong"

    def copy(self) -> "State":
        return replace(self, matrix=self.matrix.copy(), attrs=dict(self.attrs))


class StopTraversal(Exception):
    """Raised by a hook to end the traversal at once (``run`` returns the scene made so far)."""


class Hooks:
    """Extension points of a :class:`Traversal`; the defaults change nothing (see the module docstring)."""

    def enter(self, node: Node, path: Path, state: State) -> bool:
        """Called for every object met in a sequence or a group (a reference, then its target); False skips it.

        The contents of a ViewHints (its camera, lights, image size) belong to it and are not entered.
        """
        return True

    def applied(self, node: Node, path: Path, state: State) -> None:
        """``node`` (a transform, style, attribute set or shader) has just changed ``state``."""

    def push(self, group: Node, path: Path, state: State) -> None:
        """A group begins a scope of its own: ``state`` is the group's copy, dropped at :meth:`pop`."""

    def pop(self, group: Node, path: Path, state: State) -> None:
        """The group's scope ends; the state before :meth:`push` applies again."""

    def enter_hidden(self, group: Node, path: Path, state: State) -> bool:
        """Whether to walk a group that is not drawn; its members are then all walked, in the group's order."""
        return False

    def drawn(self, item: DrawItem | LightItem | CameraItem, node: Node, path: Path) -> None:
        """``item`` was added to the scene for ``node``."""


_NO_HOOKS = Hooks()


def evaluate(doc) -> Scene:
    """The document's scene: what QuickDraw 3D would draw, as numpy draw items, with findings."""
    return Traversal().run(doc.roots)


def walk(doc, hooks: Hooks, state: State | None = None) -> Scene:
    """Traverse ``doc`` as :func:`evaluate` does, calling ``hooks`` along the way."""
    return Traversal(hooks).run(doc.roots, state)


class Traversal:
    """One pass over objects in drawing order, building ``scene``.

    ``run`` walks a top-level sequence; ``visit`` one object from a given state
    (incremental evaluation evaluates one top-level object at a time).  The
    scene may come prefilled with cameras and an image size seen earlier:
    ScreenSpace subdivision measures pixels with them.
    """

    def __init__(self, hooks: Hooks | None = None, scene: Scene | None = None):
        self.hooks = hooks or _NO_HOOKS
        self.scene = scene if scene is not None else Scene()
        self.depth = 0
        self.ref_depth = 0  # references being followed
        self.instanced = 0  # objects visited through references so far (see MAX_INSTANCED)
        self.generated = 0  # triangles parametric objects generated so far (see SCENE_BUDGET)
        self._matrix = None  # the last matrix seen and (is identity, mirrors): most items share their matrix
        self._matrix_info = (True, False)

    # -- traversal -----------------------------------------------------------------------
    def run(self, roots: list[Node], state: State | None = None) -> Scene:
        """Walk a top-level sequence from ``state`` (a fresh State by default); returns the scene."""
        state = state if state is not None else State()
        with np.errstate(all="ignore"):  # damaged numbers become findings, not warnings
            try:
                for i, node in enumerate(roots):
                    self._visit(node, ("%d" % i,), state)
            except StopTraversal:
                pass
        return self.scene

    def visit(self, node: Node, path: Path, state: State) -> None:
        """What one object at ``path`` does, from ``state``: change the state, draw, or walk its members."""
        with np.errstate(all="ignore"):
            self._visit(node, path, state)

    def _visit(self, node: Node, path: Path, state: State) -> None:
        if not self.hooks.enter(node, path, state):
            return
        if self.ref_depth:
            self.instanced += 1
            if self.instanced > MAX_INSTANCED:
                if self.instanced == MAX_INSTANCED + 1:
                    self.finding(WARNING, node, path, f"references expand to more than {MAX_INSTANCED} objects; "
                                                      "this one and the rest reached through references are not drawn")
                return
        if isinstance(node, Ref):
            if node.target is not None and self.depth < MAX_REF_DEPTH:
                self.depth += 1
                self.ref_depth += 1
                try:
                    self._visit(node.target, path + ("r",), state)
                finally:
                    self.depth -= 1
                    self.ref_depth -= 1
            return
        if isinstance(node, UnknownNode) or node.type is None:
            return
        try:
            self._dispatch(node, path, state)
        except StopTraversal:
            raise
        except Exception as exc:  # noqa: BLE001 - totality: one object's defect never stops the rest
            self.finding(ERROR, node, path, f"could not be evaluated ({type(exc).__name__}: {exc})")

    def _dispatch(self, node: Node, path: Path, state: State) -> None:
        t = node.type
        cat, name = t.category, t.name
        if node.members is not None:
            self.group(node, path, state)
            return
        if cat == "transform":
            self.transform(node, path, state)
        elif cat == "style":
            if t.state is None:
                return  # a style scene evaluation does not model (fog, anti-aliasing...)
            apply_style(node, state)
        elif name == "AttributeSet":
            state.attrs.update(attributes_of(node))
        elif name == "TextureShader":
            state.shader = node
        elif cat == "shader":
            state.illumination = name[:-len("Illumination")] if name.endswith("Illumination") else "Phong"
        elif cat == "geometry":
            self.geometry(node, path, state)
            return
        elif cat == "light":
            self.light(node, path, state)
            return
        elif cat == "camera":
            self.camera(node, path, state)
            return
        elif name == "ViewHints":
            self.view_hints(node, path, state)
            return
        else:
            return
        self.hooks.applied(node, path, state)

    def group(self, group: Node, path: Path, state: State) -> None:
        flags = 0
        for child in group.children:
            if child.type is not None and child.type.name == "DisplayGroupState":
                flags = _int(child.fields.get("traversal", 0))
        hidden = bool(flags & DO_NOT_DRAW) or group.type.name == "InfoGroup"
        if hidden and not self.hooks.enter_hidden(group, path, state):
            return
        inline = bool(flags & INLINE)
        inner = state if inline else state.copy()
        if flags & DO_NOT_PICK:
            inner.pickable = False
        members = list(enumerate(group.members))
        if group.type.name == "IOProxyDisplayGroup":
            shown = [(i, m) for i, m in members if not isinstance(m, UnknownNode)][:1]
            if shown != members and not hidden and self.hooks.enter_hidden(group, path, state):
                shown = members
            members = shown
        elif group.type.name == "OrderedDisplayGroup":
            members.sort(key=lambda im: ORDERED.index(im[1].category) if im[1].category in ORDERED else len(ORDERED))
        if not inline:
            self.hooks.push(group, path, inner)
        self.depth += 1
        try:
            if self.depth < MAX_DEPTH:
                for i, member in members:
                    self._visit(member, path + ("m%d" % i,), inner)
            else:
                self.finding(WARNING, group, path, f"nested more than {MAX_DEPTH} deep; its members are not drawn")
        finally:
            self.depth -= 1
            if not inline:
                self.hooks.pop(group, path, inner)

    def transform(self, node: Node, path: Path, state: State) -> None:
        name = node.type.name
        if name == "Reset":
            state.matrix = IDENTITY.copy()
            return
        make = MATRIX_OF.get(name)
        if make is None:
            return
        m = make(node.fields)
        if not np.all(np.isfinite(m)):
            self.finding(WARNING, node, path, "its matrix is not finite; the transform is ignored")
            return
        combined = m @ state.matrix
        if not np.all(np.isfinite(combined)):
            self.finding(WARNING, node, path, "the accumulated transform overflows; the transform is ignored")
            return
        state.matrix = combined

    def finding(self, severity: str, node: Node | None, path: Path, message: str) -> None:
        what = node.type_name if node is not None else "object"
        self.scene.findings.append(Finding(severity, f"{what}: {message}", format_path(path)))

    # -- geometry ----------------------------------------------------------------------------
    def geometry(self, node: Node, path: Path, state: State) -> None:
        make = TESSELLATORS.get(node.type.name)
        if make is None or node.raw is not None:
            self.finding(INFO, node, path, "is not drawn yet")
            return
        lists: dict[str, Node] = {}
        caps = 0
        cap_sets: dict[str, dict] = {}
        arrays: list[Node] = []
        for child in node.children:
            target = deref(child)
            if target is None or target.type is None:
                continue
            tname = target.type.name
            if tname in ("FaceAttributeSetList", "VertexAttributeSetList", "GeometryAttributeSetList", "MeshCorners", "MeshEdges"):
                lists[tname] = target
            elif tname == "Caps":
                caps = _int(target.fields.get("caps", 0))
            elif tname in ("TopCapAttributeSet", "BottomCapAttributeSet", "FaceCapAttributeSet", "InteriorCapAttributeSet"):
                inner = next((deref(c) for c in target.children), None)
                if inner is not None and inner.type is not None:
                    cap_sets[tname[:-len("CapAttributeSet")].lower()] = attributes_of(inner)
            elif tname == "AttributeArray":
                arrays.append(target)
        attrs = dict(state.attrs)
        for _layer, _set_path, _shared, entries in attribute_layers(node, path, state):
            attrs.update((name, value) for name, value, _where in entries)
        sub = self.screen_space(state, node, path)
        sub.budget = max(min(TRIANGLE_BUDGET, SCENE_BUDGET - self.generated), MIN_OBJECT_BUDGET)
        name = node.type.name
        try:
            pieces = make(node, sub)
            if name == "TriMesh" and state.fill == 1 and _int(node.fields.get("numEdges", 0)):
                pieces = [trimesh_edges(node)]  # edge fill draws the TriMesh's own edge list
            if name in ("Cone", "Cylinder") and caps:
                pieces += cap_pieces(node, sub, caps, name == "Cone")
            if name == "Mesh" and state.fill == 1 and "MeshEdges" in lists:
                pieces = [mesh_edges(node, lists["MeshEdges"])]  # edge fill draws the Mesh's own edge list
        except (ValueError, IndexError, KeyError, TypeError, OverflowError, MemoryError) as exc:
            self.finding(WARNING, node, path, f"could not be tessellated ({type(exc).__name__}: {exc})")
            return
        for note in sub.notes:
            self.finding(WARNING, node, path, note)
        if not getattr(make, "faceted", True):
            self.generated += sum(len(piece.cells) for piece in pieces)
        for piece in pieces:
            own = dict(attrs)
            if piece.role != "face" or "face" in cap_sets:
                own.update(cap_sets.get(piece.role, {}))
            item = self.item(node, path, piece, own, state)
            if piece.role == "face":
                self.apply_part_attributes(item, lists, arrays, own, state.matrix, node, path)
                if "MeshEdges" in lists and item.kind == "lines":
                    _edge_colors(item, lists["MeshEdges"], own)
                if "MeshCorners" in lists and item.kind == "triangles":
                    apply_corners(item, lists["MeshCorners"], state.matrix)
                if name == "TriMesh" and item.kind == "triangles" and _int(node.fields.get("numEdges", 0)):
                    edges = np.asarray(node.fields["edges"], np.int64)
                    if edges.size % 4 == 0:
                        item.edge_list = edges.reshape(-1, 4)[:, :2]
            if name in ("Marker", "PixmapMarker"):
                self.marker_image(node, item, path)
            if not self.sane(item, node, path):
                continue
            self.scene.items.append(item)
            self.hooks.drawn(item, node, path)

    def sane(self, item: DrawItem, node: Node, path: Path) -> bool:
        """Drop cells that name points the object does not have or points that are not finite (reported).

        Points that are not finite stay in the arrays (part numbering) but get a
        finite stand-in, so no bounds, fit or pick ever sees them; an item with no
        finite point is not drawn at all.
        """
        n = len(item.points)
        if n == 0 and not len(item.cells):
            return True
        if n and (not item.cells.size or (item.cells.min() >= 0 and item.cells.max() < n)) \
                and math.isfinite(float(item.points.sum())):
            return True  # the common case, in three reductions (a sum that overflows takes the long way)
        cells = item.cells.reshape(len(item.cells), -1) if len(item.cells) else item.cells.reshape(0, 1)
        in_range = ((cells >= 0) & (cells < n)).all(axis=1)
        good = np.isfinite(item.points).all(axis=1) if n else np.ones(0, bool)
        all_good = bool(good.all())
        if in_range.all() and all_good:
            return True
        if n and not good.any():
            self.finding(WARNING, node, path, f"none of its {n} points is finite; it is not drawn")
            return False
        keep = in_range.copy()
        keep[in_range] = good[cells[in_range]].all(axis=1)
        if not in_range.all():
            self.finding(WARNING, node, path, f"{int((~in_range).sum())} of its cells name points it does not have; "
                                              "they are not drawn")
        if not all_good:
            self.finding(WARNING, node, path, f"{int((~good).sum())} of its {n} points are not finite; the cells using "
                                              "them are not drawn and they are left out of the bounds")
            points = item.points.copy()
            points[~good] = points[good][0] if good.any() else 0.0
            item.points = points
        for name in ("cells", "cell_parts", "cell_colors", "cell_opacity"):
            values = getattr(item, name)
            if values is not None and len(values) == len(keep):
                setattr(item, name, values[keep])
        return True

    def screen_space(self, state: State, node: Node, path: Path) -> Subdivision:
        """The subdivision to tessellate with; ScreenSpace (c1 = longest edge in pixels) becomes a world length.

        Uses the first camera seen so far and the object's distance from it; with no camera yet the
        style is left to the tessellator's display default.
        """
        method, c1, c2 = state.subdivision
        sub = Subdivision(_int(method), _num(c1), _num(c2))
        if sub.method != 2 or not state.subdivision_set or not self.scene.cameras or not sub.c1:
            return sub
        cam = self.scene.cameras[0]
        height_px = (self.scene.image_size or (800, 600))[1]
        if cam.ortho is not None:
            world_per_px = abs(cam.ortho[1] - cam.ortho[3]) / max(height_px, 1)
        else:
            origin = np.asarray(node.fields.get("origin", node.fields.get("location", (0.0, 0.0, 0.0))), np.float64)
            where = apply(state.matrix, origin.reshape(1, 3))[0]
            distance = max(float(np.linalg.norm(where - np.asarray(cam.location))), cam.hither)
            world_per_px = 2 * distance * np.tan(cam.field_of_view / 2) / max(height_px, 1)
        return Subdivision(1, float(sub.c1) * float(world_per_px), 0)

    def marker_image(self, node: Node, item: DrawItem, path: Path) -> None:
        try:
            item.image = decode_bitmap(node, item.material.diffuse) if node.type.name == "Marker" else decode_image(node)
        except (PixelError, KeyError, ValueError, MemoryError) as exc:
            self.finding(INFO, node, path, f"image not shown ({exc})")
            return
        item.image_offset = (_int(node.fields.get("xOffset", 0)), _int(node.fields.get("yOffset", 0)))

    def matrix_info(self, matrix: np.ndarray) -> tuple[bool, bool]:
        """(is the identity, mirrors) of a state's matrix, worked out once per matrix object."""
        if matrix is not self._matrix:
            self._matrix = matrix
            self._matrix_info = (matrix.shape == (4, 4) and bool(np.array_equal(matrix, IDENTITY)),
                                 bool(np.linalg.det(matrix[:3, :3]) < 0))
        return self._matrix_info

    def item(self, node: Node, path: Path, piece: Piece, attrs: dict, state: State) -> DrawItem:
        identity, mirrored = self.matrix_info(state.matrix)
        points = np.asarray(piece.points, np.float64) if identity else apply(state.matrix, piece.points)
        normals = None
        if piece.normals is not None:
            normals = apply_vectors(state.matrix, piece.normals)
        shader = attrs.get("TextureShader", state.shader)
        texture, uv_transform, wrap = _texture_of(shader)
        if shader is not None and texture is None:
            self.finding(INFO, node, path, "its texture cannot be shown (compressed, mipmapped or unreadable); drawn untextured")
        cells = piece.cells
        if piece.kind == "triangles" and (state.orientation == 1) != bool(mirrored):
            cells = cells[:, ::-1]  # Clockwise front faces (or a mirroring transform): keep the spec's front side
        return DrawItem(
            path=path, type_name=node.type.name, kind=piece.kind, points=points, cells=cells,
            cell_parts=piece.cell_parts, point_parts=piece.point_parts, material=material_of(attrs, state.illumination),
            normals=normals, uvs=piece.uvs, texture=texture, uv_transform=uv_transform, wrap=wrap,
            fill=state.fill, backfacing=state.backfacing, interpolation=state.interpolation,
            highlighted=bool(attrs.get("HighlightState")), pick_id=state.pick_id, pick_parts=state.pick_parts,
            pickable=state.pickable, cast_shadows=state.cast_shadows, receive_shadows=state.receive_shadows)

    def apply_part_attributes(self, item: DrawItem, lists: dict, arrays: list, base: dict, matrix: np.ndarray,
                              node: Node | None = None, path: Path = ()) -> None:
        """Face/vertex set lists and TriMesh attribute arrays become per-cell and per-point colours.

        Parts a list or array names that the drawn object does not have are reported and ignored.
        """
        diffuse = np.asarray(base.get("DiffuseColor", (1.0, 1.0, 1.0)), np.float64)
        n_cells = int(item.cell_parts.max(initial=-1)) + 1
        n_points = int(item.point_parts.max(initial=-1)) + 1
        face_list = lists.get("FaceAttributeSetList") or lists.get("GeometryAttributeSetList")
        if face_list is not None:
            sets = self._sets_within(resolve_set_list(face_list), n_cells, face_list, path, "faces")
            colors = _colors_for(sets, item.cell_parts, diffuse)
            if colors is not None:
                item.cell_colors = colors
        vertex_list = lists.get("VertexAttributeSetList")
        if vertex_list is not None:
            sets = self._sets_within(resolve_set_list(vertex_list), n_points, vertex_list, path, "vertices")
            colors = _colors_for(sets, item.point_parts, diffuse)
            if colors is not None:
                item.point_colors = colors
            uvs = _uv_for(sets, item.point_parts)
            if uvs is not None:
                item.uvs = uvs
        uv_name = None
        for arr in arrays:
            f = arr.fields
            name, width = ATTRIBUTE_ARRAY_TYPES.get(_int(f.get("attributeType", 0)), (None, 0))
            where = ARRAY_POSITIONS.get(_int(f.get("positionOfArray", 0)))
            if name not in DRAWN_ARRAY_ATTRIBUTES or where is None:
                continue
            values = np.asarray(f.get("values", ()), np.float64).reshape(-1)
            if values.size % width:
                self.finding(WARNING, arr, path, f"{values.size} values do not make rows of {width}; ignored")
                continue
            rows = values.reshape(-1, width)
            element, colour = where.element, name in ("DiffuseColor", "TransparencyColor")
            if element == "edge" and item.kind == "lines" and name == "DiffuseColor":  # edge colours of an edge-filled TriMesh
                parts = item.cell_parts
            elif element == "triangle" and item.kind == "triangles" and colour:
                parts = item.cell_parts
            elif element == "vertex":
                parts = np.maximum(item.point_parts, 0)
            else:
                continue
            if len(parts) and (int(parts.max()) >= len(rows) or int(parts.min()) < 0):
                self.finding(WARNING, arr, path, f"holds {len(rows)} entries but the object has {int(parts.max()) + 1} "
                                                 f"{'faces' if parts is item.cell_parts else 'points'}; ignored")
                continue
            per_cell = element != "vertex"
            if name == "DiffuseColor" and per_cell:
                item.cell_colors = rows[parts]
            elif name == "DiffuseColor":
                item.point_colors = rows[parts]
            elif name == "TransparencyColor" and per_cell:
                item.cell_opacity = rows.mean(axis=1)[parts]
            elif name == "TransparencyColor":
                item.point_opacity = rows.mean(axis=1)[parts]
            elif name == "Normal":
                item.normals = apply_vectors(matrix, rows)[parts]
            elif name == "ShadingUV" or uv_name != "ShadingUV":  # ShadingUV wins over SurfaceUV
                item.uvs = rows[parts]
                uv_name = name

    def _sets_within(self, sets: dict[int, dict], size: int, list_node: Node, path: Path, what: str) -> dict[int, dict]:
        beyond = [k for k in sets if k >= size or k < 0]
        if not beyond:
            return sets
        self.finding(WARNING, list_node, path, f"names {what} up to {max(beyond)} but the object has {size}; "
                                               f"{len(beyond)} entries ignored")
        return {k: v for k, v in sets.items() if 0 <= k < size}

    # -- view hints, lights, cameras ---------------------------------------------------------------
    def view_hints(self, node: Node, path: Path, state: State) -> None:
        for i, child in enumerate(node.children):
            target = deref(child)
            if target is None or target.type is None:
                continue
            cpath = path + ("c%d" % i,)
            name = target.type.name
            try:
                if name == "ImageDimensions":
                    self.scene.image_size = (max(_int(target["width"]), 0), max(_int(target["height"]), 0))
                elif name == "ImageClearColor":
                    c = target["color"]
                    self.scene.clear_color = tuple(c) if len(c) == 4 else (1.0, *c)
                elif target.category == "light":
                    self.light(target, cpath, state)
                elif target.type.name == "LightGroup":
                    for j, member in enumerate(target.members or []):
                        m = deref(member)
                        if m is not None and m.category == "light":
                            self.light(m, cpath + ("m%d" % j,), state)
                elif target.category == "camera":
                    self.camera(target, cpath, state)
            except (StopTraversal, RecursionError):
                raise
            except Exception as exc:  # noqa: BLE001 - totality
                self.finding(ERROR, target, cpath, f"could not be evaluated ({type(exc).__name__}: {exc})")

    def light(self, node: Node, path: Path, state: State) -> None:
        f = node.fields
        data = next((c for c in node.children if c.type is not None and c.type.name == "LightData"), None)
        on, brightness, color = True, 1.0, (1.0, 1.0, 1.0)
        if data is not None:
            on, brightness, color = bool(data["isOn"]), float(data["brightness"]), tuple(data["color"])
        kind = node.type.name[:-len("Light")].lower()  # AmbientLight -> ambient ...
        item = LightItem(kind, color, brightness, on, path=path)
        m = state.matrix
        if "direction" in f:
            item.direction = tuple((np.asarray(f["direction"], np.float64) @ m[:3, :3]).tolist())
        if "orientation" in f and node.type.name == "SpotLight":
            item.direction = tuple((np.asarray(f["orientation"], np.float64) @ m[:3, :3]).tolist())
        if "location" in f:
            item.position = tuple(apply(m, np.array([f["location"]], np.float64))[0].tolist())
        if "attenuation" in f:
            item.attenuation = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)][min(max(_int(f["attenuation"]), 0), 2)]
        elif "attenuationC0" in f:
            item.attenuation = (f["attenuationC0"], f["attenuationC1"], f["attenuationC2"])
        if node.type.name == "SpotLight":
            item.outer_angle, item.falloff = f["outerAngle"], _int(f["fallOff"])
        self.scene.lights.append(item)
        self.hooks.drawn(item, node, path)

    def camera(self, node: Node, path: Path, state: State) -> None:
        f = node.fields
        cam = CameraItem({"OrthographicCamera": "orthographic", "ViewPlaneCamera": "viewplane"}.get(node.type.name, "perspective"),
                         path=path)
        for child in node.children:
            c = deref(child)
            if c is None or c.type is None:
                continue
            if c.type.name == "CameraPlacement":
                cam.location, cam.point_of_interest, cam.up = tuple(c["location"]), tuple(c["pointOfInterest"]), tuple(c["upVector"])
            elif c.type.name == "CameraRange":
                cam.hither, cam.yon = float(c["hither"]), float(c["yon"])
            elif c.type.name == "CameraViewPort":
                cam.viewport = (*c["origin"], float(c["width"]), float(c["height"]))
        if node.type.name == "ViewAngleAspectCamera":
            cam.field_of_view, cam.aspect = float(f["fieldOfView"]), float(f["aspectRatioXtoY"]) or 1.0
        elif node.type.name == "OrthographicCamera":
            cam.ortho = (f["left"], f["top"], f["right"], f["bottom"])
        elif node.type.name == "ViewPlaneCamera":
            d = max(float(f["viewPlane"]), 1e-9)
            cam.field_of_view = 2 * float(np.arctan2(float(f["halfHeightAtViewPlane"]), d))
            cam.aspect = float(f["halfWidthAtViewPlane"]) / max(float(f["halfHeightAtViewPlane"]), 1e-9)
            cam.center = (float(f["centerXOnViewPlane"]) / max(float(f["halfWidthAtViewPlane"]), 1e-9),
                          float(f["centerYOnViewPlane"]) / max(float(f["halfHeightAtViewPlane"]), 1e-9))
        self.scene.cameras.append(cam)
        self.hooks.drawn(cam, node, path)


# -- styles ---------------------------------------------------------------------------------------

def apply_style(node: Node, state: State) -> None:
    """What a style does to the state, by the entry its catalogue type names (``ObjectType.state``)."""
    key = node.type.state
    f = node.fields
    if key == "subdivision":
        state.subdivision = (_int(f.get("method", 0)), _num(f.get("c1", 0)), _num(f.get("c2", 0)))
        state.subdivision_set = True
    elif key == "highlight":
        state.highlight = {name: value for name, value, _where in highlight_entries(node, ())}
    else:
        spec = next(iter(node.type.all_fields.values()), None)
        if spec is None:
            return
        value = f.get(spec.name, spec.default)
        setattr(state, key, bool(value) if spec.enum == "Boolean" else _int(value))


def _int(value: Any) -> int:
    """An integer field value, whatever an edit or a damaged file put there (non-finite numbers give 0)."""
    try:
        return int(value)
    except (TypeError, ValueError, OverflowError):
        return 0


def _num(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        return 0.0


# -- attributes ---------------------------------------------------------------------------------

def deref(node: Node | None) -> Node | None:
    """A reference stands for its target wherever an object may appear."""
    return node.target if isinstance(node, Ref) else node


def attribute_value(node: Node):
    """The value an attribute object contributes: its one field, or the tuple of its fields."""
    f = node.fields
    return next(iter(f.values())) if len(f) == 1 else tuple(f.values())


def attribute_entries(attr_set: Node, set_path: Path) -> list[tuple[str, Any, Path]]:
    """(type name, value, path of the attribute object) for each attribute of an AttributeSet, in order (later wins).

    A TextureShader child is the set's surface shader.
    """
    out = []
    for i, child in enumerate(attr_set.children):
        target = deref(child)
        if target is None or target.type is None:
            continue
        where = set_path + ("c%d" % i,) + (("r",) if isinstance(child, Ref) else ())
        if target.category == "attribute":
            out.append((target.type.name, attribute_value(target), where))
        elif target.type.name == "TextureShader":
            out.append(("TextureShader", target, where))
    return out


def attributes_of(attr_set: Node) -> dict:
    """Attribute type name -> value for the children of an AttributeSet (a TextureShader child is its surface shader)."""
    return {name: value for name, value, _where in attribute_entries(attr_set, ())}


def highlight_entries(style: Node, style_path: Path) -> list[tuple[str, Any, Path]]:
    """The attributes a HighlightStyle gives highlighted geometry, with their paths (later wins).

    Its AttributeSet children count; sloppy files put attributes directly in it, which count too.
    """
    out = []
    for i, child in enumerate(style.children):
        target = deref(child)
        if target is None or target.type is None:
            continue
        cpath = style_path + ("c%d" % i,) + (("r",) if isinstance(child, Ref) else ())
        if target.type.name == "AttributeSet":
            out.extend(attribute_entries(target, cpath))
        elif target.category == "attribute":
            out.append((target.type.name, attribute_value(target), cpath))
    return out


def own_attribute_sets(node: Node, path: Path) -> list[tuple[Path, Node, bool]]:
    """(path, AttributeSet, reached through a reference) for each AttributeSet child of a geometry, in order."""
    base = path + (("r",) if isinstance(node, Ref) else ())
    target = deref(node)
    out = []
    for i, child in enumerate(target.children if target is not None else ()):
        inner = deref(child)
        if inner is not None and inner.type is not None and inner.type.name == "AttributeSet":
            shared = isinstance(child, Ref)
            out.append((base + ("c%d" % i,) + (("r",) if shared else ()), inner, shared))
    return out


def attribute_layers(node: Node, path: Path, state: State) -> Iterator[tuple[str, Path | None, bool, list]]:
    """What a geometry's surface attributes are combined from on top of ``state.attrs``, in the order they apply.

    Yields ``(layer, set path, shared, entries)``: each own AttributeSet (``"here"``), then,
    when the result is highlighted (HighlightState true) and a HighlightStyle is in scope,
    its attributes (``"highlight"``; their paths are relative to the style).
    """
    highlighted = bool(state.attrs.get("HighlightState"))
    for set_path, set_node, shared in own_attribute_sets(node, path):
        entries = attribute_entries(set_node, set_path)
        for name, value, _where in entries:
            if name == "HighlightState":
                highlighted = bool(value)
        yield "here", set_path, shared, entries
    if state.highlight is not None and highlighted:
        yield "highlight", None, False, [(name, value, None) for name, value in state.highlight.items()]


def material_of(attrs: dict, illumination: str) -> Material:
    transparency = attrs.get("TransparencyColor", (1.0, 1.0, 1.0))
    return Material(
        diffuse=tuple(attrs.get("DiffuseColor", (1.0, 1.0, 1.0))),
        specular=tuple(attrs.get("SpecularColor", (0.5, 0.5, 0.5))),
        specular_control=float(attrs.get("SpecularControl", 4.0)),
        ambient=float(attrs.get("AmbientCoefficient", 1.0)),
        emissive=tuple(attrs.get("Quesa:EmissiveColor", (0.0, 0.0, 0.0))),
        opacity=(transparency[0] + transparency[1] + transparency[2]) / 3.0,
        illumination=illumination,
    )


def resolve_set_list(node: Node) -> dict[int, dict]:
    """Element index -> attributes, following Include/Exclude packing (§4.6)."""
    members = set_list_members(node)
    if not members:
        return {}
    sets = []
    for child in node.children:
        target = deref(child)
        sets.append(attributes_of(target) if target is not None and target.type is not None else {})
    return {element: sets[k] for element, k in members.items()}


def set_list_members(node: Node) -> dict[int, int]:
    """Element index (face, vertex...) -> position of its attribute set among the set list's children.

    Only as many elements as the list has attribute sets are worked out, so a list that
    claims 4294967295 objects costs no more than one that claims the truth.
    """
    f = node.fields
    n, packing = max(_int(f.get("nObjects", 0)), 0), _int(f.get("packing", 1))
    indices = np.asarray(f.get("indices", ()), np.int64).reshape(-1)
    count = len(node.children)
    if packing == 0:  # Include: the listed elements have sets, in order
        chosen = indices[:count] if len(indices) or count != n else np.arange(min(n, count))
    elif packing == 1:  # Exclude: every element but the listed ones, in order
        excluded = np.unique(indices[(indices >= 0) & (indices < n)])
        candidates = np.arange(min(n, count + len(excluded)), dtype=np.int64)
        chosen = candidates[~np.isin(candidates, excluded)][:count]
    else:
        return {}
    return {int(element): k for k, element in enumerate(chosen.tolist())}


def _colors_for(sets: dict[int, dict], parts: np.ndarray, default: np.ndarray) -> np.ndarray | None:
    if not any("DiffuseColor" in a for a in sets.values()):
        return None
    table_size = max(max(sets, default=0), int(parts.max(initial=0))) + 1
    table = np.tile(default, (table_size, 1))
    for element, attrs in sets.items():
        if "DiffuseColor" in attrs:
            table[element] = attrs["DiffuseColor"]
    return table[np.maximum(parts, 0)]


def _uv_for(sets: dict[int, dict], parts: np.ndarray) -> np.ndarray | None:
    key = "ShadingUV" if any("ShadingUV" in a for a in sets.values()) else "SurfaceUV"
    if not any(key in a for a in sets.values()):
        return None
    table = np.zeros((max(max(sets, default=0), int(parts.max(initial=0))) + 1, 2))
    for element, attrs in sets.items():
        if key in attrs:
            table[element] = attrs[key]
    return table[np.maximum(parts, 0)]


def _texture_of(shader: Node | None):
    if shader is None:
        return None, None, (0, 0)
    texture, uv, wrap = None, None, (0, 0)
    for child in shader.children:
        target = deref(child)
        if target is None or target.type is None:
            continue
        if target.category == "texture":
            texture = target
        elif target.type.name == "ShaderUVTransform":
            m = np.asarray(target["matrix"], np.float64)
            uv = m.reshape(3, 3) if m.size == 9 and np.all(np.isfinite(m)) else None
        elif target.type.name == "Shader":
            wrap = (_int(target["uBoundary"]), _int(target["vBoundary"]))
    return texture, uv, wrap


def mesh_edges(node: Node, edges_node: Node) -> Piece:
    """A Mesh's MeshEdges as segments between its vertices, numbered as listed."""
    pts = np.asarray(node.fields["vertices"], np.float64).reshape(-1, 3)
    pairs = np.asarray(edges_node.fields["edges"], np.int64).reshape(-1, 2)
    ok = np.all((pairs >= 0) & (pairs < len(pts)), axis=1)
    return Piece("lines", pts, pairs[ok], np.flatnonzero(ok), np.arange(len(pts)))


def _edge_colors(item: DrawItem, edges_node: Node, base: dict) -> None:
    """One AttributeSet child per MeshEdges edge: its DiffuseColor colours that edge."""
    sets = [attributes_of(deref(c)) for c in edges_node.children if deref(c) is not None and deref(c).type is not None]
    if not any("DiffuseColor" in a for a in sets):
        return
    default = np.asarray(base.get("DiffuseColor", (1.0, 1.0, 1.0)), np.float64)
    table = np.array([a.get("DiffuseColor", default) for a in sets] or [default], np.float64)
    item.cell_colors = table[np.minimum(item.cell_parts, len(table) - 1)]


def vertex_normals(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Area-weighted averages of the face normals at each point (what Gouraud shading uses)."""
    p = points[cells]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    out = np.zeros((len(points), 3))
    for k in range(3):
        out[:, k] = np.bincount(cells.reshape(-1), weights=np.repeat(face[:, k], 3), minlength=len(points))
    n = np.linalg.norm(out, axis=1, keepdims=True)
    return out / np.where(n == 0, 1.0, n)


def apply_corners(item: DrawItem, corners: Node, matrix: np.ndarray) -> None:
    """MeshCorners: a vertex as used by the listed faces gets its own attributes (a crease normal, a colour).

    Such a corner becomes a point of its own, so the faces around a crease no
    longer share one averaged normal.  When two corners claim the same face and
    vertex, the first one listed wins.  All corners are matched at once (one
    sort), so a mesh with many corners costs about as much as one with a few.
    """
    rag = corners.fields["corners"]
    sets = []
    for child in corners.children:
        target = deref(child)
        sets.append(attributes_of(target) if target is not None and target.type is not None else {})
    if not any("Normal" in a or "DiffuseColor" in a for a in sets):
        return
    vertex_of = np.asarray(rag.heads["vertexIndex"], np.int64)
    counts = np.diff(np.asarray(rag.offsets, np.int64))
    faces = np.asarray(rag.values, np.int64)
    n_points = len(item.points)
    if not len(vertex_of) or not len(item.cells) or len(counts) != len(vertex_of) or counts.sum() != len(faces):
        return
    corner_of_pair = np.repeat(np.arange(len(vertex_of)), counts)
    vertex_of_pair = vertex_of[corner_of_pair]
    ok = (vertex_of_pair >= 0) & (vertex_of_pair < n_points) & (faces >= 0)
    corner_of_pair, vertex_of_pair, faces = corner_of_pair[ok], vertex_of_pair[ok], faces[ok]
    if not len(faces):
        return
    span = np.int64(n_points + 1)
    pair_keys = faces * span + vertex_of_pair
    order = np.argsort(pair_keys, kind="stable")  # first listed corner first among equal keys
    sorted_keys = pair_keys[order]
    cells = item.cells.copy()
    cell_keys = item.cell_parts[:, None].astype(np.int64) * span + cells
    at = np.searchsorted(sorted_keys, cell_keys)
    hit = (at < len(sorted_keys)) & (sorted_keys[np.minimum(at, len(sorted_keys) - 1)] == cell_keys)
    if not hit.any():
        return
    corner_at = np.full(cells.shape, -1, np.int64)
    corner_at[hit] = corner_of_pair[order[at[hit]]]
    used = np.unique(corner_at[hit])  # corners that claim at least one drawn triangle corner, in listed order
    new_index = np.full(len(vertex_of), -1, np.int64)
    new_index[used] = n_points + np.arange(len(used))
    cells[hit] = new_index[corner_at[hit]]
    normals = item.normals if item.normals is not None else vertex_normals(item.points, item.cells)
    base_vertex = vertex_of[used]
    corner_normals = normals[base_vertex].copy()
    has_normal = [k for k, c in enumerate(used.tolist()) if c < len(sets) and "Normal" in sets[c]]
    if has_normal:
        given = np.array([sets[used[k]]["Normal"] for k in has_normal], np.float64).reshape(-1, 3)
        corner_normals[has_normal] = apply_vectors(matrix, given)
    item.cells = cells
    item.points = np.concatenate([item.points, item.points[base_vertex]])
    item.normals = np.concatenate([normals, corner_normals])
    vertex_rows = len(item.point_parts)
    item.point_parts = np.concatenate([item.point_parts, base_vertex])
    if item.point_colors is not None:
        colors = item.point_colors[base_vertex].copy()
        for k, c in enumerate(used.tolist()):
            if c < len(sets) and "DiffuseColor" in sets[c]:
                colors[k] = sets[c]["DiffuseColor"]
        item.point_colors = np.concatenate([item.point_colors, colors])
    if item.uvs is not None:
        item.uvs = item.uvs[np.maximum(item.point_parts, 0)] if len(item.uvs) == vertex_rows else None

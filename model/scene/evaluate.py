"""Scene evaluation: the document traversed as QuickDraw 3D would draw it.

Transforms accumulate in file order; groups push and pop state (unless
their DisplayGroupState says Inline); attribute sets, styles and shaders met
in a group apply to the objects after them; a geometry's own attribute set,
then its face/vertex set lists and TriMesh attribute arrays, override what it
inherits.  References are drawn at each place they occur, with the instance
path (``.../r``) so that each instance can be picked on its own.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..node import Node, Ref, UnknownNode
from .drawitem import CameraItem, DrawItem, LightItem, Material, Scene
from .pixels import PixelError, decode_bitmap, decode_image
from .tessellate import TESSELLATORS, cap_pieces, trimesh_edges
from .transforms import IDENTITY, MATRIX_OF, apply, apply_vectors

INLINE, DO_NOT_DRAW, DO_NOT_PICK = 0x01, 0x02, 0x10
ORDERED = ["transform", "style", "attribute-set", "shader", "geometry", "group"]


@dataclass
class State:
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


def evaluate(doc) -> Scene:
    scene = Scene()
    _Evaluator(scene).sequence(doc.roots, (), State(), top=True)
    return scene


class _Evaluator:
    def __init__(self, scene: Scene):
        self.scene = scene
        self.depth = 0

    # -- traversal -----------------------------------------------------------------------
    def sequence(self, nodes: list[Node], scope: tuple, state: State, top: bool = False, members: bool = False) -> None:
        for i, node in enumerate(nodes):
            path = scope + ((f"m{i}",) if members else (str(i),) if top else (f"c{i}",))
            self.node(node, path, state)

    def node(self, node: Node, path: tuple, state: State) -> None:
        if isinstance(node, Ref):
            if node.target is not None and self.depth < 64:
                self.depth += 1
                self.node(node.target, path + ("r",), state)
                self.depth -= 1
            return
        if isinstance(node, UnknownNode) or node.type is None:
            return
        cat = node.category
        name = node.type.name
        if node.members is not None:
            self.group(node, path, state)
        elif cat == "transform":
            if name == "Reset":
                state.matrix = IDENTITY.copy()
            elif name in MATRIX_OF:
                state.matrix = MATRIX_OF[name](node.fields) @ state.matrix
        elif cat == "style":
            self.style(node, state)
        elif name == "AttributeSet":
            state.attrs.update(attributes_of(node))
        elif name == "TextureShader":
            state.shader = node
        elif cat == "shader":
            state.illumination = {"LambertIllumination": "Lambert", "NULLIllumination": "NULL",
                                  "NondirectionalIllumination": "Nondirectional"}.get(name, "Phong")
        elif cat == "geometry":
            self.geometry(node, path, state)
        elif name == "ViewHints":
            self.view_hints(node, path, state)
        elif cat == "light":
            self.light(node, path, state)
        elif cat == "camera":
            self.camera(node, path, state)

    def group(self, group: Node, path: tuple, state: State) -> None:
        flags = 0
        for child in group.children:
            if child.type is not None and child.type.name == "DisplayGroupState":
                flags = int(child.fields.get("traversal", 0))
        if flags & DO_NOT_DRAW or group.type.name == "InfoGroup":
            return
        inner = state if flags & INLINE else state.copy()
        if flags & DO_NOT_PICK:
            inner.pickable = False
        members = list(enumerate(group.members))
        if group.type.name == "IOProxyDisplayGroup":
            members = [(i, m) for i, m in members if not isinstance(m, UnknownNode)][:1]
        elif group.type.name == "OrderedDisplayGroup":
            members.sort(key=lambda im: ORDERED.index(im[1].category) if im[1].category in ORDERED else len(ORDERED))
        self.depth += 1
        if self.depth < 256:
            for i, member in members:
                self.node(member, path + (f"m{i}",), inner)
        self.depth -= 1

    def style(self, node: Node, state: State) -> None:
        f = node.fields
        name = node.type.name
        if name == "FillStyle":
            state.fill = int(f["fill"])
        elif name == "BackfacingStyle":
            state.backfacing = int(f["backfacing"])
        elif name == "InterpolationStyle":
            state.interpolation = int(f["interpolation"])
        elif name == "OrientationStyle":
            state.orientation = int(f["orientation"])
        elif name == "SubdivisionStyle":
            state.subdivision = (int(f["method"]), f.get("c1", 0), f.get("c2", 0))
            state.subdivision_set = True
        elif name == "PickIDStyle":
            state.pick_id = int(f["id"])
        elif name == "CastShadowsStyle":
            state.cast_shadows = bool(f["castShadows"])
        elif name == "ReceiveShadowsStyle":
            state.receive_shadows = bool(f["receiveShadows"])
        elif name == "PickPartsStyle":
            state.pick_parts = int(f["parts"])
        elif name == "HighlightStyle":
            state.highlight = {}
            for child in node.children:
                target = _deref(child)
                if target is not None and target.type is not None and target.type.name == "AttributeSet":
                    state.highlight.update(attributes_of(target))
                elif target is not None and target.category == "attribute":  # sloppy files: attributes directly
                    state.highlight[target.type.name] = _attribute_value(target)

    # -- geometry ----------------------------------------------------------------------------
    def geometry(self, node: Node, path: tuple, state: State) -> None:
        make = TESSELLATORS.get(node.type.name)
        if make is None or node.raw is not None:
            self.scene.notes.append(f"{node.type_name} at {'/'.join(path)} is not drawn yet")
            return
        attrs = dict(state.attrs)
        lists: dict[str, Node] = {}
        caps = 0
        cap_sets: dict[str, dict] = {}
        arrays: list[Node] = []
        for child in node.children:
            target = _deref(child)
            if target is None or target.type is None:
                continue
            tname = target.type.name
            if tname == "AttributeSet":
                attrs.update(attributes_of(target))
            elif tname in ("FaceAttributeSetList", "VertexAttributeSetList", "GeometryAttributeSetList"):
                lists[tname] = target
            elif tname == "Caps":
                caps = int(target.fields["caps"])
            elif tname in ("TopCapAttributeSet", "BottomCapAttributeSet", "FaceCapAttributeSet", "InteriorCapAttributeSet"):
                inner = next((_deref(c) for c in target.children), None)
                if inner is not None:
                    cap_sets[tname[:-len("CapAttributeSet")].lower()] = attributes_of(inner)
            elif tname == "AttributeArray":
                arrays.append(target)
            elif tname in ("MeshCorners", "MeshEdges"):
                lists[tname] = target
        if state.highlight is not None and attrs.get("HighlightState"):
            attrs.update(state.highlight)
        subdivision = self.screen_space(state, node)
        try:
            pieces = make(node, subdivision)
            if node.type.name == "TriMesh" and state.fill == 1 and int(node.fields.get("numEdges", 0)):
                pieces = [trimesh_edges(node)]  # edge fill draws the TriMesh's own edge list
            if node.type.name in ("Cone", "Cylinder") and caps:
                pieces += cap_pieces(node, subdivision, caps, node.type.name == "Cone")
            if node.type.name == "Mesh" and state.fill == 1 and "MeshEdges" in lists:
                pieces = [mesh_edges(node, lists["MeshEdges"])]  # edge fill draws the Mesh's own edge list
        except (ValueError, IndexError, KeyError, TypeError) as exc:
            self.scene.notes.append(f"{node.type_name} at {'/'.join(path)} could not be tessellated ({exc})")
            return
        for piece in pieces:
            own = dict(attrs)
            if piece.role != "face" or "face" in cap_sets:
                own.update(cap_sets.get(piece.role, {}))
            item = self.item(node, path, piece, own, state)
            if piece.role == "face":
                self.apply_part_attributes(item, lists, arrays, own, state.matrix)
                if "MeshEdges" in lists and item.kind == "lines":
                    _edge_colors(item, lists["MeshEdges"], own)
                if "MeshCorners" in lists and item.kind == "triangles":
                    apply_corners(item, lists["MeshCorners"], state.matrix)
                if node.type.name == "TriMesh" and item.kind == "triangles" and int(node.fields.get("numEdges", 0)):
                    item.edge_list = np.asarray(node.fields["edges"], np.int64).reshape(-1, 4)[:, :2]
            if node.type.name in ("Marker", "PixmapMarker"):
                self.marker_image(node, item, path)
            self.scene.items.append(item)

    def screen_space(self, state: State, node: Node) -> tuple:
        """ScreenSpace subdivision (c1 = longest edge in pixels) as a world length, from the file's camera.

        Uses the first camera seen so far and the object's distance from it; with no camera yet the
        style is left to the tessellator's display default.
        """
        method, c1, c2 = state.subdivision
        if method != 2 or not state.subdivision_set or not self.scene.cameras or not c1:
            return state.subdivision
        cam = self.scene.cameras[0]
        height_px = (self.scene.image_size or (800, 600))[1]
        if cam.ortho is not None:
            world_per_px = abs(cam.ortho[1] - cam.ortho[3]) / max(height_px, 1)
        else:
            origin = np.asarray(node.fields.get("origin", node.fields.get("location", (0.0, 0.0, 0.0))), np.float64)
            where = apply(state.matrix, origin[None])[0]
            distance = max(float(np.linalg.norm(where - np.asarray(cam.location))), cam.hither)
            world_per_px = 2 * distance * np.tan(cam.field_of_view / 2) / max(height_px, 1)
        return (1, float(c1) * world_per_px, 0)

    def marker_image(self, node: Node, item: DrawItem, path: tuple) -> None:
        try:
            item.image = decode_bitmap(node, item.material.diffuse) if node.type.name == "Marker" else decode_image(node)
        except (PixelError, KeyError, ValueError) as exc:
            self.scene.notes.append(f"{node.type_name} at {'/'.join(path)}: image not shown ({exc})")
            return
        item.image_offset = (int(node.fields.get("xOffset", 0)), int(node.fields.get("yOffset", 0)))

    def item(self, node: Node, path: tuple, piece, attrs: dict, state: State) -> DrawItem:
        points = apply(state.matrix, piece.points)
        normals = None
        if piece.normals is not None:
            normals = apply_vectors(state.matrix, piece.normals)
        shader = attrs.get("TextureShader", state.shader)
        texture, uv_transform, wrap = _texture_of(shader)
        if shader is not None and texture is None:
            self.scene.notes.append(f"{node.type_name} at {'/'.join(path)}: its texture cannot be shown "
                                    "(compressed, mipmapped or unreadable); drawn untextured")
        cells = piece.cells
        mirrored = np.linalg.det(state.matrix[:3, :3]) < 0
        if piece.kind == "triangles" and (state.orientation == 1) != bool(mirrored):
            cells = cells[:, ::-1]  # Clockwise front faces (or a mirroring transform): keep the spec's front side
        return DrawItem(
            path=path, type_name=node.type.name, kind=piece.kind, points=points, cells=cells,
            cell_parts=piece.cell_parts, point_parts=piece.point_parts, material=material_of(attrs, state.illumination),
            normals=normals, uvs=piece.uvs, texture=texture, uv_transform=uv_transform, wrap=wrap,
            fill=state.fill, backfacing=state.backfacing, interpolation=state.interpolation,
            highlighted=bool(attrs.get("HighlightState")), pick_id=state.pick_id, pick_parts=state.pick_parts,
            pickable=state.pickable, cast_shadows=state.cast_shadows, receive_shadows=state.receive_shadows)

    def apply_part_attributes(self, item: DrawItem, lists: dict, arrays: list, base: dict, matrix: np.ndarray) -> None:
        """Face/vertex set lists and TriMesh attribute arrays become per-cell and per-point colours."""
        diffuse = np.asarray(base.get("DiffuseColor", (1.0, 1.0, 1.0)), np.float64)
        face_list = lists.get("FaceAttributeSetList") or lists.get("GeometryAttributeSetList")
        if face_list is not None:
            sets = resolve_set_list(face_list)
            colors = _colors_for(sets, item.cell_parts, diffuse)
            if colors is not None:
                item.cell_colors = colors
        vertex_list = lists.get("VertexAttributeSetList")
        if vertex_list is not None:
            sets = resolve_set_list(vertex_list)
            colors = _colors_for(sets, item.point_parts, diffuse)
            if colors is not None:
                item.point_colors = colors
            uvs = _uv_for(sets, item.point_parts)
            if uvs is not None:
                item.uvs = uvs
        uv_kind = 0
        for arr in arrays:
            f = arr.fields
            kind, pos = int(f["attributeType"]), int(f["positionOfArray"])
            values = np.asarray(f["values"], np.float64)
            if pos == 1 and item.kind == "lines" and kind == 5:  # edge colours of an edge-filled TriMesh
                item.cell_colors = values.reshape(-1, 3)[item.cell_parts]
            elif pos == 0 and item.kind != "triangles":
                continue
            elif kind == 5 and pos == 0:
                item.cell_colors = values.reshape(-1, 3)[item.cell_parts]
            elif kind == 5 and pos == 2:
                item.point_colors = values.reshape(-1, 3)[np.maximum(item.point_parts, 0)]
            elif kind == 8 and pos == 0:
                item.cell_opacity = values.reshape(-1, 3).mean(axis=1)[item.cell_parts]
            elif kind == 8 and pos == 2:
                item.point_opacity = values.reshape(-1, 3).mean(axis=1)[np.maximum(item.point_parts, 0)]
            elif kind == 3 and pos == 2:
                item.normals = apply_vectors(matrix, values.reshape(-1, 3))[np.maximum(item.point_parts, 0)]
            elif kind in (1, 2) and pos == 2 and kind >= uv_kind:  # ShadingUV wins over SurfaceUV
                item.uvs = values.reshape(-1, 2)[np.maximum(item.point_parts, 0)]
                uv_kind = kind

    # -- view hints, lights, cameras ---------------------------------------------------------------
    def view_hints(self, node: Node, path: tuple, state: State) -> None:
        for i, child in enumerate(node.children):
            target = _deref(child)
            if target is None or target.type is None:
                continue
            cpath = path + (f"c{i}",)
            name = target.type.name
            if name == "ImageDimensions":
                self.scene.image_size = (int(target["width"]), int(target["height"]))
            elif name == "ImageClearColor":
                c = target["color"]
                self.scene.clear_color = tuple(c) if len(c) == 4 else (1.0, *c)
            elif target.category == "light":
                self.light(target, cpath, state)
            elif target.type.name == "LightGroup":
                for j, member in enumerate(target.members or []):
                    m = _deref(member)
                    if m is not None and m.category == "light":
                        self.light(m, cpath + (f"m{j}",), state)
            elif target.category == "camera":
                self.camera(target, cpath, state)

    def light(self, node: Node, path: tuple, state: State) -> None:
        f = node.fields
        data = next((c for c in node.children if c.type is not None and c.type.name == "LightData"), None)
        on, brightness, color = True, 1.0, (1.0, 1.0, 1.0)
        if data is not None:
            on, brightness, color = bool(data["isOn"]), float(data["brightness"]), tuple(data["color"])
        kind = {"AmbientLight": "ambient", "DirectionalLight": "directional", "PointLight": "point", "SpotLight": "spot"}[node.type.name]
        item = LightItem(kind, color, brightness, on, path=path)
        m = state.matrix
        if "direction" in f:
            item.direction = tuple((np.asarray(f["direction"], np.float64) @ m[:3, :3]).tolist())
        if "orientation" in f and node.type.name == "SpotLight":
            item.direction = tuple((np.asarray(f["orientation"], np.float64) @ m[:3, :3]).tolist())
        if "location" in f:
            item.position = tuple(apply(m, np.array([f["location"]]))[0].tolist())
        if "attenuation" in f:
            item.attenuation = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)][min(int(f["attenuation"]), 2)]
        elif "attenuationC0" in f:
            item.attenuation = (f["attenuationC0"], f["attenuationC1"], f["attenuationC2"])
        if node.type.name == "SpotLight":
            item.hot_angle, item.outer_angle, item.falloff = f["hotAngle"], f["outerAngle"], int(f["fallOff"])
        self.scene.lights.append(item)

    def camera(self, node: Node, path: tuple, state: State) -> None:
        f = node.fields
        cam = CameraItem({"OrthographicCamera": "orthographic", "ViewPlaneCamera": "viewplane"}.get(node.type.name, "perspective"),
                         path=path)
        for child in node.children:
            c = _deref(child)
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


# -- attributes ---------------------------------------------------------------------------------

def _deref(node: Node | None) -> Node | None:
    """A reference stands for its target wherever an object may appear."""
    return node.target if isinstance(node, Ref) else node


def _attribute_value(node: Node):
    f = node.fields
    return next(iter(f.values())) if len(f) == 1 else tuple(f.values())


def attributes_of(attr_set: Node) -> dict:
    """Attribute type name -> value for the children of an AttributeSet (a TextureShader child is its surface shader)."""
    out = {}
    for child in attr_set.children:
        target = _deref(child)
        if target is None or target.type is None:
            continue
        if target.category == "attribute":
            out[target.type.name] = _attribute_value(target)
        elif target.type.name == "TextureShader":
            out["TextureShader"] = target
    return out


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
    sets = []
    for child in node.children:
        target = _deref(child)
        sets.append(attributes_of(target) if target is not None and target.type is not None else {})
    return {element: sets[k] for element, k in set_list_members(node).items()}


def set_list_members(node: Node) -> dict[int, int]:
    """Element index (face, vertex...) -> position of its attribute set among the set list's children."""
    f = node.fields
    n, packing = int(f["nObjects"]), int(f["packing"])
    indices = [int(i) for i in np.asarray(f["indices"]).tolist()]
    count = len(node.children)
    if packing == 0:
        chosen = indices if indices or count != n else list(range(n))
    elif packing == 1:
        excluded = set(indices)
        chosen = [i for i in range(n) if i not in excluded]
    else:
        return {}
    return {element: k for k, element in enumerate(chosen[:count])}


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
        target = _deref(child)
        if target is None or target.type is None:
            continue
        if target.category == "texture":
            texture = target
        elif target.type.name == "ShaderUVTransform":
            uv = np.asarray(target["matrix"], np.float64).reshape(3, 3)
        elif target.type.name == "Shader":
            wrap = (int(target["uBoundary"]), int(target["vBoundary"]))
    return texture, uv, wrap


def mesh_edges(node: Node, edges_node: Node):
    """A Mesh's MeshEdges as segments between its vertices, numbered as listed."""
    from .tessellate import Piece

    pts = np.asarray(node.fields["vertices"], np.float64)
    pairs = np.asarray(edges_node.fields["edges"], np.int64).reshape(-1, 2)
    ok = np.all((pairs >= 0) & (pairs < len(pts)), axis=1)
    return Piece("lines", pts, pairs[ok], np.flatnonzero(ok), np.arange(len(pts)))


def _edge_colors(item: DrawItem, edges_node: Node, base: dict) -> None:
    """One AttributeSet child per MeshEdges edge: its DiffuseColor colours that edge."""
    sets = [attributes_of(_deref(c)) for c in edges_node.children if _deref(c) is not None and _deref(c).type is not None]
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
    longer share one averaged normal.
    """
    rag = corners.fields["corners"]
    sets = []
    for child in corners.children:
        target = _deref(child)
        sets.append(attributes_of(target) if target is not None and target.type is not None else {})
    if not any("Normal" in a or "DiffuseColor" in a for a in sets):
        return
    normals = item.normals if item.normals is not None else vertex_normals(item.points, item.cells)
    colors = item.point_colors
    cells = item.cells.copy()
    points, new_normals, new_colors, parts = [item.points], [normals], [colors] if colors is not None else None, [item.point_parts]
    next_index = len(item.points)
    vertex_of = np.asarray(rag.heads["vertexIndex"], np.int64)
    offsets = rag.offsets
    vertex_rows = item.point_parts  # mesh points are the mesh vertices, in order
    for c, vertex in enumerate(vertex_of.tolist()):
        attrs = sets[c] if c < len(sets) else {}
        faces = np.asarray(rag.values[offsets[c]:offsets[c + 1]], np.int64)
        where = np.isin(item.cell_parts, faces)[:, None] & (cells == vertex)
        if not where.any() or vertex >= len(vertex_rows):
            continue
        cells[where] = next_index
        next_index += 1
        points.append(item.points[vertex][None])
        n = np.asarray(attrs["Normal"], np.float64)[None] if "Normal" in attrs else None
        new_normals.append(apply_vectors(matrix, n) if n is not None else normals[vertex][None])
        if new_colors is not None:
            new_colors.append(np.asarray(attrs.get("DiffuseColor", colors[vertex]), np.float64)[None])
        parts.append(np.array([vertex]))
    item.cells = cells
    item.points = np.concatenate(points)
    item.normals = np.concatenate(new_normals)
    item.point_parts = np.concatenate(parts)
    if new_colors is not None:
        item.point_colors = np.concatenate(new_colors)
    if item.uvs is not None:
        item.uvs = item.uvs[np.maximum(item.point_parts, 0)] if len(item.uvs) == len(vertex_rows) else None

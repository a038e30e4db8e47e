"""Target profiles: what a game's 3DMF loader accepts, declared as data, and the checker that applies them.

Why: the Pangea game ports load models with Pomme's parser (jorio/Pomme, ``src/QD3D/3DMFParser.cpp``),
which reads a narrow binary subset and throws on anything else.  A modder needs to know *before*
starting the game whether a file will load, and the converter (``model.target_convert``) needs the same
answer to verify its output.  So the accepted header values, objects, attribute arrays and pixel types
are data on a :class:`Profile`, each rule carries a ``why`` naming the loader function that imposes it,
and :func:`check` walks the document in the loader's own order, keeping the little state the loader
keeps (the current mesh, the open texture shader, the model being filled), because several rules are
about order ("stray kdif", "nested meshes") rather than about one object.

Pure Python + numpy; no Qt.
"""
from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .findings import ERROR, WARNING, Finding, Location
from .node import Node, Ref, UnknownNode
from .paths import CHILD_FMT, MEMBER_FMT, ROOT_FMT, format_path
from .primitives import ENUMS

if TYPE_CHECKING:
    from .document import Document

Path = tuple[str, ...]


@dataclass(frozen=True)
class Rule:
    """One line of a profile's rule table: what is required, how bad a breach is, and where the loader says so."""

    id: str
    severity: str  # ERROR: the game refuses/aborts the file; WARNING: it silently ignores something
    what: str
    why: str


@dataclass(frozen=True)
class Profile:
    """Everything a target accepts, as data; :attr:`rules` is the table the checker cites in each finding."""

    name: str
    encodings: frozenset[str]
    byteorders: frozenset[str]
    versions: frozenset[tuple[int, int]]
    flags: frozenset[int]
    toc_entry_types: frozenset[int]
    toc_entry_size: int
    #: catalogue type names of objects the loader parses (structure chunks included)
    objects: frozenset[str]
    #: (attributeType, positionOfArray) pairs the loader reads; 0 = per triangle, 1 = per edge, 2 = per vertex
    attribute_array_types: frozenset[tuple[int, int]]
    #: pairs it reads and throws away (a warning, not a refusal)
    attribute_array_ignored: frozenset[tuple[int, int]]
    #: attribute types that share one slot on the mesh (a second array of the slot aborts)
    attribute_array_slots: dict[int, str]
    #: attributeType values the loader's range check admits (1 .. kQ3AttributeTypeNumTypes-1)
    attribute_type_range: tuple[int, int]
    #: attributeType -> required positionInArray
    attribute_position_in_array: dict[int, int]
    attribute_set_children: frozenset[str]
    pixel_types: frozenset[str]
    bit_orders: frozenset[int]
    #: every group type is accepted: the loader skips the BeginGroup chunk (group object, state, bbox) whole
    group_object_skipped: bool
    #: TriMesh triangle index width by point count: (max count, byte width), ascending
    index_widths: tuple[tuple[int, int], ...]
    rules: tuple[Rule, ...] = field(default=(), hash=False, compare=False)

    def rule(self, rule_id: str) -> Rule:
        for r in self.rules:
            if r.id == rule_id:
                return r
        raise KeyError(rule_id)

    def index_width(self, num_points: int) -> int:
        for limit, width in self.index_widths:
            if num_points <= limit:
                return width
        return self.index_widths[-1][1] if self.index_widths else 4


def _r(rule_id: str, severity: str, what: str, why: str) -> Rule:
    return Rule(rule_id, severity, what, why)


_POMME_RULES: tuple[Rule, ...] = (
    _r("encoding", ERROR, "binary file (not text)", "Parse3DMF: Assert magic == '3DMF' (a text file starts '3DMetafile')"),
    _r("byteorder", ERROR, "big-endian", "Parse3DMF / Parse1Chunk read through Pomme::BigEndianIStream only"),
    _r("version", ERROR, "header version 1.5 or 1.6", "Parse3DMF: 'Unsupported 3DMF version' unless major 1 and minor 5 or 6"),
    _r("flags", ERROR, "header flags Normal (0)", "Parse3DMF: 'Database or Stream aren't supported' unless flags == 0"),
    _r("toc-entry-type", ERROR, "TOC entry type 1 with 16-byte entries",
       "Parse3DMF: 'only QD3D 1.5 3DMF TOCs are recognized' / 'incorrect tocEntrySize'"),
    _r("toc-chain", WARNING, "a single TOC (nextToc is not followed)",
       "Parse3DMF skips nextToc: references listed only in a later TOC fail (referenceTOC.at throws)"),
    _r("object", ERROR, "only Container, BeginGroup/EndGroup, TriMesh, AttributeArray, AttributeSet, DiffuseColor, "
       "TransparencyColor, TextureShader, MipmapTexture, PixmapTexture, Shader, Reference, TableOfContents",
       "Parse1Chunk: default case throws 'unrecognized 3DMF chunk'"),
    _r("undecoded", ERROR, "every accepted object decodes", "Parse_tmsh / Parse_atar / ParsePixmap read the fixed layout"),
    _r("group-closed", ERROR, "every BeginGroup has its EndGroup", "Parse1Chunk 'bgng': loops until an 'endg' chunk"),
    _r("trimesh-nested", ERROR, "no TriMesh while another mesh is current (a second bare TriMesh in the same "
       "container/group, or a TriMesh inside a mesh's container)",
       "Parse1Chunk 'tmsh': 'nested meshes not supported'; only the end of a Container/group clears currentMesh"),
    _r("trimesh-edges", ERROR, "TriMesh numEdges == 0 and numEdgeAttributeTypes == 0",
       "Parse_tmsh: 'edges are not supported' / 'edge attributes are not supported'"),
    _r("trimesh-index-range", ERROR, "every triangle index < numPoints",
       "Parse_tmsh: 'vertex index out of range' (indices 8-bit up to 255 points, 16-bit up to 65535, else 32-bit)"),
    _r("atar-no-mesh", ERROR, "an AttributeArray follows its TriMesh inside the mesh's scope",
       "Parse_atar: 'no current mesh'"),
    _r("atar-header", ERROR, "attributeType 1..12, reserved 0, positionOfArray <= 2, useArrayFlag <= 1",
       "Parse_atar: 'illegal attribute type' / 'expected zero here' / 'illegal position of array' / "
       "'unrecognized attribute use flag'"),
    _r("atar-kind", ERROR, "per-vertex SurfaceUV/ShadingUV, Normal or DiffuseColor; per-face Normal",
       "Parse_atar: 'only face or vertex attributes are supported' / 'unsupported combo'"),
    _r("atar-normal-pia", ERROR, "per-vertex Normal array has positionInArray 0", "Parse_atar: 'PIA must be 0 for normals'"),
    _r("atar-duplicate", ERROR, "at most one vertex UV array (SurfaceUV and ShadingUV share it), one vertex Normal "
       "array, one vertex DiffuseColor array per mesh", "Parse_atar: 'current mesh already had a vertex ... array'"),
    _r("atar-face-normal", WARNING, "per-face Normal arrays are read and thrown away",
       "Parse_atar: 'face normals (ignore)' skips numTriangles*12 bytes"),
    _r("attr-stray", ERROR, "DiffuseColor/TransparencyColor only while a mesh is current (an AttributeSet inside the "
       "mesh's container, before any nested container closes)", "Parse1Chunk 'kdif'/'kxpr': 'stray kdif' / 'stray kxpr'"),
    _r("kxpr-grey", ERROR, "TransparencyColor with r == g == b", "Parse1Chunk 'kxpr': 'expecting all components to be equal'"),
    _r("txsu-twice", ERROR, "one TextureShader per mesh", "Parse1Chunk 'txsu': 'current mesh already has a texture'"),
    _r("texture-no-shader", ERROR, "MipmapTexture/PixmapTexture/Shader after a TextureShader",
       "GetCurrentTextureShader: 'txmm/txpm: no txsu opened'"),
    _r("texture-second", WARNING, "one texture per TextureShader (a second is skipped)",
       "Parse1Chunk 'txmm'/'txpm': 'Pixmap already set for this txsu' and f.Skip"),
    _r("pixel-type", ERROR, "pixel type RGB16, ARGB16, RGB32 or ARGB32", "ParsePixmap: 'unrecognized pixel type'"),
    _r("bit-order", ERROR, "texture bitOrder big-endian (0)", "ParsePixmap: 'unsupported bit order'"),
    _r("mipmap-chain", ERROR, "MipmapTexture useMipmapping false and offset 0 (no mipmap chain)",
       "ParsePixmap: 'mipmapping not supported' / 'unsupported texture offset'"),
    _r("row-bytes", ERROR, "rowBytes >= width * bytes per pixel",
       "ParsePixmap skips rowBytes - width*bytesPerPixel (unsigned) after each row"),
    _r("reference", ERROR, "a Reference names an object listed in the TOC", "Parse1Chunk 'rfrn': referenceTOC.at(target)"),
    _r("trailing", ERROR, "nothing after the last object except a zero word (which stops the parse)",
       "Parse3DMF chunk loop runs to end of file; Parse1Chunk case 0 throws Q3MetaFile_EarlyEOFException (stop)"),
    _r("trailing-ignored", WARNING, "bytes after a zero chunk type are ignored",
       "Parse1Chunk case 0: 'signals early EOF' — the rest of the file is not read"),
)

_ATTR = {"SurfaceUV": 1, "ShadingUV": 2, "Normal": 3, "DiffuseColor": 5}
_PER_FACE, _PER_EDGE, _PER_VERTEX = 0, 1, 2

POMME = Profile(
    name="pomme",
    encodings=frozenset({"binary"}),
    byteorders=frozenset({"big"}),
    versions=frozenset({(1, 5), (1, 6)}),
    flags=frozenset({0}),
    toc_entry_types=frozenset({1}),
    toc_entry_size=16,
    objects=frozenset({"Container", "BeginGroup", "EndGroup", "TriMesh", "AttributeArray", "AttributeSet",
                       "DiffuseColor", "TransparencyColor", "TextureShader", "MipmapTexture", "PixmapTexture",
                       "Shader", "Reference", "TableOfContents"}),
    attribute_array_types=frozenset({(_ATTR["SurfaceUV"], _PER_VERTEX), (_ATTR["ShadingUV"], _PER_VERTEX),
                                     (_ATTR["Normal"], _PER_VERTEX), (_ATTR["DiffuseColor"], _PER_VERTEX),
                                     (_ATTR["Normal"], _PER_FACE)}),
    attribute_array_ignored=frozenset({(_ATTR["Normal"], _PER_FACE)}),
    attribute_array_slots={1: "UV", 2: "UV", 3: "normal", 5: "colour"},
    attribute_type_range=(1, 12),
    attribute_position_in_array={3: 0},
    attribute_set_children=frozenset({"DiffuseColor", "TransparencyColor", "TextureShader"}),
    pixel_types=frozenset({"RGB16", "ARGB16", "RGB32", "ARGB32"}),
    bit_orders=frozenset({0}),
    group_object_skipped=True,
    index_widths=((0xFF, 1), (0xFFFF, 2), (0xFFFFFFFF, 4)),
    rules=_POMME_RULES,
)

PROFILES: dict[str, Profile] = {"pomme": POMME}

CheckHook = Callable[["Document", Profile, "str | None"], list[Finding]]
#: Extra checks run after the profile's own (model.skeleton registers the skeleton invariant here).
CHECK_HOOKS: list[CheckHook] = []

_PIXEL_NAMES = {v: k for k, v in ENUMS["PixelType"].items()}
_BYTES_PER_PIXEL = {"RGB16": 2, "ARGB16": 2, "RGB32": 4, "ARGB32": 4, "RGB16_565": 2, "RGB24": 3}


_RULE_TAG = re.compile(r"\[rule ([a-z0-9-]+):")


def rule_of(finding: Finding) -> str | None:
    """The rule id a target finding cites (its message ends ``[rule ID: why]``), else None."""
    m = _RULE_TAG.search(finding.message)
    return m.group(1) if m else None


def refuses(findings: list[Finding]) -> bool:
    """True when the game would refuse the file: any finding of severity error."""
    return any(f.severity == ERROR for f in findings)


@dataclass
class ModelInfo:
    """One entry of the loader's ``topLevelGroups``: what the game calls model N of the file."""

    index: int
    path: str
    meshes: list[str] = field(default_factory=list)
    triangles: int = 0
    points: int = 0
    textured: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {"index": self.index, "path": self.path, "meshes": len(self.meshes), "mesh_paths": list(self.meshes),
                "triangles": self.triangles, "points": self.points, "textured_meshes": self.textured}


@dataclass
class _Mesh:
    path: str
    slots: set[str] = field(default_factory=set)
    textured: bool = False


class _Walker:
    """Follows Pomme's Parse1Chunk over the tree: depth, currentMesh, textures, topLevelGroups."""

    def __init__(self, doc: "Document", profile: Profile):
        self.doc = doc
        self.p = profile
        self.findings: list[Finding] = []
        self.seen: set[tuple[str, int | None, str]] = set()
        self.depth = 0
        self.mesh: _Mesh | None = None
        self.textures: list[bool] = []  # per txsu: has its pixmap
        self.texture_ids: dict[int, int] = {}  # id(txsu node) -> texture index (the loader keys on chunk offset)
        self.models: list[ModelInfo] = []
        self.ref_stack: list[int] = []
        self.reparsed = False  # the last TextureShader was one seen before (reached through a Reference)

    # -- reporting ------------------------------------------------------------
    def report(self, rule_id: str, message: str, path: Path, node: Node | None) -> None:
        rule = self.p.rule(rule_id)
        loc = node.loc if node is not None else None
        key = (rule_id, loc if loc is not None else id(node), message)
        if key in self.seen:  # reached again through a Reference: one finding is enough
            return
        self.seen.add(key)
        where = f" (model {len(self.models) - 1})" if self.models and self.depth >= 1 else ""
        text = f"{self.p.name}: {message}{where} [rule {rule.id}: {rule.why}]"
        self.findings.append(Finding(rule.severity, text, format_path(path), Location(offset=loc)))

    def new_model(self, path: Path) -> None:
        self.models.append(ModelInfo(len(self.models), format_path(path)))

    # -- traversal ------------------------------------------------------------
    def run(self) -> None:
        for i, root in enumerate(self.doc.roots):
            self.chunk(root, (ROOT_FMT % i,))

    def chunk(self, node: Node, path: Path) -> None:
        """One Parse1Chunk call: a group (bgng..endg), a container (cntr) or a single object."""
        if node.members is not None:
            self.group(node, path)
        elif node.children or node.boxed:
            if self.depth == 1:
                self.new_model(path)
            self.depth += 1
            self.object(node, path)
            for i, child in enumerate(node.children):
                self.chunk(child, path + (CHILD_FMT % i,))
            self.depth -= 1
            self.mesh = None
        else:
            self.object(node, path)

    def group(self, node: Node, path: Path) -> None:
        # the BeginGroup chunk (group object + its state/bbox children) is skipped whole, whatever its type
        if self.depth == 1:
            self.new_model(path)
        self.depth += 1
        for i, member in enumerate(node.members or ()):
            self.chunk(member, path + (MEMBER_FMT % i,))
        if not node.closed:
            self.report("group-closed", f"{node.type_name} has no EndGroup; the loader reads past the end", path, node)
        self.depth -= 1
        self.mesh = None

    def object(self, node: Node, path: Path) -> None:
        name = node.type_name
        if isinstance(node, UnknownNode) or (name not in self.p.objects and not isinstance(node, Ref)):
            self.report("object", f"{name} is not read by the game", path, node)
            return
        if node.raw is not None and not isinstance(node, Ref):
            self.report("undecoded", f"{name} could not be decoded (kept verbatim)", path, node)
            return
        handler = getattr(self, "on_" + name, None)
        if handler is not None:
            try:
                handler(node, path)
            except (TypeError, ValueError, OverflowError) as exc:  # a field of the wrong kind (an edit, a script)
                self.report("undecoded", f"{name} has a field the loader cannot read ({exc})", path, node)

    # -- per object -----------------------------------------------------------
    def on_TriMesh(self, node: Node, path: Path) -> None:
        f = node.fields
        if self.mesh is not None:
            self.report("trimesh-nested", f"TriMesh while the mesh at {self.mesh.path} is still current", path, node)
        n_edges = int(f.get("numEdges", 0) or 0)
        n_edge_attr = int(f.get("numEdgeAttributeTypes", 0) or 0)
        if n_edges or n_edge_attr:
            self.report("trimesh-edges", f"TriMesh has {n_edges} edges and {n_edge_attr} edge attribute types", path, node)
        n_points = int(f.get("numPoints", 0) or 0)
        tris = f.get("triangles")
        if tris is not None:
            arr = np.asarray(tris)
            if arr.size and int(arr.max()) >= n_points:
                bad = int(np.count_nonzero(arr >= n_points))
                self.report("trimesh-index-range", f"{bad} triangle indices >= numPoints {n_points}", path, node)
        self.mesh = _Mesh(format_path(path))
        if not self.models:
            self.new_model(path)
        model = self.models[-1]
        model.meshes.append(format_path(path))
        model.triangles += int(f.get("numTriangles", 0) or 0)
        model.points += n_points

    def on_AttributeArray(self, node: Node, path: Path) -> None:
        f = node.fields
        if self.mesh is None:
            self.report("atar-no-mesh", "AttributeArray with no current TriMesh", path, node)
            return
        kind = int(f.get("attributeType", 0))
        position = int(f.get("positionOfArray", 0))
        lo, hi = self.p.attribute_type_range
        if not (lo <= kind <= hi) or int(f.get("reserved", 0)) != 0 or position > 2 or int(f.get("useArrayFlag", 0)) > 1:
            self.report("atar-header", f"AttributeArray header attributeType={kind} reserved={f.get('reserved')} "
                        f"positionOfArray={position} useArrayFlag={f.get('useArrayFlag')}", path, node)
            return
        if (kind, position) not in self.p.attribute_array_types:
            where = {0: "per-face", 1: "per-edge", 2: "per-vertex"}.get(position, str(position))
            self.report("atar-kind", f"{where} {_attribute_name(kind)} array is not read", path, node)
            return
        if (kind, position) in self.p.attribute_array_ignored:
            self.report("atar-face-normal", f"per-face {_attribute_name(kind)} array is ignored", path, node)
            return
        need = self.p.attribute_position_in_array.get(kind)
        if need is not None and int(f.get("positionInArray", 0)) != need:
            self.report("atar-normal-pia", f"{_attribute_name(kind)} array positionInArray={f.get('positionInArray')}, "
                        f"needs {need}", path, node)
        slot = self.p.attribute_array_slots.get(kind, str(kind))
        if slot in self.mesh.slots:
            self.report("atar-duplicate", f"second vertex {slot} array on the mesh at {self.mesh.path}", path, node)
        self.mesh.slots.add(slot)

    def _attribute(self, node: Node, path: Path) -> None:
        if self.mesh is None:
            self.report("attr-stray", f"{node.type_name} with no current TriMesh", path, node)

    def on_DiffuseColor(self, node: Node, path: Path) -> None:
        self._attribute(node, path)

    def on_TransparencyColor(self, node: Node, path: Path) -> None:
        self._attribute(node, path)
        rgb = np.asarray(node.fields.get("transparency", (1, 1, 1)), dtype=np.float32).ravel()
        if rgb.size == 3 and not (rgb[0] == rgb[1] == rgb[2]):
            self.report("kxpr-grey", f"TransparencyColor {tuple(float(x) for x in rgb)} is not grey", path, node)

    def on_TextureShader(self, node: Node, path: Path) -> None:
        key = id(node)
        # a txsu reached again through a Reference reuses its texture; the texture chunk after it then meets a
        # shader that already has its pixmap and is skipped harmlessly, so that skip is not worth a warning
        self.reparsed = key in self.texture_ids
        if not self.reparsed:
            self.texture_ids[key] = len(self.textures)
            self.textures.append(False)
        if self.mesh is not None:
            if self.mesh.textured:
                self.report("txsu-twice", f"second TextureShader on the mesh at {self.mesh.path}", path, node)
            elif self.models:
                self.models[-1].textured += 1
            self.mesh.textured = True

    def _texture(self, node: Node, path: Path) -> None:
        if not self.textures:
            self.report("texture-no-shader", f"{node.type_name} before any TextureShader", path, node)
            return
        if self.textures[-1]:
            if self.reparsed:
                return
            self.report("texture-second", f"{node.type_name} is skipped: the current TextureShader has a texture",
                        path, node)
            return
        self.textures[-1] = True
        f = node.fields
        pixel = _PIXEL_NAMES.get(int(f.get("pixelType", -1)), f"code {f.get('pixelType')}")
        if pixel not in self.p.pixel_types:
            self.report("pixel-type", f"{node.type_name} pixel type {pixel}", path, node)
        if int(f.get("bitOrder", 0)) not in self.p.bit_orders:
            self.report("bit-order", f"{node.type_name} bitOrder {f.get('bitOrder')} (little)", path, node)
        if node.type_name == "MipmapTexture" and (int(f.get("useMipmapping", 0)) or int(f.get("offset", 0))):
            self.report("mipmap-chain", f"MipmapTexture useMipmapping={f.get('useMipmapping')} offset={f.get('offset')}",
                        path, node)
        bpp = _BYTES_PER_PIXEL.get(pixel)
        if bpp is not None and int(f.get("rowBytes", 0)) < bpp * int(f.get("width", 0)):
            self.report("row-bytes", f"rowBytes {f.get('rowBytes')} < width {f.get('width')} x {bpp}", path, node)

    def on_MipmapTexture(self, node: Node, path: Path) -> None:
        self._texture(node, path)

    def on_PixmapTexture(self, node: Node, path: Path) -> None:
        self._texture(node, path)

    def on_Shader(self, node: Node, path: Path) -> None:
        if not self.textures:
            self.report("texture-no-shader", "Shader (UV boundaries) before any TextureShader", path, node)

    def on_Reference(self, node: Node, path: Path) -> None:
        assert isinstance(node, Ref)
        target = node.target
        if target is None or self.doc.toc is None:
            self.report("reference", f"Reference to id {node.ref_id} not in the TOC", path, node)
            return
        if id(target) in self.ref_stack:
            return
        self.ref_stack.append(id(target))
        self.chunk(target, path + ("r",))  # the loader jumps to the target's offset and parses that one chunk
        self.ref_stack.pop()


def _attribute_name(code: int) -> str:
    names = {1: "SurfaceUV", 2: "ShadingUV", 3: "Normal", 4: "AmbientCoefficient", 5: "DiffuseColor",
             6: "SpecularColor", 7: "SpecularControl", 8: "TransparencyColor", 9: "SurfaceTangent",
             10: "HighlightState", 11: "SurfaceShader", 12: "EmissiveColor"}
    return names.get(code, f"attribute type {code}")


def _header(doc: "Document", p: Profile, w: _Walker) -> None:
    def rep(rule_id: str, message: str) -> None:
        rule = p.rule(rule_id)
        w.findings.append(Finding(rule.severity, f"{p.name}: {message} [rule {rule.id}: {rule.why}]", "", Location(offset=0)))

    if doc.encoding not in p.encodings:
        rep("encoding", f"{doc.encoding} file; the game reads only {'/'.join(sorted(p.encodings))}")
    if doc.byteorder not in p.byteorders:
        rep("byteorder", f"{doc.byteorder}-endian file")
    if tuple(doc.version) not in p.versions:
        rep("version", f"version {doc.version[0]}.{doc.version[1]}")
    if doc.flags not in p.flags:
        rep("flags", f"header flags {doc.flags} (not Normal)")
    if doc.toc is not None:
        if doc.toc.entry_type not in p.toc_entry_types:
            rep("toc-entry-type", f"TOC entry type {doc.toc.entry_type}")
        if doc.toc.chained > 1:
            rep("toc-chain", f"{doc.toc.chained} chained TOCs; only the first is read")


def _trailing(doc: "Document", p: Profile, w: _Walker) -> None:
    tail = doc.trailing or b""
    if not tail:
        return
    rule_id = "trailing-ignored" if tail[:4] == b"\0\0\0\0" and len(tail) >= 4 else "trailing"
    rule = p.rule(rule_id)
    w.findings.append(Finding(rule.severity, f"{p.name}: {len(tail)} bytes after the last object [rule {rule.id}: {rule.why}]"))


def walk(doc: "Document", profile: Profile) -> _Walker:
    """Run the loader's walk; the walker holds the findings and the models (topLevelGroups)."""
    w = _Walker(doc, profile)
    _header(doc, profile, w)
    w.run()
    _trailing(doc, profile, w)
    return w


#: Modules that register a hook in CHECK_HOOKS when imported; imported on the first check so a caller of
#: :func:`check` gets every check without knowing them (the skeleton check imports this module, not the reverse).
HOOK_MODULES: tuple[str, ...] = ("skeleton",)
_hook_failures: dict[str, str] = {}
_hooks_loaded = False


def _load_hook_modules(profile: Profile) -> list[Finding]:
    global _hooks_loaded
    if not _hooks_loaded:
        _hooks_loaded = True
        import importlib

        for name in HOOK_MODULES:
            try:
                importlib.import_module(f"{__package__}.{name}")
            except Exception as exc:  # noqa: BLE001 - a missing or broken check is reported, never fatal
                _hook_failures[name] = f"{type(exc).__name__}: {exc}"
    return [Finding(WARNING, f"{profile.name}: the {name} check is unavailable ({why})") for name, why in _hook_failures.items()]


def check(doc: "Document", profile: Profile, *, source_path: str | None = None) -> list[Finding]:
    """Every way ``doc`` falls outside ``profile``: header first, then objects in file order, then hooks.

    Errors mean the game would refuse (abort on) the file; warnings mean it would load but ignore something.
    ``source_path`` lets hooks find companion files (the skeleton beside a model).
    """
    out = walk(doc, profile).findings
    out.extend(_load_hook_modules(profile))
    for hook in CHECK_HOOKS:
        try:
            out.extend(hook(doc, profile, source_path))
        except Exception as exc:  # a broken hook must not hide the profile's own findings
            out.append(Finding(WARNING, f"{profile.name}: check {getattr(hook, '__name__', hook)!r} failed: {exc}"))
    return out


def models(doc: "Document", profile: Profile = POMME) -> list[ModelInfo]:
    """The file's models as the game numbers them (its topLevelGroups): Containers/groups inside the outer group."""
    return walk(doc, profile).models


def rule_table(profile: Profile = POMME) -> list[dict[str, str]]:
    """The profile's rules as plain dicts (for ``--json`` output and documentation)."""
    return [{"id": r.id, "severity": r.severity, "what": r.what, "why": r.why} for r in profile.rules]


__all__ = ["Rule", "Profile", "POMME", "PROFILES", "CHECK_HOOKS", "ModelInfo", "check", "refuses", "models",
           "rule_table", "rule_of", "walk"]

# The skeleton check (model/skeleton.py) appends its hook to CHECK_HOOKS when imported.
from . import skeleton as _skeleton  # noqa: E402,F401  (after CHECK_HOOKS exists: skeleton imports this module)

"""The object catalogue: every 3DMF object type, declared once as data.

Readers, writers, scene evaluation and the property panels all look types up
here.  Field lists are written in a tiny notation (see :func:`parse_field`) so
that a type is one readable line per layout rather than code.

A type may have several *layouts* (1.0 versus 1.5+ quadrics, the two light
attenuation forms, zero-size "default" objects, 8/16/32-bit set-list indices).
Readers try them in order and keep the first that consumes the object's data
exactly; the node remembers the layout it came from so that an unmodified
object is written back in the same form.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field as dc_field
from typing import Any, Callable

from .primitives import ENUM_LOOKUP, ENUMS, PRIMITIVES, Primitive


def fourcc(tag: str) -> int:
    """The 32-bit code of a four-character tag (first character most significant)."""
    return int.from_bytes(tag.encode("latin-1"), "big")


def code_to_tag(code: int) -> str:
    """Readable form of a type code: the 4cc when printable, else the signed number."""
    raw = (code & 0xFFFFFFFF).to_bytes(4, "big")
    if all(0x20 <= b < 0x7F for b in raw):
        return raw.decode("latin-1")
    return str(signed32(code))


def signed32(code: int) -> int:
    code &= 0xFFFFFFFF
    return code - (1 << 32) if code & 0x80000000 else code


@dataclass(frozen=True)
class RaggedSpec:
    """Layout of count-prefixed records such as Mesh faces.

    Each record is ``heads...`` (Uns32 each), then a count, then ``|count|``
    elements of ``element``.
    """

    heads: tuple[str, ...]
    count_name: str
    count_signed: bool
    element: str


RAGGED: dict[str, RaggedSpec] = {
    # Mesh face records: a positive count starts a face, a negative one is a hole contour of it.
    "MeshFaces": RaggedSpec((), "count", True, "Uns32"),
    # GeneralPolygon contours: nVertices then the points.
    "Contours": RaggedSpec((), "nVertices", False, "Point3D"),
    # MeshCorners: vertexIndex, nFaces, faces[nFaces].
    "Corners": RaggedSpec(("vertexIndex",), "nFaces", False, "Uns32"),
}


@dataclass(frozen=True)
class Field:
    """One field of a layout.

    ``count`` is None for a single value, else an expression over earlier fields
    (``"nVertices"``, ``"rowBytes * height"``) giving the number of elements.
    ``width_from`` names the count fields that choose variable index widths.
    """

    name: str
    type: str
    count: str | None = None
    enum: str | None = None
    default: Any = None
    width_from: tuple[str, ...] = ()
    ragged: str | None = None

    @property
    def primitive(self) -> Primitive:
        return PRIMITIVES[self.type]

    @property
    def is_array(self) -> bool:
        return self.count is not None

    def count_of(self, values: dict[str, Any]) -> int:
        return _compiled_count(self.count)(values)


_COUNT_CACHE: dict[str, Callable[[dict], int]] = {}


def _compiled_count(expr: str) -> Callable[[dict], int]:
    """Compile a count expression once; names resolve to already decoded fields."""
    fn = _COUNT_CACHE.get(expr)
    if fn is None:
        if expr.isdigit():
            n = int(expr)
            fn = lambda values, n=n: n  # noqa: E731
        elif expr.isidentifier():
            fn = lambda values, k=expr: int(values[k])  # noqa: E731
        else:
            if not re.fullmatch(r"[\w\s+*()\-]+", expr):
                raise ValueError(f"bad count expression {expr!r}")
            code = compile(expr, "<count>", "eval")
            names = code.co_names
            fn = lambda values, code=code, names=names: int(eval(code, {"__builtins__": {}}, {n: int(values[n]) for n in names}))  # noqa: E731,S307
        _COUNT_CACHE[expr] = fn
    return fn


_WHEN_CACHE: dict[str, Any] = {}


@dataclass(frozen=True)
class Layout:
    """One binary/text arrangement of a type's fields."""

    name: str
    fields: tuple[Field, ...]
    when: str | None = None  # predicate over decoded fields, e.g. "method == 0"
    note: str = ""

    def accepts(self, values: dict[str, Any]) -> bool:
        if self.when is None:
            return True
        code = _WHEN_CACHE.get(self.when)
        if code is None:
            code = _WHEN_CACHE[self.when] = compile(self.when, "<when>", "eval")
        return bool(eval(code, {"__builtins__": {}}, values))  # noqa: S307 - catalogue text, not file data

    @property
    def field_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)


#: Where objects of a type may stand (``ObjectType.placement``); :mod:`threedmf.model.rules` applies them.
PLACEMENTS = {
    "free": "stands on its own: at the top level, as a member of groups that take its kind, or as a listed child",
    "member": "a member of a group that names its kind (strings in an InfoGroup), or a listed child; never at the top level",
    "attached": "only a child of a type whose children table lists it",
    "decoration": "a child of any object that is not file structure (custom elements, §1.8 and §4.14)",
    "structure": "file structure the readers and writers make; never an object of its own in the tree",
    "verbatim": "an unknown-object carrier, kept as read; allowed anywhere (its meaning cannot be known)",
}


@dataclass(frozen=True)
class BoxSpec:
    """A bounding box a type stores, computed from one of its point arrays (TriMesh ``bBox``).

    ``empty`` names the flag field that marks a box of no points, when the type has one.
    """

    points: str
    min: str
    max: str
    empty: str | None = None

    @property
    def fields(self) -> tuple[str, ...]:
        return (self.min, self.max) + ((self.empty,) if self.empty else ())


@dataclass(eq=False)
class ObjectType:
    """A catalogue entry (compared and hashed by identity: there is one of each).

    ``placement`` (one of :data:`PLACEMENTS`), ``children`` and, for groups,
    ``members`` (categories or type names; ``"*"`` for anything free-standing)
    are the editing rule book; ``boxes`` and ``derived`` say which stored
    fields are computed from others, so edits keep them true.
    """

    name: str
    code: int | None
    category: str
    layouts: tuple[Layout, ...] = ()
    aliases: tuple[str, ...] = ()
    alt_codes: tuple[int, ...] = ()
    children: tuple[str, ...] = ()
    custom: bool = False
    structural: bool = False
    note: str = ""
    default_layout: str | None = None
    state: str | None = None  # styles: the scene-evaluation state entry the style sets (threedmf.model.scene.evaluate.State)
    placement: str = "free"
    members: tuple[str, ...] = ()  # groups: the kinds (categories or type names) of their members; "*" = any free object
    members_text: str = ""  # how a refusal describes ``members`` ("lights only")
    boxes: tuple[BoxSpec, ...] = ()
    # derived field -> the field it is computed from (a count: the array it counts; a box field: the points it bounds)
    derived: dict[str, str] = dc_field(default_factory=dict)

    @property
    def tag(self) -> str:
        return code_to_tag(self.code) if self.code is not None else ""

    @property
    def all_fields(self) -> dict[str, Field]:
        """Every field of every layout, by name (first declaration wins)."""
        out: dict[str, Field] = {}
        for layout in self.layouts:
            for f in layout.fields:
                out.setdefault(f.name, f)
        return out

    def layout(self, name: str | None) -> Layout | None:
        for layout in self.layouts:
            if layout.name == name:
                return layout
        return None

    @property
    def preferred_layout(self) -> Layout | None:
        if self.default_layout:
            return self.layout(self.default_layout)
        return self.layouts[0] if self.layouts else None

    def defaults(self) -> dict[str, Any]:
        """Field values of a new object of this type."""
        layout = self.preferred_layout
        if layout is None:
            return {}
        return {f.name: default_value(f) for f in layout.fields}

    def __copy__(self) -> "ObjectType":
        return self  # there is one of each: a copied node or document still shares its types

    def __deepcopy__(self, memo: dict) -> "ObjectType":
        return self

    def __repr__(self) -> str:  # pragma: no cover - debugging aid
        return f"<ObjectType {self.name} {self.tag!r}>"


def default_value(f: Field) -> Any:
    """The declared default of a field, or a neutral value of its type."""
    import numpy as np

    prim = f.primitive
    if f.is_array:
        if prim.scalar == "raw":
            return np.zeros(0, np.uint8)
        if prim.scalar == "ragged":
            from .values import Ragged

            return Ragged.empty(RAGGED[f.ragged])
        if prim.scalar in ("index", "tmedges"):
            return np.zeros((0, prim.components), np.uint32)
        if prim.scalar == "attrvalues":
            return np.zeros((0,), np.float32)
        shape = (0,) if prim.components == 1 else (0, prim.components)
        return np.zeros(shape, np.dtype(prim.scalar))
    if f.default is not None:
        return f.default
    if prim.scalar == "string":
        return b""
    if prim.components > 1:
        return (0.0,) * prim.components
    return 0.0 if prim.scalar.startswith("f") else 0


_FIELD_RE = re.compile(
    r"^(?P<name>\w+):(?P<type>\w+)"
    r"(?:\[(?P<count>[^\]]+)\])?"
    r"(?:<(?P<extra>[\w,]+)>)?"
    r"(?:\{(?P<enum>\w+)\})?"
    r"(?:=(?P<default>\S+))?$"
)


def parse_field(spec: str) -> Field:
    """Parse ``name:Type[count]<width or ragged spec>{EnumTable}=default``."""
    m = _FIELD_RE.match(spec)
    if not m:
        raise ValueError(f"bad field spec {spec!r}")
    ftype = m["type"]
    if ftype not in PRIMITIVES:
        raise ValueError(f"unknown primitive {ftype!r} in {spec!r}")
    enum = m["enum"]
    if enum is None and ftype in ("Boolean", "Switch"):
        enum = ftype
    if enum is not None and enum not in ENUMS:
        raise ValueError(f"unknown enum table {enum!r} in {spec!r}")
    extra = tuple(m["extra"].split(",")) if m["extra"] else ()
    ragged = None
    width_from: tuple[str, ...] = ()
    if ftype == "Ragged":
        if len(extra) != 1 or extra[0] not in RAGGED:
            raise ValueError(f"ragged field needs <Spec>: {spec!r}")
        ragged = extra[0]
    else:
        width_from = extra
    default = _parse_default(m["default"], PRIMITIVES[ftype], enum) if m["default"] else None
    count = m["count"].replace(" ", "") if m["count"] else None
    return Field(m["name"], ftype, count, enum, default, width_from, ragged)


def _parse_default(text: str, prim: Primitive, enum: str | None) -> Any:
    parts = text.split(",")
    if enum is not None:
        values = [ENUM_LOOKUP[enum][p.lower()] if p.lower() in ENUM_LOOKUP[enum] else int(p) for p in parts]
        return values[0] if len(values) == 1 else tuple(values)
    if prim.scalar.startswith("f"):
        values_f = tuple(float(p) for p in parts)
        return values_f[0] if prim.components == 1 else values_f
    values_i = tuple(int(p) for p in parts)
    return values_i[0] if prim.components == 1 else values_i


def parse_layout(name: str, spec: str, when: str | None = None, note: str = "") -> Layout:
    return Layout(name, tuple(parse_field(s) for s in spec.split()), when, note)


class Catalogue:
    """Look-ups over the declared types: by text name (case-insensitive, aliases), by code."""

    def __init__(self, types: list[ObjectType]):
        self.types: list[ObjectType] = types
        self.by_name: dict[str, ObjectType] = {}
        self.by_code: dict[int, ObjectType] = {}
        self._by_lower: dict[str, ObjectType] = {}
        for t in types:
            if t.name in self.by_name:
                raise ValueError(f"duplicate type {t.name}")
            self.by_name[t.name] = t
            for n in (t.name, *t.aliases):
                key = _name_key(n)
                if key in self._by_lower and self._by_lower[key] is not t:
                    raise ValueError(f"name clash {n!r}")
                self._by_lower[key] = t
            for c in ((t.code,) if t.code is not None else ()) + t.alt_codes:
                if c in self.by_code:
                    raise ValueError(f"code clash {code_to_tag(c)!r}: {t.name} / {self.by_code[c].name}")
                self.by_code[c] = t
            if t.placement not in PLACEMENTS:
                raise ValueError(f"{t.name}: unknown placement {t.placement!r}")
            for f in t.all_fields.values():
                if f.is_array and f.count and f.count.isidentifier() and f.count in t.all_fields:
                    t.derived.setdefault(f.count, f.name)
            for box in t.boxes:
                for name in box.fields + (box.points,):
                    if name not in t.all_fields:
                        raise ValueError(f"{t.name}: bounding box field {name!r} is not a field of the type")
                for name in box.fields:
                    t.derived[name] = box.points
        categories = {t.category for t in types}
        for t in types:  # a misspelt rule would silently refuse everything it meant to allow
            for name in t.children:
                if name not in self.by_name:
                    raise ValueError(f"{t.name}: child {name!r} is not a type")
            for name in t.members:
                if name != "*" and name not in self.by_name and name not in categories:
                    raise ValueError(f"{t.name}: member kind {name!r} is neither a type nor a category")

    def lookup_name(self, name: str) -> ObjectType | None:
        """Find a type by its text name; case, inner spacing and ``Owner:`` prefixes are tolerated."""
        key = _name_key(name)
        t = self._by_lower.get(key)
        if t is None and ":" in key:
            t = self._by_lower.get(key.rsplit(":", 1)[1])
            if t is not None and not t.custom:
                t = None
        return t

    def lookup_code(self, code: int) -> ObjectType | None:
        return self.by_code.get(code & 0xFFFFFFFF if code >= 0 else code)

    def __getitem__(self, name: str) -> ObjectType:
        return self.by_name[name]

    def __iter__(self):
        return iter(self.types)

    def in_category(self, *categories: str) -> list[ObjectType]:
        return [t for t in self.types if t.category in categories]


def _name_key(name: str) -> str:
    return " ".join(name.split()).lower()

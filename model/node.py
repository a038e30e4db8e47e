"""Object tree nodes.

A file is a sequence of objects; a node is one object plus the structure the
file gives it: ``children`` (the child objects of a container whose root this
node is, or the objects inside a BeginGroup after the group object) and, for
groups, ``members`` (the objects up to the matching EndGroup).

References are :class:`Ref` nodes that point at the shared target node, so one
object is reachable from several places without being copied.  Unknown or
malformed objects keep their bytes (or source text) so they survive a save.
"""
from __future__ import annotations

from typing import Any, Iterator

from .catalogue import ObjectType, code_to_tag, default_value
from .catalogue_data import CATALOGUE


class Node:
    """One 3DMF object with its children (and members, for groups).

    Attributes that most objects leave at their default (label, layout, code,
    ...) are class attributes until set, so a reader making 100k nodes stores
    only four attributes per node.
    """

    members: list["Node"] | None = None  # a list for groups
    label: str | None = None  # text label (``name:``) it had in the file
    layout: str | None = None  # catalogue layout it was read in
    code: int | None = None  # type code read (alternative 4cc or custom negative code)
    boxed: bool = False  # written inside a Container even without children
    ref_id: int | None = None  # reference ID it had in the file
    loc: int | None = None  # byte offset (binary) or character offset (text) in the source
    raw: bytes | None = None  # verbatim data when it is not decoded
    closed: bool = True  # groups: an EndGroup was present
    in_toc: bool = False  # listed in the file's TOC

    def __init__(self, type: ObjectType | str | None, fields: dict[str, Any] | None = None,
                 children: list["Node"] | None = None, members: list["Node"] | None = None, **extra: Any):
        if isinstance(type, str):
            found = CATALOGUE.lookup_name(type)
            if found is None:
                raise KeyError(f"no object type named {type!r}")
            type = found
        self.type = type
        if fields is None and type is not None and not extra.get("raw"):
            fields = type.defaults()
        self.fields = fields if fields is not None else {}
        self.children = children if children is not None else []
        if members is None and type is not None and type.category == "group":
            members = []
        if members is not None:
            self.members = members
        for key, value in extra.items():
            if key not in _EXTRA:
                raise TypeError(f"unknown node attribute {key!r}")
            setattr(self, key, value)

    # -- identity -------------------------------------------------------
    @property
    def type_name(self) -> str:
        """The text name a user sees (and the text writer writes)."""
        return self.type.name if self.type is not None else "?"

    @property
    def category(self) -> str:
        return self.type.category if self.type is not None else "unknown"

    @property
    def is_container(self) -> bool:
        """True when the node is written as the root of a Container."""
        return bool(self.children) or self.boxed

    def __getitem__(self, name: str) -> Any:
        return self.fields[name]

    def __setitem__(self, name: str, value: Any) -> None:
        self.fields[name] = value

    def get(self, name: str, default: Any = None) -> Any:
        return self.fields.get(name, default)

    def iter_tree(self) -> Iterator["Node"]:
        """This node, its children and members, depth first (references not followed)."""
        stack = [self]
        while stack:
            node = stack.pop()
            yield node
            if node.members:
                stack.extend(reversed(node.members))
            if node.children:
                stack.extend(reversed(node.children))

    def __repr__(self) -> str:
        extra = f" {self.label}:" if self.label else ""
        n = len(self.children)
        m = f" members={len(self.members)}" if self.members is not None else ""
        return f"<{self.type_name}{extra} children={n}{m}>"


_EXTRA = frozenset({"label", "layout", "code", "boxed", "ref_id", "loc", "raw", "closed", "in_toc"})


class Ref(Node):
    """A ``Reference`` object: stands for the whole ``target`` (with its children)."""

    def __init__(self, target: Node | None, ref_id: int | None = None, **extra: Any):
        super().__init__(CATALOGUE["Reference"], {}, **extra)
        self.target = target
        self.ref_id = ref_id

    @property
    def type_name(self) -> str:
        return "Reference"

    def __repr__(self) -> str:
        target = self.target.type_name if self.target is not None else "unresolved"
        return f"<Reference {self.ref_id} -> {target}>"


class UnknownNode(Node):
    """An object no catalogue entry describes, kept verbatim.

    From binary: its type ``code``, the ``byteorder`` of its bytes and ``raw``.
    From text: its type ``name`` and the source ``text`` between its parentheses.
    A custom (negative) code declared by a ``Type`` object also carries ``name``.
    """

    def __init__(self, *, code: int | None = None, name: str | None = None, raw: bytes | None = None,
                 byteorder: str | None = None, text: str | None = None, **extra: Any):
        super().__init__(None, {}, raw=raw, **extra)
        self.code = code
        self.name = name
        self.byteorder = byteorder
        self.text = text

    @property
    def type_name(self) -> str:
        if self.name:
            return self.name
        return code_to_tag(self.code) if self.code is not None else "?"

    @property
    def category(self) -> str:
        return "unknown"

    def __repr__(self) -> str:
        size = len(self.raw) if self.raw is not None else len(self.text or "")
        return f"<Unknown {self.type_name!r} {size} bytes>"


def new(type_name: str, children: list[Node] | None = None, members: list[Node] | None = None, **fields: Any) -> Node:
    """Make a node of a catalogue type with default fields, overriding some.

    Derived fields (counts, a TriMesh's bounding box) are computed from the
    values given, unless given themselves.
    """
    t = CATALOGUE.lookup_name(type_name)
    if t is None:
        raise KeyError(f"no object type named {type_name!r}")
    values = t.defaults()
    unknown = set(fields) - set(t.all_fields)
    if unknown:
        raise KeyError(f"{t.name} has no field(s) {sorted(unknown)}")
    values.update(fields)
    layout = t.preferred_layout
    if layout is not None and not layout.accepts(values):
        for lay in t.layouts:  # an alternative form (SubdivisionStyle Constant), with its own defaults for the rest
            trial = {f.name: default_value(f) for f in lay.fields} | fields
            if lay.accepts(trial):
                layout, values = lay, trial
                break
    node = Node(t, {k: values[k] for k in (layout.field_names if layout else ())} | {k: v for k, v in fields.items()},
                children, members, layout=layout.name if layout else None)
    if t.derived:  # counts and stored boxes true from the start; values given explicitly are kept
        from .derived import refresh_all

        refresh_all(node)
        node.fields.update({k: v for k, v in fields.items() if k in t.derived})
    return node


def make_node(t: ObjectType, fields: dict[str, Any], layout: str | None = None, loc: int | None = None) -> Node:
    """A node built without keyword parsing: the readers' hot path (100k objects per file happen)."""
    node = _new(Node)
    node.type = t
    node.fields = fields
    node.children = []
    node.layout = layout
    node.loc = loc
    if t.category == "group":
        node.members = []
    return node


_new = object.__new__

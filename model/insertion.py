"""Where a new object may go, and which types may go there: the rule book's menus.

The editor's "Add", "Paste" and "Wrap in" commands ask this module rather
than knowing about object types.  Every answer comes from the one rule
function, :func:`threedmf.model.rules.refusal` (data in the catalogue:
placement, children tables, group member kinds), so what a menu offers is
exactly what the commands accept; menus only leave out types a user cannot
make from scratch (file structure, unknown-object carriers, types whose
layout is unknown).
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache, lru_cache

from . import rules
from .catalogue import ObjectType
from .catalogue_data import CATALOGUE
from .commands import split_path
from .document import Document, Path
from .node import Node, Ref

#: Group kind -> the kinds (categories or type names) its members may have; None: anything free-standing.  §4.2.
#: Derived from the catalogue's ``members`` declarations.
GROUP_MEMBERS: dict[str, frozenset[str] | None] = {
    t.name: (None if "*" in t.members else frozenset(t.members)) for t in CATALOGUE if t.category == "group"
}

#: Menu order of categories (the catalogue's own order decides within one).
CATEGORY_ORDER = ("geometry", "group", "transform", "style", "attribute-set", "attribute", "shader", "texture", "light",
                  "light-part", "camera", "camera-part", "geometry-part", "shader-part", "group-state", "view",
                  "renderer", "string", "element")


@dataclass(frozen=True)
class Target:
    """One place a new object can go: ``slot`` ("roots", "children" or "members") of ``parent`` at ``index``."""

    parent: Path
    slot: str
    index: int
    kind: str  # "child" | "member" | "after" | "top"
    types: tuple[ObjectType, ...]

    @property
    def label(self) -> str:
        return {"child": "Add Child", "member": "Add Member", "after": "Add After", "top": "Add"}[self.kind]


# -- what a type accepts --------------------------------------------------------------

def creatable(t: ObjectType) -> bool:
    """A type a user can make from scratch (not file structure, not kept-verbatim-only data)."""
    return bool(t.layouts) and t.category not in ("structure", "unknown") and t.placement not in ("structure", "verbatim")


def attached_only(t: ObjectType) -> bool:
    """True for types that live only inside another object (a LightData, a cap set, an ImageDimensions)."""
    return t.placement in ("attached", "decoration")


def _sorted(types: Iterable[ObjectType]) -> tuple[ObjectType, ...]:
    order = {c: i for i, c in enumerate(CATEGORY_ORDER)}
    position = {id(t): i for i, t in enumerate(CATALOGUE)}
    return tuple(sorted(set(types), key=lambda t: (order.get(t.category, len(order)), position[id(t)])))


def _offered(owner: ObjectType | None, slot: str) -> tuple[ObjectType, ...]:
    return _sorted(t for t in CATALOGUE if creatable(t) and rules.type_refusal(owner, slot, t) is None)


@cache
def child_types(parent: ObjectType) -> tuple[ObjectType, ...]:
    """Creatable types the rules allow as children of ``parent``."""
    return _offered(parent, "children")


@cache
def member_types(group: ObjectType) -> tuple[ObjectType, ...]:
    """Creatable types the rules allow as members of a group of this kind (empty for a non-group)."""
    return _offered(group, "members") if group.category == "group" else ()


@lru_cache(maxsize=1)
def top_level_types() -> tuple[ObjectType, ...]:
    """Creatable free-standing types: what a file's top level (and a plain Group) may hold."""
    return _offered(None, "roots")


def _resolve(node: Node) -> Node:
    return rules.resolve(node)


def allowed_children(node: Node) -> tuple[ObjectType, ...]:
    """Types that may be added as children of ``node`` (a reference: of its target)."""
    node = _resolve(node)
    if isinstance(node, Ref):
        return ()
    if node.type is None or node.category == "unknown":
        return _sorted(t for t in CATALOGUE if creatable(t))  # an unknown object takes any child (rules: decided)
    return child_types(node.type)


def allowed_members(group_node: Node) -> tuple[ObjectType, ...]:
    """Types that may be added as members of a group node (empty for anything that is not a group)."""
    group_node = _resolve(group_node)
    if group_node.members is None or group_node.type is None:
        return ()
    return member_types(group_node.type)


def slot_types(doc: Document, parent: Path, slot: str) -> tuple[ObjectType, ...]:
    """Types allowed in one slot of the document: the top level, a node's children or a group's members."""
    if slot == "roots" or not parent:
        return top_level_types()
    node = doc.node_at(parent)
    return allowed_members(node) if slot == "members" else allowed_children(node)


def accepts(doc: Document, parent: Path, slot: str, node: Node) -> bool:
    """Whether an existing node may sit in a slot: the rule book's answer (:func:`threedmf.model.rules.refusal`)."""
    return rules.refusal(doc, parent, slot, node) is None


# -- places relative to a selection ---------------------------------------------------

def insertion_targets(doc: Document, path: Path | None) -> list[Target]:
    """Where "Add" can put a new object, given the selected path (None: nothing selected).

    In order: into the selected group's members, as children of the selected
    object, after it among its siblings.  With nothing selected: the end of
    the top level.  Targets that allow no type are left out.
    """
    if path is None:
        return [Target((), "roots", len(doc.roots), "top", top_level_types())]
    node = _resolve(doc.node_at(path))
    out: list[Target] = []
    if node.members is not None:
        out.append(Target(path, "members", len(node.members), "member", allowed_members(node)))
    out.append(Target(path, "children", len(node.children), "child", allowed_children(node)))
    parent, slot, index = split_path(path)
    out.append(Target(parent, slot, index + 1, "after", slot_types(doc, parent, slot)))
    return [t for t in out if t.types]


def by_category(types: Iterable[ObjectType]) -> dict[str, list[ObjectType]]:
    """Types grouped for a submenu per category, in menu order."""
    out: dict[str, list[ObjectType]] = {}
    for t in _sorted(types):
        out.setdefault(t.category, []).append(t)
    return out


def paste_target(doc: Document, path: Path | None) -> tuple[Path, str, int]:
    """Where pasted objects go: into a selected group (at the end), else right after the selection, else at the end."""
    if path is None:
        return (), "roots", len(doc.roots)
    node = _resolve(doc.node_at(path))
    if node.members is not None:
        return path, "members", len(node.members)
    parent, slot, index = split_path(path)
    return parent, slot, index + 1


def sibling_run(paths: Iterable[Path]) -> tuple[Path, int] | None:
    """(first path, count) when the paths are consecutive siblings in one slot, else None (Wrap needs a run)."""
    places = sorted({split_path(tuple(p)) for p in paths}, key=lambda s: s[2])
    if not places or len({(p, s) for p, s, _ in places}) != 1:
        return None
    indices = [i for _, _, i in places]
    if indices != list(range(indices[0], indices[0] + len(indices))):
        return None
    parent, slot, first = places[0]
    from .commands import join_path

    return join_path(parent, slot, first), len(indices)


def wrapper_types(doc: Document, paths: Iterable[Path]) -> tuple[list[ObjectType], list[ObjectType]]:
    """(group kinds, container root types) that could wrap the selected consecutive siblings.

    A wrapper must itself be allowed where the objects are, and accept every
    one of them: as members (groups) or as children (container roots).
    """
    paths = [tuple(p) for p in paths]
    run = sibling_run(paths)
    if run is None:
        return [], []
    parent, slot, _ = split_path(run[0])
    nodes = [doc.node_at(p) for p in paths]
    here = slot_types(doc, parent, slot)
    groups, containers = [], []
    for t in here:
        if t.category == "group":
            if all(_member_ok(t, n) for n in nodes):
                groups.append(t)
        elif all(_child_ok(t, n) for n in nodes):
            containers.append(t)
    return groups, containers


def _member_ok(group: ObjectType, node: Node) -> bool:
    return rules.refusal_in(group, "members", node) is None


def _child_ok(parent: ObjectType, node: Node) -> bool:
    return rules.refusal_in(parent, "children", node) is None

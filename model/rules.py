"""The editing rule book: may this object go there, and if not, why.

Every edit that puts an object somewhere (Insert, Move, Wrap, paste,
duplicate, a drop in the tree, the Add and Wrap menus, the console) asks
:func:`refusal`; nothing else decides.  The rules are data in the catalogue
(``ObjectType.placement``, ``children`` and, for groups, ``members``; see
:data:`threedmf.model.catalogue.PLACEMENTS`); this module only applies them.

A place is a *slot* of a *parent*:

* ``"roots"`` — the top level of the file (parent ``()``; any slot name given
  with the empty parent means the top level, since it has only one list);
* ``"children"`` — the child objects of a node (the rest of the container
  whose root it is, or what sits inside a BeginGroup after a group object);
* ``"members"`` — the members of a group node.

A parent reached through a reference is its target.  Decided rules (the
digest leaves them open):

* A reference (:class:`~threedmf.model.node.Ref`) stands for its target
  (§1.4: "it stands for the whole referenced object"), so it goes wherever the
  target could go.  An unresolved reference, like an unknown object, is
  allowed anywhere: what it stands for cannot be known and it is kept as read.
* Unknown objects (:class:`~threedmf.model.node.UnknownNode`, and the
  ``UnknownText``/``UnknownBinary`` carriers) are allowed in every slot that
  exists, including as children of anything (§1.4: readers skip or preserve
  children they do not understand; §1.9: kept verbatim).
* An unknown parent accepts any child that is not file structure (we cannot
  know its children table, and whatever it held is preserved).
* File structure (3DMetafile, TableOfContents, Container, BeginGroup,
  EndGroup, Type, a ``Reference`` node that is not a link, the 1.0 external
  path objects) never goes anywhere: readers and writers make it.
* Custom elements decorate any object that is not file structure, as
  children (§1.8, §4.14); they are never group members or top-level objects.
* Only the object itself is judged, not its subtree: a pasted or moved
  object brings its children as they are.
"""
from __future__ import annotations

from functools import lru_cache

from .catalogue import ObjectType
from .catalogue_data import CATALOGUE
from .document import Document, Path
from .node import Node, Ref
from .paths import format_path, parse_path

SLOTS = ("roots", "children", "members")


def refusal(doc: Document, parent: Path | str, slot: str, node: Node) -> str | None:
    """Why ``node`` may not go into ``slot`` of the object at ``parent``; None when it may.

    The index within the slot is not judged (every position of a list is the
    same place to the rules); commands check it themselves.
    """
    if slot not in SLOTS:
        return f"there is no slot {slot!r} (the slots are {', '.join(SLOTS)})"
    parent = parse_path(parent)  # a tuple or "3/m5/c1", as the commands take it
    if not parent:
        return refusal_in(None, "roots", node)
    if slot == "roots":
        return "only the top level (the empty path) has the slot 'roots'"
    try:
        owner = doc.node_at(parent)
    except (KeyError, IndexError, ValueError):
        return f"nothing at {format_path(parent)}"
    return refusal_in(owner, slot, node)


def refusal_in(owner: Node | ObjectType | None, slot: str, node: Node) -> str | None:
    """Why ``node`` may not go into ``slot`` of ``owner`` (None: the top level; a type: a new object of it).

    The form of :func:`refusal` for an owner that is not in a document yet,
    such as the group a Wrap is about to make.
    """
    if owner is None:
        slot = "roots"
    elif isinstance(owner, Node):
        owner = resolve(owner)
        if isinstance(owner, Ref):
            return f"an unresolved Reference has no {slot} of its own"
        if slot == "members" and owner.members is None:
            return f"{_article(owner.type_name)} is not a group; it has no members"
        if owner.type is None or owner.category == "unknown":
            return _under_unknown(node)
        owner = owner.type
    if slot not in SLOTS:
        return f"there is no slot {slot!r} (the slots are {', '.join(SLOTS)})"
    if owner is not None and slot == "roots":
        return "only the top level has the slot 'roots'"
    target = resolve(node)
    if isinstance(target, Ref) or target.type is None:
        return None  # an unresolved reference or an unknown object: allowed anywhere
    return type_refusal(owner, slot, target.type)


@lru_cache(maxsize=None)
def type_refusal(owner: ObjectType | None, slot: str, t: ObjectType) -> str | None:
    """The rule for types alone: why an object of type ``t`` may not go into ``slot`` of an ``owner``-type object.

    ``owner`` None is the top level.  Menus ask this for every catalogue type,
    so it is cached (types are hashed by identity).
    """
    what = _article(t.name)
    if t.placement == "verbatim":
        return None
    if t.placement == "structure":
        return f"{what} is file structure that the readers and writers make, never an object of its own"
    if owner is None:
        if t.placement == "free":
            return None
        return f"{what} cannot be at the top level ({_where(t)})"
    if slot == "members":
        if owner.category != "group":
            return f"{_article(owner.name)} is not a group; it has no members"
        if "*" in owner.members:
            ok = t.placement == "free"
        else:
            ok = t.placement in ("free", "member") and (t.category in owner.members or t.name in owner.members)
        if ok:
            return None
        return f"{what} cannot be a member of {_article(owner.name)} (it takes {owner.members_text})"
    if slot != "children":
        return f"there is no slot {slot!r} (the slots are {', '.join(SLOTS)})"
    if t.name in owner.children:
        return None
    if t.placement == "decoration" and owner.placement != "structure":
        return None
    allowed = owner.children
    return (f"{what} cannot be a child of {_article(owner.name)}"
            + (f" (allowed: {', '.join(sorted(allowed))}, custom elements)" if allowed
               else " (it takes no children)" if owner.placement == "structure"
               else " (it takes custom elements only)"))


def _under_unknown(node: Node) -> str | None:
    target = resolve(node)
    if target.type is not None and target.type.placement == "structure" and not isinstance(target, Ref):
        return f"{_article(target.type_name)} is file structure that the readers and writers make, never an object of its own"
    return None


def resolve(node: Node) -> Node:
    """A reference's final target (through chains of references), or the unresolved reference itself."""
    seen: set[int] = set()
    while isinstance(node, Ref) and node.target is not None and id(node) not in seen:
        seen.add(id(node))
        node = node.target
    return node


@lru_cache(maxsize=None)
def parents_of(t: ObjectType) -> tuple[str, ...]:
    """Names of the types whose children table lists ``t``, in catalogue order."""
    return tuple(p.name for p in CATALOGUE if t.name in p.children)


@lru_cache(maxsize=None)
def groups_of(t: ObjectType) -> tuple[str, ...]:
    """Names of the group types that take ``t`` as a member."""
    return tuple(g.name for g in CATALOGUE if g.category == "group" and g.members and type_refusal(g, "members", t) is None)


def _where(t: ObjectType) -> str:
    """Where a type that is not free-standing does live, for a refusal's reason."""
    if t.placement == "decoration":
        return "it is a custom element: a child of the object it decorates"
    places = []
    groups = groups_of(t) if t.placement == "member" else ()
    if groups:
        places.append("a member of " + " or ".join(_article(g) for g in groups))
    parents = parents_of(t)
    if parents:
        shown = ", ".join(parents[:6]) + (", ..." if len(parents) > 6 else "")
        places.append(f"a child of {shown}")
    return "it is " + " or ".join(places) if places else "it lives only inside another object"


def _article(name: str) -> str:
    return ("an " if name[:1].upper() in "AEIOU" else "a ") + name

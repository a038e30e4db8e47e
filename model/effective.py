"""Effective surface attributes at one object, and where each one comes from.

The property panel shows, for a selected geometry, the colour (and every
other surface attribute) it is actually drawn with, and whether that value is
set on the object itself, inherited from an attribute set met earlier (at top
level, in an enclosing group, a shared set through a reference), or the
renderer's default.  The answer must agree with what the 3D view draws, so
this module states no inheritance rule of its own: it walks the document with
the evaluator's public :class:`~threedmf.model.scene.evaluate.Traversal`,
whose hooks record the path of every attribute as the traversal's state
changes (``applied``), keep those records scoped like the state (``push`` /
``pop``), skip everything that draws (``enter``), and stop at the object
asked about.  The object's own layers come from
:func:`~threedmf.model.scene.evaluate.attribute_layers`, the function the
evaluator combines a geometry's attributes with.

Rules that follow from the evaluator (and are tested in ``tests/model/test_effective.py``):

* attribute sets met in a sequence apply to the objects after them; a later set wins;
* a group copies the state on entry and drops it on exit, unless its DisplayGroupState says Inline;
* a geometry's own AttributeSet children override what it inherits (the last one wins);
* a TextureShader met in a group is the surface shader unless an attribute set names one;
* a highlighted geometry (HighlightState true) takes the HighlightStyle's attributes.

An object inside a group that is not drawn (DoNotDraw, an InfoGroup, an
IOProxy representation not used) is answered as if the group were drawn.
Per-face / per-vertex attributes (set lists, attribute arrays, cap sets) are
parts of the geometry and are not summarised here.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any

from .catalogue_data import CATALOGUE
from .commands import Batch, Command, Delete, Insert, clone
from .document import Document, Path
from .node import Node, Ref, new
from .paths import CHILD_FMT
# the module (``threedmf.model.scene.evaluate``; the package attribute of that name is the function)
ev = importlib.import_module(".scene.evaluate", __package__)

#: Surface attribute types, in the order the panel lists them (the AttributeSet's allowed attribute children).
SURFACE_ATTRIBUTES: tuple[str, ...] = tuple(
    name for name in CATALOGUE["AttributeSet"].children
    if name in CATALOGUE.by_name and CATALOGUE[name].category == "attribute"
) + ("TextureShader",)

HERE, INHERITED, DEFAULT = "here", "inherited", "default"


@dataclass
class EffectiveAttribute:
    """One attribute type's value at an object.

    ``source`` is ``"here"`` (in one of the object's own AttributeSets), ``"inherited"``
    or ``"default"``.  ``source_path`` names the attribute object that supplies the value
    (``None`` for a default); ``set_path`` the attribute set (or group-level shader,
    or HighlightStyle) it was found in.  ``shared`` is true when the object's own set
    is reached through a reference, so editing it would change other objects too.
    """

    type_name: str
    value: Any
    source: str
    source_path: Path | None = None
    set_path: Path | None = None
    shared: bool = False

    @property
    def is_override(self) -> bool:
        return self.source == HERE


def default_of(type_name: str) -> Any:
    """The value an attribute has when nothing sets it (the catalogue default, as the evaluator reads it)."""
    if type_name == "TextureShader":
        return None
    return ev.attribute_value(new(type_name))


# -- the traversal, with hooks that record where attributes come from -----------------------------

@dataclass
class _Sources:
    """Per attribute type, the (attribute path, set path) that last set it; scoped like the evaluator's state."""

    attrs: dict = field(default_factory=dict)
    shader_path: Path | None = None
    highlight: dict | None = None

    def copy(self) -> "_Sources":
        return _Sources(dict(self.attrs), self.shader_path, None if self.highlight is None else dict(self.highlight))


class _Found(ev.StopTraversal):
    pass


class _Tracer(ev.Hooks):
    """Follows the traversal to ``goal`` without drawing, recording attribute sources on the way."""

    def __init__(self, goal: Path):
        self.goal = goal
        self.stack = [_Sources()]
        self.found: tuple[ev.State, _Sources] | None = None

    def enter(self, node: Node, path: Path, state: ev.State) -> bool:
        if path == self.goal:
            self.found = (state.copy(), self.stack[-1].copy())
            raise _Found
        if isinstance(node, Ref) or node.type is None:
            return True  # a reference leads to its target, which is entered in turn
        # drawing changes no state: skip tessellation and scene items
        return not (node.category in ("geometry", "light", "camera") or node.type.name == "ViewHints")

    def applied(self, node: Node, path: Path, state: ev.State) -> None:
        top = self.stack[-1]
        name = node.type.name
        if name == "AttributeSet":
            for key, _value, where in ev.attribute_entries(node, path):
                top.attrs[key] = (where, path)
        elif name == "TextureShader":
            top.shader_path = path
        elif node.type.state == "highlight":
            top.highlight = {key: (where, path) for key, _value, where in ev.highlight_entries(node, path)}

    def push(self, group: Node, path: Path, state: ev.State) -> None:
        self.stack.append(self.stack[-1].copy())

    def pop(self, group: Node, path: Path, state: ev.State) -> None:
        self.stack.pop()

    def enter_hidden(self, group: Node, path: Path, state: ev.State) -> bool:
        return self.goal[:len(path)] == path and len(self.goal) > len(path)  # the goal is inside: answer it anyway


def _state_at(doc: Document, path: Path) -> tuple[ev.State, _Sources] | None:
    """The evaluator's state, and where its attributes came from, as the traversal reaches ``path`` (None: never)."""
    tracer = _Tracer(tuple(path))
    ev.walk(doc, tracer)
    return tracer.found


def _goal_node(doc: Document, path: Path) -> Node:
    node = doc.node_at(path)
    return node.target if isinstance(node, Ref) and node.target is not None else node


def _own_sets(node: Node, path: Path) -> list[tuple[Path, Node, bool]]:
    """(path, AttributeSet, reached through a reference) for each AttributeSet child of a geometry."""
    return ev.own_attribute_sets(node, path)


def effective_attributes(doc: Document, path: Path) -> list[EffectiveAttribute]:
    """Each surface attribute type's effective value at the object at ``path`` and where it comes from.

    For a geometry the object's own AttributeSets count as "here"; for any other object
    the answer is what an object placed there would inherit.
    """
    path = tuple(path)
    reached = _state_at(doc, path)
    state, found = reached if reached is not None else (ev.State(), _Sources())  # never reached: nothing inherited
    values = dict(state.attrs)
    sources: dict[str, tuple[str, Path | None, Path | None, bool]] = {
        k: (INHERITED, where, set_path, False) for k, (where, set_path) in found.attrs.items()}
    node = doc.node_at(path)
    if _goal_node(doc, path).category == "geometry":
        for layer, set_path, shared, entries in ev.attribute_layers(node, path, state):
            for key, value, where in entries:
                values[key] = value
                if layer == "here":
                    sources[key] = (HERE, where, set_path, shared)
                else:  # the HighlightStyle's attributes, recorded when the traversal applied the style
                    where, style_path = (found.highlight or {}).get(key, (None, None))
                    sources[key] = (INHERITED, where, style_path, False)
    out = []
    for name in SURFACE_ATTRIBUTES:
        if name == "TextureShader" and name not in values and state.shader is not None:
            out.append(EffectiveAttribute(name, state.shader, INHERITED, found.shader_path, found.shader_path))
        elif name in values:
            kind, where, set_path, shared = sources.get(name, (INHERITED, None, None, False))
            out.append(EffectiveAttribute(name, values[name], kind, where, set_path, shared))
        else:
            out.append(EffectiveAttribute(name, default_of(name), DEFAULT))
    return out


def effective_attribute(doc: Document, path: Path, type_name: str) -> EffectiveAttribute:
    return next(a for a in effective_attributes(doc, path) if a.type_name == type_name)


# -- override and revert -------------------------------------------------------------------------

def can_override(doc: Document, path: Path) -> bool:
    """Only geometries have an AttributeSet of their own."""
    return _goal_node(doc, tuple(path)).category == "geometry"


def override(doc: Document, path: Path, type_name: str) -> Command:
    """Set ``type_name`` on the object itself, with the value it has now, as one undo step.

    The attribute goes into the object's last own (unshared) AttributeSet; when it has
    none, a new AttributeSet child is made.  A later own set wins in the evaluator, so a
    new set is appended after any shared one.
    """
    path = tuple(path)
    if not can_override(doc, path):
        raise ValueError(f"a {_goal_node(doc, path).type_name} has no attribute set of its own")
    current = effective_attribute(doc, path, type_name)
    attribute = _attribute_node(doc, current)
    owner = _goal_node(doc, path)
    base = path + (("r",) if isinstance(doc.node_at(path), Ref) else ())
    own = [(p, n) for p, n, shared in _own_sets(doc.node_at(path), path) if not shared]
    if own:
        set_path, set_node = own[-1]
        return Batch([Insert(set_path, "children", len(set_node.children), attribute)], text=f"Override {type_name}")
    new_set = new("AttributeSet", children=[attribute])
    return Batch([Insert(base, "children", len(owner.children), new_set)], text=f"Override {type_name}")


def _attribute_node(doc: Document, current: EffectiveAttribute) -> Node:
    if current.source_path is not None:
        source = _goal_node(doc, current.source_path)
        return clone(source)
    if current.type_name == "TextureShader":
        raise ValueError("there is no texture shader to override with")
    return new(current.type_name)


def revert(doc: Document, path: Path, type_name: str) -> Command:
    """Remove the object's own ``type_name`` attributes (and sets left empty), as one undo step."""
    path = tuple(path)
    deletes: list[Command] = []
    for set_path, set_node, shared in _own_sets(doc.node_at(path), path):
        if shared:
            continue
        doomed = [i for i, c in enumerate(set_node.children)
                  if (t := ev.deref(c)) is not None and t.type is not None and t.type.name == type_name]
        if not doomed:
            continue
        if len(doomed) == len(set_node.children):
            deletes.append(Delete(set_path))
        else:
            deletes.extend(Delete(set_path + (CHILD_FMT % i,)) for i in doomed)
    if not deletes:
        raise ValueError(f"{type_name} is not set on this object")
    # Delete from the end so earlier paths stay valid while the batch runs.
    deletes.sort(key=lambda d: _sort_key(d.path), reverse=True)
    return Batch(deletes, text=f"Revert {type_name}")


def _sort_key(path: Path) -> tuple:
    return tuple(int(s.lstrip("cmr") or 0) if s != "r" else -1 for s in path)


__all__ = ["DEFAULT", "EffectiveAttribute", "HERE", "INHERITED", "SURFACE_ATTRIBUTES", "can_override", "default_of",
           "effective_attribute", "effective_attributes", "override", "revert"]

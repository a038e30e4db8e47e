"""Effective surface attributes at one object, and where each one comes from.

The property panel shows, for a selected geometry, the colour (and every
other surface attribute) it is actually drawn with, and whether that value is
set on the object itself, inherited from an attribute set met earlier (at top
level, in an enclosing group, a shared set through a reference), or the
renderer's default.  The answer must agree with what the 3D view draws, so
this module does not restate the inheritance rules: it runs the scene
evaluator of :mod:`threedmf.model.scene.evaluate` itself, with hooks that
record the source path of every attribute as the evaluator's own state
changes, and stops before any tessellation.

Rules that follow from the evaluator (and are tested in ``tests/model/test_effective.py``):

* attribute sets met in a sequence apply to the objects after them; a later set wins;
* a group copies the state on entry and drops it on exit, unless its DisplayGroupState says Inline;
* a geometry's own AttributeSet children override what it inherits (the last one wins);
* a TextureShader met in a group is the surface shader unless an attribute set names one;
* a highlighted geometry (HighlightState true) takes the HighlightStyle's attributes.

Per-face / per-vertex attributes (set lists, attribute arrays, cap sets) are
parts of the geometry and are not summarised here.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from .catalogue_data import CATALOGUE
from .commands import Batch, Command, Delete, Insert, clone
from .document import Document, Path
from .node import Node, Ref, new

# The module (``scene.evaluate`` the attribute is the function of the same name).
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
    return ev._attribute_value(new(type_name))


# -- the evaluator, instrumented ---------------------------------------------------------------

@dataclass
class _Tracked(ev.State):
    """Evaluator state plus, per attribute, the path of the attribute object that set it."""

    sources: dict | None = None  # type name -> (attribute path, set path)
    shader_path: Path | None = None
    highlight_sources: dict | None = None

    def copy(self) -> "_Tracked":
        twin = super().copy()
        twin.sources = dict(self.sources or {})
        twin.highlight_sources = None if self.highlight_sources is None else dict(self.highlight_sources)
        return twin


class _Found(Exception):
    """Raised to stop the traversal once the target object has been reached."""

    def __init__(self, state: _Tracked):
        self.state = state


def _attribute_paths(set_node: Node, set_path: Path) -> dict[str, Path]:
    """Type name -> path of the attribute child that :func:`evaluate.attributes_of` takes it from (last wins)."""
    out: dict[str, Path] = {}
    for i, child in enumerate(set_node.children):
        target = ev._deref(child)
        if target is None or target.type is None:
            continue
        path = set_path + (f"c{i}",) + (("r",) if isinstance(child, Ref) else ())
        if target.category == "attribute" or target.type.name == "TextureShader":
            out[target.type.name] = path
    return out


class _Tracer(ev._Evaluator):
    """The scene evaluator, recording attribute sources and stopping at ``goal`` before drawing anything."""

    def __init__(self, goal: Path):
        super().__init__(ev.Scene())
        self.goal = goal

    def node(self, node: Node, path: tuple, state: ev.State) -> None:
        if path == self.goal:
            raise _Found(state.copy())
        if self.goal[:len(path)] != path:
            return self._side_effects(node, path, state)
        # An ancestor of the goal: only references and groups lead further (geometry parts are not traversed).
        if isinstance(node, Ref):
            if node.target is not None:
                self.node(node.target, path + ("r",), state)
        elif node.members is not None:
            self.group(node, path, state)

    def _side_effects(self, node: Node, path: tuple, state: ev.State) -> None:
        """What an object that does not lead to the goal does to the state (no drawing)."""
        if isinstance(node, Ref):
            if node.target is not None and self.depth < 64:
                self.depth += 1
                self._side_effects(node.target, path + ("r",), state)
                self.depth -= 1
            return
        if node.type is None:
            return
        name = node.type.name
        if name == "AttributeSet":
            for key, where in _attribute_paths(node, path).items():
                state.sources[key] = (where, path)
        elif name == "TextureShader":
            state.shader_path = path
        elif name == "HighlightStyle":
            state.highlight_sources = {}
            for i, child in enumerate(node.children):
                target = ev._deref(child)
                cpath = path + (f"c{i}",) + (("r",) if isinstance(child, Ref) else ())
                if target is not None and target.type is not None and target.type.name == "AttributeSet":
                    for key, where in _attribute_paths(target, cpath).items():
                        state.highlight_sources[key] = (where, path)
                elif target is not None and target.category == "attribute":
                    state.highlight_sources[target.type.name] = (cpath, path)
        if node.category in ("geometry", "light", "camera") or name == "ViewHints":
            return  # they do not change the state; skip tessellation and scene items
        super().node(node, path, state)

    def group(self, group: Node, path: tuple, state: ev.State) -> None:
        if self.goal[:len(path)] == path and len(self.goal) > len(path):
            # The goal is inside: descend even a DoNotDraw/InfoGroup so its attributes can be shown.
            flags = 0
            for child in group.children:
                if child.type is not None and child.type.name == "DisplayGroupState":
                    flags = int(child.fields.get("traversal", 0))
            inner = state if flags & ev.INLINE else state.copy()
            members = list(enumerate(group.members))
            if group.type.name == "OrderedDisplayGroup":
                members.sort(key=lambda im: ev.ORDERED.index(im[1].category) if im[1].category in ev.ORDERED else len(ev.ORDERED))
            for i, member in members:
                self.node(member, path + (f"m{i}",), inner)
            return
        super().group(group, path, state)


def _state_at(doc: Document, path: Path) -> _Tracked | None:
    """The evaluator's state as the traversal reaches ``path`` (None if it never does)."""
    tracer = _Tracer(tuple(path))
    try:
        tracer.sequence(doc.roots, (), _Tracked(sources={}), top=True)
    except _Found as found:
        return found.state
    return None


def _goal_node(doc: Document, path: Path) -> Node:
    node = doc.node_at(path)
    return node.target if isinstance(node, Ref) and node.target is not None else node


def _own_sets(node: Node, path: Path) -> list[tuple[Path, Node, bool]]:
    """(path, AttributeSet, reached through a reference) for each AttributeSet child of a geometry."""
    out = []
    base = path + (("r",) if isinstance(node, Ref) else ())
    target = node.target if isinstance(node, Ref) else node
    for i, child in enumerate(target.children):
        inner = ev._deref(child)
        if inner is not None and inner.type is not None and inner.type.name == "AttributeSet":
            cpath = base + (f"c{i}",)
            shared = isinstance(child, Ref)
            out.append((cpath + (("r",) if shared else ()), inner, shared))
    return out


def effective_attributes(doc: Document, path: Path) -> list[EffectiveAttribute]:
    """Each surface attribute type's effective value at the object at ``path`` and where it comes from.

    For a geometry the object's own AttributeSets count as "here"; for any other object
    the answer is what an object placed there would inherit.
    """
    path = tuple(path)
    state = _state_at(doc, path)
    if state is None:  # not reached by the traversal (inside a geometry, a ViewHints): nothing inherited
        state = _Tracked(sources={})
    values = dict(state.attrs)
    sources: dict[str, tuple[str, Path | None, Path | None, bool]] = {
        k: (INHERITED, where, set_path, False) for k, (where, set_path) in (state.sources or {}).items()}
    node = doc.node_at(path)
    goal = _goal_node(doc, path)
    if goal.category == "geometry":
        for set_path, set_node, shared in _own_sets(node, path):
            values.update(ev.attributes_of(set_node))
            for key, where in _attribute_paths(set_node, set_path).items():
                sources[key] = (HERE, where, set_path, shared)
        if state.highlight is not None and values.get("HighlightState"):
            values.update(state.highlight)
            for key, (where, style_path) in (state.highlight_sources or {}).items():
                sources[key] = (INHERITED, where, style_path, False)
    out = []
    for name in SURFACE_ATTRIBUTES:
        if name == "TextureShader" and name not in values and state.shader is not None:
            shader_path = state.shader_path
            out.append(EffectiveAttribute(name, state.shader, INHERITED, shader_path, shader_path))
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
                  if (t := ev._deref(c)) is not None and t.type is not None and t.type.name == type_name]
        if not doomed:
            continue
        if len(doomed) == len(set_node.children):
            deletes.append(Delete(set_path))
        else:
            deletes.extend(Delete(set_path + (f"c{i}",)) for i in doomed)
    if not deletes:
        raise ValueError(f"{type_name} is not set on this object")
    # Delete from the end so earlier paths stay valid while the batch runs.
    deletes.sort(key=lambda d: _sort_key(d.path), reverse=True)
    return Batch(deletes, text=f"Revert {type_name}")


def _sort_key(path: Path) -> tuple:
    return tuple(int(s.lstrip("cmr") or 0) if s != "r" else -1 for s in path)


__all__ = ["DEFAULT", "EffectiveAttribute", "HERE", "INHERITED", "SURFACE_ATTRIBUTES", "can_override", "default_of",
           "effective_attribute", "effective_attributes", "override", "revert"]

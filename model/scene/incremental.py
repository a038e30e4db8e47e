"""Re-evaluation after an edit that redoes only the top-level objects it touched.

A document is a sequence of top-level objects evaluated in order, each
starting from the state (transform, attributes, styles) the ones before it
left.  :class:`SceneCache` remembers, per top-level object, that incoming
state, what it drew and the state it passed on.  After an edit that changed
fields under some top-level objects, only those are evaluated again from
their remembered incoming state; when one now passes on a different state
(a top-level Translate was edited, say) everything after it is evaluated
again.  The unchanged objects keep their very DrawItem objects, which the
view recognises by identity, so an edit in a file of 100k objects costs
about as much as in a file of one.

Structure changes, a different document, and references (which can draw a
changed object from anywhere) fall back to a full evaluation, which is
always correct.

Each top-level object is evaluated by the public
:class:`~threedmf.model.scene.evaluate.Traversal` (its ``visit``, from the
remembered state), so the drawing rules are the evaluator's own.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields as dc_fields

import numpy as np

from ..compare import values_equal
from ..node import Node, Ref
from ..paths import ROOT_FMT
from .drawitem import Scene
from .evaluate import State, Traversal


@dataclass
class _Root:
    node: object
    before: State
    after: State
    items: list = field(default_factory=list)
    lights: list = field(default_factory=list)
    cameras: list = field(default_factory=list)
    findings: list = field(default_factory=list)
    image_size: tuple | None = None
    clear_color: tuple | None = None
    has_refs: bool = False


class SceneCache:
    def __init__(self) -> None:
        self.doc = None
        self.roots: list[_Root] = []
        self.has_refs = False
        self.last_full = True  # whether the latest evaluation was a full one (for tests and benches)

    def evaluate(self, doc, change=None) -> Scene:
        """The scene of ``doc``; with the ``Change`` of the edit since the previous call, incrementally."""
        touched = self._touched(doc, change)
        if touched is None:
            return self._full(doc)
        state: State | None = None  # a changed outgoing state forces everything after it to be redone
        context = _Context()
        for i, root in enumerate(self.roots):
            if state is not None or i in touched:
                before = state if state is not None else root.before
                fresh = _evaluate_root(doc.roots[i], i, before, context)
                if not _same_view(fresh, root):
                    return self._full(doc)  # a camera or image size changed: later subdivisions may follow it
                state = None if _same_state(fresh.after, root.after) else fresh.after.copy()
                self.roots[i] = root = fresh
            context.add(root)
        self.last_full = False
        return self._assemble()

    # -- helpers ---------------------------------------------------------------------------
    def _touched(self, doc, change) -> set[int] | None:
        if change is None or doc is not self.doc or len(doc.roots) != len(self.roots):
            return None
        if getattr(change, "structure", None):
            return None
        if any(root.node is not node for root, node in zip(self.roots, doc.roots)):
            return None
        touched = set()
        for path in change.fields:
            if not path or not path[0].isdigit():
                return None
            touched.add(int(path[0]))
        if self.has_refs or any(i >= len(self.roots) for i in touched):
            return None  # a reference may draw an edited object anywhere: redo it all
        return touched

    def _full(self, doc) -> Scene:
        self.doc = doc
        self.roots = []
        state = State()
        context = _Context()
        for i, node in enumerate(doc.roots):
            root = _evaluate_root(node, i, state, context)
            state = root.after.copy()
            self.roots.append(root)
            context.add(root)
        # only a structure change (always a full evaluation) can add or remove a reference
        self.has_refs = any(root.has_refs for root in self.roots)
        self.last_full = True
        return self._assemble()

    def _assemble(self) -> Scene:
        scene = Scene()
        for root in self.roots:
            scene.items.extend(root.items)
            scene.lights.extend(root.lights)
            scene.cameras.extend(root.cameras)
            scene.findings.extend(root.findings)
            if root.image_size is not None:
                scene.image_size = root.image_size
            if root.clear_color is not None:
                scene.clear_color = root.clear_color
        return scene


class _Context:
    """Cameras and image size the objects so far set (ScreenSpace subdivision reads them)."""

    def __init__(self) -> None:
        self.cameras: list = []
        self.image_size: tuple | None = None

    def add(self, root: _Root) -> None:
        if root.cameras:
            self.cameras.extend(root.cameras)
        if root.image_size is not None:
            self.image_size = root.image_size


def _evaluate_root(node, index: int, before: State, context: _Context) -> _Root:
    """One top-level object evaluated from ``before`` into a scene of its own (seeing earlier cameras)."""
    prior_cameras, prior_size = context.cameras, context.image_size
    scene = Scene(cameras=list(prior_cameras), image_size=prior_size)
    state = before.copy()
    Traversal(scene=scene).visit(node, (ROOT_FMT % index,), state)
    own_size = scene.image_size if scene.image_size != prior_size else None
    return _Root(node, before.copy(), state, scene.items, scene.lights, scene.cameras[len(prior_cameras):],
                 scene.findings, own_size, scene.clear_color, has_refs=_has_refs(node))


def _same_view(a: _Root, b: _Root) -> bool:
    return a.cameras == b.cameras and a.image_size == b.image_size


def _has_refs(node) -> bool:
    return any(isinstance(n, Ref) for n in node.iter_tree())


def _same_state(a: State, b: State) -> bool:
    for f in dc_fields(State):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "matrix":
            if not np.array_equal(x, y):
                return False
        elif f.name == "shader":
            if x is not y:
                return False
        elif not _same_value(x, y):
            return False
    return True


def _same_value(x, y) -> bool:
    if isinstance(x, dict) or isinstance(y, dict):
        return (isinstance(x, dict) and isinstance(y, dict) and x.keys() == y.keys()
                and all(_same_value(x[k], y[k]) for k in x))
    if isinstance(x, Node) or isinstance(y, Node):
        return x is y
    return values_equal(x, y)

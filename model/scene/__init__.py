"""Scene evaluation: the document as QuickDraw 3D would draw it, as numpy draw items (no VTK here).

``evaluate(doc)`` gives the scene; ``walk(doc, hooks)`` / ``Traversal(hooks)`` run the same
traversal with :class:`Hooks` for code that must follow the drawing rules without restating them.
"""
from .drawitem import CameraItem, DrawItem, LightItem, Material, Scene
from .evaluate import Hooks, State, StopTraversal, Traversal, evaluate, walk

__all__ = ["CameraItem", "DrawItem", "Hooks", "LightItem", "Material", "Scene", "State", "StopTraversal", "Traversal",
           "evaluate", "walk"]

"""Scene evaluation: the document as QuickDraw 3D would draw it, as numpy draw items (no VTK here)."""
from .drawitem import CameraItem, DrawItem, LightItem, Material, Scene
from .evaluate import evaluate

__all__ = ["CameraItem", "DrawItem", "LightItem", "Material", "Scene", "evaluate"]

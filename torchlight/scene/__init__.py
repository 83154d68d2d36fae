"""The room: mesh loading, planes, the texel atlas, :class:`Scene` (mid-air planes, occluders), and
built-in scenes with known lights (``scenes``)."""
from torchlight.scene.scene import Scene

__all__ = ["Scene"]

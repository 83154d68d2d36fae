"""The room: mesh loading (``mesh``, ``ply``) and meshes built in code (``builder``), planes, the texel
atlas, :class:`Scene` (mid-air planes, occluders), and where a surface point lies (``lookup``). The
built-in scenes are :mod:`torchlight.examples.scenes`."""
from torchlight.scene.scene import Scene

__all__ = ["Scene"]

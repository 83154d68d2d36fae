"""torchlight: where to put lights so a room gets the illumination a designer painted.

The subpackages follow the data flow (a scene and an intent go into ``inverse``, which calls
``forward`` to judge lights; ``io`` sits at the edge):

- ``scene``: :class:`Scene` (mesh, planes, texel atlas, mid-air planes, open3d occluders), built-in
  ``scenes`` with known lights;
- ``intent``: what the designer wants on the surfaces: :class:`Intent` (levels, bounds, weights,
  unpainted), paint specs (:class:`PaintSpec`), ``targets`` (vertex properties, colours, sample files,
  forward simulations), the ``report`` of how lights meet it;
- ``forward``: :class:`Lights`, direct illumination (differentiable in the lights), radiosity with
  interreflections (:func:`simulate`), visibility;
- ``inverse``: the voting pipeline (``locate``: residual voting, refinement, completion, mounts, snap),
  light powers, the dense and greedy baselines, interreflections in the loop, diagnosis;
- ``io``: pictures (``render``), Radiance export (``radiance``);
- ``ops`` / ``contour`` / ``reference``: the vote op, its ellipse model and pure-torch references.

The flat module paths of 0.1 (``torchlight.locate``, ``torchlight.targets``, ...) still import
(:mod:`torchlight._moved`).
"""
__all__ = ["Scene", "Lights", "simulate", "Simulation", "TorchlightError", "irradiance", "texel_irradiance", "vertex_irradiance",
           "visibility", "Target", "SampleTarget", "VertexTarget", "SimulatedTarget", "load_target", "Intent", "PaintSpec"]
__version__ = "0.1.0"

import gc as _gc

# torch's import makes hundreds of thousands of objects the collector tracks, which live as long as the
# process (open3d, imported where first used by torchlight._open3d, makes about ten thousand); with the
# cyclic collector paused while they are made it does not walk them again and again (0.17 s of 1.4 s).
# Then they are frozen (gc.freeze: the collector's permanent generation, with whatever the process held
# before): re-enabled on them, its first collections walked all of them twice more (0.25 s of the floor
# grid's locate command, 0.015 s frozen). gc.unfreeze() undoes it.
_collecting = _gc.isenabled()
_gc.disable()
try:
    from torchlight import _moved

    _moved.install()
    try:
        from torchlight.forward.direct import irradiance, texel_irradiance, vertex_irradiance, visibility
        from torchlight.errors import TorchlightError
        from torchlight.forward.lights import Lights
        from torchlight.forward.radiosity import Simulation, simulate
        from torchlight.scene import Scene
        from torchlight.forward.simulated import SimulatedTarget
        from torchlight.intent.load import load_target
        from torchlight.intent.target import Target
        from torchlight.intent.targets import SampleTarget, VertexTarget
        from torchlight.intent.intent import Intent
        from torchlight.intent.paint import PaintSpec
    except ModuleNotFoundError as _missing:  # a package the scene stack imports at once is not installed
        # (open3d, trimesh and kornia are imported where first used, and raise there): the op library
        # (torchlight.ops, torchlight.contour) still works, e.g. for the CUDA op tests on a GPU machine
        # (scripts/gpu_check.sh); the rest says what is missing when used.
        _reason = f"{_missing.name} is not installed ({_missing})"

        def __getattr__(name: str):
            if name in __all__:
                raise ImportError(f"torchlight.{name} needs the scene stack: {_reason}")
            raise AttributeError(f"module 'torchlight' has no attribute {name!r}")
finally:
    if _collecting:
        _gc.freeze()
        _gc.enable()

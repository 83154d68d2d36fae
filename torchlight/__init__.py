"""torchlight: where to put lights so a room gets the illumination a designer painted.

The pieces, each in its own module:

- :class:`Scene` (``scene``): mesh, planes, texel atlas, mid-air planes, open3d occluders;
- :class:`Lights` (``lights``): standard lights and ``lights.json``;
- ``direct``: forward direct illumination (differentiable in the lights);
- ``radiosity``: forward radiosity with interreflections (:func:`simulate`);
- ``targets``: target irradiance from vertex properties, colours, sample files or simulation;
- ``scenes``: built-in scenes with known lights; ``render``: pictures; ``radiance``: Radiance export.
"""
__all__ = ["Scene", "Lights", "simulate", "Simulation", "TorchlightError", "irradiance", "texel_irradiance", "vertex_irradiance",
           "visibility", "Target", "SampleTarget", "VertexTarget", "SimulatedTarget", "load_target"]
__version__ = "0.1.0"

try:
    from torchlight.direct import irradiance, texel_irradiance, vertex_irradiance, visibility
    from torchlight.errors import TorchlightError
    from torchlight.lights import Lights
    from torchlight.radiosity import Simulation, simulate
    from torchlight.scene import Scene
    from torchlight.targets import SampleTarget, SimulatedTarget, Target, VertexTarget, load_target
except ModuleNotFoundError as _missing:  # the scene stack (open3d, trimesh, kornia) is not installed:
    # the op library (torchlight.ops, torchlight.contour) still works, e.g. for the CUDA op tests on a
    # GPU machine that lacks open3d (scripts/gpu_check.sh); the rest says what is missing when used.
    _reason = f"{_missing.name} is not installed ({_missing})"

    def __getattr__(name: str):
        if name in __all__:
            raise ImportError(f"torchlight.{name} needs the scene stack: {_reason}")
        raise AttributeError(f"module 'torchlight' has no attribute {name!r}")

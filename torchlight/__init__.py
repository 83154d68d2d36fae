"""torchlight: where to put lights so a room gets the illumination a designer painted.

The subpackages follow the data flow (a scene and an intent go into ``inverse``, which calls
``forward`` to judge lights; ``io`` sits at the edge; docs/design.md states the layering rule):

- ``scene``: :class:`Scene` (mesh, planes, texel atlas, mid-air planes, open3d occluders) and its
  geometry lookups;
- ``intent``: what the designer wants on the surfaces: :class:`Intent` (levels, bounds, weights,
  unpainted), paint specs (:class:`PaintSpec`), targets (vertex properties, colours, sample files);
- ``forward``: :class:`Lights`, direct illumination (differentiable in the lights), radiosity with
  interreflections (:func:`simulate`), visibility, forward-simulated targets;
- ``examples``: the built-in scenes with their known lights, and example paint specs;
- ``inverse``: the voting pipeline (``locate``: residual voting, refinement, completion, mounts, snap),
  light powers, the dense and greedy baselines, interreflections in the loop, diagnosis;
- ``io``: pictures (``render``), Radiance export (``radiance``), reports;
- ``ops`` / ``contour`` / ``reference``: the vote op, its ellipse model and pure-torch references.

``import torchlight`` imports none of them: each name below is imported from its module the first time
it is used, so the op library works where the scene stack (open3d, trimesh, kornia) is not installed,
and the interpreter is left as it was (no import hooks, no stand-ins, the collector untouched).
"""
from __future__ import annotations

import importlib

__version__ = "0.1.0"

# The public API: each name and the module that defines it.
_API = {
    "Scene": "torchlight.scene",
    "Lights": "torchlight.forward.lights",
    "simulate": "torchlight.forward.radiosity",
    "Simulation": "torchlight.forward.radiosity",
    "TorchlightError": "torchlight.errors",
    "irradiance": "torchlight.forward.direct",
    "texel_irradiance": "torchlight.forward.direct",
    "vertex_irradiance": "torchlight.forward.direct",
    "visibility": "torchlight.forward.direct",  # the function (the module is torchlight.forward.visibility)
    "Target": "torchlight.intent.target",
    "SampleTarget": "torchlight.intent.targets",
    "VertexTarget": "torchlight.intent.targets",
    "SimulatedTarget": "torchlight.forward.simulated",
    "load_target": "torchlight.intent.load",
    "Intent": "torchlight.intent.intent",
    "PaintSpec": "torchlight.intent.paint",
}
__all__ = list(_API)


def __getattr__(name: str):
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'torchlight' has no attribute {name!r}")
    try:
        value = getattr(importlib.import_module(module), name)
    except ModuleNotFoundError as missing:  # a package the scene stack imports at once is not installed
        raise ImportError(f"torchlight.{name} needs the scene stack: {missing.name} is not installed "
                          f"({missing})") from None
    globals()[name] = value  # found once; later lookups do not come here
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})

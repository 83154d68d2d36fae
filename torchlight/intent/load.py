"""The target a command line names: a paint spec, a built-in one, vertex values of the mesh, or a samples
file."""
from __future__ import annotations

from torchlight.errors import TorchlightError
from torchlight.examples.specs import builtin_spec
from torchlight.intent.paint import PaintSpec
from torchlight.intent.target import Target
from torchlight.intent.targets import SampleTarget, VertexTarget


def load_target(spec: str, scene, *, albedo=0.7) -> Target:
    """Target from a command-line spec: ``vertex:NAME`` (PLY property; ``vertex:rgb`` for vertex colours,
    converted by ``albedo``, uniform or ``[F]`` per kept face), a paint spec (``.json``, or
    ``builtin:NAME`` for one of :data:`torchlight.examples.specs.SPECS`) or a samples file path
    (``.csv`` / ``.npz``; positions in the unit of the scene's mesh)."""
    if spec.startswith("builtin:"):
        return PaintSpec(scene, builtin_spec(spec[len("builtin:"):]), where=spec)
    if spec.lower().endswith(".json"):
        return PaintSpec.from_file(scene, spec)
    if spec.startswith("vertex:"):
        name = spec[len("vertex:"):]
        if not name:
            raise TorchlightError("target 'vertex:' needs a property name, e.g. vertex:irradiance")
        props = scene.mesh.vertex_properties
        if name == "rgb" or (name in ("color", "colors") and name not in props):
            return VertexTarget.from_colors(scene, albedo=albedo)
        return VertexTarget.from_property(scene, name)
    return SampleTarget.from_file(spec, scene=scene)

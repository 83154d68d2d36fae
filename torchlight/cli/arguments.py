"""What the commands share: reading a mesh or a built-in scene, its lights, albedos, mid-air planes,
luminaires, and the argument types."""
from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np
import torch

from torchlight.errors import TorchlightError
from torchlight.units import LENGTH_UNITS

DEFAULT_ALBEDO = "0.7"  # converts painted colours when no --albedo is given
ALL_BOUNCES = 8  # "interreflections": simulate's default, converged to its tolerance well before
TARGET_HELP = ("a paint spec (.json, or builtin:NAME), vertex:NAME (PLY property, NaN = unpainted), vertex:rgb "
               "(colours, alpha 0 = unpainted), or samples .csv/.npz (E, optional E_min, E_max, weight; empty = unpainted)")




def positive(kind):
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
        if not np.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
        return value
    return parse


def port(text: str) -> int:
    if not text.isdigit() or not 0 < int(text) < 65536:
        raise argparse.ArgumentTypeError(f"expected a port number 1-65535, got {text!r}")
    return int(text)


def device_argument(name: str) -> torch.device:
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise TorchlightError(f"--device {name}: this torch has no CUDA device available")
    return torch.device(name)


def show_bars(args) -> bool:
    """Progress bars: on a terminal unless --quiet; never into a log or a pipe."""
    return not args.quiet and sys.stderr.isatty()


def mesh_source(mesh_arg: str):
    """``(mesh path or MeshData, built-in lights or None)`` for the CLI's MESH (a file or builtin:NAME)."""
    if mesh_arg.startswith("builtin:"):
        from torchlight.examples import scenes  # noqa: PLC0415  (not imported for a file)

        builtin = scenes.get(mesh_arg[len("builtin:"):])
        return builtin.data, builtin.lights
    return mesh_arg, None


def load_scene(mesh_arg: str, args, device):
    """The :class:`Scene` of the CLI's MESH with ``args``' ``--texel --up --unit --normals``; warns where
    faces were turned or the scene's size suggests another unit."""
    from torchlight.scene import Scene

    scene = Scene.from_mesh(mesh_source(mesh_arg)[0], texel=args.texel, up=args.up, unit=args.unit,
                            normals=args.normals, device=device)
    turned = int(scene.orientation.turned.sum())
    if turned and args.normals == "auto":
        print(f"torchlight: warning: {mesh_arg}: {turned} of {len(scene.mesh.faces)} faces faced away from the room and "
              "were turned to face it (--normals keep: as given)", file=sys.stderr)
    if scene.scale_hint:
        print(f"torchlight: warning: {mesh_arg}: {scene.scale_hint}", file=sys.stderr)
    return scene


def mesh_arguments(cmd) -> None:
    """``--texel``, ``--up``, ``--unit`` and ``--normals``, for every command that reads a mesh."""
    from torchlight.scene.orient import NORMAL_MODES

    cmd.add_argument("--texel", type=positive(float), default=0.1, help="atlas texel size, m (0.1)")
    cmd.add_argument("--up", choices=["x", "y", "z"], default="z", help="world up axis (z)")
    cmd.add_argument("--unit", choices=list(LENGTH_UNITS), default="m",
                     help="unit of the mesh's coordinates, and of the points of samples files and --at grids; files "
                          "written beside the mesh (irradiance.ply, samples.csv, painted.ply) use it too, lights.json "
                          "is in metres (m)")
    cmd.add_argument("--normals", choices=list(NORMAL_MODES), default="auto",
                     help="which way faces face: auto turns faces towards the room where that can be told (a mesh "
                          "written as a solid faces out), keep takes them as given, flip reverses them all (auto)")


def run_arguments(cmd, bars: bool = True) -> None:
    """``--device`` and ``--quiet``, for every command that computes (``bars``: it shows progress bars)."""
    cmd.add_argument("--device", default="cpu", help="cpu or cuda")
    cmd.add_argument("--quiet", action="store_true",
                     help="no progress bars" if bars else "no progress bars (accepted as by every command; this one has none)")


def load_scene_and_lights(mesh_arg: str, lights_arg: str | None, args, *, device, light_size,
                          luminaire: str | None = None):
    """``(Scene, Lights)`` from the CLI's MESH, --lights and --luminaire arguments (and ``args``' scene
    options, see :func:`load_scene`)."""
    from torchlight.forward.lights import DEFAULT_SIZE, Lights

    source, builtin_lights = mesh_source(mesh_arg)
    if lights_arg is None and builtin_lights is None:
        raise TorchlightError("--lights LIGHTS.json is required (only builtin: scenes come with lights)")
    scene = load_scene(mesh_arg, args, device)
    chosen = luminaire_argument(luminaire)  # every light becomes that luminaire, aimed along its normal
    if lights_arg:
        lights = Lights.from_json(lights_arg, default_size=light_size or DEFAULT_SIZE, luminaire=chosen)
    else:
        lights = builtin_lights if chosen is None else dataclasses.replace(builtin_lights, luminaire=chosen)
    if light_size is not None:
        lights = lights.with_size(light_size)
    warn_outside(scene, lights, lights_arg or mesh_arg)
    return scene, lights


def warn_outside(scene, lights, where: str, margin: float = 0.01) -> None:
    """One warning line per light more than ``margin`` m outside the scene's bounding box (a light in the
    wrong units or axes lights nothing there, silently)."""
    low, high = (torch.as_tensor(b, dtype=torch.float64) for b in scene.bounds)
    low, high = low - margin, high + margin
    position = lights.position.detach().double().cpu()
    outside = ((position < low) | (position > high)).any(1)
    for k in torch.nonzero(outside)[:, 0].tolist():
        p = position[k].tolist()
        print(f"torchlight: warning: {where}: lights[{k}] at ({p[0]:.3g}, {p[1]:.3g}, {p[2]:.3g}) m is outside the "
              f"scene's bounds ({', '.join(f'{a:.3g}' for a in (low + margin).tolist())}) to "
              f"({', '.join(f'{b:.3g}' for b in (high - margin).tolist())}) m", file=sys.stderr)


def albedo_argument(text: str, scene):
    """``--albedo``: a reflectance in [0, 1), or ``face:NAME``, a per-face float property of the PLY."""
    from torchlight.forward.radiosity import check_albedo

    if text.startswith("face:"):
        name = text[len("face:"):]
        props = scene.mesh.face_properties
        if name not in props:
            have = ", ".join(sorted(props)) or "none"
            raise TorchlightError(f"{scene.mesh.source}: no face property {name!r} (face properties: {have})")
        values = check_albedo(props[name], len(scene.mesh.input_faces), where=f"{scene.mesh.source}: face property {name!r}")
        return values[scene.mesh.face_index]
    try:
        value = float(text)
    except ValueError:
        raise TorchlightError(f"--albedo {text!r}: expected a reflectance in [0, 1) or face:NAME") from None
    return check_albedo(value, len(scene.mesh.faces), where="--albedo")


def surface_albedo(args, scene, classes: bool = False) -> tuple[object, list[str]]:
    """The surfaces' reflectance for a command: ``--albedo`` where given; else the mesh file's
    reflectances (an OBJ's materials, a glTF's base colours, a PLY's ``reflectance``) with the class
    defaults where it gives none and ``--reflectance`` over them, when either is there (always with
    ``classes``: the finished room's surfaces); else :data:`DEFAULT_ALBEDO`. Returns it (a number, or ``[F]`` per face) and lines saying where from."""
    from torchlight.scene.reflectance import has_reflectances, reflectance_overrides, scene_reflectance

    overrides = reflectance_overrides(getattr(args, "reflectance", None))
    if args.albedo is not None:
        if overrides:
            raise TorchlightError("--reflectance and --albedo both set the surfaces' reflectance; give one")
        return albedo_argument(args.albedo, scene), []
    if classes or overrides or has_reflectances(scene):
        return scene_reflectance(scene, overrides)  # (each in [0, 1), as scene_reflectance checks)
    return albedo_argument(DEFAULT_ALBEDO, scene), []


def add_midair(scene, specs) -> None:
    """``--midair Z`` (one plane) or ``--midair Z0:Z1:STEP`` (a stack), each repeatable."""
    for spec in specs or []:
        parts = spec.split(":")
        try:
            values = [float(x) for x in parts]
        except ValueError:
            raise TorchlightError(f"--midair {spec!r}: expected a height Z or a stack Z0:Z1:STEP, in metres") from None
        if len(values) == 1:
            scene.add_midair_plane(values[0])
        elif len(values) == 3:
            scene.add_midair_stack(*values)
        else:
            raise TorchlightError(f"--midair {spec!r}: expected a height Z or a stack Z0:Z1:STEP, in metres")


def luminaire_argument(path: str | None):
    """The :class:`Luminaire` of a ``--luminaire`` file, or None (a Lambertian square)."""
    if path is None:
        return None
    from torchlight.forward.luminaire import Luminaire

    return Luminaire.from_file(path)

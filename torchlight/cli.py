"""The ``torchlight`` command.

    torchlight simulate MESH --lights LIGHTS.json --out DIR [--at POINTS.csv] [--albedo R] [--light-size M]
    torchlight target MESH --target TARGET --out DIR   a target looked up on the atlas (samples.csv, target.png)
    torchlight scene NAME --out DIR          write a built-in scene (PLY + lights.json)
    torchlight scenes                        list the built-in scenes

``MESH`` may be ``builtin:NAME`` (``room``, ``office``, ``teaser``, ``floor``); its known lights are then
used unless ``--lights`` is given. Bad input prints one line ``torchlight: error: ...`` and exits 2.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import sys
import tempfile
import time

import numpy as np
import torch

from torchlight.errors import TorchlightError


@contextlib.contextmanager
def output_dir(path: str):
    """Yields a private folder whose files are moved into ``path`` only if the block succeeds, so a
    failed run never leaves files that look complete."""
    created = not os.path.isdir(path)
    os.makedirs(path, exist_ok=True)
    staging = tempfile.mkdtemp(prefix=".partial-", dir=path)
    ok = False
    try:
        yield staging
        for name in sorted(os.listdir(staging)):
            os.replace(os.path.join(staging, name), os.path.join(path, name))
        ok = True
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if created and not ok and not os.listdir(path):
            os.rmdir(path)


def _positive(kind):
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
        if not np.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
        return value
    return parse


def _albedo(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a reflectance in [0, 1), got {text!r}") from None
    if not 0 <= value < 1:
        raise argparse.ArgumentTypeError(f"expected a reflectance in [0, 1), got {text!r}")
    return value


def _device(name: str) -> torch.device:
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise TorchlightError(f"--device {name}: this torch has no CUDA device available")
    return torch.device(name)


def load_scene_and_lights(mesh_arg: str, lights_arg: str | None, *, texel: float, up: str, device, light_size):
    """``(Scene, Lights, mesh source)`` from the CLI's MESH and --lights arguments."""
    from torchlight import scenes
    from torchlight.lights import DEFAULT_SIZE, Lights
    from torchlight.scene import Scene

    builtin_lights = None
    if mesh_arg.startswith("builtin:"):
        builtin = scenes.get(mesh_arg[len("builtin:"):])
        source, builtin_lights = builtin.mesh, builtin.lights
    else:
        source = mesh_arg
    if lights_arg is None and builtin_lights is None:
        raise TorchlightError("--lights LIGHTS.json is required (only builtin: scenes come with lights)")
    scene = Scene.from_mesh(source, texel=texel, up=up, device=device)
    lights = Lights.from_json(lights_arg, default_size=light_size or DEFAULT_SIZE) if lights_arg else builtin_lights
    if light_size is not None:
        lights = lights.with_size(light_size)
    return scene, lights


def cmd_simulate(args) -> None:
    from torchlight.direct import irradiance, texel_irradiance, vertex_irradiance
    from torchlight.mesh import write_ply
    from torchlight.render import render_scene
    from torchlight.targets import read_points_csv, write_samples_csv

    times = {}
    t0 = time.perf_counter()
    device = _device(args.device)
    scene, lights = load_scene_and_lights(args.mesh, args.lights, texel=args.texel, up=args.up, device=device,
                                          light_size=args.light_size)
    at = read_points_csv(args.at, require_irradiance=False) if args.at else None
    times["load"] = time.perf_counter() - t0

    t = time.perf_counter()
    kw = dict(samples_per_side=args.samples_per_side, progress=not args.quiet)
    E_texel = texel_irradiance(scene, lights, **kw)
    times["texels"] = time.perf_counter() - t
    t = time.perf_counter()
    E_vertex = vertex_irradiance(scene, lights, **kw).numpy()
    times["vertices"] = time.perf_counter() - t
    if at is not None:
        t = time.perf_counter()
        E_at = irradiance(torch.from_numpy(at["points"]).float().to(device),
                          torch.from_numpy(at["normals"]).float().to(device), lights.to(device), scene=scene, **kw)
        times["points"] = time.perf_counter() - t

    t = time.perf_counter()
    with output_dir(args.out) as tmp:
        mesh = scene.mesh
        write_ply(os.path.join(tmp, "irradiance.ply"), mesh.vertices, mesh.input_faces,
                  {"irradiance": E_vertex, "radiosity": args.albedo * E_vertex})
        if at is not None:
            write_samples_csv(os.path.join(tmp, "samples.csv"), at["points"], at["normals"], E_at.cpu().numpy())
        else:
            rc, centre, normal = scene.texel_points()
            write_samples_csv(os.path.join(tmp, "samples.csv"), centre.cpu().numpy(), normal.cpu().numpy(),
                              E_texel[rc[:, 0], rc[:, 1]].cpu().numpy())
        render_scene(scene, E_texel, os.path.join(tmp, "render.png"), lights=lights,
                     title=f"direct irradiance, {len(lights)} lights")
    times["write"] = time.perf_counter() - t

    covered = E_texel[scene.atlas.mask]
    print(f"scene: {scene}")
    print(f"lights: {len(lights)}, total power {float(lights.power.sum()):.4g} W")
    print(f"irradiance on surfaces: mean {float(covered.mean()):.4g}, max {float(covered.max()):.4g} W/m2"
          + (f"; at {len(E_at)} points: mean {float(E_at.mean()):.4g} W/m2" if at is not None else ""))
    print("time: " + ", ".join(f"{k} {v:.2f} s" for k, v in times.items())
          + f", total {time.perf_counter() - t0:.2f} s")
    print(f"wrote {os.path.join(args.out, 'irradiance.ply')}, samples.csv, render.png")


def cmd_target(args) -> None:
    from torchlight import scenes
    from torchlight.render import render_scene
    from torchlight.scene import Scene
    from torchlight.targets import load_target, write_samples_csv

    device = _device(args.device)
    source = scenes.get(args.mesh[len("builtin:"):]).mesh if args.mesh.startswith("builtin:") else args.mesh
    scene = Scene.from_mesh(source, texel=args.texel, up=args.up, device=device)
    target = load_target(args.target, scene, albedo=args.albedo)
    values = target.at_texels(scene)
    rc, centre, normal = scene.texel_points()
    with output_dir(args.out) as tmp:
        write_samples_csv(os.path.join(tmp, "samples.csv"), centre.cpu().numpy(), normal.cpu().numpy(),
                          values[rc[:, 0], rc[:, 1]].cpu().numpy())
        render_scene(scene, values, os.path.join(tmp, "target.png"), title=f"target {args.target}")
    covered = values[scene.atlas.mask]
    print(f"scene: {scene}")
    print(f"target {args.target}: mean {float(covered.mean()):.4g}, max {float(covered.max()):.4g} W/m2 "
          f"over {int(scene.atlas.mask.sum())} texels")
    print(f"wrote {os.path.join(args.out, 'samples.csv')}, target.png")


def cmd_scene(args) -> None:
    from torchlight import scenes

    builtin = scenes.get(args.name)
    with output_dir(args.out) as tmp:
        builtin.mesh.export(os.path.join(tmp, f"{builtin.name}.ply"))
        builtin.lights.to_json(os.path.join(tmp, "lights.json"))
    print(f"{builtin.name}: {builtin.description}; wrote {args.out}/{builtin.name}.ply and lights.json")


def cmd_scenes(args) -> None:
    from torchlight import scenes

    for name, make in scenes.BUILTINS.items():
        print(f"{name:8s} {(make.__doc__ or '').strip().splitlines()[0]}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="torchlight", description="Inverse lighting by voting, and forward simulation.")
    sub = parser.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="direct illumination of a mesh by lights: irradiance.ply, samples.csv, render.png")
    sim.add_argument("mesh", help="mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or builtin:NAME")
    sim.add_argument("--lights", help="lights.json (optional for builtin: scenes)")
    sim.add_argument("--out", required=True, help="output folder")
    sim.add_argument("--at", help="CSV of points x,y,z,nx,ny,nz: samples.csv then holds E at these, in order")
    sim.add_argument("--albedo", type=_albedo, default=0.7, help="surface reflectance for radiosity = albedo·E (0.7)")
    sim.add_argument("--light-size", type=_positive(float), help="edge of every light square, m (default: lights.json, else 0.2)")
    sim.add_argument("--texel", type=_positive(float), default=0.1, help="atlas texel size, m (0.1)")
    sim.add_argument("--samples-per-side", type=_positive(int), default=3, help="quadrature nodes per light edge (3)")
    sim.add_argument("--up", choices=["x", "y", "z"], default="z", help="world up axis (z)")
    sim.add_argument("--device", default="cpu", help="cpu or cuda")
    sim.add_argument("--quiet", action="store_true", help="no progress bars")
    sim.set_defaults(func=cmd_simulate)

    tgt = sub.add_parser("target", help="look a target up on the atlas: samples.csv and target.png")
    tgt.add_argument("mesh", help="mesh file or builtin:NAME")
    tgt.add_argument("--target", required=True, help="vertex:NAME (PLY property), vertex:rgb (colours), or samples .csv/.npz")
    tgt.add_argument("--out", required=True, help="output folder")
    tgt.add_argument("--albedo", type=_albedo, default=0.7, help="reflectance converting painted colours to irradiance (0.7)")
    tgt.add_argument("--texel", type=_positive(float), default=0.1, help="atlas texel size, m (0.1)")
    tgt.add_argument("--up", choices=["x", "y", "z"], default="z")
    tgt.add_argument("--device", default="cpu")
    tgt.set_defaults(func=cmd_target)

    scn = sub.add_parser("scene", help="write a built-in scene as PLY + lights.json")
    scn.add_argument("name", help="room, office, teaser or floor")
    scn.add_argument("--out", required=True)
    scn.set_defaults(func=cmd_scene)

    lst = sub.add_parser("scenes", help="list the built-in scenes")
    lst.set_defaults(func=cmd_scenes)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except TorchlightError as error:
        print(f"torchlight: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

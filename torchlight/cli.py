"""The ``torchlight`` command.

    torchlight demo [--out DIR]              built-in office: simulate, locate, compare (the main job)
    torchlight locate MESH --target TARGET --out DIR [--power W] [--texel M] [--density N] [--threshold T]
                      [--passes N] [--midair Z|Z0:Z1:STEP] [--seed S] [--device cpu|cuda] [--bounces N --albedo R|face:NAME]
                      [--same-power]
    torchlight simulate MESH --lights LIGHTS.json --out DIR [--at POINTS.csv] [--albedo R] [--light-size M] [--bounces N]
    torchlight target MESH --target TARGET --out DIR   a target looked up on the atlas (samples.csv, target.png)
    torchlight scene NAME --out DIR          write a built-in scene (PLY + lights.json)
    torchlight scenes                        list the built-in scenes

``MESH`` may be ``builtin:NAME`` (``room``, ``office``, ``teaser``, ``floor``); its known lights are then
used unless ``--lights`` is given. Bad input prints one line ``torchlight: error: ...`` and exits 2.
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import shutil
import sys
import tempfile
import time

import numpy as np
import torch

from torchlight.errors import TorchlightError

# = torchlight.inverse.locate.CONTOUR_MODES, spelled out so that building the parser imports no kornia.
CONTOUR_MODES = ("exact", "ellipse", "ellipse-fit")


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


def _device(name: str) -> torch.device:
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise TorchlightError(f"--device {name}: this torch has no CUDA device available")
    return torch.device(name)


def mesh_source(mesh_arg: str):
    """``(mesh path or trimesh, built-in lights or None)`` for the CLI's MESH (a file or builtin:NAME)."""
    from torchlight.scene import scenes

    if mesh_arg.startswith("builtin:"):
        builtin = scenes.get(mesh_arg[len("builtin:"):])
        return builtin.mesh, builtin.lights
    return mesh_arg, None


def load_scene_and_lights(mesh_arg: str, lights_arg: str | None, *, texel: float, up: str, device, light_size):
    """``(Scene, Lights)`` from the CLI's MESH and --lights arguments."""
    from torchlight.forward.lights import DEFAULT_SIZE, Lights
    from torchlight.scene import Scene

    source, builtin_lights = mesh_source(mesh_arg)
    if lights_arg is None and builtin_lights is None:
        raise TorchlightError("--lights LIGHTS.json is required (only builtin: scenes come with lights)")
    scene = Scene.from_mesh(source, texel=texel, up=up, device=device)
    lights = Lights.from_json(lights_arg, default_size=light_size or DEFAULT_SIZE) if lights_arg else builtin_lights
    if light_size is not None:
        lights = lights.with_size(light_size)
    return scene, lights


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


def cmd_simulate(args) -> None:
    from torchlight.scene.mesh import write_ply
    from torchlight.forward.radiosity import simulate
    from torchlight.io.render import render_scene
    from torchlight.intent.targets import read_points_csv, write_samples_csv

    times = {}
    t0 = time.perf_counter()
    device = _device(args.device)
    scene, lights = load_scene_and_lights(args.mesh, args.lights, texel=args.texel, up=args.up, device=device,
                                          light_size=args.light_size)
    albedo = albedo_argument(args.albedo, scene)
    at = read_points_csv(args.at, require_irradiance=False) if args.at else None
    times["load"] = time.perf_counter() - t0

    t = time.perf_counter()
    sim = simulate(scene, lights, bounces=args.bounces, albedo=albedo, patch_texels=args.patch_texels,
                   rays_per_patch=args.rays_per_patch, samples_per_side=args.samples_per_side, progress=not args.quiet)
    times["texels"] = time.perf_counter() - t
    t = time.perf_counter()
    E_vertex = sim.at_vertices().numpy()
    times["vertices"] = time.perf_counter() - t
    if at is not None:
        t = time.perf_counter()
        E_at = sim.at(torch.from_numpy(at["points"]).float().to(device), torch.from_numpy(at["normals"]).float().to(device))
        times["points"] = time.perf_counter() - t

    t = time.perf_counter()
    E_texel = sim.irradiance
    with output_dir(args.out) as tmp:
        mesh = scene.mesh
        face_rho = np.broadcast_to(np.asarray(albedo, dtype=np.float64), (len(mesh.faces),))
        area = mesh.face_areas
        rho_v = np.zeros(len(mesh.vertices))
        weight = np.zeros(len(mesh.vertices))
        for k in range(3):
            np.add.at(rho_v, mesh.faces[:, k], face_rho * area)
            np.add.at(weight, mesh.faces[:, k], area)
        rho_v = np.where(weight > 0, rho_v / np.maximum(weight, 1e-30), 0.0)
        write_ply(os.path.join(tmp, "irradiance.ply"), mesh.vertices, mesh.input_faces,
                  {"irradiance": E_vertex, "radiosity": rho_v * E_vertex})
        if at is not None:
            write_samples_csv(os.path.join(tmp, "samples.csv"), at["points"], at["normals"], E_at.cpu().numpy())
        else:
            rc, centre, normal = scene.texel_points()
            write_samples_csv(os.path.join(tmp, "samples.csv"), centre.cpu().numpy(), normal.cpu().numpy(),
                              E_texel[rc[:, 0], rc[:, 1]].cpu().numpy())
        kind = "direct irradiance" if sim.bounces == 0 else f"irradiance, {sim.bounces} bounces"
        render_scene(scene, E_texel, os.path.join(tmp, "render.png"), lights=lights, title=f"{kind}, {len(lights)} lights")
    times["write"] = time.perf_counter() - t

    covered = E_texel[scene.atlas.mask]
    print(f"scene: {scene}")
    print(f"lights: {len(lights)}, total power {float(lights.power.sum()):.4g} W")
    print(f"irradiance on surfaces: mean {float(covered.mean()):.4g}, max {float(covered.max()):.4g} W/m2"
          + (f"; at {len(E_at)} points: mean {float(E_at.mean()):.4g} W/m2" if at is not None else ""))
    e = sim.energy
    print(f"energy: emitted {e['emitted']:.4g} W, absorbed {e['absorbed']:.4g} W, escaped {e['escaped']:.4g} W, "
          f"remaining {e['remaining']:.4g} W ({sim.bounces} bounces, last one added {100 * sim.residual:.3g} % of emitted)")
    print("time: " + ", ".join(f"{k} {v:.2f} s" for k, v in times.items())
          + f", total {time.perf_counter() - t0:.2f} s")
    print(f"wrote {os.path.join(args.out, 'irradiance.ply')}, samples.csv, render.png")


def cmd_target(args) -> None:
    from torchlight.io.render import render_scene
    from torchlight.scene import Scene
    from torchlight.intent.targets import load_target, write_samples_csv

    device = _device(args.device)
    scene = Scene.from_mesh(mesh_source(args.mesh)[0], texel=args.texel, up=args.up, device=device)
    target = load_target(args.target, scene, albedo=albedo_argument(args.albedo, scene))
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


def _locate_options(args) -> dict:
    return dict(density=args.density, threshold=args.threshold, passes=args.passes, seed=args.seed,
                light_size=args.light_size, refine=not args.no_refine, contour=args.contour,
                fit_power=not args.same_power)


def _print_lights(lights, truth=None) -> None:
    """One line per light; with ``truth``, each found light's nearest true light and the distance."""
    for k in range(len(lights)):
        p, n = lights.position[k].tolist(), lights.normal[k].tolist()
        line = (f"  light {k}: position ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, normal ({n[0]:.2f}, {n[1]:.2f}, "
                f"{n[2]:.2f}), {float(lights.power[k]):.4g} W, plane {int(lights.plane[k])}"
                f"{' (mid-air)' if bool(lights.midair[k]) else ''}, {float(lights.votes[k]):.0f} votes")
        if truth is not None and len(truth):
            d = (truth.position - lights.position[k]).norm(dim=1)
            line += f"; nearest true light {int(d.argmin())} at {100 * float(d.min()):.1f} cm"
        print(line)


def _print_result(result) -> None:
    stats, t = result.stats, result.timings
    print(f"vote points: {stats['vote_points']} ({stats['voting_points']} lit), pairs {stats['pairs']}, "
          f"candidates {stats['candidates']}, rays {stats['rays']}, passes {stats['passes']}")
    stages = ["sampling", "target lookup", "culling + contour raster", "visibility", "accumulation", "extraction", "refinement"]
    print("time: " + ", ".join(f"{k} {t[k]:.2f} s" for k in stages if k in t) + f"; total {t['total']:.2f} s")
    print(f"forward error at the vote points: {100 * result.forward_error:.2f} % relative RMSE")


def _write_locate_outputs(folder: str, scene, result, outer=None) -> None:
    from torchlight.io.render import render_votes

    result.lights.to_json(os.path.join(folder, "lights.json"))
    render_votes(scene, result.votes, os.path.join(folder, "votes.png"), lights=result.lights,
                 title=f"votes (first pass), {len(result.lights)} lights found")
    summary = {"params": dataclasses.asdict(result.params), "timings": result.timings,
               "stats": result.stats, "passes": result.passes, "forward_error": result.forward_error,
               "power_choice": outer.power_choice if outer is not None else result.power_choice}
    if outer is not None:
        summary["outer_passes"] = outer.passes
    with open(os.path.join(folder, "locate.json"), "w", encoding="utf-8") as f:
        json.dump(summary, f, indent=2)


def cmd_locate(args) -> None:
    from torchlight.inverse.locate import locate
    from torchlight.scene import Scene
    from torchlight.intent.targets import load_target

    device = _device(args.device)
    scene = Scene.from_mesh(mesh_source(args.mesh)[0], texel=args.texel, up=args.up, device=device)
    if args.bounces < 0:
        raise TorchlightError(f"--bounces must be >= 0, got {args.bounces}")
    add_midair(scene, args.midair)
    albedo = albedo_argument(args.albedo, scene)
    target = load_target(args.target, scene, albedo=albedo)
    outer = None
    if args.bounces > 0:  # the target carries interreflected light: alternate inverse and forward passes
        from torchlight.inverse.interreflect import locate_interreflected

        outer = locate_interreflected(scene, target, args.power, albedo=albedo, bounces=args.bounces,
                                      progress=not args.quiet, **_locate_options(args))
        result, choice = outer.result, outer.power_choice
    else:
        result = locate(scene, target, args.power, progress=not args.quiet, **_locate_options(args))
        choice = result.power_choice
    with output_dir(args.out) as tmp:
        _write_locate_outputs(tmp, scene, result, outer)
    print(f"scene: {scene}")
    if choice is not None:
        print(f"standard power: {choice['power']:.4g} W, chosen (no --power): the target's surfaces receive "
              f"{choice['received_flux']:.4g} W; forward error at each power tried:")
        for run in choice["sweep"]:
            print(f"  {run['power']:.4g} W: {run['lights']} light(s), {100 * run['forward_error']:.2f} %")
    power = result.params.power
    how = "each fitted to its own power" if result.params.fit_power else "all at the standard power"
    print(f"found {len(result.lights)} light(s), standard power {power:.4g} W, {how}:")
    _print_lights(result.lights)
    _print_result(result)
    if outer is not None:
        for p in outer.passes:
            before = "-" if p["error_before"] is None else f"{100 * p['error_before']:.2f} %"
            print(f"outer pass {p['pass']}: {p['lights']} lights, forward error with interreflections "
                  f"{before} before, {100 * p['error_after']:.2f} % after")
    print(f"wrote {os.path.join(args.out, 'lights.json')}, votes.png, locate.json")


def cmd_diagnose(args) -> None:
    from torchlight.inverse.diagnose import diagnose, render_diagnosis
    from torchlight.scene import Scene
    from torchlight.intent.targets import load_target

    device = _device(args.device)
    scene = Scene.from_mesh(mesh_source(args.mesh)[0], texel=args.texel, up=args.up, device=device)
    add_midair(scene, args.midair)
    target = load_target(args.target, scene, albedo=albedo_argument(args.albedo, scene))
    result = diagnose(scene, target, args.power, density=args.density, seed=args.seed, threshold=args.threshold,
                      contour=args.contour, progress=not args.quiet)
    with output_dir(args.out) as tmp:
        render_diagnosis(scene, result, os.path.join(tmp, "diagnosis.png"))
        with open(os.path.join(tmp, "diagnosis.json"), "w", encoding="utf-8") as f:
            json.dump(result.as_dict(), f, indent=2)
    print(f"scene: {scene}")
    print(result.summary())
    print(f"lit vote points without any ellipse: {100 * result.unreached:.1f} %")
    shown = [c for c in result.clusters if c.verdict != "noise"]
    print(f"{len(result.clusters)} clusters, {len(result.clusters) - len(shown)} of them noise (no fitted power); the others:")
    for k, c in enumerate(shown):
        p = c.position
        print(f"  ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) m, plane {c.plane}: {c.verdict}; fitted power x{c.scale:.2f}, "
              f"{100 * c.unreached:.0f} % of its brightest points without an ellipse, contrast {c.contrast:.1f}")
    print(f"wrote {os.path.join(args.out, 'diagnosis.png')}, diagnosis.json")


def cmd_demo(args) -> None:
    from PIL import Image

    from torchlight.scene import scenes
    from torchlight.forward.direct import texel_irradiance
    from torchlight.inverse.locate import locate
    from torchlight.io.render import render_scene
    from torchlight.scene import Scene
    from torchlight.intent.targets import SimulatedTarget

    built = scenes.get(args.scene)
    scene = Scene.from_mesh(built.mesh, device=_device(args.device))
    truth = built.lights
    print(f"demo: {built.description}")
    target = SimulatedTarget(scene, truth)
    result = locate(scene, target, float(truth.power[0]), progress=not args.quiet, **_locate_options(args))
    found = result.lights
    print(f"found {len(found)} of {len(truth)} lights ({float(truth.power[0]):g} W each):")
    _print_lights(found, truth)
    _print_result(result)
    with output_dir(args.out) as tmp:
        E_target = target.at_texels(scene)
        E_found = texel_irradiance(scene, found)
        vmax = float(E_target[scene.atlas.mask].quantile(0.995))
        rel = float((E_found - E_target)[scene.atlas.mask].norm() / E_target[scene.atlas.mask].norm())
        panels = [
            render_scene(scene, None, None, lights=truth, title="(a) scene and true lights"),
            render_scene(scene, E_target, None, title="(b) target irradiance", vmax=vmax),
            render_scene(scene, None, None, markers=[(found, (230, 40, 40))], title="(c) found lights (red)"),
            render_scene(scene, E_found, None, markers=[(found, (230, 40, 40))], vmax=vmax,
                         title=f"(d) found lights simulated: {100 * rel:.2f} % RMSE"),
        ]
        names = ["scene.png", "target.png", "found.png", "simulated.png"]
        for panel, name in zip(panels, names):
            panel.save(os.path.join(tmp, name))
        cell_w, cell_h = max(p.width for p in panels), panels[0].height
        grid = Image.new("RGB", (2 * cell_w, 2 * cell_h), (31, 31, 31))  # the four columns of the paper's Fig. 6
        for k, panel in enumerate(panels):
            grid.paste(panel, ((k % 2) * cell_w, (k // 2) * cell_h))
        grid.resize((cell_w, cell_h), Image.LANCZOS).save(os.path.join(tmp, "demo.png"))
        _write_locate_outputs(tmp, scene, result)
    print(f"re-simulated found lights vs target at all texels: {100 * rel:.2f} % relative RMSE")
    print(f"wrote {args.out}/demo.png (target, votes, found lights, their simulation), votes.png, lights.json")


def cmd_scene(args) -> None:
    from torchlight.scene import scenes

    builtin = scenes.get(args.name)
    with output_dir(args.out) as tmp:
        builtin.mesh.export(os.path.join(tmp, f"{builtin.name}.ply"))
        builtin.lights.to_json(os.path.join(tmp, "lights.json"))
    print(f"{builtin.name}: {builtin.description}; wrote {args.out}/{builtin.name}.ply and lights.json")


def cmd_scenes(args) -> None:
    from torchlight.scene import scenes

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
    sim.add_argument("--albedo", default="0.7", help="surface reflectance in [0, 1), or face:NAME for a per-face PLY property (0.7)")
    sim.add_argument("--bounces", type=int, default=0, help="interreflected bounces (0 = direct light only)")
    sim.add_argument("--patch-texels", type=_positive(int), default=4, help="patch edge for the indirect part, texels (4)")
    sim.add_argument("--rays-per-patch", type=_positive(int), default=256, help="gather rays per patch (256)")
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
    tgt.add_argument("--albedo", default="0.7",
                     help="reflectance in (0, 1), or face:NAME, converting painted colours to irradiance (0.7)")
    tgt.add_argument("--texel", type=_positive(float), default=0.1, help="atlas texel size, m (0.1)")
    tgt.add_argument("--up", choices=["x", "y", "z"], default="z")
    tgt.add_argument("--device", default="cpu")
    tgt.set_defaults(func=cmd_target)

    scn = sub.add_parser("scene", help="write a built-in scene as PLY + lights.json")
    scn.add_argument("name", help="room, office, dining, teaser or floor")
    scn.add_argument("--out", required=True)
    scn.set_defaults(func=cmd_scene)

    def locate_arguments(cmd, with_power=True):
        if with_power:
            cmd.add_argument("--power", type=_positive(float), default=None,
                             help="standard light power, W (omitted: chosen by a sweep scored by forward error)")
        cmd.add_argument("--density", type=_positive(float), default=20.0, help="vote points per m² (20)")
        cmd.add_argument("--threshold", type=_positive(float), default=0.1,
                         help="peak threshold: a fraction (< 1) of the strongest first-pass peak, or votes (0.1)")
        cmd.add_argument("--passes", type=_positive(int), default=12,
                         help="most voting passes on the residual; 1 = the paper's single pass (12)")
        cmd.add_argument("--seed", type=int, default=0, help="seed of the vote points (0)")
        cmd.add_argument("--light-size", type=float, default=0.2, help="light square edge in the forward model, m (0.2)")
        cmd.add_argument("--contour", choices=list(CONTOUR_MODES), default="exact",
                         help="contour rasterization: exact iso-lines, or the paper's deformed ellipse from the vote "
                              "table (ellipse) or fitted per vote (ellipse-fit) (exact)")
        cmd.add_argument("--no-refine", action="store_true", help="skip the joint least-squares refinement")
        cmd.add_argument("--same-power", action="store_true",
                         help="all lights keep the standard power (default: each light's power is fitted)")
        cmd.add_argument("--device", default="cpu", help="cpu or cuda")
        cmd.add_argument("--quiet", action="store_true", help="no progress bars")

    loc = sub.add_parser("locate", help="find standard lights that produce a target: lights.json, votes.png")
    loc.add_argument("mesh", help="mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or builtin:NAME")
    loc.add_argument("--target", required=True, help="vertex:NAME (PLY property), vertex:rgb (colours), or samples .csv/.npz")
    loc.add_argument("--out", required=True, help="output folder")
    loc.add_argument("--texel", type=_positive(float), default=0.1, help="atlas texel size, m (0.1)")
    loc.add_argument("--midair", action="append", metavar="Z|Z0:Z1:STEP",
                     help="add a non-occluding horizontal plane at height Z (lights face down), or a stack of them "
                          "from Z0 to Z1 every STEP m (a light's height is where it is in focus); repeatable")
    loc.add_argument("--albedo", default="0.7",
                     help="surface reflectance in [0, 1), or face:NAME for a per-face PLY property: converts "
                          "painted colours, and drives --bounces (0.7)")
    loc.add_argument("--bounces", type=int, default=0,
                     help="the target includes this many interreflected bounces: take them out in a loop (0 = direct only)")
    loc.add_argument("--up", choices=["x", "y", "z"], default="z")
    locate_arguments(loc)
    loc.set_defaults(func=cmd_locate)

    dia = sub.add_parser("diagnose", help="is a standard power too small, too large or fine? the paper's reading of "
                                          "the vote pattern (Fig. 4): diagnosis.png, diagnosis.json")
    dia.add_argument("mesh", help="mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or builtin:NAME")
    dia.add_argument("--target", required=True, help="vertex:NAME (PLY property), vertex:rgb (colours), or samples .csv/.npz")
    dia.add_argument("--power", type=_positive(float), required=True, help="the standard light power to judge, W")
    dia.add_argument("--out", required=True, help="output folder")
    dia.add_argument("--texel", type=_positive(float), default=0.1, help="atlas texel size, m (0.1)")
    dia.add_argument("--midair", action="append", metavar="Z|Z0:Z1:STEP",
                     help="non-occluding horizontal plane(s), as for locate; repeatable")
    dia.add_argument("--albedo", default="0.7", help="reflectance or face:NAME, converts painted colours (0.7)")
    dia.add_argument("--density", type=_positive(float), default=20.0, help="vote points per m² (20)")
    dia.add_argument("--threshold", type=_positive(float), default=0.1, help="peak threshold, as for locate (0.1)")
    dia.add_argument("--seed", type=int, default=0, help="seed of the vote points (0)")
    dia.add_argument("--contour", choices=list(CONTOUR_MODES), default="exact", help="contour rasterization (exact)")
    dia.add_argument("--up", choices=["x", "y", "z"], default="z")
    dia.add_argument("--device", default="cpu", help="cpu or cuda")
    dia.add_argument("--quiet", action="store_true", help="no progress bars")
    dia.set_defaults(func=cmd_diagnose)

    demo = sub.add_parser("demo", help="built-in office: simulate known lights, locate them, compare")
    demo.add_argument("--out", default="demo", help="output folder (demo)")
    demo.add_argument("--scene", default="office", help="built-in scene (office)")
    locate_arguments(demo, with_power=False)
    demo.set_defaults(func=cmd_demo)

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
    except BrokenPipeError:  # output piped into `head` and the like: the outputs are written, stop quietly
        sys.stdout = open(os.devnull, "w")
    return 0


if __name__ == "__main__":
    sys.exit(main())

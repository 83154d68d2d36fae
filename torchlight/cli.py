"""The ``torchlight`` command.

    torchlight demo [--out DIR]              the office painted (paint, locate, report), then a round trip
    torchlight paint MESH --spec PAINT.json --out DIR   a paint spec on a mesh: samples.csv, painted.ply, target.png
    torchlight locate MESH --target TARGET --out DIR [--power LM] [--mount RULE ...] [--snap M] [--max-lights N]
                      [--texel M] [--density N] [--threshold T] [--passes N] [--midair Z|Z0:Z1:STEP] [--seed S]
                      [--device cpu|cuda] [--bounces N --albedo R|face:NAME] [--same-power]
                      [--luminaire FILE.ies|FILE.ldt]
    torchlight simulate MESH --lights LIGHTS.json --out DIR [--at POINTS.csv] [--albedo R] [--light-size M] [--bounces N]
                      [--luminaire FILE.ies|FILE.ldt]
    torchlight target MESH --target TARGET --out DIR   a target looked up on the atlas (samples.csv, target.png)
    torchlight export DIR [--gltf FILE.glb] [--radiance FILE.rad] [--mesh MESH]   a locate's lights for other tools
    torchlight scene NAME --out DIR          write a built-in scene (PLY + lights.json)
    torchlight scenes                        list the built-in scenes

``MESH`` may be ``builtin:NAME`` (``torchlight scenes`` lists them); its known lights are then used unless
``--lights`` is given. ``TARGET`` and ``--spec`` take a paint spec ``.json`` or ``builtin:NAME`` (one of
``torchlight.intent.examples.SPECS``). Bad input prints one line ``torchlight: error: ...`` and exits 2.

Units are photometric: illuminance in lx, a luminaire's flux (``--power``, ``power`` in lights.json) in
lm. The geometry is the same as for W/m² and W (``torchlight.units``): give watts and read W/m².
"""
from __future__ import annotations

import argparse
import atexit
import contextlib
import dataclasses
import io
import json
import math
import os
import re
import shutil
import sys
import tempfile
import threading
import time

import numpy as np
import torch

from torchlight.errors import TorchlightError
from torchlight.io.json_file import write_json
from torchlight.progress import one_bar
from torchlight.threads import fit_threads_to_load
from torchlight.units import DEFAULT_UNITS, LENGTH_UNITS, unit_names

DEFAULT_ALBEDO = "0.7"  # converts painted colours when no --albedo is given
ALL_BOUNCES = 8  # "interreflections": simulate's default, converged to its tolerance well before
# = torchlight.inverse.locate.CONTOUR_MODES, spelled out so that building the parser imports no kornia.
CONTOUR_MODES = ("exact", "ellipse", "ellipse-fit")
TARGET_HELP = ("a paint spec (.json, or builtin:NAME), vertex:NAME (PLY property, NaN = unpainted), vertex:rgb "
               "(colours, alpha 0 = unpainted), or samples .csv/.npz (E, optional E_min, E_max, weight; empty = unpainted)")


@contextlib.contextmanager
def output_dir(path: str, written: list[str] | None = None):
    """Yields a private folder whose files are moved into ``path`` only if the block succeeds, so a
    failed run never leaves files that look complete. Every file written, by its path in the folder,
    goes into ``written``, or is named by a line printed at the end of the block (:func:`wrote`)."""
    check_out(path)
    created = not os.path.isdir(path)
    try:
        os.makedirs(path, exist_ok=True)
        staging = tempfile.mkdtemp(prefix=".partial-", dir=path)
    except OSError as error:
        raise TorchlightError(f"--out {path}: the folder cannot be created or written ({error.strerror})") from None
    ok = False
    try:
        yield staging
        clash = _clash(staging, path)
        if clash is not None:  # found before anything moves: the run leaves the folder as it was
            written, there = clash
            kind = lambda entry: "a folder" if os.path.isdir(entry) else "a file"  # noqa: E731
            raise TorchlightError(f"--out {path}: {there} is {kind(there)}, where this run writes {kind(written)} "
                                  "of that name; move it or give another --out")
        files = _files_under(staging)
        _move_into(staging, path)
        ok = True
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if created and not ok and not os.listdir(path):
            os.rmdir(path)
    if written is None:
        print(wrote(path, files))
    else:
        written += files


def wrote(path: str, files: list[str], notes: dict[str, str] | None = None) -> str:
    """The line that names the ``files`` written into folder ``path`` (``notes``: a few words after a
    file's name)."""
    notes = notes or {}
    return f"wrote {path}: " + ", ".join(f"{name} ({notes[name]})" if name in notes else name for name in files)


def _files_under(folder: str) -> list[str]:
    """Every file under ``folder``, by its path in it: the folder's own first, then each subfolder's."""
    found = []
    for root, dirs, names in os.walk(folder):
        dirs.sort()
        rel = os.path.relpath(root, folder)
        found += [name if rel == "." else os.path.join(rel, name) for name in sorted(names)]
    return found


def _move_into(source: str, destination: str) -> None:
    """Moves the entries of folder ``source`` into ``destination``: files replace files of their name, a
    folder goes into one of its name entry by entry (a variant's folder from an earlier run)."""
    for name in sorted(os.listdir(source)):
        src, dst = os.path.join(source, name), os.path.join(destination, name)
        if os.path.isdir(src) and os.path.isdir(dst):
            _move_into(src, dst)
        else:
            os.replace(src, dst)


def _clash(source: str, destination: str) -> tuple[str, str] | None:
    """The first ``(entry of source, entry of destination)`` that :func:`_move_into` cannot move: a
    file where a folder of its name is, or a folder where a file is; None if all can move."""
    for name in sorted(os.listdir(source)):
        src, dst = os.path.join(source, name), os.path.join(destination, name)
        if os.path.isdir(src) and os.path.isdir(dst):
            clash = _clash(src, dst)
            if clash is not None:
                return clash
        elif os.path.lexists(dst) and (os.path.isdir(src) or (os.path.isdir(dst) and not os.path.islink(dst))):
            return src, dst
    return None


def check_out(path: str) -> None:
    """Refuses an output folder that cannot be one before any work: a file of that name, or a file (or
    an unwritable folder) where one of its parents would go."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise TorchlightError(f"--out {path}: a file of that name exists; give a folder")
    parent = os.path.dirname(os.path.abspath(path))
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise TorchlightError(f"--out {path}: {parent} is a file, so the folder cannot be created there")
    if not os.access(parent if not os.path.isdir(path) else path, os.W_OK | os.X_OK):
        raise TorchlightError(f"--out {path}: {parent if not os.path.isdir(path) else path} is not writable")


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


def _port(text: str) -> int:
    if not text.isdigit() or not 0 < int(text) < 65536:
        raise argparse.ArgumentTypeError(f"expected a port number 1-65535, got {text!r}")
    return int(text)


def _device(name: str) -> torch.device:
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise TorchlightError(f"--device {name}: this torch has no CUDA device available")
    return torch.device(name)


def mesh_source(mesh_arg: str):
    """``(mesh path or trimesh, built-in lights or None)`` for the CLI's MESH (a file or builtin:NAME)."""
    if mesh_arg.startswith("builtin:"):
        from torchlight.scene import scenes  # (builds with trimesh: not imported for a file)

        builtin = scenes.get(mesh_arg[len("builtin:"):])
        return builtin.mesh, builtin.lights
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
    """``--unit`` and ``--normals``, for every command that reads a mesh."""
    from torchlight.scene.orient import NORMAL_MODES

    cmd.add_argument("--unit", choices=list(LENGTH_UNITS), default="m",
                     help="unit of the mesh's coordinates, and of the points of samples files and --at grids; files "
                          "written beside the mesh (irradiance.ply, samples.csv, painted.ply) use it too, lights.json "
                          "is in metres (m)")
    cmd.add_argument("--normals", choices=list(NORMAL_MODES), default="auto",
                     help="which way faces face: auto turns faces towards the room where that can be told (a mesh "
                          "written as a solid faces out), keep takes them as given, flip reverses them all (auto)")


def load_scene_and_lights(mesh_arg: str, lights_arg: str | None, args, *, device, light_size,
                          luminaire: str | None = None):
    """``(Scene, Lights)`` from the CLI's MESH, --lights and --luminaire arguments (and ``args``' scene
    options, see :func:`load_scene`)."""
    from torchlight.forward.lights import DEFAULT_SIZE, Lights

    source, builtin_lights = mesh_source(mesh_arg)
    if lights_arg is None and builtin_lights is None:
        raise TorchlightError("--lights LIGHTS.json is required (only builtin: scenes come with lights)")
    scene = load_scene(mesh_arg, args, device)
    chosen = _luminaire(luminaire)  # every light becomes that luminaire, aimed along its normal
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
    from torchlight.scene.mesh import face_normals_and_areas, write_ply
    from torchlight.forward.radiosity import simulate
    from torchlight.io.render import render_scene
    from torchlight.intent.targets import points_in_scene_unit, read_points_csv, write_samples_csv
    from torchlight.scene.orient import share_on_backs
    from torchlight.units import metres_per

    times = {}
    t0 = time.perf_counter()
    device = _device(args.device)
    scene, lights = load_scene_and_lights(args.mesh, args.lights, args, device=device, light_size=args.light_size,
                                          luminaire=args.luminaire)
    albedo = albedo_argument(args.albedo, scene)
    at = read_points_csv(args.at, require_irradiance=False) if args.at else None
    if at is not None:
        at["points"] = points_in_scene_unit(at["points"], scene, args.at)
    times["load"] = time.perf_counter() - t0

    t = time.perf_counter()
    with one_bar(_bars(args), desc="simulate"):  # one bar for the whole simulation, none into a log
        sim = simulate(scene, lights, bounces=args.bounces, albedo=albedo, patch_texels=args.patch_texels,
                       rays_per_patch=args.rays_per_patch, samples_per_side=args.samples_per_side, progress=False)
    times["texels"] = time.perf_counter() - t
    t = time.perf_counter()
    # irradiance.ply: the mesh split to the texel size, so that a vertex target read from it holds the light
    # across every surface (the input's corners alone miss most of it).
    vertices, faces, parent = scene.subdivided()
    E_vertex = sim.at_vertices(vertices, faces, scene.face_plane[torch.from_numpy(parent)]).numpy()
    times["vertices"] = time.perf_counter() - t
    if at is not None:
        t = time.perf_counter()
        E_at = sim.at(torch.from_numpy(at["points"]).float().to(device), torch.from_numpy(at["normals"]).float().to(device))
        times["points"] = time.perf_counter() - t

    t = time.perf_counter()
    E_texel = sim.irradiance
    in_unit = 1.0 / metres_per(scene.mesh.unit)  # files beside the mesh are written in its unit
    written = []
    with output_dir(args.out, written) as tmp:
        face_rho = np.broadcast_to(np.asarray(albedo, dtype=np.float64), (len(scene.mesh.faces),))[parent]
        area = face_normals_and_areas(vertices, faces)[1]
        rho_v = np.zeros(len(vertices))
        weight = np.zeros(len(vertices))
        for k in range(3):
            np.add.at(rho_v, faces[:, k], face_rho * area)
            np.add.at(weight, faces[:, k], area)
        rho_v = np.where(weight > 0, rho_v / np.maximum(weight, 1e-30), 0.0)
        write_ply(os.path.join(tmp, "irradiance.ply"), vertices * in_unit, faces,
                  {"irradiance": E_vertex, "radiosity": rho_v * E_vertex})
        if at is not None:
            write_samples_csv(os.path.join(tmp, "samples.csv"), at["points"] * in_unit, at["normals"], E_at.cpu().numpy())
        else:
            rc, centre, normal = scene.texel_points()
            write_samples_csv(os.path.join(tmp, "samples.csv"), centre.cpu().numpy() * in_unit, normal.cpu().numpy(),
                              E_texel[rc[:, 0], rc[:, 1]].cpu().numpy())
        kind = "direct illuminance" if sim.bounces == 0 else f"illuminance, {sim.bounces} bounces"
        render_scene(scene, E_texel, os.path.join(tmp, "render.png"), lights=lights, title=f"{kind}, {len(lights)} lights")
    times["write"] = time.perf_counter() - t

    backs = share_on_backs(scene, lights)
    if backs > 0.5:  # a black result must not pass without a word
        print(f"torchlight: warning: {args.mesh}: {100 * backs:.0f} % of the light reaches the backs of surfaces, which "
              "stay dark: the faces seem to face away from the room (--normals auto turns them, --normals flip "
              "reverses them all)", file=sys.stderr)
    covered = E_texel[scene.atlas.mask]
    print(f"scene: {scene}")
    print(f"lights: {len(lights)}, total flux {float(lights.power.sum()):.4g} lm")
    print(f"illuminance on surfaces: mean {float(covered.mean()):.4g}, max {float(covered.max()):.4g} lx"
          + (f"; at {len(E_at)} points: mean {float(E_at.mean()):.4g} lx" if at is not None else ""))
    e = sim.energy
    print(f"flux: emitted {e['emitted']:.4g} lm, absorbed {e['absorbed']:.4g} lm, escaped {e['escaped']:.4g} lm, "
          f"remaining {e['remaining']:.4g} lm ({sim.bounces} bounces, last one added {100 * sim.residual:.3g} % of emitted)")
    print("time: " + ", ".join(f"{k} {v:.2f} s" for k, v in times.items())
          + f", total {time.perf_counter() - t0:.2f} s")
    print(wrote(args.out, written, {"irradiance.ply": "vertex properties irradiance, radiosity"}))


def write_intent_samples(path: str, scene, intent, target=None) -> None:
    """The intent at the scene's covered texels as a samples file (unpainted: empty E), its positions in
    the unit of the scene's mesh; a paint spec's rule names go into its ``region`` column."""
    from torchlight.intent.targets import write_samples_csv
    from torchlight.units import metres_per

    _, centre, normal = scene.texel_points()
    centre = centre / metres_per(scene.mesh.unit)
    level = torch.where(intent.painted, intent.level, torch.full_like(intent.level, float("nan")))
    exact = bool(torch.isnan(intent.lower).all() and torch.isnan(intent.upper).all() and (intent.weight <= 1).all()
                 and ((intent.weight == 1) | ~intent.painted).all())
    region = None
    if target is not None and hasattr(target, "regions_at_texels"):
        names = target.region_names
        region = [names[k] if k >= 0 else "" for k in target.regions_at_texels().tolist()]
    write_samples_csv(path, centre.cpu().numpy(), normal.cpu().numpy(), level.cpu().numpy(), region=region,
                      **({} if exact else {"lower": intent.lower.cpu().numpy(), "upper": intent.upper.cpu().numpy(),
                                           "weight": intent.weight.cpu().numpy()}))


def painted_atlas(scene, intent) -> torch.Tensor:
    """``[H, W]`` the painted level of each covered texel (its bound where only bounds are painted), NaN
    where unpainted and outside the covered texels."""
    rc, _, _ = scene.texel_points()
    out = torch.full(scene.atlas.size, float("nan"), device=rc.device)
    out[rc[:, 0], rc[:, 1]] = torch.where(intent.painted, intent.reference, torch.full_like(intent.reference, float("nan"))).to(out)
    return out


def _print_painted(scene, intent, what: str) -> None:
    area = scene.atlas.coverage[scene.atlas.mask] * scene.atlas.texel ** 2
    painted = intent.painted.cpu()
    levels = intent.level[painted & ~torch.isnan(intent.level)]
    print(f"scene: {scene}")
    print(f"{what}: {float(area[painted].sum()):.4g} m2 painted of {float(area.sum()):.4g} m2"
          + (f"; levels {float(levels.min()):.4g} to {float(levels.max()):.4g}" if len(levels) else "")
          + f"; {int((~torch.isnan(intent.lower[painted])).sum())} texels with a minimum, "
            f"{int((~torch.isnan(intent.upper[painted])).sum())} with a maximum")


def paint_facings(scene, spec) -> list[dict]:
    """Per rule of a paint spec, the mesh faces it paints by where they face: ``up``, ``down``,
    ``sideways`` (within 30° of the axis or of horizontal; ``sloped`` between), and of the sideways ones
    those of furniture (``furniture``, ``furniture_m2``: on vertical planes that stop short of the
    ceiling, :func:`torchlight.inverse.mounts.room_wall_planes`)."""
    from torchlight.intent.paint import FACING_COS, FACING_SIN
    from torchlight.inverse.mounts import room_wall_planes

    mesh = scene.mesh
    rule = spec.rules_at_faces().numpy()
    along = mesh.face_normals @ np.asarray(scene.up, dtype=np.float64)
    facing = np.where(along >= FACING_COS, 0, np.where(along <= -FACING_COS, 1, np.where(np.abs(along) <= FACING_SIN, 2, 3)))
    wall = room_wall_planes(scene).cpu().numpy()[scene.face_plane.numpy()]
    furniture = (facing == 2) & ~wall
    out = []
    for k in range(len(spec.rules)):
        mine = rule == k
        counts = np.bincount(facing[mine], minlength=4)
        out.append({"up": int(counts[0]), "down": int(counts[1]), "sideways": int(counts[2]), "sloped": int(counts[3]),
                    "furniture": int((mine & furniture).sum()),
                    "furniture_m2": float(mesh.face_areas[mine & furniture].sum())})
    return out


def warn_sideways_furniture(spec, facings: list[dict]) -> None:
    """One warning per painting rule that paints the sides of furniture together with other faces (a
    part's top and its sides: light must then reach the sides from low on the walls)."""
    for k, (rule, f) in enumerate(zip(spec.rules, facings)):
        if rule.unpainted or not f["furniture"] or f["up"] + f["down"] + f["sloped"] == 0:
            continue
        print(f"torchlight: warning: {spec.where}: rules[{k}] ({rule.name}) paints {f['furniture']} faces of furniture "
              f"that face sideways ({f['furniture_m2']:.3g} m2 of their sides) besides {f['up']} facing up: light must "
              "reach the sides from low on the walls; add \"facing\": \"up\" to its select to paint the tops only",
              file=sys.stderr)


def cmd_target(args) -> None:
    from torchlight.io.render import render_scene
    from torchlight.intent.targets import load_target

    device = _device(args.device)
    scene = load_scene(args.mesh, args, device)
    target = load_target(args.target, scene, albedo=albedo_argument(args.albedo, scene))
    intent = target.intent_at_texels(scene)
    written = []
    with output_dir(args.out, written) as tmp:
        write_intent_samples(os.path.join(tmp, "samples.csv"), scene, intent, target)
        render_scene(scene, painted_atlas(scene, intent), os.path.join(tmp, "target.png"),
                     title=f"target {args.target} (grey: unpainted)")
    _print_painted(scene, intent, f"target {args.target}")
    print(wrote(args.out, written))


def cmd_paint(args) -> None:
    from torchlight.forward.direct import vertex_samples
    from torchlight.intent.targets import load_target
    from torchlight.io.render import render_scene
    from torchlight.scene.mesh import write_ply
    from torchlight.units import metres_per

    if not (args.spec.lower().endswith(".json") or args.spec.startswith("builtin:")):
        raise TorchlightError(f"--spec {args.spec}: expected a paint spec .json or builtin:NAME")
    scene = load_scene(args.mesh, args, _device(args.device))
    spec = load_target(args.spec, scene)
    intent = spec.intent_at_texels(scene)
    # The PLY gets one vertex per (vertex, plane) so that each surface keeps its own paint at corners.
    points, normals, plane, vertex, _ = vertex_samples(scene)
    at_vertices = spec.intent_at(points, normals)
    mesh = scene.mesh
    # vertex_samples lists its (vertex, plane) pairs sorted by vertex · planes + plane: find each corner's.
    codes = vertex * scene.num_mesh_planes + plane
    corner = torch.from_numpy(mesh.faces) * scene.num_mesh_planes + scene.face_plane[:, None]
    faces = torch.searchsorted(codes, corner.reshape(-1)).reshape(-1, 3).numpy()
    nan_if_unpainted = lambda x: np.where(at_vertices.painted.numpy(), x.numpy(), np.nan)  # noqa: E731
    written = []
    with output_dir(args.out, written) as tmp:
        write_intent_samples(os.path.join(tmp, "samples.csv"), scene, intent, spec)
        write_ply(os.path.join(tmp, "painted.ply"), mesh.vertices[vertex.numpy()] / metres_per(mesh.unit), faces,
                  {"target": nan_if_unpainted(at_vertices.level), "target_min": nan_if_unpainted(at_vertices.lower),
                   "target_max": nan_if_unpainted(at_vertices.upper),
                   "painted": at_vertices.painted.float().numpy(), "weight": at_vertices.weight.numpy()})
        render_scene(scene, painted_atlas(scene, intent), os.path.join(tmp, "target.png"),
                     label=f"E ({unit_names(spec.units)['illuminance']})",
                     title=f"paint spec {args.spec}: levels, or bounds where only bounds are painted (grey: unpainted)")
    _print_painted(scene, intent, f"paint spec {args.spec}")
    names = spec.region_names
    regions = spec.regions_at_texels()
    area = (scene.atlas.coverage[scene.atlas.mask] * scene.atlas.texel ** 2).cpu()
    facings = paint_facings(scene, spec)
    for k, (rule, f) in enumerate(zip(spec.rules, facings)):
        if not rule.unpainted:
            sides = f" ({f['furniture']} of furniture)" if f["furniture"] else ""
            sloped = f", {f['sloped']} sloped" if f["sloped"] else ""
            print(f"  {names[k]}: {float(area[regions == k].sum()):.4g} m2; faces {f['up']} facing up, {f['down']} down, "
                  f"{f['sideways']} sideways{sides}{sloped}")
    warn_sideways_furniture(spec, facings)
    print(wrote(args.out, written, {"painted.ply": "vertex properties target, target_min, target_max, painted, weight"}))


def _bars(args) -> bool:
    """Progress bars: on a terminal unless --quiet; never into a log or a pipe."""
    return not args.quiet and sys.stderr.isatty()


def _luminaire(path: str | None):
    """The :class:`Luminaire` of a ``--luminaire`` file, or None (a Lambertian square)."""
    if path is None:
        return None
    from torchlight.forward.luminaire import Luminaire

    return Luminaire.from_file(path)


def _locate_options(args) -> dict:
    options = dict(density=args.density, threshold=args.threshold, passes=args.passes, seed=args.seed,
                   light_size=args.light_size, refine=not args.no_refine, contour=args.contour,
                   fit_power=not args.same_power, mounts=tuple(args.mount) if args.mount else None, snap=args.snap,
                   min_gain=args.min_gain, luminaire=_luminaire(args.luminaire))
    if args.max_lights is not None:
        options["max_lights"] = args.max_lights
    return options


def _print_lights(lights, truth=None, unit: str = "lm", gains=None) -> None:
    """One line per light; with ``truth``, each found light's nearest true light and the distance; with
    ``gains``, how much higher the painted error would be without it."""
    for k in range(len(lights)):
        p, n = lights.position[k].tolist(), lights.normal[k].tolist()
        line = (f"  light {k}: position ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, normal ({n[0]:.2f}, {n[1]:.2f}, "
                f"{n[2]:.2f}), {float(lights.power[k]):.4g} {unit}, plane {int(lights.plane[k])}"
                f"{' (mid-air)' if bool(lights.midair[k]) else ''}, {float(lights.votes[k]):.0f} votes")
        if gains is not None and gains[k] is not None:
            line += f"; buys {100 * gains[k]:.1f} % of painted error"
        if truth is not None and len(truth):
            d = (truth.position - lights.position[k]).norm(dim=1)
            line += f"; nearest true light {int(d.argmin())} at {100 * float(d.min()):.1f} cm"
        print(line)


def _print_result(result, direct_part: bool = False) -> None:
    """The run's counts, stage times and error at the fit texels (``direct_part``: of an interreflection
    loop's last pass, whose target is the direct part; the outer passes' lines give the total's)."""
    stats, t = result.stats, result.timings
    print(f"vote points: {stats['vote_points']} ({stats['voting_points']} lit), pairs {stats['pairs']}, "
          f"candidates {stats['candidates']}, rays {stats['rays']}, passes {stats['passes']}")
    stages = ["sampling", "target lookup", "mount", "culling + contour raster", "visibility", "accumulation",
              "extraction", "residual passes", "refinement", "exchange", "power sweep", "completion", "snap"]
    print("time: " + ", ".join(f"{k} {t[k]:.2f} s" for k in stages if k in t) + f"; total {t['total']:.2f} s")
    part = " on the direct part (the target less its interreflected light)" if direct_part else ""
    print(f"painted-area error at the fit points{part}: {100 * result.forward_error:.2f} % relative RMSE")
    if result.poor is not None:
        print(f"a poor answer: {result.poor}")


def _write_locate_outputs(folder: str, scene, result, outer=None, report=None, painted=None, achieved=None,
                          mesh: str | None = None, target: str | None = None) -> None:
    from torchlight.io.render import render_report, render_votes

    result.lights.to_json(os.path.join(folder, "lights.json"))
    render_votes(scene, result.votes, os.path.join(folder, "votes.png"), lights=result.lights,
                 title=f"votes (first pass), {len(result.lights)} lights found")
    completion = result.completion
    params = dataclasses.asdict(dataclasses.replace(result.params, luminaire=None))
    params["luminaire"] = None if result.params.luminaire is None else os.path.abspath(result.params.luminaire.name)
    where = lambda spec: spec if spec is None or spec.startswith(("builtin:", "vertex:")) else os.path.abspath(spec)  # noqa: E731
    summary = {"mesh": where(mesh), "target": where(target), "params": params, "timings": result.timings,
               "stats": result.stats, "passes": result.passes, "forward_error": result.forward_error,
               "mount": list(result.mount.rules) if result.mount is not None else None,
               "completion": None if completion is None else {k: v for k, v in dataclasses.asdict(completion).items()
                                                              if k != "stats"},
               "power_choice": outer.power_choice if outer is not None else result.power_choice,
               "poor_answer": result.poor}
    if outer is not None:
        summary["outer_passes"] = outer.passes
    write_json(os.path.join(folder, "locate.json"), summary)
    if report is not None:
        write_json(os.path.join(folder, "report.json"), report.as_dict())
        render_report(scene, report, painted, achieved, os.path.join(folder, "report.png"), lights=result.lights)


def locate_report(scene, target, result, simulation=None):
    """The :class:`torchlight.intent.report.Report` of a locate result at every covered texel
    (:func:`torchlight.intent.report.surface_report`, as the studio reports), or at the samples of a
    samples target (the lights' direct light, or ``simulation`` with interreflections), with the painted
    and achieved atlases (at the texels)."""
    from torchlight.forward.direct import irradiance
    from torchlight.intent.report import make_report, surface_intent, surface_report
    from torchlight.intent.targets import SampleTarget
    from torchlight.inverse.sampling import sample_fit_points

    rc, centre, normal = scene.texel_points()
    lights = result.lights

    def light_at(points, normals):
        if simulation is not None:
            return simulation.at(points, normals)
        if len(lights):
            return irradiance(points, normals, lights, scene=scene, progress=False)
        return torch.zeros(len(points), device=points.device)

    texel_model = simulation.at_texels(scene)[rc[:, 0], rc[:, 1]] if simulation is not None else light_at(centre, normal)
    gains = result.completion.gains if result.completion is not None and len(result.completion.gains) == len(lights) else None
    if isinstance(target, SampleTarget):  # judged where its values are: at the run's own fit points
        samples = result.fit_points if result.fit_points is not None else sample_fit_points(scene, target)
        regions = target.regions_at(samples.position, samples.normal)  # the rules named in the file, if any
        report = make_report(samples.intent, light_at(samples.position, samples.normal), samples.area, lights,
                             region=regions, names=target.region_names, units=getattr(target, "units", DEFAULT_UNITS),
                             gains=gains)
        texel_intent = surface_intent(scene, target)
    else:
        report, texel_intent = surface_report(scene, target, texel_model, lights, gains=gains)
    achieved = torch.zeros(scene.atlas.size, device=centre.device)
    achieved[rc[:, 0], rc[:, 1]] = texel_model.to(achieved)
    return report, painted_atlas(scene, texel_intent), achieved


def _print_completion(result) -> None:
    c = result.completion
    if c is None:
        return
    if c.added or c.pruned:
        print(f"the voting passes left the painted error at {100 * c.error_before:.1f} %: added {len(c.added)} light(s) "
              f"where light was missing, pruned {len(c.pruned)} that bought too little, now {100 * c.error_after:.1f} %")
    else:
        print(f"the voting passes left the painted error at {100 * c.error_before:.1f} %; no further light lowers it "
              f"by {100 * result.params.min_gain:g} percentage points or more")
    if not math.isnan(c.reachable):
        print(f"for comparison, every place of a 0.4 m grid on the mount lit at once would reach {100 * c.reachable:.1f} % "
              "(about the best any number of these lights can do)")


def variant_names(targets: list[str]) -> list[str] | None:
    """The output subfolder of each ``--target`` when several are given (None for one): the file's name
    without its extension, or what follows ``builtin:`` / ``vertex:``; two targets may not share one."""
    if len(targets) == 1:
        return None
    names = []
    for spec in targets:
        if spec.startswith(("builtin:", "vertex:")):
            name = spec.split(":", 1)[1]
        else:
            name = os.path.splitext(os.path.basename(spec))[0]
        name = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "target"
        if name in names:
            other = targets[names.index(name)]
            raise TorchlightError(f"--target {spec}: {other} writes to the same folder ({name}); give the variants "
                                  "different names")
        names.append(name)
    return names


def cmd_locate(args) -> None:
    from torchlight.intent.targets import load_target

    device = _device(args.device)
    names = variant_names(args.target)
    for name in names or []:  # before any work, as for --out itself
        check_out(os.path.join(args.out, name))
    scene = load_scene(args.mesh, args, device)
    # A target given with an albedo is what one sees, total light: interreflections unless --bounces says.
    bounces = args.bounces if args.bounces is not None else (ALL_BOUNCES if args.albedo is not None else 0)
    if bounces < 0:
        raise TorchlightError(f"--bounces must be >= 0, got {bounces}")
    add_midair(scene, args.midair)
    albedo = albedo_argument(args.albedo if args.albedo is not None else DEFAULT_ALBEDO, scene)
    # Every variant is read before any is located: a bad one stops the run before minutes of work.
    targets = [load_target(spec, scene, albedo=albedo) for spec in args.target]
    for target in targets:
        if hasattr(target, "rules_at_faces"):  # a paint spec: say where it paints the sides of furniture
            warn_sideways_furniture(target, paint_facings(scene, target))
    if bounces == 0:
        why = "--bounces 0" if args.bounces == 0 else "no --albedo"
        print(f"target read as direct light only ({why}; give --albedo R for total light with interreflections)")
    else:
        why = f"--bounces {bounces}" if args.bounces is not None else "--albedo given; --bounces 0 reads it as direct light"
        print(f"target read as total light: direct and {bounces} interreflected bounces at albedo {args.albedo or DEFAULT_ALBEDO} "
              f"({why})")
    print(f"scene: {scene}")
    located = []
    bars = _bars(args)
    # One bar for every variant; what they print waits until it is gone (the bar and the lines share the
    # terminal), and goes out as it comes where there is no bar (a log).
    printed = io.StringIO() if bars else None
    with one_bar(bars) as job, contextlib.redirect_stdout(printed) if bars else contextlib.nullcontext():
        for k, (spec, target) in enumerate(zip(args.target, targets)):
            if names is not None:
                if job is not None:
                    job.begin_part(k, len(targets), names[k])
                print(f"variant {k + 1} of {len(targets)}: {spec} -> {os.path.join(args.out, names[k])}")
            located.append(_locate_one(scene, target, args, albedo, bounces))
    if printed is not None:
        sys.stdout.write(printed.getvalue())
    with output_dir(args.out) as tmp:
        for k, (result, outer, report, painted, achieved) in enumerate(located):
            folder = tmp if names is None else os.path.join(tmp, names[k])
            os.makedirs(folder, exist_ok=True)
            _write_locate_outputs(folder, scene, result, outer, report, painted, achieved, mesh=args.mesh,
                                  target=args.target[k])


def _locate_one(scene, target, args, albedo, bounces: int):
    """One target's locate (and its interreflection loop), printed: ``(result, outer, report, painted,
    achieved)`` for :func:`_write_locate_outputs` (under the caller's progress bar)."""
    from torchlight.inverse.locate import locate

    outer = None
    target.texel_intent(scene)  # the report's lookup at every texel, first: the fit texels are some of them
    if bounces > 0:  # the target carries interreflected light: alternate inverse and forward passes
        from torchlight.inverse.interreflect import locate_interreflected

        outer = locate_interreflected(scene, target, args.power, albedo=albedo, bounces=bounces,
                                      progress=False, **_locate_options(args))
        result, choice = outer.result, outer.power_choice
    else:
        result = locate(scene, target, args.power, progress=False, **_locate_options(args))
        choice = result.power_choice
    report, painted, achieved = locate_report(scene, target, result, outer.simulation if outer is not None else None)
    unit = report.power_unit
    print(f"mount: {result.mount.describe()} ({int(result.mount.texels.sum())} texels on "
          f"{int(result.mount.planes.sum())} planes)")
    if choice is not None:
        print(f"standard power: {choice['power']:.4g} {unit}, chosen (no --power): the painted surfaces ask for "
              f"{choice['received_flux']:.4g} {unit}; forward error at each power tried (painted-area relative RMSE):")
        for run in choice["sweep"]:
            print(f"  {run['power']:.4g} {unit}: {run['lights']} light(s), {100 * run['forward_error']:.2f} %")
    _print_completion(result)
    power = result.params.power
    how = "each fitted to its own power" if result.params.fit_power else "all at the standard power"
    print(f"found {len(result.lights)} light(s), standard power {power:.4g} {unit}, {how}:")
    _print_lights(result.lights, unit=unit, gains=[light["buys"] for light in report.lights])
    _print_result(result, direct_part=outer is not None)
    if outer is not None:
        for p in outer.passes:
            before = "-" if p["error_before"] is None else f"{100 * p['error_before']:.2f} %"
            print(f"outer pass {p['pass']}: {p['lights']} lights, forward error with interreflections "
                  f"{before} before, {100 * p['error_after']:.2f} % after")
    for line in report.summary():
        print(line)
    return result, outer, report, painted, achieved


def cmd_diagnose(args) -> None:
    from torchlight.inverse.diagnose import diagnose, render_diagnosis
    from torchlight.intent.targets import load_target

    device = _device(args.device)
    scene = load_scene(args.mesh, args, device)
    add_midair(scene, args.midair)
    target = load_target(args.target, scene, albedo=albedo_argument(args.albedo, scene))
    with one_bar(_bars(args), desc="diagnose"):
        result = diagnose(scene, target, args.power, density=args.density, seed=args.seed, threshold=args.threshold,
                          contour=args.contour, progress=False)
    with output_dir(args.out) as tmp:
        render_diagnosis(scene, result, os.path.join(tmp, "diagnosis.png"))
        write_json(os.path.join(tmp, "diagnosis.json"), result.as_dict())
    print(f"scene: {scene}")
    print(result.summary())
    print(f"lit vote points without any ellipse: {100 * result.unreached:.1f} %")
    shown = [c for c in result.clusters if c.verdict != "noise"]
    print(f"{len(result.clusters)} clusters, {len(result.clusters) - len(shown)} of them noise (no fitted power); the others:")
    for k, c in enumerate(shown):
        p = c.position
        print(f"  ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) m, plane {c.plane}: {c.verdict}; fitted power x{c.scale:.2f}, "
              f"{100 * c.unreached:.0f} % of its brightest points without an ellipse, contrast {c.contrast:.1f}")


def cmd_demo(args) -> None:
    """The painted use case first (a built-in paint spec on the office: paint, locate, report), then the
    round trip (the office's known lights simulated, located again, compared)."""
    from PIL import Image

    from torchlight.forward.direct import texel_irradiance
    from torchlight.intent.examples import SPECS
    from torchlight.intent.targets import SimulatedTarget, load_target
    from torchlight.inverse.locate import locate
    from torchlight.io.render import camera_view, render_scene
    from torchlight.scene import Scene, scenes

    built = scenes.get(args.scene)
    options = _locate_options(args)
    with output_dir(args.out) as tmp:
        # 1. What a designer brings: paint, no power, no tuning.
        own = [name for name, spec in SPECS.items() if spec["scene"] == args.scene]
        spec_name = args.spec or (own[0] if own else None)
        if spec_name not in SPECS or SPECS[spec_name]["scene"] != args.scene:
            raise TorchlightError(f"--spec {spec_name!r}: the built-in paint specs of scene {args.scene!r} are "
                                  f"{', '.join(own) or 'none'}")
        scene = Scene.from_mesh(built.mesh, device=_device(args.device))
        add_midair(scene, [SPECS[spec_name]["midair"]] if "midair" in SPECS[spec_name] else [])
        spec = load_target(f"builtin:{spec_name}", scene)
        print(f"demo 1, a painted intent: builtin:{spec_name} on {built.description}: {SPECS[spec_name]['description']}")
        painted_dir = os.path.join(tmp, "painted")
        os.makedirs(painted_dir)
        intent = spec.intent_at_texels(scene)
        write_intent_samples(os.path.join(painted_dir, "samples.csv"), scene, intent, spec)
        render_scene(scene, painted_atlas(scene, intent), os.path.join(painted_dir, "target.png"), label="E (lx)",
                     title=f"builtin:{spec_name}: the painted intent (grey: unpainted)")
        started = time.perf_counter()
        with one_bar(_bars(args)):
            result = locate(scene, spec, None, progress=False, **options)
        seconds = time.perf_counter() - started
        report, painted, achieved = locate_report(scene, spec, result)
        _write_locate_outputs(painted_dir, scene, result, None, report, painted, achieved, mesh=f"builtin:{args.scene}")
        _print_completion(result)
        print(f"found {len(result.lights)} light(s) in {seconds:.1f} s (mount: {result.mount.describe()}):")
        _print_lights(result.lights, unit=report.power_unit, gains=[light["buys"] for light in report.lights])
        for line in report.summary():
            print(line)

        # 2. The paper's ground-truth test: known lights, simulated, located again.
        scene = Scene.from_mesh(built.mesh, device=_device(args.device))
        truth = built.lights
        if options["luminaire"] is not None:  # the known lights are that luminaire too, aimed as locate aims it
            truth = dataclasses.replace(truth, luminaire=options["luminaire"], aim=truth.aims())
        print(f"\ndemo 2, a round trip: {built.description}, its known lights simulated and located again")
        target = SimulatedTarget(scene, truth)
        with one_bar(_bars(args)):
            result = locate(scene, target, float(truth.power[0]), progress=False, **options)
        found = result.lights
        print(f"found {len(found)} of {len(truth)} lights ({float(truth.power[0]):g} lm each):")
        _print_lights(found, truth)
        _print_result(result)
        E_target = target.at_texels(scene)
        E_found = texel_irradiance(scene, found)
        vmax = float(E_target[scene.atlas.mask].quantile(0.995))
        rel = float((E_found - E_target)[scene.atlas.mask].norm() / E_target[scene.atlas.mask].norm())
        view = camera_view(scene)  # the four panels show one view: traced once
        panels = [
            render_scene(scene, None, None, lights=truth, title="(a) scene and true lights", view=view),
            render_scene(scene, E_target, None, title="(b) target irradiance", vmax=vmax, view=view),
            render_scene(scene, None, None, markers=[(found, (230, 40, 40))], title="(c) found lights (red)", view=view),
            render_scene(scene, E_found, None, markers=[(found, (230, 40, 40))], vmax=vmax, view=view,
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
        _write_locate_outputs(tmp, scene, result, mesh=f"builtin:{args.scene}")
        print(f"re-simulated found lights vs target at all texels: {100 * rel:.2f} % relative RMSE")


def cmd_studio(args) -> None:
    import uvicorn

    from torchlight.studio.server import create_app

    source, _ = mesh_source(args.mesh)
    if args.unit != "m":  # read here in its unit: the studio works in metres
        from torchlight.scene.mesh import load_mesh

        source = load_mesh(source, unit=args.unit)
    luminaire = _luminaire(args.luminaire)
    app = create_app(source, args.mesh, max_upload=int(args.max_upload * (1 << 20)), luminaire=luminaire)
    light = f", luminaire {args.luminaire}" if luminaire is not None else ""
    print(f"torchlight studio on http://{args.host}:{args.port} ({args.mesh}{light}); open it in a browser, Ctrl+C stops it")
    uvicorn.run(app, host=args.host, port=args.port, log_level="warning")


def cmd_export(args) -> None:
    """A locate's (or any folder's) lights.json on its mesh, for other tools: glTF, Radiance."""
    from torchlight.forward.radiosity import simulate

    if not (args.gltf or args.radiance):
        raise TorchlightError("export: say what to write: --gltf FILE.glb and/or --radiance FILE.rad")
    binary_gltf = bool(args.gltf) and args.gltf.lower().endswith(".glb")
    if args.gltf and not (binary_gltf or args.gltf.lower().endswith(".gltf")):
        raise TorchlightError(f"--gltf {args.gltf}: expected a file name ending .glb (binary glTF) or .gltf (JSON)")
    lights_path = os.path.join(args.dir, "lights.json")
    mesh_arg = args.mesh
    if mesh_arg is None:
        try:
            with open(os.path.join(args.dir, "locate.json"), encoding="utf-8") as f:
                mesh_arg = json.load(f).get("mesh")
        except (OSError, json.JSONDecodeError):
            mesh_arg = None
        if not mesh_arg:
            raise TorchlightError(f"{args.dir}: no locate.json naming its mesh; give --mesh MESH")
    scene, lights = load_scene_and_lights(mesh_arg, lights_path, args, device=torch.device("cpu"), light_size=None)
    albedo = albedo_argument(args.albedo, scene)
    mesh = scene.mesh
    written = []
    if args.gltf:
        from torchlight.io.gltf import glb_bytes, gltf_text

        with one_bar(_bars(args), desc="simulate"):
            sim = simulate(scene, lights, bounces=args.bounces, albedo=albedo, progress=False)
        arrays = (mesh.vertices, mesh.input_faces, sim.at_vertices().numpy(), lights)
        options = {"name": os.path.basename(mesh.source), "parts": mesh.input_parts()}
        data = glb_bytes(*arrays, **options) if binary_gltf else gltf_text(*arrays, **options).encode()
        _write_file(args.gltf, data)
        written.append(args.gltf)
    if args.radiance:
        from torchlight.io.radiance import luminaire_data, scene_to_rad

        if not isinstance(albedo, float):
            raise TorchlightError("export --radiance: give one --albedo for all surfaces (per-face albedo comes later)")
        data_file = None
        if lights.luminaire is not None:  # the distribution beside the scene, named by its absolute path
            data_file = os.path.splitext(os.path.abspath(args.radiance))[0] + ".dat"
            if any(c.isspace() for c in data_file):
                raise TorchlightError(f"export --radiance {args.radiance}: Radiance cannot name a data file whose path "
                                      "has spaces; write it elsewhere")
        text = scene_to_rad(mesh.vertices, mesh.input_faces, lights, albedo=albedo, data_file=data_file)
        if data_file is not None:
            _write_file(data_file, luminaire_data(lights.luminaire).encode())
            written.append(data_file)
        _write_file(args.radiance, text.encode())
        written.append(args.radiance + " (illuminance in lx = 179 x rtrace -I)")
    print(f"{len(lights)} lights on {mesh_arg}; wrote " + ", ".join(written))


def _write_file(path: str, data: bytes) -> None:
    """``data`` into ``path``, whole or not at all."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise TorchlightError(f"{path}: its folder does not exist")
    tmp = f"{path}.partial"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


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
    sim.add_argument("--luminaire", metavar="FILE", help="every light is this luminaire (an .ies or .ldt file), aimed "
                                                          "along its normal, C = 0 along its aim (lights.json) or the plane; "
                                                          "a light without power in lights.json emits the file's candela")
    sim.add_argument("--texel", type=_positive(float), default=0.1, help="atlas texel size, m (0.1)")
    sim.add_argument("--samples-per-side", type=_positive(int), default=3, help="quadrature nodes per light edge (3)")
    sim.add_argument("--up", choices=["x", "y", "z"], default="z", help="world up axis (z)")
    mesh_arguments(sim)
    sim.add_argument("--device", default="cpu", help="cpu or cuda")
    sim.add_argument("--quiet", action="store_true", help="no progress bars")
    sim.set_defaults(func=cmd_simulate)

    tgt = sub.add_parser("target", help="look a target up on the atlas: samples.csv and target.png")
    tgt.add_argument("mesh", help="mesh file or builtin:NAME")
    tgt.add_argument("--target", required=True, help=TARGET_HELP)
    tgt.add_argument("--out", required=True, help="output folder")
    tgt.add_argument("--albedo", default="0.7",
                     help="reflectance in (0, 1), or face:NAME, converting painted colours to irradiance (0.7)")
    tgt.add_argument("--texel", type=_positive(float), default=0.1, help="atlas texel size, m (0.1)")
    tgt.add_argument("--up", choices=["x", "y", "z"], default="z")
    mesh_arguments(tgt)
    tgt.add_argument("--device", default="cpu")
    tgt.add_argument("--quiet", action="store_true", help="no progress bars (accepted as by every command; this one has none)")
    tgt.set_defaults(func=cmd_target)

    pnt = sub.add_parser("paint", help="apply a paint spec to a mesh: samples.csv, painted.ply, target.png")
    pnt.add_argument("mesh", help="mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or builtin:NAME")
    pnt.add_argument("--spec", required=True, help="paint spec .json (see torchlight.intent.paint) or builtin:NAME")
    pnt.add_argument("--out", required=True, help="output folder")
    pnt.add_argument("--texel", type=_positive(float), default=0.1, help="atlas texel size, m (0.1)")
    pnt.add_argument("--up", choices=["x", "y", "z"], default="z")
    mesh_arguments(pnt)
    pnt.add_argument("--device", default="cpu")
    pnt.add_argument("--quiet", action="store_true", help="no progress bars (accepted as by every command; this one has none)")
    pnt.set_defaults(func=cmd_paint)

    scn = sub.add_parser("scene", help="write a built-in scene as PLY + lights.json")
    scn.add_argument("name", help="room, office, dining, teaser or floor")
    scn.add_argument("--out", required=True)
    scn.set_defaults(func=cmd_scene)

    def locate_arguments(cmd, with_power=True):
        if with_power:
            cmd.add_argument("--power", type=_positive(float), default=None,
                             help="the standard luminaire's flux, lm (omitted: chosen by a sweep scored by forward error)")
        cmd.add_argument("--density", type=_positive(float), default=20.0, help="vote points per m² (20)")
        cmd.add_argument("--threshold", type=_positive(float), default=0.1,
                         help="peak threshold: a fraction (< 1) of the strongest first-pass peak, or votes (0.1)")
        cmd.add_argument("--passes", type=_positive(int), default=12,
                         help="most voting passes on the residual; 1 = the paper's single pass (12)")
        cmd.add_argument("--seed", type=int, default=0, help="seed of the vote points (0)")
        cmd.add_argument("--light-size", type=float, default=0.2, help="light square edge in the forward model, m (0.2)")
        cmd.add_argument("--luminaire", metavar="FILE", default=None,
                         help="the standard light is this manufacturer's luminaire (an .ies or .ldt file; --power is its "
                              "flux), aimed along the normal of the surface it is on with C0 along the plane's first "
                              "axis (default: a Lambertian square of --light-size)")
        cmd.add_argument("--contour", choices=list(CONTOUR_MODES), default="exact",
                         help="contour rasterization: exact iso-lines, or the paper's deformed ellipse from the vote "
                              "table (ellipse) or fitted per vote (ellipse-fit) (exact)")
        cmd.add_argument("--no-refine", action="store_true", help="skip the joint least-squares refinement")
        cmd.add_argument("--same-power", action="store_true",
                         help="all lights keep the standard power (default: each light's power is fitted)")
        cmd.add_argument("--mount", action="append", metavar="RULE",
                         help="where lights may go (repeatable): ceiling, walls[:MIN_HEIGHT], plane:N, part:NAME, midair, "
                              "any (default: ceiling, walls from 1.8 m and the mid-air planes)")
        cmd.add_argument("--snap", type=_positive(float), default=None, metavar="M",
                         help="put the lights in the middle of the cells of a ceiling module of M metres (e.g. 0.6)")
        cmd.add_argument("--max-lights", type=_positive(int), default=None, metavar="N", help="at most N lights (64)")
        cmd.add_argument("--min-gain", type=float, default=0.002,
                         help="a light is added or kept only if it lowers the painted-area relative RMSE by at least "
                              "this much (0.002: a fifth of a percentage point, the forward model's own accuracy)")
        cmd.add_argument("--device", default="cpu", help="cpu or cuda")
        cmd.add_argument("--quiet", action="store_true", help="no progress bars")

    loc = sub.add_parser("locate", help="find standard lights that produce a target: lights.json, votes.png")
    loc.add_argument("mesh", help="mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or builtin:NAME")
    loc.add_argument("--target", required=True, action="append",
                     help=TARGET_HELP + "; repeat it for variants of one scene, located in one run (the scene is "
                          "built once), each written to a subfolder of --out named after it")
    loc.add_argument("--out", required=True, help="output folder")
    loc.add_argument("--texel", type=_positive(float), default=0.1, help="atlas texel size, m (0.1)")
    loc.add_argument("--midair", action="append", metavar="Z|Z0:Z1:STEP",
                     help="add a non-occluding horizontal plane at height Z (lights face down), or a stack of them "
                          "from Z0 to Z1 every STEP m (a light's height is where it is in focus); repeatable")
    loc.add_argument("--albedo", default=None,
                     help="surface reflectance in [0, 1), or face:NAME for a per-face PLY property: converts painted "
                          "colours (0.7 when not given); given, the target is read as total light, interreflections "
                          f"included ({ALL_BOUNCES} bounces unless --bounces says otherwise)")
    loc.add_argument("--bounces", type=int, default=None,
                     help="the target includes this many interreflected bounces: take them out in a loop (0 = direct "
                          f"only, the paper's reading; default {ALL_BOUNCES} with --albedo, else 0)")
    loc.add_argument("--up", choices=["x", "y", "z"], default="z")
    mesh_arguments(loc)
    locate_arguments(loc)
    loc.set_defaults(func=cmd_locate)

    dia = sub.add_parser("diagnose", help="is a standard power too small, too large or fine? the paper's reading of "
                                          "the vote pattern (Fig. 4): diagnosis.png, diagnosis.json")
    dia.add_argument("mesh", help="mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or builtin:NAME")
    dia.add_argument("--target", required=True, help=TARGET_HELP)
    dia.add_argument("--power", type=_positive(float), required=True, help="the standard luminaire's flux to judge, lm")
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
    mesh_arguments(dia)
    dia.add_argument("--device", default="cpu", help="cpu or cuda")
    dia.add_argument("--quiet", action="store_true", help="no progress bars")
    dia.set_defaults(func=cmd_diagnose)

    demo = sub.add_parser("demo", help="the built-in office painted (paint, locate, report), then a round trip of "
                                       "its known lights")
    demo.add_argument("--out", default="demo", help="output folder (demo)")
    demo.add_argument("--scene", default="office", help="built-in scene (office)")
    demo.add_argument("--spec", default=None, help="built-in paint spec for the painted part (the scene's own, or office)")
    locate_arguments(demo, with_power=False)
    demo.set_defaults(func=cmd_demo)

    std = sub.add_parser("studio", help="paint the light you want in a browser, see where the luminaires go "
                                        "(a local web app; its API: torchlight.studio.server)")
    std.add_argument("mesh", nargs="?", default="builtin:office", help="mesh file or builtin:NAME (builtin:office)")
    std.add_argument("--host", default="127.0.0.1", help="address to serve on (127.0.0.1: this machine only)")
    std.add_argument("--luminaire", metavar="FILE", default=None,
                     help="locate, show and export this luminaire (.ies or .ldt) instead of the Lambertian square")
    std.add_argument("--unit", choices=list(LENGTH_UNITS), default="m",
                     help="unit of the mesh's coordinates (m); the studio shows metres")
    std.add_argument("--port", type=_port, default=8000, help="port (8000)")
    std.add_argument("--max-upload", type=_positive(float), default=64.0, metavar="MB",
                     help="largest mesh the page may drop, MB (64)")
    std.set_defaults(func=cmd_studio)

    exp = sub.add_parser("export", help="a locate's lights on its mesh for other tools: glTF (Blender) and Radiance")
    exp.add_argument("dir", help="a folder with lights.json (torchlight locate's --out)")
    exp.add_argument("--mesh", help="the mesh (default: the one its locate.json names)")
    exp.add_argument("--gltf", metavar="FILE.glb", help="the mesh with the achieved illuminance per vertex, the lights "
                                                        "as KHR_lights_punctual spots in candela: binary for .glb, "
                                                        "JSON with the buffer embedded for .gltf")
    exp.add_argument("--radiance", metavar="FILE.rad", help="the surfaces (albedo) and lights as Radiance scene text")
    exp.add_argument("--albedo", default="0.5", help="surface reflectance for Radiance and the bounces (0.5)")
    exp.add_argument("--bounces", type=int, default=0, help="interreflected bounces in the glTF's illuminance (0)")
    exp.add_argument("--texel", type=_positive(float), default=0.1, help="atlas texel size, m (0.1)")
    exp.add_argument("--up", choices=["x", "y", "z"], default="z", help="world up axis (z)")
    mesh_arguments(exp)
    exp.add_argument("--quiet", action="store_true", help="no progress bars")
    exp.set_defaults(func=cmd_export)

    lst = sub.add_parser("scenes", help="list the built-in scenes")
    lst.set_defaults(func=cmd_scenes)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.command != "studio":  # a server lives longer than the load it starts beside
        fit_threads_to_load()
    try:
        if getattr(args, "out", None):  # before any work: minutes of it must not end at a folder
            check_out(args.out)
        args.func(args)
    except TorchlightError as error:
        print(f"torchlight: error: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and the like: the outputs are written, stop quietly
        sys.stdout = open(os.devnull, "w")
    return 0


def run() -> None:
    """The ``torchlight`` command and ``python -m torchlight``: :func:`main`, then the process ends
    without the interpreter's teardown of torch's and open3d's modules (0.55-0.9 s of every command
    here, after the outputs are written). What a normal exit does that matters still happens: the
    exit handlers run and the streams are flushed. While another non-daemon thread is running (none
    does in the commands; a caller's might) it exits normally and waits for it."""
    status = main()
    if any(not t.daemon and t is not threading.main_thread() for t in threading.enumerate()):
        sys.exit(status)
    atexit._run_exitfuncs()  # logging's shutdown, temporary folders' cleanup, ...
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe (`| head`) or stream: nothing more can reach it
            pass
    os._exit(status)


if __name__ == "__main__":
    run()

"""``torchlight simulate``: the light a set of lights gives a mesh."""
from __future__ import annotations

import dataclasses
import os
import sys
import time

import numpy as np
import torch

from torchlight.cli.arguments import device_argument, load_scene_and_lights, show_bars, surface_albedo
from torchlight.cli.outputs import output_dir, wrote
from torchlight.intent.maintenance import check_maintenance
from torchlight.progress import one_bar


def cmd_simulate(args) -> None:
    from torchlight.scene.mesh import face_normals_and_areas, write_ply
    from torchlight.forward.radiosity import simulate
    from torchlight.io.render import render_scene
    from torchlight.intent.samples import points_in_scene_unit, read_points_csv, write_samples_csv
    from torchlight.scene.orient import share_on_backs
    from torchlight.units import metres_per

    times = {}
    t0 = time.perf_counter()
    device = device_argument(args.device)
    factor = check_maintenance(args.maintenance)
    scene, lights = load_scene_and_lights(args.mesh, args.lights, args, device=device, light_size=args.light_size,
                                          luminaire=args.luminaire)
    if factor != 1.0:  # the light written is maintained: MF times what the lights' initial flux gives
        lights = dataclasses.replace(lights, power=lights.power * factor)
    albedo, reflectance_lines = surface_albedo(args, scene, classes=args.bounces > 0)
    at = read_points_csv(args.at, require_irradiance=False) if args.at else None
    if at is not None:
        at["points"] = points_in_scene_unit(at["points"], scene, args.at)
    times["load"] = time.perf_counter() - t0

    t = time.perf_counter()
    with one_bar(show_bars(args), desc="simulate"):  # one bar for the whole simulation, none into a log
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
    for line in reflectance_lines:
        print(line)
    if factor != 1.0:
        print(f"lights: {len(lights)}, total flux {float(lights.power.sum()) / factor:.4g} lm initial, "
              f"{float(lights.power.sum()):.4g} lm maintained (MF {factor:g}): the light below is maintained")
    else:
        print(f"lights: {len(lights)}, total flux {float(lights.power.sum()):.4g} lm")
    print(f"illuminance on surfaces: mean {float(covered.mean()):.4g}, max {float(covered.max()):.4g} lx"
          + (f"; at {len(E_at)} points: mean {float(E_at.mean()):.4g} lx" if at is not None else ""))
    e = sim.energy
    print(f"flux: emitted {e['emitted']:.4g} lm, absorbed {e['absorbed']:.4g} lm, escaped {e['escaped']:.4g} lm, "
          f"remaining {e['remaining']:.4g} lm ({sim.bounces} bounces, last one added {100 * sim.residual:.3g} % of emitted)")
    print("time: " + ", ".join(f"{k} {v:.2f} s" for k, v in times.items())
          + f", total {time.perf_counter() - t0:.2f} s")
    print(wrote(args.out, written, {"irradiance.ply": "vertex properties irradiance, radiosity"}))

"""``torchlight paint`` and ``torchlight target``: an intent on a mesh, written and pictured."""
from __future__ import annotations

import os
import sys

import numpy as np
import torch

from torchlight.cli.arguments import albedo_argument, device_argument, load_scene
from torchlight.cli.outputs import output_dir, wrote
from torchlight.errors import TorchlightError
from torchlight.units import unit_names


def write_intent_samples(path: str, scene, intent, target=None) -> None:
    """The intent at the scene's covered texels as a samples file (unpainted: empty E), its positions in
    the unit of the scene's mesh; a paint spec's rule names go into its ``region`` column."""
    from torchlight.intent.samples import write_samples_csv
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


def print_painted(scene, intent, what: str) -> None:
    area = scene.atlas.texel_area()[scene.atlas.mask]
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
    from torchlight.intent.load import load_target

    device = device_argument(args.device)
    scene = load_scene(args.mesh, args, device)
    target = load_target(args.target, scene, albedo=albedo_argument(args.albedo, scene))
    intent = target.intent_at_texels(scene)
    written = []
    with output_dir(args.out, written) as tmp:
        write_intent_samples(os.path.join(tmp, "samples.csv"), scene, intent, target)
        render_scene(scene, painted_atlas(scene, intent), os.path.join(tmp, "target.png"),
                     title=f"target {args.target} (grey: unpainted)")
    print_painted(scene, intent, f"target {args.target}")
    print(wrote(args.out, written))


def cmd_paint(args) -> None:
    from torchlight.forward.direct import vertex_samples
    from torchlight.intent.load import load_target
    from torchlight.io.render import render_scene
    from torchlight.scene.mesh import write_ply
    from torchlight.units import metres_per

    if not (args.spec.lower().endswith(".json") or args.spec.startswith("builtin:")):
        raise TorchlightError(f"--spec {args.spec}: expected a paint spec .json or builtin:NAME")
    scene = load_scene(args.mesh, args, device_argument(args.device))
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
    print_painted(scene, intent, f"paint spec {args.spec}")
    names = spec.region_names
    regions = spec.regions_at_texels()
    area = scene.atlas.texel_area()[scene.atlas.mask].cpu()
    facings = paint_facings(scene, spec)
    for k, (rule, f) in enumerate(zip(spec.rules, facings)):
        if not rule.unpainted:
            sides = f" ({f['furniture']} of furniture)" if f["furniture"] else ""
            sloped = f", {f['sloped']} sloped" if f["sloped"] else ""
            print(f"  {names[k]}: {float(area[regions == k].sum()):.4g} m2; faces {f['up']} facing up, {f['down']} down, "
                  f"{f['sideways']} sideways{sides}{sloped}")
    warn_sideways_furniture(spec, facings)
    print(wrote(args.out, written, {"painted.ply": "vertex properties target, target_min, target_max, painted, weight"}))

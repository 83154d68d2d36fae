#!/usr/bin/env python
"""Interreflections at joints, at an occluder's foot and inside closed boxes, against Radiance without an
ambient cache (``rtrace -I -ab 2 -aa 0``): the partition room and the office (its desks are closed boxes
on the floor), two bounces at rho = 0.5.

    python scripts/compare_joints.py [--points 10000] [--office-points 4000] [--ad 2048]
                                     [--cache bench_results/radiance_cache] [--json bench_results/joints.json]

Points: area-uniform surface points (seed 3), split by their distance to the nearest other surface
(``interior`` >= 10 cm, ``near edges`` 0.5 mm - 10 cm; those closer than 0.5 mm are left out: Radiance
reads a point exactly on a concave joint low), plus profiles at set distances from a joint (the ceiling
from the walls, the floor from the partition's and the desks' feet) and points on the floor inside the
desks. Radiance starts 1 mm off the surface; its direct light is deterministic (``-dj 0 -ds 0.001 -dc 1
-dt 0``). Its values are kept in ``--cache`` (keyed by the scene, the points and the options): a second
run compares torchlight alone against the same reference. Prints a table (relative differences, the
indirect part's signed difference per profile distance, the light inside the boxes in lx) and writes JSON.
"""
import argparse
import hashlib
import os
import sys
import time

import numpy as np
import torch

from _report import write_json
from torchlight._open3d import o3d
from torchlight.forward.direct import irradiance
from torchlight.forward.lights import Lights
from torchlight.forward.radiosity import simulate
from torchlight.forward.visibility import SURFACE_OFFSET, off_other_surfaces
from torchlight.inverse.sampling import uniform_surface_points
from torchlight.io.radiance import rtrace_irradiance, scene_to_rad
from torchlight.examples import scenes
from torchlight.scene import Scene


def rtrace_no_cache(ad: int) -> list[str]:
    """rtrace options: two ambient bounces without an ambient cache, deterministic direct light."""
    return ["-ab", "2", "-aa", "0", "-ad", str(ad), "-as", "0", "-lw", "1e-6", "-dj", "0", "-ds", "0.001", "-dc", "1",
            "-dt", "0", "-dr", "0", "-st", "0", "-u-", "-n", str(os.cpu_count() or 1)]


DISTANCES = np.array([0.0005, 0.01, 0.02, 0.05, 0.1, 0.15, 0.25, 0.4, 0.6])  # m from the joint


def _line(starts, away, distances, normal):
    """Points ``start + d·away`` for every start (on a joint) and distance: ``(points, normals, distance)``."""
    p = [np.asarray(s, float) + d * np.asarray(away, float) for s in starts for d in distances]
    return np.array(p), np.repeat([normal], len(p), 0).astype(float), np.tile(distances, len(starts))


def profiles(room: str) -> dict:
    """Named lines of points at :data:`DISTANCES` from a joint: ``{name: (points, normals, distance)}``."""
    down, up = [0.0, 0.0, -1.0], [0.0, 0.0, 1.0]
    if room == "partition":
        w, d, h = 8.0, 5.0, 3.0
        out = {"ceiling from walls": _cat(
            _line([[x, 0.0, h] for x in (1.0, 4.0, 7.0)], [0, 1, 0], DISTANCES, down),
            _line([[x, d, h] for x in (1.0, 4.0, 7.0)], [0, -1, 0], DISTANCES, down),
            _line([[0.0, y, h] for y in (1.25, 3.75)], [1, 0, 0], DISTANCES, down),
            _line([[w, y, h] for y in (1.25, 3.75)], [-1, 0, 0], DISTANCES, down)),
            "floor from the partition's foot": _cat(
            _line([[x, 2.4, 0.0] for x in (3.4, 4.25, 5.1)], [0, -1, 0], DISTANCES, up),
            _line([[x, 2.6, 0.0] for x in (3.4, 4.25, 5.1)], [0, 1, 0], DISTANCES, up))}
        return out
    w, d, h = 8.0, 6.0, 3.0
    desks = [(1.0, 1.0), (1.0, 4.2), (5.6, 1.0), (5.6, 4.2)]  # scenes.office: 1.6 x 0.8 x 0.75 m
    out = {"ceiling from walls": _cat(
        _line([[x, 0.0, h] for x in (2.0, 6.5)], [0, 1, 0], DISTANCES, down),
        _line([[x, d, h] for x in (2.0, 6.5)], [0, -1, 0], DISTANCES, down),
        _line([[w, y, h] for y in (1.5, 4.5)], [-1, 0, 0], DISTANCES, down)),
        "floor from the desks' feet": _cat(
        *[_line([[x0 + 0.8, y0, 0.0]], [0, -1, 0], DISTANCES, up) for x0, y0 in desks],
        *[_line([[x0 + 0.8, y0 + 0.8, 0.0]], [0, 1, 0], DISTANCES, up) for x0, y0 in desks])}
    g = (np.arange(4) + 0.5) / 4
    inside = np.array([[x0 + 1.6 * a, y0 + 0.8 * b, 0.0] for x0, y0 in desks for a in g for b in g])
    out["floor inside the desks"] = (inside, np.repeat([up], len(inside), 0).astype(float), np.full(len(inside), np.nan))
    return out


def _cat(*lines):
    return tuple(np.concatenate(parts) for parts in zip(*lines))


def edge_distance(scene, points: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """``[N]`` metres from each point to the nearest face of another plane (a joint, an edge, a foot)."""
    out = np.full(len(points), np.inf)
    query = o3d.core.Tensor(points.astype(np.float32))
    face_plane = scene.face_plane.numpy()
    for p in range(scene.num_mesh_planes):
        faces = scene.mesh.faces[face_plane == p]
        if not len(faces):
            continue
        caster = o3d.t.geometry.RaycastingScene()
        caster.add_triangles(o3d.core.Tensor(scene.mesh.vertices.astype(np.float32)), o3d.core.Tensor(faces.astype(np.uint32)))
        d = caster.compute_distance(query).numpy()
        out = np.where(plane == p, out, np.minimum(out, d))
    return out


def enclosed(scene, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """``[N]`` bool: the ray up each point's normal first meets the back of a face (inside a closed box)."""
    rays = np.concatenate([points + SURFACE_OFFSET * normals, normals], 1).astype(np.float32)
    hit = scene.raycaster.cast_rays(o3d.core.Tensor(rays))
    found = np.isfinite(hit["t_hit"].numpy())
    return found & ((hit["primitive_normals"].numpy() * normals).sum(1) > 0)


def radiance_values(rad: str, points, normals, params, cache: str) -> tuple[np.ndarray, float, float]:
    """rtrace -I at the points (1 mm off the surface), from ``cache`` where it holds them: the values
    ``[N]``, the seconds rtrace took and the load average (1 min) when it ended (both as measured when the
    cache was filled)."""
    key = hashlib.sha256(rad.encode() + points.tobytes() + normals.tobytes() + " ".join(params[:-2]).encode()).hexdigest()[:20]
    path = os.path.join(cache, f"{key}.npz")
    if os.path.exists(path):
        kept = np.load(path)
        return kept["values"], float(kept["seconds"]), float(kept["load"])
    t = time.perf_counter()
    values = rtrace_irradiance(rad, points + 1e-3 * normals, normals, params=params)
    seconds, load = time.perf_counter() - t, os.getloadavg()[0]
    os.makedirs(cache, exist_ok=True)
    np.savez(path, values=values, seconds=seconds, load=load)
    return values, seconds, load


def stats(ours, theirs) -> dict:
    rel = (ours - theirs) / theirs
    a = np.abs(rel)
    return {"points": int(len(rel)), "median_abs": float(np.median(a)) if len(a) else None,
            "p95_abs": float(np.percentile(a, 95)) if len(a) else None, "mean_abs": float(a.mean()) if len(a) else None,
            "over_5pct": float((a > 0.05).mean()) if len(a) else None,
            "median_signed": float(np.median(rel)) if len(a) else None}


def compare_room(room: str, count: int, ad: int, cache: str) -> dict:
    built = scenes.get(room)
    scene = Scene.from_mesh(built.mesh)
    lights = Lights.create(built.lights.position + 1e-3 * built.lights.normal, built.lights.normal, built.lights.power,
                           built.lights.size)  # off the ceiling, for Radiance
    points, normals = uniform_surface_points(scene, count, seed=3)
    p, n = points.double().numpy(), normals.double().numpy()
    from torchlight.scene.lookup import surface_plane

    plane = surface_plane(scene, points, normals).numpy()
    distance = edge_distance(scene, p, plane)
    inside = enclosed(scene, p, n)
    keep = distance >= 5e-4
    p, n, distance, inside = p[keep], n[keep], distance[keep], inside[keep]
    lines = profiles(room)
    groups = {"uniform": (p, n, distance)} | lines
    allp = np.concatenate([g[0] for g in groups.values()])
    alln = np.concatenate([g[1] for g in groups.values()])
    sizes = np.cumsum([0] + [len(g[0]) for g in groups.values()])

    t = time.perf_counter()
    sim = simulate(scene, lights, bounces=2, albedo=0.5, progress=False)
    ours = sim.at(torch.from_numpy(allp).float(), torch.from_numpy(alln).float()).double().numpy()
    ours_seconds = time.perf_counter() - t
    pf, nf = torch.from_numpy(allp).float(), torch.from_numpy(alln).float()
    direct = irradiance(off_other_surfaces(scene, pf, nf), nf, lights, scene=scene, samples_per_side=3).double().numpy()
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, albedo=0.5, light_lift=0.0, efficacy=1.0)
    load = os.getloadavg()[0]
    theirs, radiance_seconds, radiance_load = radiance_values(rad, allp, alln, rtrace_no_cache(ad), cache)

    report = {"room": room, "ad": ad, "points": len(allp), "torchlight_seconds": ours_seconds, "load_average": load,
              "radiance_seconds": radiance_seconds, "radiance_load_average": radiance_load, "groups": {}}
    u = slice(sizes[0], sizes[1])
    ou, tu = ours[u], theirs[u]
    bright = tu > 0.05 * tu.max()
    surface = plane_kind(scene, plane[keep])
    cuts = {"interior (>= 10 cm)": bright & (distance >= 0.1) & ~inside,
            "near edges (0.5 mm - 10 cm)": bright & (distance < 0.1) & ~inside}
    for kind in ("ceiling", "walls", "floor", "furniture"):
        cuts[f"  {kind} near edges"] = cuts["near edges (0.5 mm - 10 cm)"] & (surface == kind)
    for name, m in cuts.items():
        if m.any():
            report["groups"][name] = stats(ou[m], tu[m])
    level = float(tu[bright].mean())  # the room's mean illuminance, for scale
    report["mean_lx"] = level
    report["inside closed boxes (uniform)"] = _inside(ou[inside], tu[inside])
    report["profiles"] = {}
    for k, (name, (_, _, dist)) in enumerate(lines.items(), start=1):
        s = slice(sizes[k], sizes[k + 1])
        o, r, dr = ours[s], theirs[s], direct[s]
        if np.isnan(dist).all():
            report[name] = _inside(o, r)
            continue
        rows = []
        for d in DISTANCES:
            m = dist == d
            rows.append({"distance": float(d), "total_signed": float(np.mean((o[m] - r[m]) / r[m])),
                         "indirect_signed": float(np.sum(o[m] - dr[m]) / np.sum(r[m] - dr[m]) - 1)})
        report["profiles"][name] = rows
    return report


def _inside(ours, theirs) -> dict:
    return {"points": int(len(ours)), "ours_max": float(ours.max()) if len(ours) else None,
            "ours_mean": float(ours.mean()) if len(ours) else None,
            "radiance_max": float(theirs.max()) if len(theirs) else None}


def plane_kind(scene, plane: np.ndarray) -> np.ndarray:
    """``[N]`` 'ceiling', 'floor', 'walls' (the room's box) or 'furniture' for points on planes ``[N]``."""
    lo, hi = scene.bounds
    origin, normal = scene.planes.origin.double().numpy()[plane], scene.planes.normal.double().numpy()[plane]
    axis = np.abs(normal).argmax(1)
    level = origin[np.arange(len(plane)), axis]
    shell = np.isclose(level, lo[axis], atol=1e-3) | np.isclose(level, hi[axis], atol=1e-3)
    kind = np.where(axis == 2, np.where(normal[:, 2] > 0, "floor", "ceiling"), "walls")
    return np.where(shell, kind, "furniture")


def print_report(report: dict) -> None:
    print(f"\n{report['room']}, {report['points']} points: torchlight {report['torchlight_seconds']:.2f} s (simulate + at, "
          f"load average {report['load_average']:.1f}); Radiance -aa 0 -ad {report['ad']} {report['radiance_seconds']:.0f} s "
          f"(load average {report['radiance_load_average']:.1f} at its end)")
    print(f"{'points':<32}{'n':>6}{'median':>9}{'p95':>9}{'mean':>9}{'> 5 %':>8}{'signed':>9}")
    for name, s in report["groups"].items():
        print(f"{name:<32}{s['points']:>6}{100 * s['median_abs']:>8.2f}%{100 * s['p95_abs']:>8.2f}%"
              f"{100 * s['mean_abs']:>8.2f}%{100 * s['over_5pct']:>7.1f}%{100 * s['median_signed']:>+8.2f}%")
    for name in ("inside closed boxes (uniform)", "floor inside the desks"):
        if name in report and report[name]["points"]:
            s = report[name]
            print(f"{name}: {s['points']} points, torchlight max {s['ours_max']:.2f} lx (mean {s['ours_mean']:.2f}), "
                  f"Radiance max {s['radiance_max']:.2f} lx; the room's mean {report['mean_lx']:.2f} lx")
    for name, rows in report["profiles"].items():
        print(f"{name} (mean signed difference, total / indirect part):")
        print("  " + "".join(f"{100 * r['distance']:>9.2g}cm" for r in rows))
        print("  " + "".join(f"{100 * r['total_signed']:>+10.1f}%" for r in rows))
        print("  " + "".join(f"{100 * r['indirect_signed']:>+10.1f}%" for r in rows))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--points", type=int, default=10000, help="uniform points in the partition room")
    parser.add_argument("--office-points", type=int, default=4000, help="uniform points in the office")
    parser.add_argument("--ad", type=int, default=2048, help="Radiance's ambient divisions")
    parser.add_argument("--cache", default=os.path.join("bench_results", "radiance_cache"))
    parser.add_argument("--json", default=os.path.join("bench_results", "joints.json"))
    parser.add_argument("--rooms", default="partition,office", help="which rooms, comma-separated")
    args = parser.parse_args()
    reports = []
    for room, count in (("partition", args.points), ("office", args.office_points)):
        if room not in args.rooms.split(","):
            continue
        reports.append(compare_room(room, count, args.ad, args.cache))
        print_report(reports[-1])
    write_json({"date": time.strftime("%Y-%m-%d %H:%M"), "cpus": os.cpu_count(), "rooms": reports}, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python
"""Benchmark of forward simulation on a paper-scale built-in scene: direct light and full interreflection.

    python scripts/bench_simulate.py [--scene teaser|floor] [--albedo 0.7] [--bounces 50] [--repeat 3]
                                     [--json bench_results/simulate_teaser.json]
    python scripts/bench_simulate.py --against-radiance 2000 [--scene partition] [--albedo 0.5]
                                     [--no-cache] [--radiance-cache DIR]

Prints a table (seconds, peak memory, bounces, the residual reached, energy accounting) and writes JSON.
Timings are the best of --repeat runs. ``--against-radiance N`` instead times two bounces at N surface
points (simulate and Simulation.at, best of --repeat) against Radiance on the same points (rtrace -I
-ab 2 -ad 2048 -as 1024 -aa 0.05 -ar 256, one process per core; with ``--no-cache`` without its ambient
cache: -aa 0 -as 0, as scripts/compare_joints.py) and prints the speed ratio, the load average while each
ran, and the differences at the points 10 cm or more from the nearest other surface and at those 0.5 mm
to 10 cm from it (above 5 % of the brightest). ``--radiance-cache DIR`` keeps Radiance's values and time
(compare_joints.py's cache): a second run times torchlight alone against the first run's Radiance.
"""
import argparse
import os
import platform
import resource
import sys
import time

import torch

from _report import best_of, write_json
from torchlight.examples import scenes
from torchlight.forward.radiosity import simulate
from torchlight.scene import Scene


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", default=None, choices=["teaser", "floor", "office", "room", "partition"],
                        help="teaser (partition with --against-radiance)")
    parser.add_argument("--albedo", type=float, default=0.7)
    parser.add_argument("--bounces", type=int, default=50, help="most bounces for the full solve (tolerance stops it)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", default=None)
    parser.add_argument("--against-radiance", type=int, default=None, metavar="N",
                        help="time two bounces at N points against rtrace -ab 2 on the same points")
    parser.add_argument("--no-cache", action="store_true", help="Radiance without its ambient cache (-aa 0)")
    parser.add_argument("--radiance-cache", default=None, metavar="DIR", help="keep Radiance's values and time here")
    args = parser.parse_args()
    args.scene = args.scene or ("partition" if args.against_radiance else "teaser")
    if args.against_radiance:
        return against_radiance(args)

    built = scenes.get(args.scene)
    scene = Scene.from_mesh(built.mesh)
    rows = {}
    for name, bounces in (("direct", 0), ("interreflection", args.bounces)):
        best = None
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        for _ in range(args.repeat):
            t = time.perf_counter()
            sim = simulate(scene, built.lights, bounces=bounces, albedo=args.albedo, progress=False)
            seconds = time.perf_counter() - t
            if best is None or seconds < best[0]:
                best = (seconds, sim)
        seconds, sim = best
        rows[name] = {"seconds": seconds, "bounces": sim.bounces, "residual": sim.residual, "energy": sim.energy,
                      "mean_irradiance": float(sim.irradiance[scene.atlas.mask].mean()),
                      "rss_growth_mb": (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 1024}
    report = {"scene": args.scene, "triangles": len(scene.mesh.faces), "planes": scene.num_mesh_planes,
              "texels": int(scene.atlas.mask.sum()), "albedo": args.albedo, "machine": platform.machine(),
              "cpus": os.cpu_count(), "torch_threads": torch.get_num_threads(), "date": time.strftime("%Y-%m-%d"),
              "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "runs": rows}
    print(f"simulate on '{args.scene}': {report['triangles']} triangles, {report['planes']} planes, "
          f"{report['texels']} texels, albedo {args.albedo}, {report['torch_threads']} threads")
    print(f"{'solve':<16}{'seconds':>9}{'bounces':>9}{'residual':>10}{'emitted W':>11}{'absorbed W':>12}"
          f"{'escaped W':>11}{'remaining W':>13}{'mean E':>9}")
    for name, r in rows.items():
        e = r["energy"]
        print(f"{name:<16}{r['seconds']:>9.3f}{r['bounces']:>9}{r['residual']:>10.2e}{e['emitted']:>11.1f}"
              f"{e['absorbed']:>12.1f}{e['escaped']:>11.1f}{e['remaining']:>13.2f}{r['mean_irradiance']:>9.3f}")
    print(f"peak RSS {report['peak_rss_mb']:.0f} MB")
    path = args.json or os.path.join("bench_results", f"simulate_{args.scene}.json")
    write_json(report, path)
    return 0


RTRACE_AB2 = ["-ab", "2", "-ad", "2048", "-as", "1024", "-aa", "0.05", "-ar", "256", "-lw", "1e-6", "-ds", "0.01",
              "-dj", "0", "-dt", "0", "-dc", "1", "-dr", "0", "-st", "0", "-u-"]


def against_radiance(args) -> int:
    import tempfile

    import numpy as np

    from compare_joints import edge_distance, enclosed, radiance_values, rtrace_no_cache
    from torchlight.forward.lights import Lights
    from torchlight.scene.lookup import surface_plane
    from torchlight.inverse.sampling import uniform_surface_points
    from torchlight.io.radiance import scene_to_rad

    built = scenes.get(args.scene)
    scene = Scene.from_mesh(built.mesh)
    lights = Lights.create(built.lights.position + 1e-3 * built.lights.normal, built.lights.normal, built.lights.power,
                           built.lights.size)  # off the ceiling, for Radiance
    points, normals = uniform_surface_points(scene, args.against_radiance, seed=3)

    def solve():
        return simulate(scene, lights, bounces=2, albedo=args.albedo, progress=False).at(points, normals)

    load = os.getloadavg()[0]
    ours_seconds, ours = best_of(args.repeat, solve)
    load = max(load, os.getloadavg()[0])
    p, n = points.double().numpy(), normals.double().numpy()
    ours = ours.double().numpy()
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, albedo=args.albedo, light_lift=0.0, efficacy=1.0)
    params = (rtrace_no_cache(2048) if args.no_cache else RTRACE_AB2 + ["-n", str(os.cpu_count() or 1)])
    with tempfile.TemporaryDirectory() as scratch:
        theirs, theirs_seconds, theirs_load = radiance_values(rad, p, n, params, args.radiance_cache or scratch)
    distance = edge_distance(scene, p, surface_plane(scene, points, normals).numpy())
    bright = (theirs > 0.05 * theirs.max()) & ~enclosed(scene, p, n)
    groups = {"interior": bright & (distance >= 0.1), "near edges": bright & (distance >= 5e-4) & (distance < 0.1)}
    report = {"scene": args.scene, "points": len(p), "albedo": args.albedo, "radiance": " ".join(params),
              "torchlight_seconds": ours_seconds, "torchlight_load_average": load, "radiance_seconds": theirs_seconds,
              "radiance_load_average": theirs_load, "ratio": theirs_seconds / ours_seconds, "cpus": os.cpu_count(),
              "date": time.strftime("%Y-%m-%d %H:%M"), "groups": {}}
    print(f"two bounces at rho = {args.albedo} on '{args.scene}', {len(p)} points: torchlight {ours_seconds:.2f} s "
          f"(best of {args.repeat}, load average {load:.1f}), Radiance {theirs_seconds:.1f} s (load average "
          f"{theirs_load:.1f} at its end): {report['ratio']:.0f}x faster")
    for name, keep in groups.items():
        rel = (ours[keep] - theirs[keep]) / theirs[keep]
        report["groups"][name] = {"points": int(keep.sum()), "median_signed": float(np.median(rel)),
                                  "median_abs": float(np.median(np.abs(rel))), "mean_abs": float(np.abs(rel).mean()),
                                  "p95_abs": float(np.percentile(np.abs(rel), 95))}
        g = report["groups"][name]
        print(f"  {name:<11} {g['points']:>6} points: median signed {100 * g['median_signed']:+.2f} %, median |d| "
              f"{100 * g['median_abs']:.2f} %, mean |d| {100 * g['mean_abs']:.2f} %, p95 {100 * g['p95_abs']:.2f} %")
    write_json(report, args.json or os.path.join("bench_results", f"simulate_vs_radiance_{args.scene}.json"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

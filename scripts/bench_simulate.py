#!/usr/bin/env python
"""Benchmark of forward simulation on a paper-scale built-in scene: direct light and full interreflection.

    python scripts/bench_simulate.py [--scene teaser|floor] [--albedo 0.7] [--bounces 50] [--repeat 3]
                                     [--json bench_results/simulate_teaser.json]
    python scripts/bench_simulate.py --against-radiance 2000 [--scene partition] [--albedo 0.5]

Prints a table (seconds, peak memory, bounces, the residual reached, energy accounting) and writes JSON.
Timings are the best of --repeat runs. ``--against-radiance N`` instead times two bounces at N surface
points against Radiance on the same points (rtrace -I -ab 2 -ad 2048 -as 1024 -aa 0.05 -ar 256, one
process per core) and prints the speed ratio and the differences (points 10 cm from any edge of the
room's box, above 5 % of the brightest).
"""
import argparse
import os
import platform
import resource
import sys
import time

import torch

from _report import write_json
from torchlight.scene import scenes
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
    import numpy as np

    from torchlight.forward.lights import Lights
    from torchlight.inverse.sampling import uniform_surface_points
    from torchlight.io.radiance import rtrace_irradiance, scene_to_rad

    built = scenes.get(args.scene)
    scene = Scene.from_mesh(built.mesh)
    lights = Lights.create(built.lights.position + 1e-3 * built.lights.normal, built.lights.normal, built.lights.power,
                           built.lights.size)  # off the ceiling, for Radiance
    points, normals = uniform_surface_points(scene, args.against_radiance, seed=3)
    t = time.perf_counter()
    sim = simulate(scene, lights, bounces=2, albedo=args.albedo, progress=False)
    ours = sim.at(points, normals).double().numpy()
    ours_seconds = time.perf_counter() - t
    p, n = points.double().numpy(), normals.double().numpy()
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, albedo=args.albedo, light_lift=0.0, efficacy=1.0)
    t = time.perf_counter()
    theirs = rtrace_irradiance(rad, p + 1e-3 * n, n, params=RTRACE_AB2 + ["-n", str(os.cpu_count() or 1)])
    theirs_seconds = time.perf_counter() - t
    lo, hi = scene.bounds
    keep = ((np.minimum(p - lo, hi - p) > 0.1).sum(1) >= 2) & (theirs > 0.05 * theirs.max())
    rel = (ours[keep] - theirs[keep]) / theirs[keep]
    report = {"scene": args.scene, "points": len(p), "compared": int(keep.sum()), "albedo": args.albedo,
              "torchlight_seconds": ours_seconds, "radiance_seconds": theirs_seconds,
              "ratio": theirs_seconds / ours_seconds, "median_signed": float(np.median(rel)),
              "mean_abs": float(np.abs(rel).mean()), "p95_abs": float(np.percentile(np.abs(rel), 95)),
              "cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d")}
    print(f"two bounces at rho = {args.albedo} on '{args.scene}', {len(p)} points: torchlight {ours_seconds:.2f} s, "
          f"Radiance {theirs_seconds:.1f} s: {report['ratio']:.0f}x faster")
    print(f"difference at {keep.sum()} points away from edges: median signed {100 * report['median_signed']:+.2f} %, "
          f"mean |d| {100 * report['mean_abs']:.2f} %, p95 {100 * report['p95_abs']:.2f} %")
    write_json(report, args.json or os.path.join("bench_results", f"simulate_vs_radiance_{args.scene}.json"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

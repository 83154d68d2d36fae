#!/usr/bin/env python
"""Benchmark of forward simulation on a paper-scale built-in scene: direct light and full interreflection.

    python scripts/bench_simulate.py [--scene teaser|floor] [--albedo 0.7] [--bounces 50] [--repeat 3]
                                     [--json bench_results/simulate_teaser.json]

Prints a table (seconds, peak memory, bounces, the residual reached, energy accounting) and writes JSON.
Timings are the best of --repeat runs.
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
    parser.add_argument("--scene", default="teaser", choices=["teaser", "floor", "office", "room"])
    parser.add_argument("--albedo", type=float, default=0.7)
    parser.add_argument("--bounces", type=int, default=50, help="most bounces for the full solve (tolerance stops it)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()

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


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python
"""Benchmark of painted intents: torchlight against the dense candidate grid + NNLS and greedy selection.

    python scripts/bench_intent.py [--intents office,gallery,...] [--seeds 0] [--repeat 2]
                                   [--json bench_results/intent.json]

Every built-in paint spec (torchlight.examples.specs.SPECS) on its scene, with no --power and no
per-case setting: torchlight's `locate` (its default mount: ceilings, walls from 1.8 m, the spec's mid-air
stack) against two baselines computed in the same run on the same mount and the same painted texels:

- dense: every texel of the mount on a 0.4 m grid is a candidate luminaire, powers by the intent's
  non-negative least squares (bounds as squared hinges);
- greedy: candidates from that grid added one at a time, each the one that lowers the error most, until
  within 5 % of the dense error: its light count is the *knee*.

Columns: painted-area relative RMSE, share of the painted area within ±20 % (and inside its bounds),
lights, total power, seconds; then whether torchlight meets the acceptance bounds (error <= 1.1 x dense,
lights <= 2 x knee, every light on the mount, faster than dense). With several --seeds torchlight runs
once per seed (the baselines do not depend on it). Times are the best of --repeat runs of each (the
machine's own noise is larger than some of the differences). Table on stdout, JSON on disk.
"""
import argparse
import os
import platform
import sys
import time

import torch

from _report import best_of, write_json
from torchlight.forward.direct import irradiance
from torchlight.examples.specs import SPECS
from torchlight.intent.paint import PaintSpec
from torchlight.inverse.baseline import candidate_columns, dense, greedy, grid_candidates
from torchlight.scene.lookup import texel_faces
from torchlight.inverse.locate import locate
from torchlight.inverse.mounts import make_mount
from torchlight.inverse.sampling import texel_points
from torchlight.examples import scenes
from torchlight.scene import Scene


def painted_share(fit, model) -> float:
    """Share of the painted area within ±20 % of its level and inside its bounds."""
    ok = fit.intent.meets(model, 0.2)
    return float((fit.area * ok).sum() / (fit.area * fit.intent.painted).sum())


def on_mount(scene, mount, lights) -> bool:
    """Every light within a texel of a mount texel centre of its own plane; in a mid-air stack (a voting
    volume: refinement moves a pendant's height freely between its slices) within a texel of one across,
    at a height inside the stack."""
    atlas = scene.atlas
    for k in range(len(lights)):
        plane = int(lights.plane[k])
        stack = scene.stack_of(plane)
        planes = stack or [plane]
        own = mount.texels & torch.isin(atlas.texel_plane, torch.tensor(planes, device=atlas.texel_plane.device))
        if not bool(own.any()):
            return False
        centres, position = atlas.centre[own], lights.position[k]
        if stack is not None:
            up = torch.as_tensor(scene.up, dtype=centres.dtype, device=centres.device)
            heights, height = scene.planes.origin[stack] @ up, float(position @ up)
            if not float(heights.min()) - 1e-4 <= height <= float(heights.max()) + 1e-4:
                return False
            centres, position = centres - (centres @ up)[:, None] * up, position - height * up  # across only
        if float((centres - position).norm(dim=1).min()) > atlas.texel:
            return False
    return True


def run_intent(name: str, seeds: list[int], repeat: int) -> dict:
    spec = SPECS[name]
    built = scenes.get(spec["scene"])
    scene = Scene.from_mesh(built.mesh)
    if "midair" in spec:
        scene.add_midair_stack(*(float(x) for x in spec["midair"].split(":")))
    target = PaintSpec(scene, {k: v for k, v in spec.items() if k not in ("scene", "midair")}, where=f"builtin:{name}")
    texel_faces(scene)  # the scene's face under each texel: cached on it, like its raycaster

    def dense_baseline():  # from the same start as torchlight: the scene and the spec
        fit = texel_points(scene, target, painted_only=True)
        mount = make_mount(scene)
        candidates = grid_candidates(scene, mount)
        columns = candidate_columns(scene, fit, candidates)
        return fit, mount, candidates, columns, dense(fit, candidates, columns)

    seconds, (fit, mount, candidates, columns, dense_result) = best_of(repeat, dense_baseline)
    dense_result.seconds = seconds
    greedy_result = greedy(fit, candidates, columns, stop_error=1.05 * dense_result.error)

    runs = []
    for seed in seeds:
        seconds, result = best_of(repeat, lambda: locate(scene, target, progress=False, seed=seed))
        model = irradiance(fit.position, fit.normal, result.lights, scene=scene, progress=False) \
            if len(result.lights) else torch.zeros(len(fit))
        runs.append({"seed": seed, "error": fit.intent.relative_error(model, fit.area), "share": painted_share(fit, model),
                     "lights": len(result.lights), "power": float(result.lights.power.sum()), "seconds": seconds,
                     "on_mount": on_mount(scene, mount, result.lights),
                     "standard_power": result.params.power,
                     "positions": result.lights.position.tolist(), "powers": result.lights.power.tolist()})
    baselines = {}
    for key, b in (("dense", dense_result), ("greedy", greedy_result)):
        model = columns[:, :0].sum(1) if len(b.lights) == 0 else irradiance(fit.position, fit.normal, b.lights, scene=scene,
                                                                            progress=False)
        baselines[key] = {"error": b.error, "share": painted_share(fit, model), "lights": len(b.lights),
                          "power": float(b.lights.power.sum()), "seconds": b.seconds}
    baselines["greedy"]["curve"] = greedy_result.curve
    baselines["dense"]["candidates"] = len(candidates)
    for run in runs:
        run["meets"] = {"error": run["error"] <= 1.1 * dense_result.error,
                        "lights": run["lights"] <= 2 * len(greedy_result.lights),
                        "mount": run["on_mount"], "faster": run["seconds"] < dense_result.seconds}
    return {"intent": name, "scene": spec["scene"], "description": spec["description"], "painted_texels": len(fit),
            "torchlight": runs, **baselines}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--intents", default=",".join(SPECS), help=f"comma-separated, from {', '.join(SPECS)}")
    parser.add_argument("--seeds", default="0", help="seeds of torchlight's vote points: 0, or 0-9, or 0,3,7")
    parser.add_argument("--repeat", type=int, default=2, help="time the best of this many runs of each method (2)")
    parser.add_argument("--json", default="bench_results/intent.json")
    args = parser.parse_args()
    names = [n for n in args.intents.split(",") if n]
    unknown = [n for n in names if n not in SPECS]
    if unknown:
        sys.exit(f"unknown intent(s) {', '.join(unknown)}; choose from {', '.join(SPECS)}")
    if "-" in args.seeds:
        a, b = (int(x) for x in args.seeds.split("-"))
        seeds = list(range(a, b + 1))
    else:
        seeds = [int(x) for x in args.seeds.split(",")]
    torch.set_num_threads(os.cpu_count() or 1)

    rows = []
    header = (f"{'intent':14s} {'method':11s} {'RMSE':>7s} {'±20%':>6s} {'lights':>6s} {'flux lm':>9s} {'time s':>7s}  bounds")
    print(header)
    print("-" * len(header))
    for name in names:
        row = run_intent(name, seeds, max(1, args.repeat))
        rows.append(row)
        for run in row["torchlight"]:
            verdict = ", ".join(k for k, ok in run["meets"].items() if not ok)
            method = f"torchlight s{run['seed']}" if len(seeds) > 1 else "torchlight"
            print(f"{name:14s} {method:11s} {100 * run['error']:6.2f}% "
                  f"{100 * run['share']:5.1f}% {run['lights']:6d} {run['power']:9.0f} {run['seconds']:7.2f}  "
                  f"{'ok' if not verdict else 'MISSES ' + verdict}")
        for key in ("dense", "greedy"):
            b = row[key]
            print(f"{'':14s} {key:11s} {100 * b['error']:6.2f}% {100 * b['share']:5.1f}% {b['lights']:6d} {b['power']:9.0f} "
                  f"{b['seconds']:7.2f}" + (f"  ({b['candidates']} candidates)" if key == "dense" else "  (knee)"))
        sys.stdout.flush()
    met = all(all(r["meets"].values()) for row in rows for r in row["torchlight"])
    print(f"\nall bounds met: {'yes' if met else 'no'} ({len(rows)} intents x {len(seeds)} seeds)")
    write_json({"machine": platform.platform(), "cpus": os.cpu_count(), "torch": torch.__version__,
                "date": time.strftime("%Y-%m-%d"), "seeds": seeds, "intents": rows, "all_met": met}, args.json)


if __name__ == "__main__":
    main()

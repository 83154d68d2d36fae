#!/usr/bin/env python
"""Round trips over vote-point seeds: does every seed find the same lights?

    python scripts/round_trip_seeds.py [--seeds 0-9] [--cases "office 4 lights,dining stack"]
                                       [--json bench_results/round_trip_seeds.json]

The round-trip test scenes (tests/test_locate.py, test_powers.py): targets simulated from known lights,
located at the standard power (100 W) and with none given (``auto``: the power sweep), once per seed of
the vote points. A run *holds* when it finds every light and nothing else (one-to-one within 15 cm),
the median distance is at most 2 cm, and (mixed powers) every power within 10 %. Table on stdout (one
row per case: how many seeds hold, the worst median and largest distance, the seeds that miss), JSON on
disk with every run.
"""
import argparse
import os
import platform
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the checkout: tests.matching

from _report import write_json  # noqa: E402
from tests.matching import match, power_errors  # noqa: E402
from torchlight.forward.simulated import SimulatedTarget  # noqa: E402
from torchlight.inverse.locate import locate  # noqa: E402
from torchlight.examples import scenes  # noqa: E402
from torchlight.scene import Scene  # noqa: E402


def office(lights_name: str, midair=None):
    def build():
        scene = Scene.from_mesh(scenes.office().mesh)
        for z in midair or []:
            scene.add_midair_plane(z)
        return scene, scenes.office_light_sets()[lights_name]
    return build


def dining_stack():
    built = scenes.dining()
    scene = Scene.from_mesh(built.mesh)
    scene.add_midair_stack(2.0, 3.0, 0.1)
    return scene, built.lights


# name -> (scene and truth, standard powers to run at: 100 W and/or the sweep)
CASES = {
    "office 1 light": (office("1 light"), [100.0, None]),
    "office 4 lights": (office("4 lights"), [100.0, None]),
    "office 8 lights": (office("8 lights"), [100.0, None]),
    "office 3 pendants": (office("3 pendants", [2.3]), [100.0, None]),
    "office mixed powers": (office("mixed powers"), [100.0, None]),
    "office 6 mixed powers": (office("6 mixed powers"), [100.0, None]),
    "dining stack": (dining_stack, [100.0]),
}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", default="0-9", help="0-9, or 0,3,7")
    parser.add_argument("--cases", default=",".join(CASES), help=f"comma-separated, from {', '.join(CASES)}")
    parser.add_argument("--json", default="bench_results/round_trip_seeds.json")
    args = parser.parse_args()
    if "-" in args.seeds:
        a, b = (int(x) for x in args.seeds.split("-"))
        seeds = list(range(a, b + 1))
    else:
        seeds = [int(x) for x in args.seeds.split(",")]
    names = [n.strip() for n in args.cases.split(",") if n.strip()]
    unknown = [n for n in names if n not in CASES]
    if unknown:
        sys.exit(f"unknown case(s) {', '.join(unknown)}; choose from {', '.join(CASES)}")
    torch.set_num_threads(int(os.environ.get("OMP_NUM_THREADS", 0)) or os.cpu_count() or 1)

    header = f"{'case':24s} {'power':>6s} {'hold':>6s} {'median cm':>10s} {'largest cm':>11s} {'power err':>10s}  misses"
    print(header)
    print("-" * len(header))
    rows = []
    for name in names:
        build, powers = CASES[name]
        scene, truth = build()
        target = SimulatedTarget(scene, truth)
        mixed = bool((truth.power != truth.power[0]).any())
        for power in powers:
            runs = []
            for seed in seeds:
                t = time.perf_counter()
                result = locate(scene, target, power, progress=False, seed=seed)
                seconds = time.perf_counter() - t
                recall, precision, distances = match(truth, result.lights)
                power_error = power_errors(truth, result.lights)
                median = float(np.median(distances)) if len(distances) else float("inf")
                holds = bool(recall == 1 and precision == 1 and median <= 0.02
                             and (not mixed or float(power_error.max(initial=0.0)) <= 0.10))
                runs.append({"seed": seed, "holds": holds, "recall": float(recall), "precision": float(precision),
                             "median_m": median, "largest_m": float(distances.max(initial=0.0)),
                             "power_error": float(power_error.max(initial=0.0)), "lights": len(result.lights),
                             "standard_power": result.params.power, "seconds": seconds})
            misses = [r["seed"] for r in runs if not r["holds"]]
            label = "auto" if power is None else f"{power:.0f}"
            print(f"{name:24s} {label:>6s} {len(runs) - len(misses):3d}/{len(runs):<2d} "
                  f"{100 * max(r['median_m'] for r in runs):10.2f} {100 * max(r['largest_m'] for r in runs):11.2f} "
                  f"{100 * max(r['power_error'] for r in runs):9.1f}%  {', '.join(map(str, misses)) or '-'}")
            sys.stdout.flush()
            rows.append({"case": name, "power": label, "runs": runs})
    held = all(r["holds"] for row in rows for r in row["runs"])
    print(f"\nevery seed holds: {'yes' if held else 'no'}")
    write_json({"machine": platform.platform(), "cpus": os.cpu_count(), "torch": torch.__version__,
                "date": time.strftime("%Y-%m-%d"), "seeds": seeds, "cases": rows, "all_hold": held}, args.json)


if __name__ == "__main__":
    main()

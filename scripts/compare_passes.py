#!/usr/bin/env python
"""Single pass vs residual voting vs residual voting + refinement (with each light's power fitted, and
with all at the standard power), on the office round trips.

    python scripts/compare_passes.py [--json bench_results/compare_passes.json]

Targets are the direct-light simulation of known lights (torchlight.examples.scenes.office_light_sets: 100 W, and
50 / 100 / 200 W in the mixed sets), located at a standard power of 100 W;
found lights are matched one-to-one to the true ones (Hungarian, within 15 cm). Prints a table and
writes JSON.
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the checkout: tests.matching

from _report import write_json  # noqa: E402
from tests.matching import pairs, power_errors  # noqa: E402
from torchlight.examples import scenes  # noqa: E402
from torchlight.inverse.locate import locate  # noqa: E402
from torchlight.scene import Scene  # noqa: E402
from torchlight.forward.simulated import SimulatedTarget  # noqa: E402

# The paper's single pass: every peak above the threshold is a light of the standard power.
MODES = {"single pass": dict(passes=1, refine=False, fit_power=False),
         "single pass, thr 0.5": dict(passes=1, refine=False, threshold=0.5, fit_power=False),
         "residual voting": dict(refine=False), "residual + refinement": dict(),
         "same power (paper)": dict(fit_power=False)}


def match(truth, found, radius=0.15):
    """:func:`tests.matching.match` summed up for a table: recall, precision, the hits' median distance (m)
    and their largest relative power error (NaN without a hit)."""
    if len(truth) == 0 or len(found) == 0:
        return 0.0, 0.0, float("nan"), float("nan")
    _, _, distance = pairs(truth.position, found.position)
    hit = distance <= radius
    if not hit.any():
        return 0.0, 0.0, float("nan"), float("nan")
    power_error = power_errors(truth, found, radius).max()
    return hit.sum() / len(truth), hit.sum() / max(1, len(found)), float(np.median(distance[hit])), float(power_error)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", default=os.path.join("bench_results", "compare_passes.json"))
    args = parser.parse_args()
    rows = []
    print(f"{'case':<16}{'mode':<24}{'found':>6}{'recall':>8}{'precision':>11}{'median cm':>11}{'power err':>11}{'time s':>8}")
    for name, truth in scenes.office_light_sets().items():
        scene = Scene.from_mesh(scenes.office().mesh)
        if name == "3 pendants":
            scene.add_midair_plane(2.3)
        target = SimulatedTarget(scene, truth)
        for mode, options in MODES.items():
            t = time.perf_counter()
            result = locate(scene, target, 100.0, progress=False, **options)
            seconds = time.perf_counter() - t
            recall, precision, median, power_error = match(truth, result.lights)
            rows.append(dict(case=name, mode=mode, found=len(result.lights), recall=recall, precision=precision,
                             median_m=median, largest_power_error=power_error, seconds=seconds))
            print(f"{name:<16}{mode:<24}{len(result.lights):>6}{recall:>8.0%}{precision:>11.0%}{100 * median:>11.2f}"
                  f"{100 * power_error:>10.1f}%{seconds:>8.2f}")
    write_json(rows, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python
"""Exact iso-lines vs the paper's deformed ellipses (from the vote table, and fitted per vote), on the
voting round trips (office, 1 / 4 / 8 ceiling lights and 3 pendants under a mid-air plane) and the
paper-scale teaser.

    python scripts/compare_contours.py [--json bench_results/compare_contours.json]

Targets are the direct-light simulation of known 100 W lights, located at a standard power of 100 W;
found lights are matched one-to-one to the true ones (Hungarian, within 15 cm). Prints a table (time:
the whole locate, and the contour kernel's share of it) and writes JSON.
"""
import argparse
import os
import sys
import time


from _report import write_json
from compare_passes import match
from torchlight.examples import scenes
from torchlight.inverse.locate import locate
from torchlight.ops import CONTOUR_MODES
from torchlight.scene import Scene
from torchlight.forward.simulated import SimulatedTarget


def cases():
    office = scenes.office()
    for name, truth in scenes.office_light_sets().items():
        if name in ("1 light", "4 lights", "8 lights", "3 pendants"):
            scene = Scene.from_mesh(office.mesh)
            if name == "3 pendants":
                scene.add_midair_plane(2.3)
            yield f"office, {name}", scene, truth
    teaser = scenes.teaser()
    yield "teaser", Scene.from_mesh(teaser.mesh), teaser.lights


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", default=os.path.join("bench_results", "compare_contours.json"))
    args = parser.parse_args()
    rows = []
    print(f"{'case':<22}{'contour':<13}{'found':>6}{'recall':>8}{'precision':>11}{'median cm':>11}{'time s':>8}"
          f"{'raster s':>10}")
    for name, scene, truth in cases():
        target = SimulatedTarget(scene, truth)
        target.at_texels(scene)  # the target's own simulation stays out of the timings
        for mode in CONTOUR_MODES:
            t = time.perf_counter()
            result = locate(scene, target, 100.0, contour=mode, progress=False)
            seconds = time.perf_counter() - t
            recall, precision, median, _ = match(truth, result.lights)
            raster = result.timings["culling + contour raster"]
            rows.append(dict(case=name, contour=mode, found=len(result.lights), recall=recall, precision=precision,
                             median_m=median, seconds=seconds, contour_seconds=raster))
            print(f"{name:<22}{mode:<13}{len(result.lights):>6}{recall:>8.0%}{precision:>11.0%}{100 * median:>11.2f}"
                  f"{seconds:>8.2f}{raster:>10.2f}")
    write_json(rows, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

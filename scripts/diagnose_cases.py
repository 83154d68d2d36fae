#!/usr/bin/env python
"""`diagnose` on the built-in scenes at a quarter, one and four times their lights' power.

    python scripts/diagnose_cases.py [--skip-floor] [--json bench_results/diagnose_cases.json]

Targets are the direct-light simulation of each scene's own lights (100 W, the office's mixed set
200 / 50 / 100 W judged against 100 W). Prints the reach and power factor of every run and whether the
verdict is the expected one (too small, fine, too large), and writes JSON.
"""
import argparse
import os
import sys
import time

from _report import write_json
from torchlight.examples import scenes
from torchlight.inverse.diagnose import diagnose
from torchlight.scene import Scene
from torchlight.forward.simulated import SimulatedTarget

EXPECTED = {0.25: "too small", 1.0: "fine", 4.0: "too large"}


def cases(skip_floor: bool):
    office = scenes.office()
    sets = scenes.office_light_sets()
    room = scenes.room()
    yield "room, 2 lights", Scene.from_mesh(room.mesh), room.lights
    for name, label in (("1 light", "office, 1 light"), ("4 lights", "office, 4 lights"), ("8 lights", "office, 8 lights"),
                        ("3 pendants", "office, 3 pendants (mid-air 2.3 m)"), ("mixed powers", "office, 200/50/100 W")):
        scene = Scene.from_mesh(office.mesh)
        if name == "3 pendants":
            scene.add_midair_plane(2.3)
        yield label, scene, sets[name]
    teaser = scenes.teaser()
    yield "teaser, 6 lights", Scene.from_mesh(teaser.mesh), teaser.lights
    dining = scenes.dining()
    scene = Scene.from_mesh(dining.mesh)
    scene.add_midair_plane(2.5)
    yield "dining, 3 pendants (mid-air 2.5 m)", scene, dining.lights
    if not skip_floor:
        floor = scenes.floor()
        yield "floor, 20 lights", Scene.from_mesh(floor.mesh), floor.lights


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--skip-floor", action="store_true", help="leave out the 20-light floor (about 2 minutes)")
    parser.add_argument("--json", default=os.path.join("bench_results", "diagnose_cases.json"))
    args = parser.parse_args()
    rows, wrong = [], 0
    print(f"{'scene':<36}{'x power':>8}{'reach':>8}{'factor':>8}  {'verdict':<11}{'time s':>7}")
    for name, scene, truth in cases(args.skip_floor):
        target = SimulatedTarget(scene, truth)
        for factor, expected in EXPECTED.items():
            t = time.perf_counter()
            d = diagnose(scene, target, 100.0 * factor, progress=False)
            seconds = time.perf_counter() - t
            ok = d.verdict == expected
            wrong += not ok
            rows.append(dict(scene=name, factor=factor, power=100.0 * factor, reach=d.reach, power_factor=d.power_factor,
                             verdict=d.verdict, expected=expected, seconds=seconds))
            print(f"{name:<36}{factor:>8g}{d.reach:>8.2f}{d.power_factor:>8.2f}  {d.verdict:<11}{seconds:>7.1f}"
                  f"{'' if ok else '  expected ' + expected}")
    print(f"{len(rows) - wrong} of {len(rows)} verdicts as expected")
    write_json(rows, args.json)
    return 0 if wrong == 0 else 1


if __name__ == "__main__":
    sys.exit(main())

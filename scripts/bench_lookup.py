#!/usr/bin/env python
"""Benchmark of looking a painted intent up at arbitrary surface points (what every locate does at its
vote points, and a vertex or face target at every point it is asked about).

    python scripts/bench_lookup.py [--specs teaser,office,...] [--repeat 3] [--json bench_results/lookup.json]

Each built-in paint spec (torchlight.examples.specs.SPECS) on its scene, looked up with
``PaintSpec.intent_at`` at every covered texel centre, as free points: each point's surface plane is told
from its position and normal (:func:`torchlight.scene.lookup.surface_plane`), then its face.
Best of --repeat runs; the painted count and the sum of the levels show that two versions agree.
Table on stdout, JSON on disk.
"""
import argparse
import os
import platform
import sys
import time

from _report import best_of, write_json
from torchlight.cli.arguments import add_midair
from torchlight.examples.specs import SPECS
from torchlight.intent.load import load_target
from torchlight.examples import scenes
from torchlight.scene import Scene


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--specs", default=",".join(SPECS), help="comma-separated built-in paint specs")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", default=os.path.join("bench_results", "lookup.json"))
    args = parser.parse_args()
    names = [name for name in args.specs.split(",") if name]
    unknown = [name for name in names if name not in SPECS]
    if unknown:
        print(f"bench_lookup: unknown paint spec(s) {', '.join(unknown)}; choose from {', '.join(SPECS)}", file=sys.stderr)
        return 2
    rows = []
    print(f"{'spec':<16}{'points':>9}{'painted':>9}{'level sum':>20}{'seconds':>10}")
    for name in names:
        spec = SPECS[name]
        scene = Scene.from_mesh(scenes.get(spec["scene"]).mesh)
        add_midair(scene, [spec["midair"]] if "midair" in spec else [])
        target = load_target(f"builtin:{name}", scene)
        _, centre, normal = scene.texel_points()
        best, intent = best_of(args.repeat, lambda: target.intent_at(centre, normal))
        painted, level = int(intent.painted.sum()), float(intent.level.nan_to_num(0.0).double().sum())
        rows.append({"spec": name, "scene": spec["scene"], "points": len(centre), "painted": painted,
                     "level_sum": level, "seconds": best})
        print(f"{name:<16}{len(centre):>9}{painted:>9}{level:>20.7g}{best:>10.3f}")
    write_json({"rows": rows, "repeat": args.repeat, "date": time.strftime("%Y-%m-%d"), "cpus": os.cpu_count(),
                "machine": f"{platform.machine()} {platform.processor() or ''}".strip()}, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python
"""Benchmark of reading a calculation grid (a samples CSV), what every `locate --target GRID.csv` does first.

    python scripts/bench_read.py [--scenes teaser,floor] [--repeat 5] [--json bench_results/read.json]

For each built-in scene, its known lights' direct light at every covered 10 cm texel is written as
``samples.csv`` (as ``torchlight simulate`` writes it) and read back with
:func:`torchlight.intent.targets.read_points_csv`, whose plain rows go through the one-pass reader
(:func:`torchlight.ops.csv_numbers`); numpy's reader, which it falls back on, is timed on the same body
alongside. Best of --repeat runs each; whether the two give the same doubles is printed. Table on
stdout, JSON on disk.
"""
import argparse
import os
import platform
import sys
import tempfile
import time

import numpy as np

from _report import best_of, write_known_lights_grid, write_json
from torchlight.intent.samples import _parse_columns, read_points_csv
from torchlight.examples import scenes


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenes", default="teaser,floor", help="comma-separated built-in scenes")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", default=os.path.join("bench_results", "read.json"))
    args = parser.parse_args()
    names = [name for name in args.scenes.split(",") if name]
    unknown = [name for name in names if name not in scenes.BUILTINS]
    if unknown:
        print(f"bench_read: unknown scene(s) {', '.join(unknown)}; choose from {', '.join(scenes.BUILTINS)}",
              file=sys.stderr)
        return 2
    rows = []
    print(f"{'scene':<10}{'samples':>9}{'MB':>7}{'read_points_csv s':>19}{'numpy reader s':>16}{'same':>6}")
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            path = os.path.join(tmp, f"{name}.csv")
            write_known_lights_grid(scenes.get(name), path)
            with open(path, encoding="utf-8") as f:
                body = f.read().partition("\n")[2]
            seconds, read = best_of(args.repeat, lambda: read_points_csv(path))
            numpy_seconds, by_numpy = best_of(args.repeat, lambda: _parse_columns(body, list(range(7))))
            fast = np.concatenate([read["points"], read["normals"], read["irradiance"][:, None]], 1)
            # read_points_csv normalises the normals: compare the rest bit for bit, the normals by value.
            same = bool(np.array_equal(fast[:, [0, 1, 2, 6]].view(np.int64), by_numpy[:, [0, 1, 2, 6]].view(np.int64))
                        and np.allclose(fast[:, 3:6], by_numpy[:, 3:6], rtol=0, atol=1e-12))
            size = os.path.getsize(path) / 1e6
            rows.append({"scene": name, "samples": len(fast), "megabytes": size, "read_points_csv_seconds": seconds,
                         "numpy_reader_seconds": numpy_seconds, "same": same})
            print(f"{name:<10}{len(fast):>9}{size:>7.1f}{seconds:>19.3f}{numpy_seconds:>16.3f}{'yes' if same else 'NO':>6}")
    write_json({"rows": rows, "repeat": args.repeat, "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
                "cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d")}, args.json)
    return 0 if all(r["same"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())

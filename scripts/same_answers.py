#!/usr/bin/env python
"""Whether two benchmark JSON files give the same answers: every value equal but the run's times.

    python scripts/same_answers.py BEFORE.json AFTER.json [--ignore KEY ...]

For a change that must not change behaviour (a refactor), run a benchmark (``bench_intent.py``,
``round_trip_seeds.py``, ...) with ``--json`` before and after it and compare. Keys that hold times or
depend on them (``seconds``, ``faster``, ``date``, ``machine``) are skipped. Prints one line per
difference (its path, both values) and exits 1 if there is any, else prints how many values were equal.
"""
from __future__ import annotations

import argparse
import json
import sys

TIMED = {"seconds", "faster", "date", "machine"}


def differences(a, b, path: str, ignore: set[str], out: list[str]) -> int:
    """Appends ``path: a != b`` lines to ``out`` for every value that differs; returns the values compared."""
    if isinstance(a, dict) and isinstance(b, dict):
        compared = 0
        for key in sorted(set(a) | set(b)):
            if key in ignore:
                continue
            if key not in a or key not in b:
                out.append(f"{path}.{key}: only in {'after' if key not in a else 'before'}")
                continue
            compared += differences(a[key], b[key], f"{path}.{key}", ignore, out)
        return compared
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} items before, {len(b)} after")
            return 1
        return sum(differences(x, y, f"{path}[{k}]", ignore, out) for k, (x, y) in enumerate(zip(a, b)))
    if a != b:
        out.append(f"{path}: {a!r} before, {b!r} after")
    return 1


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--ignore", action="append", default=[], help="another key to skip (repeatable)")
    args = parser.parse_args(argv)
    loaded = []
    for name in (args.before, args.after):
        try:
            with open(name, encoding="utf-8") as f:
                loaded.append(json.load(f))
        except (OSError, ValueError) as error:
            print(f"same_answers: error: {name}: {error}", file=sys.stderr)
            return 2
    out: list[str] = []
    compared = differences(*loaded, "", TIMED | set(args.ignore), out)
    for line in out:
        print(line)
    if out:
        print(f"{len(out)} differences in {compared} values")
        return 1
    print(f"the same answers: {compared} values equal ({', '.join(sorted(TIMED | set(args.ignore)))} skipped)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

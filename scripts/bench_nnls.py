#!/usr/bin/env python
"""Benchmark of the intent's non-negative least squares on the largest fit a painted `locate` makes: every
place of the completion's 0.4 m mount grid lit at once, at its decision points (what `locate` prints as
what the mount can reach), for every built-in paint spec.

    python scripts/bench_nnls.py [--intents teaser,gallery] [--repeat 3] [--json bench_results/nnls.json]
    PYTHONPATH=OLD_CHECKOUT python scripts/bench_nnls.py ...   # the fit of an older torchlight

Columns: the grid's places, the points, the places the fit lights, the seconds of the fit as `locate`
makes it (best of --repeat), the same fit solved as fits of up to 48 lights are (afresh: every step of
the active set, and the normal equations at every linearisation from all the points), and, where scipy
is installed, scipy's NNLS of the same weighted squares (for an intent of levels only, where that is
the same fit); then the relative errors the fits reach. Table on stdout, JSON on disk.
"""
import argparse
import math
import os
import platform
import sys
import time
from dataclasses import replace

import torch

from _report import best_of, write_json
from torchlight.cli.arguments import add_midair
from torchlight.forward.direct import irradiance
from torchlight.examples.specs import SPECS
from torchlight.intent.load import load_target
from torchlight.inverse import complete, powers
from torchlight.inverse.baseline import grid_candidates
from torchlight.inverse.problem import prepare
from torchlight.inverse.params import LocateParams
from torchlight.inverse.sampling import decision_points
from torchlight.examples import scenes
from torchlight.scene import Scene


def reach_problem(name: str):
    """The completion's reach fit of paint spec ``name``: ``(columns [D, C] per watt, decision points)``."""
    spec = SPECS[name]
    scene = Scene.from_mesh(scenes.get(spec["scene"]).mesh)
    add_midair(scene, [spec["midair"]] if "midair" in spec else [])
    target = load_target(f"builtin:{name}", scene)
    params = LocateParams(power=1.0)
    problem = prepare(scene, target, density=params.density, seed=params.seed, mounts=params.mounts,
                      fit_points=params.fit_points)
    decide = decision_points(scene, problem.fit, complete.DECISION_POINTS)
    grid = grid_candidates(scene, problem.mount, complete.GRID, params.light_size)
    # Per watt, in the point form, as the completion ranks and reaches.
    unit = replace(grid, size=torch.zeros_like(grid.size), power=torch.ones_like(grid.power))
    columns = irradiance(decide.position, decide.normal, unit, scene=scene, samples_per_side=1, per_light=True,
                         progress=False)
    return columns, decide


def afresh(columns, decide):
    """The fit solved as a small one is: afresh at every active-set step and every linearisation (None
    for a torchlight that solves every fit so, before 2026-12-20: run with its checkout on PYTHONPATH)."""
    if not hasattr(powers, "LARGE_FIT"):
        return None
    saved = powers.LARGE_FIT
    powers.LARGE_FIT = math.inf
    try:
        return powers.intent_powers(columns, decide.intent, decide.area)
    finally:
        powers.LARGE_FIT = saved


def with_scipy(columns, decide):
    """scipy's NNLS of the intent's weighted squares (None without scipy, or where bounds are painted: their
    squared hinges change with the model, and one NNLS is not the same fit)."""
    try:
        from scipy.optimize import nnls
    except ImportError:
        return None
    if not bool(torch.isnan(decide.intent.lower).all() and torch.isnan(decide.intent.upper).all()):
        return None
    goal, omega = decide.intent.linearised(torch.zeros(len(decide), dtype=columns.dtype))
    w = (omega.double() * decide.area.double()).sqrt()
    x, _ = nnls((columns.double() * w[:, None]).numpy(), (goal.double() * w).numpy(), maxiter=50 * columns.shape[1])
    return torch.from_numpy(x).to(columns)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--intents", default=",".join(SPECS), help=f"comma-separated, from {', '.join(SPECS)}")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", default=os.path.join("bench_results", "nnls.json"))
    args = parser.parse_args()
    names = [n.strip() for n in args.intents.split(",") if n.strip()]
    unknown = [n for n in names if n not in SPECS]
    if unknown:
        print(f"--intents: unknown {', '.join(unknown)}; expected some of {', '.join(SPECS)}", file=sys.stderr)
        return 2
    rows = []
    print(f"{'intent':<14}{'places':>7}{'points':>7}{'lit':>6}{'locate s':>10}{'afresh s':>10}{'scipy s':>9}"
          f"{'error':>9}{'afresh':>9}{'scipy':>9}")
    for name in names:
        columns, decide = reach_problem(name)
        error = lambda watts: decide.intent.relative_error(columns @ watts, decide.area)  # noqa: E731
        seconds, watts = best_of(args.repeat, lambda: powers.intent_powers(columns, decide.intent, decide.area))
        seconds_afresh, watts_afresh = best_of(args.repeat, lambda: afresh(columns, decide))
        if watts_afresh is None:  # an older torchlight: its own fit is the afresh one
            seconds_afresh, watts_afresh = seconds, watts
        t = time.perf_counter()
        reference = with_scipy(columns, decide)
        seconds_scipy = time.perf_counter() - t
        row = {"intent": name, "places": columns.shape[1], "points": columns.shape[0], "lit": int((watts > 0).sum()),
               "seconds": seconds, "seconds_afresh": seconds_afresh, "error": error(watts),
               "error_afresh": error(watts_afresh)}
        if reference is not None:
            row.update(seconds_scipy=seconds_scipy, error_scipy=error(reference))
        rows.append(row)
        scipy_s = f"{seconds_scipy:>9.3f}" if reference is not None else f"{'-':>9}"
        scipy_e = f"{100 * row['error_scipy']:>8.3f}%" if reference is not None else f"{'-':>9}"
        print(f"{name:<14}{row['places']:>7}{row['points']:>7}{row['lit']:>6}{seconds:>10.3f}{seconds_afresh:>10.3f}"
              f"{scipy_s}{100 * row['error']:>8.3f}%{100 * row['error_afresh']:>8.3f}%{scipy_e}")
    write_json({"machine": f"{platform.machine()} {platform.processor() or ''}".strip(), "cpus": os.cpu_count(),
                "torch": torch.__version__, "date": time.strftime("%Y-%m-%d %H:%M"), "repeat": args.repeat,
                "intents": rows}, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

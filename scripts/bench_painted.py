#!/usr/bin/env python
"""Benchmark of the painted path in the finished room's light: ``torchlight locate`` on a painted intent
(levels per surface) read as total light, interreflections included (the command's default), timed from
process start to exit, its answer as torchlight reports it and, with ``--radiance``, as Radiance judges it.

    python scripts/bench_painted.py [--cases office,teaser,lipp] [--repeat 3] [--luminaire] [--flux 2500]
                                    [--radiance] [--ad N] [--step N]
                                    [--json bench_results/painted.json]

Cases, each one command run ``--repeat`` times (the median time is the figure):

    office  torchlight locate builtin:office --target builtin:office --out DIR
    teaser  torchlight locate builtin:teaser --target builtin:teaser --out DIR
    lipp    torchlight locate builtin:office --target builtin:office --albedo 0.5 --bounces 2 --out DIR
            (the painted office at uniform reflectance 0.5, two bounces: as the adjoint-light-tracing
            comparison ran it)

``--luminaire`` adds ``--luminaire product.ies`` to every command: ``bench_design``'s closed-form
downlight (``product_ies``) of ``--flux`` lm (2,500). Every command also gets ``--quiet`` (no progress bars).

Times, per case:

* the whole command, from process start to exit (a subprocess), beside ``python -c "import os, torch;
  os._exit(0)"``, torch's import alone, measured once per case (every command pays it first, and it tells
  how busy the machine is that hour);
* the locate inside the command: the whole interreflection loop (every outer pass, the gather, the first
  estimate of the indirect light; ``outer_seconds`` in ``DIR/locate.json``) and its first pass ("1st
  pass": for a painted intent the power sweep, the voting passes, the completion, the powers' fit and a
  simulation), medians of the runs'. The goals are judged on the loop; the whole command (torchlight's
  imports, the scene's build, the report and its pictures besides) is judged apart. A checkout from
  before ``d5ff8c9`` writes no loop seconds: there the whole command less torch's import stands in.

The answer, parsed from the command's stdout (the last run's; every run's is kept in the JSON, and a
note is printed if the runs disagree): lights, total lm, the painted-area error (relative RMSE) and the
share of the painted area within ±20 % from the summary line, and the ``outer pass N`` lines.

``--radiance`` judges each answer by Radiance, independently of torchlight's forward model:
``torchlight export DIR --radiance FILE.rad`` (``--albedo 0.5`` for lipp; else the same class
reflectances as the locate), then ``rtrace -I`` (pyradiance; ``torchlight.io.radiance.rtrace_irradiance``,
which sets RAYPATH) at the painted texels' centres, 1 mm off the surface, x WHITE_EFFICACY (179) for lx;
no ambient cache: ``-ab B -aa 0 -ad AD -as 0 -lw 1e-6 -ds 0.01 -dj 0 -dt 0 -dc 1 -dr 0 -st 0 -u- -n CPUS``,
B = 2 for lipp and 8 for the others. To keep the render under about 2 minutes per case on 2 cores:
office every other texel in each direction (0.2 m, 1,328 painted texels) at -ad 128 (40-80 s measured,
as the machine's load went; on 166 of those points -ad 64, 128 and 512 gave painted-area errors 31.11,
31.09 and 31.04 %), lipp every other texel at -ad 512 (-ab 2 is ~7x cheaper than -ab 8; the -ad of
docs/interreflections.md's no-cache comparison; 27-36 s), teaser every fourth texel (0.4 m, 1,350 of
21,600) at -ad 128 (53 s). ``--step`` and ``--ad`` override them for every case. Radiance's figures use
the intent's own ``relative_error(model, area)`` (area-weighted, bounds as hinges) and ``meets(model,
0.2)``, the definitions of report.json, at the judged texels; beside them is torchlight's own model (a
fresh ``simulate`` of lights.json, read as the report reads it: ``at_texels``) at the same texels, and at
every painted texel as a check against the summary.
With ``--luminaire`` read Radiance's figures with care: for this product's 0.6 m square opening the
exported scene's direct light (``brightdata`` with ``flatcorr`` on the opening) came out 6.8 % below the
same lights exported as a point (median of 400 points; torchlight's square and point agree, median 0.0 %),
so Radiance and torchlight differ by about that much there before any interreflection.

Table and goals on stdout (machine, date, commit, load average named); JSON on disk.
"""
import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time

from _report import write_json

HERE = os.path.dirname(os.path.abspath(__file__))

# name: (mesh, target, extra arguments, bounces the command reads, Radiance's -ab, default texel step, default -ad)
CASES = {
    "office": ("builtin:office", "builtin:office", [], 8, 8, 2, 128),
    "teaser": ("builtin:teaser", "builtin:teaser", [], 8, 8, 4, 128),
    "lipp": ("builtin:office", "builtin:office", ["--albedo", "0.5", "--bounces", "2"], 2, 2, 2, 512),
}
# Issue 41's goals for the painted path (Radiance-judged painted-area error at most, a fraction, or None;
# seconds at most of the interreflection loop, locate.json's outer_seconds)
GOALS = {"office": (None, 3.0), "teaser": (None, 15.0), "lipp": (0.255, 6.0)}

SUMMARY = re.compile(r"^(\d+) light\(s\), (\S+) (\S+)(?: initial)? in all[^;\n]*; painted-area error (\S+) % "
                     r"\(relative RMSE\), (\S+) % of the painted area within ±20 %$", re.M)
OUTER = re.compile(r"^outer pass (\d+): (\d+) lights, forward error with interreflections (-|\S+ %) before, "
                   r"(\S+) % after(?: \((\S+) s\))?$", re.M)


def _timed(command: list[str], cwd: str) -> tuple[float, subprocess.CompletedProcess]:
    t = time.perf_counter()
    run = subprocess.run(command, capture_output=True, text=True, cwd=cwd)
    return time.perf_counter() - t, run


def parse_stdout(text: str) -> dict:
    """The summary line's lights, flux, error and share within ±20 %, and the outer passes."""
    found = SUMMARY.search(text)
    if found is None:
        raise SystemExit("the command's summary line (N light(s), ... painted-area error ...) was not found in:\n"
                         + text)
    passes = [{"pass": int(m[1]), "lights": int(m[2]),
               "error_before": None if m[3] == "-" else float(m[3].rstrip(" %")) / 100,
               "error_after": float(m[4]) / 100, "seconds": None if m[5] is None else float(m[5])}
              for m in OUTER.finditer(text)]
    return {"lights": int(found[1]), "total_flux": float(found[2]), "flux_unit": found[3],
            "error": float(found[4]) / 100, "within": float(found[5]) / 100, "outer_passes": passes}


def judge_by_radiance(name: str, mesh: str, spec: str, extra: list[str], out: str, ab: int, step: int, ad: int,
                      tmp: str) -> dict:
    """Radiance's painted-area error and share within ±20 % of ``out``'s lights at every ``step``-th
    painted texel, beside torchlight's own model at the same texels (and at every painted texel)."""
    import torch

    from torchlight.cli.arguments import mesh_source, surface_albedo
    from torchlight.forward.lights import Lights
    from torchlight.forward.radiosity import simulate
    from torchlight.intent.load import load_target
    from torchlight.intent.report import TOLERANCE, surface_intent
    from torchlight.io.radiance import WHITE_EFFICACY, rtrace_irradiance
    from torchlight.scene import Scene

    rad = os.path.join(tmp, f"{name}.rad")
    albedo_arg = extra[extra.index("--albedo") + 1] if "--albedo" in extra else None
    export = [sys.executable, "-m", "torchlight", "export", out, "--radiance", rad, "--quiet"]
    export += ["--albedo", albedo_arg] if albedo_arg is not None else []
    run = subprocess.run(export, capture_output=True, text=True, cwd=tmp)
    if run.returncode != 0:
        raise SystemExit(f"{name}: export failed:\n{run.stdout}{run.stderr}")

    # The scene, reflectances and intent as the command builds them (its defaults).
    scene = Scene.from_mesh(mesh_source(mesh)[0])
    albedo, _ = surface_albedo(argparse.Namespace(albedo=albedo_arg, reflectance=None), scene, classes=True)
    target = load_target(spec, scene, albedo=albedo)
    intent = surface_intent(scene, target)  # at scene.texel_points()'s texels, mid-air ones weighing nothing
    rc, centre, normal = scene.texel_points()
    area = scene.atlas.texel_area()[rc[:, 0], rc[:, 1]]
    painted = intent.painted
    keep = painted & (rc[:, 0] % step == 0) & (rc[:, 1] % step == 0)
    sub, sub_area = intent.subset(keep), area[keep]
    p, n = centre[keep].double().numpy(), normal[keep].double().numpy()
    params = ["-ab", str(ab), "-aa", "0", "-ad", str(ad), "-as", "0", "-lw", "1e-6", "-ds", "0.01", "-dj", "0",
              "-dt", "0", "-dc", "1", "-dr", "0", "-st", "0", "-u-", "-n", str(os.cpu_count() or 1)]
    with open(rad) as f:
        text = f.read()
    t = time.perf_counter()
    theirs = torch.from_numpy(WHITE_EFFICACY * rtrace_irradiance(text, p + 1e-3 * n, n, params=params))
    render = time.perf_counter() - t

    lights = Lights.from_json(os.path.join(out, "lights.json"))
    t = time.perf_counter()
    simulation = simulate(scene, lights, bounces=CASES[name][3], albedo=albedo, progress=False)
    ours_all = simulation.at_texels(scene)[rc[:, 0], rc[:, 1]].double()
    simulate_seconds = time.perf_counter() - t

    def within(part, model, a):
        return float((a * part.meets(model, TOLERANCE)).sum() / (a * part.painted).sum().clamp_min(1e-30))

    ours = ours_all[keep]
    lit = theirs > 0
    difference = ((ours - theirs).abs()[lit] / theirs[lit]).median().item() if bool(lit.any()) else None
    return {"rad": os.path.basename(rad), "rtrace": " ".join(["rtrace", "-I"] + params), "points": int(keep.sum()),
            "painted_texels": int(painted.sum()), "step": step, "render_seconds": render,
            "error": sub.relative_error(theirs, sub_area), "within": within(sub, theirs, sub_area),
            "mean_lx": float((sub_area * theirs).sum() / sub_area.sum()),
            "torchlight_error": sub.relative_error(ours, sub_area), "torchlight_within": within(sub, ours, sub_area),
            "torchlight_mean_lx": float((sub_area * ours).sum() / sub_area.sum()),
            "torchlight_error_all_texels": intent.relative_error(ours_all, area),
            "torchlight_within_all_texels": within(intent, ours_all, area),
            "median_abs_difference": difference,
            "simulate_seconds": simulate_seconds}


def run_case(name: str, args, tmp: str) -> dict:
    mesh, spec, extra, bounces, ab, step, ad = CASES[name]
    out = os.path.join(tmp, name)
    tail = [mesh, "--target", spec, *extra, *(["--luminaire", "product.ies"] if args.luminaire else [])]
    command = [sys.executable, "-m", "torchlight", "locate", *tail, "--out", out, "--quiet"]
    torch_import, _ = _timed([sys.executable, "-c", "import os, torch; os._exit(0)"], tmp)
    times, loops, firsts, outputs = [], [], [], []
    for _ in range(args.repeat):
        seconds, run = _timed(command, tmp)
        if run.returncode != 0:
            raise SystemExit(f"{name}: the command failed:\n{run.stdout}{run.stderr}")
        times.append(seconds)
        outputs.append(parse_stdout(run.stdout))
        with open(os.path.join(out, "locate.json")) as f:
            summary = json.load(f)
        loops.append(summary.get("outer_seconds"))
        passes = summary.get("outer_passes") or [{}]
        firsts.append(passes[0].get("seconds"))
    with open(os.path.join(out, "report.json")) as f:
        report = json.load(f)
    answer = outputs[-1]
    same = all((o["lights"], o["total_flux"], o["error"]) == (answer["lights"], answer["total_flux"], answer["error"])
               for o in outputs)
    seconds = statistics.median(times)
    measured_loops = [x for x in loops if x is not None]
    result = {
        "case": name, "command": " ".join(["torchlight", "locate", *tail, "--out", "DIR"]),
        "seconds": seconds, "runs_seconds": times, "torch_import_seconds": torch_import,
        "less_import_seconds": seconds - torch_import,
        "loop_seconds": statistics.median(measured_loops) if measured_loops else None, "runs_loop_seconds": loops,
        "first_pass_seconds": statistics.median([x for x in firsts if x is not None]) if any(
            x is not None for x in firsts) else None, "runs_first_pass_seconds": firsts,
        "timings_last_run": summary.get("timings"),
        "locate_json_keys": sorted(summary), "outer_passes_json": summary.get("outer_passes"),
        **answer, "runs_answers": outputs, "runs_agree": same,
        "report": {k: report.get(k) for k in ("error", "within", "total_power", "total_watts")},
    }
    if args.radiance:
        result["radiance"] = judge_by_radiance(name, mesh, spec, extra, out, ab, args.step or step, args.ad or ad, tmp)
    return result


def goal_lines(r: dict) -> list[str]:
    max_error, max_seconds = GOALS[r["case"]]
    yes = lambda ok: "met" if ok else "NOT met"  # noqa: E731
    parts = []
    if max_error is not None:
        rad = r.get("radiance")
        parts.append(f"Radiance-judged error <= {100 * max_error:.1f} %: "
                     + (f"{100 * rad['error']:.1f} % {yes(rad['error'] <= max_error)}" if rad
                        else "not judged (no --radiance)")
                     + f" (torchlight's own {100 * r['error']:.1f} % {yes(r['error'] <= max_error)})")
    locate = r["loop_seconds"] if r["loop_seconds"] is not None else r["less_import_seconds"]
    which = "the interreflection loop, locate.json's outer_seconds" if r["loop_seconds"] is not None else \
        "the whole command less torch's import (locate.json gives no loop time)"
    parts.append(f"<= {max_seconds:g} s: in-command locate ({which}) {locate:.2f} s {yes(locate <= max_seconds)}")
    apart = f"apart: whole command {r['seconds']:.2f} s {yes(r['seconds'] <= max_seconds)}"
    if r["loop_seconds"] is not None:
        less = r["less_import_seconds"]
        apart += f", command less torch's import {less:.2f} s {yes(less <= max_seconds)}"
    return [f"{r['case']} goal: " + "; ".join(parts), f"    {apart}"]


def git_commit() -> str:
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=HERE,
                              check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ":/torchlight"],
                               capture_output=True, text=True, cwd=HERE).stdout.split("\n")
        changed = [line[3:] for line in dirty if line.strip()]
        return head + (f" + uncommitted changes to {', '.join(changed)}" if changed else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", default="office,teaser,lipp")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each command; its median time is reported")
    parser.add_argument("--luminaire", action="store_true", help="add --luminaire product.ies to every command")
    parser.add_argument("--flux", type=float, default=2500.0, help="the --luminaire product's flux, lm")
    parser.add_argument("--radiance", action="store_true", help="judge each answer by Radiance (rtrace -I)")
    parser.add_argument("--ad", type=int, default=None,
                        help="rtrace -ad for every case (default per case: 128, lipp 512)")
    parser.add_argument("--step", type=int, default=None,
                        help="judge every STEP-th texel in each direction (default per case: 2, teaser 4)")
    parser.add_argument("--json", default=os.path.join("bench_results", "painted.json"))
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat: expected at least 1")
    names = args.cases.split(",")
    for name in names:
        if name not in CASES:
            parser.error(f"--cases: unknown case {name!r} ({', '.join(CASES)})")
    commit, date = git_commit(), time.strftime("%Y-%m-%d %H:%M")
    machine = f"{platform.machine()} {platform.processor() or ''}".strip() + f", {os.cpu_count()} CPUs"
    load = os.getloadavg()

    results = []
    with tempfile.TemporaryDirectory() as tmp:
        if args.luminaire:
            sys.path.insert(0, HERE)
            from bench_design import product_ies

            product_ies(os.path.join(tmp, "product.ies"), args.flux)
        for name in names:
            results.append(run_case(name, args, tmp))

    print(f"\n{machine}, {date}, commit {commit}; load average {load[0]:.2f} at the start, "
          f"{os.getloadavg()[0]:.2f} at the end")
    print(f"median of {args.repeat} run(s) of each command, seconds: 'command' from process start to exit; 'torch' "
          "torch's import alone; 'less import' the two's difference; 'loop' the interreflection loop (locate.json's outer_seconds); "
          "'1st pass' the loop's first outer pass")
    head = (f"{'case':<8}{'command':>9}{'torch':>7}{'less import':>13}{'loop':>7}{'1st pass':>11}{'lights':>8}"
            f"{'total lm':>11}{'error':>8}{'within':>8}")
    print("'error', 'within': the command's summary (torchlight's model at every painted texel: relative RMSE, share "
          "within ±20 %)" + ("; 'Radiance': rtrace -I's at the judged texels; 'tl same pts': torchlight's model at "
                            "the same texels; 'points': how many; 'render': rtrace's seconds" if args.radiance else ""))
    if args.radiance:
        head += f"  {'Radiance':>9}{'within':>8}  {'tl same pts':>12}{'within':>8}  {'points':>7}{'render':>8}"
    print(head)
    for r in results:
        loop = "-" if r["loop_seconds"] is None else f"{r['loop_seconds']:.2f}"
        inner = "-" if r["first_pass_seconds"] is None else f"{r['first_pass_seconds']:.2f}"
        line = (f"{r['case']:<8}{r['seconds']:>9.2f}{r['torch_import_seconds']:>7.2f}{r['less_import_seconds']:>13.2f}"
                f"{loop:>7}{inner:>11}{r['lights']:>8}{r['total_flux']:>11.4g}{100 * r['error']:>7.1f}%"
                f"{100 * r['within']:>7.0f}%")
        rad = r.get("radiance")
        if rad:
            line += (f"  {100 * rad['error']:>8.1f}%{100 * rad['within']:>7.0f}%"
                     f"  {100 * rad['torchlight_error']:>11.1f}%{100 * rad['torchlight_within']:>7.0f}%"
                     f"  {rad['points']:>7}{rad['render_seconds']:>7.0f}s")
        print(line)
    print()
    for r in results:
        print(f"{r['case']}: {r['command']}")
        for p in r["outer_passes"]:
            before = "-" if p["error_before"] is None else f"{100 * p['error_before']:.2f} %"
            print(f"  outer pass {p['pass']}: {p['lights']} lights, forward error with interreflections {before} "
                  f"before, {100 * p['error_after']:.2f} % after"
                  + ("" if p["seconds"] is None else f" ({p['seconds']:.2f} s)"))
        if not r["runs_agree"]:
            print("  note: the runs' answers differ: " + "; ".join(
                f"{o['lights']} lights, {o['total_flux']:.4g} lm, {100 * o['error']:.1f} %" for o in r["runs_answers"]))
        rad = r.get("radiance")
        if rad:
            print(f"  Radiance: {rad['rtrace']} at {rad['points']} of {rad['painted_texels']} painted texels (one in "
                  f"{rad['step']} each way), {rad['render_seconds']:.0f} s; area-weighted mean {rad['mean_lx']:.1f} lx "
                  f"(torchlight {rad['torchlight_mean_lx']:.1f} lx), median |difference| "
                  + ("-" if rad["median_abs_difference"] is None else f"{100 * rad['median_abs_difference']:.1f} %")
                  + f"; torchlight at every painted texel: {100 * rad['torchlight_error_all_texels']:.1f} %, "
                  f"{100 * rad['torchlight_within_all_texels']:.0f} % within ±20 % (the summary: "
                  f"{100 * r['error']:.1f} %, {100 * r['within']:.0f} %)")
    print()
    for r in results:
        for line in goal_lines(r):
            print(line)
    write_json({"cases": results, "repeat": args.repeat, "luminaire": args.luminaire,
                "flux": args.flux if args.luminaire else None, "radiance": args.radiance,
                "goals": {k: {"max_radiance_error": e, "max_locate_seconds": s} for k, (e, s) in GOALS.items()},
                "machine": machine, "cpus": os.cpu_count(), "date": date, "commit": commit,
                "load_average": [load[0], os.getloadavg()[0]]}, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

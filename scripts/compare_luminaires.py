#!/usr/bin/env python
"""Painted intents placed with a manufacturer's luminaire against the Lambertian standard light.

    python scripts/compare_luminaires.py [--intents accent,office,...] [--luminaire FILE.ies ...]
                                         [--json bench_results/luminaires.json]

Every built-in paint spec (torchlight.examples.specs.SPECS) on its scene, located with no --power and no
per-case setting three times: with the Lambertian square (the paper's standard light), with a narrow-beam
downlight (I ∝ cos²⁰ γ, half the peak at 15° off the axis) and with a wide one (cos² γ, at 45°), both
written here as IES files (or the --luminaire files given). Per intent and light: the painted-area error
(relative RMSE, bounds as hinges), the share of the painted area within ±20 %, the lights, their total
flux and the seconds; then, per painted region of the spec, its share within ±20 % and its mean, so one
sees where a beam helps. Table on stdout, JSON on disk.
"""
import argparse
import math
import os
import platform
import sys
import tempfile
import time


from _report import write_json
from torchlight.cli.arguments import add_midair
from torchlight.cli.locate import locate_report
from torchlight.forward.luminaire import Luminaire
from torchlight.examples.specs import SPECS
from torchlight.intent.load import load_target
from torchlight.inverse.locate import locate
from torchlight.examples import scenes
from torchlight.scene import Scene

BEAMS = {"narrow": 20.0, "wide": 2.0}  # I = peak · cos^n γ


def downlight_ies(path: str, exponent: float, flux: float = 1000.0) -> None:
    """An IES LM-63-2002 file of a rotationally symmetric downlight I = peak · cos^n γ emitting ``flux`` lm."""
    gamma = [float(g) for g in range(0, 91)]
    peak = flux * (exponent + 1) / (2 * math.pi)
    candela = [peak * math.cos(math.radians(g)) ** exponent for g in gamma]
    numbers = [1, flux, 1.0, len(gamma), 1, 1, 2, 0.0, 0.0, 0.0, 1.0, 1.0, 10.0, *gamma, 0.0, *candela]
    with open(path, "w", encoding="utf-8") as f:
        f.write(f"IESNA:LM-63-2002\n[TEST] cos^{exponent:g} downlight by scripts/compare_luminaires.py\nTILT=NONE\n")
        f.write("\n".join(" ".join(f"{x:.8g}" for x in numbers[k:k + 10]) for k in range(0, len(numbers), 10)) + "\n")


def run(name: str, luminaire) -> dict:
    spec = SPECS[name]
    scene = Scene.from_mesh(scenes.get(spec["scene"]).mesh)
    if "midair" in spec:
        add_midair(scene, [spec["midair"]])
    target = load_target(f"builtin:{name}", scene)
    started = time.perf_counter()
    result = locate(scene, target, None, progress=False, luminaire=luminaire)
    seconds = time.perf_counter() - started
    report, _, _ = locate_report(scene, target, result)
    return {"error": report.error, "within": report.within, "lights": len(result.lights),
            "flux": float(result.lights.power.sum()), "seconds": seconds,
            "regions": [{"name": r.name, "painted": r.painted, "within": r.within, "mean": r.mean} for r in report.regions]}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--intents", default=",".join(SPECS), help=f"comma-separated, from {', '.join(SPECS)}")
    parser.add_argument("--luminaire", action="append", metavar="FILE",
                        help="a luminaire to compare (repeatable; default: a narrow and a wide cos^n downlight)")
    parser.add_argument("--json", default="bench_results/luminaires.json")
    args = parser.parse_args()
    names = [n for n in args.intents.split(",") if n]
    unknown = [n for n in names if n not in SPECS]
    if unknown:
        sys.exit(f"unknown intents {unknown}; choose from {', '.join(SPECS)}")
    folder = tempfile.mkdtemp(prefix="luminaires-")
    files = {os.path.splitext(os.path.basename(p))[0]: p for p in args.luminaire or []}
    if not files:
        for beam, exponent in BEAMS.items():
            files[beam] = os.path.join(folder, f"{beam}.ies")
            downlight_ies(files[beam], exponent)
    kinds = {"lambertian": None, **{beam: Luminaire.from_file(path) for beam, path in files.items()}}
    rows = []
    print(f"{'intent':<13} {'light':<11} {'error':>7} {'within':>7} {'lights':>6} {'flux lm':>9} {'s':>6}")
    for name in names:
        for kind, luminaire in kinds.items():
            row = {"intent": name, "light": kind, **run(name, luminaire)}
            rows.append(row)
            print(f"{name:<13} {kind:<11} {100 * row['error']:>6.1f}% {100 * row['within']:>6.0f}% {row['lights']:>6} "
                  f"{row['flux']:>9.0f} {row['seconds']:>6.1f}", flush=True)
        for region in range(len(rows[-1]["regions"])):
            cells = [f"{r['light']} {100 * r['regions'][region]['within']:.0f} % ({r['regions'][region]['mean']:.0f} lx)"
                     for r in rows[-len(kinds):]]
            first = rows[-1]["regions"][region]
            print(f"    {first['name']} ({first['painted']}): within ±20 %: " + ", ".join(cells))
    write_json({"command": " ".join(["python", *sys.argv]), "machine": platform.processor() or platform.machine(),
                "cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d"), "luminaires": files, "rows": rows}, args.json)


if __name__ == "__main__":
    main()

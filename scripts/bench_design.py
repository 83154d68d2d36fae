#!/usr/bin/env python
"""Benchmark of a lighting design against requirements: the command a designer runs, its compliance,
and the best regular array of the same product enumerated in the same run.

    python scripts/bench_design.py [--scene office] [--spec builtin:office-requirements] [--flux 2500]
                                   [--maintenance 0.8] [--json bench_results/design.json]

Writes one product as an IES file from a closed form (a downlight, I = I0 cos^1.5 γ, 0.6 m square
opening, about ``--flux`` lm, 1 W per 100 lm), then runs, from process start to exit,

    torchlight locate builtin:SCENE --target SPEC --luminaire product.ies --maintenance MF --out DIR

and reads its report: each requirement (required, achieved maintained, pass), the luminaires, total W
and W/m² of floor. Then every regular array of that product up to 8 x 6 on the largest ceiling, at
full output, is judged by the same forward model on the same fit points (the direct light the run
designs with, times MF): the fewest luminaires of an array that meets every requirement. Table on
stdout, JSON on disk.
"""
import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np
import torch

from _report import write_json


def product_ies(path: str, flux: float) -> None:
    """A rotationally symmetric downlight of ``flux`` lm: I = I0 cos^1.5 γ (Φ = 2π I0 / 2.5), 25 W."""
    peak = flux * 2.5 / (2 * math.pi)
    gamma = np.arange(0, 91, 2.5)
    candela = peak * np.cos(np.radians(gamma)) ** 1.5
    numbers = [1, -1, 1, len(gamma), 1, 1, 2, 0.6, 0.6, 0.0, 1, 1, round(flux / 100, 3)]
    numbers += list(gamma) + [0.0] + [round(float(c), 4) for c in candela]
    with open(path, "w") as f:
        f.write("IESNA:LM-63-2002\n[TEST] bench_design's product\n[MANUFAC] torchlight\nTILT=NONE\n")
        text = [f"{x:g}" for x in numbers]
        f.write("\n".join(" ".join(text[k:k + 10]) for k in range(0, len(text), 10)) + "\n")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scene", default="office")
    parser.add_argument("--spec", default="builtin:office-requirements")
    parser.add_argument("--flux", type=float, default=2500.0)
    parser.add_argument("--maintenance", type=float, default=0.8)
    parser.add_argument("--json", default=os.path.join("bench_results", "design.json"))
    args = parser.parse_args()

    from torchlight.forward.direct import irradiance
    from torchlight.forward.luminaire import Luminaire
    from torchlight.intent.load import load_target
    from torchlight.inverse.array import MAX_ACROSS, MAX_ALONG, array_places, ceiling_plane
    from torchlight.inverse.lightset import standard_lights
    from torchlight.inverse.problem import prepare
    from torchlight.examples import scenes
    from torchlight.scene import Scene
    from torchlight.scene.reflectance import CLASSES, surface_classes

    with tempfile.TemporaryDirectory() as tmp:
        ies, out = os.path.join(tmp, "product.ies"), os.path.join(tmp, "design")
        product_ies(ies, args.flux)
        command = [sys.executable, "-m", "torchlight", "locate", f"builtin:{args.scene}", "--target", args.spec,
                   "--luminaire", ies, "--maintenance", f"{args.maintenance:g}", "--out", out, "--quiet"]
        t = time.perf_counter()
        run = subprocess.run(command, capture_output=True, text=True, cwd=tmp)
        seconds = time.perf_counter() - t
        if run.returncode != 0:
            print(run.stdout + run.stderr)
            return 1
        with open(os.path.join(out, "report.json")) as f:
            report = json.load(f)
        with open(os.path.join(out, "locate.json")) as f:
            summary = json.load(f)

        scene = Scene.from_mesh(scenes.get(args.scene).mesh)
        target = load_target(args.spec, scene)
        problem = prepare(scene, target)
        luminaire = Luminaire.from_file(ies)
        judge = problem.requirements_at(problem.fit)
        plane = ceiling_plane(scene, problem.mount)
        arrays = []
        for along in range(1, MAX_ALONG + 1):
            for across in range(1, min(along, MAX_ACROSS) + 1):
                places = array_places(scene, problem.mount, plane, along, across)
                if places is None:
                    continue
                lights = standard_lights(scene, places, torch.full((len(places),), plane),
                                         luminaire.flux * args.maintenance, 0.2, luminaire=luminaire)
                model = irradiance(problem.fit.position, problem.fit.normal, lights, scene=scene, progress=False)
                arrays.append({"rows": along, "columns": across, "luminaires": len(places),
                               "meets": bool(judge.met(model, problem.fit.area)) if judge is not None else None})
    floor = float(scene.mesh.face_areas[surface_classes(scene) == CLASSES.index("floor")].sum())
    meeting = [a for a in arrays if a["meets"]]
    best_array = min(meeting, key=lambda a: a["luminaires"]) if meeting else None
    count, watts = len(report["lights"]), report.get("total_watts")
    result = {"command": " ".join(["torchlight"] + command[3:]).replace(tmp, "."), "seconds": seconds,
              "compliance": report.get("compliance", []), "luminaires": count, "total_watts": watts,
              "watts_per_m2": None if watts is None else watts / floor, "floor_m2": floor,
              "layout": summary.get("layout"), "every_requirement_met": all(r["pass"] for r in report.get("compliance", [])),
              "best_meeting_array": best_array, "arrays_judged": len(arrays),
              "machine": f"{platform.machine()} {platform.processor() or ''}".strip(), "cpus": os.cpu_count(),
              "date": time.strftime("%Y-%m-%d")}
    print(f"design on '{args.scene}' with {args.spec}, one product of {luminaire.flux:.0f} lm, MF {args.maintenance:g}: "
          f"{seconds:.1f} s")
    print(f"{'region':<12}{'requirement':<22}{'achieved':>12}  pass")
    for r in result["compliance"]:
        achieved = "-" if r["achieved"] is None else f"{r['achieved']:.3g}"
        print(f"{r['region']:<12}{r['text']:<22}{achieved:>12}  {'yes' if r['pass'] else 'no'}")
    print(f"luminaires {count} ({result['layout'] or 'free layout'}), "
          + (f"{watts:.0f} W, {watts / floor:.2f} W/m² of {floor:.0f} m² floor" if watts is not None else "watts unknown"))
    print(f"every requirement met: {'yes' if result['every_requirement_met'] else 'no'}")
    print("best regular array meeting every requirement (direct light, maintained): "
          + (f"{best_array['rows']} x {best_array['columns']} = {best_array['luminaires']} luminaires"
             if best_array else f"none of {len(arrays)}"))
    write_json(result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python
"""Benchmark of lighting designs against requirements: the command a designer runs, its compliance,
and the best regular array of the same product enumerated in the same run by the same forward model.
Each command runs ``--repeat`` times (its median time is the figure) beside torch's own import, which
every command pays first and which tells how busy the machine is that hour.

    python scripts/bench_design.py [--cases office,furnished] [--flux 2500] [--maintenance 0.8] [--repeat 3]
                                   [--json bench_results/design.json]

Writes the products as IES files from a closed form (a downlight, I = I0 cos^1.5 γ, 0.6 m square
opening, about ``--flux`` lm, and the catalogue's second of ``--second-flux`` lm, 1 W per 100 lm),
then, per case, runs from process start to exit

    torchlight locate ROOM --target SPEC --luminaire product.ies --maintenance MF --out DIR

with the default reading (the finished room's light: interreflections at the surfaces' reflectances)
and reads its report: each requirement (required, achieved maintained, pass), the luminaires, total
W and W/m² of floor. Then every regular array of that product up to 8 x 6 on the room's ceiling, at
full output times MF, is simulated with all bounces at the same reflectances (``simulate``'s
radiosity) and judged at the same calculation points: the fewest luminaires of an array that meets
every requirement. Cases: ``office`` (the built-in office, ``builtin:office-requirements``),
``catalogue`` (the same with both products, ``--luminaire`` twice: arrays of either) and ``furnished`` (a 10 x 7 x 2.8 m room written here as an OBJ with a ``.mtl``: six tables, shelves and a
cabinet, its reflectances from the materials, the office's requirements on its tables). Table on
stdout, JSON on disk.
"""
import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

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


FURNISHED_SPEC = {
    "description": "EN 12464-1 for an office on the furnished room: tables Em >= 500 lx and U0 >= 0.6, the floor "
                   "300 lx and 0.4, walls 75 lx and 0.1, the ceiling 50 lx and 0.1",
    "rules": [
        {"name": "floor", "select": {"part": "floor"}, "mean_min": 300, "uniformity": 0.4},
        {"name": "tables", "select": {"part": "table_tops", "facing": "up"}, "mean_min": 500, "uniformity": 0.6},
        {"name": "walls", "select": {"part": "walls"}, "mean_min": 75, "uniformity": 0.1},
        {"name": "ceiling", "select": {"part": "ceiling"}, "mean_min": 50, "uniformity": 0.1},
    ],
}
MATERIALS = {"ceiling": (0.85, 0.85, 0.85), "walls": (0.65, 0.6, 0.5), "floor": (0.35, 0.25, 0.15),
             "wood": (0.55, 0.4, 0.25), "grey": (0.4, 0.4, 0.4)}


def furnished_room(folder: str) -> tuple[str, str]:
    """Writes ``room.obj`` (+ ``room.mtl``) and ``spec.json`` into ``folder``: a 10 x 7 x 2.8 m room,
    six tables (tops at 0.75 m on four legs), shelves along one wall and a cabinet. Returns the paths."""
    vertices, lines = [], []

    def quad(corners, flip=False):
        base = len(vertices) + 1
        vertices.extend(corners)
        order = [0, 1, 2, 3] if not flip else [3, 2, 1, 0]
        lines.append("f " + " ".join(str(base + k) for k in order))

    def box(lo, hi, name, material):
        (x0, y0, z0), (x1, y1, z1) = lo, hi
        lines.extend([f"o {name}", f"usemtl {material}"])
        quad([(x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)])  # top, facing up
        quad([(x0, y0, z0), (x0, y1, z0), (x1, y1, z0), (x1, y0, z0)])  # bottom
        quad([(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)])  # -y
        quad([(x1, y1, z0), (x0, y1, z0), (x0, y1, z1), (x1, y1, z1)])  # +y
        quad([(x0, y1, z0), (x0, y0, z0), (x0, y0, z1), (x0, y1, z1)])  # -x
        quad([(x1, y0, z0), (x1, y1, z0), (x1, y1, z1), (x1, y0, z1)])  # +x

    w, d, h = 10.0, 7.0, 2.8
    lines.extend(["mtllib room.mtl", "o floor", "usemtl floor"])
    quad([(0, 0, 0), (w, 0, 0), (w, d, 0), (0, d, 0)])
    lines.extend(["o ceiling", "usemtl ceiling"])
    quad([(0, 0, h), (0, d, h), (w, d, h), (w, 0, h)])
    lines.extend(["o walls", "usemtl walls"])
    quad([(0, 0, 0), (0, 0, h), (w, 0, h), (w, 0, 0)])
    quad([(w, d, 0), (w, d, h), (0, d, h), (0, d, 0)])
    quad([(0, d, 0), (0, d, h), (0, 0, h), (0, 0, 0)])
    quad([(w, 0, 0), (w, 0, h), (w, d, h), (w, d, 0)])
    for k, (x, y) in enumerate((x, y) for x in (1.6, 4.6, 7.6) for y in (1.6, 4.4)):
        box((x, y, 0.72), (x + 1.6, y + 0.8, 0.75), "table_tops", "wood")
        for lx, ly in ((x + 0.05, y + 0.05), (x + 1.5, y + 0.05), (x + 0.05, y + 0.7), (x + 1.5, y + 0.7)):
            box((lx, ly, 0.0), (lx + 0.05, ly + 0.05, 0.72), "legs", "grey")
    box((3.0, d - 0.4, 0.0), (7.0, d, 2.0), "shelves", "wood")
    box((w - 0.5, 0.5, 0.0), (w, 1.7, 1.1), "cabinet", "grey")
    obj, mtl, spec = (os.path.join(folder, name) for name in ("room.obj", "room.mtl", "spec.json"))
    with open(obj, "w") as f:
        f.write("\n".join([f"v {x:g} {y:g} {z:g}" for x, y, z in vertices] + lines) + "\n")
    with open(mtl, "w") as f:
        f.write("".join(f"newmtl {name}\nKd {r:g} {g:g} {b:g}\n" for name, (r, g, b) in MATERIALS.items()))
    with open(spec, "w") as f:
        json.dump(FURNISHED_SPEC, f)
    return obj, spec


def _seconds(command: list[str]) -> float:
    t = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - t


def run_case(name: str, mesh: str, spec: str, products: list[str], args, tmp: str) -> dict:
    """One case: the designer's command, timed from process start to exit, its report, and every array
    of each product simulated with all bounces and judged at the same calculation points."""
    from torchlight.cli.arguments import mesh_source
    from torchlight.scene import Scene
    from torchlight.forward.luminaire import Luminaire
    from torchlight.forward.radiosity import make_gather, simulate
    from torchlight.intent.calculation_grid import calculation_grid
    from torchlight.intent.load import load_target
    from torchlight.inverse.array import MAX_ACROSS, MAX_ALONG, array_places, ceiling_plane
    from torchlight.inverse.design import grid_requirements
    from torchlight.inverse.lightset import standard_lights
    from torchlight.inverse.mounts import make_mount
    from torchlight.scene.reflectance import CLASSES, scene_reflectance, surface_classes
    import torch

    out = os.path.join(tmp, name)
    command = [sys.executable, "-m", "torchlight", "locate", mesh, "--target", spec,
               *[a for ies in products for a in ("--luminaire", ies)], "--maintenance", f"{args.maintenance:g}",
               "--out", out, "--quiet"]
    times = []
    for _ in range(args.repeat):  # the same command, the same outputs each time: its median time is the figure
        t = time.perf_counter()
        run = subprocess.run(command, capture_output=True, text=True, cwd=tmp)
        times.append(time.perf_counter() - t)
        if run.returncode != 0:
            raise SystemExit(f"{name}: the command failed:\n{run.stdout}{run.stderr}")
    seconds = statistics.median(times)
    with open(os.path.join(out, "report.json")) as f:
        report = json.load(f)
    with open(os.path.join(out, "locate.json")) as f:
        summary = json.load(f)

    scene = Scene.from_mesh(mesh_source(mesh)[0])  # as the command builds it (its defaults)
    target = load_target(spec, scene)
    grid = calculation_grid(scene, target)
    judge = grid_requirements(grid)
    albedo, _ = scene_reflectance(scene)
    gather = make_gather(scene, albedo)
    mount = make_mount(scene, None)
    plane = ceiling_plane(scene, mount)
    arrays = []
    for ies in products:
        luminaire = Luminaire.from_file(ies)
        for along in range(1, MAX_ALONG + 1):
            for across in range(1, min(along, MAX_ACROSS) + 1):
                places = array_places(scene, mount, plane, along, across)
                if places is None:
                    continue
                lights = standard_lights(scene, places, torch.full((len(places),), plane),
                                         luminaire.flux * args.maintenance, 0.2, luminaire=luminaire)
                e = simulate(scene, lights, bounces=8, albedo=albedo, gather=gather, progress=False).at(grid.position,
                                                                                                      grid.normal)
                arrays.append({"product": os.path.basename(ies), "rows": along, "columns": across,
                               "luminaires": len(places), "meets": bool(judge.met(e, grid.area))})
    floor = float(scene.mesh.face_areas[surface_classes(scene) == CLASSES.index("floor")].sum())
    meeting = [a for a in arrays if a["meets"]]
    best_array = min(meeting, key=lambda a: a["luminaires"]) if meeting else None
    count, watts = len(report["lights"]), report.get("total_watts")
    met = all(r["pass"] for r in report.get("compliance", []))
    return {"case": name, "command": " ".join(["torchlight"] + command[3:]).replace(tmp, "."), "seconds": seconds,
            "runs_seconds": times, "compliance": report.get("compliance", []), "luminaires": count, "total_watts": watts,
            "watts_per_m2": None if watts is None else watts / floor, "floor_m2": floor,
            "layout": summary.get("layout"), "products": sorted({light.get("product") for light in report["lights"]}),
            "every_requirement_met": met, "best_meeting_array": best_array,
            "arrays_judged": len(arrays),
            "no_more_than_best_array": bool(met and best_array is not None and count <= best_array["luminaires"])}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", default="office,furnished,catalogue")
    parser.add_argument("--flux", type=float, default=2500.0)
    parser.add_argument("--second-flux", type=float, default=4000.0, help="the catalogue's second product, lm")
    parser.add_argument("--maintenance", type=float, default=0.8)
    parser.add_argument("--repeat", type=int, default=3, help="runs of each command; its median time is reported")
    parser.add_argument("--json", default=os.path.join("bench_results", "design.json"))
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat: expected at least 1")
    # The machine's pace the same hour: torch's import alone, which every command pays first.
    torch_import = statistics.median(_seconds([sys.executable, "-c", "import torch"]) for _ in range(args.repeat))

    results = []
    with tempfile.TemporaryDirectory() as tmp:
        ies, second = os.path.join(tmp, "product.ies"), os.path.join(tmp, "second.ies")
        product_ies(ies, args.flux)
        product_ies(second, args.second_flux)
        for name in args.cases.split(","):
            products = [ies]
            if name == "office":
                mesh, spec = "builtin:office", "builtin:office-requirements"
            elif name == "furnished":
                mesh, spec = furnished_room(tmp)
            elif name == "catalogue":
                mesh, spec, products = "builtin:office", "builtin:office-requirements", [ies, second]
            else:
                raise SystemExit(f"--cases: unknown case {name!r} (office, furnished, catalogue)")
            results.append(run_case(name, mesh, spec, products, args, tmp))
    print(f"each command's median of {args.repeat} runs, from process start to exit; torch's import alone (the "
          f"machine's pace this hour): {torch_import:.2f} s")
    for r in results:
        print(f"\n{r['case']}: {r['command']}: {r['seconds']:.1f} s")
        print(f"{'region':<12}{'requirement':<22}{'achieved':>12}  pass")
        for row in r["compliance"]:
            achieved = "-" if row["achieved"] is None else f"{row['achieved']:.3g}"
            print(f"{row['region']:<12}{row['text']:<22}{achieved:>12}  {'yes' if row['pass'] else 'no'}")
        watts = r["total_watts"]
        print(f"luminaires {r['luminaires']} of {', '.join(r['products'])} ({r['layout'] or 'free layout'}), "
              + (f"{watts:.0f} W, {r['watts_per_m2']:.2f} W/m² of {r['floor_m2']:.0f} m² floor" if watts is not None
                 else "watts unknown"))
        best = r["best_meeting_array"]
        print(f"every requirement met: {'yes' if r['every_requirement_met'] else 'no'}; best regular array meeting "
              "every requirement (all bounces, maintained): "
              + (f"{best['rows']} x {best['columns']} = {best['luminaires']} of {best['product']}" if best
                 else f"none of {r['arrays_judged']}")
              + f"; no more luminaires than it: {'yes' if r['no_more_than_best_array'] else 'no'}")
    write_json({"cases": results, "flux": args.flux, "maintenance": args.maintenance, "repeat": args.repeat,
                "torch_import_seconds": torch_import,
                "machine": f"{platform.machine()} {platform.processor() or ''}".strip(), "cpus": os.cpu_count(),
                "date": time.strftime("%Y-%m-%d")}, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

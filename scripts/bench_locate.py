#!/usr/bin/env python
"""Benchmark of `locate` on a paper-scale built-in scene: time per stage, counts, peak memory.

    python scripts/bench_locate.py [--scene teaser|floor] [--device cpu|cuda] [--density 20] [--texel 0.1]
                                   [--power W|auto] [--contour exact|ellipse|ellipse-fit] [--repeat 3]
                                   [--json bench_results/locate_teaser.json]

The target is the direct-light simulation of the scene's known lights (standard power: theirs, 100 W,
unless --power; ``auto`` times the whole sweep that chooses it, and the stages are the chosen run's).
The known lights' light at the vote points is the test's input: it is simulated once (the first run)
and the best run is timed without it. Prints a table on stdout and writes the same figures as JSON.
Timings are the best of --repeat runs.

    python scripts/bench_locate.py --whole-command [--scene teaser|floor] [--power W|auto] [--repeat 3] [--variants 3]
                                   [--busy 2]

times what a user waits for instead: ``python -m torchlight locate MESH --target GRID.csv --power W``
from process start to exit, on the scene written as PLY and a calculation grid of its known lights'
direct light at every covered 10 cm texel (``samples.csv`` as ``torchlight simulate`` writes it), with
the stages the command reports and the start-up (``import torchlight.cli``, open3d's load and the
command's exit) timed alone, with ``import torch`` alone (the part of it no command can avoid) and the
command after start-up. With
``--variants N`` one command is also given the grid N times (``--target`` repeated, as a designer's
variants of one room), alternated with the single one, and what each variant after the first adds is
printed: the turnaround once the process and the scene are there. With ``--busy N`` the command is
timed again while N other processes keep cores busy, and the ratio to the quiet time is printed.
"""
import argparse
import contextlib
import math
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import torch

from _report import write_json, write_known_lights_grid
from torchlight.examples import scenes
from torchlight.inverse.locate import locate
from torchlight.scene import Scene
from torchlight.forward.simulated import SimulatedTarget
from torchlight.inverse.voting import plane_tables

# The paper's figures (Table 1, GTX 480): one vote distribution, seconds.
PAPER_SECONDS = {"teaser": 1.138, "floor": 15.489}
# Start-up: the imports every locate command makes (the CLI, and open3d where it casts its first ray:
# torchlight._open3d.load, absent before 2026-12-24), and its exit (which skips the interpreter's teardown,
# torchlight.cli.run).
STARTUP = ("import os, torchlight.cli\n"
           "try:\n    from torchlight._open3d import load\nexcept ImportError:\n    pass\nelse:\n    load()\n"
           "os._exit(0)")
# Of that, what torch's own import takes: no command can start sooner (torchlight works on torch tensors).
TORCH_ALONE = "import os, torch; os._exit(0)"
STAGES = ["sampling", "target lookup", "culling + contour raster", "visibility", "accumulation", "extraction", "residual passes",
          "refinement", "total"]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", default="teaser", choices=["teaser", "floor", "office", "room"])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--density", type=float, default=20.0)
    parser.add_argument("--texel", type=float, default=0.1)
    parser.add_argument("--power", default=None, help="standard power, W, or auto (default: the scene lights')")
    parser.add_argument("--contour", default="exact", choices=["exact", "ellipse", "ellipse-fit"])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", default=None, help="output JSON (default bench_results/locate_SCENE_DEVICE.json)")
    parser.add_argument("--whole-command", action="store_true",
                        help="time `python -m torchlight locate` from process start to exit on a calculation grid")
    parser.add_argument("--busy", type=int, default=0, metavar="N",
                        help="with --whole-command: also time the command while N busy processes hold the cores "
                             "(started for those runs and stopped after), and print the ratio to the quiet time")
    parser.add_argument("--variants", type=int, default=1,
                        help="with --whole-command: also time one command given the grid as this many --target "
                             "variants, and print what each variant after the first adds")
    args = parser.parse_args()
    if args.whole_command:
        return whole_command(args)

    built = scenes.get(args.scene)
    scene = Scene.from_mesh(built.mesh, texel=args.texel, device=args.device)
    target = SimulatedTarget(scene, built.lights)
    target_texels = target.at_texels(scene)  # warm caches (and the target) outside the timed runs
    del target_texels
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    if args.device.startswith("cuda"):
        torch.cuda.reset_peak_memory_stats()
    best, given = None, None
    for _ in range(args.repeat):
        if args.power == "auto":  # the same locate at the known lights' power, in turn: the ratio's baseline
            t = time.perf_counter()
            locate(scene, target, float(built.lights.power[0]), density=args.density, contour=args.contour,
                   progress=False)
            given = min(given or math.inf, time.perf_counter() - t)
        t = time.perf_counter()
        power = None if args.power == "auto" else float(args.power or built.lights.power[0])
        result = locate(scene, target, power, density=args.density, contour=args.contour, progress=False)
        wall = time.perf_counter() - t
        if best is None or wall < best[0]:
            best = (wall, result)
    wall, result = best
    # Culling runs inside the contour kernel; time it alone on the first pass's voting points.
    from torchlight import ops

    pts = result.vote_points
    lit = pts.irradiance > result.params.unlit_floor * pts.irradiance.max()
    frame, grid = plane_tables(scene)
    timed = {}
    for mode in ("cull", args.contour):
        t = time.perf_counter()
        ops.contour_candidates(pts.position[lit], pts.normal[lit], pts.irradiance[lit], pts.plane[lit], frame, grid,
                               scene.atlas.mask, texel=scene.texel, power=result.params.power, contour=mode)
        timed[mode] = time.perf_counter() - t
    d = torch.cdist(built.lights.position, result.lights.position.cpu())
    report = {
        "scene": args.scene, "triangles": len(scene.mesh.faces), "planes": scene.num_mesh_planes,
        "texels": int(scene.atlas.mask.sum()), "density": args.density, "texel": args.texel, "contour": args.contour,
        "device": args.device, "torch_threads": torch.get_num_threads(),
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(), "cpus": os.cpu_count(),
        "cuda_device": torch.cuda.get_device_name() if args.device.startswith("cuda") else None,
        "date": time.strftime("%Y-%m-%d"), "seconds": {k: result.timings.get(k, 0.0) for k in STAGES},
        "wall_seconds": wall, "stats": result.stats,
        "first_pass_kernel_seconds": {"culling": timed["cull"], "contour raster": timed[args.contour] - timed["cull"]}, "lights_true": len(built.lights), "lights_found": len(result.lights),
        "max_error_m": float(d.min(0).values.max()) if len(result.lights) else None,
        "forward_error": result.forward_error, "standard_power": result.params.power,
        "power_choice": result.power_choice,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "rss_growth_mb": (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss_before) / 1024,
        "cuda_peak_mb": torch.cuda.max_memory_allocated() / 2**20 if args.device.startswith("cuda") else None,
    }
    print(f"locate on '{args.scene}': {report['triangles']} triangles, {report['planes']} planes, "
          f"{report['texels']} texels of {args.texel} m, {args.density:g} votes/m², {args.contour} contours, {args.device}, "
          f"{report['torch_threads']} threads")
    print(f"{'stage':<18}{'seconds':>10}")
    for k in STAGES:
        print(f"{k:<18}{report['seconds'][k]:>10.3f}")
    k = report["first_pass_kernel_seconds"]
    print(f"  of which, first pass alone: culling {k['culling']:.3f} s, contour raster {k['contour raster']:.3f} s")
    s = result.stats
    print(f"vote points {s['vote_points']} ({s['voting_points']} lit), pairs {s['pairs']}, candidates {s['candidates']}, "
          f"rays {s['rays']}, passes {s['passes']}")
    rate = s["rays"] / max(report["seconds"]["visibility"], 1e-9) / 1e6
    report["visibility_rays_per_second_m"] = rate
    print(f"visibility: {s['rays'] / 1e6:.2f} M rays in {report['seconds']['visibility']:.3f} s, {rate:.1f} M rays/s")
    print(f"first vote distribution (sampling + one pass, what the paper timed): {s['first_pass_seconds']:.3f} s")
    print(f"lights {report['lights_found']} found / {report['lights_true']} true, worst error "
          f"{100 * (report['max_error_m'] or 0):.2f} cm, forward error {100 * result.forward_error:.2f} %")
    print(f"peak RSS {report['peak_rss_mb']:.0f} MB (growth during locate {report['rss_growth_mb']:.0f} MB)")
    if result.power_choice is not None:
        print(f"standard power chosen: {result.params.power:.4g} W (received flux "
              f"{result.power_choice['received_flux']:.4g} W); whole sweep {wall:.2f} s:")
        for run in result.power_choice["sweep"]:
            print(f"  {run['power']:>9.4g} W: {run['lights']:>3} lights, forward error {100 * run['forward_error']:6.2f} %, "
                  f"{run['seconds']:.2f} s")
        report["given_power_seconds"] = given
        print(f"the same locate at the known lights' {float(built.lights.power[0]):g} W, in turn with it: {given:.2f} s; "
              f"without a power {wall / given:.2f}x that")
    paper = PAPER_SECONDS.get(args.scene)
    if paper is not None:
        report["paper_seconds"] = paper
        print(f"against the paper's {paper:.3f} s on a GTX 480: locate {wall / paper:.2f}x its time, the first vote "
              f"distribution {s['first_pass_seconds'] / paper:.2f}x")
    suffix = ("_auto" if args.power == "auto" else "") + ("" if args.contour == "exact" else "_" + args.contour)
    path = args.json or os.path.join("bench_results", f"locate_{args.scene}_{args.device.replace(':', '')}{suffix}.json")
    write_json(report, path)
    return 0


def whole_command(args) -> int:
    """``python -m torchlight locate`` on the scene as PLY and a 10 cm calculation grid, start to exit."""
    built = scenes.get(args.scene)
    power = "auto" if args.power == "auto" else f"{float(args.power or built.lights.power[0]):g}"
    with tempfile.TemporaryDirectory() as tmp:
        mesh, grid = os.path.join(tmp, f"{args.scene}.ply"), os.path.join(tmp, "grid.csv")
        built.mesh.export(mesh)
        samples = write_known_lights_grid(built, grid, args.texel)

        def locate_command(grids):
            # The grid is the known lights' direct light: read as such (the paper's problem).
            return ([sys.executable, "-m", "torchlight", "locate", mesh, "--direct-only"]
                    + [a for g in grids for a in ("--target", g)]
                    + ["--out", os.path.join(tmp, "out"), "--quiet", "--device", args.device]
                    + ([] if power == "auto" else ["--power", power]))

        command = locate_command([grid])
        # Run in the temporary folder: `python -m` and `-c` import from the working folder first, so from a
        # checkout's root they would run that checkout even where PYTHONPATH names another.
        startup = min(_wall([sys.executable, "-c", STARTUP], tmp) for _ in range(args.repeat))
        torch_alone = min(_wall([sys.executable, "-c", TORCH_ALONE], tmp) for _ in range(args.repeat))
        runs, batches = [], []
        if args.variants > 1:  # the same grid under other names, one subfolder of the output each
            copies = [os.path.join(tmp, f"variant{k}.csv") for k in range(args.variants)]
            for copy in copies:
                shutil.copyfile(grid, copy)
            batch = locate_command(copies)
        for _ in range(args.repeat):  # alternated: the machine's speed drifts within minutes
            runs.append(_wall(command, tmp, keep=True))
            if args.variants > 1:
                batches.append(_wall(batch, tmp))
        busy = []
        if args.busy > 0:
            with busy_processes(args.busy):
                busy = [_wall(command, tmp) for _ in range(args.repeat)]
    wall, out = min(runs)
    stages = dict(re.findall(r"([a-z +]+) ([0-9.]+) s", out.split("time: ", 1)[1].splitlines()[0])) if "time: " in out else {}
    stages = {k.strip(): float(v) for k, v in stages.items()}
    report = {"scene": args.scene, "mode": "whole command", "grid_samples": samples, "power": power,
              "command": " ".join(["python -m torchlight locate", f"{args.scene}.ply", "--target grid.csv",
                                   "--quiet"] + ([] if power == "auto" else ["--power", power])),
              "wall_seconds": wall, "startup_seconds": startup, "torch_import_seconds": torch_alone,
              "after_startup_seconds": wall - startup, "locate_stages": stages,
              "machine": f"{platform.machine()} {platform.processor() or ''}".strip(), "cpus": os.cpu_count(),
              "date": time.strftime("%Y-%m-%d"), "repeat": args.repeat}
    print(f"whole command on '{args.scene}' ({samples} grid samples, power {power}), start to exit, "
          f"best of {args.repeat}:")
    print(f"{'part':<26}{'seconds':>10}")
    print(f"{'start-up (import)':<26}{startup:>10.3f}")
    print(f"{'  of which import torch':<26}{torch_alone:>10.3f}")
    for k, v in stages.items():
        print(f"{'  locate: ' + k:<26}{v:>10.3f}")
    print(f"{'whole command':<26}{wall:>10.3f}")
    print(f"{'  after start-up':<26}{wall - startup:>10.3f}")
    if busy:
        report.update(busy_processes=args.busy, busy_wall_seconds=min(busy), busy_ratio=min(busy) / wall)
        print(f"{f'whole command, {args.busy} busy':<26}{min(busy):>10.3f}")
        print(f"{'  ratio to quiet':<26}{min(busy) / wall:>10.2f}")
    if batches:
        each = (min(batches) - wall) / (args.variants - 1)
        report.update(variants=args.variants, variants_wall_seconds=min(batches), each_further_variant_seconds=each)
        print(f"{f'{args.variants} variants, one command':<26}{min(batches):>10.3f}")
        print(f"{'  each after the first':<26}{each:>10.3f}")
    paper = PAPER_SECONDS.get(args.scene)
    if paper is not None:
        report["paper_seconds"] = paper
        print(f"against the paper's {paper:.3f} s on a GTX 480: {wall / paper:.2f}x its time")
    path = args.json or os.path.join("bench_results", f"locate_{args.scene}_whole{'_auto' if power == 'auto' else ''}.json")
    write_json(report, path)
    return 0


@contextlib.contextmanager
def busy_processes(count: int):
    """``count`` processes that keep a core busy each (another user's work), for the block's duration."""
    spin = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(count)]
    try:
        time.sleep(0.5)  # running before the command starts
        yield
    finally:
        for p in spin:
            p.kill()
            p.wait()


def _wall(command, folder: str, keep: bool = False):
    """Seconds from start to exit of ``command`` run in ``folder`` (and, with ``keep``, its stdout)."""
    # As an installed package runs: with its modules' bytecode cached (this machine's environment turns
    # the cache off, and every start would compile torchlight's modules again).
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    t = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=folder)
    wall = time.perf_counter() - t
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    return (wall, done.stdout) if keep else wall


if __name__ == "__main__":
    sys.exit(main())

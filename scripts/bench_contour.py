#!/usr/bin/env python
"""Benchmark of the vote op alone (torch.ops.torchlight.contour_candidates) at the paper's scale, on
every device this build has a kernel for, and a check that the devices agree.

    python scripts/bench_contour.py [--scene teaser|floor] [--repeat 5] [--json bench_results/contour_teaser.json]
    python scripts/bench_contour.py --dump bench_results/contour_inputs_teaser.pt      # write the inputs
    python scripts/bench_contour.py --inputs bench_results/contour_inputs_teaser.pt    # time from them

The inputs are the first voting pass of `locate` on the scene (its lit vote points at 20 per m², the
direct-light target of its own lights, the standard power theirs). `--dump` writes them so that a
machine with torch and a GPU but without open3d (which building a scene needs) can time the kernels:
`--inputs` needs torch and torchlight's op library only. First times the vote table (its build on
first use, 10,000 lookups, 10,000 direct fits), then prints a table of the op (best of --repeat,
seconds per call, candidates) and writes JSON.
"""
import argparse
import os
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _report import write_json  # noqa: E402

from torchlight import contour, ops  # noqa: E402

MODES = ("cull", "exact", "ellipse", "ellipse-fit")
NAMES = ("vote_pos", "vote_normal", "vote_irradiance", "vote_plane", "plane_frame", "plane_grid", "texel_mask")


def build_inputs(scene_name: str) -> dict:
    from torchlight.examples import scenes  # noqa: PLC0415  (open3d, trimesh: only to build the inputs)
    from torchlight.inverse.problem import sample_vote_points
    from torchlight.scene import Scene
    from torchlight.forward.simulated import SimulatedTarget
    from torchlight.inverse.voting import plane_tables

    built = scenes.get(scene_name)
    scene = Scene.from_mesh(built.mesh)
    points = sample_vote_points(scene, SimulatedTarget(scene, built.lights), 20.0, 0)
    lit = points.irradiance > 1e-3 * points.irradiance.max()
    frame, grid = plane_tables(scene)
    tensors = (points.position[lit], points.normal[lit], points.irradiance[lit], points.plane[lit], frame, grid,
               scene.atlas.mask)
    return {"scene": scene_name, "texel": scene.texel, "power": float(built.lights.power[0]),
            **{k: v.cpu() for k, v in zip(NAMES, tensors)}}


def run(inputs: dict, device: str, mode: str):
    args = [inputs[k].to(device) for k in NAMES]
    out = ops.contour_candidates(*args, texel=inputs["texel"], power=inputs["power"], contour=mode)
    if device.startswith("cuda"):
        torch.cuda.synchronize()
    return out


def time_ellipses(device: str, count: int = 10_000) -> list:
    """The vote table's first use (it is built then) and ``count`` seeded lookups and direct fits."""
    g = torch.Generator().manual_seed(0)
    alpha = (torch.rand(count, generator=g, dtype=torch.float64) * 1.5).to(device)
    ratio = (0.01 + 0.98 * torch.rand(count, generator=g, dtype=torch.float64)).to(device)
    rows = []
    for what, args in (("table, first call (builds it)", (alpha[:1], ratio[:1], "table")),
                       (f"table, {count} lookups", (alpha, ratio, "table")), (f"fit, {count} fits", (alpha, ratio, "fit"))):
        t = time.perf_counter()
        contour.deformed_ellipses(*args)
        if device.startswith("cuda"):
            torch.cuda.synchronize()
        rows.append(dict(op="deformed_ellipses", what=what, device=device, seconds=time.perf_counter() - t))
        print(f"deformed_ellipses {what:<30}{device:<6}{rows[-1]['seconds']:>10.4f} s")
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", default="teaser", choices=["teaser", "floor", "office", "room"])
    parser.add_argument("--dump", default=None, help="write the inputs to this .pt file and stop")
    parser.add_argument("--inputs", default=None, help="read the inputs from this .pt file (from --dump)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", default=None, help="output JSON (default bench_results/contour_SCENE.json)")
    args = parser.parse_args()
    inputs = torch.load(args.inputs) if args.inputs else build_inputs(args.scene)
    if args.dump:
        os.makedirs(os.path.dirname(os.path.abspath(args.dump)), exist_ok=True)
        torch.save(inputs, args.dump)
        print(f"wrote {args.dump}: {len(inputs['vote_pos'])} lit vote points, {len(inputs['plane_frame'])} planes, "
              f"atlas {tuple(inputs['texel_mask'].shape)}")
        return 0
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() and ops.has_kernel("contour_candidates", torch.device("cuda")) else [])
    print(f"contour_candidates on '{inputs['scene']}': {len(inputs['vote_pos'])} lit vote points, "
          f"{len(inputs['plane_frame'])} planes, atlas {tuple(inputs['texel_mask'].shape)}, texel {inputs['texel']} m, "
          f"{torch.get_num_threads()} CPU threads" + (f", GPU {torch.cuda.get_device_name()}" if "cuda" in devices else ""))
    rows, reference = [row for device in devices for row in time_ellipses(device)], {}
    print(f"{'mode':<13}{'device':<8}{'seconds':>10}{'pairs':>10}{'candidates':>12}  agreement with the CPU")
    for mode in MODES:
        for device in devices:
            run(inputs, device, mode)  # warm-up (the vote table, the CUDA context)
            best, out = float("inf"), None
            for _ in range(args.repeat):
                t = time.perf_counter()
                out = run(inputs, device, mode)
                best = min(best, time.perf_counter() - t)
            vote, texel, pairs = out[0].cpu(), out[1].cpu(), int(out[2])
            agreement = ""
            if device == "cpu":
                reference[mode] = (vote, texel)
            elif mode != "cull":
                cv, ct = reference[mode]
                if torch.equal(cv, vote) and torch.equal(ct, texel):
                    agreement = "identical"
                else:
                    a, b = set(zip(cv.tolist(), ct.tolist())), set(zip(vote.tolist(), texel.tolist()))
                    agreement = f"{len(a ^ b)} of {len(a)} differ"
            rows.append(dict(mode=mode, device=device, seconds=best, pairs=pairs, candidates=len(vote),
                             agreement=agreement, gpu=torch.cuda.get_device_name() if device == "cuda" else None,
                             date=time.strftime("%Y-%m-%d")))
            print(f"{mode:<13}{device:<8}{best:>10.4f}{pairs:>10}{len(vote):>12}  {agreement}")
    for device in devices:  # what the paper's vote table buys: drawing the ellipses from it, not fitting each vote
        seconds = {r["mode"]: r["seconds"] for r in rows if r.get("device") == device and "mode" in r}
        print(f"{device}: ellipse (vote table) {seconds['ellipse']:.3f} s, ellipse-fit (per vote) {seconds['ellipse-fit']:.3f} s: "
              f"the table is {seconds['ellipse-fit'] / seconds['ellipse']:.1f}x faster; exact {seconds['exact']:.3f} s")
    write_json(rows, args.json or os.path.join("bench_results", f"contour_{inputs['scene']}.json"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

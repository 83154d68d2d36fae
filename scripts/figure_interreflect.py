"""The README's interreflection figure: a target with interreflections, the direct-only answer, the final one.

    python scripts/figure_interreflect.py [--out docs/figures/interreflect.png] [--rho 0.7] [--case "8 lights"]

Office (desks, partition wall), lights from ``scenes.office_light_sets()``, target from the radiosity
solver (8 bounces, its own seed). Every answer is simulated with interreflections for its forward error
(relative RMSE over all texels):

(a) the target, true lights in white; (b) the direct-only answer at the true standard power (the paper's
assumption: the target is direct light); (c) the final answer of the inverse/forward loop
(``--bounces 8 --albedo RHO``) with the standard power not given. The table adds the direct-only answer
with the power not given. Prints the table the README quotes and writes the picture and a JSON.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
import torch
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _report import write_json  # noqa: E402

from torchlight.examples import scenes  # noqa: E402
from torchlight.inverse.interreflect import locate_interreflected  # noqa: E402
from torchlight.inverse.locate import locate  # noqa: E402
from torchlight.forward.radiosity import simulate  # noqa: E402
from torchlight.io.render import render_scene  # noqa: E402
from torchlight.scene import Scene  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=os.path.join("docs", "figures", "interreflect.png"))
    parser.add_argument("--json", default=os.path.join("bench_results", "figure_interreflect.json"))
    parser.add_argument("--rho", type=float, default=0.7)
    parser.add_argument("--case", default="8 lights")
    args = parser.parse_args()

    truth = scenes.office_light_sets()[args.case]
    scene = Scene.from_mesh(scenes.office().mesh)
    mask = scene.atlas.mask
    target = simulate(scene, truth, bounces=8, albedo=args.rho, seed=1, progress=False)
    E_target = target.irradiance
    indirect_share = float(target.indirect[mask].sum() / E_target[mask].sum())
    print(f"target: {100 * indirect_share:.0f} % of its irradiance (summed over texels) is interreflected")

    def error(lights) -> tuple[float, torch.Tensor]:
        E = simulate(scene, lights, bounces=8, albedo=args.rho, progress=False).irradiance
        return float((E - E_target)[mask].norm() / E_target[mask].norm()), E

    def matched(lights) -> tuple[int, float]:
        d = torch.cdist(truth.position, lights.position) if len(lights) else torch.full((len(truth), 1), np.inf)
        near = d.min(1).values
        return int((near <= 0.15).sum()), float(near.median())

    rows = []
    t = time.perf_counter()
    direct = locate(scene, target, 100.0, progress=False)
    rows.append(("direct-only, power 100 W given", direct.lights, time.perf_counter() - t, 100.0))
    t = time.perf_counter()
    direct = locate(scene, target, None, progress=False)
    rows.append(("direct-only, power chosen", direct.lights, time.perf_counter() - t, direct.power_choice["power"]))
    t = time.perf_counter()
    final = locate_interreflected(scene, target, None, albedo=args.rho, bounces=8, progress=False)
    rows.append((f"loop, {len(final.passes)} outer passes, power chosen", final.lights, time.perf_counter() - t,
                 final.power_choice["power"]))

    for p in final.passes:  # the loop's own record: forward error at the vote points after each outer pass
        print(f"  loop pass {p['pass']}: {p['lights']} lights, forward error after {100 * p['error_after']:.2f} %")
    vmax = float(E_target[mask].quantile(0.995))
    panels = [render_scene(scene, E_target, None, lights=truth, vmax=vmax,
                           title=f"(a) target: {len(truth)} x 100 W, rho {args.rho}, 8 bounces")]
    report = {"case": args.case, "rho": args.rho, "indirect_share": indirect_share, "answers": [],
              "loop_passes": final.passes}
    print(f"{'answer':<40}{'lights':>7}{'within 15 cm':>14}{'median cm':>11}{'power W':>9}{'forward error':>15}{'time s':>8}")
    for (name, lights, seconds, power), letter in zip(rows, "b-c"):
        rmse, E = error(lights)
        hits, median = matched(lights)
        print(f"{name:<40}{len(lights):>7}{hits:>10} of {len(truth)}{100 * median:>11.2f}{power:>9.1f}"
              f"{100 * rmse:>14.2f}%{seconds:>8.1f}")
        report["answers"].append({"answer": name, "lights": len(lights), "within_15cm": hits, "median_m": median,
                                  "standard_power": power, "powers": lights.power.tolist(), "forward_error": rmse,
                                  "seconds": seconds})
        if letter == "-":
            continue  # in the table only
        short = "direct-only answer (100 W)" if letter == "b" else "final answer (power chosen)"
        panels.append(render_scene(scene, E, None, markers=[(lights, (230, 40, 40))], vmax=vmax,
                                   title=f"({letter}) {short}: {len(lights)} lights, {100 * rmse:.1f} % RMSE"))
    width, height = panels[0].width, panels[0].height
    sheet = Image.new("RGB", (3 * width, height), (31, 31, 31))
    for k, panel in enumerate(panels):
        sheet.paste(panel, (k * width, 0))
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    sheet.resize((3 * width // 2, height // 2), Image.LANCZOS).save(args.out)
    print(f"wrote {args.out}")
    write_json(report, args.json)


if __name__ == "__main__":
    main()

"""``torchlight diagnose``: is a standard power too small, too large or fine?"""
from __future__ import annotations

import os

from torchlight.cli.arguments import add_midair, albedo_argument, device_argument, load_scene, show_bars
from torchlight.cli.outputs import output_dir
from torchlight.io.json_file import write_json
from torchlight.progress import one_bar


def cmd_diagnose(args) -> None:
    from torchlight.inverse.diagnose import diagnose
    from torchlight.io.render import render_diagnosis
    from torchlight.intent.load import load_target

    device = device_argument(args.device)
    scene = load_scene(args.mesh, args, device)
    add_midair(scene, args.midair)
    target = load_target(args.target, scene, albedo=albedo_argument(args.albedo, scene))
    with one_bar(show_bars(args), desc="diagnose"):
        result = diagnose(scene, target, args.power, density=args.density, seed=args.seed, threshold=args.threshold,
                          contour=args.contour, progress=False)
    with output_dir(args.out) as tmp:
        render_diagnosis(scene, result, os.path.join(tmp, "diagnosis.png"))
        write_json(os.path.join(tmp, "diagnosis.json"), result.as_dict())
    print(f"scene: {scene}")
    print(result.summary())
    print(f"lit vote points without any ellipse: {100 * result.unreached:.1f} %")
    shown = [c for c in result.clusters if c.verdict != "noise"]
    print(f"{len(result.clusters)} clusters, {len(result.clusters) - len(shown)} of them noise (no fitted power); the others:")
    for k, c in enumerate(shown):
        p = c.position
        print(f"  ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) m, plane {c.plane}: {c.verdict}; fitted power x{c.scale:.2f}, "
              f"{100 * c.unreached:.0f} % of its brightest points without an ellipse, contrast {c.contrast:.1f}")

"""``torchlight demo``: the office painted (paint, locate, report), then the paper's round trip."""
from __future__ import annotations

import dataclasses
import os
import time

from torchlight.cli.arguments import add_midair, device_argument, show_bars
from torchlight.cli.locate import (locate_options, locate_report, print_completion, print_lights, print_result,
                                   write_locate_outputs)
from torchlight.cli.outputs import output_dir
from torchlight.cli.paint import painted_atlas, write_intent_samples
from torchlight.errors import TorchlightError
from torchlight.progress import one_bar


def cmd_demo(args) -> None:
    """The painted use case first (a built-in paint spec on the office: paint, locate, report), then the
    round trip (the office's known lights simulated, located again, compared)."""
    from PIL import Image

    from torchlight.forward.direct import texel_irradiance
    from torchlight.examples.specs import SPECS
    from torchlight.forward.simulated import SimulatedTarget
    from torchlight.intent.load import load_target
    from torchlight.inverse.locate import locate
    from torchlight.io.render import camera_view, render_scene
    from torchlight.examples import scenes
    from torchlight.scene import Scene

    built = scenes.get(args.scene)
    options = locate_options(args)
    with output_dir(args.out) as tmp:
        # 1. What a designer brings: paint, no power, no tuning.
        own = [name for name, spec in SPECS.items() if spec["scene"] == args.scene]
        spec_name = args.spec or (own[0] if own else None)
        if spec_name not in SPECS or SPECS[spec_name]["scene"] != args.scene:
            raise TorchlightError(f"--spec {spec_name!r}: the built-in paint specs of scene {args.scene!r} are "
                                  f"{', '.join(own) or 'none'}")
        scene = Scene.from_mesh(built.mesh, device=device_argument(args.device))
        add_midair(scene, [SPECS[spec_name]["midair"]] if "midair" in SPECS[spec_name] else [])
        spec = load_target(f"builtin:{spec_name}", scene)
        print(f"demo 1, a painted intent: builtin:{spec_name} on {built.description}: {SPECS[spec_name]['description']}")
        painted_dir = os.path.join(tmp, "painted")
        os.makedirs(painted_dir)
        intent = spec.intent_at_texels(scene)
        write_intent_samples(os.path.join(painted_dir, "samples.csv"), scene, intent, spec)
        render_scene(scene, painted_atlas(scene, intent), os.path.join(painted_dir, "target.png"), label="E (lx)",
                     title=f"builtin:{spec_name}: the painted intent (grey: unpainted)")
        started = time.perf_counter()
        with one_bar(show_bars(args)):
            result = locate(scene, spec, None, progress=False, **options)
        seconds = time.perf_counter() - started
        report, painted, achieved = locate_report(scene, spec, result)
        write_locate_outputs(painted_dir, scene, result, None, report, painted, achieved, mesh=f"builtin:{args.scene}")
        print_completion(result)
        print(f"found {len(result.lights)} light(s) in {seconds:.1f} s (mount: {result.mount.describe()}):")
        print_lights(result.lights, unit=report.power_unit, gains=[light["buys"] for light in report.lights])
        for line in report.summary():
            print(line)

        # 2. The paper's ground-truth test: known lights, simulated, located again.
        scene = Scene.from_mesh(built.mesh, device=device_argument(args.device))
        truth = built.lights
        if options["luminaire"] is not None:  # the known lights are that luminaire too, aimed as locate aims it
            truth = dataclasses.replace(truth, luminaire=options["luminaire"], aim=truth.aims())
        print(f"\ndemo 2, a round trip: {built.description}, its known lights simulated and located again")
        target = SimulatedTarget(scene, truth)
        with one_bar(show_bars(args)):
            result = locate(scene, target, float(truth.power[0]), progress=False, **options)
        found = result.lights
        print(f"found {len(found)} of {len(truth)} lights ({float(truth.power[0]):g} lm each):")
        print_lights(found, truth)
        print_result(result)
        E_target = target.at_texels(scene)
        E_found = texel_irradiance(scene, found)
        vmax = float(E_target[scene.atlas.mask].quantile(0.995))
        rel = float((E_found - E_target)[scene.atlas.mask].norm() / E_target[scene.atlas.mask].norm())
        view = camera_view(scene)  # the four panels show one view: traced once
        panels = [
            render_scene(scene, None, None, lights=truth, title="(a) scene and true lights", view=view),
            render_scene(scene, E_target, None, title="(b) target irradiance", vmax=vmax, view=view),
            render_scene(scene, None, None, markers=[(found, (230, 40, 40))], title="(c) found lights (red)", view=view),
            render_scene(scene, E_found, None, markers=[(found, (230, 40, 40))], vmax=vmax, view=view,
                         title=f"(d) found lights simulated: {100 * rel:.2f} % RMSE"),
        ]
        names = ["scene.png", "target.png", "found.png", "simulated.png"]
        for panel, name in zip(panels, names):
            panel.save(os.path.join(tmp, name))
        cell_w, cell_h = max(p.width for p in panels), panels[0].height
        grid = Image.new("RGB", (2 * cell_w, 2 * cell_h), (31, 31, 31))  # the four columns of the paper's Fig. 6
        for k, panel in enumerate(panels):
            grid.paste(panel, ((k % 2) * cell_w, (k // 2) * cell_h))
        grid.resize((cell_w, cell_h), Image.LANCZOS).save(os.path.join(tmp, "demo.png"))
        write_locate_outputs(tmp, scene, result, mesh=f"builtin:{args.scene}")
        print(f"re-simulated found lights vs target at all texels: {100 * rel:.2f} % relative RMSE")

"""``torchlight locate``: where the lights must go; its summary, report and output files."""
from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import os
import re
import sys

import torch

from torchlight.cli.arguments import (ALL_BOUNCES, DEFAULT_ALBEDO, add_midair, device_argument, load_scene,
                                      luminaire_argument, show_bars, surface_albedo)
from torchlight.cli.outputs import check_out, output_dir
from torchlight.cli.paint import paint_facings, painted_atlas, warn_sideways_furniture
from torchlight.errors import TorchlightError
from torchlight.forward.product import Product, dimming_argument
from torchlight.intent.maintenance import check_maintenance, initial_lights, maintained_flux
from torchlight.io.json_file import write_json
from torchlight.progress import one_bar
from torchlight.units import DEFAULT_UNITS


def locate_options(args) -> dict:
    options = dict(density=args.density, threshold=args.threshold, passes=args.passes, seed=args.seed,
                   light_size=args.light_size, refine=not args.no_refine, contour=args.contour,
                   fit_power=not args.same_power, mounts=tuple(args.mount) if args.mount else None, snap=args.snap,
                   min_gain=args.min_gain, luminaire=luminaire_argument(args.luminaire), layout=args.layout)
    if args.max_lights is not None:
        options["max_lights"] = args.max_lights
    return options


def print_lights(lights, truth=None, unit: str = "lm", gains=None, product=None) -> None:
    """One line per light; with ``truth``, each found light's nearest true light and the distance; with
    ``gains``, how much higher the painted error would be without it; with ``product``, the product it
    is at its output and watts."""
    for k in range(len(lights)):
        p, n = lights.position[k].tolist(), lights.normal[k].tolist()
        flux = f"{float(lights.power[k]):.4g} {unit}" if product is None else product.describe(float(lights.power[k]))
        line = (f"  light {k}: position ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, normal ({n[0]:.2f}, {n[1]:.2f}, "
                f"{n[2]:.2f}), {flux}, plane {int(lights.plane[k])}"
                f"{' (mid-air)' if bool(lights.midair[k]) else ''}, {float(lights.votes[k]):.0f} votes")
        if gains is not None and gains[k] is not None:
            line += f"; buys {100 * gains[k]:.1f} % of painted error"
        if truth is not None and len(truth):
            d = (truth.position - lights.position[k]).norm(dim=1)
            line += f"; nearest true light {int(d.argmin())} at {100 * float(d.min()):.1f} cm"
        print(line)


def print_result(result, direct_part: bool = False) -> None:
    """The run's counts, stage times and error at the fit texels (``direct_part``: of an interreflection
    loop's last pass, whose target is the direct part; the outer passes' lines give the total's)."""
    stats, t = result.stats, result.timings
    print(f"vote points: {stats['vote_points']} ({stats['voting_points']} lit), pairs {stats['pairs']}, "
          f"candidates {stats['candidates']}, rays {stats['rays']}, passes {stats['passes']}")
    stages = ["sampling", "target lookup", "mount", "culling + contour raster", "visibility", "accumulation",
              "extraction", "residual passes", "refinement", "exchange", "power sweep", "completion", "array", "snap"]
    print("time: " + ", ".join(f"{k} {t[k]:.2f} s" for k in stages if k in t) + f"; total {t['total']:.2f} s")
    part = " on the direct part (the target less its interreflected light)" if direct_part else ""
    print(f"painted-area error at the fit points{part}: {100 * result.forward_error:.2f} % relative RMSE")
    if result.poor is not None:
        print(f"a poor answer: {result.poor}")


def write_locate_outputs(folder: str, scene, result, outer=None, report=None, painted=None, achieved=None,
                          mesh: str | None = None, target: str | None = None) -> None:
    from torchlight.io.plan import render_plan
    from torchlight.io.render import render_report, render_votes
    from torchlight.units import unit_names

    keys = ("product", "output", "watts", "maintained_power")
    extra = None if report is None else [{k: light[k] for k in keys if k in light} for light in report.lights]
    result.lights.to_json(os.path.join(folder, "lights.json"), extra=extra)
    render_votes(scene, result.votes, os.path.join(folder, "votes.png"), lights=result.lights,
                 title=f"votes (first pass), {len(result.lights)} lights found")
    completion = result.completion
    params = dataclasses.asdict(dataclasses.replace(result.params, luminaire=None))
    params["luminaire"] = None if result.params.luminaire is None else os.path.abspath(result.params.luminaire.name)
    where = lambda spec: spec if spec is None or spec.startswith(("builtin:", "vertex:")) else os.path.abspath(spec)  # noqa: E731
    summary = {"mesh": where(mesh), "target": where(target), "params": params, "timings": result.timings,
               "stats": result.stats, "passes": result.passes, "forward_error": result.forward_error,
               "mount": list(result.mount.rules) if result.mount is not None else None,
               "completion": None if completion is None else {k: v for k, v in dataclasses.asdict(completion).items()
                                                              if k != "stats"},
               "power_choice": outer.power_choice if outer is not None else result.power_choice,
               "poor_answer": result.poor, "layout": result.layout,
               "maintenance_factor": report.maintenance_factor if report is not None else 1.0}
    if outer is not None:
        summary["outer_passes"] = outer.passes
    write_json(os.path.join(folder, "locate.json"), summary)
    if report is not None:
        write_json(os.path.join(folder, "report.json"), report.as_dict())
        render_report(scene, report, painted, achieved, os.path.join(folder, "report.png"), lights=result.lights)
        render_plan(scene, achieved, result.lights, os.path.join(folder, "plan.png"), compliance=report.compliance,
                    unit=unit_names(report.units)["illuminance"])


def locate_report(scene, target, result, simulation=None):
    """The :class:`torchlight.intent.report.Report` of a locate result at every covered texel
    (:func:`torchlight.intent.report.surface_report`, as the studio reports), or at the samples of a
    samples target (the lights' direct light, or ``simulation`` with interreflections), with the painted
    and achieved atlases (at the texels)."""
    from torchlight.forward.direct import irradiance
    from torchlight.intent.report import make_report, surface_intent, surface_report
    from torchlight.intent.targets import SampleTarget
    from torchlight.inverse.sampling import sample_fit_points

    rc, centre, normal = scene.texel_points()
    lights = result.lights

    def light_at(points, normals):
        if simulation is not None:
            return simulation.at(points, normals)
        if len(lights):
            return irradiance(points, normals, lights, scene=scene, progress=False)
        return torch.zeros(len(points), device=points.device)

    texel_model = simulation.at_texels(scene)[rc[:, 0], rc[:, 1]] if simulation is not None else light_at(centre, normal)
    gains = result.completion.gains if result.completion is not None and len(result.completion.gains) == len(lights) else None
    if isinstance(target, SampleTarget):  # judged where its values are: at the run's own fit points
        # The run's own fit points, but with the whole target: with interreflections the run's carry only
        # the target's direct part (what its lights' direct light had to meet).
        samples = (result.fit_points if result.fit_points is not None and simulation is None
                   else sample_fit_points(scene, target, max_points=result.params.fit_points))
        regions = target.regions_at(samples.position, samples.normal)  # the rules named in the file, if any
        report = make_report(samples.intent, light_at(samples.position, samples.normal), samples.area, lights,
                             region=regions, names=target.region_names, units=getattr(target, "units", DEFAULT_UNITS),
                             gains=gains)
        texel_intent = surface_intent(scene, target)
    else:
        report, texel_intent = surface_report(scene, target, texel_model, lights, gains=gains)
    achieved = torch.zeros(scene.atlas.size, device=centre.device)
    achieved[rc[:, 0], rc[:, 1]] = texel_model.to(achieved)
    return report, painted_atlas(scene, texel_intent), achieved


def glare_rows(scene, observers, lights, albedo) -> list[dict]:
    """The UGR (CIE 117) at each observer of the lights as handed back (initial flux), the background
    luminance from their light with interreflections at ``albedo`` (:mod:`torchlight.forward.glare`)."""
    from torchlight.forward.glare import background_luminance, glare_terms, ugr
    from torchlight.forward.radiosity import simulate

    simulation = simulate(scene, lights, bounces=ALL_BOUNCES, albedo=albedo, progress=False)
    rows = []
    for k, observer in enumerate(observers):
        eye, view = torch.tensor(observer.eye), torch.tensor(observer.view)
        background = background_luminance(simulation, eye, view)
        value = ugr(glare_terms(eye, view, lights, scene), background)
        rows.append({"observer": f"observer {k}", "eye": list(observer.eye), "view": list(observer.view),
                     "ugr": None if math.isinf(value) else value, "ugr_max": observer.ugr_max,
                     "background": background})
    return rows


def print_completion(result) -> None:
    c = result.completion
    if c is None:
        return
    if c.added or c.pruned:
        print(f"the voting passes left the painted error at {100 * c.error_before:.1f} %: added {len(c.added)} light(s) "
              f"where light was missing, pruned {len(c.pruned)} that bought too little, now {100 * c.error_after:.1f} %")
    else:
        print(f"the voting passes left the painted error at {100 * c.error_before:.1f} %; no further light lowers it "
              f"by {100 * result.params.min_gain:g} percentage points or more")
    if not math.isnan(c.reachable):
        print(f"for comparison, every place of a 0.4 m grid on the mount lit at once would reach {100 * c.reachable:.1f} % "
              "(about the best any number of these lights can do)")


def variant_names(targets: list[str]) -> list[str] | None:
    """The output subfolder of each ``--target`` when several are given (None for one): the file's name
    without its extension, or what follows ``builtin:`` / ``vertex:``; two targets may not share one."""
    if len(targets) == 1:
        return None
    names = []
    for spec in targets:
        if spec.startswith(("builtin:", "vertex:")):
            name = spec.split(":", 1)[1]
        else:
            name = os.path.splitext(os.path.basename(spec))[0]
        name = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "target"
        if name in names:
            other = targets[names.index(name)]
            raise TorchlightError(f"--target {spec}: {other} writes to the same folder ({name}); give the variants "
                                  "different names")
        names.append(name)
    return names


def cmd_locate(args) -> None:
    from torchlight.intent.load import load_target

    device = device_argument(args.device)
    check_maintenance(args.maintenance)
    dimming = dimming_argument(args.dimming)
    if args.dimming is not None and args.luminaire is None:
        raise TorchlightError("--dimming bounds a product's output: give its photometry with --luminaire FILE")
    names = variant_names(args.target)
    for name in names or []:  # before any work, as for --out itself
        check_out(os.path.join(args.out, name))
    scene = load_scene(args.mesh, args, device)
    # A target given with an albedo is what one sees, total light: interreflections unless --bounces says.
    bounces = args.bounces if args.bounces is not None else (ALL_BOUNCES if args.albedo is not None else 0)
    if bounces < 0:
        raise TorchlightError(f"--bounces must be >= 0, got {bounces}")
    add_midair(scene, args.midair)
    albedo, reflectance_lines = surface_albedo(args, scene)
    # Every variant is read before any is located: a bad one stops the run before minutes of work.
    targets = [load_target(spec, scene, albedo=albedo) for spec in args.target]
    for target in targets:
        if hasattr(target, "rules_at_faces"):  # a paint spec: say where it paints the sides of furniture
            warn_sideways_furniture(target, paint_facings(scene, target))
    if bounces == 0:
        why = "--bounces 0" if args.bounces == 0 else "no --albedo"
        print(f"target read as direct light only ({why}; give --albedo R for total light with interreflections)")
    else:
        why = f"--bounces {bounces}" if args.bounces is not None else "--albedo given; --bounces 0 reads it as direct light"
        at = f"albedo {args.albedo}" if args.albedo is not None else (
            "the surfaces' reflectances" if reflectance_lines else f"albedo {DEFAULT_ALBEDO}")
        print(f"target read as total light: direct and {bounces} interreflected bounces at {at} ({why})")
    print(f"scene: {scene}")
    for line in reflectance_lines:
        print(line)
    options = locate_options(args)
    opening = None if options["luminaire"] is None else options["luminaire"].opening
    if opening is not None and any(getattr(t, "observers", None) for t in targets) and opening.width * opening.length <= 0:
        raise TorchlightError(f"{options['luminaire'].name}: the spec asks for glare (observers), and UGR needs the "
                              "luminaire's luminous area: the file gives a point (no luminous opening)")
    # A luminaire is a product: every light emits its flux (the file's, or --power), dimmed within --dimming.
    product = (None if options["luminaire"] is None else
               Product(options["luminaire"], args.power or options["luminaire"].flux, dimming))
    located = []
    bars = show_bars(args)
    # One bar for every variant; what they print waits until it is gone (the bar and the lines share the
    # terminal), and goes out as it comes where there is no bar (a log).
    printed = io.StringIO() if bars else None
    with one_bar(bars) as job, contextlib.redirect_stdout(printed) if bars else contextlib.nullcontext():
        for k, (spec, target) in enumerate(zip(args.target, targets)):
            if names is not None:
                if job is not None:
                    job.begin_part(k, len(targets), names[k])
                print(f"variant {k + 1} of {len(targets)}: {spec} -> {os.path.join(args.out, names[k])}")
            located.append(_locate_one(scene, target, args, albedo, bounces, options, product))
    if printed is not None:
        sys.stdout.write(printed.getvalue())
    with output_dir(args.out) as tmp:
        for k, (result, outer, report, painted, achieved) in enumerate(located):
            folder = tmp if names is None else os.path.join(tmp, names[k])
            os.makedirs(folder, exist_ok=True)
            write_locate_outputs(folder, scene, result, outer, report, painted, achieved, mesh=args.mesh,
                                  target=args.target[k])


def _locate_one(scene, target, args, albedo, bounces: int, options: dict, product: Product | None = None):
    """One target's locate (and its interreflection loop), printed: ``(result, outer, report, painted,
    achieved)`` for :func:`write_locate_outputs` (under the caller's progress bar). ``options``: the
    :class:`LocateParams` fields of the command line; ``product``: the luminaire every light is."""
    from torchlight.inverse.locate import locate

    outer = None
    target.texel_intent(scene)  # the report's lookup at every texel, first: the fit texels are some of them
    # The run works in maintained flux (the target is maintained light): a given --power is initial.
    factor = check_maintenance(args.maintenance)
    power = maintained_flux(args.power, factor)
    if product is not None:
        options = dict(options, flux_range=product.flux_range(factor))
    if bounces > 0:  # the target carries interreflected light: alternate inverse and forward passes
        from torchlight.inverse.interreflect import locate_interreflected

        outer = locate_interreflected(scene, target, power, albedo=albedo, bounces=bounces, progress=False, **options)
        result, choice = outer.result, outer.power_choice
    else:
        result = locate(scene, target, power, progress=False, **options)
        choice = result.power_choice
    report, painted, achieved = locate_report(scene, target, result, outer.simulation if outer is not None else None)
    if factor != 1.0:  # what is handed back: each light's initial flux, the report's light maintained
        report = report.with_maintenance(factor)
        result = dataclasses.replace(result, lights=initial_lights(result.lights, factor))
        if outer is not None:
            outer = dataclasses.replace(outer, result=result)
    if product is not None:
        report = report.with_products([product] * len(result.lights), result.lights.power.tolist())
    if getattr(target, "observers", None):
        report = report.with_glare(glare_rows(scene, target.observers, result.lights, albedo))
    unit = report.power_unit
    print(f"mount: {result.mount.describe()} ({int(result.mount.texels.sum())} texels on "
          f"{int(result.mount.planes.sum())} planes)")
    if choice is not None:
        print(f"standard power: {choice['power']:.4g} {unit}, chosen (no --power): the painted surfaces ask for "
              f"{choice['received_flux']:.4g} {unit}; forward error at each power tried (painted-area relative RMSE):")
        for run in choice["sweep"]:
            print(f"  {run['power']:.4g} {unit}: {run['lights']} light(s), {100 * run['forward_error']:.2f} %")
    print_completion(result)
    standard = f"{result.params.power:.4g} {unit}"
    if factor != 1.0:
        standard = f"{result.params.power / factor:.4g} {unit} initial ({standard} maintained)"
    how = "each fitted to its own power" if result.params.fit_power else "all at the standard power"
    if product is not None:
        low, high = product.dimming
        how = (f"each {product.name} at its full output, {product.rated_flux:.4g} {unit}" if low == high == 1 else
               f"each {product.name} dimmed within {100 * low:.0f}-{100 * high:.0f} % of {product.rated_flux:.4g} {unit}")
        how += f" (votes at {standard})"
        print(f"found {len(result.lights)} light(s), {how}:")
    else:
        print(f"found {len(result.lights)} light(s), standard power {standard}, {how}:")
    if result.layout is not None:
        print(f"layout: {result.layout} (the regular array met the target better, each light's price counted)"
              if result.params.layout == "free" else f"layout: {result.layout}")
    print_lights(result.lights, unit=unit, gains=[light["buys"] for light in report.lights], product=product)
    print_result(result, direct_part=outer is not None)
    if outer is not None:
        for p in outer.passes:
            before = "-" if p["error_before"] is None else f"{100 * p['error_before']:.2f} %"
            print(f"outer pass {p['pass']}: {p['lights']} lights, forward error with interreflections "
                  f"{before} before, {100 * p['error_after']:.2f} % after")
    for line in report.summary():
        print(line)
    return result, outer, report, painted, achieved

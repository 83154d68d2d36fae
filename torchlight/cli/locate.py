"""``torchlight locate``: where the lights must go; its summary, report and output files."""
from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import os
import re
import sys
from concurrent.futures import ThreadPoolExecutor

import torch

from torchlight.cli.arguments import (ALL_BOUNCES, add_midair, device_argument, load_scene,
                                      luminaire_argument, show_bars, surface_albedo)
from torchlight.cli.outputs import check_out, output_dir
from torchlight.cli.paint import paint_facings, painted_atlas, warn_sideways_furniture
from torchlight.errors import TorchlightError
from torchlight.forward.product import Product, dimming_argument
from torchlight.intent.maintenance import check_maintenance, initial_lights, maintained_flux
from torchlight.inverse.design import locate_design, requirements_only
from torchlight.inverse.params import LocateParams
from torchlight.io.json_file import write_json
from torchlight.progress import one_bar
from torchlight.units import DEFAULT_UNITS


def locate_options(args, luminaire=False) -> dict:
    """The :class:`LocateParams` fields of the command line (``luminaire``: the one already read, else
    the ``--luminaire`` file's)."""
    if luminaire is False:
        luminaire = luminaire_argument(catalogue_files(args)[0] if catalogue_files(args) else None)
    options = dict(density=args.density, threshold=args.threshold, passes=args.passes, seed=args.seed,
                   light_size=args.light_size, refine=not args.no_refine, contour=args.contour,
                   fit_power=not args.same_power, mounts=tuple(args.mount) if args.mount else None, snap=args.snap,
                   min_gain=args.min_gain, luminaire=luminaire, layout=args.layout)
    if args.max_lights is not None:
        options["max_lights"] = args.max_lights
    return options


def catalogue_files(args) -> list[str]:
    """The ``--luminaire`` files given (locate takes several: a catalogue)."""
    files = args.luminaire
    return [] if files is None else [files] if isinstance(files, str) else list(files)


def print_lights(lights, truth=None, unit: str = "lm", gains=None, products=None, votes: bool = True) -> None:
    """One line per light; with ``truth``, each found light's nearest true light and the distance; with
    ``gains``, how much higher the painted error would be without it; with ``products [L]``, the product
    each is, at its output and watts; ``votes``: each light's votes (not for a design, which casts none)."""
    for k in range(len(lights)):
        p, n = lights.position[k].tolist(), lights.normal[k].tolist()
        flux = f"{float(lights.power[k]):.4g} {unit}" if products is None else products[k].describe(float(lights.power[k]))
        line = (f"  light {k}: position ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, normal ({n[0]:.2f}, {n[1]:.2f}, "
                f"{n[2]:.2f}), {flux}, plane {int(lights.plane[k])}"
                f"{' (mid-air)' if bool(lights.midair[k]) else ''}" + (f", {float(lights.votes[k]):.0f} votes" if votes else ""))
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
    if result.stats.get("passes"):  # (a design for requirements casts no votes)
        render_votes(scene, result.votes, os.path.join(folder, "votes.png"), lights=result.lights,
                     title=f"votes (first pass), {len(result.lights)} lights found")
    completion = result.completion
    params = dataclasses.asdict(dataclasses.replace(result.params, luminaire=None))
    params["luminaire"] = None if result.params.luminaire is None else os.path.abspath(result.params.luminaire.name)
    if result.lights.mixed:  # a catalogue's mixed design: every product it holds
        params["luminaire"] = [os.path.abspath(luminaire.name) for luminaire in result.lights.luminaire]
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
        summary["outer_seconds"] = outer.seconds  # the whole interreflection loop (timings: the kept pass's run's)
    write_json(os.path.join(folder, "locate.json"), summary)
    if report is not None:
        write_json(os.path.join(folder, "report.json"), report.as_dict())
        # The two pictures at once: their rays, arrays and PNG encoding let go of the interpreter's lock.
        with ThreadPoolExecutor(2) as pool:
            pictures = [pool.submit(render_report, scene, report, painted, achieved, os.path.join(folder, "report.png"),
                                    lights=result.lights),
                        pool.submit(render_plan, scene, achieved, result.lights, os.path.join(folder, "plan.png"),
                                    compliance=report.compliance, unit=unit_names(report.units)["illuminance"])]
        for picture in pictures:
            picture.result()  # (raises what the picture raised)


def locate_report(scene, target, result, simulation=None):
    """The :class:`torchlight.intent.report.Report` of a locate result at every covered texel
    (:func:`torchlight.intent.report.surface_report`, as the studio reports), or at the samples of a
    samples target (the lights' direct light, or ``simulation`` with interreflections), with the painted
    and achieved atlases (at the texels)."""
    from torchlight.forward.direct import irradiance
    from torchlight.intent.calculation_grid import calculation_grid
    from torchlight.intent.report import make_report, surface_intent, surface_report
    from torchlight.intent.requirements import compliance
    from torchlight.intent.targets import SampleTarget
    from torchlight.inverse.sampling import sample_fit_points
    from torchlight.units import unit_names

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
    grid = calculation_grid(scene, target)
    if grid is not None and len(grid):  # requirements are judged at their calculation points
        report = dataclasses.replace(report, compliance=compliance(
            grid.requirements, grid.regions(light_at(grid.position, grid.normal)),
            unit_names(report.units)["illuminance"]))
    achieved = torch.zeros(scene.atlas.size, device=centre.device)
    achieved[rc[:, 0], rc[:, 1]] = texel_model.to(achieved)
    return report, painted_atlas(scene, texel_intent), achieved


def catalogue_key(report, result, product) -> tuple:
    """What ranks a catalogue's runs (the least first): requirements not met, then luminaires, then
    watts (lm where a file gives none); without requirements, the painted error plus each light's price
    (``min_gain``, as the completion prices it)."""
    failed = sum(not row["pass"] for row in report.compliance)
    if report.compliance:
        watts = product.watts(float(result.lights.power.sum())) if product is not None else math.nan
        return (failed, len(result.lights), watts if math.isfinite(watts) else float(result.lights.power.sum()))
    return (0, report.error + result.params.min_gain * len(result.lights), 0.0)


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
    # The target is the finished room's light (direct and interreflected) unless --direct-only says.
    direct_only = getattr(args, "direct_only", False)
    if direct_only and args.bounces not in (None, 0):
        raise TorchlightError(f"--direct-only and --bounces {args.bounces} contradict each other; give one")
    bounces = 0 if direct_only else (args.bounces if args.bounces is not None else ALL_BOUNCES)
    if bounces < 0:
        raise TorchlightError(f"--bounces must be >= 0, got {bounces}")
    add_midair(scene, args.midair)
    albedo, reflectance_lines = surface_albedo(args, scene, classes=bounces > 0)
    # Every variant is read before any is located: a bad one stops the run before minutes of work.
    targets = [load_target(spec, scene, albedo=albedo) for spec in args.target]
    for target in targets:
        if hasattr(target, "rules_at_faces"):  # a paint spec: say where it paints the sides of furniture
            warn_sideways_furniture(target, paint_facings(scene, target))
    if bounces == 0:
        print(f"target read as direct light only ({'--direct-only' if direct_only else '--bounces 0'})")
    else:
        at = f"albedo {args.albedo}" if args.albedo is not None else "the surfaces' reflectances"
        print(f"target read as the finished room's light: direct and {bounces} interreflected bounces at {at} "
              "(--direct-only reads it as direct light)")
    print(f"scene: {scene}")
    for line in reflectance_lines:
        print(line)
    # A luminaire is a product: every light emits its flux (the file's, or --power), dimmed within --dimming;
    # several (a catalogue) are each tried. Each file is read once, here.
    luminaires = [luminaire_argument(path) for path in catalogue_files(args)]
    options = locate_options(args, luminaires[0] if luminaires else None)
    if getattr(args, "one_product", False) and len(luminaires) < 2:
        raise TorchlightError("--one-product chooses among products: give two or more --luminaire FILE")
    for luminaire in luminaires:
        opening = luminaire.opening
        if any(getattr(t, "observers", None) for t in targets) and opening.width * opening.length <= 0:
            raise TorchlightError(f"{luminaire.name}: the spec asks for glare (observers), and UGR needs the "
                                  "luminaire's luminous area: the file gives a point (no luminous opening)")
    products = [Product(luminaire, args.power or luminaire.flux, dimming) for luminaire in luminaires] or None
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
            located.append(_locate_one(scene, target, args, albedo, bounces, options, products))
    if printed is not None:
        sys.stdout.write(printed.getvalue())
    with output_dir(args.out) as tmp:
        for k, (result, outer, report, painted, achieved) in enumerate(located):
            folder = tmp if names is None else os.path.join(tmp, names[k])
            os.makedirs(folder, exist_ok=True)
            write_locate_outputs(folder, scene, result, outer, report, painted, achieved, mesh=args.mesh,
                                  target=args.target[k])


def _product_options(args, options: dict, product: Product | None) -> tuple[dict, float | None]:
    """``(options, power)``: the command line's :class:`LocateParams` fields with ``product``'s luminaire
    and output range (maintained), and ``--power`` maintained (the runs work in maintained flux)."""
    factor = check_maintenance(args.maintenance)
    if product is not None:
        options = dict(options, luminaire=product.luminaire, flux_range=product.flux_range(factor))
    return options, maintained_flux(args.power, factor)


def _catalogue_design(scene, target, args, albedo, bounces: int, options: dict, products: list, shared: dict):
    """A catalogue's design for requirements: ``(product, result, simulation, kind, listing)``. Each
    product's design is drafted by the design's own model (:func:`draft_design`); only the best (fewest
    requirements unmet, then luminaires, then watts) is grown into a mixed design (unless
    ``--one-product``) and checked by the full model. ``kind``: each light's product where mixed, else
    None; ``listing``: ``(product, luminaires, requirements met, requirements)`` of each draft."""
    from torchlight.inverse.design import draft_design, finish_design

    factor = check_maintenance(args.maintenance)
    drafts = []
    for product in products:
        product_options, power = _product_options(args, options, product)
        draft = draft_design(scene, target, LocateParams(**dict(product_options, power=power)), albedo, bounces,
                             shared, check=False)
        watts = product.watts(float(draft.design.lights.power.sum()) / factor)
        drafts.append(((draft.design.unmet, len(draft.design.lights), watts if math.isfinite(watts) else
                        float(draft.design.lights.power.sum())), product, draft))
    ranked = sorted(drafts, key=lambda d: d[0])
    _, product, draft = ranked[0]
    required = draft.light.judge.count()
    listing = [(p, len(d.design.lights), required - d.design.unmet, required) for _, p, d in drafts]
    if not getattr(args, "one_product", False) and draft.design.meets:
        from torchlight.inverse.mixing import locate_mixed

        mixed = locate_mixed(draft, products.index(product), products, factor)
        if mixed is not None:
            return (product, *mixed, listing)
    if draft.confirmed():  # (the common case: the best draft meets them by the full model too)
        return (product, *finish_design(draft), None, listing)
    # The full model finds the best draft short: every product's design as a run without a catalogue makes
    # it (its next layouts checked), ranked by the full model's word, then luminaires, then watts.
    runs = []
    for product in products:
        product_options, power = _product_options(args, options, product)
        result, simulation = locate_design(scene, target, LocateParams(**dict(product_options, power=power)), albedo,
                                           bounces, shared)
        watts = product.watts(float(result.lights.power.sum()) / factor)
        runs.append(((result.poor is not None, len(result.lights), watts if math.isfinite(watts) else
                      float(result.lights.power.sum())), product, result, simulation))
    _, product, result, simulation = min(runs, key=lambda run: run[0])
    return product, result, simulation, None, listing


def _run_one(scene, target, args, albedo, bounces: int, options: dict, product: Product | None, shared: dict):
    """``(result, outer, simulation, choice)``: one target's locate with one product (or the standard
    light): the design of a spec of requirements only, else the voting run (in the interreflection
    loop where the target is total light); ``shared``: what one target's runs share (the gather rays)."""
    from torchlight.inverse.locate import locate

    outer = None
    options, power = _product_options(args, options, product)
    simulation = None
    if requirements_only(target):  # a count and a layout to find, no shape to explain
        result, simulation = locate_design(scene, target, LocateParams(**dict(options, power=power)), albedo, bounces,
                                           shared)
        choice = None
    elif bounces > 0:  # the target carries interreflected light: alternate inverse and forward passes
        from torchlight.inverse.interreflect import locate_interreflected

        outer = locate_interreflected(scene, target, power, albedo=albedo, bounces=bounces, progress=False, **options)
        result, choice, simulation = outer.result, outer.power_choice, outer.simulation
    else:
        result = locate(scene, target, power, progress=False, **options)
        choice = result.power_choice
    return result, outer, simulation, choice


def _locate_one(scene, target, args, albedo, bounces: int, options: dict, products: list | None = None):
    """One target's locate (and its interreflection loop), printed: ``(result, outer, report, painted,
    achieved)`` for :func:`write_locate_outputs` (under the caller's progress bar). ``options``: the
    :class:`LocateParams` fields of the command line; ``products``: the luminaires a light may be (a
    catalogue: each is tried, all lights one product, and the best kept), or None for the standard light."""
    target.texel_intent(scene)  # the report's lookup at every texel, first: the fit texels are some of them
    factor = check_maintenance(args.maintenance)
    shared, kind, outer, choice = {}, None, None, None  # kind: each light's product where a design mixes them
    if products is not None and len(products) > 1 and requirements_only(target):
        product, result, simulation, kind, listing = _catalogue_design(scene, target, args, albedo, bounces, options,
                                                                       products, shared)
        report, painted, achieved = locate_report(scene, target, result, simulation)
        print("catalogue: each product's design drafted at the calculation points (fewest luminaires meeting every "
              "requirement, then the least watts), the best kept" + (", then mixed (each light one of the products)"
                                                                    if kind is not None else "")
              + " and checked by the full model:")
        for p, count, met, required in listing:
            print(f"  {p.name}: {count} luminaire(s), {met} of {required} requirements met"
                  + ("  <- chosen" if p is product and kind is None else ""))
        if kind is not None:
            met = sum(row["pass"] for row in report.compliance)
            print(f"  mixed, from {product.name}'s: {len(result.lights)} luminaire(s), {met} of "
                  f"{len(report.compliance)} requirements met  <- chosen")
    else:
        runs = []
        for product in products or [None]:
            result, outer, simulation, choice = _run_one(scene, target, args, albedo, bounces, options, product, shared)
            report, painted, achieved = locate_report(scene, target, result, simulation)
            runs.append((catalogue_key(report, result, product), product, result, outer, choice, report, painted,
                         achieved))
        _, product, result, outer, choice, report, painted, achieved = min(runs, key=lambda run: run[0])
        if len(runs) > 1:
            print("catalogue: each product tried for every light, the best kept (the fewest requirements unmet, then "
                  "the least painted error with each light's price):")
            for key, p, r, *_, rep, _, _ in runs:
                met = sum(row["pass"] for row in rep.compliance)
                met = f"{met} of {len(rep.compliance)} requirements met, " if rep.compliance else ""
                print(f"  {p.name}: {len(r.lights)} luminaire(s), {met}painted error {100 * rep.error:.1f} %"
                      + ("  <- chosen" if p is product else ""))
    each = None if product is None else [product] * len(result.lights) if kind is None else \
        [products[k] for k in kind.tolist()]
    if requirements_only(target):
        report = dataclasses.replace(report, requirements_only=True)
    if factor != 1.0:  # what is handed back: each light's initial flux, the report's light maintained
        report = report.with_maintenance(factor)
        result = dataclasses.replace(result, lights=initial_lights(result.lights, factor))
        if outer is not None:
            outer = dataclasses.replace(outer, result=result)
    if product is not None:
        report = report.with_products(each, result.lights.power.tolist())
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
    power = result.params.power
    standard = "" if power is None else f"{power:.4g} {unit}"
    if factor != 1.0 and power is not None:
        standard = f"{power / factor:.4g} {unit} initial ({standard} maintained)"
    how = "each fitted to its own power" if result.params.fit_power else "all at the standard power"
    if product is not None:
        low, high = product.dimming
        how = (f"each {product.name} at its full output, {product.rated_flux:.4g} {unit}" if low == high == 1 else
               f"each {product.name} dimmed within {100 * low:.0f}-{100 * high:.0f} % of {product.rated_flux:.4g} {unit}")
        if kind is not None:
            how = ("each one of the catalogue's products at its full output" if low == high == 1 else
                   f"each one of the catalogue's products dimmed within {100 * low:.0f}-{100 * high:.0f} % of its output")
        if power is not None:
            how += f" (votes at {standard})"
        print(f"found {len(result.lights)} light(s), {how}:")
    elif power is None:
        print(f"found {len(result.lights)} light(s), {how}:")
    else:
        print(f"found {len(result.lights)} light(s), standard power {standard}, {how}:")
    if result.layout is not None and not result.stats.get("passes"):
        print(f"layout: {result.layout}: the fewest luminaires meeting every requirement, of "
              f"{result.stats['layouts']} layouts ({result.stats['layouts_meeting']} meeting) judged at "
              f"{result.stats['grid_points']} calculation points")
    elif result.layout is not None:
        print(f"layout: {result.layout} (the regular array met the target better, each light's price counted)"
              if result.params.layout == "free" else f"layout: {result.layout}")
    print_lights(result.lights, unit=unit, gains=[light["buys"] for light in report.lights], products=each,
                 votes=bool(result.stats.get("passes")))
    if result.stats.get("passes"):
        print_result(result, direct_part=outer is not None)
    else:
        print(f"time: {', '.join(f'{k} {v:.2f} s' for k, v in result.timings.items() if k != 'total')}; "
              f"total {result.timings['total']:.2f} s")
        if result.poor is not None:
            print(f"a poor answer: {result.poor}")
    if outer is not None:
        for p in outer.passes:
            before = "-" if p["error_before"] is None else f"{100 * p['error_before']:.2f} %"
            print(f"outer pass {p['pass']}: {p['lights']} lights, forward error with interreflections "
                  f"{before} before, {100 * p['error_after']:.2f} % after ({p['seconds']:.2f} s)")
        print(f"the interreflection loop: {len(outer.passes)} pass(es), {outer.seconds:.2f} s")
    for line in report.summary():
        print(line)
    return result, outer, report, painted, achieved

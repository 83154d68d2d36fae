"""The studio's design for requirements: what ``torchlight locate MESH --target SPEC [--luminaire FILE]
--maintenance MF`` hands back for a spec that states requirements only (``mean_min``, ``uniformity``), on
the studio's scene, in the finished room's light (the surfaces' reflectances, every bounce): the
luminaires (each the studio's product at its full output, or Lambertian squares of one flux without one),
the compliance table at the calculation points (EN 12464-1), the watts and W/m² of floor, the light each
face achieves, and the plan (``plan.png``) the command writes."""
from __future__ import annotations

import io

import numpy as np
import torch

from torchlight.errors import TorchlightError

ALL_BOUNCES = 8  # as the command's finished room's light


def requirements_spec(spec):
    """The paint spec ``spec`` (a dict, or ``builtin:NAME``) as a JSON-ready dict; a :class:`TorchlightError`
    where it is neither."""
    from torchlight.examples.specs import builtin_spec

    if isinstance(spec, str) and spec.startswith("builtin:"):
        return builtin_spec(spec[len("builtin:"):])
    if not isinstance(spec, dict):
        raise TorchlightError('design spec: expected a paint spec (an object with "rules") or "builtin:NAME"')
    return spec


def design(workspace, spec, maintenance: float = 1.0, luminaire=None) -> tuple[dict, bytes]:
    """``(answer, plan)``: the design of ``spec`` (a paint spec dict, or ``builtin:NAME``) on ``workspace``'s
    scene at maintenance factor ``maintenance``, ``luminaire`` the product (None: the standard light); the
    page's answer (``lights`` at their initial flux with ``product``, ``output``, ``watts``; ``achieved``
    per face and ``corners``, lux of the initial flux, as an edit of them shows it; ``compliance``,
    maintained; ``luminaires``, ``total_watts``,
    ``watts_per_m2``, ``floor_m2``, ``layout``, ``meets``) and the plan's PNG bytes.

    Raises:
        TorchlightError: a spec that is not one of requirements only, a bad factor, no ceiling to design on.
    """
    from torchlight.forward.product import Product
    from torchlight.intent.maintenance import check_maintenance, initial_lights
    from torchlight.intent.paint import PaintSpec
    from torchlight.intent.requirements import compliance
    from torchlight.inverse.design import draft_design, finish_design, requirements_only
    from torchlight.inverse.params import LocateParams
    from torchlight.io.plan import render_plan
    from torchlight.scene.reflectance import CLASSES, scene_reflectance, surface_classes
    from torchlight.studio.state import lights_json

    scene = workspace.scene
    factor = check_maintenance(maintenance, "maintenance")
    target = PaintSpec(scene, requirements_spec(spec), where="design spec")
    if not requirements_only(target):
        raise TorchlightError("design spec: a design needs a spec of requirements only (every rule a mean_min or a "
                              "uniformity, no level, min or max of its own); paint levels and Locate for the rest")
    albedo, _ = scene_reflectance(scene)
    product = None if luminaire is None else Product(luminaire, luminaire.flux, (1.0, 1.0))
    params = LocateParams(luminaire=luminaire, flux_range=None if product is None else product.flux_range(factor))
    # The gather rays and the interreflection operator (factored) are the page's finished-room view's: the
    # same albedo and seed, made once for both.
    operator = workspace.total_light().transport
    draft = draft_design(scene, target, params, albedo, ALL_BOUNCES,
                         {"gather": operator.gather, "transport": operator})
    result, simulation = finish_design(draft)
    grid = draft.light.grid
    rows = compliance(grid.requirements, grid.regions(simulation.at(grid.position, grid.normal)), "lx")

    lights = initial_lights(result.lights, factor)
    entries = lights_json(lights)
    watts = []
    for entry, flux in zip(entries, lights.power.tolist()):
        entry["maintained_power"] = flux * factor
        if product is not None:
            w = product.watts(flux)
            entry.update(product=product.name, output=product.output(flux), watts=w if np.isfinite(w) else None)
            watts.append(entry["watts"])
    total = float(sum(watts)) if watts and all(w is not None for w in watts) else None
    floor = float(scene.mesh.face_areas[surface_classes(scene) == CLASSES.index("floor")].sum())
    # The view at the lights' initial flux, as every edit of them shows it (the compliance is maintained).
    model = workspace.model(result.lights, simulation=simulation) / factor
    rc, _, _ = scene.texel_points()
    achieved = torch.zeros(scene.atlas.size)
    achieved[rc[:, 0], rc[:, 1]] = simulation.at_texels(scene)[rc[:, 0], rc[:, 1]].float().cpu()
    plan = io.BytesIO()
    render_plan(scene, achieved, result.lights, plan, compliance=rows, unit="lx")
    answer = {"lights": entries, "achieved": [round(float(x), 3) for x in workspace.per_face(model)],
              "corners": [round(float(x), 3) for x in model[len(workspace.points) - workspace.corners:]],
              "compliance": rows, "meets": result.poor is None and all(row["pass"] for row in rows),
              "luminaires": len(entries), "total_watts": total, "floor_m2": floor,
              "watts_per_m2": None if total is None or floor <= 0 else total / floor,
              "maintenance_factor": factor, "layout": result.layout, "poor": result.poor,
              "product": None if product is None else product.name}
    return answer, plan.getvalue()

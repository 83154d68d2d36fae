"""A design for requirements: the fewest luminaires that meet every requirement of a spec (Ēm, U0 per
region, EN 12464-1), then the least flux, in the finished room's light.

A spec that only states requirements (``mean_min``, ``uniformity``; no level, no bound of its own) has
no shape to explain: what it asks is a count and a layout. So every regular array of the light (rows ×
columns up to 8 × 6 on the mount's largest ceiling, :mod:`torchlight.inverse.array`) is judged at the
requirements' calculation points (:mod:`torchlight.intent.calculation_grid`) by its direct light plus
its interreflected light (:class:`torchlight.forward.transport.Transport`; none with ``--direct-only``),
each at the least flux that meets them within the product's output. Lights are taken out of the
meeting arrays with the fewest lights (and a few more) one at a time while the rest still meet every
requirement (fewer luminaires, no longer a strict array); the fewest lights win, then the least flux.
The winner is checked by the caller's full model (``verify``: a radiosity simulation at the same
points); where that disagrees, the next one is.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import torch

from torchlight.errors import TorchlightError
from torchlight.forward.direct import irradiance
from torchlight.forward.lights import Lights
from torchlight.forward.radiosity import make_gather, simulate
from torchlight.forward.transport import Transport
from torchlight.intent.calculation_grid import calculation_grid
from torchlight.intent.requirements import PointRequirements
from torchlight.inverse.array import meeting_flux, array_layouts
from torchlight.inverse.lightset import standard_lights
from torchlight.inverse.problem import prepare
from torchlight.inverse.run import LocateResult

VERIFIED = 3  # candidates the full model checks at most
THIN_SLACK = 2  # arrays of up to this many lights more than the fewest meeting are thinned too


@dataclass
class Design:
    """What :func:`design` chose.

    Attributes:
        lights: the luminaires (flux in lm, maintained where the run works maintained).
        layout: in words (an array, or an array less some lights).
        meets: every requirement met (by the full model where ``verify`` was given).
        arrays: regular arrays judged; meeting: of them, how many meet every requirement.
        seconds: per stage.
    """

    lights: Lights
    layout: str
    meets: bool
    arrays: int
    meeting: int
    seconds: dict = field(default_factory=dict)


def requirements_only(target) -> bool:
    """Whether ``target`` asks for requirements only: a paint spec whose every painted rule states a
    requirement (``mean_min`` or ``uniformity``) and no level or bound of its own."""
    rules = getattr(target, "rules", None)
    if not rules or not getattr(target, "requirements", None):
        return False
    return all(rule.unpainted or (rule.requirement is not None and not rule.paints_own) for rule in rules)


def design(scene, grid, params, mount, transport=None, verify=None) -> Design | None:
    """The design of the fewest lights (``params.luminaire``, or the square of ``params.light_size``)
    meeting every requirement at the calculation ``grid``
    (:class:`torchlight.intent.calculation_grid.CalculationGrid`) with ``params.flux_range`` (None: any
    one flux), on the ``mount``'s largest ceiling; ``transport`` adds interreflected light; ``verify``
    (lights -> bool) is the full model's word. None where the mount has no ceiling an array fits on."""
    seconds = {}
    t = time.perf_counter()
    plane, layouts = array_layouts(scene, mount)
    if not layouts:
        return None
    places = torch.cat([p for _, _, p in layouts])
    device = grid.position.device
    unit = standard_lights(scene, places.to(device), torch.full((len(places),), plane), 1.0, params.light_size,
                           luminaire=params.luminaire)
    columns = irradiance(grid.position, grid.normal, unit, scene=scene, samples_per_side=params.samples_per_side,
                         per_light=True, progress=False).double().cpu()
    seconds["direct"] = time.perf_counter() - t
    t = time.perf_counter()
    if transport is not None:
        columns = columns + transport.indirect_columns(scene, unit, grid.position, grid.normal)
    seconds["interreflections"] = time.perf_counter() - t
    t = time.perf_counter()
    judge = grid_requirements(grid)
    area = grid.area.double()
    candidates, start = [], 0
    for along, across, p in layouts:
        index = torch.arange(start, start + len(p))
        start += len(p)
        flux = meeting_flux(judge, columns[:, index], _start_flux(columns[:, index], judge, area, params), area, params)
        candidates.append((along, across, index, flux))
    meeting = [c for c in candidates if c[3] is not None]
    seconds["arrays"] = time.perf_counter() - t

    def lights_of(index, flux):
        return standard_lights(scene, places[index].to(device), torch.full((len(index),), plane), flux.float().to(device),
                               params.light_size, luminaire=params.luminaire)

    t = time.perf_counter()
    # The arrays of the fewest lights, and a few more (one of them may do without more of its lights),
    # each thinned; the fewest lights after that, then the least flux.
    fewest = min((len(c[2]) for c in meeting), default=0)
    thinned = []
    for along, across, index, flux in meeting:
        if len(index) <= fewest + THIN_SLACK:
            kept, kept_flux, removed = _thinned(judge, columns, index, flux, area, params)
            thinned.append((len(kept), float(kept_flux.sum()), along, across, kept, kept_flux, removed))
    thinned.sort(key=lambda c: c[:2])
    seconds["thinning"] = time.perf_counter() - t
    t = time.perf_counter()
    for _, _, along, across, index, flux, removed in thinned[:VERIFIED]:
        text = f"a regular array of {along} × {across} on plane {plane}"
        if removed:
            text += f", less {removed} light{'s' if removed > 1 else ''} it needs not"
        lights = lights_of(index, flux)
        if verify is None or verify(lights):
            seconds["verify"] = time.perf_counter() - t
            return Design(lights, text, True, len(layouts), len(meeting), seconds)
    # None meets: the array that comes closest at full output, said so.
    along, across, index, _ = min(candidates, key=lambda c: (_shortfall(judge, columns[:, c[2]], area, params), len(c[2])))
    flux = torch.full((len(index),), _high(params), dtype=torch.float64)
    seconds["verify"] = time.perf_counter() - t
    return Design(lights_of(index, flux), f"a regular array of {along} × {across} on plane {plane}", False,
                  len(layouts), len(meeting), seconds)


def locate_design(scene, target, params, albedo, bounces: int):
    """``(result, simulation)``: the :func:`design` of the fewest lights meeting ``target``'s
    requirements at their calculation points, under ``params`` (its luminaire, ``flux_range``, mount),
    as a :class:`LocateResult` (no votes: ``stats["passes"]`` 0), and its light simulated with ``bounces``
    interreflected bounces at ``albedo`` (None with none: the design is in direct light)."""
    t0 = time.perf_counter()
    problem = prepare(scene, target, density=params.density, seed=params.seed, mounts=params.mounts,
                      fit_points=params.fit_points)
    grid = calculation_grid(scene, target)
    if grid is None or len(grid) == 0:
        raise TorchlightError("the spec's requirements select no surface a calculation grid can be laid on")
    gather = make_gather(scene, albedo) if bounces > 0 else None
    transport = None if gather is None else Transport.of(scene, gather)
    judge = grid_requirements(grid)
    simulated = {}

    def light_at_grid(lights):
        if gather is None:
            return _direct_at(scene, lights, grid.position, grid.normal), None
        sim = simulate(scene, lights, bounces=bounces, albedo=albedo, gather=gather, progress=False)
        return sim.at(grid.position, grid.normal), sim

    def verify(lights):
        values, sim = light_at_grid(lights)
        simulated["last"] = sim
        return judge.met(values, grid.area)

    chosen = design(scene, grid, params, problem.mount, transport, verify)
    if chosen is None:
        raise TorchlightError("no regular array fits on the mount's ceiling: a design for requirements lays its "
                              "luminaires out on the largest ceiling the mount allows (see --mount)")
    simulation = simulated.get("last") if chosen.meets else light_at_grid(chosen.lights)[1]
    if simulation is not None and not torch.equal(simulation.lights.position, chosen.lights.position):
        simulation = light_at_grid(chosen.lights)[1]
    fit = problem.fit
    model = simulation.at(fit.position, fit.normal) if simulation is not None else _direct_at(
        scene, chosen.lights, fit.position, fit.normal)
    timings = dict(problem.timings, **chosen.seconds)
    timings["total"] = time.perf_counter() - t0
    empty = torch.zeros(scene.atlas.size)
    stats = {"vote_points": 0, "voting_points": 0, "fit_points": len(fit), "pairs": 0, "candidates": 0, "rays": 0,
             "passes": 0, "arrays": chosen.arrays, "arrays_meeting": chosen.meeting, "grid_points": len(grid)}
    result = LocateResult(lights=chosen.lights, votes=empty, last_votes=empty, params=params, timings=timings,
                          stats=stats, passes=[], forward_error=fit.intent.relative_error(model, fit.area),
                          vote_points=problem.votes, fit_points=fit, mount=problem.mount, layout=chosen.layout,
                          poor=None if chosen.meets else "no layout of these luminaires meets every requirement: the "
                          "closest array is handed back (see the compliance table)")
    return result, simulation


def _direct_at(scene, lights, points, normals):
    """The lights' direct irradiance ``[N]`` at surface points."""
    return irradiance(points, normals, lights, scene=scene, progress=False)


def grid_requirements(grid) -> PointRequirements:
    """The requirements of ``grid``'s regions, judged at its points."""
    return PointRequirements(grid.region, torch.tensor([r.mean_min for r in grid.requirements], dtype=torch.float64),
                             torch.tensor([r.uniformity for r in grid.requirements], dtype=torch.float64))


def _high(params) -> float:
    return float(params.flux_range[1]) if params.flux_range is not None else float(params.power or 1.0)


def _start_flux(block: torch.Tensor, judge, area: torch.Tensor, params) -> torch.Tensor:
    """Every light alike: at the product's full output, or (any flux) at the flux that meets the means."""
    if params.flux_range is not None:
        return torch.full((block.shape[1],), float(params.flux_range[1]), dtype=torch.float64)
    scale, _ = judge.shortfall(block.sum(1), area)
    return torch.full((block.shape[1],), scale if math.isfinite(scale) else 0.0, dtype=torch.float64)


def _shortfall(judge, block: torch.Tensor, area: torch.Tensor, params) -> float:
    """How far an array at full output is from meeting every requirement: the larger of the flux factor
    its means need and the inverse of its worst uniformity ratio (1: just met)."""
    scale, worst = judge.shortfall(block @ _start_flux(block, judge, area, params), area)
    return max(scale, 1.0 / max(worst, 1e-9))


def _thinned(judge, columns: torch.Tensor, index: torch.Tensor, flux: torch.Tensor, area: torch.Tensor, params):
    """``(index, flux, removed)``: the lights ``index`` less those that can go, one at a time (the one
    whose going leaves the least flux first), while the rest still meet every requirement."""
    removed = 0
    while len(index) > 1:
        best = None
        for k in range(len(index)):
            keep = torch.cat([index[:k], index[k + 1:]])
            trial = meeting_flux(judge, columns[:, keep], torch.cat([flux[:k], flux[k + 1:]]), area, params)
            if trial is not None and (best is None or float(trial.sum()) < float(best[1].sum())):
                best = (keep, trial)
        if best is None:
            break
        index, flux = best
        removed += 1
    return index, flux, removed


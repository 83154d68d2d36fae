"""A design for requirements: the fewest luminaires that meet every requirement of a spec (Ēm, U0 per
region, EN 12464-1), then the least flux, in the finished room's light.

A spec that only states requirements (``mean_min``, ``uniformity``; no level, no bound of its own) has
no shape to explain: what it asks is a count and a layout. So every regular array of the light (rows ×
columns up to 8 × 6 on the mount's largest ceiling, :mod:`torchlight.inverse.array`), and layouts at one
spacing over every ceiling of the mount (0.8 to 4.3 m), is judged at the
requirements' calculation points (:mod:`torchlight.intent.calculation_grid`) by its direct light plus
its interreflected light (:class:`torchlight.forward.transport.Transport`; none with ``--direct-only``),
each at the least flux that meets them within the product's output. Lights are taken out of the
meeting arrays with the fewest lights (and a few more) one at a time while the rest still meet every
requirement (fewer luminaires, no longer a strict array); the fewest lights win, then the least flux,
then the fewest taken out, then the most uniform.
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
from torchlight.inverse.array import FACING_DOWN, array_layouts, grid_places, meeting_flux, on_mount
from torchlight.inverse.lightset import standard_lights
from torchlight.inverse.mounts import footprint_margin
from torchlight.inverse.problem import prepare
from torchlight.inverse.run import LocateResult

VERIFIED = 3  # candidates the full model checks at most
SPACINGS = tuple(round(0.8 * 1.15 ** k, 2) for k in range(13))  # m, 0.8 to 4.3: the evenly spaced layouts
MIN_CEILING = 1.0  # m²: a smaller plane facing down is no ceiling to light a room from
THIN_SLACK = 2  # arrays of up to this many lights more than the fewest meeting are thinned too


@dataclass
class Design:
    """What :func:`design` chose.

    Attributes:
        lights: the luminaires (flux in lm, maintained where the run works maintained).
        layout: in words (an array or an evenly spaced layout, perhaps less some lights).
        meets: every requirement met (by the full model where ``verify`` was given).
        layouts: layouts judged; meeting: of them, how many meet every requirement.
        unmet: requirements the design's own model (direct plus Transport's light at the calculation
            points) finds unmet: 0 where it meets them.
        seconds: per stage.
    """

    lights: Lights
    layout: str
    meets: bool
    layouts: int
    meeting: int
    unmet: int = 0
    seconds: dict = field(default_factory=dict)


def requirements_only(target) -> bool:
    """Whether ``target`` asks for requirements only: a paint spec whose every painted rule states a
    requirement (``mean_min`` or ``uniformity``) and no level or bound of its own."""
    rules = getattr(target, "rules", None)
    if not rules or not getattr(target, "requirements", None):
        return False
    return all(rule.unpainted or (rule.requirement is not None and not rule.paints_own) for rule in rules)


@dataclass
class Layout:
    """A candidate layout: ``places [N, 3]`` on ``planes [N]``, in words."""

    text: str
    places: torch.Tensor
    planes: torch.Tensor


def candidate_layouts(scene, mount, min_spacing: float = 0.0) -> list[Layout]:
    """Every regular array (rows × columns up to 8 × 6) on the mount's largest ceiling, and layouts at one
    spacing over every ceiling of the mount (each ceiling's bounding rectangle cut into near-square cells
    of that spacing, a light in the middle of each cell on the mount, no closer than ``min_spacing`` m):
    rooms of several ceilings, or of one that is not a rectangle, get lights everywhere at once."""
    plane, arrays = array_layouts(scene, mount)
    layouts = [Layout(f"a regular array of {a} × {c} on plane {plane}", p, torch.full((len(p),), plane))
               for a, c, p in arrays]
    ceilings = ceiling_planes(scene, mount)
    if not ceilings:
        return layouts
    for spacing in SPACINGS:
        if spacing < min_spacing:
            continue  # luminaires side by side would overlap
        parts = [(k, spaced_places(scene, mount, k, spacing)) for k in ceilings]
        parts = [(k, p) for k, p in parts if p is not None and len(p)]
        if not parts or (len(parts) == 1 and parts[0][0] == plane and _is_array(parts[0][1], arrays)):
            continue  # nothing there, or one of the arrays already
        places = torch.cat([p for _, p in parts])
        planes = torch.cat([torch.full((len(p),), k) for k, p in parts])
        where = "" if len(parts) == 1 else f" on {len(parts)} ceilings"
        layouts.append(Layout(f"{len(places)} luminaires at {spacing:g} m spacing{where}", places, planes))
    return layouts


def ceiling_planes(scene, mount) -> list[int]:
    """The mount's planes facing down (ceilings, not mid-air) with at least ``MIN_CEILING`` m² on it."""
    planes = scene.planes
    down = ((planes.normal[:, 2] < FACING_DOWN) & ~planes.midair & mount.planes).cpu()
    area = torch.zeros(scene.num_planes, dtype=torch.float64).index_add_(
        0, scene.atlas.texel_plane[mount.texels].cpu(), scene.atlas.texel_area(torch.float64)[mount.texels].cpu())
    return [k for k in range(scene.num_planes) if bool(down[k]) and float(area[k]) >= MIN_CEILING]


def spaced_places(scene, mount, plane: int, spacing: float) -> torch.Tensor | None:
    """``[N, 3]`` the middles of near-square cells of about ``spacing`` m over ``plane``'s bounding
    rectangle, those on the mount; None where none is."""
    extent = scene.planes.extent[plane].double().cpu()
    along, across = (max(1, round(float(e) / spacing)) for e in extent)
    places = grid_places(scene, plane, along, across)
    keep = on_mount(scene, mount, plane, places)
    return places[keep] if bool(keep.any()) else None


def _is_array(places, arrays) -> bool:
    """Whether ``places`` are those of one of ``arrays`` (``(along, across, places)``)."""
    return any(len(p) == len(places) and torch.allclose(p, places) for _, _, p in arrays)


def design(scene, grid, params, mount, transport=None, verify=None) -> Design | None:
    """The design of the fewest lights (``params.luminaire``, or the square of ``params.light_size``)
    meeting every requirement at the calculation ``grid``
    (:class:`torchlight.intent.calculation_grid.CalculationGrid`) with ``params.flux_range`` (None: any
    one flux), laid out on the ``mount``'s ceilings (:func:`candidate_layouts`); ``transport`` adds
    interreflected light; ``verify`` (lights -> bool) is the full model's word. None where the mount has
    no ceiling."""
    seconds = {}
    t = time.perf_counter()
    layouts = candidate_layouts(scene, mount, 2 * footprint_margin(params.light_size, params.luminaire))
    if not layouts:
        return None
    places = torch.cat([layout.places for layout in layouts])
    planes = torch.cat([layout.planes for layout in layouts])
    device = grid.position.device
    unit = standard_lights(scene, places.to(device), planes, 1.0, params.light_size, luminaire=params.luminaire)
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
    for layout in layouts:
        index = torch.arange(start, start + len(layout.places))
        start += len(layout.places)
        flux = meeting_flux(judge, columns[:, index], _start_flux(columns[:, index], judge, area, params), area, params)
        candidates.append((layout, index, flux))
    meeting = [c for c in candidates if c[2] is not None]
    seconds["arrays"] = time.perf_counter() - t

    def lights_of(index, flux):
        return standard_lights(scene, places[index].to(device), planes[index], flux.float().to(device),
                               params.light_size, luminaire=params.luminaire)

    t = time.perf_counter()
    # The layouts of the fewest lights, and a few more (one of them may do without more of its lights),
    # each thinned; the fewest lights after that, then the least flux.
    fewest = min((len(c[1]) for c in meeting), default=0)
    thinned = []
    for layout, index, flux in meeting:
        if len(index) <= fewest + THIN_SLACK:
            kept, kept_flux, removed = _thinned(judge, columns, index, flux, area, params)
            _, worst = judge.shortfall(columns[:, kept] @ kept_flux, area)
            thinned.append((len(kept), round(float(kept_flux.sum()), 3), removed, -round(worst, 3), layout.text, kept,
                            kept_flux))
    # Equal counts and flux: the regular layout (the fewest lights taken out), then the most uniform.
    thinned.sort(key=lambda c: c[:4])
    seconds["thinning"] = time.perf_counter() - t
    t = time.perf_counter()
    for _, _, removed, _, text, index, flux in thinned[:VERIFIED]:
        if removed:
            text += f", less {removed} light{'s' if removed > 1 else ''} it needs not"
        lights = lights_of(index, flux)
        if verify is None or verify(lights):
            seconds["verify"] = time.perf_counter() - t
            return Design(lights, text, True, len(layouts), len(meeting), 0, seconds)
    # None meets: the layout that comes closest at full output (the most requirements met, then the
    # smallest shortfall), said so.
    layout, index, _ = min(candidates, key=lambda c: _closeness(judge, columns[:, c[1]], area, params) + (len(c[1]),))
    flux = torch.full((len(index),), _high(params), dtype=torch.float64)
    seconds["verify"] = time.perf_counter() - t
    unmet = judge.count() - judge.count_met(columns[:, index] @ flux, area)
    return Design(lights_of(index, flux), layout.text, False, len(layouts), len(meeting), unmet, seconds)


def locate_design(scene, target, params, albedo, bounces: int, shared: dict | None = None):
    """``(result, simulation)``: the :func:`design` of the fewest lights meeting ``target``'s
    requirements at their calculation points, under ``params`` (its luminaire, ``flux_range``, mount),
    as a :class:`LocateResult` (no votes: ``stats["passes"]`` 0), and its light simulated with ``bounces``
    interreflected bounces at ``albedo`` (None with none: the design is in direct light). ``shared``: a
    dict the designs of one scene and albedo share their gather rays through (a catalogue's products)."""
    return finish_design(draft_design(scene, target, params, albedo, bounces, shared))


@dataclass
class Draft:
    """A :func:`design` for ``params`` with what it was judged by: the scene's ``problem`` (its fit
    points and mount) and the requirements' calculation points and their light (``light``). Made with
    the full model's check (``checked``) or without: a catalogue drafts every product's design by the
    design's own model alone and checks only the best one's (:meth:`confirmed`)."""

    problem: object
    light: "GridLight"
    design: Design
    params: object
    checked: bool
    seconds: float  # spent so far

    def confirmed(self) -> bool:
        """Whether the full model finds an unchecked draft's lights meet every requirement (its simulation
        kept for :func:`finish_design`); a draft that meets none by its own model is final as it is."""
        if self.checked or not self.design.meets:
            return True
        return self.timed("verify", self.light.verify, self.design.lights)

    def timed(self, stage: str, work, *args):
        """``work(*args)``, its seconds added to the draft's time and to ``stage``'s."""
        t = time.perf_counter()
        try:
            return work(*args)
        finally:
            spent = time.perf_counter() - t
            self.seconds += spent
            self.design.seconds[stage] = self.design.seconds.get(stage, 0.0) + spent


def draft_design(scene, target, params, albedo, bounces: int, shared: dict | None = None, check: bool = True) -> Draft:
    """The :class:`Draft` of :func:`locate_design` (its arguments), checked by the full model where
    ``check`` (else by the design's model alone: :meth:`Draft.confirmed` checks it later)."""
    t0 = time.perf_counter()
    problem = prepare(scene, target, density=params.density, seed=params.seed, mounts=params.mount_rules,
                      fit_points=params.fit_points)
    light = GridLight.of(scene, target, albedo, bounces, shared)
    if light is None:
        raise TorchlightError("the spec's requirements select no surface a calculation grid can be laid on")
    # Every luminaire's opening wholly on its ceiling: its centre half the opening from the edges (an array
    # too dense for its luminaires to fit side by side has its first row off this mount).
    mount = problem.mount.inset(scene, footprint_margin(params.light_size, params.luminaire))
    chosen = design(scene, light.grid, params, mount, light.transport, light.verify if check else None)
    if chosen is None:
        raise TorchlightError("the mount holds no ceiling: a design for requirements lays its luminaires out on the "
                              "ceilings the mount allows (see --mount)")
    chosen.seconds = dict(problem.timings, **chosen.seconds)
    return Draft(problem, light, chosen, params, check, time.perf_counter() - t0)


def finish_design(draft: Draft, lights: Lights | None = None, layout: str | None = None, stats: dict | None = None):
    """``(result, simulation)`` of a draft (:func:`locate_design`), or of ``lights`` grown from it (a
    mixed design, in words ``layout``, with more ``stats``), their light simulated by the full model (the
    simulation its check made where it has one)."""
    t0 = time.perf_counter()
    chosen, light, fit = draft.design, draft.light, draft.problem.fit
    lights = chosen.lights if lights is None else lights
    simulation = light.last  # the last one verified: the chosen design's, where it met them
    if simulation is None or not torch.equal(simulation.lights.position, lights.position) or \
            not torch.equal(simulation.lights.power, lights.power):
        simulation = light.at_grid(lights)[1]
    model = simulation.at(fit.position, fit.normal) if simulation is not None else _direct_at(
        draft.light.scene, lights, fit.position, fit.normal)
    timings = dict(chosen.seconds)
    timings["total"] = draft.seconds + time.perf_counter() - t0
    empty = torch.zeros(draft.light.scene.atlas.size)
    result_stats = {"vote_points": 0, "voting_points": 0, "fit_points": len(fit), "pairs": 0, "candidates": 0,
                    "rays": 0, "passes": 0, "layouts": chosen.layouts, "layouts_meeting": chosen.meeting,
                    "grid_points": len(light.grid), **(stats or {})}
    result = LocateResult(lights=lights, votes=empty, last_votes=empty, params=draft.params, timings=timings,
                          stats=result_stats, passes=[], forward_error=fit.intent.relative_error(model, fit.area),
                          vote_points=draft.problem.votes, fit_points=fit, mount=draft.problem.mount,
                          layout=chosen.layout if layout is None else layout,
                          poor=None if chosen.meets else "no layout of these luminaires meets every requirement: the "
                          "closest layout is handed back (see the compliance table)")
    return result, simulation


@dataclass
class GridLight:
    """The requirements' calculation points (a :class:`CalculationGrid`) and the light lights give them,
    by the full model: a radiosity simulation with ``bounces`` interreflected bounces at ``albedo``
    (direct light where 0); ``transport``, the linear operator for many candidate lights at once;
    ``last``, the simulation of the lights :meth:`verify` judged last."""

    scene: object
    grid: object
    judge: PointRequirements
    albedo: object
    bounces: int
    gather: object = None
    transport: Transport | None = None
    last: object = None

    @classmethod
    def of(cls, scene, target, albedo, bounces: int, shared: dict | None = None) -> "GridLight | None":
        """For ``target``'s requirements (None where they select no surface a grid can be laid on);
        ``shared``: a dict the runs of one scene and albedo share their gather rays through."""
        grid = calculation_grid(scene, target)
        if grid is None or len(grid) == 0:
            return None
        light = cls(scene, grid, grid_requirements(grid), albedo, bounces)
        if bounces > 0:
            shared = {} if shared is None else shared
            if "gather" not in shared:
                shared["gather"] = make_gather(scene, albedo)
                shared["transport"] = Transport.of(scene, shared["gather"])
            light.gather, light.transport = shared["gather"], shared["transport"]
        return light

    def at_grid(self, lights):
        """``(values [N], simulation or None)``: the lights' light at the points."""
        grid = self.grid
        if self.gather is None:
            return _direct_at(self.scene, lights, grid.position, grid.normal), None
        sim = simulate(self.scene, lights, bounces=self.bounces, albedo=self.albedo, gather=self.gather, progress=False)
        return sim.at(grid.position, grid.normal), sim

    def verify(self, lights) -> bool:
        """Whether the lights meet every requirement, by the full model (its simulation kept as ``last``)."""
        values, self.last = self.at_grid(lights)
        return self.judge.met(values, self.grid.area)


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


def _closeness(judge, block: torch.Tensor, area: torch.Tensor, params) -> tuple[int, float]:
    """How far a layout at full output is from meeting every requirement: ``(-requirements met, the
    larger of the flux factor its means need and the inverse of its worst uniformity ratio)``."""
    model = block @ _start_flux(block, judge, area, params)
    scale, worst = judge.shortfall(model, area)
    return -judge.count_met(model, area), max(scale, 1.0 / max(worst, 1e-9))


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


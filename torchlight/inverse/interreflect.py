"""Interreflections in the inverse loop (paper §6.1.1 and §7, docs/how-it-works.md, "Interreflections").

A measured or globally-simulated target carries interreflected light, which no standard light
explains: contours shrink and wrong planes win. So alternate inverse and forward passes: take an
estimate of the indirect light out of the target; locate lights on the rest; simulate them with
interreflections; take their simulated indirect part out of the target; locate again, until the
lights stop moving.

A painted intent, which no set of lights meets, is located once on the first estimate; each later pass
starts from the lights it found, refined on the direct part their own simulation leaves, with their
powers fitted to the total through every light's own light with interreflections (the gather's linear
operator, :class:`torchlight.forward.transport.Transport`, calibrated point by point on the last
simulation), while the forward error still falls.

The first estimate needs no lights: the target holds the total irradiance E, so the surfaces'
radiosity is B = ρ·E, and one gather of it gives the indirect light every surface receives (all
bounces; a target of N bounces takes a short series more, see
:func:`torchlight.forward.radiosity.indirect_of_irradiance`).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import torch

from torchlight.forward.radiosity import Simulation, check_albedo, indirect_of_irradiance, make_gather, simulate
from torchlight.forward.transport import Transport
from torchlight.intent.intent import Intent
from torchlight.intent.target import Target
from torchlight.inverse.complete import fit_columns
from torchlight.inverse.problem import Problem, prepare
from torchlight.inverse.params import LocateParams
from torchlight.inverse.refine import refine
from torchlight.inverse.run import LocateResult, locate_at_power, poor_fit
from torchlight.inverse.sampling import VotePoints
from torchlight.inverse.standard_power import choose_power

INDIRECT_NOISE = 0.15  # relative RMSE: a direct part's own noise (see locate_interreflected)
# The loop reads its simulations' indirect light from their map (10 cm texels; ``Simulation.at``'s rays=0),
# not from each point's own final gather: a target known at samples 20 cm apart cannot show the indirect
# light's dip within centimetres of a joint, and read at the points it would look like direct light the
# lights lack (on the office's Radiance target a fifth light, at a lower forward error than the true four).
AT_TEXELS = 0
# A painted intent's passes after the first start from the lights of the pass before (refined on the new
# direct part, their powers fitted to the total): a whole run on the new direct part found no better
# lights on the built-in specs (the gallery 26.88 % after two whole passes, 23.82 % after warm ones at the
# fit texels; dining 16.63 against 16.07 %) at the cost of a run each. They go on while each improves the
# forward error by this share of it: below, a pass moves lights by millimetres (the office: 31.13 ->
# 31.12 %) at the cost of a simulation.
WARM_GAIN = 0.005


class DirectPart(Target):
    """The target with a simulation's indirect light taken out: what direct light alone must give."""

    def __init__(self, target: Target, simulation: Simulation | None):
        self.target, self.simulation = target, simulation

    def intent_at(self, points, normals):
        return self.of_total(self.target.intent_at(points, normals), points, normals)

    def of_total(self, intent: Intent, points: torch.Tensor, normals: torch.Tensor) -> Intent:
        """The direct part of ``intent`` already looked up at ``points [N, 3]`` (unit ``normals [N, 3]``):
        its levels and bounds less the indirect light there (at least 0)."""
        if self.simulation is None:
            return intent
        indirect = self.simulation.indirect_at_surface(points, normals, rays=AT_TEXELS).to(intent.level)
        less = lambda x: (x - indirect).clamp_min(0)  # noqa: E731  (NaN stays NaN: not given)
        return replace(intent, level=less(intent.level), lower=less(intent.lower), upper=less(intent.upper))

    def points(self, points: VotePoints) -> VotePoints:
        """``points`` (carrying the full target) carrying the direct part instead."""
        return points.with_intent(self.of_total(points.intent, points.position, points.normal))

    def problem(self, problem: Problem) -> Problem:
        """``problem`` (its points carrying the full target) with the direct part instead."""
        return replace(problem, votes=self.points(problem.votes), fit=self.points(problem.fit))


@dataclass
class InterreflectedResult:
    """What :func:`locate_interreflected` found.

    Attributes:
        result: the kept pass's inner :class:`LocateResult` (its lights; a painted intent's warm pass
            keeps the first pass's votes, timings and stats, and its own direct-part error).
        simulation: the found lights simulated with interreflections.
        passes: per outer pass: lights found, their largest move since the last pass (m), the forward
            error with interreflections (relative RMSE at the fit points) before and after it, and its
            seconds.
        seconds: total time (the passes and what they share: the gather, the first estimate).
        power_choice: how the standard power was chosen (on the first pass) when none was given, else None.
    """

    result: LocateResult
    simulation: Simulation
    passes: list = field(default_factory=list)
    seconds: float = 0.0
    power_choice: dict | None = None

    @property
    def lights(self):
        return self.result.lights


def forward_error(simulation: Simulation, points: VotePoints) -> float:
    """The intent's relative error of ``simulation`` (with interreflections) at ``points`` (carrying the
    full target)."""
    model = simulation.at(points.position, points.normal, rays=AT_TEXELS)
    return points.intent.relative_error(model, points.area)


def locate_interreflected(scene, target: Target, power: float | None = None, *, params: LocateParams | None = None,
                          albedo=0.7, bounces: int = 8, outer_passes: int = 4, tolerance: float = 0.01,
                          estimate_rays: int = 1024, progress: bool | None = None, **options) -> InterreflectedResult:
    """Locates lights for a target that includes interreflected light.

    Args:
        scene, target, power, params: as for :func:`torchlight.inverse.locate.locate` (power None: chosen on
            the first pass, then kept).
        albedo: surface reflectance in [0, 1), uniform or ``[F]`` per face.
        bounces: the interreflected bounces the target holds (and the forward simulations compute).
        outer_passes: most inverse/forward alternations.
        tolerance: stop when no light moved more than this (m) and their number stayed the same; a pass
            that makes the forward error worse (a painted intent: that does not improve it by
            ``WARM_GAIN``) also stops it, and the best pass is returned.
        estimate_rays: gather rays per patch for the first, light-free estimate of the indirect light
            (its noise goes straight into the direct target, so more than a forward solve uses).
        **options: fields of :class:`torchlight.inverse.params.LocateParams`, replacing those of ``params``
            (``complete_exact_above`` None is ``INDIRECT_NOISE`` here).
    """
    albedo = check_albedo(albedo, len(scene.mesh.faces))
    t0 = time.perf_counter()
    params = replace(params if params is not None else LocateParams(), **options)
    if params.complete_exact_above is None:
        params = replace(params, complete_exact_above=INDIRECT_NOISE)
    power = params.power if power is None else power  # as in locate: the argument wins, then params'
    params = replace(params, power=None)  # (the sweep chooses with none; each run is given its power)
    # Every pass votes from the same points (same density and seed): look the full target up once.
    full = prepare(scene, target, density=params.density, seed=params.seed, mounts=params.mount_rules,
                   fit_points=params.fit_points)
    gather = make_gather(scene, albedo)  # every pass's forward solve shares its gather rays (simulate's own)
    # First estimate of the indirect light, from the target alone: its radiosity ρ·E, gathered.
    # The direct part is the target less an estimate of its indirect light, whose noise is several per
    # cent: a target made by known lights is met up to that (its true lights leave 6.5 % under Radiance).
    # A painted intent's first pass places its lights on it too (gathered with the solves' 256 rays per
    # patch instead, the gallery's answer was 32.6 % instead of 23.8 %, the corridor's 11.0 % for 8.3 %).
    simulation = indirect_of_irradiance(scene, target.at_texels(scene), albedo, bounces=bounces,
                                        rays_per_patch=estimate_rays, texels=gather.texels)
    # A painted intent's powers are fitted to the total through each light's own light with
    # interreflections, by the linear operator of the gather (Transport) at the fit points.
    total = None if full.exact else TotalColumns(scene, Transport.of(scene, gather), full.fit, params.samples_per_side,
                                                 bounces)
    # Lights that must stay where the first pass put them are not refined in a warm pass: a product's (the
    # completion does not polish them either: at their output the refinement draws two onto one place, the
    # office 32.1 -> 38.1 %), a regular array, lights on modules, a run asked not to refine. Theirs is one
    # pass that only fits their powers again on the calibrated operator, where their powers are free.
    movable = params.refine and params.flux_range is None and params.snap is None and params.layout != "array"
    dimmable = params.flux_range is None or float(params.flux_range[0]) < float(params.flux_range[1])
    previous, history, best, power_choice, inner = None, [], None, None, None
    for number in range(1, outer_passes + 1):
        started = time.perf_counter()
        if inner is not None and not full.exact:  # a warm pass: the last lights, refined on the new direct part
            if len(inner.lights) == 0 or not (movable or (dimmable and number == 2)):
                break
            total.calibrate(simulation)
            direct = DirectPart(target, simulation).problem(full)
            if movable:
                lights = refine(scene, direct.fit, inner.lights, inner.params, full.mount, rounds=1)
                error = direct.fit.intent.relative_error(
                    direct.fit.light_of(scene, lights, params.samples_per_side).sum(1), direct.fit.area)
                inner = replace(inner, lights=lights, forward_error=error)  # (on the direct part, as a run's)
        else:
            direct = DirectPart(target, simulation).problem(full)
            if power is None:
                choice = choose_power(scene, target, params, progress=progress, problem=direct)
                power, inner, power_choice = choice.power, choice.result, choice.as_dict()
            else:
                inner = locate_at_power(scene, target, replace(params, power=power), progress=progress, problem=direct)
        if not full.exact:
            inner = powers_with_interreflections(inner, full.fit, total)
        # Score against the full target, not its direct part (``before``: the last pass's ``after``).
        before = history[-1]["error_after"] if history else None
        simulation = simulate(scene, inner.lights, bounces=bounces, albedo=albedo, progress=False, gather=gather)
        after = forward_error(simulation, full.fit)
        moved = None
        if previous is not None and len(previous) == len(inner.lights) and len(previous):
            moved = float(torch.cdist(inner.lights.position, previous).min(1).values.max())
        history.append({"pass": number, "lights": len(inner.lights), "moved_m": moved, "error_before": before,
                        "error_after": after, "seconds": time.perf_counter() - started})
        previous = inner.lights.position
        if not full.exact:
            # A painted intent's warm passes go on while they improve clearly; the best is kept.
            improved = best is None or after < best[0] * (1 - WARM_GAIN)
            if best is None or after < best[0]:
                best = (after, inner, simulation)
            if not improved:
                break
        elif best is None or after < best[0]:
            best = (after, inner, simulation)
        elif after > best[0] * 1.05:
            break  # this pass made it worse: keep the best one
        if moved is not None and moved < tolerance:
            break
    error, inner, simulation = best
    if full.exact:
        # Judged on the full target, not its direct part, whose estimate is only good to INDIRECT_NOISE:
        # Radiance's office leaves its true lights at 6.4 % there, the refined ones at 3.6 %.
        inner = replace(inner, poor=poor_fit(error, True, explained=INDIRECT_NOISE))
    return InterreflectedResult(result=inner, simulation=simulation, passes=history, seconds=time.perf_counter() - t0,
                                power_choice=power_choice)


class TotalColumns:
    """Each light's own light per lm, direct and interreflected (``bounces`` of them), at fixed points: the
    points' direct light (their forward model, :meth:`VotePoints.light_of`) plus the patches' operator
    read at them (:meth:`Transport.indirect_columns`, the read made once), each point's interreflected
    light scaled to what the last full simulation gave there (:meth:`calibrate`)."""

    def __init__(self, scene, transport: Transport, points: VotePoints, samples_per_side: int, bounces: int):
        if bounces < 1:
            raise ValueError(f"TotalColumns: bounces = {bounces}; expected at least 1 (direct light needs no operator)")
        self.scene, self.transport, self.points, self.samples_per_side = scene, transport, points, samples_per_side
        # As many bounces as the simulations it is calibrated on (the same truncated series, so the model
        # and the simulation stay alike; a few sparse products even where the patches are too many to factor).
        self.bounces = bounces
        self.read = transport.reader(scene, points.position, points.normal)
        self.scale = torch.ones(len(points), dtype=torch.float64)  # [N] simulated over modelled interreflected light

    def __call__(self, lights) -> torch.Tensor:
        """``[N, L]`` irradiance at the points, W/m² per lm of each of ``lights``."""
        unit = replace(lights, power=torch.ones_like(lights.power))
        direct = self.points.light_of(self.scene, unit, self.samples_per_side)
        return direct + (self.scale[:, None] * self._indirect(unit)).to(direct)

    def calibrate(self, simulation: Simulation) -> None:
        """Each point's interreflected light scaled to ``simulation``'s there (its lights' full solve, which
        gathers again near joints, where a patch map read bilinearly is off by tens of per cent). The
        share varies from point to point, hardly from light to light (another mix of the office's lights:
        0.8 % RMSE calibrated, 4.3 % the operator alone)."""
        if len(simulation.lights) == 0:
            return
        modelled = self._indirect(simulation.lights).sum(1)  # (its columns at the lights' powers)
        simulated = simulation.indirect_at_surface(self.points.position, self.points.normal, rays=AT_TEXELS).double().cpu()
        # Where the simulation has none (a texel its gather does not reach) none; at most 4 times the
        # operator's, where that is all but none.
        ratio = simulated / modelled.clamp_min(1e-30)
        self.scale = torch.where(modelled > 1e-6 * float(modelled.max().clamp_min(1e-30)), ratio.clamp(0.0, 4.0),
                                 torch.ones_like(ratio))

    def _indirect(self, lights) -> torch.Tensor:
        """``[N, L]`` float64 the operator's interreflected light at the points of each of ``lights`` at its power."""
        points = self.points
        return self.transport.indirect_columns(self.scene, lights, points.position, points.normal, read=self.read,
                                               bounces=self.bounces)


def powers_with_interreflections(inner: LocateResult, fit: VotePoints, total: TotalColumns) -> LocateResult:
    """A painted intent: ``inner``'s lights, placed on the direct part, with their powers fitted to the
    full intent at ``fit`` through each light's own light with interreflections (``total``, at ``fit``'s
    points), and what each buys there.

    The direct part is the paint less an estimate of its indirect light, and that estimate is off by as
    much as the lights it came from: the first, from the paint alone, leaves unpainted walls and ceilings
    dark; the next ones follow the lights of the pass before. Fitted on the direct part, the powers carry
    that error, and the passes swing between too much light and too little (twice the paint, then a
    third of it). Fitted to the total, they land where the intent asks, and the next estimate with them.
    A target made by known lights needs none of this: its first estimate comes from its own total light.
    Lights whose going raises the total's error by less than the completion's least gain go.
    """
    if len(inner.lights) == 0:
        return inner
    columns = total(inner.lights)
    # Lights that the total does without go (a product at its full output in a small room: the direct part
    # asked for four, the finished room's light needs two), but not from a regular array.
    lights, gains, _ = fit_columns(fit, inner.lights, columns, inner.params, prune=inner.layout is None)
    completion = None if inner.completion is None else replace(inner.completion, gains=gains)
    return replace(inner, lights=lights, completion=completion)

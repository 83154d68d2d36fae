"""One locate run at a standard power: the voting passes (:mod:`torchlight.inverse.residual`), the joint
refinement with noise lights dropped, and :func:`finish` (the exchange, the completion, the snap to
modules, the error at the fit points); its parameters (:class:`LocateParams`) and result
(:class:`LocateResult`)."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import torch

from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.inverse.array import array_instead
from torchlight.inverse.complete import Completion, complete
from torchlight.inverse.exchange import EXCHANGE_ABOVE, Exchange, exchange
from torchlight.inverse.mounts import Mount, footprint_margin
from torchlight.inverse.params import EXACT_COMPLETE_ABOVE, LocateParams
from torchlight.inverse.problem import Problem, prepare
from torchlight.inverse.refine import refine, significance
from torchlight.inverse.residual import ResidualVoting
from torchlight.inverse.sampling import VotePoints
from torchlight.inverse.snap import snap_to_modules
from torchlight.progress import checkpoint

COMPLETE_ABOVE = 0.004  # relative error: below twice the forward model's accuracy there is nothing to complete
EXACT_POWER_COST = 0.01  # the price of light on a target made by known lights (see locate)
REDUNDANT_TRIALS = 3  # weak lights of an exact target tried without (each costs one refinement)
# A run is a poor answer where its error stays far above what is reachable: on a target made by known lights
# (which the forward model meets to about 0.2 %, a renderer's to 1 %) above this; on a painted intent this
# many points above what the completion's dense grid of the mount reaches, and half as much again.
EXACT_EXPLAINED = 0.02
PAINTED_MARGIN = 0.10


@dataclass
class LocateResult:
    """What a locate run found (:func:`torchlight.inverse.locate.locate`), and how.

    Attributes:
        lights: the lights (``votes``, ``plane`` and ``midair`` filled in).
        votes: ``[H, W]`` vote atlas of the first pass (what the paper shows).
        last_votes: ``[H, W]`` vote atlas of the last pass (on the residual).
        params: the parameters used.
        timings: seconds per stage (they add up to ``total``).
        stats: counts (vote points, pairs, candidates, rays, passes) and ``first_pass_seconds``: sampling
            plus the first vote distribution and its peaks, what the paper timed.
        passes: per pass, the peaks seen and the lights accepted.
        forward_error: the intent's painted-area relative RMSE of the found lights' simulation (bounds as
            hinges) at the fit points (for a target painted exactly everywhere: the relative RMSE).
        vote_points: the painted vote points (with the intent at each).
        fit_points: the painted texels the fit was judged on.
        mount: where lights could go.
        completion: what :func:`torchlight.inverse.complete.complete` added and pruned, and what each
            light buys (``gains``), or None when it did not run.
        exchange: what :func:`torchlight.inverse.exchange.exchange` changed (a target made by known
            lights that the refined lights missed), or None when it did not run.
        layout: the regular array the lights are (:mod:`torchlight.inverse.array`), or None.
        poor: why the answer cannot explain its target (its error far above what is reachable), or
            None: a run that returns a poor fit says so instead of passing it off as the answer.
        power_choice: how the standard power was chosen when none was given (see
            :func:`torchlight.inverse.standard_power.choose_power`), else None.
    """

    lights: Lights
    votes: torch.Tensor
    last_votes: torch.Tensor
    params: LocateParams
    timings: dict[str, float]
    stats: dict[str, float]
    passes: list[dict]
    forward_error: float
    vote_points: VotePoints = field(repr=False)
    fit_points: VotePoints | None = field(default=None, repr=False)
    mount: Mount | None = field(default=None, repr=False)
    completion: Completion | None = None
    exchange: Exchange | None = None
    power_choice: dict | None = None  # PowerChoice.as_dict(): standard_power is above this module
    poor: str | None = None
    layout: str | None = None


def locate_at_power(scene, target, params: LocateParams, *, progress: bool | None = None,
                    vote_points: VotePoints | None = None, problem: Problem | None = None) -> LocateResult:
    """One run of :func:`torchlight.inverse.locate.locate` at the standard power ``params.power`` (lm),
    with its arguments; a power sweep's runs are these (``finish=False``)."""
    if params.power is None:
        raise ValueError("locate_at_power needs params.power (locate or choose_power choose one)")
    if params.complete_exact_above is None:  # a direct-light target's (the interreflection loop sets its own)
        params = replace(params, complete_exact_above=EXACT_COMPLETE_ABOVE)
    params.validate()
    t0 = time.perf_counter()
    prepared_here = problem is None
    checkpoint("voting" if prepared_here else None)  # in a power sweep, the sweep reports its runs
    if prepared_here:
        problem = prepare(scene, target, density=params.density, seed=params.seed, mounts=params.mount_rules,
                          fit_points=params.fit_points, vote_points_=vote_points)
    if problem.exact and params.power_cost:
        # A target made by known lights is met by them: light priced at most 1 % (a painted intent's 3 % biases
        # the powers down while the passes still miss lights, and the standard power sweep with them).
        params = replace(params, power_cost=min(params.power_cost, EXACT_POWER_COST))
    # Sampling and the target lookup count where they were done (not again in a sweep's later runs).
    timings = dict(problem.timings) if prepared_here else {k: 0.0 for k in problem.timings}
    points = problem.votes
    if float(points.irradiance.max()) <= 0:
        raise TorchlightError("the target is dark everywhere (no vote point has E > 0): nothing to light")
    run = ResidualVoting(scene, points, params, problem.mount, progress, exact=problem.exact)
    everyone = torch.ones(len(points), dtype=torch.bool, device=scene.device)

    t = time.perf_counter()
    first_votes = run.vote(run.target, everyone)
    first = run.peaks(first_votes, threshold=0.0)
    first_pass = timings["sampling"] + time.perf_counter() - t  # the paper's figure: one vote distribution
    if len(first) == 0:
        raise TorchlightError("no vote cluster at all: no mounted light of this power gives the target (is the "
                              "power far too small, the target far too bright, or the mount too far away?)")
    threshold = params.threshold * float(first.strength[0]) if params.threshold < 1 else params.threshold
    if params.passes == 1:
        chosen = first.subset(first.strength >= threshold)
        chosen = chosen.subset(torch.arange(min(len(chosen), params.max_lights)))
        for k in range(len(chosen)):
            run.accept(chosen.position[k], chosen.plane[k], chosen.strength[k], run.simulate(chosen.position[k], chosen.plane[k]))
        run.fit_powers()
        history = [{"pass": 1, "peaks": len(chosen), "accepted": len(chosen)}]
        last_votes = first_votes
    else:
        t = time.perf_counter()
        voting_before = sum(run.stats.seconds.values()) + run.timings["extraction"]
        history = run.run(first, threshold)
        last_votes = first_votes if run.last_votes is None else run.last_votes
        # What the passes cost beyond voting and extraction (counted in their own stages): simulating
        # candidate lights, re-fitting, splitting.
        voting_after = sum(run.stats.seconds.values()) + run.timings["extraction"]
        timings["residual passes"] = time.perf_counter() - t - (voting_after - voting_before)
    timings["extraction"] = run.timings["extraction"]

    lights = run.set.lights(scene, params.power, params.light_size, params.luminaire)
    t = time.perf_counter()
    if params.refine and len(lights):
        lights = _refine_and_drop_noise(scene, problem.on(params.refine_on), lights, params, problem.mount,
                                        exact=problem.exact)
    timings["refinement"] = time.perf_counter() - t
    for name, seconds in run.stats.seconds.items():
        timings[name] = seconds
    stats = {"vote_points": len(points), "voting_points": int((points.irradiance > run.floor).sum()),
             "fit_points": len(problem.fit), "pairs": run.stats.pairs, "candidates": run.stats.candidates,
             "rays": run.stats.rays, "passes": len(history), "first_pass_seconds": first_pass}
    result = LocateResult(lights=lights, votes=first_votes, last_votes=last_votes, params=params, timings=timings,
                          stats=stats, passes=history, forward_error=float("nan"), vote_points=points,
                          fit_points=problem.fit, mount=problem.mount)
    if params.finish:
        finish(scene, problem, result, progress=progress)
    else:  # a run of a power sweep: scored where it was refined
        t = time.perf_counter()
        result.forward_error = _error(scene, problem.on(params.refine_on), lights, params)
        timings["evaluation"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    return result


def finish(scene, problem: Problem, result: LocateResult, params: LocateParams | None = None, *,
           progress: bool | None = None) -> LocateResult:
    """The stages after the voting passes and the refinement, on ``result`` in place (under ``params``,
    default its own): the completion of a painted intent (``complete``), lights on modules (``snap``),
    and the intent's error at the fit points."""
    params = params or result.params
    unrefined = result.params.refine_on != "fit" or not result.params.refine  # a sweep's run
    result.params = replace(params, refine_on="fit", finish=True)
    timings = result.timings
    lights = result.lights
    fit = problem.fit
    # The completion fits every light's power (not in the paper's same-power mode) and refines at its
    # end; a painted intent goes straight to it, a target made by known lights is refined first (and
    # then is usually met: nothing to complete).
    completes = params.complete and params.passes > 1 and params.refine and params.fit_power and params.layout != "array"
    if unrefined and params.refine and len(lights) and (problem.exact or not completes):
        t = time.perf_counter()
        lights = _refine_and_drop_noise(scene, fit, lights, params, problem.mount, exact=problem.exact)
        timings["refinement"] = timings.get("refinement", 0.0) + time.perf_counter() - t
    if params.flux_range is not None and len(lights):  # a product: every light within its output
        lights = within_flux_range(lights, params.flux_range)
    t = time.perf_counter()
    error = _error(scene, fit, lights, params)
    timings["evaluation"] = timings.get("evaluation", 0.0) + time.perf_counter() - t
    if problem.exact and params.refine and params.passes > 1 and len(lights) and error > EXCHANGE_ABOVE \
            and params.layout != "array":
        # Refined lights that miss a target made by lights sit in a local minimum (lights between the true
        # ones, a pendant at its stack's other end): another set, one light different, may not.
        t = time.perf_counter()
        lights, result.exchange = exchange(
            scene, fit, lights, params, problem.mount,
            polish=lambda trial: _refine_and_drop_noise(scene, fit, trial, params, problem.mount, exact=True),
            error_of=lambda points, trial: _error(scene, points, trial, params))
        error = result.exchange.error_after
        timings["exchange"] = time.perf_counter() - t
    # A painted intent whose error stays above what the forward model explains goes on; so does a target
    # made by known lights whose lights explain it poorly (not one met up to its own noise).
    if completes and error > (params.complete_exact_above if problem.exact else COMPLETE_ABOVE):
        t = time.perf_counter()
        lights, result.completion = complete(scene, problem.votes, problem.fit, lights, params, problem.mount,
                                             progress=progress)
        for key in ("pairs", "candidates", "rays"):
            result.stats[key] += getattr(result.completion.stats, key)
        timings["completion"] = time.perf_counter() - t
        error = result.completion.error_after  # judged by the completion at the fit points, as _error would
    if params.layout == "array" or (params.flux_range is not None and not problem.exact):
        t = time.perf_counter()
        array = array_instead(scene, problem, lights, error, params)
        if array is not None:
            lights, error, result.layout, result.completion = array.lights, array.error, array.describe(), None
        timings["array"] = time.perf_counter() - t
    if params.snap is not None and len(lights):
        t = time.perf_counter()
        lights = snap_to_modules(scene, problem.fit, lights, params.snap, problem.mount, params.samples_per_side,
                                 params.flux_range)
        timings["snap"] = time.perf_counter() - t
    if params.snap is not None:
        t = time.perf_counter()
        error = _error(scene, fit, lights, params)
        timings["evaluation"] += time.perf_counter() - t
    if params.flux_range is not None and len(lights):
        lights = within_flux_range(lights, params.flux_range)  # (the fits hold them there: float rounding)
    margin = footprint_margin(params.light_size, params.luminaire)
    if params.luminaire is not None and margin > 0 and len(lights):
        # A luminaire's opening on its surface, wholly: the completion's places and the votes' peaks may lie
        # at the mount's edge (a 0.6 m panel 0.1 m from a wall would stand in it), moved in by the difference.
        moved = problem.mount.keep_on(scene, lights.position, lights.plane, margin=margin)
        if not torch.equal(moved, lights.position):
            lights = replace(lights, position=moved)
            error = _error(scene, fit, lights, params)
    result.lights, result.forward_error = lights, error
    result.poor = poor_fit(error, problem.exact, result.completion)
    return result


def within_flux_range(lights: Lights, flux_range: tuple[float, float]) -> Lights:
    """``lights`` with every power clamped to ``flux_range`` (lm): a product's lights at its output."""
    low, high = flux_range
    return replace(lights, power=lights.power.clamp(float(low), float(high)))


def poor_fit(error: float, exact: bool, completion=None, explained: float = EXACT_EXPLAINED) -> str | None:
    """Why a run's ``error`` (relative RMSE at the fit points) cannot be its target's answer, or None: on
    a target made by known lights (``exact``) any error above ``explained`` (what the lights that made it
    leave at most: :data:`EXACT_EXPLAINED`; more where the target's own estimate is noisier, the direct
    part of an interreflected one); on a painted intent an error far above the completion's dense grid
    (``completion.reachable``, where it was computed)."""
    if exact and error > explained:
        return (f"the lights found explain this target to {100 * error:.1f} % only, where the lights that made such a "
                f"target meet it to {100 * explained:.0f} % or better: lights are missing or misplaced (another --seed, "
                "--power or --density may find them)")
    reachable = getattr(completion, "reachable", float("nan"))
    if not exact and math.isfinite(reachable) and error > max(reachable + PAINTED_MARGIN, 1.5 * reachable):
        return (f"the painted error stays at {100 * error:.1f} %, far above the {100 * reachable:.1f} % that a dense "
                "grid of lights on the mount reaches: more lights or another mount would do better")
    return None


def _error(scene, fit, lights: Lights, params) -> float:
    """The intent's relative error of ``lights`` at the fit points."""
    model = fit.light_of(scene, lights, params.samples_per_side).sum(1) if len(lights) \
        else torch.zeros(len(fit), device=fit.position.device)
    return fit.intent.relative_error(model, fit.area)


def _refine_and_drop_noise(scene, points: VotePoints, lights: Lights, params: LocateParams, mount: Mount,
                           exact: bool = False) -> Lights:
    """The joint refinement on ``points``, then lights that only fit noise dropped, least significant
    first (:func:`torchlight.inverse.refine.significance`); for a target made by known lights (``exact``)
    also weak lights that only share a true light's light (:func:`_drop_redundant`)."""
    lights = refine(scene, points, lights, params, mount)
    while len(lights) > 1:  # does every light stand above the target's noise?
        ratio, share = significance(scene, points, lights, params.samples_per_side)
        # Under a poor fit every light looks unimportant next to the error: only small ones can go.
        weak = (ratio < params.min_significance) & (share < params.noise_share)
        if not bool(weak.any()):
            break
        worst = int(torch.where(weak, ratio, torch.full_like(ratio, float("inf"))).argmin())
        lights = refine(scene, points, lights.subset(torch.arange(len(lights)) != worst), params, mount)
    if exact:
        lights = _drop_redundant(scene, points, lights, params, mount)
    return lights


def _drop_redundant(scene, points: VotePoints, lights: Lights, params: LocateParams, mount: Mount) -> Lights:
    """A target made by known lights: a weak light (under half the standard power) that only splits a
    true light's share with it (two lights where the passes met one at the wrong height or place) goes if,
    without it, the others refined explain the target as well (within 5 % of the error, or 0.2 points).
    The weakest first, at most ``REDUNDANT_TRIALS`` tries."""
    error = _error(scene, points, lights, params)
    tried: list[torch.Tensor] = []
    for _ in range(REDUNDANT_TRIALS):
        weak = [int(k) for k in torch.argsort(lights.power) if float(lights.power[k]) < 0.5 * params.power
                and not any(bool(torch.equal(lights.position[k], q)) for q in tried)]
        if not weak or len(lights) < 2:
            break
        k = weak[0]
        tried.append(lights.position[k].clone())
        trial = refine(scene, points, lights.subset(torch.arange(len(lights)) != k), params, mount)
        trial_error = _error(scene, points, trial, params)
        if trial_error <= max(1.05 * error, error + 0.002):
            lights, error = trial, min(error, trial_error)
    return lights

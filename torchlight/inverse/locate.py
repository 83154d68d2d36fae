"""The inverse pipeline: where must standard lights go so the scene receives what was painted?

This module only orchestrates; each stage has its own module.

1. Points: Poisson-disc vote points and the texels the fit is judged on, each carrying the intent
   (:mod:`torchlight.inverse.sampling`); unpainted ones are dropped: they neither vote nor count.
2. Every painted vote point votes for the mount texels (:mod:`torchlight.inverse.mounts`) on its
   iso-irradiance contour (:mod:`torchlight.inverse.voting`); peaks of the vote atlas are lights
   (:mod:`torchlight.inverse.extract`).
3. Residual voting (:mod:`torchlight.inverse.residual`): the strongest consistent peak is accepted, its
   light subtracted, votes cast again on what is left; lights of different power, overlapping lights.
4. Joint refinement through the forward model on the intent, and noise lights dropped
   (:mod:`torchlight.inverse.refine`).
5. On a target made by known lights that the refined lights still miss: one light at a time added or
   moved to a dense grid's best place, kept where the error falls clearly (:mod:`torchlight.inverse.exchange`).
6. On a painted intent that the passes leave far from met: lights proposed by votes on the shortfall
   and kept where they clearly lower the error, then every light pruned that buys too little
   (:mod:`torchlight.inverse.complete`).

``passes=1`` is the paper's single pass: every peak above the threshold is a light.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import torch

from torchlight.errors import TorchlightError
from torchlight.forward.lights import DEFAULT_SIZE, Lights
from torchlight.intent.targets import SampleTarget
from torchlight.inverse.complete import complete
from torchlight.inverse.exchange import EXCHANGE_ABOVE, exchange
from torchlight.inverse.lightset import standard_lights
from torchlight.inverse.mounts import Mount, make_mount
from torchlight.inverse.refine import merge_close_lights, refine, refine_positions, significance  # noqa: F401 (API of 0.1)
from torchlight.inverse.residual import ResidualVoting
from torchlight.inverse.sampling import VotePoints, sample_fit_points, texel_points, vote_points
from torchlight.inverse.snap import snap_to_modules
from torchlight.progress import checkpoint

CONTOUR_MODES = ("exact", "ellipse", "ellipse-fit")  # the vote op's drawing modes (ops.CONTOURS less "cull")
COMPLETE_ABOVE = 0.004  # relative error: below twice the forward model's accuracy there is nothing to complete
# A target made by known lights (levels everywhere) that its lights miss by less than this is met up to its
# own noise (a renderer's, an interpolation's): lights added to fit noise would be false positives. A light
# the passes missed leaves 10-15 % (a 50 W wall light beside 200 W ones); the default of
# LocateParams.complete_exact_above.
EXACT_COMPLETE_ABOVE = 0.10
EXACT_POWER_COST = 0.01  # the price of light on a target made by known lights (see locate)
REDUNDANT_TRIALS = 3  # weak lights of an exact target tried without (each costs one refinement)
# A run is a poor answer where its error stays far above what is reachable: on a target made by known lights
# (which the forward model meets to about 0.2 %, a renderer's to 1 %) above this; on a painted intent this
# many points above what the completion's dense grid of the mount reaches, and half as much again.
EXACT_EXPLAINED = 0.02
PAINTED_MARGIN = 0.10


@dataclass
class LocateParams:
    """Parameters of :func:`locate` (all have defaults but ``power``).

    Attributes:
        power: standard light power Φ, W.
        density: vote points per m² (paper: 20).
        threshold: peak threshold; below 1 a fraction of the first pass's strongest peak, else votes.
        passes: most voting passes (1 = the paper's single pass).
        contour: ``"exact"`` (iso-line sign change per texel), ``"ellipse"`` (the paper's deformed ellipse
            from the vote table) or ``"ellipse-fit"`` (the ellipse fitted per vote, the paper's §3.3).
        seed: seed of the vote points.
        light_size: edge of the lights' squares in the forward model, m.
        merge_radius: peaks closer than this are one light, m.
        min_separation: lights accepted in the same pass stand at least this far apart, m.
        refine: run the joint least-squares refinement.
        unlit_floor: points with target at most this fraction of the maximum cast no votes.
        residual_floor: a point votes on the residual only where it exceeds this fraction of its target.
        over_tolerance: a light over-explains a point where it gives more than residual + this fraction
            of the target (+1 % of the maximum target).
        over_fraction: a peak is rejected when it over-explains more than this fraction of the points it
            lights (those getting over 5 % of its maximum).
        split_above: a light whose neighbourhood keeps more than this much unexplained target (relative
            to its own light there) is tested as two close lights (the paper's Fig. 7).
        refit_radius: a light re-fitted on its local votes moves to the nearest local peak within this, m.
        max_rejections: a pass stops judging peaks after this many inconsistent ones in a row.
        max_lights: stop after this many lights.
        samples_per_side: quadrature nodes per light edge in the forward model.
        fit_power: fit every light's own power (lights of different power); off, all have ``power``.
        drop_power: with ``fit_power``, a light whose power fits below this fraction of ``power`` is dropped.
        min_significance: after refinement a light is dropped when, around it, the fit's RMS error without
            it is less than this many times the error with it (:func:`significance`): what it adds is not
            clearly above the target's noise (a light adding c to a target of noise σ scores about
            sqrt(1 + (c/σ)²), so 3 keeps lights that add more than about 3σ) and it gives less than
            ``noise_share`` of the target there.
        mounts: mount rules (:mod:`torchlight.inverse.mounts`; None: ceilings, walls from 1.8 m and the
            mid-air planes), or a :class:`Mount` made already (the studio's planes as its page chose them).
        complete: go on where the voting passes leave the intent's error above what the forward model
            explains: add lights proposed by votes on the shortfall, prune those that buy too little
            (:mod:`torchlight.inverse.complete`; with ``fit_power`` only).
        min_gain: a light is added (kept) only if it lowers the intent's relative error (RMSE) by at least
            this much, absolute: 0.0025 is a quarter of a percentage point, just above the forward model's
            own accuracy (0.2 %).
        fit_points: most painted texels the fit is judged on (a coarser lattice of them beyond).
        complete_exact_above: a target made by known lights is completed only while its lights miss it
            by more than this (relative RMSE): below, what is left is the target's own noise.
        snap: put the lights on a ceiling module of this many metres (centres of its cells), or None.
        power_cost: the price of light: emitting the flux the painted surfaces ask for costs this much of
            the squared relative error (:func:`torchlight.inverse.powers.power_cost`), so of setups that
            meet the intent alike the one wasting least light wins (at most 0.01 on a target made by known lights).
        refine_on: ``"fit"`` (the painted texels) or ``"vote"``: the points the refinement and the
            error go by (a power sweep's runs refine on the vote points, the chosen one again on the fit
            texels).
        finish: run :func:`finish` (completion, snap, the error at the fit texels); a sweep's runs do not.
        luminaire: the standard light is this manufacturer's luminaire
            (:class:`torchlight.forward.luminaire.Luminaire`, ``power`` its flux), aimed along the normal of
            the plane it is on with its C = 0 along the plane's ``u``; None: a Lambertian square of
            ``light_size``. Exact contours only.
    """

    power: float
    density: float = 20.0
    threshold: float = 0.1
    passes: int = 12
    contour: str = "exact"
    seed: int = 0
    light_size: float = DEFAULT_SIZE
    merge_radius: float = 0.3
    min_separation: float = 1.5
    refine: bool = True
    unlit_floor: float = 1e-3
    residual_floor: float = 0.05
    over_tolerance: float = 0.1
    over_fraction: float = 0.1
    split_above: float = 0.3
    refit_radius: float = 1.0
    max_rejections: int = 40
    max_lights: int = 64
    samples_per_side: int = 3
    fit_power: bool = True
    drop_power: float = 0.1
    min_significance: float = 3.0
    noise_share: float = 0.2
    mounts: tuple | Mount | None = None
    complete: bool = True
    min_gain: float = 0.002
    fit_points: int = 8192
    complete_exact_above: float = EXACT_COMPLETE_ABOVE
    snap: float | None = None
    power_cost: float = 0.03
    refine_on: str = "fit"
    finish: bool = True
    luminaire: object | None = None

    def validate(self) -> None:
        if not (isinstance(self.power, (int, float)) and math.isfinite(self.power) and self.power > 0):
            raise TorchlightError(f"power must be a positive number of watts, got {self.power!r}")
        if not (math.isfinite(self.density) and self.density > 0):
            raise TorchlightError(f"density must be positive (vote points per m²), got {self.density!r}")
        if not (math.isfinite(self.threshold) and self.threshold > 0):
            raise TorchlightError(f"threshold must be positive (a fraction < 1 or a vote count), got {self.threshold!r}")
        if not (isinstance(self.passes, int) and self.passes >= 1):
            raise TorchlightError(f"passes must be a positive integer, got {self.passes!r}")
        if self.contour not in CONTOUR_MODES:
            raise TorchlightError(f"contour {self.contour!r} is not available; choose one of {', '.join(CONTOUR_MODES)}")
        if not (math.isfinite(self.light_size) and self.light_size >= 0):
            raise TorchlightError(f"light size must be >= 0 m, got {self.light_size!r}")
        if not (isinstance(self.max_lights, int) and self.max_lights >= 1):
            raise TorchlightError(f"max lights must be a positive integer, got {self.max_lights!r}")
        if not (math.isfinite(self.min_gain) and 0 <= self.min_gain < 1):
            raise TorchlightError(f"min_gain must be in [0, 1) (relative RMSE), got {self.min_gain!r}")
        if self.refine_on not in ("fit", "votes"):
            raise TorchlightError(f"refine_on must be 'fit' or 'votes', got {self.refine_on!r}")
        if self.luminaire is not None and self.contour != "exact":
            raise TorchlightError(f"contour {self.contour!r} is the Lambertian light's ellipse; a luminaire votes with "
                                  "exact contours (contour='exact')")
        if self.snap is not None and not (math.isfinite(self.snap) and self.snap > 0):
            raise TorchlightError(f"snap must be a positive module size in metres, got {self.snap!r}")


@dataclass
class LocateResult:
    """What :func:`locate` found, and how.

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
        poor: why the answer cannot explain its target (its error far above what is reachable), or
            None: a run that returns a poor fit says so instead of passing it off as the answer.
        power_choice: how the standard power was chosen when none was given (see
            :func:`torchlight.inverse.standard_power.choose_power`), else None.
    """

    lights: Lights
    votes: torch.Tensor
    last_votes: torch.Tensor
    params: LocateParams
    timings: dict
    stats: dict
    passes: list
    forward_error: float
    vote_points: VotePoints = field(repr=False)
    fit_points: VotePoints | None = field(default=None, repr=False)
    mount: Mount | None = field(default=None, repr=False)
    completion: object | None = None
    exchange: object | None = None
    power_choice: dict | None = None
    poor: str | None = None




@dataclass
class Problem:
    """What one locate run works on: the painted points and the mount (shared by the runs of a power
    sweep and of the interreflection loop).

    Attributes:
        votes: painted vote points; fit: painted texels the fit is judged on; mount: the :class:`Mount`.
        exact: every vote point painted with a level and nothing else (a target made by known lights,
            which a setup can meet to the forward model's accuracy), not a painted intent.
        timings: seconds of sampling and the target lookup.
    """

    votes: VotePoints
    fit: VotePoints
    mount: Mount
    exact: bool = True
    timings: dict = field(default_factory=dict)

    def on(self, which: str) -> VotePoints:
        """The points ``"votes"`` or ``"fit"``."""
        return self.votes if which == "votes" else self.fit


def prepare(scene, target, *, density: float = 20.0, seed: int = 0, mounts=None, fit_points: int = 16384,
            vote_points_: VotePoints | None = None) -> Problem:
    """The painted vote points, the painted fit texels and the mount of a run.

    Raises:
        TorchlightError: nothing is painted, or the mount holds no surface.
    """
    checkpoint("sampling")
    timings = {}
    points = vote_points_ if vote_points_ is not None else vote_points(scene, target, density=density, seed=seed,
                                                                     timings=timings)
    timings.setdefault("sampling", 0.0)
    timings.setdefault("target lookup", 0.0)
    t = time.perf_counter()
    fit = fit_points_of(scene, target, fit_points)
    timings["target lookup"] += time.perf_counter() - t
    votes = points.painted()
    if len(votes) == 0 or len(fit) == 0:
        raise TorchlightError("the target paints nothing: every point is unpainted (give levels or bounds somewhere)")
    t = time.perf_counter()
    mount = mounts if isinstance(mounts, Mount) else make_mount(scene, mounts)
    timings["mount"] = time.perf_counter() - t
    return Problem(votes=votes, fit=fit, mount=mount, exact=points.intent.is_exact, timings=timings)


def fit_points_of(scene, target, max_points: int) -> VotePoints:
    """The painted points a run's fit is judged on: a samples target's own samples (a calculation grid is
    judged where it was computed), else the painted texels."""
    if isinstance(target, SampleTarget):
        return sample_fit_points(scene, target, max_points=max_points)
    return texel_points(scene, target, max_points=max_points, painted_only=True)


def locate(scene, target, power: float | None = None, *, progress: bool | None = None,
           vote_points: VotePoints | None = None, problem: Problem | None = None, **options) -> LocateResult:
    """Finds standard lights that give ``scene`` the ``target`` (an intent: levels, bounds, unpainted).

    Args:
        scene: a :class:`torchlight.Scene` (add mid-air planes first for pendant lights).
        target: a :class:`torchlight.Target`.
        power: the standard light's power Φ (W); None chooses it
            (:func:`torchlight.inverse.standard_power.choose_power`, reported in ``power_choice``).
        progress: tqdm bars (default: on long work).
        vote_points: the vote points of an earlier run on the same scene and target (same density and
            seed), to skip sampling and the target lookup.
        problem: a :func:`prepare` d problem to reuse (vote and fit points, mount).
        **options: fields of :class:`LocateParams` (``density``, ``threshold``, ``passes``, ``seed``,
            ``mounts``, ``max_lights``, ``snap``, ...).

    Returns:
        a :class:`LocateResult`.
    """
    if power is None:
        from torchlight.inverse.standard_power import choose_power

        return choose_power(scene, target, progress=progress, vote_points=vote_points, problem=problem, **options).result
    params = LocateParams(power=power, **options)
    params.validate()
    t0 = time.perf_counter()
    prepared_here = problem is None
    checkpoint("voting" if prepared_here else None)  # in a power sweep, the sweep reports its runs
    if prepared_here:
        problem = prepare(scene, target, density=params.density, seed=params.seed, mounts=params.mounts,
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
    completes = params.complete and params.passes > 1 and params.refine and params.fit_power
    if unrefined and params.refine and len(lights) and (problem.exact or not completes):
        t = time.perf_counter()
        lights = _refine_and_drop_noise(scene, fit, lights, params, problem.mount, exact=problem.exact)
        timings["refinement"] = timings.get("refinement", 0.0) + time.perf_counter() - t
    t = time.perf_counter()
    error = _error(scene, fit, lights, params)
    timings["evaluation"] = timings.get("evaluation", 0.0) + time.perf_counter() - t
    if problem.exact and params.refine and params.passes > 1 and len(lights) and error > EXCHANGE_ABOVE:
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
    if params.snap is not None and len(lights):
        t = time.perf_counter()
        lights = snap_to_modules(scene, problem.fit, lights, params.snap, problem.mount, params.samples_per_side)
        timings["snap"] = time.perf_counter() - t
    if params.snap is not None:
        t = time.perf_counter()
        error = _error(scene, fit, lights, params)
        timings["evaluation"] += time.perf_counter() - t
    elif result.completion is not None:  # judged by the completion at the fit points, as _error would
        error = result.completion.error_after
    result.lights, result.forward_error = lights, error
    result.poor = poor_fit(error, problem.exact, result.completion)
    return result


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


def sample_vote_points(scene, target, density: float, seed: int, timings: dict | None = None) -> VotePoints:
    """Poisson-disc vote points (``density`` per m²) carrying the intent (all of them, unpainted ones
    too); stage seconds into ``timings``. See :func:`torchlight.inverse.sampling.vote_points`."""
    return vote_points(scene, target, density=density, seed=seed, timings=timings)

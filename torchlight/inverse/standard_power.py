"""Choosing the standard power when the user gives none (the paper tuned it by hand, §6).

Every watt a light emits lands on some surface of a closed room, so the flux the target's surfaces
receive, P = Σ E·A, is the lights' total power (less in an open scene). One light of power P is the
largest standard power that makes sense; the sweep locates lights at P, P/2, P/4, ... and scores each
by its forward error: a power too large merges neighbouring lights and leaves light unexplained (large
error); once the error stops falling, smaller powers only add passes (each light is then found as
several dim ones, merged again). Lights fit their own powers
(:mod:`torchlight.inverse.powers`), so every power near the right one gives the right lights, and by
scale invariance (a light at power P that fits at s·P votes as a standard light of s·P) their powers
say where the standard power is: after a run whose lights explain the target roughly (under 15 %
error) the sweep tries their median fitted power before its next step, and a run whose lights meet
the target to the forward model's accuracy ends it. The chosen standard power is the median fitted power of the
best run; its lights are the answer where they meet the target to that accuracy, else it is located
once more at the median. Where the best run's lights fit its own power and two stand close, the power
between it and the next larger run is tried first (a light of the right power can be found as two
dim ones a factor below it).

The first power: a target made by known lights starts at P, at least one light's power (the power one
light on the mount needs to give 90 % of the lit points their level from their best spot,
``one_light_power``); in a building of many rooms, where P is more than 4 times that (the run at P
finds no light at all, the next ones merge many into each), at twice it. On a painted intent the error
is the intent's (painted area only, bounds as hinges) and the anchor the flux the painted area asks for,
clamped to between one light's power (a painted level may ask one light for more than the painted area
receives in all, most of its light landing on unpainted surfaces) and 1.25 times it (stronger lights
only over-explain the points they reach). The sweep's runs are refined on the painted texels the fit
is judged on; the chosen one is completed (:func:`torchlight.inverse.run.finish`).
"""
from __future__ import annotations

import math
import time

import torch
from dataclasses import dataclass, replace

from torchlight import ops
from torchlight.errors import TorchlightError
from torchlight.inverse.problem import Problem, prepare
from torchlight.inverse.params import LocateParams
from torchlight.inverse.run import LocateResult, finish, locate_at_power
from torchlight.inverse.sampling import VotePoints
from torchlight.progress import checkpoint


MIN_CAP = 8  # the fewest lights a sweep's run may place
EXPLAINED = 0.15  # forward error below which the best run's lights say what the standard power is
ONE_LIGHT_QUANTILE = 0.9  # one light's power gives this share of the lit points from their best mount spot
PAINTED_START_MARGIN = 1.25  # a painted intent's sweep starts at most this many times one light's power
MANY_LIGHTS_ABOVE = 4.0  # a target made by known lights with this many times one light's power is many lights'
MANY_LIGHTS_START = 2.0  # ... and its sweep starts at this many times one light's power


@dataclass
class PowerChoice:
    """How :func:`choose_power` chose.

    Attributes:
        power: the chosen standard power, lm.
        received: flux the target's surfaces receive, lm (the flux anchor).
        one_light_power: the power one light on the mount needs to give 90 % of the lit points their
            level, lm.
        start: the sweep's first power: the anchor, at least ``one_light_power`` (a painted intent: at
            most 1.25 times it; a target made by known lights of over 4 times it: twice it), lm.
        sweep: per run: ``power`` (lm), ``lights``, ``forward_error`` (relative RMSE), ``seconds``, and
            ``powers``: its lights' fitted powers (lm).
        result: the :class:`LocateResult` at the chosen power (the best run's lights, finished under it,
            where they met the target to the forward model's accuracy).
    """

    power: float
    received: float
    sweep: list
    result: LocateResult
    one_light_power: float = float("nan")
    start: float = float("nan")

    def as_dict(self) -> dict:
        return {"power": self.power, "received_flux": self.received, "one_light_power": self.one_light_power, "start": self.start,
                "sweep": self.sweep}


def choose_power(scene, target, params: LocateParams | None = None, *, progress: bool | None = None,
                 vote_points: VotePoints | None = None, problem: Problem | None = None, factor: float = 2.0,
                 improvement: float = 0.8, settle: float = 0.2, tie: float = 1.25, noise: float = 0.002,
                 painted_patience: int = 1) -> PowerChoice:
    """Locates lights at decreasing standard powers and keeps the best (see the module docstring). The
    runs of the sweep stop after the refinement; the completion of a painted intent and the snap to
    modules (:func:`torchlight.inverse.run.finish`) run once, on the best.

    Args:
        scene, target, vote_points, problem: as for :func:`torchlight.inverse.locate.locate`.
        params: the run's :class:`torchlight.inverse.params.LocateParams` (default: the defaults), its
            ``power`` None: that is what is chosen.
        factor: each run's power is the last one's over this.
        improvement: a run improves when its forward error is below this times the best before it, less
            ``noise``.
        settle: one run that does not improve ends the sweep once the best error is below this times the
            first run's (or twice ``noise``); otherwise two in a row do (a painted intent: ``painted_patience``).
        painted_patience: how many runs in a row that do not improve end the sweep of a painted intent.
        tie: runs within this factor (+ ``noise``) of the best forward error count as equally good; of
            those the largest power wins (fewest lights, fastest), or the lights' median power.
        noise: forward error differences below this (relative RMSE) are noise: the forward model's own
            accuracy.
    """
    defaults = params if params is not None else LocateParams()
    if defaults.power is not None:
        raise TorchlightError("choose_power chooses the power: do not pass one")
    defaults.validate()
    t0 = time.perf_counter()
    prepared_here = problem is None
    if problem is None:
        problem = prepare(scene, target, density=defaults.density, seed=defaults.seed, mounts=defaults.mount_rules,
                          fit_points=defaults.fit_points, vote_points_=vote_points)
    points = problem.votes
    # The flux the painted surfaces ask for: in a closed room, the lights' total (docs/how-it-works.md, "Unknown standard power").
    received = float((points.irradiance.clamp_min(0) * points.area).sum())
    if not received > 0:
        raise TorchlightError("the target is dark everywhere (no vote point has E > 0): nothing to light")
    # The power one light on the mount needs to give a point its level from its best spot: most lit points
    # must be within reach (a painted level can ask one light for more than the painted area receives in
    # all, most of its flux landing elsewhere), and a power far above that only over-explains them.
    lit = points.irradiance > 0
    one_light = float(torch.quantile(power_needed(scene, points.subset(lit), problem.mount, luminaire=defaults.luminaire),
                                     ONE_LIGHT_QUANTILE))
    # A target made by known lights in a closed room received their total power, a painted intent's flux
    # says little: only there is the start capped by one light's power.
    start = max(received, one_light) if problem.exact else min(max(received, one_light), PAINTED_START_MARGIN * one_light)
    if problem.exact and received > MANY_LIGHTS_ABOVE * one_light:
        # One light of all the flux is far from what the points ask of one light (in a building of many
        # rooms that run finds no light at all, and the next ones merge many lights into each): the sweep
        # starts a little above what one light needs for most points.
        start = MANY_LIGHTS_START * one_light
    runs = []
    # A target made by known lights scores near the noise only once refined; a painted intent that no
    # setup meets is refined once, at the chosen power (finish): its runs need not be.
    sweep_params = replace(defaults, finish=False, refine_on="fit", refine=defaults.refine and problem.exact)

    def run(power: float) -> LocateResult | None:
        checkpoint("power sweep", len(runs))
        t = time.perf_counter()
        found = [r["lights"] for r in runs if r["result"] is not None]
        # A run that needs more than twice the lights of the best so far is past the right power: it
        # stops there (and the sweep with it, below) instead of placing them all.
        best_lights = min(runs, key=lambda r: r["forward_error"])["lights"] if found else defaults.max_lights
        cap = min(defaults.max_lights, max(MIN_CAP, 2 * best_lights))
        try:
            result = locate_at_power(scene, target, replace(sweep_params, power=power, max_lights=cap),
                                     progress=progress, problem=problem)
        except TorchlightError:  # no vote cluster at all: this power cannot light the target
            result = None
        runs.append({"power": power, "lights": len(result.lights) if result else 0,
                     "forward_error": result.forward_error if result else 1.0, "seconds": time.perf_counter() - t,
                     "result": result,
                     "powers": [round(float(w), 1) for w in result.lights.power] if result else []})
        return result

    def explained(r: dict) -> bool:
        return r["result"] is not None and len(r["result"].lights) > 0 and r["forward_error"] <= EXPLAINED

    def median_of(r: dict) -> float:
        return float(r["result"].lights.power.median())

    def tried(power: float) -> bool:
        return any(abs(r["power"] / power - 1) < 0.1 for r in runs)

    power = start
    smallest = received / defaults.max_lights
    stalled = 0
    while power >= smallest * (1 - 1e-9):
        best_so_far = min(runs, key=lambda r: r["forward_error"]) if runs else None
        before = best_so_far["forward_error"] if best_so_far else math.inf
        run(power)
        if runs[-1]["lights"] == 0:  # not even one light this bright: far too large, descend faster
            power /= factor ** 2
            continue
        stalled = stalled + 1 if runs[-1]["forward_error"] > improvement * before - noise else 0
        # A run that does not improve on the best ends the sweep of a painted intent: its start is capped
        # by one light's power, so no run is too bright, and below the right power its error only plateaus (on
        # the built-in specs, seeds 0-4, no run after such a stall was chosen). On a target made by known
        # lights it ends the sweep once the error has fallen well below the first run's (or to the noise),
        # or when the run needed more lights than the best for it (past the right power); otherwise (too
        # large a power can stall on the same few merged lights) only a second such run in a row does,
        # and not while no run explains the target (its lights are still being found as merged ones).
        settled = before < max(settle * runs[0]["forward_error"], 2 * noise)
        more = best_so_far is not None and runs[-1]["lights"] > best_so_far["lights"] \
            and (not problem.exact or before <= EXPLAINED)
        unexplained = problem.exact and min(before, runs[-1]["forward_error"]) > EXPLAINED
        plateau = not problem.exact and stalled >= painted_patience
        if plateau or (stalled and (settled or more)) or (stalled == 2 and not unexplained):
            break
        # Lights that meet the target up to the forward model's accuracy leave nothing a smaller power could
        # improve (it would only find each light as several dim ones): their powers say the rest (below).
        if runs[-1]["forward_error"] <= 2 * noise:
            break
        # Lights that explain the target roughly have fitted their own powers: their median is where the
        # standard power most likely is, tried before the next step (which the sweep takes unless it meets
        # the target there).
        last = runs[-1]
        if explained(last) and not tried(median_of(last)) and smallest <= median_of(last) <= runs[0]["power"]:
            run(median_of(last))
            if runs[-1]["forward_error"] <= 2 * noise:
                break
        power /= factor
    best = _best(runs, tie, noise)

    # The sweep's powers are a factor apart: between the best and the next larger run (worse: lights merged)
    # a power can find the same lights as fewer, brighter ones (a light of the right power found as two dim
    # ones a factor below it, which stand close and fit the power they were found at). Tried too.
    if explained(best) and abs(median_of(best) / best["power"] - 1) <= 0.05 \
            and _close_pair(best["result"].lights, defaults.min_separation):
        between = best["power"] * math.sqrt(factor)
        if not tried(between) and between <= runs[0]["power"] * (1 + 1e-9):
            run(between)
            best = _best(runs, tie, noise)
    chosen = best["power"]
    # Lights that explain the target (up to a simulator's or an interpolation's noise) say what the
    # standard power is: their median. On a painted intent that no setup meets, their powers spread and say little.
    if explained(best) and abs(median_of(best) / best["power"] - 1) > 0.05:
        if best["forward_error"] <= 2 * noise:
            # Met up to the forward model's accuracy: a run at the median would find these lights again (they
            # fit their own powers); the median is the standard power, and these lights are its answer.
            chosen = median_of(best)
        else:
            median = median_of(best)
            near = [r["power"] for r in runs if abs(r["power"] / median - 1) < 0.05]  # tried already
            if not near:
                run(median)
            best = _best(runs, tie, noise, prefer=near[0] if near else median)
            chosen = best["power"]
    if best["result"] is None or best["lights"] == 0:
        raise TorchlightError(f"no standard power between {smallest:.4g} and {received:.4g} W finds a light "
                              "that gives the target (is it lit by anything this scene can hold?)")
    sweep = [{k: v for k, v in r.items() if k != "result"} for r in runs]
    # The chosen run goes on under the caller's settings (not the sweep's cap on its lights).
    result = finish(scene, problem, best["result"], replace(best["result"].params, power=chosen, finish=True,
                                                            refine_on="fit", refine=defaults.refine,
                                                            max_lights=defaults.max_lights), progress=progress)
    _time_whole_sweep(result.timings, problem.timings if prepared_here else {}, time.perf_counter() - t0)
    choice = PowerChoice(power=chosen, received=received, sweep=sweep, result=result, one_light_power=one_light, start=start)
    result.power_choice = choice.as_dict()
    return choice


def _time_whole_sweep(timings: dict, preparation: dict, seconds: float) -> None:
    """The chosen run's ``timings`` (seconds per stage) made the sweep's: the ``preparation`` done for it
    (sampling, the target lookup, the mount), ``power sweep`` for one light's power and the other runs, and the
    total ``seconds``; the stages add up to the total."""
    timings.update(preparation)
    timings["total"] = seconds
    timings["power sweep"] = max(0.0, seconds - sum(v for k, v in timings.items() if k not in ("total", "power sweep")))


def power_needed(scene, points: VotePoints, mount, max_texels: int = 4096, chunk: int = 256,
                 luminaire=None) -> torch.Tensor:
    """``[S]`` lm: the power a standard light (a Lambertian square, or ``luminaire`` aimed as
    :func:`torchlight.inverse.lightset.standard_lights` aims it) needs to give each point its vote level
    from the best place on the mount (visibility ignored; the mount's texel centres, every k-th where
    there are more than ``max_texels``; ``chunk`` points at a time for a luminaire)."""
    centres, normals = scene.atlas.centre[mount.texels], scene.atlas.normal[mount.texels]
    step = max(1, math.ceil(len(centres) / max_texels))
    centres, normals = centres[::step], normals[::step]
    if luminaire is None:  # eq. 2 per unit power, in double, at the places near enough to be the best
        best = ops.best_transfer(points.position, points.normal, centres, normals).to(points.irradiance)
    else:
        from torchlight.forward.luminaire import per_lumen, photometric_frame

        frame = photometric_frame(normals, scene.planes.u[scene.atlas.texel_plane[mount.texels][::step]].to(normals))
        parts = []
        for a in range(0, len(points), chunk):
            d = centres[None] - points.position[a:a + chunk, None]  # [n, C, 3] receiver -> light
            parts.append(per_lumen(-d, points.normal[a:a + chunk, None], *(f[None] for f in frame), luminaire).amax(1))
        best = torch.cat(parts) if parts else points.irradiance.new_zeros(0)
    return points.irradiance / best.clamp_min(1e-30)


def _close_pair(lights, distance: float) -> bool:
    """Whether two of ``lights`` on the same plane stand closer than ``distance`` m."""
    d = torch.cdist(lights.position, lights.position)
    same = (lights.plane[:, None] == lights.plane[None]) & ~torch.eye(len(lights), dtype=torch.bool, device=d.device)
    return bool((same & (d < distance)).any())


def _best(runs: list, tie: float, noise: float, prefer: float | None = None) -> dict:
    """The run with the lowest forward error, up to ``tie`` and ``noise``: then ``prefer``'s power, else
    the largest. The tie is relative near the noise (round trips, where every power near the right one
    finds the same lights) and absolute above 5 % error (a painted intent, where a few per cent is a
    real difference)."""
    lowest = min(r["forward_error"] for r in runs)
    good = [r for r in runs if r["forward_error"] <= lowest + noise + (tie - 1) * min(lowest, 0.05)]
    if prefer is not None:
        for r in good:
            if math.isclose(r["power"], prefer):
                return r
    return max(good, key=lambda r: r["power"])

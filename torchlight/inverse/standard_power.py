"""Choosing the standard power when the user gives none (the paper tuned it by hand, §6).

Every watt a light emits lands on some surface of a closed room, so the flux the target's surfaces
receive, P = Σ E·A, is the lights' total power (less in an open scene). One light of power P is the
largest standard power that makes sense (in a building of many rooms far too large: while a power finds
no light at all the sweep divides it by 4). The sweep locates lights at P, P/2, P/4, ... and scores each
by its forward error: a power too large merges neighbouring lights and leaves light unexplained (large
error); once the error stops falling, smaller powers only add passes (each light is then found as
several dim ones, merged again). Lights fit their own powers
(:mod:`torchlight.inverse.powers`), so every power near the right one gives the right lights; the chosen
standard power is the median fitted power of the best run, located once more if it differs.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

from torchlight.errors import TorchlightError
from torchlight.inverse.locate import LocateParams, LocateResult, locate, sample_vote_points
from torchlight.inverse.sampling import VotePoints


@dataclass
class PowerChoice:
    """How :func:`choose_power` chose.

    Attributes:
        power: the chosen standard power, W.
        received: flux the target's surfaces receive, W (the sweep's first power).
        sweep: per run: ``power`` (W), ``lights``, ``forward_error`` (relative RMSE), ``seconds``.
        result: the :class:`LocateResult` at the chosen power.
    """

    power: float
    received: float
    sweep: list
    result: LocateResult

    def as_dict(self) -> dict:
        return {"power": self.power, "received_flux": self.received, "sweep": self.sweep}


def choose_power(scene, target, *, progress: bool | None = None, vote_points: VotePoints | None = None,
                 factor: float = 2.0, improvement: float = 0.8, settle: float = 0.2, tie: float = 1.25,
                 noise: float = 0.002, **options) -> PowerChoice:
    """Locates lights at decreasing standard powers and keeps the best (see the module docstring).

    Args:
        scene, target, vote_points: as for :func:`torchlight.inverse.locate.locate`.
        factor: each run's power is the last one's over this.
        improvement: a run improves when its forward error is below this times the best before it, less
            ``noise``.
        settle: one run that does not improve ends the sweep once the best error is below this times the
            first run's (or twice ``noise``); otherwise two in a row do.
        tie: runs within this factor (+ ``noise``) of the best forward error count as equally good; of
            those the largest power wins (fewest lights, fastest), or the lights' median power.
        noise: forward error differences below this (relative RMSE) are noise: the forward model's own
            accuracy.
        **options: fields of :class:`torchlight.inverse.locate.LocateParams` but ``power``.
    """
    if "power" in options:
        raise TorchlightError("choose_power chooses the power: do not pass one")
    defaults = LocateParams(power=1.0, **options)
    defaults.validate()
    points = vote_points if vote_points is not None else sample_vote_points(scene, target, defaults.density,
                                                                            defaults.seed)
    received = float(points.irradiance.clamp_min(0).sum()) * points.area
    if not received > 0:
        raise TorchlightError("the target is dark everywhere (no vote point has E > 0): nothing to light")
    runs = []

    def run(power: float) -> LocateResult | None:
        t = time.perf_counter()
        try:
            result = locate(scene, target, power, progress=progress, vote_points=points, **options)
        except TorchlightError:  # no vote cluster at all: this power cannot light the target
            result = None
        runs.append({"power": power, "lights": len(result.lights) if result else 0,
                     "forward_error": result.forward_error if result else 1.0, "seconds": time.perf_counter() - t,
                     "result": result})
        return result

    power = received
    smallest = received / defaults.max_lights
    stalled = 0
    while power >= smallest * (1 - 1e-9):
        before = min((r["forward_error"] for r in runs), default=math.inf)
        run(power)
        if runs[-1]["lights"] == 0:  # not even one light this bright: far too large, descend faster
            power /= factor ** 2
            continue
        stalled = stalled + 1 if runs[-1]["forward_error"] > improvement * before - noise else 0
        # A run that does not improve on the best ends the sweep once the error has fallen well below the
        # first run's (or to the noise); before that (too large a power can stall on the same few merged
        # lights) only a second such run in a row does.
        settled = before < max(settle * runs[0]["forward_error"], 2 * noise)
        if stalled == 2 or (stalled and settled):
            break
        power /= factor
    best = _best(runs, tie, noise)
    result = best["result"]
    if result is not None and len(result.lights):
        median = float(result.lights.power.median())
        if abs(median / best["power"] - 1) > 0.05:  # the lights say what the standard power is: try it
            run(median)
            best = _best(runs, tie, noise, prefer=median)
    if best["result"] is None or best["lights"] == 0:
        raise TorchlightError(f"no standard power between {smallest:.4g} and {received:.4g} W finds a light "
                              "that gives the target (is it lit by anything this scene can hold?)")
    sweep = [{k: v for k, v in r.items() if k != "result"} for r in runs]
    choice = PowerChoice(power=best["power"], received=received, sweep=sweep, result=best["result"])
    choice.result.power_choice = choice.as_dict()
    return choice


def _best(runs: list, tie: float, noise: float, prefer: float | None = None) -> dict:
    """The run with the lowest forward error, up to ``tie`` and ``noise``: then ``prefer``'s power, else
    the largest."""
    lowest = min(r["forward_error"] for r in runs)
    good = [r for r in runs if r["forward_error"] <= tie * lowest + noise]
    if prefer is not None:
        for r in good:
            if math.isclose(r["power"], prefer):
                return r
    return max(good, key=lambda r: r["power"])

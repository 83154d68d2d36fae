"""The inverse pipeline: where must standard lights go so the scene receives what was painted?

This module is the entry: a run at a given standard power (:mod:`torchlight.inverse.run`, on the points
and mount of :mod:`torchlight.inverse.problem`), or the sweep that chooses the power and runs at it
(:mod:`torchlight.inverse.standard_power`). Each stage has its own module.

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

from dataclasses import replace

from torchlight.inverse.params import LocateParams
from torchlight.inverse.problem import Problem
from torchlight.inverse.run import LocateResult, locate_at_power
from torchlight.inverse.sampling import VotePoints
from torchlight.inverse.standard_power import choose_power


def locate(scene, target, power: float | None = None, *, params: LocateParams | None = None,
           progress: bool | None = None, vote_points: VotePoints | None = None, problem: Problem | None = None,
           **options) -> LocateResult:
    """Finds standard lights that give ``scene`` the ``target`` (an intent: levels, bounds, unpainted).

    Args:
        scene: a :class:`torchlight.Scene` (add mid-air planes first for pendant lights).
        target: a :class:`torchlight.Target`.
        power: the standard light's power Φ (lm); None chooses it
            (:func:`torchlight.inverse.standard_power.choose_power`, reported in ``power_choice``).
        params: a :class:`torchlight.inverse.params.LocateParams` (default: the defaults); ``power`` and
            ``options`` given here replace its fields.
        progress: tqdm bars (default: on long work).
        vote_points: the vote points of an earlier run on the same scene and target (same density and
            seed), to skip sampling and the target lookup.
        problem: a problem :func:`torchlight.inverse.problem.prepare` made, to reuse (vote and fit points,
            mount).
        **options: fields of :class:`torchlight.inverse.params.LocateParams` (``density``, ``threshold``,
            ``passes``, ``seed``, ``mounts``, ``max_lights``, ``snap``, ...), a shorthand for ``params``.

    Returns:
        a :class:`torchlight.inverse.run.LocateResult`.
    """
    params = params if params is not None else LocateParams()
    if power is not None:
        options["power"] = power
    params = replace(params, **options) if options else params
    if params.power is None:
        return choose_power(scene, target, params, progress=progress, vote_points=vote_points, problem=problem).result
    return locate_at_power(scene, target, params, progress=progress, vote_points=vote_points, problem=problem)

"""Leaving a local minimum of the refinement on a target made by known lights.

The voting passes may accept lights between the true ones (pendants closer than the passes'
``min_separation`` vote like fewer lights between them) or a pendant at the wrong end of its stack; the
joint refinement then settles on a set that explains the target to a few per cent, where the true
lights meet it to the forward model's accuracy (0.2 %). No single light can move there on its own:
the set must change. So, while the error stays above :data:`EXCHANGE_ABOVE`:

1. **Propose** sets one light different: the best place of a dense grid on the mount (0.4 m, the
   completion's) added to all the lights, and each light moved to the best place for what the others
   leave (ranked by the least-squares gain of the completion's proposals, powers refitted).
2. **Screen** each by a short refinement on a share of the fit points
   (:func:`torchlight.inverse.sampling.decision_points`).
3. **Keep** the best one, refined in full and its noise lights dropped, if it cuts the error to at
   most :data:`KEEP` of what it was (there, and first on the share): a local minimum left, not a
   target's own noise fitted. A set that meets a rendered target up to the renderer's noise and the
   forward model's difference (Radiance's office: 3.6 %) has no such neighbour: nothing changes.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import torch

from torchlight.forward.direct import irradiance
from torchlight.forward.lights import Lights
from torchlight.inverse.baseline import grid_candidates
from torchlight.inverse.complete import DECISION_POINTS, GRID, _cat, _GridColumns, _proposals, _Set
from torchlight.inverse.refine import refine
from torchlight.inverse.sampling import decision_points
from torchlight.progress import checkpoint

EXCHANGE_ABOVE = 0.01  # relative RMSE: five times the forward model's accuracy (0.2 %)
KEEP = 0.7  # a new set is kept where its error is at most this share of the old one
ROUNDS = 4  # most exchanges kept
SHORTLIST = 2  # the grid's best places proposed per move, each screened
MOVES = 8  # lights tried moved per round, the least useful first (a large set's rounds stay bounded)


@dataclass
class Exchange:
    """What :func:`exchange` did: ``steps`` (per kept exchange, what it was and the error after) and
    the error before and after at the fit points."""

    error_before: float = 0.0
    error_after: float = 0.0
    steps: list = field(default_factory=list)


def exchange(scene, fit, lights: Lights, params, mount, polish, error_of) -> tuple[Lights, Exchange]:
    """Exchanges of one light at a time (module doc) while ``lights`` miss a target made by known
    lights (``fit``: the painted fit points) by more than :data:`EXCHANGE_ABOVE`.

    Args:
        polish: ``lights -> lights``: the full refinement on the fit points, noise lights dropped.
        error_of: ``(points, lights) -> float``: the intent's relative error there.
    Returns:
        the lights and an :class:`Exchange`.
    """
    report = Exchange(error_before=error_of(fit, lights))
    error = report.error_before
    if error <= EXCHANGE_ABOVE or len(lights) == 0:
        report.error_after = error
        return lights, report
    decide = decision_points(scene, fit, DECISION_POINTS)
    grid = grid_candidates(scene, mount, GRID, params.light_size, luminaire=params.luminaire)
    ranked = _GridColumns.of(_columns(scene, decide, replace(grid, size=torch.zeros_like(grid.size)), 1))
    for _ in range(ROUNDS):
        if error <= EXCHANGE_ABOVE:
            break
        checkpoint("exchange", len(report.steps))
        state = _Set(decide, lights, _columns(scene, decide, lights, params.samples_per_side), params)
        best = None
        # A light whose power fits to 0 at the share is out of the state: the trials go from the state's.
        current = lights if len(state.lights) == len(lights) else state.lights
        for what, trial in _trials(state, current, grid, ranked, params):
            screened = refine(scene, decide, trial, params, mount, rounds=2, tolerance=1e-3)
            trial_error = error_of(decide, screened)
            if best is None or trial_error < best[0]:
                best = (trial_error, what, screened)
        if best is None or best[0] > KEEP * error:
            break  # judged on a share of the points: the full refinement would not do better
        polished = polish(best[2])
        polished_error = error_of(fit, polished)
        if polished_error > KEEP * error:
            break
        lights, error = polished, polished_error
        report.steps.append({"exchange": best[1], "error": error})
    report.error_after = error
    return lights, report


def _trials(state: _Set, lights: Lights, grid: Lights, ranked: _GridColumns, params):
    """``(description, lights)``: the set with the grid's best places added, and with each light (the
    :data:`MOVES` least useful) moved to the best places for what the others leave; new lights at the
    standard power."""
    count = len(lights)
    bases = [("add", torch.ones(count, dtype=torch.bool))]
    least_useful = torch.tensor(state.gains(state.score_of)).argsort()[:MOVES].tolist()
    bases += [(f"move {k}", torch.arange(count) != k) for k in least_useful]
    for what, base in bases:
        places, _ = _proposals(state, base, None, None, grid, ranked, SHORTLIST)
        for j in range(len(places)):
            placed = places.subset(torch.tensor([j]))
            placed = replace(placed, power=torch.full_like(placed.power, params.power))
            to = [round(float(x), 3) for x in placed.position[0]]
            moved = {} if what == "add" else {"from": [round(float(x), 3) for x in lights.position[int((~base).nonzero())]]}
            yield {"kind": what.split()[0], "to": to, **moved}, _cat(lights.subset(base), placed)


def _columns(scene, points, lights: Lights, samples_per_side: int) -> torch.Tensor:
    """``[N, L]`` each light's irradiance per watt at the points."""
    unit = replace(lights, power=torch.ones_like(lights.power))
    return irradiance(points.position, points.normal, unit, scene=scene, samples_per_side=samples_per_side,
                      per_light=True, progress=False)

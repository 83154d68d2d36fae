"""The baselines every painted-intent result is held against (docs/benchmarks/intents.md; Schoeneman 1993 and
Contensin 2002 in spirit): a dense grid of candidate luminaires on the mount (0.4 m), powers by the
intent's non-negative least squares — the best those positions allow, with dozens of lights — and
greedy selection from the same grid, whose *knee* is the fewest lights within 5 % of the dense error.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import torch

from torchlight.forward.direct import irradiance
from torchlight.inverse.lightset import standard_lights
from torchlight.inverse.powers import intent_powers


@dataclass
class Baseline:
    """A baseline's answer.

    Attributes:
        lights: the lit candidates (power > 0), lm.
        error: the intent's relative error at the fit points.
        seconds: time it took (for greedy: on top of the dense grid's columns).
        curve: greedy only: the error after each added light.
    """

    lights: object
    error: float
    seconds: float
    curve: list = field(default_factory=list)


def grid_candidates(scene, mount, spacing: float = 0.4, size: float = 0.2, luminaire=None):
    """Standard lights (1 lm, squares of ``size`` m or ``luminaire``s) at the mount texels on a ``spacing``-metre grid of
    every plane (its texels every spacing/texel rows and columns, from half a step in)."""
    atlas = scene.atlas
    stride = max(1, round(spacing / atlas.texel))
    ij = atlas.texel_ij
    on = mount.texels & (ij[..., 0] % stride == stride // 2) & (ij[..., 1] % stride == stride // 2)
    return standard_lights(scene, atlas.centre[on], atlas.texel_plane[on], 1.0, size, luminaire=luminaire)


def candidate_columns(scene, fit, candidates, samples_per_side: int = 3, chunk: int = 64) -> torch.Tensor:
    """``[J, C]`` irradiance per watt of every candidate at the fit points (shadows, penumbrae refined)."""
    columns = []
    for a in range(0, len(candidates), chunk):
        part = candidates.subset(torch.arange(a, min(a + chunk, len(candidates))))
        columns.append(irradiance(fit.position, fit.normal, part, scene=scene, samples_per_side=samples_per_side,
                                  per_light=True, progress=False))
    return torch.cat(columns, 1)


def dense(fit, candidates, columns: torch.Tensor, seconds: float = 0.0) -> Baseline:
    """Every candidate, powers by the intent's least squares."""
    t = time.perf_counter()
    flux = intent_powers(columns, fit.intent, fit.area)
    lit = flux > 1e-9 * float(flux.max().clamp_min(1e-30))
    lights = candidates.subset(lit)
    lights.power = flux[lit].to(lights.power)
    error = fit.intent.relative_error(columns @ flux, fit.area)
    return Baseline(lights=lights, error=error, seconds=seconds + time.perf_counter() - t)


def greedy(fit, candidates, columns: torch.Tensor, stop_error: float, max_lights: int = 64,
           shortlist: int = 32) -> Baseline:
    """Adds, one at a time, the candidate that most lowers the intent's error (all powers refitted),
    until the error is at most ``stop_error``. Each step first ranks the candidates by what each alone
    would add on the current residual (its best power, the others held), then refits the ``shortlist``
    best exactly and keeps the best of those."""
    t = time.perf_counter()
    intent, area = fit.intent, fit.area
    chosen, curve, flux = [], [], columns.new_zeros(0)
    model = columns.new_zeros(columns.shape[0])
    error = intent.relative_error(model, area)
    while error > stop_error and len(chosen) < max_lights:
        goal, omega = intent.linearised(model)
        w = omega * area
        gain = (columns.T @ (w * (goal - model))).clamp_min(0).pow(2) / (columns.pow(2).T @ w).clamp_min(1e-30)
        if chosen:
            gain[chosen] = -1.0
        best, best_error, best_flux = None, error, None
        for c in torch.argsort(gain, descending=True)[:shortlist].tolist():
            trial_columns = columns[:, chosen + [c]]
            trial = intent_powers(trial_columns, intent, area)
            e = intent.relative_error(trial_columns @ trial, area)
            if e < best_error:
                best, best_error, best_flux = c, e, trial
        if best is None:
            break
        chosen.append(best)
        flux, error = best_flux, best_error
        model = columns[:, chosen] @ flux
        curve.append(error)
    lights = candidates.subset(torch.tensor(chosen, dtype=torch.int64))
    lights.power = flux.to(lights.power)
    return Baseline(lights=lights, error=error, seconds=time.perf_counter() - t, curve=curve)

"""Interreflections in the inverse loop (paper §6.1.1 and §7, DESIGN.md §2.7).

A measured or globally-simulated target carries interreflected light, which no standard light
explains: contours shrink and wrong planes win. So alternate inverse and forward passes: take an
estimate of the indirect light out of the target; locate lights on the rest; simulate them with
interreflections; take their simulated indirect part out of the target; locate again, until the
lights stop moving.

The first estimate needs no lights: the target holds the total irradiance E, so the surfaces'
radiosity is B = ρ·E, and one gather of it gives the indirect light every surface receives (all
bounces; a target of N bounces takes a short series more, see
:func:`torchlight.forward.radiosity.indirect_of_irradiance`).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import torch

from torchlight.inverse.locate import LocateParams, LocateResult, locate, sample_vote_points
from torchlight.forward.radiosity import Simulation, check_albedo, indirect_of_irradiance, simulate
from torchlight.inverse.standard_power import choose_power
from torchlight.inverse.sampling import VotePoints
from torchlight.intent.targets import Target


class DirectPart(Target):
    """The target with a simulation's indirect light taken out: what direct light alone must give."""

    def __init__(self, target: Target, simulation: Simulation | None):
        self.target, self.simulation = target, simulation

    def at(self, points, normals):
        return self.of_total(self.target.at(points, normals), points)

    def of_total(self, values: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
        """The direct part ``[N]`` of the target ``values`` already looked up at ``points [N, 3]``."""
        if self.simulation is None:
            return values
        return (values - self.simulation.indirect_at_surface(points).to(values)).clamp_min(0)

    def vote_points(self, points: VotePoints) -> VotePoints:
        """``points`` (carrying the full target) carrying the direct part instead."""
        return replace(points, irradiance=self.of_total(points.irradiance, points.position))


@dataclass
class InterreflectedResult:
    """What :func:`locate_interreflected` found.

    Attributes:
        result: the last inner :class:`LocateResult` (lights, votes, timings of that pass).
        simulation: the found lights simulated with interreflections.
        passes: per outer pass: lights found, their largest move since the last pass (m), and the
            forward error with interreflections (relative RMSE at the vote points) before and after it.
        seconds: total time.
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


def forward_error(simulation: Simulation, result: LocateResult) -> float:
    """Relative RMSE of ``simulation`` (with interreflections) against the target at the vote points."""
    pts = result.vote_points
    model = simulation.at(pts.position, pts.normal)
    return float((model - pts.irradiance).norm() / pts.irradiance.norm().clamp_min(1e-30))


def locate_interreflected(scene, target: Target, power: float | None = None, *, albedo=0.7, bounces: int = 8, outer_passes: int = 4,
                          tolerance: float = 0.01, estimate_rays: int = 1024, progress: bool | None = None,
                          **options) -> InterreflectedResult:
    """Locates lights for a target that includes interreflected light.

    Args:
        scene, target, power: as for :func:`torchlight.inverse.locate.locate` (power None: chosen on the first
            pass, then kept).
        albedo: surface reflectance in [0, 1), uniform or ``[F]`` per face.
        bounces: the interreflected bounces the target holds (and the forward simulations compute).
        outer_passes: most inverse/forward alternations.
        tolerance: stop when no light moved more than this (m) and their number stayed the same; a pass
            that makes the forward error worse also stops it, and the best pass is returned.
        estimate_rays: gather rays per patch for the first, light-free estimate of the indirect light
            (its noise goes straight into the direct target, so more than a forward solve uses).
        **options: passed to :func:`torchlight.inverse.locate.locate`.
    """
    albedo = check_albedo(albedo, len(scene.mesh.faces))
    t0 = time.perf_counter()
    # First estimate of the indirect light, from the target alone: its radiosity ρ·E, gathered.
    simulation = indirect_of_irradiance(scene, target.at_texels(scene), albedo, bounces=bounces,
                                        rays_per_patch=estimate_rays)
    # Every pass votes from the same points (same density and seed): look the full target up once.
    defaults = LocateParams(power=1.0, **options)
    points = sample_vote_points(scene, target, defaults.density, defaults.seed)
    previous, history, best, power_choice = None, [], None, None
    for number in range(1, outer_passes + 1):
        direct = DirectPart(target, simulation)
        if power is None:
            choice = choose_power(scene, direct, progress=progress, vote_points=direct.vote_points(points), **options)
            power, inner, power_choice = choice.power, choice.result, choice.as_dict()
        else:
            inner = locate(scene, direct, power, progress=progress, vote_points=direct.vote_points(points), **options)
        # Score against the full target, not its direct part.
        inner.vote_points.irradiance = points.irradiance
        before = forward_error(simulation, inner) if len(simulation.lights) else None
        simulation = simulate(scene, inner.lights, bounces=bounces, albedo=albedo, progress=False)
        after = forward_error(simulation, inner)
        moved = None
        if previous is not None and len(previous) == len(inner.lights) and len(previous):
            moved = float(torch.cdist(inner.lights.position, previous).min(1).values.max())
        history.append({"pass": number, "lights": len(inner.lights), "moved_m": moved, "error_before": before,
                        "error_after": after})
        previous = inner.lights.position
        if best is None or after < best[0]:
            best = (after, inner, simulation)
        elif after > best[0] * 1.05:
            break  # this pass made it worse: keep the best one
        if moved is not None and moved < tolerance:
            break
    _, inner, simulation = best
    return InterreflectedResult(result=inner, simulation=simulation, passes=history, seconds=time.perf_counter() - t0,
                                power_choice=power_choice)

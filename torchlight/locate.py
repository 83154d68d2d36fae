"""The inverse pipeline: where must standard lights go so the scene receives the target?

1. Vote points (Poisson disc) carry the target E_s.
2. Every vote point votes for the texels on its iso-irradiance contour (:mod:`torchlight.voting`).
3. Peaks of the vote atlas are lights (:mod:`torchlight.extract`).
4. Many lights (DESIGN.md §2.6): accept the strongest peak whose light is consistent with the residual
   target (it must not over-explain it), subtract its simulated light, re-fit earlier lights on local
   votes, vote again on the residual; stop when no peak is strong enough.
5. Refine all lights jointly: least squares on the target through the forward model (autograd,
   visibility held fixed), each light moving within its plane.

``passes=1`` is the paper's single pass: every peak above the threshold is a light.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import torch

from torchlight.direct import irradiance, light_sample_points, transfer, visibility
from torchlight.errors import TorchlightError
from torchlight.extract import Peaks, find_peaks, merge_peaks, smooth_votes
from torchlight.lights import DEFAULT_SIZE, Lights
from torchlight.sampling import VotePoints, sample_surface
from torchlight.voting import VoteStats, cast_votes


@dataclass
class LocateParams:
    """Parameters of :func:`locate` (all have defaults but ``power``).

    Attributes:
        power: standard light power Φ, W.
        density: vote points per m² (paper: 20).
        threshold: peak threshold; below 1 a fraction of the first pass's strongest peak, else votes.
        passes: most voting passes (1 = the paper's single pass).
        contour: ``"exact"``.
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

    def validate(self) -> None:
        if not (isinstance(self.power, (int, float)) and math.isfinite(self.power) and self.power > 0):
            raise TorchlightError(f"power must be a positive number of watts, got {self.power!r}")
        if not (math.isfinite(self.density) and self.density > 0):
            raise TorchlightError(f"density must be positive (vote points per m²), got {self.density!r}")
        if not (math.isfinite(self.threshold) and self.threshold > 0):
            raise TorchlightError(f"threshold must be positive (a fraction < 1 or a vote count), got {self.threshold!r}")
        if not (isinstance(self.passes, int) and self.passes >= 1):
            raise TorchlightError(f"passes must be a positive integer, got {self.passes!r}")
        if self.contour != "exact":
            raise TorchlightError(f"contour {self.contour!r} is not available; choose 'exact'")
        if not (math.isfinite(self.light_size) and self.light_size >= 0):
            raise TorchlightError(f"light size must be >= 0 m, got {self.light_size!r}")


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
        forward_error: relative RMSE of the found lights' simulation against the target at the vote points.
        vote_points: the vote points (with the target at each).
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


def _lights_from(positions, peaks_plane, scene, power, size, votes) -> Lights:
    planes = scene.planes
    count = positions.shape[0]
    return Lights(position=positions, normal=planes.normal[peaks_plane], power=torch.full((count,), float(power), device=positions.device),
                  size=torch.full((count,), float(size), device=positions.device), votes=votes,
                  plane=peaks_plane, midair=planes.midair[peaks_plane])


class _Pipeline:
    """State of one :func:`locate` run: the vote points, the residual and the accepted lights."""

    def __init__(self, scene, points: VotePoints, params: LocateParams, progress):
        self.scene, self.points, self.p, self.progress = scene, points, params, progress
        self.target = points.irradiance
        self.floor = params.unlit_floor * float(self.target.max())
        self.residual = self.target.clone()
        self.position = torch.zeros(0, 3, device=scene.device)
        self.plane = torch.zeros(0, dtype=torch.int64, device=scene.device)
        self.strength = torch.zeros(0, device=scene.device)
        self.contribution = torch.zeros(len(points), 0, device=scene.device)  # [S, L] simulated light
        self.stats = VoteStats()
        self.timings = {"residual passes": 0.0, "extraction": 0.0}
        # A candidate light is judged on the vote points it could give over 5 % of the brightest target
        # even unshadowed and face on: power / (π r²) >= 0.05 · max E, i.e. within this radius.
        self.reach = math.sqrt(params.power / (math.pi * 0.05 * max(float(self.target.max()), 1e-30)))

    def light(self, position, plane) -> Lights:
        n = position.shape[0]
        return _lights_from(position, plane, self.scene, self.p.power, self.p.light_size,
                            torch.zeros(n, device=position.device))

    def simulate(self, position, plane) -> torch.Tensor:
        """``[S]`` irradiance of one light at the vote points (area form, shadows)."""
        return irradiance(self.points.position, self.points.normal, self.light(position[None], plane[None]),
                          scene=self.scene, samples_per_side=self.p.samples_per_side, progress=False)

    def consistent(self, position, plane) -> bool:
        """The light alone must not over-explain the residual: not in total, nor at too many points.
        Judged on the point form, at the vote points within its reach."""
        pts = self.points
        k = torch.nonzero((pts.position - position).norm(dim=1) < self.reach)[:, 0]
        light_e = irradiance(pts.position[k], pts.normal[k], self.light(position[None], plane[None]), scene=self.scene,
                             samples_per_side=1, progress=False)
        residual, target = self.residual[k], self.target[k]
        lit = light_e > 0.05 * light_e.max()
        if not lit.any():
            return False
        slack = self.p.over_tolerance * target + 0.01 * float(self.target.max())
        over = (light_e > residual + slack) & lit
        energy_ok = float(light_e.sum()) <= 1.1 * float(residual.clamp_min(0).sum())  # within its reach
        return energy_ok and float(over.sum()) <= self.p.over_fraction * float(lit.sum())

    def vote(self, values, weights_mask, allowed_planes=None):
        pts = self.points
        active = weights_mask & (values > self.floor)
        votes, stats = cast_votes(self.scene, pts.position[active], pts.normal[active], pts.plane[active], values[active],
                                  power=self.p.power, contour=self.p.contour, allowed_planes=allowed_planes,
                                  progress=self.progress)
        self.stats.add(stats)
        return votes

    def peaks(self, votes, threshold) -> Peaks:
        t = time.perf_counter()
        peaks = merge_peaks(find_peaks(self.scene, smooth_votes(votes, self.scene.atlas.mask), threshold=threshold),
                            self.p.merge_radius)
        self.timings["extraction"] += time.perf_counter() - t
        return peaks

    def accept(self, position, plane, strength, light_e) -> None:
        self.position = torch.cat([self.position, position[None]])
        self.plane = torch.cat([self.plane, plane[None]])
        self.strength = torch.cat([self.strength, strength[None]])
        self.contribution = torch.cat([self.contribution, light_e[:, None]], 1)
        self.residual = self.residual - light_e

    def near(self, k: int) -> torch.Tensor:
        """``[S]`` bool: the vote points light k lights well (over 20 % of its maximum)."""
        e = self.contribution[:, k]
        return e > 0.2 * e.max()

    def under_explained(self, k: int) -> float:
        """How much target is left unexplained where light k shines, relative to what it gives there."""
        near = self.near(k)
        return float(self.residual[near].clamp_min(0).sum() / self.contribution[near, k].sum().clamp_min(1e-30))

    def try_split(self, k: int, radius: float = 2.0, spacing: float = 0.25) -> bool:
        """Fig. 7's overlap problem: two lights close together vote like one light near them. If the
        target around light k stays under-explained, search all pairs of positions on a grid around it
        (its plane, ``spacing`` m, within ``radius`` m) for the pair that best explains the target there,
        by least squares through the forward model; keep it if it explains the neighbourhood far better."""
        scene, pts, atlas = self.scene, self.points, self.scene.atlas
        plane = self.plane[k]
        near = self.near(k)
        own = (self.residual + self.contribution[:, k])[near]
        stride = max(1, round(spacing / atlas.texel))
        ij = atlas.texel_ij
        grid = (atlas.texel_plane == plane) & atlas.mask & (ij[..., 0] % stride == 0) & (ij[..., 1] % stride == 0)
        sites = atlas.centre[grid]
        sites = sites[(sites - self.position[k]).norm(dim=1) < radius]
        if len(sites) < 2:
            return False
        lights = self.light(sites, plane.repeat(len(sites)))
        A = irradiance(pts.position[near], pts.normal[near], lights, scene=scene, samples_per_side=self.p.samples_per_side,
                       penumbra_samples_per_side=0, per_light=True, progress=False)  # [N, C]
        gram, b = A.T @ A, A.T @ own
        # ||own - A_i - A_j||² = |own|² - 2 b_i - 2 b_j + G_ii + G_jj + 2 G_ij, for all pairs i < j at once.
        single = gram.diagonal() - 2 * b
        pair = single[:, None] + single[None, :] + 2 * gram
        pair = pair + torch.triu(torch.full_like(pair, float("inf")))  # i > j only, no self pairs
        best = int(torch.argmin(pair))
        i, j = divmod(best, pair.shape[1])
        current = float((own - self.contribution[near, k]).pow(2).sum())
        if float(own.pow(2).sum() + pair[i, j]) > 0.25 * min(current, float(own.pow(2).sum() + single.min())):
            return False
        two = refine_positions(scene, pts.position[near], pts.normal[near], own, self.light(sites[[i, j]], plane.repeat(2)),
                               samples_per_side=self.p.samples_per_side, iterations=20, max_shift=spacing)
        ea, eb = (self.simulate(two.position[m], plane) for m in range(2))
        self.residual = self.residual + self.contribution[:, k] - ea
        self.position[k], self.contribution[:, k] = two.position[0], ea
        self.accept(two.position[1], plane, self.strength[k], eb)
        return True

    def refit(self, k: int) -> None:
        """Re-locate light k on votes of the points it lights, with its own light added back to the
        residual: once its neighbours are subtracted, those votes meet where it really is."""
        own = self.residual + self.contribution[:, k]
        near = self.contribution[:, k] > 0.2 * self.contribution[:, k].max()
        allowed = torch.zeros(self.scene.num_planes, dtype=torch.bool, device=own.device)
        allowed[self.plane[k]] = True
        peaks = self.peaks(self.vote(own, near, allowed), threshold=1e-6)
        if len(peaks) == 0:
            return
        d = (peaks.position - self.position[k]).norm(dim=1)
        best = int(torch.argmin(d))
        if float(d[best]) > self.p.refit_radius:
            return
        new_e = self.simulate(peaks.position[best], self.plane[k])
        self.residual = own - new_e
        self.position[k] = peaks.position[best]
        self.contribution[:, k] = new_e


def locate(scene, target, power: float, *, progress: bool | None = None, **options) -> LocateResult:
    """Finds standard lights that give ``scene`` the ``target`` irradiance.

    Args:
        scene: a :class:`torchlight.Scene` (add mid-air planes first for pendant lights).
        target: a :class:`torchlight.Target`.
        power: the standard light's power Φ (W).
        progress: tqdm bars (default: on long work).
        **options: fields of :class:`LocateParams` (``density``, ``threshold``, ``passes``, ``seed``, ...).

    Returns:
        a :class:`LocateResult`.
    """
    params = LocateParams(power=power, **options)
    params.validate()
    timings = {}
    t0 = time.perf_counter()
    position, normal, plane, area = sample_surface(scene, density=params.density, seed=params.seed)
    timings["sampling"] = time.perf_counter() - t0
    t = time.perf_counter()
    points = VotePoints(position, normal, plane, target.at(position, normal).float().to(position.device), area)
    timings["target lookup"] = time.perf_counter() - t
    if float(points.irradiance.max()) <= 0:
        raise TorchlightError("the target is dark everywhere (no vote point has E > 0): nothing to light")
    run = _Pipeline(scene, points, params, progress)
    everyone = torch.ones(len(points), dtype=torch.bool, device=scene.device)

    t = time.perf_counter()
    first_votes = run.vote(run.target, everyone)
    first = run.peaks(first_votes, threshold=0.0)
    first_pass = timings["sampling"] + time.perf_counter() - t  # the paper's figure: one vote distribution
    if len(first) == 0:
        raise TorchlightError("no vote cluster at all: no plane can hold a light of this power that gives the "
                              "target (is the power far too small, or the target far too bright?)")
    threshold = params.threshold * float(first.strength[0]) if params.threshold < 1 else params.threshold
    history = []
    last_votes = first_votes
    if params.passes == 1:
        chosen = first.subset(first.strength >= threshold)
        chosen = chosen.subset(torch.arange(min(len(chosen), params.max_lights)))
        for k in range(len(chosen)):
            run.accept(chosen.position[k], chosen.plane[k], chosen.strength[k], run.simulate(chosen.position[k], chosen.plane[k]))
        history.append({"pass": 1, "peaks": len(chosen), "accepted": len(chosen)})
    else:
        peaks = first
        t = time.perf_counter()
        voting_before = sum(run.stats.seconds.values()) + run.timings["extraction"]
        for number in range(1, params.passes + 1):
            if number > 1:
                for k in range(len(run.position)):  # re-fit every light on its local votes
                    run.refit(k)
                last_votes = run.vote(run.residual, run.residual > params.residual_floor * run.target)
                peaks = run.peaks(last_votes, threshold=threshold)
            accepted_now, rejected = [], 0
            for k in range(len(peaks)):
                if len(run.position) >= params.max_lights or float(peaks.strength[k]) < threshold:
                    break
                if rejected >= params.max_rejections:
                    break  # the rest are weaker still; the next pass votes on what is left
                pos = peaks.position[k]
                if len(run.position) and float((run.position - pos).norm(dim=1).min()) < params.merge_radius:
                    continue  # an existing light seen again
                if any(float((pos - q).norm()) < params.min_separation for q in accepted_now):
                    continue  # let the next pass, on the residual, decide
                if run.consistent(pos, peaks.plane[k]):
                    run.accept(pos, peaks.plane[k], peaks.strength[k], run.simulate(pos, peaks.plane[k]))
                    accepted_now.append(pos)
                    rejected = 0
                else:
                    rejected += 1
            if not accepted_now:  # before giving up, split lights that explain too little around them
                split = [k for k in range(len(run.position)) if len(run.position) < params.max_lights
                         and run.under_explained(k) > params.split_above and run.try_split(k)]
                accepted_now.extend(split)
            history.append({"pass": number, "peaks": len(peaks), "accepted": len(accepted_now)})
            if not accepted_now:
                break
        # What the passes cost beyond voting and extraction (counted in their own stages): simulating
        # candidate lights, re-fitting, splitting.
        voting_after = sum(run.stats.seconds.values()) + run.timings["extraction"]
        timings["residual passes"] = time.perf_counter() - t - (voting_after - voting_before)
    timings["extraction"] = run.timings["extraction"]

    lights = _lights_from(run.position, run.plane, scene, params.power, params.light_size, run.strength)
    t = time.perf_counter()
    if params.refine and len(lights):
        for _ in range(3):  # visibility is held fixed per round: recompute it while lights still move
            before = lights.position
            lights = refine_positions(scene, points.position, points.normal, points.irradiance, lights,
                                      samples_per_side=params.samples_per_side)
            if float((lights.position - before).norm(dim=1).max()) < 0.05:
                break
    timings["refinement"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    for name, seconds in run.stats.seconds.items():
        timings[name] = seconds
    model = irradiance(points.position, points.normal, lights, scene=scene, samples_per_side=params.samples_per_side) \
        if len(lights) else torch.zeros_like(points.irradiance)
    error = float((model - points.irradiance).norm() / points.irradiance.norm().clamp_min(1e-30))
    stats = {"vote_points": len(points), "voting_points": int((points.irradiance > run.floor).sum()),
             "pairs": run.stats.pairs, "candidates": run.stats.candidates, "rays": run.stats.rays,
             "passes": len(history), "first_pass_seconds": first_pass}
    return LocateResult(lights=lights, votes=first_votes, last_votes=last_votes, params=params, timings=timings,
                        stats=stats, passes=history, forward_error=error, vote_points=points)


def refine_positions(scene, points: torch.Tensor, normals: torch.Tensor, values: torch.Tensor, lights: Lights, *,
                     samples_per_side: int = 3, iterations: int = 10, max_shift: float = 0.5) -> Lights:
    """Joint least squares: moves every light within its plane (at most ``max_shift`` m) so the simulated
    irradiance at ``points`` ``[N, 3]`` (normals ``[N, 3]``) best matches ``values`` ``[N]``.

    Levenberg–Marquardt on the forward model, visibility held at the start positions, over the
    (point, light) pairs that see each other. A light's two in-plane shifts move only its own
    contribution, so giving every pair its own copy of the shift makes one autograd backward pass
    return the whole Jacobian.
    """
    planes = scene.planes
    visible = visibility(scene, points, normals, lights, samples_per_side=samples_per_side)
    pn, pl = torch.nonzero(visible.any(-1), as_tuple=True)  # the P pairs that see each other
    if len(pn) == 0:
        return lights
    vis = visible[pn, pl]  # [P, K]
    start = lights.position.detach()
    count, n = len(lights), len(values)
    u, v = planes.u[lights.plane][pl], planes.v[lights.plane][pl]  # [P, 3]
    unit = Lights(torch.zeros_like(start), lights.normal, lights.power, torch.ones_like(lights.size))
    offsets, weights = light_sample_points(unit, samples_per_side)
    nodes = (start[:, None] + lights.size[:, None, None] * offsets)[pl]  # [P, K, 3] at the start positions
    receiver, receiver_n = points[pn][:, None, :], normals[pn][:, None, :]
    emitter_n, power = lights.normal[pl][:, None, :], lights.power[pl]

    def pair_irradiance(shift):  # per pair shift [P, 2] -> [P]
        moved = nodes + (shift[:, :1] * u + shift[:, 1:] * v)[:, None, :]
        return (transfer(moved - receiver, receiver_n, emitter_n) * weights * vis).sum(-1) * power

    def residual_of(shift):  # shift [L, 2] -> [N]
        return torch.zeros(n, dtype=values.dtype, device=values.device).index_add_(
            0, pn, pair_irradiance(shift[pl])) - values

    shift = torch.zeros(count, 2, dtype=start.dtype, device=start.device)
    damping = 1e-3
    residual = residual_of(shift)
    for _ in range(iterations):
        per_pair = shift[pl].detach().requires_grad_(True)
        (grad,) = torch.autograd.grad(pair_irradiance(per_pair).sum(), per_pair)  # [P, 2]: d E_pair / d shift
        J = torch.zeros(n, count, 2, dtype=torch.float64, device=values.device)
        J[pn, pl] = grad.double()
        J = J.reshape(n, 2 * count)
        A, g = J.T @ J, J.T @ residual.double()
        A = A + damping * torch.diag(A.diagonal().clamp_min(1e-12))
        step = torch.linalg.solve(A, -g).reshape(count, 2).to(shift)
        trial = (shift + step).clamp(-max_shift, max_shift)
        with torch.no_grad():
            trial_residual = residual_of(trial)
        old, new = float(residual.norm()), float(trial_residual.norm())
        if new < old:
            shift, residual, damping = trial, trial_residual, damping / 3
            if old - new < 1e-4 * old or float(step.abs().max()) < 1e-5:
                break  # converged: the last step changed the fit by less than 0.01 %
        else:
            damping *= 4
    position = start + shift[:, :1] * planes.u[lights.plane] + shift[:, 1:] * planes.v[lights.plane]
    return Lights(position, lights.normal, lights.power, lights.size, votes=lights.votes, plane=lights.plane,
                  midair=lights.midair)

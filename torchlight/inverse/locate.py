"""The inverse pipeline: where must standard lights go so the scene receives the target?

1. Vote points (Poisson disc) carry the target E_s.
2. Every vote point votes for the texels on its iso-irradiance contour (:mod:`torchlight.inverse.voting`).
3. Peaks of the vote atlas are lights (:mod:`torchlight.inverse.extract`).
4. Many lights (DESIGN.md §2.6): accept the strongest peak whose light is consistent with the residual
   target (it must not over-explain it), subtract its simulated light, re-fit earlier lights on local
   votes, vote again on the residual; stop when no peak is strong enough.
5. Lights of different power (``fit_power``): a candidate too bright for the standard power is judged
   at the power that fits it, after every pass all powers are fitted by non-negative least squares, a
   light re-fits on votes cast at its own power, and lights whose power fits to about zero are dropped.
6. Refine all lights jointly: least squares on the target through the forward model (autograd,
   visibility held fixed), each light moving within its plane and, with ``fit_power``, scaling its power.

``passes=1`` is the paper's single pass: every peak above the threshold is a light.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import torch

from torchlight.forward.direct import irradiance, light_sample_points, transfer, visibility
from torchlight.errors import TorchlightError
from torchlight.inverse.extract import Peaks, find_peaks, merge_peaks, smooth_votes
from torchlight.forward.lights import DEFAULT_SIZE, Lights
from torchlight.inverse.powers import nonnegative_least_squares
from torchlight.inverse.sampling import VotePoints, sample_surface
from torchlight.inverse.voting import VoteStats, cast_votes

CONTOUR_MODES = ("exact", "ellipse", "ellipse-fit")  # the vote op's drawing modes (ops.CONTOURS less "cull")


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
    power_choice: dict | None = None


def _lights_from(positions, peaks_plane, scene, power, size, votes) -> Lights:
    """Lights on their planes; ``power`` a number (W) or ``[L]`` per light."""
    planes = scene.planes
    count = positions.shape[0]
    power = torch.as_tensor(power, dtype=positions.dtype, device=positions.device).expand(count).clone()
    return Lights(position=positions, normal=planes.normal[peaks_plane], power=power,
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
        self.scale = torch.zeros(0, device=scene.device)  # [L] each light's power over the standard power
        self.contribution = torch.zeros(len(points), 0, device=scene.device)  # [S, L] at the standard power
        self.stats = VoteStats()
        self.timings = {"residual passes": 0.0, "extraction": 0.0}
        # A candidate light is judged on the vote points it could give over 5 % of the brightest target
        # even unshadowed and face on: power / (π r²) >= 0.05 · max E, i.e. within this radius.
        self.reach = math.sqrt(params.power / (math.pi * 0.05 * max(float(self.target.max()), 1e-30)))

    def light(self, position, plane) -> Lights:
        """Standard lights at ``position [N, 3]`` on ``plane [N]``."""
        n = position.shape[0]
        return _lights_from(position, plane, self.scene, self.p.power, self.p.light_size,
                            torch.zeros(n, device=position.device))

    def simulate(self, position, plane) -> torch.Tensor:
        """``[S]`` irradiance of one standard light at the vote points (area form, shadows)."""
        return irradiance(self.points.position, self.points.normal, self.light(position[None], plane[None]),
                          scene=self.scene, samples_per_side=self.p.samples_per_side, progress=False)

    def consistent(self, position, plane, dimmer: bool = False) -> float | None:
        """The power (over the standard power) at which a candidate light alone does not over-explain the
        residual, not in total nor at too many points; None if there is none. Judged on the point form, at
        the vote points within its reach: at the standard power, then (``dimmer``) at the most the
        residual allows."""
        pts = self.points
        k = torch.nonzero((pts.position - position).norm(dim=1) < self.reach)[:, 0]
        light_e = irradiance(pts.position[k], pts.normal[k], self.light(position[None], plane[None]), scene=self.scene,
                             samples_per_side=1, progress=False)
        residual, target = self.residual[k], self.target[k]
        lit = light_e > 0.05 * light_e.max()
        if not lit.any():
            return None
        slack = self.p.over_tolerance * target + 0.01 * float(self.target.max())
        energy = 1.1 * float(residual.clamp_min(0).sum())  # the most light it may give within its reach

        def passes(scale: float) -> bool:
            over = (scale * light_e > residual + slack) & lit
            return scale * float(light_e.sum()) <= energy and float(over.sum()) <= self.p.over_fraction * float(lit.sum())

        if passes(1.0):
            return 1.0
        if not dimmer:
            return None
        # The largest scale that over-explains at most over_fraction of the lit points and stays within the
        # energy, capped by the least-squares fit of the residual it lights.
        ratio = ((residual + slack) / light_e)[lit]
        fit = float((light_e * residual.clamp_min(0))[lit].sum() / light_e[lit].pow(2).sum())
        scale = 0.999 * min(float(torch.quantile(ratio, self.p.over_fraction)), energy / float(light_e.sum()), fit)
        return scale if scale >= self.p.drop_power and passes(scale) else None

    def vote(self, values, weights_mask, allowed_planes=None, scale: float = 1.0):
        """Vote atlas of the points in ``weights_mask`` with target ``values``, for lights of ``scale`` times
        the standard power."""
        pts = self.points
        active = weights_mask & (values > self.floor)
        votes, stats = cast_votes(self.scene, pts.position[active], pts.normal[active], pts.plane[active], values[active],
                                  power=scale * self.p.power, contour=self.p.contour, allowed_planes=allowed_planes,
                                  progress=self.progress)
        self.stats.add(stats)
        return votes

    def peaks(self, votes, threshold, volume: bool = True) -> Peaks:
        t = time.perf_counter()
        found = find_peaks(self.scene, smooth_votes(votes, self.scene.atlas.mask), threshold=threshold, volume=volume)
        peaks = merge_peaks(found, self.p.merge_radius) if volume else found
        self.timings["extraction"] += time.perf_counter() - t
        return peaks

    def judge(self, peaks: Peaks, threshold: float, dimmer: bool = False) -> list:
        """Accepts the peaks, strongest first, whose lights are consistent with the residual (``dimmer``:
        also at less than the standard power); returns the accepted positions."""
        accepted, rejected = [], 0
        for k in range(len(peaks)):
            if len(self.position) >= self.p.max_lights or float(peaks.strength[k]) < threshold:
                break
            if rejected >= self.p.max_rejections:
                break  # the rest are weaker still; the next pass votes on what is left
            pos = peaks.position[k]
            if len(self.position) and float((self.position - pos).norm(dim=1).min()) < self.p.merge_radius:
                continue  # an existing light seen again
            if any(float((pos - q).norm()) < self.p.min_separation for q in accepted):
                continue  # let the next pass, on the residual, decide
            scale = self.consistent(pos, peaks.plane[k], dimmer)
            if scale is None:
                rejected += 1
                continue
            self.accept(pos, peaks.plane[k], peaks.strength[k], self.simulate(pos, peaks.plane[k]), scale)
            accepted.append(pos)
            rejected = 0
        return accepted

    def accept(self, position, plane, strength, light_e, scale: float = 1.0) -> None:
        """Adds a light of ``scale`` times the standard power; ``light_e [S]`` its light at the standard power."""
        self.position = torch.cat([self.position, position[None]])
        self.plane = torch.cat([self.plane, plane[None]])
        self.strength = torch.cat([self.strength, strength[None]])
        self.scale = torch.cat([self.scale, self.scale.new_tensor([scale])])
        self.contribution = torch.cat([self.contribution, light_e[:, None]], 1)
        self.residual = self.residual - scale * light_e

    def light_of(self, k: int) -> torch.Tensor:
        """``[S]`` light k gives the vote points, at its own power."""
        return self.scale[k] * self.contribution[:, k]

    def fit_powers(self, upper: float | None = None) -> None:
        """All powers by non-negative least squares on the target, each at most ``upper`` times the
        standard power; drops lights that fit to about zero."""
        if not self.p.fit_power or len(self.position) == 0:
            return
        self.scale = nonnegative_least_squares(self.contribution, self.target, upper)
        keep = self.scale >= self.p.drop_power
        self.position, self.plane, self.strength = self.position[keep], self.plane[keep], self.strength[keep]
        self.scale, self.contribution = self.scale[keep], self.contribution[:, keep]
        self.residual = self.target - self.contribution @ self.scale

    def near(self, k: int) -> torch.Tensor:
        """``[S]`` bool: the vote points light k lights well (over 20 % of its maximum)."""
        e = self.contribution[:, k]
        return e > 0.2 * e.max()

    def under_explained(self, k: int) -> float:
        """How much target is left unexplained where light k shines, relative to what it gives there."""
        near = self.near(k)
        return float(self.residual[near].clamp_min(0).sum() / self.light_of(k)[near].sum().clamp_min(1e-30))

    def try_split(self, k: int, radius: float = 2.0, spacing: float = 0.25) -> bool:
        """Fig. 7's overlap problem: two lights close together vote like one light near them. If the
        target around light k stays under-explained, search all pairs of positions on a grid around it
        (its plane, ``spacing`` m, within ``radius`` m) for the pair that best explains the target there,
        by least squares through the forward model; keep it if it explains the neighbourhood far better
        than one light does. With ``fit_power`` the pair's powers are fitted too, and one light brighter
        than the standard is the other explanation: if it is the better one, light k gets that power.
        Returns whether anything changed."""
        scene, pts, atlas = self.scene, self.points, self.scene.atlas
        plane = self.plane[k]
        near = self.near(k)
        own = (self.residual + self.light_of(k))[near]
        own_sq = float(own.pow(2).sum())
        stride = max(1, round(spacing / atlas.texel))
        ij = atlas.texel_ij
        grid = (atlas.texel_plane == plane) & atlas.mask & (ij[..., 0] % stride == 0) & (ij[..., 1] % stride == 0)
        sites = atlas.centre[grid]
        sites = sites[(sites - self.position[k]).norm(dim=1) < radius]
        if len(sites) < 2:
            return False
        lights = self.light(sites, plane.repeat(len(sites)))
        A = irradiance(pts.position[near], pts.normal[near], lights, scene=scene, samples_per_side=self.p.samples_per_side,
                       penumbra_samples_per_side=0, per_light=True, progress=False).double()  # [N, C]
        gram, b = A.T @ A, A.T @ own.double()
        d = gram.diagonal()
        if self.p.fit_power:  # each pair's powers by least squares (2 x 2 normal equations, all pairs at once)
            det = (d[:, None] * d[None, :] - gram.pow(2)).clamp_min(1e-30)
            sa, sb = (d[None, :] * b[:, None] - gram * b[None, :]) / det, (d[:, None] * b[None, :] - gram * b[:, None]) / det
            pair = -(sa * b[:, None] + sb * b[None, :])  # ||own - sa A_i - sb A_j||² - |own|²
            pair = pair.masked_fill((sa < self.p.drop_power) | (sb < self.p.drop_power), float("inf"))
            one = -(b.clamp_min(0).pow(2) / d.clamp_min(1e-30))  # one light of fitted power, per site
        else:  # ||own - A_i - A_j||² - |own|² = -2 b_i - 2 b_j + G_ii + G_jj + 2 G_ij
            single = d - 2 * b
            pair = single[:, None] + single[None, :] + 2 * gram
            one = single
        pair = pair + torch.triu(torch.full_like(pair, float("inf")))  # i > j only, no self pairs
        best = int(torch.argmin(pair))
        i, j = divmod(best, pair.shape[1])
        current = float((own - self.light_of(k)[near]).pow(2).sum())
        one_best = own_sq + float(one.min())
        if own_sq + float(pair[i, j]) > 0.25 * min(current, one_best):
            if not self.p.fit_power:
                return False
            # No pair: is light k itself brighter than the standard? Its own power by least squares.
            e = self.contribution[near, k].double()
            fitted = float((e * own.double()).sum() / e.pow(2).sum().clamp_min(1e-30))
            if fitted <= float(self.scale[k]) * 1.05 or own_sq - fitted ** 2 * float(e.pow(2).sum()) > 0.5 * current:
                return False
            self.residual = self.residual + (float(self.scale[k]) - fitted) * self.contribution[:, k]
            self.scale[k] = fitted
            return True
        start = self.light(sites[[i, j]], plane.repeat(2))
        if self.p.fit_power:
            start.power = start.power * torch.tensor([float(sa[i, j]), float(sb[i, j])]).to(start.power)
        two = refine_positions(scene, pts.position[near], pts.normal[near], own, start, fit_power=self.p.fit_power,
                               samples_per_side=self.p.samples_per_side, iterations=20, max_shift=spacing)
        scale = (two.power / self.p.power).tolist()
        ea, eb = (self.simulate(two.position[m], plane) for m in range(2))
        self.residual = self.residual + self.light_of(k) - scale[0] * ea
        self.position[k], self.contribution[:, k], self.scale[k] = two.position[0], ea, scale[0]
        self.accept(two.position[1], plane, self.strength[k], eb, scale[1])
        return True

    def refit(self, k: int) -> None:
        """Re-locate light k on votes of the points it lights, cast at its own power, with its own light
        added back to the residual: once its neighbours are subtracted, those votes meet where it is."""
        scale = float(self.scale[k])
        own = self.residual + self.light_of(k)
        near = self.near(k)
        allowed = torch.zeros(self.scene.num_planes, dtype=torch.bool, device=own.device)
        stack = self.scene.stack_of(int(self.plane[k]))
        allowed[stack or self.plane[k]] = True  # a stack: any of its heights
        peaks = self.peaks(self.vote(own, near, allowed, scale=scale), threshold=1e-6, volume=stack is None)
        if len(peaks) == 0:
            return
        d = (peaks.position - self.position[k]).norm(dim=1)
        if stack is None:
            best = int(torch.argmin(d))
            if float(d[best]) > self.p.refit_radius:
                return
            new_e = self.simulate(peaks.position[best], peaks.plane[best])
        else:  # on each slice the nearest peak; keep the one whose light best explains the points near k
            best, new_e, error = None, None, float("inf")
            for plane in stack:
                on = torch.nonzero((peaks.plane == plane) & (d <= self.p.refit_radius))[:, 0]
                if len(on) == 0:
                    continue
                m = int(on[torch.argmin(d[on])])
                e = self.simulate(peaks.position[m], peaks.plane[m])
                fit = float((e[near] * own[near]).sum() / e[near].pow(2).sum().clamp_min(1e-30))
                err = float((own[near] - max(fit, 0.0) * e[near]).pow(2).sum())
                if err < error:
                    best, new_e, error = m, e, err
            if best is None:
                return
        self.residual = own - scale * new_e
        self.position[k], self.plane[k] = peaks.position[best], peaks.plane[best]
        self.contribution[:, k] = new_e


def locate(scene, target, power: float | None = None, *, progress: bool | None = None,
           vote_points: VotePoints | None = None, **options) -> LocateResult:
    """Finds standard lights that give ``scene`` the ``target`` irradiance.

    Args:
        scene: a :class:`torchlight.Scene` (add mid-air planes first for pendant lights).
        target: a :class:`torchlight.Target`.
        power: the standard light's power Φ (W); None chooses it
            (:func:`torchlight.inverse.standard_power.choose_power`, reported in ``power_choice``).
        progress: tqdm bars (default: on long work).
        vote_points: the vote points of an earlier run on the same scene and target (same density and
            seed), to skip sampling and the target lookup.
        **options: fields of :class:`LocateParams` (``density``, ``threshold``, ``passes``, ``seed``, ...).

    Returns:
        a :class:`LocateResult`.
    """
    if power is None:
        from torchlight.inverse.standard_power import choose_power

        return choose_power(scene, target, progress=progress, **options).result
    params = LocateParams(power=power, **options)
    params.validate()
    timings = {}
    t0 = time.perf_counter()
    if vote_points is None:
        vote_points = sample_vote_points(scene, target, params.density, params.seed, timings)
    else:
        timings["sampling"] = timings["target lookup"] = 0.0
    points = VotePoints(vote_points.position, vote_points.normal, vote_points.plane, vote_points.irradiance.clone(),
                        vote_points.area)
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
        run.fit_powers()
        history.append({"pass": 1, "peaks": len(chosen), "accepted": len(chosen)})
    else:
        peaks = first
        t = time.perf_counter()
        voting_before = sum(run.stats.seconds.values()) + run.timings["extraction"]
        for number in range(1, params.passes + 1):
            if number > 1:
                run.fit_powers(upper=1.0)  # brighter than the standard only where one light explains it best
                for k in range(len(run.position)):  # re-fit every light on its local votes
                    run.refit(k)
                last_votes = run.vote(run.residual, run.residual > params.residual_floor * run.target)
                peaks = run.peaks(last_votes, threshold=threshold)
            accepted_now = run.judge(peaks, threshold)
            if not accepted_now:  # before giving up, split lights that explain too little around them
                split = [k for k in range(len(run.position)) if len(run.position) < params.max_lights
                         and run.under_explained(k) > params.split_above and run.try_split(k)]
                accepted_now.extend(split)
            if not accepted_now and params.fit_power:  # then lights dimmer than the standard one
                accepted_now = run.judge(peaks, threshold, dimmer=True)
            history.append({"pass": number, "peaks": len(peaks), "accepted": len(accepted_now)})
            if not accepted_now:
                break
        run.fit_powers()
        # What the passes cost beyond voting and extraction (counted in their own stages): simulating
        # candidate lights, re-fitting, splitting.
        voting_after = sum(run.stats.seconds.values()) + run.timings["extraction"]
        timings["residual passes"] = time.perf_counter() - t - (voting_after - voting_before)
    timings["extraction"] = run.timings["extraction"]

    lights = _lights_from(run.position, run.plane, scene, params.power * run.scale, params.light_size, run.strength)
    t = time.perf_counter()
    if params.refine and len(lights):
        lights = _refine(scene, points, lights, params)
        while len(lights) > 1:  # does every light stand above the target's noise?
            ratio, share = significance(scene, points, lights, params.samples_per_side)
            # Under a poor fit every light looks unimportant next to the error: only small ones can go.
            weak = (ratio < params.min_significance) & (share < params.noise_share)
            if not bool(weak.any()):
                break
            worst = int(torch.where(weak, ratio, torch.full_like(ratio, float("inf"))).argmin())
            lights = _refine(scene, points, lights.subset(torch.arange(len(lights)) != worst), params)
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


def _refine(scene, points: VotePoints, lights: Lights, params: LocateParams) -> Lights:
    """Rounds of :func:`refine_positions` (visibility is held per round, so recomputed while lights still
    move), dropping lights whose power fits to about zero and merging lights drawn together."""
    for _ in range(4):
        before = lights
        stacked = torch.tensor([scene.stack_of(int(p)) is not None for p in lights.plane], dtype=torch.bool)
        lights = refine_positions(scene, points.position, points.normal, points.irradiance, lights,
                                  samples_per_side=params.samples_per_side, fit_power=params.fit_power,
                                  free_height=stacked)
        lights = _nearest_slices(scene, lights)
        keep = lights.power >= params.drop_power * params.power
        if not bool(keep.all()):  # a light the others made redundant
            lights = lights.subset(keep)
            continue
        merged = merge_close_lights(lights, params.merge_radius, scene)
        if len(merged) < len(lights):  # two lights drawn together are one brighter light
            lights = merged
            continue
        moved = float((lights.position - before.position).norm(dim=1).max())
        rescaled = float((lights.power / before.power - 1).abs().max())
        if moved < 0.05 and rescaled < 0.05:
            break
    return lights


def _nearest_slices(scene, lights: Lights) -> Lights:
    """Lights in a mid-air stack, moved in height by the refinement, name the slice nearest to them."""
    plane = lights.plane.clone()
    for k in range(len(lights)):
        stack = scene.stack_of(int(plane[k]))
        if stack is not None:
            origins = scene.planes.origin[stack]
            height = ((lights.position[k] - origins) * scene.planes.normal[stack]).sum(1).abs()
            plane[k] = stack[int(torch.argmin(height))]
    return replace(lights, plane=plane)


def sample_vote_points(scene, target, density: float, seed: int, timings: dict | None = None) -> VotePoints:
    """Poisson-disc vote points (``density`` per m²) carrying the target; stage seconds into ``timings``."""
    timings = {} if timings is None else timings
    t = time.perf_counter()
    position, normal, plane, area = sample_surface(scene, density=density, seed=seed)
    timings["sampling"] = time.perf_counter() - t
    t = time.perf_counter()
    points = VotePoints(position, normal, plane, target.at(position, normal).float().to(position.device), area)
    timings["target lookup"] = time.perf_counter() - t
    return points


def significance(scene, points: VotePoints, lights: Lights, samples_per_side: int = 3) -> tuple[torch.Tensor, torch.Tensor]:
    """How much each light matters, around it (the vote points it gives over 20 % of its maximum):
    ``[L]`` the fit's RMS error without it over the error with all lights, and ``[L]`` its share of the
    target there (RMS over RMS). A light that explains light no other does leaves a hole (a large
    ratio); one that only soaks up noise in the target (interpolation, a simulator's own noise) changes
    little (a ratio near 1) and gives a small share."""
    each = irradiance(points.position, points.normal, lights, scene=scene, samples_per_side=samples_per_side,
                      per_light=True, progress=False)  # [S, L]
    residual = each.sum(1) - points.irradiance
    ratio, share = torch.empty(len(lights)), torch.empty(len(lights))
    for k in range(len(lights)):
        near = each[:, k] > 0.2 * each[:, k].max()
        ratio[k] = (residual[near] - each[near, k]).norm() / residual[near].norm().clamp_min(1e-30)
        share[k] = each[near, k].norm() / points.irradiance[near].norm().clamp_min(1e-30)
    return ratio, share


def merge_close_lights(lights: Lights, radius: float, scene=None) -> Lights:
    """Lights on the same plane (or the same mid-air stack of ``scene``) closer than ``radius`` m become
    one: powers summed, placed at their power-weighted mean."""
    position, power, keep = lights.position.clone(), lights.power.clone(), torch.ones(len(lights), dtype=torch.bool)
    # A stack is one group, named by its lowest plane.
    group = [min((scene.stack_of(int(p)) if scene is not None else None) or [int(p)]) for p in lights.plane]
    for a in range(len(lights)):
        for b in range(a + 1, len(lights)):
            if keep[a] and keep[b] and group[a] == group[b] and float((position[a] - position[b]).norm()) < radius:
                position[a] = (power[a] * position[a] + power[b] * position[b]) / (power[a] + power[b])
                power[a] = power[a] + power[b]
                keep[b] = False
    return replace(lights, position=position, power=power).subset(keep.to(position.device))


def refine_positions(scene, points: torch.Tensor, normals: torch.Tensor, values: torch.Tensor, lights: Lights, *,
                     samples_per_side: int = 3, iterations: int = 10, max_shift: float = 0.5,
                     fit_power: bool = False, free_height: torch.Tensor | None = None) -> Lights:
    """Joint least squares: moves every light within its plane (at most ``max_shift`` m; along its
    normal too where ``free_height [L]`` is True, for a light in a mid-air stack), and with ``fit_power``
    scales its power, so the simulated irradiance at ``points`` ``[N, 3]`` (normals ``[N, 3]``) best
    matches ``values`` ``[N]``.

    Levenberg–Marquardt on the forward model, visibility held at the start positions, over the
    (point, light) pairs that see each other. A light's parameters (two in-plane shifts, one along its
    normal, the log of its power's scale) change only its own contribution, so giving every pair its own
    copy of them makes one autograd backward pass return the whole Jacobian.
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
    height = torch.zeros(count, dtype=start.dtype, device=start.device) if free_height is None \
        else free_height.to(start.device, start.dtype)
    heights = bool(height.any())
    normal_shift = (lights.normal * height[:, None])[pl]  # [P, 3], zero where the height is held

    def pair_irradiance(shift):  # per pair (shift u, shift v, shift along n, log scale) [P, 4] -> [P]
        moved = nodes + (shift[:, :1] * u + shift[:, 1:2] * v + shift[:, 2:3] * normal_shift)[:, None, :]
        e = (transfer(moved - receiver, receiver_n, emitter_n) * weights * vis).sum(-1) * power
        return e * torch.exp(shift[:, 3])

    def residual_of(shift):  # shift [L, 4] -> [N]
        return torch.zeros(n, dtype=values.dtype, device=values.device).index_add_(
            0, pn, pair_irradiance(shift[pl])) - values

    # The parameters that move: in-plane shifts always, the height and the power when asked.
    active = [0, 1] + ([2] if heights else []) + ([3] if fit_power else [])
    dims = len(active)
    shift = torch.zeros(count, 4, dtype=start.dtype, device=start.device)
    # Bounds: shifts within max_shift, powers between 1/64 and 16 times the start.
    low = torch.tensor([-max_shift, -max_shift, -max_shift, math.log(1 / 64)], dtype=start.dtype, device=start.device)
    high = torch.tensor([max_shift, max_shift, max_shift, math.log(16)], dtype=start.dtype, device=start.device)
    damping = 1e-3
    residual = residual_of(shift)
    for _ in range(iterations):
        per_pair = shift[pl].detach().requires_grad_(True)
        (grad,) = torch.autograd.grad(pair_irradiance(per_pair).sum(), per_pair)  # [P, 4]: d E_pair / d param
        J = torch.zeros(n, count, dims, dtype=torch.float64, device=values.device)
        J[pn, pl] = grad[:, active].double()
        J = J.reshape(n, dims * count)
        A, g = J.T @ J, J.T @ residual.double()
        A = A + damping * torch.diag(A.diagonal().clamp_min(1e-12))
        step = torch.zeros_like(shift)
        step[:, active] = torch.linalg.solve(A, -g).reshape(count, dims).to(shift)
        trial = torch.maximum(torch.minimum(shift + step, high), low)
        with torch.no_grad():
            trial_residual = residual_of(trial)
        old, new = float(residual.norm()), float(trial_residual.norm())
        if new < old:
            shift, residual, damping = trial, trial_residual, damping / 3
            if old - new < 1e-4 * old or float(step.abs().max()) < 1e-5:
                break  # converged: the last step changed the fit by less than 0.01 %
        else:
            damping *= 4
    position = start + shift[:, :1] * planes.u[lights.plane] + shift[:, 1:2] * planes.v[lights.plane] \
        + shift[:, 2:3] * height[:, None] * lights.normal
    return replace(lights, position=position, power=lights.power * torch.exp(shift[:, 3]))

"""Residual voting (docs/how-it-works.md, "Residual passes", paper §6.1.1): accept the strongest consistent peak, subtract its
light from the target, vote again on what is left.

One voting pass does not separate several lights: a point lit by several draws its one-light contour
too close to itself, mirror images on floors and walls reach 80 % of the true peaks, and where lights
overlap points are brighter than one light makes them. So: accept the strongest peak whose light is
consistent with the residual (it must not over-explain it), subtract its simulated light, re-fit earlier
lights (near what changed) on local votes, vote again on the residual; stop when no peak is strong
enough. Two lights close together vote like one (Fig. 7): a light whose neighbourhood stays
under-explained is tried as a pair.
Lights of different power: a candidate too bright for the standard power is judged at the power that
fits it, powers are fitted after every pass, a light re-fits on votes cast at its own power.

Everything here works on the vote points, with the intent's vote level as the target (its level, the
bound of a one-sided range); residuals are goal − model (positive: light still missing).
"""
from __future__ import annotations

import math
import time

import torch

from torchlight.forward.direct import irradiance, paired_irradiance
from torchlight.inverse.extract import Peaks, merge_peaks, vote_peaks
from torchlight.inverse.lightset import LightSet, peak_intensity, standard_lights
from torchlight.inverse.powers import intent_powers, power_cost
from torchlight.inverse.voting import VoteStats, cast_votes
from torchlight.progress import checkpoint


JUDGE_BATCH = 16  # peaks whose candidate lights are traced together
# On a target made by known lights a pass re-fits the lights within this many light radii
# (ResidualVoting.light_radius) of where the pass before added, moved, re-powered or dropped a light: every
# light in the second pass (the first added them all). What such a target leaves after a pass is the
# light of the lights it missed, near them; a light farther away shares little of it, and its refit (a
# vote and a simulation) moved it by micrometres (scripts/round_trip_seeds.py --seeds 0-9: the same
# table, 119 of 130 runs the same, all but one of the others within 0.03 mm). A painted intent's
# residual is everywhere (the paint no lights meet), so there every light is re-fitted each pass:
# without that, bench_intent's corridor ends 0.4 points better or worse from seed to seed.
REFIT_AROUND = 1.0


class ResidualVoting:
    """State of the voting passes of one locate run: vote points, mount, accepted lights, residual.

    Args:
        scene: the :class:`Scene`; points: its painted vote points; params: :class:`LocateParams`;
        mount: the :class:`Mount` votes may fall on; progress: tqdm bars; exact: the target was made by
        known lights (every point painted with a level), not painted by a designer.
    """

    def __init__(self, scene, points, params, mount, progress, exact: bool = True):
        self.scene, self.points, self.p, self.mount, self.progress = scene, points, params, mount, progress
        self.exact = exact  # a target made by known lights (painted everywhere), not a painted intent
        intent = points.intent
        self.target = points.irradiance  # [S] the vote level: what each point votes for
        # The most light a point may take before a candidate over-explains it: its level, else its maximum.
        self.ceiling = torch.where(torch.isnan(intent.level), intent.upper, intent.level).nan_to_num(float("inf"))
        self.floor = params.unlit_floor * float(self.target.max())
        self.set = LightSet.empty(len(points), scene.device)
        self.residual = self.target.clone()  # goal - model at the vote points
        self.stats = VoteStats()
        self.timings = {"residual passes": 0.0, "extraction": 0.0}
        # A candidate light is judged on the vote points it could give over 5 % of the brightest target
        # even unshadowed and face on: power · I₁max / r² >= 0.05 · max E (I₁max = 1/π for a Lambertian
        # square), i.e. within this radius.
        self.light_radius = math.sqrt(params.power * peak_intensity(params.luminaire)
                                      / (0.05 * max(float(self.target.max()), 1e-30)))  # m
        self.texel_mask = scene.atlas.mask & mount.texels

    # -- the forward model at the vote points ---------------------------------------------------------------
    def light(self, position, plane):
        """Standard lights at ``position [N, 3]`` on ``plane [N]``."""
        return standard_lights(self.scene, position, plane, self.p.power, self.p.light_size, luminaire=self.p.luminaire)

    def simulate(self, position, plane) -> torch.Tensor:
        """``[S]`` irradiance of one standard light at the vote points (area form, shadows)."""
        return irradiance(self.points.position, self.points.normal, self.light(position[None], plane[None]),
                          scene=self.scene, samples_per_side=self.p.samples_per_side, progress=False)

    def model(self) -> torch.Tensor:
        return self.set.model()

    def update_residual(self) -> None:
        self.residual = self.target - self.set.model()

    # -- judging candidates ---------------------------------------------------------------------------------
    def candidate_lights(self, position, plane) -> list:
        """For candidate lights at ``position [B, 3]`` on ``plane [B]``: per candidate, the vote points
        within its light radius (indices ``[n]``) and its light there at the standard power (point form, ``[n]``),
        all traced in one batch."""
        pts = self.points
        near = torch.cdist(position, pts.position) < self.light_radius  # [B, S]
        lights = self.light(position, plane)
        if lights.luminaire is None:  # only the pairs within the radius, each traced once
            pb, ps = torch.nonzero(near, as_tuple=True)
            light_e = paired_irradiance(self.scene, pts.position[ps], pts.normal[ps], lights.subset(pb), samples_per_side=1)
            split = torch.searchsorted(pb, torch.arange(len(position) + 1, device=pb.device)).tolist()
            return [(ps[split[b]:split[b + 1]], light_e[split[b]:split[b + 1]]) for b in range(len(position))]
        union = torch.nonzero(near.any(0))[:, 0]
        light_e = irradiance(pts.position[union], pts.normal[union], lights, scene=self.scene,
                             samples_per_side=1, per_light=True, progress=False)  # [U, B]
        return [(union[near[b, union]], light_e[near[b, union], b]) for b in range(len(position))]

    def consistent(self, position, plane, dimmer: bool = False, candidate=None) -> float | None:
        """The power (over the standard power) at which a candidate light alone does not over-explain the
        residual, not in total nor at too many points; None if there is none. Judged on the point form, at
        the vote points within its light radius: at the standard power, then (``dimmer``) at the most the
        residual allows. ``candidate``: its (points, light) from :meth:`candidate_lights`."""
        k, light_e = candidate if candidate is not None else self.candidate_lights(position[None], plane[None])[0]
        residual, target = self.residual[k], self.target[k]
        room = self.ceiling[k] - self.set.model()[k] if len(self.set) else self.ceiling[k]
        lit = light_e > 0.05 * light_e.max()
        if not lit.any():
            return None
        slack = self.p.over_tolerance * target + 0.01 * float(self.target.max())
        energy = 1.1 * float(residual.clamp_min(0).sum())  # the most light it may give within its radius

        def passes(scale: float) -> bool:
            over = (scale * light_e > room + slack) & lit
            return scale * float(light_e.sum()) <= energy and float(over.sum()) <= self.p.over_fraction * float(lit.sum())

        if passes(1.0):
            return 1.0
        if not dimmer:
            return None
        # The largest scale that over-explains at most over_fraction of the lit points and stays within the
        # energy, capped by the least-squares fit of the residual it lights.
        ratio = ((room + slack) / light_e)[lit]
        fit = float((light_e * residual.clamp_min(0))[lit].sum() / light_e[lit].pow(2).sum())
        scale = 0.999 * min(float(torch.quantile(ratio.clamp_max(1e30), self.p.over_fraction)),
                            energy / float(light_e.sum()), fit)
        return scale if scale >= self.p.drop_power and passes(scale) else None

    def vote(self, values, weights_mask, allowed_planes=None, scale: float = 1.0):
        """Vote atlas of the points in ``weights_mask`` with target ``values``, for lights of ``scale`` times
        the standard power, on the mount."""
        pts = self.points
        active = weights_mask & (values > self.floor)
        allowed = self.mount.planes if allowed_planes is None else allowed_planes & self.mount.planes
        votes, stats = cast_votes(self.scene, pts.position[active], pts.normal[active], pts.plane[active], values[active],
                                  power=scale * self.p.power, contour=self.p.contour, allowed_planes=allowed,
                                  texel_mask=self.texel_mask, progress=self.progress, luminaire=self.p.luminaire)
        self.stats.add(stats)
        return votes

    def peaks(self, votes, threshold, volume: bool = True) -> Peaks:
        t = time.perf_counter()
        found = vote_peaks(self.scene, votes, self.texel_mask, threshold=threshold, volume=volume,
                           stack_ends=not self.exact)
        peaks = merge_peaks(found, self.p.merge_radius) if volume else found
        self.timings["extraction"] += time.perf_counter() - t
        return peaks

    def judge(self, peaks: Peaks, threshold: float, dimmer: bool = False) -> list:
        """Accepts the peaks, strongest first, whose lights are consistent with the residual (``dimmer``:
        also at less than the standard power); returns the accepted positions."""
        accepted, rejected = [], 0
        traced: dict[int, tuple] = {}  # a candidate's own light does not change as others are accepted
        for k in range(len(peaks)):
            if len(self.set) >= self.p.max_lights or float(peaks.strength[k]) < threshold:
                break
            if rejected >= self.p.max_rejections:
                break  # the rest are weaker still; the next pass votes on what is left
            pos = peaks.position[k]
            if len(self.set) and float((self.set.position - pos).norm(dim=1).min()) < self.p.merge_radius:
                continue  # an existing light seen again
            if any(float((pos - q).norm()) < self.p.min_separation for q in accepted):
                continue  # let the next pass, on the residual, decide
            if k not in traced:  # trace this peak and the next ones above the threshold together
                batch = [j for j in range(k, min(len(peaks), k + JUDGE_BATCH)) if float(peaks.strength[j]) >= threshold]
                index = torch.tensor(batch, device=peaks.position.device)
                traced.update(zip(batch, self.candidate_lights(peaks.position[index], peaks.plane[index])))
            scale = self.consistent(pos, peaks.plane[k], dimmer, traced[k])
            if scale is None:
                rejected += 1
                continue
            self.accept(pos, peaks.plane[k], peaks.strength[k], self.simulate(pos, peaks.plane[k]), scale)
            accepted.append(pos)
            rejected = 0
        return accepted

    def accept(self, position, plane, strength, light_e, scale: float = 1.0) -> None:
        """Adds a light of ``scale`` times the standard power; ``light_e [S]`` its light at the standard power."""
        self.set.add(position, plane, strength, light_e, scale)
        self.residual = self.residual - scale * light_e

    def fit_powers(self, upper: float | None = None) -> torch.Tensor:
        """All powers by the intent's least squares at the vote points, each at most ``upper`` times the
        standard power; drops lights that fit to about zero. Returns where those stood: ``[D, 3]``."""
        if not self.p.fit_power or len(self.set) == 0:
            return self.set.position[:0]
        # Per unit scale, priced by the misfit before this fit.
        cost = power_cost(self.points.intent, self.points.area, self.p.power_cost, self.set.model()) * self.p.power
        self.set.scale = intent_powers(self.set.contribution, self.points.intent, self.points.area, upper, cost)
        kept = self.set.scale >= self.p.drop_power
        dropped = self.set.position[~kept]
        self.set.keep(kept)
        self.update_residual()
        return dropped

    # -- re-fitting and splitting ---------------------------------------------------------------------------
    def near(self, k: int) -> torch.Tensor:
        """``[S]`` bool: the vote points light k lights well (over 20 % of its maximum)."""
        e = self.set.contribution[:, k]
        return e > 0.2 * e.max()

    def under_explained(self, k: int) -> float:
        """How much target is left unexplained where light k shines, relative to what it gives there."""
        near = self.near(k)
        return float(self.residual[near].clamp_min(0).sum() / self.set.light_of(k)[near].sum().clamp_min(1e-30))

    def try_split(self, k: int, radius: float = 2.0, spacing: float = 0.25) -> bool:
        """Fig. 7's overlap problem: two lights close together vote like one light near them. If the
        target around light k stays under-explained, search all pairs of positions on a grid around it
        (its plane's mount, ``spacing`` m, within ``radius`` m) for the pair that best explains the target
        there, by least squares through the forward model; keep it if it explains the neighbourhood far
        better than one light does. With ``fit_power`` the pair's powers are fitted too, and one light
        brighter than the standard is the other explanation: if it is the better one, light k gets that
        power, unless two lights of the standard power explain it clearly better. Returns whether anything
        changed."""
        scene, pts, atlas, lights = self.scene, self.points, self.scene.atlas, self.set
        plane = lights.plane[k]
        near = self.near(k)
        own = (self.residual + lights.light_of(k))[near]
        own_sq = float(own.pow(2).sum())
        stride = max(1, round(spacing / atlas.texel))
        ij = atlas.texel_ij
        grid = (atlas.texel_plane == plane) & self.texel_mask & (ij[..., 0] % stride == 0) & (ij[..., 1] % stride == 0)
        sites = atlas.centre[grid]
        sites = sites[(sites - lights.position[k]).norm(dim=1) < radius]
        if len(sites) < 2:
            return False
        candidates = self.light(sites, plane.repeat(len(sites)))
        # The area form without penumbra refinement: pendants close over a table are not points.
        A = irradiance(pts.position[near], pts.normal[near], candidates, scene=scene,
                       samples_per_side=self.p.samples_per_side, penumbra_samples_per_side=0, per_light=True,
                       progress=False).double()  # [N, C]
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
        current = float((own - lights.light_of(k)[near]).pow(2).sum())
        one_best = own_sq + float(one.min())
        if own_sq + float(pair[i, j]) <= 0.25 * min(current, one_best):  # far better than one light
            return self._split(k, near, own, sites[[i, j]], plane, spacing,
                               (sa[i, j], sb[i, j]) if self.p.fit_power else None)
        if not self.p.fit_power:
            return False
        # Is light k itself brighter than the standard? Its own power by least squares.
        e = lights.contribution[near, k].double()
        fitted = float((e * own.double()).sum() / e.pow(2).sum().clamp_min(1e-30))
        if fitted <= float(lights.scale[k]) * 1.05 or own_sq - fitted ** 2 * float(e.pow(2).sum()) > 0.5 * current:
            return False
        # Or two standard lights, which the target was more likely made with than one of about twice the
        # power: the best pair, refined off the 0.25 m grid, if its powers are standard (within 35 %) and it
        # leaves at most half of one light's misfit (on a Radiance target the true pair leaves about a third:
        # the simulators' and the interpolation's noise, where the quarter above asks too much).
        if fitted >= 1.5 and self._split(k, near, own, sites[[i, j]], plane, spacing, (sa[i, j], sb[i, j]),
                                         accept=lambda two, misfit: bool(((two - 1).abs() <= 0.35).all())
                                         and misfit <= 0.5 * one_best):
            return True
        self.residual = self.residual + (float(lights.scale[k]) - fitted) * lights.contribution[:, k]
        lights.scale[k] = fitted
        return True

    def _split(self, k: int, near, own, sites, plane, max_shift: float, powers=None, accept=None) -> bool:
        """Replaces light k by two lights started at ``sites [2, 3]`` (with ``powers``: their fitted scales)
        and refined (each moving at most ``max_shift`` m) on the points ``near`` it against ``own`` (its share
        of the target there). ``accept``: given the two refined scales ``[2]`` and their misfit there, whether
        to keep them (default: always)."""
        from torchlight.inverse.refine import refine_positions  # noqa: PLC0415  (refine imports this module's users)

        lights, pts = self.set, self.points
        start = self.light(sites, plane.repeat(2))
        if powers is not None:
            start.power = start.power * torch.tensor([float(p) for p in powers]).to(start.power)
        two = refine_positions(self.scene, pts.position[near], pts.normal[near], own, start, fit_power=self.p.fit_power,
                               samples_per_side=self.p.samples_per_side, iterations=20, max_shift=max_shift)
        scale = two.power / self.p.power
        ea, eb = (self.simulate(two.position[m], plane) for m in range(2))
        if accept is not None:
            misfit = float((own - scale[0] * ea[near] - scale[1] * eb[near]).pow(2).sum())
            if not accept(scale, misfit):
                return False
        scale = scale.tolist()
        self.residual = self.residual + lights.light_of(k) - scale[0] * ea
        lights.position[k], lights.contribution[:, k], lights.scale[k] = two.position[0], ea, scale[0]
        self.accept(two.position[1], plane, lights.strength[k], eb, scale[1])
        return True

    def refit(self, k: int) -> None:
        """Re-locate light k on votes of the points it lights, cast at its own power, with its own light
        added back to the residual: once its neighbours are subtracted, those votes meet where it is."""
        lights = self.set
        scale = float(lights.scale[k])
        own = self.residual + lights.light_of(k)
        near = self.near(k)
        allowed = torch.zeros(self.scene.num_planes, dtype=torch.bool, device=own.device)
        stack = self.scene.stack_of(int(lights.plane[k]))
        allowed[stack or lights.plane[k]] = True  # a stack: any of its heights
        peaks = self.peaks(self.vote(own, near, allowed, scale=scale), threshold=1e-6, volume=stack is None)
        if len(peaks) == 0:
            return
        d = (peaks.position - lights.position[k]).norm(dim=1)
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
        lights.position[k], lights.plane[k] = peaks.position[best], peaks.plane[best]
        lights.contribution[:, k] = new_e

    # -- the passes -----------------------------------------------------------------------------------------
    def run(self, first: Peaks, threshold: float) -> list:
        """Residual passes from the first pass's peaks (``params.passes`` at most); returns per pass the
        peaks seen and the lights accepted."""
        params, history, peaks = self.p, [], first
        self.last_votes = None
        changed = self.set.position[:0]  # where the pass before added, moved, re-powered or dropped lights
        for number in range(1, params.passes + 1):
            checkpoint()
            if number > 1:
                # Brighter than the standard only where one light explains it best.
                changed = torch.cat([changed, self.fit_powers(upper=1.0)])
                around = REFIT_AROUND * self.light_radius if self.exact else math.inf
                for k in range(len(self.set)):  # re-fit the lights near those changes on their local votes
                    if bool(((changed - self.set.position[k]).norm(dim=1) <= around).any()):
                        self.refit(k)
                self.last_votes = self.vote(self.residual, self.residual > params.residual_floor * self.target)
                peaks = self.peaks(self.last_votes, threshold=threshold)
            judged = (self.set.position.clone(), self.set.scale.clone())
            accepted_now = self.judge(peaks, threshold)
            # Before giving up, split lights that explain too little around them: two true lights seen as
            # one. Only where lights made the target; a painted intent's shortfall is the completion's.
            if not accepted_now and self.exact:
                split = [k for k in range(len(self.set)) if len(self.set) < params.max_lights
                         and self.under_explained(k) > params.split_above and self.try_split(k)]
                accepted_now.extend(split)
            if not accepted_now and params.fit_power:  # then lights dimmer than the standard one
                accepted_now = self.judge(peaks, threshold, dimmer=True)
            history.append({"pass": number, "peaks": len(peaks), "accepted": len(accepted_now)})
            if not accepted_now:
                break
            changed = self._changed_since(*judged)
        self.fit_powers()
        return history

    def _changed_since(self, position: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
        """``[M, 3]`` where the set differs from lights that stood at ``position [N, 3]`` with ``scale [N]``
        before judging (which only adds lights and moves or re-powers a split one): the lights added, and
        those moved or given another power."""
        n = len(position)
        now = self.set.position
        changed = (now[:n] != position).any(1) | (self.set.scale[:n] != scale)
        return torch.cat([now[:n][changed], now[n:]])

"""Completing a light set on a painted intent, and keeping only lights that earn their place.

Residual voting finds the lights a physically made target holds. A painted intent is another matter:
uniform patches with sharp edges, floors under desks, a dark wall beside a bright floor; no set of
lights meets it, and the voting passes stop once no peak is consistent, often far from the best any
setup of mounted luminaires can do. So the run goes on, from the lights the passes found:

1. **Propose where light is still missing.** The vote points whose painted level is not yet met vote
   with their shortfall (goal − model) as E_s at the standard power: the strongest peaks on the mount
   are where one light would give many points the light they lack. A light that must reach them from
   afar (a wall lit from across the room) casts no such contour at the standard power, so the places
   of a coarse grid on the mount (0.4 m) whose light correlates best with the shortfall are proposed
   too (their light at the vote points in the point form, traced once).
2. **Keep the proposal that lowers the intent's error most**, with all powers refitted (the intent's
   least squares: levels squared, bounds as squared hinges, area-weighted, with a small price on the
   light emitted), if it lowers the error itself clearly: by ``min_gain`` (0.2 percentage points of
   relative RMSE by default, the forward model's own accuracy), or by ``FINE_GAIN`` while the error
   is still above ``AIM`` times what every place of the grid lit at once reaches (the dense baseline:
   many small gains add up). Decisions are taken on a share of the painted texels that stands for every
   plane and has no period to alias with regular walls (:func:`torchlight.inverse.sampling.decision_points`), where every
   proposal's light is at hand (in the point form to rank, in the area form to keep).
3. **Exchange**: each light, the least useful first, moves to the proposal that serves best what the
   others leave missing, if the set then scores clearly better (a light the passes put where another
   would do more).
4. **Prune**: a light whose removal (powers refitted) raises the error by less than ``min_gain``
   (``FINE_GAIN`` while far from the grid's reach, as in 2.) goes, the least useful first; then
   **refine all jointly** through the forward model, and prune again at every painted texel. What each
   remaining light buys is reported.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import torch

from torchlight.forward.direct import irradiance
from torchlight.forward.lights import Lights
from torchlight.inverse.baseline import grid_candidates
from torchlight.inverse.extract import merge_peaks, vote_peaks
from torchlight.inverse.lightset import standard_lights
from torchlight.inverse.powers import intent_powers, power_cost
from torchlight.inverse.refine import refine
from torchlight.inverse.sampling import decision_points
from torchlight.inverse.voting import VoteStats, cast_votes
from torchlight.progress import checkpoint

NOISE = 0.002  # relative RMSE: differences below this are the forward model's own accuracy
VOTED_PROPOSALS = 4  # the strongest peaks of the shortfall's votes
SHORTLIST = 8  # proposals whose powers are refitted exactly, of those ranked best by a least-squares estimate
EXCHANGE_SHORTLIST = 8  # the same, for each light's exchange (every light is tried: fewer each)
GRID = 0.4  # m, the coarse grid of places on the mount
DECISION_POINTS = 2048  # at most about as many fit texels as additions, exchanges and the polish are judged on
AIM = 1.08  # while the error is above this times what the whole grid reaches, smaller gains count ...
FINE_GAIN = 0.0005  # ... down to this (relative RMSE)


@dataclass
class Completion:
    """What :func:`complete` did.

    Attributes:
        added: lights added (positions, m, and the error after each, at the vote points).
        exchanged: lights moved elsewhere (from, to).
        pruned: lights removed for buying too little.
        gains: per final light, the intent's error without it (powers refitted) minus with it.
        error_before, error_after: the intent's relative error before and after, at the fit points.
        reachable: the error of every place of the grid lit at once (powers fitted): about the best any
            number of lights on the mount can do (at the decision points).
        seconds: time spent.
    """

    added: list = field(default_factory=list)
    exchanged: list = field(default_factory=list)
    pruned: list = field(default_factory=list)
    gains: list = field(default_factory=list)
    error_before: float = 0.0
    error_after: float = 0.0
    reachable: float = float("nan")
    seconds: float = 0.0
    stats: VoteStats = field(default_factory=VoteStats)


@dataclass
class _GridColumns:
    """The grid places' light per watt at the decision points, ``values [D, C]`` in float64, and their
    ``squares``: every proposal ranks all places by them, so both are made once."""

    values: torch.Tensor
    squares: torch.Tensor

    @classmethod
    def of(cls, columns: torch.Tensor) -> "_GridColumns":
        values = columns.double()
        return cls(values, values.pow(2))


class _Set:
    """Lights with their light per watt at some points (``[N, L]`` columns) and their powers there.

    Decisions go by the *score*: sqrt(error² + cost · flux / S), S = Σ area·weight·reference²: the
    relative RMSE with the price of the light in it (:func:`torchlight.inverse.powers.power_cost`)."""

    def __init__(self, points, lights: Lights, columns: torch.Tensor, params, aux: torch.Tensor | None = None):
        self.points, self.p = points, params
        self.scale = float((points.area * points.intent.weight * points.intent.reference.pow(2)).sum())
        # Priced once, by the misfit of the lights as they come.
        model = columns @ lights.power.to(columns) if len(lights) else columns.new_zeros(len(points))
        self.cost = power_cost(points.intent, points.area, params.power_cost, model)
        self.set(lights, columns, self.powers(columns), aux)

    def powers(self, columns: torch.Tensor, start: torch.Tensor | None = None) -> torch.Tensor:
        """``[L]`` fluxes, lm, meeting the intent at the points best (each >= 0), the light's price counted;
        ``start``: a guess (the set's flux with a light added or removed: the same answer, sooner)."""
        if columns.shape[1] == 0:
            return columns.new_zeros(0)
        low, high = self.p.flux_range if self.p.flux_range is not None else (None, None)
        return intent_powers(columns, self.points.intent, self.points.area, cost=self.cost, start=start, lower=low,
                             upper=high)

    def flux_with(self, base: torch.Tensor, added: int) -> torch.Tensor:
        """The guess for the lights of ``base`` (``[L]`` bool) and ``added`` more: their flux, then 0."""
        return torch.cat([self.flux[base], self.flux.new_zeros(added)])

    def error_of(self, columns: torch.Tensor, flux: torch.Tensor) -> float:
        """The intent's relative error."""
        model = columns @ flux if len(flux) else columns.new_zeros(columns.shape[0])
        return self.points.intent.relative_error(model, self.points.area)

    def score_of(self, columns: torch.Tensor, flux: torch.Tensor) -> float:
        price = self.cost * float(flux.sum()) / max(self.scale, 1e-30)
        return (self.error_of(columns, flux) ** 2 + price) ** 0.5

    def set(self, lights: Lights, columns: torch.Tensor, flux: torch.Tensor, aux: torch.Tensor | None = None) -> None:
        """The lights, their columns here and (``aux``) at other points, and their powers; lights whose
        power fits to 0 are dropped."""
        keep = flux > 0
        self.lights = replace(lights, power=flux.to(lights.power)).subset(keep)
        self.columns, self.flux = columns[:, keep], flux[keep]
        self.aux = None if aux is None else aux[:, keep]
        self.score = self.score_of(self.columns, self.flux)
        self.error = self.error_of(self.columns, self.flux)

    def aux_model(self) -> torch.Tensor:
        """The lights' irradiance at the other points (``aux`` columns)."""
        return self.aux @ self.flux if len(self.flux) else self.aux.new_zeros(self.aux.shape[0])

    def model(self, without: int | None = None) -> torch.Tensor:
        """``[N]`` the lights' irradiance at the points (all, or all but light ``without``)."""
        flux = self.flux.clone()
        if without is not None:
            flux[without] = 0.0
        return self.columns @ flux if len(flux) else self.columns.new_zeros(len(self.points))

    def clear(self) -> float:
        """The least improvement of the score that counts."""
        return max(self.p.min_gain, NOISE)

    def least(self, reachable) -> float:
        """The least lowering of the error a light must buy: :meth:`clear`, or ``FINE_GAIN`` while the
        error is above ``AIM`` times ``reachable()`` (what the mount allows; NaN without a grid)."""
        return FINE_GAIN if self.error > AIM * reachable() else self.clear()

    def counts(self, gain: float, reachable) -> bool:
        """Whether lowering the error by ``gain`` is worth a light (:meth:`least`)."""
        return gain >= self.least(reachable)

    def best_with(self, columns: torch.Tensor, base: torch.Tensor):
        """Of the candidates ``columns [N, K]`` (light per watt at the points), the one that, added to the
        lights of ``base`` (``[L]`` bool), scores best with all powers refitted: ``(index, score)``."""
        kept = self.columns[:, base]
        best = None
        for k in range(columns.shape[1]):
            trial = torch.cat([kept, columns[:, k:k + 1]], 1)
            score = self.score_of(trial, self.powers(trial, self.flux_with(base, 1)))
            if best is None or score < best[1]:
                best = (k, score)
        return best

    def gains(self, measure) -> list[float]:
        """Per light: ``measure`` (``error_of`` or ``score_of``) without it, the others' powers refitted,
        minus with all."""
        value = measure(self.columns, self.flux)
        out = []
        for k in range(self.columns.shape[1]):
            keep = torch.arange(self.columns.shape[1]) != k
            others = self.columns[:, keep]
            out.append(measure(others, self.powers(others, self.flux_with(keep, 0))) - value)
        return out


def fit_columns(points, lights: Lights, columns: torch.Tensor, params, prune: bool = False
                ) -> tuple[Lights, list[float], float]:
    """The lights with their powers fitted to the intent at ``points`` through their light per watt there
    (``columns [N, L]``, by any light model: interreflections included), priced as the completion prices
    them; lights that fit to 0 dropped, and with ``prune`` those whose going (the others refitted) raises
    the error by less than the completion's least gain, the least useful first. Returns them, what each
    buys (the intent's error without it, the others refitted, minus with all) and the error."""
    state = _Set(points, lights, columns, params)
    if prune:
        _prune(state, Completion(), state.clear())
    return state.lights, state.gains(state.error_of), state.error


def complete(scene, votes, fit, lights: Lights, params, mount, *, texel_mask=None, progress=None) -> tuple[Lights, Completion]:
    """Adds lights where the intent is still not met, moves lights to better places, refines, and
    prunes those that buy too little (module doc).

    Args:
        scene: the :class:`Scene`; votes: its painted vote points; fit: the painted points the fit is
            judged on (:func:`torchlight.inverse.sampling.texel_points`); lights: the lights so far.
        params: :class:`LocateParams` (``power``, ``min_gain``, ``max_lights``, ...); mount: the
            :class:`Mount`.

    Returns:
        the lights (powers fitted) and a :class:`Completion`.
    """
    t0 = time.perf_counter()
    report = Completion()
    texel_mask = scene.atlas.mask & mount.texels if texel_mask is None else texel_mask

    def columns(points, lights: Lights, samples_per_side: int = params.samples_per_side) -> torch.Tensor:
        if len(lights) == 0:
            return torch.zeros(len(points), 0, device=points.position.device)
        unit = replace(lights, power=torch.ones_like(lights.power))
        return irradiance(points.position, points.normal, unit, scene=scene, samples_per_side=samples_per_side,
                          per_light=True, progress=False)

    report.error_before = _Set(fit, lights, columns(fit, lights), params).error
    # Decisions are taken on a share of the fit texels (a quadrature of them all, cheaper: decision_points);
    # the votes on the shortfall need the lights' light at the vote points too.
    decide = decision_points(scene, fit, DECISION_POINTS)
    grid = grid_candidates(scene, mount, GRID, params.light_size, luminaire=params.luminaire)
    grid_columns = columns(decide, replace(grid, size=torch.zeros_like(grid.size)), 1)  # [D, C] per W, point form
    ranked = _GridColumns.of(grid_columns)

    def reachable() -> float:
        """What the whole grid lit at once does (the dense baseline, at the decision points), once."""
        if math.isnan(report.reachable) and len(grid):
            everything = intent_powers(grid_columns, decide.intent, decide.area)
            report.reachable = decide.intent.relative_error(grid_columns @ everything, decide.area)
        return report.reachable

    state = _Set(decide, lights, columns(decide, lights), params, aux=columns(votes, lights))

    while len(state.lights) < params.max_lights:  # 1, 2: add where light is missing
        checkpoint("completion", len(report.added))
        voted = _voted(scene, votes, state.aux_model(), state.lights, params, mount, texel_mask, report.stats, progress)
        proposals, candidates = _proposals(state, torch.ones(len(state.lights), dtype=torch.bool), voted,
                                           columns(decide, voted), grid, ranked)
        best = state.best_with(candidates, torch.ones(len(state.lights), dtype=torch.bool)) if len(proposals) else None
        if best is None or best[1] >= state.score:
            break
        # Chosen by the score (the light's price in it) on the point form; kept only if, in the area form
        # with the powers refitted, it lowers the error itself clearly, or still buys something while the
        # set is far from what the mount allows (each step lowers the error: the loop ends).
        everyone = torch.ones(len(state.flux), dtype=torch.bool)
        added = proposals.subset(torch.tensor([best[0]]))
        trial = torch.cat([state.columns, columns(decide, added)], 1)
        flux = state.powers(trial, state.flux_with(everyone, 1))
        gain = state.error - state.error_of(trial, flux)
        if not state.counts(gain, reachable):
            # The best by the point form's score may buy little light in the area form (a place near
            # the painted surface, a cheaper set rather than a better one): the shortlist's others, in
            # the area form, before giving up.
            rest = torch.tensor([k for k in range(len(proposals)) if k != best[0]], dtype=torch.long)
            pool = columns(decide, proposals.subset(rest))
            for j, k in enumerate(rest.tolist()):
                other = torch.cat([state.columns, pool[:, j:j + 1]], 1)
                other_flux = state.powers(other, state.flux_with(everyone, 1))
                other_gain = state.error - state.error_of(other, other_flux)
                if other_gain > gain:
                    added, trial, flux, gain = proposals.subset(torch.tensor([k])), other, other_flux, other_gain
            if not state.counts(gain, reachable):
                break
        state.set(_cat(state.lights, added), trial, flux, torch.cat([state.aux, columns(votes, added)], 1))
        report.added.append({"position": [round(float(x), 4) for x in added.position[0]], "plane": int(added.plane[0]),
                             "error": state.error})
    _exchange(state, grid, ranked, columns, votes, report)  # 3

    # 4: lights the others now make redundant go first (fewer to polish), by the rule of the end; then a
    # polish (the places are chosen: millimetres buy nothing here).
    _prune(state, report, state.least(reachable))
    checkpoint("polish")
    # A product's lights are not polished: at their output two would be drawn onto one place (where the
    # intent asks for more light), and the places chosen are 0.3 m apart at least.
    lights = state.lights if params.flux_range is not None else \
        refine(scene, decide, state.lights, params, mount, drop=False, rounds=2, tolerance=1e-3)
    at_fit = _Set(fit, lights, columns(fit, lights), params)
    _prune(at_fit, report, at_fit.least(reachable))  # the rule for adding: far from the mount's reach, small gains count
    report.gains = at_fit.gains(at_fit.error_of)
    report.error_after = at_fit.error
    report.seconds = time.perf_counter() - t0
    return at_fit.lights, report


def _exchange(state: _Set, grid: Lights, grid_columns: _GridColumns, columns, votes, report, passes: int = 2) -> None:
    """Moves lights, the least useful first, to the grid place that serves best what the others leave
    missing, where the set then scores clearly better."""
    for _ in range(passes):
        changed = False
        for k in torch.tensor(state.gains(state.score_of)).argsort().tolist():
            checkpoint()
            if k >= len(state.lights):  # a light dropped since (its power fitted to 0)
                continue
            others = torch.arange(len(state.lights)) != k
            proposals, candidates = _proposals(state, others, None, None, grid, grid_columns, EXCHANGE_SHORTLIST)
            best = state.best_with(candidates, others) if len(proposals) else None
            if best is None or state.score - best[1] < state.clear():
                continue
            placed = proposals.subset(torch.tensor([best[0]]))
            trial = torch.cat([state.columns[:, others], columns(state.points, placed)], 1)  # the area form
            flux = state.powers(trial, state.flux_with(others, 1))
            if state.score - state.score_of(trial, flux) < state.clear():
                continue
            report.exchanged.append({"from": [round(float(x), 4) for x in state.lights.position[k]],
                                     "to": [round(float(x), 4) for x in placed.position[0]]})
            state.set(_cat(state.lights.subset(others), placed), trial, flux,
                      torch.cat([state.aux[:, others], columns(votes, placed)], 1))
            changed = True
        if not changed:
            break


def _prune(state: _Set, report, least: float) -> None:
    """Drops, least useful first, lights whose removal raises the error by less than ``least``."""
    while len(state.lights) > 1:
        gains = state.gains(state.error_of)
        worst = int(torch.tensor(gains).argmin())
        if gains[worst] >= least:
            break
        keep = torch.arange(len(state.lights)) != worst
        report.pruned.append({"position": [round(float(x), 4) for x in state.lights.position[worst]], "gain": gains[worst]})
        state.set(state.lights.subset(keep), state.columns[:, keep], state.powers(state.columns[:, keep], state.flux_with(keep, 0)))


def _far_from(position: torch.Tensor, lights: Lights, radius: float) -> torch.Tensor:
    """``[K]`` bool: at least ``radius`` m from every light."""
    if len(lights) == 0 or len(position) == 0:
        return torch.ones(len(position), dtype=torch.bool, device=position.device)
    return torch.cdist(position, lights.position).min(1).values >= radius


def _voted(scene, votes, vote_model, lights: Lights, params, mount, texel_mask, stats, progress) -> Lights:
    """Standard lights (1 W) at the strongest peaks of votes cast with the shortfall as E_s, at the
    standard power, on the mount, away from the lights there already."""
    shortfall = votes.intent.residual(vote_model).clamp_min(0)
    active = shortfall > 0.02 * float(votes.irradiance.max())
    if not bool(active.any()):
        return standard_lights(scene, votes.position[:0], votes.plane[:0], 1.0, params.light_size,
                               luminaire=params.luminaire)
    cast, s = cast_votes(scene, votes.position[active], votes.normal[active], votes.plane[active], shortfall[active],
                         power=params.power, contour=params.contour, allowed_planes=mount.planes, texel_mask=texel_mask,
                         progress=progress, luminaire=params.luminaire)
    stats.add(s)
    peaks = merge_peaks(vote_peaks(scene, cast, texel_mask, threshold=1e-6, stack_ends=True), params.merge_radius)
    peaks = peaks.subset(_far_from(peaks.position, lights, params.merge_radius))
    take = torch.arange(min(VOTED_PROPOSALS, len(peaks)))
    return standard_lights(scene, peaks.position[take], peaks.plane[take], 1.0, params.light_size, votes=peaks.strength[take],
                           luminaire=params.luminaire)


def _proposals(state: _Set, base: torch.Tensor, voted: Lights | None, voted_columns, grid: Lights,
               grid_columns: _GridColumns, shortlist: int = SHORTLIST):
    """The voted proposals and the grid places (columns ``[D, K]`` per watt at the state's points; the
    grid's as :class:`_GridColumns`) that would lower the score most if added
    to the lights of ``base`` (``[L]`` bool), away from them, ranked by what each buys with the others'
    powers refitted (least squares on the intent linearised at the lights' model, projected off their
    columns), the light's price counted: the ``shortlist`` best, as ``(Lights, columns)``."""
    points = state.points
    model = state.columns[:, base] @ state.flux[base] if bool(base.any()) else state.columns.new_zeros(len(points))
    goal, omega = points.intent.linearised(model)
    w2 = (omega * points.area).double()  # the squared weights: a candidate's weighted column is sqrt(w2)·column
    pool = grid if voted is None else _cat(voted, grid)
    if len(pool) == 0:
        return pool, grid_columns.values[:, :0].float()
    wr = w2 * (goal - model).double()  # sqrt(w2) times the weighted residual
    if bool(base.any()):  # what of a candidate's light the others can already give does not count
        base_columns = state.columns[:, base].double()  # [D, L]
        bw = base_columns * w2[:, None]
        gram = base_columns.T @ bw
        gram = gram + 1e-9 * gram.diagonal().mean() * torch.eye(len(gram), dtype=gram.dtype)

    # The weights are folded into the small factors, never into a [D, K] copy of the candidates' columns:
    # the grid's thousands of columns are only read (two products with vectors, one with the L lights').
    def gains_of(block: torch.Tensor, squares: torch.Tensor) -> torch.Tensor:  # [D, K] float64 -> [K] buys
        numerator = (block.T @ wr - 0.5 * state.cost).clamp_min(0)
        denominator = squares.T @ w2
        if bool(base.any()):
            cross = bw.T @ block  # [L, K]
            denominator = denominator - (cross * torch.linalg.solve(gram, cross)).sum(0)
        return numerator.pow(2) / denominator.clamp_min(1e-30)

    grid_gain = gains_of(grid_columns.values, grid_columns.squares)
    if voted is None:
        gain = grid_gain
    else:
        voted64 = voted_columns.double()
        gain = torch.cat([gains_of(voted64, voted64.pow(2)), grid_gain])
    lights = state.lights.subset(base)
    gain = torch.where(_far_from(pool.position, lights, state.p.merge_radius), gain, torch.zeros_like(gain))
    take = torch.argsort(gain, descending=True)[:shortlist]
    take = take[gain[take] > 0]
    if voted is None:
        return pool.subset(take), grid_columns.values[:, take].float()
    columns = torch.empty(len(points), len(take), dtype=torch.float32, device=grid_columns.values.device)
    from_voted = take < len(voted)
    columns[:, from_voted] = voted_columns[:, take[from_voted]].float()
    columns[:, ~from_voted] = grid_columns.values[:, take[~from_voted] - len(voted)].float()
    return pool.subset(take), columns


def _cat(a: Lights, b: Lights) -> Lights:
    """Both sets as one (of one kind: ``a``'s luminaire, aims where the sets have them)."""
    joined = {f: torch.cat([getattr(a, f), getattr(b, f)]) for f in ("position", "normal", "power", "size", "votes",
                                                                     "plane", "midair")}
    if a.luminaire is not None:
        joined["aim"] = torch.cat([a.aims(), b.aims()])
    return Lights(**joined, luminaire=a.luminaire)

"""Light powers: fitting each light's own power, and choosing the standard power when none is given.

Irradiance is linear in power, so once lights are placed their powers are a small non-negative least
squares problem: the target ``t [S]`` against the columns ``C [S, L]`` of each light's irradiance at the
standard power, ``min ||C α - t||, α >= 0``; light k then has power ``α_k Φ``.
"""
from __future__ import annotations

import numpy as np
import torch


def nonnegative_least_squares(columns: torch.Tensor, target: torch.Tensor, upper: float | None = None,
                              cost: float = 0.0, start: torch.Tensor | None = None) -> torch.Tensor:
    """``α [L] >= 0`` minimising ``||columns @ α - target||² + cost · Σ α`` (``columns [S, L]``, ``target
    [S]``), and with ``upper`` at most that: those the fit puts above it are held there and the rest
    fitted again. ``start [L]``: a guess (a set's powers before one light was added or removed), from
    which the active set starts: the same optimum, in fewer steps.

    Lawson–Hanson active set on the normal equations (L is small: the lights), float64.
    """
    C = columns.double().cpu().numpy()
    t = target.double().cpu().numpy()
    x = _bounded_normal(C.T @ C, C.T @ t, upper, cost, start)
    return torch.as_tensor(x, dtype=columns.dtype, device=columns.device)


def _bounded_normal(gram: np.ndarray, rhs: np.ndarray, upper: float | None, cost: float,
                    start: torch.Tensor | None, lower: float | None = None) -> np.ndarray:
    """:func:`nonnegative_least_squares` on its normal equations (``gram = CᵀC [L, L]``, ``rhs = Cᵀt
    [L]``, float64): what both it and :func:`intent_powers` solve. With ``lower`` (> 0) every value is
    at least that too (a dimmable product: no light below its lowest output); ``lower == upper`` pins
    them all."""
    if lower is not None:
        return _box_least_squares(gram, rhs, lower, upper, cost, start)
    guess = None if start is None else np.clip(start.double().cpu().numpy(), 0.0, upper if upper is not None else np.inf)
    x = np.zeros(len(rhs))
    held = np.zeros(len(rhs), dtype=bool)
    while True:
        free = ~held
        if held.any():
            x[free] = _lawson_hanson(gram[np.ix_(free, free)], rhs[free] - gram[np.ix_(free, held)] @ x[held], cost,
                                     None if guess is None else guess[free])
        else:  # the whole system, not a copy of it (a grid's Gram is tens of MB)
            x = _lawson_hanson(gram, rhs, cost, guess)
        over = free & (x > upper) if upper is not None else np.zeros_like(held)
        if not over.any():
            break
        held |= over
        x[held] = upper
    return x


def _box_least_squares(gram: np.ndarray, rhs: np.ndarray, lower: float, upper: float | None, cost: float,
                       start: torch.Tensor | None) -> np.ndarray:
    """``x`` minimising ``½ xᵀ gram x - rhsᵀ x + cost · Σ x`` with ``lower <= x <= upper``: a primal
    active set (Lawson and Hanson's, with two bounds: Stark and Parker's BVLS, on the normal equations).
    The free variables are solved for with the others at their bounds; a step that would cross a bound
    stops there and holds that variable; at a feasible solution, the bound variable whose gradient
    points inside most is freed. It ends optimal: the free ones stationary, the bound ones pushed out."""
    n = len(rhs)
    high = np.inf if upper is None else float(upper)
    if lower >= high:
        return np.full(n, high)
    lo, hi = np.full(n, float(lower)), np.full(n, high)
    q = rhs - cost
    x = np.clip(start.double().cpu().numpy(), lo, hi) if start is not None else lo.copy()
    free = (x > lo) & (x < hi)
    for _ in range(20 * n + 50):
        z = x.copy()
        if free.any():
            fixed = ~free
            z[free] = _solve(gram[np.ix_(free, free)], q[free] - gram[np.ix_(free, fixed)] @ x[fixed])
        crossing = free & ((z < lo) | (z > hi))
        if not crossing.any():
            x = z
            g = gram @ x - q
            # The bound variable whose gradient points inside most goes free; none: optimal.
            pull = np.where(~free & (x <= lo), -g, np.where(~free & (x >= hi), g, 0.0))
            k = int(np.argmax(pull))
            if pull[k] <= 1e-12 * max(1.0, float(np.abs(q).max())):
                break
            free[k] = True
            continue
        # Along the step to z, the first variable to reach a bound is held there.
        d = z - x
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(d > 0, (hi - x) / d, np.where(d < 0, (lo - x) / d, np.inf))
        room = np.where(crossing, room, np.inf)
        k = int(np.argmin(room))
        x = np.clip(x + float(np.clip(room[k], 0.0, 1.0)) * d, lo, hi)
        x[k] = hi[k] if d[k] > 0 else lo[k]
        free[k] = False
    return np.clip(x, lo, hi)


def _solve(gram: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``gram⁻¹ rhs`` for a symmetric positive semi-definite ``gram``: LU, or least squares where it is
    singular (two lights in one place)."""
    try:
        z = np.linalg.solve(gram, rhs)
        if np.isfinite(z).all():
            return z
    except np.linalg.LinAlgError:
        pass
    return np.linalg.lstsq(gram, rhs, rcond=None)[0]


LARGE_FIT = 48  # lights: beyond this many, the fit updates its Gram and factors (smaller fits solve afresh)
UPDATED_SHARE = 0.25  # the Gram is updated where at most this share of the points weigh otherwise
SINGULAR = 1e-10  # a light whose Gram pivot is below this share of its diagonal adds nothing new to the others


class _PassiveFactor:
    """The Cholesky factor of the Gram on the active set's passive lights, grown by a row when one light
    joins (two triangular solves, O(p²), where solving afresh is O(p³)) and made afresh when lights
    leave: on a grid of thousands of places with hundreds lit, the fresh solves were most of the fit.
    Where the Gram is singular there (two lights in one place), :func:`_solve` solves afresh instead."""

    def __init__(self, gram: np.ndarray):
        self.gram = gram
        self.order = np.empty(0, dtype=np.int64)  # the passive lights, in the factor's order
        self.factor: np.ndarray | None = np.empty((0, 0))  # [p, p] lower triangular; None where singular

    def solve(self, idx: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """``gram[idx, idx]⁻¹ rhs[idx]`` for the sorted passive lights ``idx``."""
        joined = np.setdiff1d(idx, self.order, assume_unique=True)
        if len(joined) == 1 and len(idx) == len(self.order) + 1 and self.factor is not None:
            self._grow(int(joined[0]))
        elif len(joined) or len(idx) != len(self.order):
            self._make(idx)
        if self.factor is None:
            return _solve(self.gram[np.ix_(idx, idx)], rhs[idx])
        lower = torch.from_numpy(self.factor)
        y = torch.linalg.solve_triangular(lower, torch.from_numpy(rhs[self.order])[:, None], upper=False)
        z = torch.linalg.solve_triangular(lower.T, y, upper=True)[:, 0].numpy()
        out = np.empty(len(idx))
        out[np.searchsorted(idx, self.order)] = z
        return out

    def _make(self, idx: np.ndarray) -> None:
        self.order = idx.copy()
        try:
            factor = np.linalg.cholesky(self.gram[np.ix_(idx, idx)])
        except np.linalg.LinAlgError:
            factor = None
        singular = factor is None or bool((np.diagonal(factor) ** 2 <= SINGULAR * np.diagonal(self.gram)[idx]).any())
        self.factor = None if singular else factor

    def _grow(self, j: int) -> None:
        p = len(self.order)
        column = torch.from_numpy(self.gram[self.order, j])[:, None]
        w = torch.linalg.solve_triangular(torch.from_numpy(self.factor), column, upper=False)[:, 0].numpy()
        pivot = self.gram[j, j] - w @ w
        self.order = np.append(self.order, j)
        if not pivot > SINGULAR * self.gram[j, j]:
            self.factor = None
            return
        factor = np.zeros((p + 1, p + 1))
        factor[:p, :p], factor[p, :p], factor[p, p] = self.factor, w, np.sqrt(pivot)
        self.factor = factor


def _lawson_hanson(gram: np.ndarray, rhs: np.ndarray, cost: float = 0.0, start: np.ndarray | None = None) -> np.ndarray:
    """Lawson–Hanson active set on the normal equations ``gram x = rhs``, x >= 0 (from ``start``)."""
    rhs = rhs - 0.5 * cost  # the cost's gradient is constant: it shifts the right side
    count = len(rhs)
    x = np.zeros(count) if start is None else start.astype(np.float64).copy()
    passive = x > 0
    tolerance = 1e-12 * max(1.0, float(np.abs(rhs).max(initial=0.0)))
    large = count > LARGE_FIT  # a grid's places: the passive set factored as it grows, the gradient on its rows
    factor = _PassiveFactor(gram) if large else None

    def solve_passive(x):
        """The least squares on the passive set, stepping back to the boundary (and freeing what reaches
        it) while a component would go <= 0: from a feasible ``x``."""
        nonlocal passive
        while passive.any():
            z = np.zeros(count)
            idx = np.flatnonzero(passive)
            if large and len(idx) > LARGE_FIT:
                z[idx] = factor.solve(idx, rhs)
            else:
                z[idx] = _solve(gram[np.ix_(idx, idx)], rhs[idx])
            if (z[idx] > 0).all():
                return z
            bad = idx[z[idx] <= 0]
            step = np.min(x[bad] / np.maximum(x[bad] - z[bad], 1e-300))
            x = x + step * (z - x)
            passive &= x > tolerance
            x[~passive] = 0.0
        return x

    # A large fit's gradient reads only the rows of the (symmetric) Gram where x is not 0, kept in one
    # block as they join: on a grid of thousands of places a few hundred are lit, and every step would
    # read the whole Gram (or copy the support's rows) again.
    if large:
        rows, order, slot = np.empty((count, count)), np.empty(count, dtype=np.int64), np.full(count, -1)
    kept = 0

    def gradient_at(x):
        """-(d/dα) of half the squared error."""
        nonlocal kept
        if not large:
            return rhs - gram @ x
        for i in np.flatnonzero((x != 0) & (slot < 0)):
            slot[i], order[kept], rows[kept] = kept, i, gram[i]
            kept += 1
        return rhs - x[order[:kept]] @ rows[:kept]

    if passive.any():  # a guess: first the optimum on its support
        x = solve_passive(x)
    for _ in range(3 * count + 1):
        gradient = gradient_at(x)
        free = ~passive & (gradient > tolerance)
        if not free.any():
            break
        passive[np.argmax(np.where(free, gradient, -np.inf))] = True
        x = solve_passive(x)
    return x


def _normal_equations(wide: torch.Tensor, w: torch.Tensor, goal: torch.Tensor, last=None):
    """``(gram [L, L], rhs [L])`` of the weighted square Σ w·(columns·α - goal)² for columns ``wide [N, L]``,
    weights ``w [N]`` and goals ``goal [N]`` (float64); ``last``: the previous linearisation's ``(gram,
    w)``. A fit of more than ``LARGE_FIT`` lights (a grid's thousands of places, where forming the Gram
    is N·L² work) leaves out the points that weigh nothing (bounds met), and updates the last Gram at
    the points whose weight changed where those are few."""
    if wide.shape[1] <= LARGE_FIT:
        weighted = wide * w[:, None]
        return weighted.T @ wide, weighted.T @ goal
    rhs = wide.T @ (w * goal)
    if last is not None:
        gram, before = last
        changed = torch.nonzero(w != before)[:, 0]
        if len(changed) <= UPDATED_SHARE * len(w):
            part = wide[changed]
            return gram + (part * (w - before)[changed, None]).T @ part, rhs
    weighing = torch.nonzero(w > 0)[:, 0]
    part = wide[weighing]
    return (part * w[weighing, None]).T @ part, rhs


def intent_powers(columns: torch.Tensor, intent, area: torch.Tensor, upper: float | None = None,
                  cost: float = 0.0, rounds: int = 8, start: torch.Tensor | None = None,
                  lower: float | None = None) -> torch.Tensor:
    """``α [L] >= 0`` minimising the area-weighted penalty of ``intent`` (levels squared, bounds as
    squared hinges) at the model ``columns @ α`` (``columns [S, L]`` each light at the standard power,
    ``area [S]`` m² per point), plus ``cost · Σ α`` (energy, see :func:`power_cost`), each at most
    ``upper`` and at least ``lower``; ``start [L]``: a guess of them (see :func:`nonnegative_least_squares`).

    The penalty is a weighted square near any model (:meth:`Intent.linearised`), so this alternates
    that square's non-negative least squares with re-linearising, until no bound changes side. For an
    intent painted exactly everywhere it is one weighted NNLS.
    """
    if lower is not None and upper is not None and lower >= upper:  # pinned: nothing to fit
        return torch.full((columns.shape[1],), float(upper), dtype=columns.dtype, device=columns.device)
    area = torch.as_tensor(area, dtype=torch.float64, device=columns.device).expand(columns.shape[0])
    model = torch.zeros(columns.shape[0], dtype=columns.dtype, device=columns.device)
    alpha = torch.zeros(columns.shape[1], dtype=columns.dtype, device=columns.device)
    guess = start
    if start is not None and bool((start > 0).any()):  # linearised where the guess puts the model
        model = columns @ start.to(columns).clamp_min(0)
    active = gram = weights = None
    wide = columns.double()
    for _ in range(rounds):
        goal, omega = intent.linearised(model)
        if active is not None and torch.equal(omega > 0, active):
            break  # the same bounds bind as in the last round: its solution is the answer
        active = omega > 0
        w = omega.double() * area
        gram, rhs = _normal_equations(wide, w, goal.double(), None if gram is None else (gram, weights))
        weights = w
        alpha = torch.as_tensor(_bounded_normal(gram.cpu().numpy(), rhs.cpu().numpy(), upper, cost, guess, lower),
                                dtype=columns.dtype, device=columns.device)
        model, guess = columns @ alpha, alpha
    return alpha


def power_cost(intent, area: torch.Tensor, weight: float, model: torch.Tensor) -> float:
    """The price of a watt in the area-weighted penalty (W²/m⁴·m² per W): emitting as much as the painted
    surfaces ask for (their flux, Σ area·weight·reference) costs ``weight`` times the penalty left at
    ``model [N]`` (at most what no light at all leaves). Among setups that meet the intent alike, the one that wastes less light wins (a
    ceiling light for a floor rather than a wall light grazing it); where the intent is met (a target
    made by known lights) light costs next to nothing and powers come out unbiased."""
    area = torch.as_tensor(area, dtype=torch.float64, device=intent.level.device).expand(len(intent))
    left = float((area * intent.penalty(model)).sum())
    left = min(left, float((area * intent.weight * intent.reference.pow(2)).sum()))
    flux = float((area * intent.weight * intent.reference).sum())
    return weight * left / max(flux, 1e-30)

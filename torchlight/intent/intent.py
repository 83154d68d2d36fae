"""The designer's intent at surface points: a level, bounds, a weight, painted or not (docs/guide/paint-spec.md).

Every target source gives one (:meth:`torchlight.intent.target.Target.intent_at`); a target made by
known lights is an intent painted everywhere with exact levels.

Per point the intent asks for irradiance E (W/m², or lux) and scores it by a piecewise-quadratic
penalty, weighted by ``weight`` (0 = unpainted, don't care)::

    phi(E) = weight * [ (E - level)^2            where a level is painted
                        + max(0, lower - E)^2    where a minimum is painted (at least)
                        + max(0, E - upper)^2 ]  where a maximum is painted (at most)

Residuals follow one sign convention everywhere: ``residual = goal - model``, positive where light is
still missing. Near any E the penalty *is* a weighted square ``omega * (goal - E)^2`` (per-point
``goal`` and ``omega`` from :meth:`Intent.linearised`), which is how least squares (powers, the
joint refinement) treats bounds: squared hinges, re-linearised as the model changes.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace

import torch

from torchlight.errors import TorchlightError


@dataclass
class Intent:
    """What is asked at ``N`` points; NaN means "not given".

    Attributes:
        level: ``[N]`` irradiance wanted, W/m² (lux), NaN where only bounds (or nothing) are painted.
        lower: ``[N]`` at least this, NaN where no minimum.
        upper: ``[N]`` at most this, NaN where no maximum.
        weight: ``[N]`` >= 0, how much the point counts (0 where unpainted).
    """

    level: torch.Tensor
    lower: torch.Tensor
    upper: torch.Tensor
    weight: torch.Tensor

    def __post_init__(self):
        n = self.level.shape[0]
        for f in fields(self):
            value = getattr(self, f.name)
            if value.shape != (n,):
                raise TorchlightError(f"intent: {f.name} must have shape [{n}], got {tuple(value.shape)}")
        # A point with nothing painted counts for nothing, whatever its weight says.
        nothing = torch.isnan(self.level) & torch.isnan(self.lower) & torch.isnan(self.upper)
        self.weight = torch.where(nothing, torch.zeros_like(self.weight), self.weight)

    @classmethod
    def exact(cls, values: torch.Tensor) -> "Intent":
        """Every point painted with the level ``values [N]`` (a target made by known lights)."""
        values = values.float()
        nan = torch.full_like(values, float("nan"))
        return cls(values, nan, nan.clone(), torch.ones_like(values))

    @classmethod
    def unpainted(cls, count: int, device=None) -> "Intent":
        nan = torch.full((count,), float("nan"), device=device)
        return cls(nan, nan.clone(), nan.clone(), torch.zeros(count, device=device))

    def __len__(self) -> int:
        return self.level.shape[0]

    def subset(self, keep) -> "Intent":
        return Intent(*(getattr(self, f.name)[keep] for f in fields(self)))

    def to(self, device) -> "Intent":
        return Intent(*(getattr(self, f.name).to(device) for f in fields(self)))

    @staticmethod
    def cat(parts: list["Intent"]) -> "Intent":
        return Intent(*(torch.cat([getattr(p, f.name) for p in parts]) for f in fields(Intent)))

    # -- what is asked ----------------------------------------------------------------------------------
    @property
    def painted(self) -> torch.Tensor:
        """``[N]`` bool: the point counts (a level or a bound, weight > 0)."""
        return self.weight > 0

    @property
    def is_exact(self) -> bool:
        """Every point painted with a level and no bounds (a round trip's target)."""
        return bool(self.painted.all() and not torch.isnan(self.level).any()
                    and torch.isnan(self.lower).all() and torch.isnan(self.upper).all())

    @property
    def vote_level(self) -> torch.Tensor:
        """``[N]`` the irradiance a point votes for (paper §4.1's E_s): its level; for a range without a
        level its middle; for a minimum the minimum. A point that only has a maximum asks for darkness,
        which says nowhere where a light is: it votes for nothing (0), as unpainted points do."""
        mid = 0.5 * (self.lower + self.upper)
        goal = torch.where(torch.isnan(self.level), torch.where(torch.isnan(mid), self.lower, mid), self.level)
        return torch.where(self.painted, goal.nan_to_num(0.0), torch.zeros_like(goal)).clamp_min(0)

    @property
    def reference(self) -> torch.Tensor:
        """``[N]`` the scale of each point's error in :meth:`relative_error`: its level, else its
        minimum, else its maximum (0 where unpainted)."""
        ref = torch.where(torch.isnan(self.level), torch.where(torch.isnan(self.lower), self.upper, self.lower), self.level)
        return torch.where(self.painted, ref.nan_to_num(0.0), torch.zeros_like(ref))

    # -- how well a model meets it ----------------------------------------------------------------------
    def linearised(self, model: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The weighted square that equals the penalty near ``model [N]``: ``(goal [N], omega [N])`` with
        ``phi(E) = omega * (goal - E)^2`` + const for E near ``model`` (exact while no bound changes side).
        ``omega`` is 0 where nothing is asked (unpainted, or every bound met)."""
        model = model.to(self.level)
        has_level = ~torch.isnan(self.level)
        below = ~torch.isnan(self.lower) & (model < self.lower)
        above = ~torch.isnan(self.upper) & (model > self.upper)
        count = has_level.to(model) + below.to(model) + above.to(model)
        total = (torch.where(has_level, self.level, 0.0) + torch.where(below, self.lower, 0.0)
                 + torch.where(above, self.upper, 0.0))
        goal = torch.where(count > 0, total / count.clamp_min(1), model)
        return goal, self.weight * count

    def residual(self, model: torch.Tensor) -> torch.Tensor:
        """``[N]`` goal − model at ``model``: positive where light is missing, negative where there is
        too much, 0 where a bound is met or nothing is asked."""
        goal, omega = self.linearised(model)
        return torch.where(omega > 0, goal - model, torch.zeros_like(goal))

    def misses(self, model: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """How ``model [N]`` misses what each point asks, lx: ``(off_level, below, above)``, each ``[N]``:
        model − level, model − minimum where below it (<= 0), model − maximum where above it (>= 0); 0 where
        that part is not given or is met."""
        model = model.to(self.level)
        zero = torch.zeros_like(model)
        given = lambda x: torch.where(torch.isnan(x), zero, x)  # noqa: E731
        return (given(model - self.level), given((model - self.lower).clamp_max(0)),
                given((model - self.upper).clamp_min(0)))

    def penalty(self, model: torch.Tensor) -> torch.Tensor:
        """``[N]`` phi(model), W²/m⁴ (weighted): the squares of :meth:`misses`."""
        off_level, below, above = self.misses(model)
        return self.weight * (off_level.pow(2) + below.pow(2) + above.pow(2))

    def deviation(self, model: torch.Tensor) -> torch.Tensor:
        """``[N]`` signed miss relative to what is asked (:attr:`reference`): the bound ``model`` is outside
        of, else its level; 0 where all is met, NaN where unpainted (the studio's difference view)."""
        off_level, below, above = self.misses(model)
        off = torch.where(above > 0, above, torch.where(below < 0, below, off_level))
        relative = off / self.reference.clamp_min(1e-9)
        return torch.where(self.painted, relative, torch.full_like(relative, float("nan")))

    def relative_error(self, model: torch.Tensor, area: torch.Tensor | float = 1.0) -> float:
        """Painted-area relative RMSE: sqrt(Σ area·phi / Σ area·weight·reference²) over painted points
        (``area`` ``[N]`` m² each, or one number); 0 for a model that meets every level and bound."""
        area = torch.as_tensor(area, dtype=self.level.dtype, device=self.level.device)
        scale = float((area * self.weight * self.reference.pow(2)).sum())
        return float((area * self.penalty(model)).sum() / max(scale, 1e-30)) ** 0.5

    def meets(self, model: torch.Tensor, tolerance: float = 0.2) -> torch.Tensor:
        """``[N]`` bool: within ±``tolerance`` of the level (where painted) and inside the bounds (with the
        same tolerance); False where unpainted."""
        model = model.to(self.level)
        ok = torch.ones_like(model, dtype=torch.bool)
        ok &= torch.isnan(self.level) | ((model - self.level).abs() <= tolerance * self.level.abs())
        ok &= torch.isnan(self.lower) | (model >= (1 - tolerance) * self.lower)
        ok &= torch.isnan(self.upper) | (model <= (1 + tolerance) * self.upper)
        return ok & self.painted

    def with_weight(self, weight: torch.Tensor) -> "Intent":
        return replace(self, weight=weight)


def check_intent(intent: Intent, where: str, item: str = "point") -> Intent:
    """Validates levels and bounds read from ``where``: finite where given, >= 0, lower <= upper,
    weight finite and >= 0; raises :class:`TorchlightError` naming the first bad ``item``."""
    for name in ("level", "lower", "upper"):
        value = getattr(intent, name)
        bad = torch.isinf(value) | (value < 0)
        if bad.any():
            k = int(torch.nonzero(bad)[0])
            raise TorchlightError(f"{where}: {name} at {item} {k} is {float(value[k]):g}; expected a finite "
                                  "irradiance >= 0 (or empty for none)")
    bad = ~torch.isfinite(intent.weight) | (intent.weight < 0)
    if bad.any():
        k = int(torch.nonzero(bad)[0])
        raise TorchlightError(f"{where}: weight at {item} {k} is {float(intent.weight[k]):g}; expected a finite number >= 0")
    crossed = intent.lower > intent.upper
    if crossed.any():
        k = int(torch.nonzero(crossed)[0])
        raise TorchlightError(f"{where}: at {item} {k} the minimum {float(intent.lower[k]):g} is above the maximum "
                              f"{float(intent.upper[k]):g}")
    return intent

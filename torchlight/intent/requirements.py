"""Requirements as lighting standards write them (EN 12464-1): per region (a paint spec's rule) the
maintained mean illuminance Ēm at least ``mean_min`` and the uniformity U0 = Emin / Ē at least
``uniformity``, judged on the region's calculation points. The compliance table lists each: region,
requirement, required, achieved (maintained), pass or fail."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from torchlight.errors import TorchlightError


@dataclass(frozen=True)
class Requirement:
    """What one region must meet: ``mean_min`` (lx, NaN: none) and ``uniformity`` (U0, NaN: none)."""

    region: str
    mean_min: float = float("nan")
    uniformity: float = float("nan")


def compliance(requirements: list[Requirement], regions: list, unit: str = "lx") -> list[dict]:
    """The compliance table: one row per requirement and quantity, from the report's ``regions``
    (:class:`torchlight.intent.report.RegionReport`, matched by name: their ``mean`` and ``u0`` at
    the calculation points, maintained where a maintenance factor applies). A region the report does
    not hold fails, achieved None."""
    by_name = {r.name: r for r in regions}
    rows = []
    for req in requirements:
        region = by_name.get(req.region)
        for quantity, required, achieved, shown in (
                ("mean", req.mean_min, None if region is None else region.mean, f"Ēm >= {req.mean_min:.4g} {unit}"),
                ("uniformity", req.uniformity, None if region is None else region.u0, f"U0 >= {req.uniformity:.2f}")):
            if math.isnan(required):
                continue
            passes = achieved is not None and math.isfinite(achieved) and achieved >= required * (1 - 1e-9)
            rows.append({"region": req.region, "requirement": quantity, "text": shown, "required": required,
                         "achieved": achieved, "pass": bool(passes)})
    return rows


def compliance_lines(rows: list[dict], unit: str = "lx") -> list[str]:
    """The table for the console: a header, then one line per row."""
    if not rows:
        return []
    met = sum(r["pass"] for r in rows)
    lines = [f"compliance: {met} of {len(rows)} requirements met"]
    for r in rows:
        if r["achieved"] is None:
            value = "-"
        elif r["requirement"] == "mean":
            value = f"{r['achieved']:.4g} {unit}"
        elif r["requirement"] == "ugr":
            value = "no glare" if math.isnan(r["achieved"]) else f"{r['achieved']:.1f}"
        else:
            value = f"{r['achieved']:.2f}"
        lines.append(f"  {r['region']:<16} {r['text']:<20} achieved {value:<12} {'pass' if r['pass'] else 'FAIL'}")
    return lines


@dataclass
class PointRequirements:
    """Requirements judged on a run's own points (its fit points): ``region [N]`` int64 the requirement
    each point's region has (-1: none), and per requirement ``mean_min [R]`` and ``uniformity [R]``
    (NaN: none)."""

    region: torch.Tensor
    mean_min: torch.Tensor
    uniformity: torch.Tensor

    @classmethod
    def of(cls, requirements: list[Requirement], names: list[str], rule_at: torch.Tensor) -> "PointRequirements":
        """From a spec's ``requirements``, its rules' ``names`` and the rule at each point ``rule_at [N]``."""
        index = {req.region: k for k, req in enumerate(requirements)}
        lookup = torch.tensor([index.get(name, -1) for name in names] + [-1], dtype=torch.int64)
        return cls(lookup[rule_at.cpu().clamp_min(-1)], torch.tensor([r.mean_min for r in requirements], dtype=torch.float64),
                   torch.tensor([r.uniformity for r in requirements], dtype=torch.float64))

    def shortfall(self, model: torch.Tensor, area: torch.Tensor) -> tuple[float, float]:
        """``(scale, worst)`` for the irradiance ``model [N]`` at the points (area ``[N]`` m² each):
        ``scale`` the least factor on every light's flux that meets every mean (below 1: a dimmed set
        may give less), ``worst`` the smallest achieved / required uniformity (>= 1: all met; uniform
        scaling leaves it). A region without points fails."""
        scale, worst = 0.0, math.inf
        m, a = model.double().cpu(), area.double().cpu()
        for k in range(len(self.mean_min)):
            pts = self.region == k
            if not bool(pts.any()):
                return math.inf, 0.0
            mean = float((a[pts] * m[pts]).sum() / a[pts].sum().clamp_min(1e-30))
            if not math.isnan(float(self.mean_min[k])):
                scale = max(scale, float(self.mean_min[k]) / mean if mean > 0 else math.inf)
            if not math.isnan(float(self.uniformity[k])) and float(self.uniformity[k]) > 0:
                u0 = float(m[pts].min()) / mean if mean > 0 else 0.0
                worst = min(worst, u0 / float(self.uniformity[k]))
        return scale, worst

    def count(self) -> int:
        """How many requirements there are (each region's mean and uniformity where stated)."""
        return int((~torch.isnan(self.mean_min)).sum() + (~torch.isnan(self.uniformity)).sum())

    def count_met(self, model: torch.Tensor, area: torch.Tensor) -> int:
        """How many of the requirements (each mean, each uniformity) ``model`` meets at the points."""
        count = 0
        m, a = model.double().cpu(), area.double().cpu()
        for k in range(len(self.mean_min)):
            pts = self.region == k
            if not bool(pts.any()):
                continue
            mean = float((a[pts] * m[pts]).sum() / a[pts].sum().clamp_min(1e-30))
            count += int(not math.isnan(float(self.mean_min[k])) and mean >= float(self.mean_min[k]))
            u = float(self.uniformity[k])
            count += int(not math.isnan(u) and mean > 0 and float(m[pts].min()) / mean >= u)
        return count

    def met(self, model: torch.Tensor, area: torch.Tensor, margin: float = 0.0) -> bool:
        """Whether ``model`` meets every requirement at the points, by ``margin`` (a fraction) at least."""
        scale, worst = self.shortfall(model, area)
        return scale * (1 + margin) <= 1 + 1e-9 and worst >= 1 + margin - 1e-9


@dataclass(frozen=True)
class Observer:
    """An observer: ``eye`` (m) and the ``view`` direction (made unit), with an optional ``ugr_max``."""

    eye: tuple
    view: tuple
    ugr_max: float = float("nan")


def observers_of(spec, where: str) -> list[Observer]:
    """The ``observers`` of a spec (``[{"eye": [x, y, z], "view": [dx, dy, dz], "ugr_max": U}]``, with a
    spec-wide ``ugr_max``), checked: one line naming the field where one is wrong."""
    entries = spec.get("observers", [])
    default = spec.get("ugr_max", float("nan"))
    if not isinstance(entries, list):
        raise TorchlightError(f"{where}: observers must be a list of {{\"eye\": [x, y, z], \"view\": [dx, dy, dz]}}")
    if "ugr_max" in spec and not entries:
        raise TorchlightError(f"{where}: ugr_max needs observers (\"observers\": [{{\"eye\": ..., \"view\": ...}}])")
    out = []
    for k, entry in enumerate(entries):
        at = f"{where}: observers[{k}]"
        if not isinstance(entry, dict) or set(entry) - {"eye", "view", "ugr_max", "name"}:
            raise TorchlightError(f"{at}: expected {{\"eye\": [x, y, z], \"view\": [dx, dy, dz]}} and optionally "
                                  "\"ugr_max\", \"name\"")
        for key in ("eye", "view"):
            value = entry.get(key)
            if not (isinstance(value, list) and len(value) == 3 and all(isinstance(x, (int, float)) and
                                                                         not isinstance(x, bool) and math.isfinite(x)
                                                                         for x in value)):
                raise TorchlightError(f"{at}.{key} = {value!r}; expected three numbers")
        if float(np.linalg.norm(entry["view"])) == 0:
            raise TorchlightError(f"{at}.view is zero; expected a direction")
        limit = entry.get("ugr_max", default)
        if not (isinstance(limit, (int, float)) and not isinstance(limit, bool)):
            raise TorchlightError(f"{at}.ugr_max = {limit!r}; expected a number")
        out.append(Observer(tuple(float(x) for x in entry["eye"]), tuple(float(x) for x in entry["view"]), float(limit)))
    return out

"""How well lights meet an intent, region by region: the numbers a lighting designer checks (EN 12464-1:
mean, minimum, uniformity U0 = Emin/Emean) and pictures of painted against achieved.

The picture (``report.png``) is drawn by :func:`torchlight.io.render.render_report`.

Regions are a paint spec's rules (where each rule won), or, for other targets, the painted texels
grouped by what is painted there (one level, one bound, one range), or all of them when the levels vary
from texel to texel (a target made by known lights).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

import torch

from torchlight.intent.intent import Intent
from torchlight.intent.requirements import compliance, compliance_lines
from torchlight.units import DEFAULT_UNITS, unit_names

TOLERANCE = 0.2  # within ±20 % of the level (and at most 20 % past a bound) counts as met
MAX_GROUPS = 24  # more distinct painted values than this: the levels vary, one region


@dataclass
class RegionReport:
    """One region's fulfilment (irradiance in the intent's units: lux with lumens, W/m² with watts).

    Attributes:
        name: the rule's name (or what is painted there); painted: the level, bound or range as text.
        area: m²; mean, min, max: achieved, area-weighted mean; u0: min / mean.
        within: share of the area within ±20 % of its level and inside its bounds (20 % slack).
        below, above: share of the area under its minimum, over its maximum (no slack); worst: the
        largest violation of a bound (0 if none).
    """

    name: str
    painted: str
    area: float
    mean: float
    min: float
    max: float
    u0: float
    within: float
    below: float
    above: float
    worst: float
    level: float = float("nan")
    lower: float = float("nan")
    upper: float = float("nan")


@dataclass
class Report:
    """The lights' fulfilment of an intent.

    Attributes:
        regions: per region, a :class:`RegionReport`.
        lights: per light: position (m), normal, power, plane, and ``buys`` (how much higher the painted
            error would be without it, powers refitted; None where not measured).
        total_power: W (or lm); error: painted-area relative RMSE (bounds as hinges); within: share of the
            painted area met; units: "lux" or "W/m2".
        requirements_only: the spec states requirements only (a design): its regions are judged by the
            compliance table, and the summary gives no painted error (the levels it aims at are its own).
    """

    regions: list
    lights: list
    total_power: float
    error: float
    within: float
    units: str = "lux"
    notes: list = field(default_factory=list)
    maintenance_factor: float = 1.0
    total_watts: float | None = None
    compliance: list = field(default_factory=list)
    glare: list = field(default_factory=list)
    requirements_only: bool = False

    def as_dict(self) -> dict:
        out = {"compliance": self.compliance} if self.compliance else {}
        out |= {"units": self.units, "power_unit": self.power_unit, "error": self.error, "within": self.within,
               "total_power": self.total_power, "lights": self.lights,
               "regions": [asdict(r) for r in self.regions], "notes": self.notes}
        if self.glare:
            out["glare"] = self.glare
        if any("product" in light for light in self.lights):
            out["total_watts"] = self.total_watts
        if self.maintenance_factor != 1.0:
            out.update(maintenance_factor=self.maintenance_factor,
                       total_power_maintained=self.total_power * self.maintenance_factor)
        return out

    def with_glare(self, rows: list[dict]) -> "Report":
        """This report with the UGR at each observer (``rows``: ``observer``, ``eye``, ``view``, ``ugr``,
        ``ugr_max``, ``background``) and, where an observer has a ``ugr_max``, a compliance row for it."""
        compliance = list(self.compliance)
        for row in rows:
            if math.isfinite(row["ugr_max"]):
                achieved = row["ugr"]
                passes = achieved is not None and (math.isnan(achieved) or achieved <= row["ugr_max"] + 1e-9)
                compliance.append({"region": row["observer"], "requirement": "ugr", "text": f"UGR <= {row['ugr_max']:g}",
                                   "required": row["ugr_max"], "achieved": achieved, "pass": bool(passes)})
        return replace(self, glare=rows, compliance=compliance)

    def with_products(self, products: list, initial: list) -> "Report":
        """This report with each light's product (``products [L]``, :class:`torchlight.forward.product.Product`),
        its output (a fraction of full output) and input watts at its ``initial [L]`` flux (lm), and the
        total watts (None where a product's file gives none)."""
        lights = [dict(light, product=p.name, output=p.output(f), watts=_finite_or_none(p.watts(f)))
                  for light, p, f in zip(self.lights, products, initial)]
        watts = [light["watts"] for light in lights]
        total = None if any(w is None for w in watts) else float(sum(watts))
        return replace(self, lights=lights, total_watts=total)

    def with_maintenance(self, factor: float) -> "Report":
        """This report of lights in maintained flux (its illuminance maintained, as the run worked) with
        each light's ``power`` and the ``total_power`` initial (``maintained_power`` beside it), the
        factor said (:mod:`torchlight.intent.maintenance`)."""
        if factor == 1.0:
            return self
        lights = [dict(light, power=light["power"] / factor, maintained_power=light["power"]) for light in self.lights]
        note = (f"maintenance factor {factor:g}: the illuminance is maintained (the light after depreciation); "
                f"each light's power is its initial flux, 1/{factor:g} of its maintained flux")
        return replace(self, lights=lights, total_power=self.total_power / factor, notes=self.notes + [note],
                       maintenance_factor=factor)

    @property
    def power_unit(self) -> str:
        return unit_names(self.units)["flux"]

    def summary(self) -> list[str]:
        """Lines for the console: the totals, then one per region."""
        e = unit_names(self.units)["illuminance"]
        flux = f"{self.total_power:.4g} {self.power_unit} in all"
        if self.maintenance_factor != 1.0:
            flux = (f"{self.total_power:.4g} {self.power_unit} initial in all ({self.total_power * self.maintenance_factor:.4g} "
                    f"{self.power_unit} maintained, MF {self.maintenance_factor:g})")
        if self.total_watts is not None:
            flux += f", {self.total_watts:.4g} W"
        lines = compliance_lines(self.compliance, unit=e)
        maintained = " (maintained)" if self.maintenance_factor != 1.0 else ""
        if self.requirements_only:  # the compliance table judges it: each region's light, no painted level
            lines.append(f"{len(self.lights)} light(s), {flux}")
            return lines + [f"  {r.name}: achieved{maintained} mean {r.mean:.4g} {e} (min {r.min:.4g}, max {r.max:.4g}, "
                            f"U0 {r.u0:.2f}) at the report's texels" for r in self.regions]
        lines += [f"{len(self.lights)} light(s), {flux}; painted-area error {100 * self.error:.1f} % (relative RMSE), "
                 f"{100 * self.within:.0f} % of the painted area within ±20 %"]
        for r in self.regions:
            violations = []
            if r.below > 0:
                violations.append(f"{100 * r.below:.0f} % below its minimum")
            if r.above > 0:
                violations.append(f"{100 * r.above:.0f} % above its maximum")
            lines.append(f"  {r.name}: painted {r.painted}; achieved{maintained} mean {r.mean:.4g} {e} (min {r.min:.4g}, max {r.max:.4g}, "
                         f"U0 {r.u0:.2f}), {100 * r.within:.0f} % within ±20 %"
                         + (f"; {', '.join(violations)} (worst by {r.worst:.3g} {e})" if violations else ""))
        return lines


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def painted_text(level: float, lower: float, upper: float, unit: str) -> str:
    """``500 lx``, ``at least 75 lx``, ``at most 30 lx``, ``50-200 lx`` (with a level: ``500 lx (>= 300)``)."""
    f = lambda x: f"{x:.4g}"  # noqa: E731
    if not math.isnan(level):
        bounds = [f">= {f(lower)}"] * (not math.isnan(lower)) + [f"<= {f(upper)}"] * (not math.isnan(upper))
        return f"{f(level)} {unit}" + (f" ({', '.join(bounds)})" if bounds else "")
    if not math.isnan(lower) and not math.isnan(upper):
        return f"{f(lower)}-{f(upper)} {unit}"
    if not math.isnan(lower):
        return f"at least {f(lower)} {unit}"
    return f"at most {f(upper)} {unit}"


def regions_of(intent: Intent, names: list[str] | None = None, region: torch.Tensor | None = None, unit: str = "lx"):
    """``(region [N] int64 (-1 unpainted), names)``: the spec's rules if given, else the painted points
    grouped by what is painted there, named by it (one group when that varies point to point)."""
    painted = intent.painted
    if region is not None and names is not None:
        return torch.where(painted, region, torch.full_like(region, -1)), list(names)
    # What is painted, to 4 digits (interpolated files carry float noise).
    key = torch.stack([intent.level, intent.lower, intent.upper], 1).double()[painted]
    digits = torch.where(key > 0, 10 ** (torch.floor(torch.log10(key.clamp_min(1e-30))) - 3), torch.ones_like(key))
    key = (torch.round(key / digits) * digits).nan_to_num(-1.0)
    out = torch.full((len(intent),), -1, dtype=torch.int64)
    # A level that varies from point to point (a calculation grid) has too many values in one column for
    # groups; told by the column alone, before the rows are compared (a slow sort on a large grid).
    if any(len(torch.unique(key[:, k])) > MAX_GROUPS for k in range(key.shape[1])):
        out[painted] = 0
        return out, ["painted area"]
    unique, inverse = torch.unique(key, dim=0, return_inverse=True)
    if len(unique) > MAX_GROUPS:
        out[painted] = 0
        return out, ["painted area"]
    out[painted] = inverse
    nan = float("nan")
    names = [painted_text(*(nan if float(x) < 0 else float(x) for x in row), unit) for row in unique]
    return out, names


def make_report(intent: Intent, model: torch.Tensor, area: torch.Tensor, lights, *, region=None, names=None,
                units: str = "lux", gains: list | None = None) -> Report:
    """The :class:`Report` of ``model [N]`` (achieved irradiance) against ``intent`` at ``N`` points of
    ``area [N]`` m², for ``lights`` (with ``gains`` per light, what each buys, if known); ``region [N]``
    and ``names``: a spec's rule per point (:meth:`PaintSpec.regions_at_texels`)."""
    unit = unit_names(units)["illuminance"]
    region, names = regions_of(intent, names, region, unit)
    model, area = model.detach().double().cpu(), area.detach().double().cpu()
    intent = intent.to("cpu")
    regions = []
    for k, name in enumerate(names):
        own = region == k
        if not bool(own.any()):
            continue
        a, e = area[own], model[own]
        sub = intent.subset(own)
        mean = float((a * e).sum() / a.sum())
        lo, hi = sub.lower.double(), sub.upper.double()
        below = ~torch.isnan(lo) & (e < lo)
        above = ~torch.isnan(hi) & (e > hi)
        worst = max(float((lo - e)[below].max()) if below.any() else 0.0, float((e - hi)[above].max()) if above.any() else 0.0)
        first = int(torch.nonzero(own)[0])
        level, lower, upper = (float(getattr(intent, f)[first]) for f in ("level", "lower", "upper"))
        varies = not all(bool(torch.isclose(getattr(sub, f), getattr(sub, f)[0], equal_nan=True).all())
                         for f in ("level", "lower", "upper"))
        painted = "varies" if varies else painted_text(level, lower, upper, unit)
        regions.append(RegionReport(
            name=name, painted=painted, area=float(a.sum()), mean=mean, min=float(e.min()), max=float(e.max()),
            u0=float(e.min()) / mean if mean > 0 else 0.0,
            within=float((a * sub.meets(e, TOLERANCE)).sum() / a.sum()),
            below=float((a * below).sum() / a.sum()), above=float((a * above).sum() / a.sum()), worst=worst,
            level=level if not varies else float("nan"), lower=lower if not varies else float("nan"),
            upper=upper if not varies else float("nan")))
    painted_area = area * intent.painted
    per_light = []
    position, normal, power = ([], [], []) if not len(lights) else (
        lights.position.tolist(), lights.normal.tolist(), lights.power.tolist())
    for k in range(len(lights)):
        per_light.append({"position": [round(x, 4) for x in position[k]], "normal": [round(x, 4) for x in normal[k]],
                          "power": power[k], "plane": int(lights.plane[k]) if lights.plane is not None else None,
                          "buys": None if gains is None else float(gains[k])})
    return Report(regions=regions, lights=per_light, total_power=float(lights.power.sum()) if len(lights) else 0.0,
                  error=intent.relative_error(model, area),
                  within=float((area * intent.meets(model, TOLERANCE)).sum() / painted_area.sum().clamp_min(1e-30)),
                  units=units)


def surface_report(scene, target, model: torch.Tensor, lights, *, gains: list | None = None) -> tuple[Report, Intent]:
    """The :class:`Report` of ``model [N]`` (irradiance at the ``N`` covered texels of
    ``scene.texel_points()``) against ``target`` at every covered surface texel, each standing for its
    covered area (mid-air texels hold no surface: they count nowhere); the regions are the target's own
    where it names them (``regions_at_texels``, ``region_names``: a paint spec's rules). What ``torchlight
    locate`` writes to report.json and the studio shows: one definition of the error and the regions.
    Returns ``(report, the intent at the N texels)``."""
    rc, _, _ = scene.texel_points()
    intent = surface_intent(scene, target)
    area = scene.atlas.texel_area()[rc[:, 0], rc[:, 1]]
    regions = target.regions_at_texels() if hasattr(target, "regions_at_texels") else None
    report = make_report(intent, model, area, lights, region=regions, names=getattr(target, "region_names", None),
                         units=getattr(target, "units", DEFAULT_UNITS), gains=gains)
    requirements = getattr(target, "requirements", None)
    if requirements:  # judged on the regions' points, as the report's means and U0 are
        report = replace(report, compliance=compliance(requirements, report.regions,
                                                       unit_names(report.units)["illuminance"]))
    return report, intent


def surface_intent(scene, target) -> Intent:
    """``target``'s intent at the covered texels of ``scene.texel_points()``, the mid-air ones weighing nothing."""
    rc, _, _ = scene.texel_points()
    intent = target.texel_intent(scene)
    surface = ~scene.planes.midair[scene.atlas.texel_plane[rc[:, 0], rc[:, 1]]]
    return intent.with_weight(torch.where(surface, intent.weight, torch.zeros_like(intent.weight)))

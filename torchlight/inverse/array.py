"""Regular arrays: rows × columns of one luminaire at equal spacing on a ceiling, aligned with its axes
(each light in the middle of its cell: half a spacing from the edges), the layout designers usually
hand in. Every array up to ``MAX_ALONG × MAX_ACROSS`` on the largest ceiling of the mount is judged
with the same forward model as any other set; the best is the one with the least error after each
light's price (``min_gain``, what the completion asks a light to buy)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from torchlight.forward.direct import irradiance
from torchlight.errors import TorchlightError
from torchlight.inverse.lightset import standard_lights
from torchlight.inverse.mounts import footprint_margin
from torchlight.inverse.powers import intent_powers
from torchlight.inverse.sampling import decision_points

MAX_ALONG, MAX_ACROSS = 8, 6  # lights along the ceiling's longer and shorter side, at most
DECISION_POINTS = 2048  # about as many fit points as the arrays are ranked on
FACING_DOWN = -0.9  # a ceiling's normal: z below this
# Requirements are judged on a share of the fit points: an array must meet them there by this much, so
# that the report, at every texel, finds them met too (a mean dimmed onto its bound there read 0.3 % low).
MARGIN = 0.02


@dataclass
class ArrayLayout:
    """One regular array: ``along × across`` lights on ``plane``, their places and powers (lm), and its
    relative error at the fit points."""

    plane: int
    along: int
    across: int
    lights: object
    error: float

    def describe(self) -> str:
        return f"a regular array of {self.along} × {self.across} on plane {self.plane}"


def ceiling_plane(scene, mount) -> int | None:
    """The mount's largest plane facing down (a ceiling), or None."""
    planes = scene.planes
    down = (planes.normal[:, 2] < FACING_DOWN) & ~planes.midair & mount.planes
    if not bool(down.any()):
        return None
    area = torch.zeros(scene.num_planes, dtype=torch.float64).index_add_(
        0, scene.atlas.texel_plane[mount.texels].cpu(), scene.atlas.texel_area(torch.float64)[mount.texels].cpu())
    area[~down.cpu()] = -1.0
    return int(area.argmax())


def array_places(scene, mount, plane: int, along: int, across: int) -> torch.Tensor | None:
    """``[along·across, 3]`` the middles of the cells of an ``along × across`` array over ``plane``'s
    bounding rectangle (``along`` on its longer side), or None where one is off the mount."""
    extent = scene.planes.extent[plane]
    nu, nv = (along, across) if float(extent[0]) >= float(extent[1]) else (across, along)
    places = grid_places(scene, plane, nu, nv)
    return places if bool(on_mount(scene, mount, plane, places).all()) else None


def grid_places(scene, plane: int, nu: int, nv: int) -> torch.Tensor:
    """``[nu·nv, 3]`` float32 the middles of ``nu × nv`` equal cells over ``plane``'s bounding rectangle
    (``nu`` along its first axis)."""
    planes = scene.planes
    origin, u, v, extent = (t[plane].double().cpu() for t in (planes.origin, planes.u, planes.v, planes.extent))
    x = (torch.arange(nu, dtype=torch.float64) + 0.5) / nu * extent[0]
    y = (torch.arange(nv, dtype=torch.float64) + 0.5) / nv * extent[1]
    gx, gy = torch.meshgrid(x, y, indexing="ij")
    return (origin + gx.reshape(-1, 1) * u + gy.reshape(-1, 1) * v).float()


def on_mount(scene, mount, plane: int, places: torch.Tensor) -> torch.Tensor:
    """``[N]`` bool: each of ``places`` (on ``plane``) falls on a texel of the mount."""
    atlas = scene.atlas
    col, row = (t.floor().long().cpu() for t in atlas.plane_texels(scene.planes, plane, places.to(scene.planes.origin)))
    (r0, c0), (h, w) = atlas.offset[plane].tolist(), atlas.shape[plane].tolist()
    inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
    out = torch.zeros(len(places), dtype=torch.bool)
    out[inside] = mount.texels.cpu()[row[inside] + r0, col[inside] + c0]
    return out


def array_layouts(scene, mount) -> tuple[int | None, list]:
    """``(plane, layouts)``: the mount's largest ceiling (None: none) and every array that fits on it,
    ``(along, across, places [along·across, 3])`` up to ``MAX_ALONG × MAX_ACROSS``."""
    plane = ceiling_plane(scene, mount)
    if plane is None:
        return None, []
    return plane, [(a, c, p) for a in range(1, MAX_ALONG + 1) for c in range(1, min(a, MAX_ACROSS) + 1)
                   if (p := array_places(scene, mount, plane, a, c)) is not None]


def best_array(scene, fit, params, mount, requirements=None) -> ArrayLayout | None:
    """The regular array (on the mount's largest ceiling, up to ``MAX_ALONG × MAX_ACROSS``) of the least
    error plus ``params.min_gain`` per light at ``fit``'s decision points, every light at one flux: the
    product's output within ``params.flux_range``, or one flux fitted to the intent; its error then at
    every fit point. With ``requirements`` (``points -> PointRequirements``), the array that meets every
    one with the fewest lights, then the least flux (a dimmable product dimmed as far as they allow),
    where any does. None where the mount has no ceiling or no array fits on it."""
    plane, layouts = array_layouts(scene, mount)
    if not layouts:
        return None
    decide = decision_points(scene, fit, DECISION_POINTS)
    places = torch.cat([p for _, _, p in layouts])
    unit = standard_lights(scene, places.to(fit.position.device), torch.full((len(places),), plane),
                           1.0, params.light_size, luminaire=params.luminaire)
    columns = irradiance(decide.position, decide.normal, unit, scene=scene, samples_per_side=params.samples_per_side,
                         per_light=True, progress=False).double()
    judge = None if requirements is None else requirements(decide)
    best, meeting, start = None, None, 0
    for along, across, p in layouts:
        block = columns[:, start:start + len(p)]
        start += len(p)
        flux = _array_flux(block, decide, params)
        error = decide.intent.relative_error((block @ flux).float(), decide.area)
        cost = error + params.min_gain * len(p)
        if best is None or cost < best[0]:
            best = (cost, along, across, p, flux)
        if judge is not None:
            met = meeting_flux(judge, block, flux, decide.area, params)
            key = None if met is None else (len(p), round(float(met.sum()), 3), error)
            if key is not None and (meeting is None or key < meeting[0]):  # fewest, least flux, then best fit
                meeting = (key, along, across, p, met)
    _, along, across, p, flux = meeting if meeting is not None else best
    lights = standard_lights(scene, p.to(fit.position.device), torch.full((len(p),), plane), flux.float(),
                             params.light_size, luminaire=params.luminaire)
    model = fit.light_of(scene, lights, params.samples_per_side).sum(1)
    return ArrayLayout(plane, along, across, lights, fit.intent.relative_error(model, fit.area))


def array_instead(scene, problem, lights, error: float, params) -> ArrayLayout | None:
    """The best regular array where it is the answer, else None (the free layout ``lights`` of relative
    ``error`` at the fit points stays): always with ``params.layout == "array"``; otherwise where, of
    the two, it alone meets the problem's requirements, or meets them with no more lights, or (neither
    meeting them, or none asked) scores better with each light's price (``min_gain``) counted.

    Raises:
        TorchlightError: ``layout == "array"`` and no array fits on the mount's ceiling.
    """
    fit = problem.fit
    # Every luminaire wholly on the ceiling (an array too dense for its openings has its edge rows off it).
    mount = problem.mount.inset(scene, footprint_margin(params.light_size, params.luminaire))
    array = best_array(scene, fit, params, mount, problem.requirements)
    if array is None:
        if params.layout == "array":
            raise TorchlightError("--layout array: the mount has no ceiling a regular array fits on (every place of "
                                  "one must be mountable)")
        return None
    if params.layout == "array":
        return array
    price = lambda e, count: e + params.min_gain * count  # noqa: E731
    cheaper = price(array.error, len(array.lights)) < price(error, len(lights))
    judge = problem.requirements_at(fit)
    if judge is None:
        return array if cheaper else None
    meets = lambda trial: len(trial) > 0 and judge.met(fit.light_of(scene, trial, params.samples_per_side).sum(1),  # noqa: E731
                                                       fit.area, MARGIN)
    array_meets, free_meets = meets(array.lights), meets(lights)
    if array_meets != free_meets:
        return array if array_meets else None
    if array_meets:
        return array if len(array.lights) <= len(lights) else None
    return array if cheaper else None


def _array_flux(block: torch.Tensor, points, params) -> torch.Tensor:
    """``[N]`` lm of an array's lights (``block [D, N]`` their light per lm): within the product's
    ``flux_range`` each, or one flux for all fitted to the intent."""
    if params.flux_range is not None:
        low, high = params.flux_range
        return intent_powers(block, points.intent, points.area, lower=float(low), upper=float(high))
    one = intent_powers(block.sum(1, keepdim=True), points.intent, points.area)
    return one.expand(block.shape[1]).clone()


def meeting_flux(judge, block: torch.Tensor, flux: torch.Tensor, area: torch.Tensor, params,
                 bounds: tuple[torch.Tensor, torch.Tensor] | None = None) -> torch.Tensor | None:
    """The least flux ``[N]`` (lm) with which the array (``block [D, N]``, light per lm) meets every
    requirement of ``judge``: its fitted ``flux`` or all lights at full output, dimmed (or raised)
    together within the product's range (``params.flux_range``, or each light's own ``bounds``: lowest
    and highest ``[N]`` lm, a mix of products); None where neither does."""
    if bounds is None:
        low, high = params.flux_range if params.flux_range is not None else (0.0, math.inf)
        low, high = (torch.full_like(flux, float(x)) for x in (low, high))
    else:
        low, high = (b.to(flux) for b in bounds)
    starts = [flux] + ([high.clone()] if bool(torch.isfinite(high).all()) else [])
    best = None
    for start in starts:
        scale, worst = judge.shortfall(block @ start, area)
        if not (math.isfinite(scale) and worst >= 1 + MARGIN - 1e-9):
            continue
        scaled = start * max(scale * (1 + MARGIN), 0.0)
        if bool((scaled > high * (1 + 1e-9)).any()):
            continue  # more light than the product gives
        scaled = torch.minimum(torch.maximum(scaled, low), high)
        if judge.met(block @ scaled, area, MARGIN) and (best is None or float(scaled.sum()) < float(best.sum())):
            best = scaled
    return best

"""Lights on a ceiling module: suspended ceilings and lighting tracks come in cells of a fixed size
(600 mm tiles, 625 mm in parts of Europe); a luminaire sits in the middle of one."""
from __future__ import annotations

from dataclasses import replace

import torch

from torchlight.forward.direct import irradiance
from torchlight.forward.lights import Lights
from torchlight.inverse.powers import intent_powers


def module_centres(scene, lights: Lights, module: float) -> torch.Tensor:
    """``[L, 3]`` the centre of the ``module``-metre cell each light is in, on its plane's grid (cells
    counted from the corner of the plane's bounding rectangle, where a room's ceiling starts). Lights
    on mid-air planes keep their place (a pendant hangs where its cable is)."""
    planes = scene.planes
    origin, u, v = planes.origin[lights.plane], planes.u[lights.plane], planes.v[lights.plane]
    offset = lights.position - origin
    a, b = (offset * u).sum(1), (offset * v).sum(1)
    a, b = (torch.floor(a / module) + 0.5) * module, (torch.floor(b / module) + 0.5) * module
    # The last cell of a plane whose size is no multiple of the module may end outside it: the centre of
    # what is left of it then.
    extent = planes.extent[lights.plane]
    a = torch.minimum(a, 0.5 * (torch.floor(extent[:, 0] / module) * module + extent[:, 0]))
    b = torch.minimum(b, 0.5 * (torch.floor(extent[:, 1] / module) * module + extent[:, 1]))
    snapped = origin + a[:, None] * u + b[:, None] * v
    return torch.where(planes.midair[lights.plane][:, None], lights.position, snapped)


def snap_to_modules(scene, fit, lights: Lights, module: float, mount, samples_per_side: int = 3,
                    flux_range: tuple[float, float] | None = None) -> Lights:
    """Moves every light to its module centre (kept on the mount), merges lights that land in one cell
    (powers summed) and fits the powers again on the intent at ``fit`` (:class:`VotePoints`)."""
    position = mount.keep_on(scene, module_centres(scene, lights, module), lights.plane, margin=0.5 * float(lights.size.max()))
    lights = replace(lights, position=position)
    keep = torch.ones(len(lights), dtype=torch.bool)
    power = lights.power.clone()
    for a in range(len(lights)):
        for b in range(a + 1, len(lights)):
            if keep[a] and keep[b] and float((position[a] - position[b]).norm()) < 1e-6:
                power[a] += power[b]
                keep[b] = False
    lights = replace(lights, power=power).subset(keep)
    unit = replace(lights, power=torch.ones_like(lights.power))
    columns = irradiance(fit.position, fit.normal, unit, scene=scene, samples_per_side=samples_per_side,
                         per_light=True, progress=False)
    low, high = flux_range if flux_range is not None else (None, None)
    flux = intent_powers(columns, fit.intent, fit.area, lower=low, upper=high)
    return replace(lights, power=flux.to(lights.power)).subset(flux > 0)

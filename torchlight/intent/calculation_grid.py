"""Calculation points where requirements are judged, laid out as EN 12464-1 lays them out, so that the
figures compare with other tools: on each plane of a region a grid of cell centres at spacing

    p = 0.2 · 5^log10(d)   (m; d the longer side of the region's part on that plane, p at most 10 m)

Floor grids leave out a 0.5 m band at the walls (the standard's band for task and floor grids) and
the floor that furniture covers (nobody sees the floor under a desk); every grid leaves out what
furniture stands against (the wall behind a shelf: its first hit straight out is the inside of a
piece of furniture), and strips narrower than 0.25 m (a door's jamb) where the region has wider
surfaces. Each point stands for its cell's area: a region's Ēm is their area-weighted mean, its U0
the smallest point over it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from torchlight._open3d import o3d
from torchlight.scene.lookup import texel_faces
from torchlight.scene.reflectance import CLASSES, surface_classes

WALL_BAND = 0.5  # m of a floor grid left out along its edges
MAX_SPACING = 10.0  # m, the standard's largest spacing
FURNITURE_ABOVE = 2.0  # m: a floor point with furniture this close straight above it is covered
MIN_SIDE = 0.25  # m: a region's part narrower than this gets no grid (where the region has wider ones)


def spacing(longer_side: float) -> float:
    """EN 12464-1's grid spacing (m) for an area whose longer side is ``longer_side`` m."""
    return min(0.2 * 5 ** math.log10(max(longer_side, 1e-3)), MAX_SPACING)


@dataclass
class CalculationGrid:
    """Calculation points: ``position [N, 3]`` (m), ``normal [N, 3]``, ``area [N]`` (m² each stands
    for), ``region [N]`` int64 the requirement each belongs to (an index into ``requirements``, a list
    of :class:`torchlight.intent.requirements.Requirement`)."""

    position: torch.Tensor
    normal: torch.Tensor
    area: torch.Tensor
    region: torch.Tensor
    requirements: list

    @property
    def names(self) -> list[str]:
        return [r.region for r in self.requirements]

    def __len__(self) -> int:
        return len(self.region)

    def regions(self, values: torch.Tensor) -> list:
        """Per region with points, its ``name``, area-weighted ``mean`` and ``u0`` of ``values [N]`` (lx at
        the points): what :func:`torchlight.intent.requirements.compliance` reads."""
        values, area = values.detach().double().cpu(), self.area.double()
        out = []
        for k, name in enumerate(self.names):
            own = self.region == k
            if not bool(own.any()):
                continue
            mean = float((values[own] * area[own]).sum() / area[own].sum())
            out.append(GridRegion(name, mean, float(values[own].min()) / mean if mean > 0 else 0.0, int(own.sum())))
        return out


@dataclass
class GridRegion:
    name: str
    mean: float
    u0: float
    points: int


def calculation_grid(scene, target) -> CalculationGrid | None:
    """The calculation points of ``target``'s requirements (a paint spec's ``mean_min`` or ``uniformity``
    rules), None without any: every plane a required region covers gets its own grid."""
    requirements = getattr(target, "requirements", None)
    if not requirements or not hasattr(target, "regions_at_texels"):
        return None
    atlas, planes = scene.atlas, scene.planes
    rc, _, _ = scene.texel_points()
    rule = target.regions_at_texels().cpu()
    texel_plane = atlas.texel_plane.cpu()[rc[:, 0], rc[:, 1]]
    face, _ = texel_faces(scene)
    floor = torch.from_numpy(surface_classes(scene) == CLASSES.index("floor"))[face.cpu()]
    midair = planes.midair.cpu()[texel_plane]
    rule_names = [r.name for r in target.rules]
    names = [req.region for req in requirements]
    positions, normals, areas, regions, floors = [], [], [], [], []
    for k, name in enumerate(names):
        chosen = (rule == rule_names.index(name)) & ~midair
        parts = [chosen & (texel_plane == plane) for plane in torch.unique(texel_plane[chosen]).tolist()]
        # Strips (a door's jamb, a shelf's edge) are no surface to lay a grid on, where the region has others.
        wide = [own for own in parts if _shorter_side(scene, rc[own]) >= MIN_SIDE]
        for own in wide or parts:
            plane = int(texel_plane[own][0])
            on_floor = bool(floor[own].float().mean() > 0.5)
            position, area = _plane_grid(scene, plane, rc[own], band=on_floor)
            positions.append(position)
            normals.append(planes.normal.cpu()[plane].float().expand(len(position), 3))
            areas.append(area)
            regions.append(torch.full((len(position),), k, dtype=torch.int64))
            floors.append(torch.full((len(position),), on_floor))
    if not positions:
        return None
    position, normal, area, region, on_floor = (torch.cat(x) for x in (positions, normals, areas, regions, floors))
    distance, inside = _furniture_in_front(scene, position, normal)
    keep = ~inside & ~(on_floor & (distance < FURNITURE_ABOVE))
    return CalculationGrid(position[keep], normal[keep].contiguous(), area[keep], region[keep], list(requirements))


def _shorter_side(scene, rc: torch.Tensor) -> float:
    """The shorter side (m) of the bounding rectangle of texels ``rc [T, 2]`` of one plane."""
    return (float(min(rc[:, 0].max() - rc[:, 0].min(), rc[:, 1].max() - rc[:, 1].min())) + 1) * scene.atlas.texel


def _plane_grid(scene, plane: int, rc: torch.Tensor, band: bool) -> tuple[torch.Tensor, torch.Tensor]:
    """The cell centres ``[n, 3]`` and cell areas ``[n]`` of the grid over a region's texels ``rc [T, 2]``
    of one ``plane`` (``band``: without the edge band where that leaves any)."""
    atlas, planes = scene.atlas, scene.planes
    texel = atlas.texel
    r0, c0 = atlas.offset[plane].tolist()
    h, w = atlas.shape[plane].tolist()
    mask = torch.zeros(h, w, dtype=torch.bool)
    mask[rc[:, 0] - r0, rc[:, 1] - c0] = True
    if band:
        width = int(round(WALL_BAND / texel))
        inner = ~torch.nn.functional.max_pool2d((~mask).float()[None, None], 2 * width + 1, stride=1,
                                                  padding=width)[0, 0].bool()
        # (the pooling pads with zeros: beyond the plane's rectangle counts as outside, so pad by hand)
        inner[:width], inner[-width:], inner[:, :width], inner[:, -width:] = False, False, False, False
        if bool(inner.any()):
            mask = inner
    rows, cols = torch.nonzero(mask, as_tuple=True)
    y0, y1 = float(rows.min()), float(rows.max()) + 1  # texel units, v
    x0, x1 = float(cols.min()), float(cols.max()) + 1  # u
    p = spacing(max(x1 - x0, y1 - y0) * texel) / texel
    nx, ny = max(1, math.ceil((x1 - x0) / p - 1e-9)), max(1, math.ceil((y1 - y0) / p - 1e-9))
    sx, sy = (x1 - x0) / nx, (y1 - y0) / ny
    gx, gy = torch.meshgrid(x0 + (torch.arange(nx) + 0.5) * sx, y0 + (torch.arange(ny) + 0.5) * sy, indexing="ij")
    gx, gy = gx.reshape(-1), gy.reshape(-1)
    inside = mask[gy.long().clamp(0, h - 1), gx.long().clamp(0, w - 1)]
    gx, gy = gx[inside].double(), gy[inside].double()
    origin, u, v = (t[plane].cpu().double() for t in (planes.origin, planes.u, planes.v))
    position = origin + (gx * texel)[:, None] * u + (gy * texel)[:, None] * v
    return position.float(), torch.full((len(gx),), sx * sy * texel * texel, dtype=torch.float64)


def _furniture_in_front(scene, points: torch.Tensor, normals: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """``([N] distance, [N] inside)``: the distance (m) from each point along its normal to the first
    surface where that is furniture (inf where it is not, or nothing is hit), and whether that surface
    is furniture seen from behind (the point lies inside a piece of furniture standing on it)."""
    if len(points) == 0:
        return torch.zeros(0, dtype=torch.float64), torch.zeros(0, dtype=torch.bool)
    rays = torch.cat([points + 1e-3 * normals, normals], 1).numpy().astype(np.float32)
    hit = scene.raycaster.cast_rays(o3d.core.Tensor(rays))
    face = hit["primitive_ids"].numpy().astype(np.int64)
    distance = hit["t_hit"].numpy()
    furniture = surface_classes(scene) == CLASSES.index("furniture")
    ok = np.isfinite(distance) & (face >= 0) & (face < len(furniture))
    hit_furniture = np.zeros(len(points), dtype=bool)
    hit_furniture[ok] = furniture[face[ok]]
    out = np.full(len(points), np.inf)
    out[hit_furniture] = distance[hit_furniture]
    facing = np.zeros(len(points))
    facing[hit_furniture] = np.einsum("ij,ij->i", scene.mesh.face_normals[face[hit_furniture]],
                                      normals.numpy()[hit_furniture])
    return torch.from_numpy(out), torch.from_numpy(facing > 0)

"""Vote points: Poisson-disc samples over the scene's surfaces, independent of the tessellation."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import open3d as o3d
import torch

from torchlight.errors import TorchlightError

# Disc radius r = DISC_CONSTANT / sqrt(density): with OVERSAMPLE candidates per wanted point, dart
# elimination then keeps about `density` points per m² (measured in tests/test_sampling.py).
DISC_CONSTANT = 0.68
OVERSAMPLE = 4


@dataclass
class VotePoints:
    """``S`` vote points on mesh planes.

    Attributes:
        position, normal: ``[S, 3]`` metres, unit normals (their face's).
        plane: ``[S]`` int64 plane of each point.
        irradiance: ``[S]`` target E_s at each point (W/m²).
        area: m² of surface each point stands for (total area / S).
    """

    position: torch.Tensor
    normal: torch.Tensor
    plane: torch.Tensor
    irradiance: torch.Tensor
    area: float

    def __len__(self) -> int:
        return self.position.shape[0]

    def subset(self, keep: torch.Tensor) -> "VotePoints":
        return VotePoints(self.position[keep], self.normal[keep], self.plane[keep], self.irradiance[keep], self.area)


def _area_uniform(scene, count: int, generator: torch.Generator):
    """``count`` points uniform by area over the mesh faces: positions, face indices."""
    mesh = scene.mesh
    areas = torch.from_numpy(mesh.face_areas)
    face = torch.multinomial(areas, count, replacement=True, generator=generator)
    a, b = torch.rand(count, generator=generator, dtype=torch.float64), torch.rand(count, generator=generator, dtype=torch.float64)
    flip = a + b > 1
    a, b = torch.where(flip, 1 - a, a), torch.where(flip, 1 - b, b)
    corners = torch.from_numpy(mesh.vertices[mesh.faces])[face]
    points = corners[:, 0] + a[:, None] * (corners[:, 1] - corners[:, 0]) + b[:, None] * (corners[:, 2] - corners[:, 0])
    return points, face


def _disc_elimination(points: torch.Tensor, plane: torch.Tensor, radius: float, generator: torch.Generator,
                      max_neighbours: int = 32) -> torch.Tensor:
    """Keeps a Poisson-disc subset: the result of dart throwing in a random order (each point kept unless
    an earlier kept point of the same plane lies within ``radius``), computed in parallel rounds (Luby).

    Returns:
        ``[count]`` bool, the kept points.
    """
    count = points.shape[0]
    # Discs are per plane: a 4th coordinate puts planes 1 m (> radius) apart, so furniture that
    # overlaps in space does not crowd the neighbour lists.
    keyed = torch.cat([points.float(), plane.float()[:, None] * max(1.0, 2 * radius)], 1).numpy()
    keyed = o3d.core.Tensor(np.ascontiguousarray(keyed))
    index = o3d.core.nns.NearestNeighborSearch(keyed)
    index.hybrid_index(radius)
    nbr = torch.from_numpy(index.hybrid_search(keyed, radius, max_neighbours)[0].numpy()).long()
    src = torch.arange(count)[:, None].expand_as(nbr)
    edge = (nbr >= 0) & (nbr != src)
    src, dst = src[edge], nbr[edge]
    # Conflicts both ways, so a neighbour list cut at max_neighbours on one side still counts.
    a, b = torch.cat([src, dst]), torch.cat([dst, src])
    priority = torch.randperm(count, generator=generator)
    state = torch.zeros(count, dtype=torch.int8)  # 0 undecided, 1 kept, -1 removed
    while True:
        undecided = state == 0
        if not undecided.any():
            return state == 1
        live = undecided[b]
        # Kept: no undecided neighbour comes earlier in the dart order.
        first = torch.full((count,), count, dtype=priority.dtype).scatter_reduce(
            0, a[live], priority[b[live]], reduce="amin")
        keep = undecided & (priority < first)
        state[keep] = 1
        near_kept = torch.zeros(count, dtype=torch.bool)
        near_kept[a[keep[b]]] = True
        state[undecided & ~keep & near_kept] = -1


def sample_surface(scene, *, density: float = 20.0, seed: int = 0):
    """Poisson-disc points over all mesh planes: ``(position [S, 3], normal [S, 3], plane [S], area)``,
    ``area`` being the m² each point stands for."""
    if not (math.isfinite(density) and density > 0):
        raise TorchlightError(f"density must be a positive number of vote points per m², got {density}")
    generator = torch.Generator().manual_seed(int(seed))
    total_area = float(scene.mesh.face_areas.sum())
    wanted = max(1, round(density * total_area))
    if wanted > 20_000_000:
        raise TorchlightError(f"density {density}/m² over {total_area:.0f} m² asks for {wanted} vote points; lower it")
    points, face = _area_uniform(scene, OVERSAMPLE * wanted, generator)
    plane = scene.face_plane[face]
    kept = _disc_elimination(points, plane, DISC_CONSTANT / math.sqrt(density), generator)
    points, face, plane = points[kept].float(), face[kept], plane[kept]
    normals = torch.from_numpy(scene.mesh.face_normals).float()[face]
    device = scene.device
    return points.to(device), normals.to(device), plane.to(device), total_area / len(points)


def vote_points(scene, target, *, density: float = 20.0, seed: int = 0) -> VotePoints:
    """Poisson-disc vote points over all mesh planes, with the target looked up at each (unlit points
    included: they vote for nothing but still tell the pipeline where no light may shine).

    Args:
        scene: the :class:`torchlight.Scene` (mid-air planes carry no target and get no points).
        target: a :class:`torchlight.Target`.
        density: vote points per m² (the paper's default is 20).
        seed: makes the points deterministic.
    """
    points, normals, plane, area = sample_surface(scene, density=density, seed=seed)
    irradiance = target.at(points, normals).float().to(points.device)
    return VotePoints(points, normals, plane, irradiance, area)


def uniform_surface_points(scene, count: int, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """``count`` seeded, area-uniform random points ``[N, 3]`` on the scene's mesh faces, with their faces'
    normals ``[N, 3]`` (float32): independent probes for checking against other simulators."""
    g = np.random.default_rng(seed)
    mesh = scene.mesh
    face = g.choice(len(mesh.faces), count, p=mesh.face_areas / mesh.face_areas.sum())
    a, b = g.random(count), g.random(count)
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    c = mesh.vertices[mesh.faces[face]]
    points = c[:, 0] + a[:, None] * (c[:, 1] - c[:, 0]) + b[:, None] * (c[:, 2] - c[:, 0])
    return torch.tensor(points).float(), torch.tensor(mesh.face_normals[face]).float()

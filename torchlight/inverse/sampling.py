"""Points that carry the intent: Poisson-disc vote points over the scene's surfaces, independent of the
tessellation, and the painted texels the fit is judged on."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import torch

from torchlight import ops
from torchlight.errors import TorchlightError
from torchlight.fingerprint import fingerprint
from torchlight.intent.intent import Intent
from torchlight.memory import check_memory

# Disc radius r = DISC_CONSTANT / sqrt(density): with OVERSAMPLE candidates per wanted point, dart
# elimination then keeps about `density` points per m² (measured in tests/test_sampling.py).
DISC_CONSTANT = 0.68
OVERSAMPLE = 4
# A small scene (a Cornell box: 2 m² of surface) gets at least this many vote points, however low the
# density, but never more than one per texel: voting needs points on every surface to find a light.
MIN_VOTE_POINTS = 1000
# Bytes per vote point at the peak of sampling (its OVERSAMPLE candidates in float64, their disc test) and of
# the voting after (its intent, contours and visibility per plane); 20 M points are refused in any case.
BYTES_PER_VOTE_POINT = 600
MAX_VOTE_POINTS = 20_000_000
R2_STEPS = (0.7548776662466927, 0.5698402909980532)  # 1/ρ, 1/ρ² (ρ: the plastic number): see decision_points


@dataclass
class VotePoints:
    """``S`` surface points on mesh planes with the intent at each: vote points, or the texels a fit
    is judged on.

    Attributes:
        position, normal: ``[S, 3]`` metres, unit normals (their face's).
        plane: ``[S]`` int64 plane of each point.
        intent: the :class:`Intent` at the points (a ``[S]`` tensor of irradiance is taken as an intent
            painted exactly, as in 0.1).
        area: ``[S]`` m² of surface each point stands for (or one number for all).
    """

    position: torch.Tensor
    normal: torch.Tensor
    plane: torch.Tensor
    intent: Intent
    area: torch.Tensor
    _light: dict = field(default_factory=dict, repr=False, compare=False)  # the last lights' light_of

    def __post_init__(self):
        if torch.is_tensor(self.intent):
            self.intent = Intent.exact(self.intent)
        if not torch.is_tensor(self.area) or self.area.dim() == 0:
            self.area = torch.full((len(self.position),), float(self.area), device=self.position.device)

    def __len__(self) -> int:
        return self.position.shape[0]

    @property
    def irradiance(self) -> torch.Tensor:
        """``[S]`` E_s each point votes for (W/m²): :attr:`Intent.vote_level`."""
        return self.intent.vote_level

    def subset(self, keep: torch.Tensor) -> "VotePoints":
        return VotePoints(self.position[keep], self.normal[keep], self.plane[keep], self.intent.subset(keep),
                          self.area[keep])

    def with_intent(self, intent: Intent) -> "VotePoints":
        return VotePoints(self.position, self.normal, self.plane, intent, self.area)

    def with_area(self, area: torch.Tensor) -> "VotePoints":
        return VotePoints(self.position, self.normal, self.plane, self.intent, area)

    def light_of(self, scene, lights, samples_per_side: int = 3) -> torch.Tensor:
        """``[S, L]`` each of ``lights``' direct light at the points (area form, shadows), W/m². The answer
        for the last lights asked about is kept: a run asks about the lights it ends with several times
        (their significance, the error of the set, the error it reports)."""
        from torchlight.forward.direct import irradiance  # noqa: PLC0415  (the forward model builds on points)

        key = (id(scene), samples_per_side, fingerprint(lights.position, lights.normal, lights.power, lights.size,
                                                        lights.aim), id(lights.luminaire))
        if key not in self._light:
            self._light.clear()
            self._light[key] = irradiance(self.position, self.normal, lights, scene=scene,
                                          samples_per_side=samples_per_side, per_light=True, progress=False).detach()
        return self._light[key]

    def painted(self) -> "VotePoints":
        """The points that count (painted: unpainted ones neither vote nor are judged)."""
        return self.subset(self.intent.painted)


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


def _disc_elimination(points: torch.Tensor, plane: torch.Tensor, radius: float, generator: torch.Generator) -> torch.Tensor:
    """Keeps a Poisson-disc subset: dart throwing in a random order (each point kept unless an earlier
    kept point of the same plane lies within ``radius``; :func:`torchlight.ops.poisson_disc`).

    Returns:
        ``[count]`` bool, the kept points.
    """
    priority = torch.randperm(points.shape[0], generator=generator)  # the dart order's rank of each point
    return ops.poisson_disc(points.float(), plane, torch.argsort(priority), radius)


def vote_density(scene, density: float) -> float:
    """The vote points per m² a run uses: ``density``, raised where the scene would get fewer than
    :data:`MIN_VOTE_POINTS` (to at most one per texel)."""
    return max(density, min(MIN_VOTE_POINTS / float(scene.mesh.face_areas.sum()), 1.0 / scene.texel ** 2))


def sample_surface(scene, *, density: float = 20.0, seed: int = 0):
    """Poisson-disc points over all mesh planes: ``(position [S, 3], normal [S, 3], plane [S], area)``,
    ``area`` being the m² each point stands for. The density is raised where it would give fewer than
    :data:`MIN_VOTE_POINTS` points (to at most one per texel)."""
    if not (math.isfinite(density) and density > 0):
        raise TorchlightError(f"density must be a positive number of vote points per m², got {density}")
    generator = torch.Generator().manual_seed(int(seed))
    total_area = float(scene.mesh.face_areas.sum())
    density = vote_density(scene, density)
    wanted = max(1, round(density * total_area))
    if wanted > MAX_VOTE_POINTS:
        raise TorchlightError(f"density {density:g}/m² over {total_area:.0f} m² asks for {wanted} vote points, more than "
                              f"{MAX_VOTE_POINTS}; a density of at most {density * MAX_VOTE_POINTS / wanted:.3g}/m² fits")
    check_memory(wanted * BYTES_PER_VOTE_POINT, f"density {density:g}/m² over {total_area:.0f} m² asks for {wanted} "
                 "vote points", lambda factor: f"a density of at most {density / factor:.3g}/m² fits")
    points, face = _area_uniform(scene, OVERSAMPLE * wanted, generator)
    plane = scene.face_plane[face]
    kept = _disc_elimination(points, plane, DISC_CONSTANT / math.sqrt(density), generator)
    points, face, plane = points[kept].float(), face[kept], plane[kept]
    normals = torch.from_numpy(scene.mesh.face_normals).float()[face]
    device = scene.device
    return points.to(device), normals.to(device), plane.to(device), total_area / len(points)


def vote_points(scene, target, *, density: float = 20.0, seed: int = 0, timings: dict | None = None) -> VotePoints:
    """Poisson-disc vote points over all mesh planes, with the intent looked up at each (unlit points
    included: they vote for nothing but still tell the pipeline where no light may shine; unpainted
    ones too, with weight 0: :meth:`VotePoints.painted` drops them).

    Args:
        scene: the :class:`torchlight.Scene` (mid-air planes carry no target and get no points).
        target: a :class:`torchlight.Target`.
        density: vote points per m² (the paper's default is 20).
        seed: makes the points deterministic.
        timings: stage seconds (``sampling``, ``target lookup``) go in here.
    """
    timings = {} if timings is None else timings
    t = time.perf_counter()
    points, normals, plane, area = sample_surface(scene, density=density, seed=seed)
    timings["sampling"] = time.perf_counter() - t
    t = time.perf_counter()
    intent = target.intent_at(points, normals).to(points.device)
    timings["target lookup"] = time.perf_counter() - t
    return VotePoints(points, normals, plane, intent, torch.full((len(points),), area, device=points.device))


def _lattice(ij: torch.Tensor, plane: torch.Tensor, candidates: torch.Tensor, stride: int) -> torch.Tensor:
    """``[N]`` bool: the ``candidates`` on every ``stride``-th row and column of their plane's texel
    lattice ``ij [N, 2]`` (from half a stride in); a plane with candidates none of which is on it keeps
    the one nearest its middle."""
    if stride == 1:
        return candidates.clone()
    return _middle_of_missed(candidates & ((ij % stride) == stride // 2).all(1), candidates, plane, ij.double())


def _middle_of_missed(kept: torch.Tensor, candidates: torch.Tensor, plane: torch.Tensor, coordinates: torch.Tensor) -> torch.Tensor:
    """``kept [N]`` bool (in place), with one point more for every plane that has ``candidates`` but
    none of them kept: its candidate nearest their middle (``coordinates [N, d]``)."""
    missing = torch.zeros(int(plane.max()) + 1 if len(plane) else 0, dtype=torch.bool, device=plane.device)
    missing[plane[candidates]] = True
    missing[plane[kept]] = False
    for p in torch.nonzero(missing)[:, 0].tolist():
        own = torch.nonzero(candidates & (plane == p))[:, 0]
        middle = coordinates[own].mean(0)
        kept[own[int((coordinates[own] - middle).norm(dim=1).argmin())]] = True
    return kept


def decision_points(scene, fit: VotePoints, count: int) -> VotePoints:
    """At most about ``count`` of the ``fit`` points, each standing for its share of its plane's area:
    a point on line i along a plane's u axis and line j along its v axis is kept where
    frac(i·a + j·b) < 1/n (n = len(fit) / count rounded up; a, b: the R2 low-discrepancy sequence's
    irrational steps; a plane none of whose points is kept keeps its point nearest its middle).

    Every row and column of every plane keeps about 1/n of its points, and the choice has no period:
    a stride over all the points skips narrow strips (the edge of a wall a box paints), and a regular
    sub-lattice aliases with a building's regular walls (the teaser's error over the four phases of a
    2-by-2 lattice: 57.2 to 62.8 %, at all its texels 60.2 %)."""
    n = math.ceil(len(fit) / count)
    if n <= 1:
        return fit
    plane, count_planes = fit.plane, scene.num_planes
    phase = torch.zeros(len(fit), dtype=torch.float64, device=plane.device)
    for axis, step in ((scene.planes.u, R2_STEPS[0]), (scene.planes.v, R2_STEPS[1])):
        line = _line_ranks(plane, (fit.position * axis.to(fit.position)[plane]).sum(1) / scene.atlas.texel, count_planes)
        phase += line.double() * step
    everyone = torch.ones(len(fit), dtype=torch.bool, device=plane.device)
    keep = _middle_of_missed(torch.frac(phase) < 1.0 / n, everyone, plane, fit.position)
    area = fit.area.double()
    plane_area = torch.zeros(count_planes, dtype=area.dtype, device=area.device).index_add_(0, plane, area)
    kept_area = torch.zeros_like(plane_area).index_add_(0, plane[keep], area[keep])
    decide = fit.subset(keep)
    return decide.with_area((area[keep] * (plane_area / kept_area.clamp_min(1e-30))[decide.plane]).to(fit.area.dtype))


def _line_ranks(plane: torch.Tensor, coordinate: torch.Tensor, count_planes: int) -> torch.Tensor:
    """``[N]`` which line of its plane's points each point is on, 0, 1, ... in the order of
    ``coordinate`` (texels along one of the plane's axes; the points lie on the texel lattice)."""
    low = torch.full((count_planes,), math.inf, dtype=coordinate.dtype, device=coordinate.device)
    low = low.scatter_reduce_(0, plane, coordinate, "amin")
    offset = torch.round(coordinate - low[plane]).long()  # whole texels from the plane's first line
    key = plane.long() * (int(offset.max()) + 1) + offset
    _, line = torch.unique(key, return_inverse=True)  # ascending: a plane's lines are consecutive
    first = torch.full((count_planes,), len(key), dtype=line.dtype, device=line.device).scatter_reduce_(0, plane, line, "amin")
    return line - first[plane]


def texel_points(scene, target, *, max_points: int = 16384, max_lookups: int = 65536, painted_only: bool = False) -> VotePoints:
    """The covered atlas texels as points carrying the intent, each standing for its covered area
    (coverage · texel²): the regular quadrature a fit is judged on (mid-air planes hold none).

    The intent is looked up at every texel, or at every s-th row and column of each plane where there
    are more than ``max_lookups``; with ``painted_only`` the unpainted are dropped, and where more than
    ``max_points`` remain, a coarser lattice of them is kept. A kept texel stands for the texels of its
    lattice cell (a plane too small for the lattice keeps its middle texel, standing for all of it)."""
    atlas = scene.atlas
    rc, centre, normal = scene.texel_points()
    plane = atlas.texel_plane[rc[:, 0], rc[:, 1]]
    area = atlas.texel_area()[rc[:, 0], rc[:, 1]]
    ij = atlas.texel_ij[rc[:, 0], rc[:, 1]]
    surface = ~scene.planes.midair[plane]  # mid-air planes hold lights, not surfaces
    plane_area = torch.zeros(scene.num_planes, dtype=area.dtype, device=area.device).index_add_(0, plane, area)

    def thin(candidates: torch.Tensor, count: int, limit: int, lattice: torch.Tensor, step: int):
        stride = max(1, math.ceil(math.sqrt(count / limit)))
        if stride == 1:
            return candidates, step
        return _lattice(lattice, plane, candidates, stride), step * stride

    kept, step = thin(surface, int(surface.sum()), max_lookups, ij, 1)
    index = torch.nonzero(kept)[:, 0]
    every = target.kept_texel_intent(scene)  # every texel's, looked up already: the same values, taken
    intent = (every.subset(index.to(every.level.device)) if every is not None
              else target.intent_at_texels(scene, index)).to(centre.device)
    if painted_only:
        painted = torch.zeros_like(kept)
        painted[index[intent.painted]] = True
        lattice = torch.div(ij - step // 2, step, rounding_mode="floor")  # the first lattice's own indices
        chosen, step = thin(painted, int(painted.sum()), max_points, lattice, step)
        keep_in = chosen[index]
        index, intent = index[keep_in], intent.subset(keep_in)
    weight = area[index] * step ** 2
    # A plane kept by its middle texel alone stands for all of it.
    alone = torch.bincount(plane[index], minlength=scene.num_planes)[plane[index]] == 1
    weight = torch.where(alone & (step > 1), torch.minimum(weight, plane_area[plane[index]]), weight)
    return VotePoints(centre[index], normal[index], plane[index], intent, weight)


def sample_fit_points(scene, target, *, max_points: int = 16384) -> VotePoints:
    """The painted samples of a samples target (:class:`torchlight.intent.targets.SampleTarget`: a
    calculation grid, measured points) as the points a fit is judged on: at the designer's own points
    with their own values, not looked up between them (a 10 cm grid read at texels 5 cm away carries its
    shadow edges half a cell off: 7-12 % of error no light can remove). Each sample stands for the
    square of its spacing (:meth:`SampleTarget.spacing`; a lone sample for a texel). Where more than
    ``max_points`` are painted, the painted sample nearest the middle of each cell of a coarser grid
    (cells of one facing, about ``max_points`` of them) stands for its cell's samples."""
    from torchlight.forward.visibility import off_other_surfaces
    from torchlight.scene.lookup import surface_plane

    painted = target.intent.painted
    if not bool(painted.any()):
        raise TorchlightError("the target paints nothing: every sample is unpainted (give levels or bounds somewhere)")
    spacing = target.spacing()
    area = torch.where(torch.isnan(spacing), torch.full_like(spacing, scene.atlas.texel), spacing).pow(2)
    index = torch.nonzero(painted)[:, 0]
    position, normal, area = target.points[index].double(), target.normals[index], area[index]
    if len(index) > max_points:
        cell = math.sqrt(float(area.sum()) / max_points)
        facing = normal.abs().argmax(1) * 2 + (normal.gather(1, normal.abs().argmax(1, keepdim=True))[:, 0] > 0)
        ijk = torch.floor(position / cell).long()
        ijk = ijk - ijk.min(0).values
        size = ijk.max(0).values + 1
        key = ((ijk[:, 0] * size[1] + ijk[:, 1]) * size[2] + ijk[:, 2]) * 6 + facing  # one number per (cell, facing)
        _, cell_of = torch.unique(key, return_inverse=True)
        off = (position - (ijk.double() + 0.5) * cell).norm(dim=1)
        # Per cell: the sample nearest its middle (ties: the first), standing for every sample in it.
        best = torch.full((int(cell_of.max()) + 1,), math.inf, dtype=off.dtype).scatter_reduce(0, cell_of, off, "amin")
        candidate = torch.where(off == best[cell_of], torch.arange(len(off)), torch.full_like(cell_of, len(off)))
        chosen = torch.full_like(best, len(off), dtype=torch.int64).scatter_reduce(0, cell_of, candidate, "amin")
        area = torch.zeros(len(chosen), dtype=area.dtype).index_add_(0, cell_of, area)
        index, position, normal = index[chosen], position[chosen], normal[chosen]
    device = scene.device
    position, normal = position.float().to(device), normal.to(device)
    plane = surface_plane(scene, position, normal)
    # A grid point on a joint (the floor at a wall's foot) would start its shadow rays on the other surface.
    position = off_other_surfaces(scene, position, normal)
    return VotePoints(position, normal, plane, target.intent.subset(index).to(device), area.float().to(device))


def samples_dense_enough(scene, target, density: float) -> bool:
    """Whether a samples target's painted samples are at least ``density`` per m² (their median
    :meth:`spacing` at most ``1 / sqrt(density)``), the density raised for a small scene as
    :func:`sample_surface` raises it: then :func:`vote_points_at_samples` votes at them."""
    spacing = target.spacing()[target.intent.painted]
    spacing = spacing[~torch.isnan(spacing)]
    if len(spacing) == 0:
        return False
    return float(spacing.median()) <= 1.0 / math.sqrt(vote_density(scene, density))


def vote_points_at_samples(scene, target, *, density: float = 20.0, seed: int = 0) -> VotePoints:
    """Vote points at a samples target's own painted samples (a calculation grid), a Poisson-disc subset
    of about ``density`` per m² (:func:`_disc_elimination`, seeded), each with its sample's values: a
    grid read between its points blurs every shadow edge into a fringe of dim points that reach far
    (on a 10 cm grid 6 % of the lit vote points lay where no light shines, and added a third more
    vote pairs). Each kept sample stands for its plane's sampled area over the kept samples of it."""
    from torchlight.forward.visibility import off_other_surfaces
    from torchlight.scene.lookup import surface_plane

    index = torch.nonzero(target.intent.painted)[:, 0]
    position, normal = target.points[index], target.normals[index]
    spacing = target.spacing()[index]
    area = torch.where(torch.isnan(spacing), torch.full_like(spacing, scene.atlas.texel), spacing).double().pow(2)
    # The discs and the areas go by the plane each sample is on as its normal and offset tell (to 1 %
    # and 1 cm): the same planes as the mesh's, but a lookup for the kept samples alone.
    offset = (position.double() * normal.double()).sum(1)
    facing = (torch.round(normal.double() * 100).long() + 100) @ torch.tensor([201 * 201, 201, 1])
    _, group = torch.unique(facing * 2 ** 39 + torch.round(offset * 100).long().clamp(-2 ** 38, 2 ** 38 - 1),
                            return_inverse=True)
    density = vote_density(scene, density)
    generator = torch.Generator().manual_seed(int(seed))
    kept = _disc_elimination(position.double(), group, DISC_CONSTANT / math.sqrt(density), generator)
    groups = int(group.max()) + 1
    sampled = torch.zeros(groups, dtype=torch.float64).index_add_(0, group, area)
    count = torch.zeros(groups, dtype=torch.float64).index_add_(0, group[kept], area.new_ones(int(kept.sum())))
    index, position, normal = index[kept], position[kept], normal[kept]
    area = (sampled / count.clamp_min(1))[group[kept]]
    plane = surface_plane(scene, position, normal)
    device = scene.device
    # A grid point on a joint (the floor at a wall's foot) would start its shadow rays on the other surface.
    position = off_other_surfaces(scene, position.to(device), normal.to(device))
    return VotePoints(position, normal.to(device), plane.to(device), target.intent.subset(index).to(device),
                      area.float().to(device))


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

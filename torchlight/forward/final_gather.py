"""The final gather: indirect light gathered where it is read, near other surfaces.

The patch solve (:mod:`torchlight.forward.radiosity`) holds each patch's indirect irradiance constant
(40 cm at its defaults) and interpolates between patch centres: right where that light changes slowly,
wrong within a patch or so of another surface, where it changes fast. At a concave joint the ceiling
reads the dark top of the wall beside it; at an occluder's foot the floor sees the lit partition over
half its sky; a patch that straddles a closed box's foot carries the light outside into the box. There a
texel gathers the last bounces (``FINAL_BOUNCES``) itself, and a reading point the last one, from its
own rays, over the texels' radiosity:

    E_ind(x) = mean over x's rays of B(where the ray lands),   B = ρ·(E_direct + E_ind of the bounce before)

B is linear within each texel and extrapolated to a plane's edge (:class:`TexelRadiosity`); a ray that
leaves the scene, reaches the back of a face or lands inside a closed box (:func:`seal`) reads 0. A
point's rays are one stratified cosine-weighted pattern, turned into its tangent frame: neighbouring
points read alike, and a point reads the same whatever other points are asked with it. A texel's are
stratified texel by texel: their errors average out where the next bounce gathers them.

A texel is *near* another surface when that surface reaches into the ball of radius R that touches
the texel's own surface at its centre, on its front (R = ``NEAR_PATCHES`` patch edges): a joint or a
foot closer than R, or a box's walls and top around it; a point, when it does so within ``NEAR_TEXELS``
texels (farther out it reads the texels' map, gathered there).
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
import torch

from torchlight._open3d import o3d
from torchlight.fingerprint import fingerprint
from torchlight.forward.hemisphere import FaceTexels, about_normals, landing_texels, stratified_hemisphere
from torchlight.forward.visibility import SURFACE_OFFSET, off_other_surfaces

# The ball's radius for texels, in patch edges: the patch map's error reaches about one patch edge from a
# joint (its bilinear interpolation reads the centres of the patches around a point, up to 1.5 edges away).
NEAR_PATCHES = 1.5
# ... and for reading points, in texels: farther out they read the texels' map bilinearly (its centres are
# up to 1.5 texels away), and it is gathered at every texel there.
NEAR_TEXELS = 2.0
# The texels gather the last bounces themselves, each from the one before; the first of them from the
# patch solve's map (its error near a surface enters the result at the third order in ρ).
FINAL_BOUNCES = 2
# Rays per reading point (``Simulation.at``) and per texel of the simulated map.
POINT_READ_RAYS = 256
TEXEL_READ_RAYS = 64
# Rays cast per chunk (their hits as float64 and int64 arrays: some 100 MB).
CHUNK_RAYS = 1 << 20


def near_other_surfaces(scene, points: torch.Tensor, normals: torch.Tensor, radius: float) -> torch.Tensor:
    """``[N]`` bool: another surface reaches into the ball of ``radius`` m resting on each point
    (``[N, 3]``, unit ``normals [N, 3]``) on its front side (its own surface touches the ball only there)."""
    centre = (points.detach().cpu().double() + radius * normals.detach().cpu().double()).float().numpy()
    distance = scene.raycaster.compute_distance(o3d.core.Tensor(np.ascontiguousarray(centre))).numpy()
    # float32 centres: the point's own surface is radius away to about 1e-6 m.
    return torch.from_numpy(distance < radius - 1e-4)


@dataclass
class TexelRadiosity:
    """The texels' radiosity as a final gather reads it, linear within each texel: ``value [H·W]``
    float64 (W/m²) and ``slope [2, 2, H·W]`` per texel width (along columns, then rows; toward the next
    texel, then from the one before). A side without a neighbour that carries light (the edge of a
    plane, where a surface meets another, or a texel buried in a closed box) takes the other side's
    slope: the value is extrapolated to the edge, not held at the texel centre's (a wall's light falls
    to 0 where it meets the ceiling its lights hang from)."""

    value: torch.Tensor
    slope: torch.Tensor

    @classmethod
    def of(cls, radiosity: torch.Tensor, readable: torch.Tensor) -> "TexelRadiosity":
        """From a map ``radiosity [H, W]`` (W/m²) and ``readable [H, W]`` bool, the texels that carry it."""
        b = radiosity.detach().cpu().double()
        ok = readable.detach().cpu()
        zero = torch.zeros((), dtype=torch.float64)
        slopes = []
        for dim in (1, 0):
            ahead, behind = torch.roll(b, -1, dim) - b, b - torch.roll(b, 1, dim)
            has_ahead, has_behind = ok & torch.roll(ok, -1, dim), ok & torch.roll(ok, 1, dim)
            forward = torch.where(has_ahead, ahead, torch.where(has_behind, behind, zero))
            backward = torch.where(has_behind, behind, torch.where(has_ahead, ahead, zero))
            slopes.append(torch.stack([forward.reshape(-1), backward.reshape(-1)]))
        return cls(b.reshape(-1), torch.stack(slopes))


@dataclass
class Reads:
    """The reading points that gather their own bounce, and where their rays land.

    Attributes:
        near: ``[N]`` bool, the points near another surface (the others read the patch map).
        texel: ``[K, M]`` int32, for each of the K near points (in order), the flat atlas index
            (row · W + column) of the texel each of its M rays reaches; -1 where it leaves the scene,
            -2 where it reaches the back of a face.
        within: ``[K, M, 2]`` int8, where in that texel (column, row offsets from its centre, in 1/254
            of a texel).
        lifted: ``[K, 3]`` float32, each near point moved clear of the surfaces it touches (on an edge,
            at a foot: :func:`torchlight.forward.visibility.off_other_surfaces`), or where it was.
    """

    near: torch.Tensor
    texel: torch.Tensor
    within: torch.Tensor
    lifted: torch.Tensor

    @property
    def buried(self) -> torch.Tensor:
        """``[K]`` bool: every ray of the point reaches the back of a face (it lies inside a closed box)."""
        return (self.texel == -2).all(1) if self.texel.shape[1] else torch.zeros(len(self.texel), dtype=torch.bool)

    def gather(self, radiosity: TexelRadiosity) -> torch.Tensor:
        """``[K]`` float64 the near points' irradiance (W/m²) from the texels' ``radiosity``."""
        out = torch.zeros(len(self.texel), dtype=torch.float64)
        rays = self.texel.shape[1]
        value, slope = radiosity.value.float(), radiosity.slope.float().reshape(2, -1)
        size = len(value)
        step = max(1, CHUNK_RAYS // max(1, rays))
        for a in range(0, len(self.texel), step):
            hit = self.texel[a:a + step].reshape(-1).long()
            safe = hit.clamp_min(0)
            within = self.within[a:a + step].reshape(-1, 2)
            b = value.index_select(0, safe)
            for axis in range(2):  # the slope toward the side of the texel the ray landed on
                at = within[:, axis]
                b.addcmul_(at.float().mul_(1 / 254), slope[axis].index_select(0, safe + size * (at < 0)))
            b.clamp_(min=0).masked_fill_(hit < 0, 0)
            out[a:a + step] = b.view(-1, rays).sum(1, dtype=torch.float64) / rays
        return out


def cast_reads(scene, points: torch.Tensor, normals: torch.Tensor, *, rays: int, radius: float, seed: int = 0,
               one_pattern: bool = True) -> Reads:
    """The :class:`Reads` of surface points ``[N, 3]`` (unit ``normals [N, 3]``): ``rays`` rays from each
    point within ``radius`` m of another surface (:func:`near_other_surfaces`), one stratified pattern
    for all (``one_pattern``) or one each."""
    near = near_other_surfaces(scene, points, normals, radius)
    index = torch.nonzero(near)[:, 0]
    texel = torch.empty((len(index), rays), dtype=torch.int32)
    within = torch.empty((len(index), rays, 2), dtype=torch.int8)
    p, n = points.detach().cpu()[index], normals.detach().cpu()[index]
    lifted = off_other_surfaces(scene, p, n) if len(index) else p
    if len(index):
        # A point on an edge starts clear of the adjacent surface, as its shadow rays do.
        start = (lifted.double() + SURFACE_OFFSET * n.double()).float()
        n = n.float()
        generator = torch.Generator().manual_seed(seed)
        faces, width = FaceTexels.of(scene), scene.atlas.size[1]
        if one_pattern:  # the same directions for every point on a plane: turn the pattern once per normal
            pattern = stratified_hemisphere(1, rays, generator, torch.float32)
            normal_of, which = torch.unique(n, dim=0, return_inverse=True)
            turned = about_normals(pattern.expand(len(normal_of), rays, 3), normal_of).float()
        step = max(1, CHUNK_RAYS // rays)
        for a in range(0, len(index), step):
            count = len(start[a:a + step])
            batch = torch.empty((count, rays, 6))
            batch[..., :3] = start[a:a + step, None]
            if one_pattern:
                batch[..., 3:] = turned[which[a:a + step]]
            else:
                batch[..., 3:] = about_normals(stratified_hemisphere(count, rays, generator, torch.float32), n[a:a + step])
            landed, where = landing_texels(scene, batch.reshape(-1, 6), faces, width)
            texel[a:a + step] = landed.reshape(count, rays)
            within[a:a + step] = (where * 254).round().reshape(count, rays, 2)
    return Reads(near, texel, within, lifted.float())


def seal(scene, reads: Reads, leaky: torch.Tensor) -> Reads:
    """``reads`` with every ray that lands on a ``leaky [H·W]`` texel (one a closed box's foot may run
    through) inside a closed box counted as reaching the back of a face (-2): such a texel carries the
    light of its part outside the box, and a point inside would read it. Inside means that the ray up
    the surface's normal from where it landed reaches the back of a face first. Changes ``reads`` in
    place and returns it."""
    hit = reads.texel.long()
    on = torch.nonzero((hit >= 0) & leaky[hit.clamp_min(0)], as_tuple=True)
    if not len(on[0]):
        return reads
    atlas, planes = scene.atlas, scene.planes
    texel = hit[on]
    plane = atlas.texel_plane.cpu().reshape(-1)[texel]
    ij = atlas.texel_ij.cpu().reshape(-1, 2)[texel].double()
    within = reads.within[on].double() / 254
    u, v, normal = (t.cpu().double()[plane] for t in (planes.u, planes.v, planes.normal))
    point = (planes.origin.cpu().double()[plane] + ((ij[:, 1] + 0.5 + within[:, 0]) * atlas.texel)[:, None] * u
             + ((ij[:, 0] + 0.5 + within[:, 1]) * atlas.texel)[:, None] * v)
    rays = torch.cat([point + SURFACE_OFFSET * normal, normal], 1).float().numpy()
    result = scene.raycaster.cast_rays(o3d.core.Tensor(np.ascontiguousarray(rays)))
    found = torch.from_numpy(np.isfinite(result["t_hit"].numpy()))
    inside = found & ((torch.from_numpy(result["primitive_normals"].numpy()).double() * normal).sum(1) > 0)
    reads.texel[on[0][inside], on[1][inside]] = -2
    return reads


@dataclass
class TexelReads:
    """The covered texels near other surfaces and where they read their own bounce.

    Attributes:
        reads: their :class:`Reads` (of the covered texels, in the order of ``scene.texel_points()``).
        rc: ``[K, 2]`` the near texels' atlas rows and columns.
        touching: ``[K]`` bool, the near texels whose centre lies on another surface (a foot runs
            through it): they read as the side their normal faces.
        readable: ``[H, W]`` bool, the covered texels that carry light (not buried in a closed box).
        leaky: ``[H·W]`` bool, the texels a closed box's foot may run through (see :func:`seal`).
    """

    reads: Reads
    rc: torch.Tensor
    touching: torch.Tensor
    readable: torch.Tensor
    leaky: torch.Tensor


def texel_reads(scene, *, rays: int, radius: float, seed: int = 0) -> TexelReads:
    """The :class:`TexelReads` of the scene's covered texels: ``rays`` rays each, stratified texel by
    texel (their errors average out in the next gather), from those within ``radius`` m of another
    surface."""
    rc, centre, normal = scene.texel_points()
    reads = cast_reads(scene, centre.cpu(), normal.cpu(), rays=rays, radius=radius, seed=seed, one_pattern=False)
    rc = rc.cpu()[reads.near]
    touching = (reads.lifted - centre.cpu()[reads.near]).abs().amax(1) > 0
    mask = scene.atlas.mask.cpu()
    buried = torch.zeros_like(mask)
    buried[rc[reads.buried, 0], rc[reads.buried, 1]] = True
    # A foot runs through a texel that touches the box, is buried in it, or borders one that is.
    leaky = buried | (mask & (torch.roll(buried, 1, 0) | torch.roll(buried, -1, 0) | torch.roll(buried, 1, 1)
                              | torch.roll(buried, -1, 1)))
    leaky[rc[touching, 0], rc[touching, 1]] = True
    seal(scene, reads, leaky.reshape(-1))
    readable = mask.clone()
    readable[rc[reads.buried, 0], rc[reads.buried, 1]] = False
    return TexelReads(reads, rc, touching, readable, leaky.reshape(-1))


class TexelBounces:
    """The texels' indirect map of the last bounces: bilinear between the patch centres (``smooth``:
    patch values ``[Q]`` to an ``[H, W]`` float64 map), but a texel near another surface (``texels``)
    gathers the texels' radiosity of the bounce before itself. It starts from the patch solve's map of
    ``start [Q]`` (the bounce before the first it gathers).

    Attributes:
        indirect: ``[H, W]`` float64 W/m², the last bounce's map.
        gathered: the :class:`TexelRadiosity` it gathered (None before the first bounce).
    """

    def __init__(self, scene, texels: TexelReads, smooth, rho: torch.Tensor, direct: torch.Tensor, lights,
                 samples_per_side: int, start: torch.Tensor):
        from torchlight.forward.direct import irradiance  # noqa: PLC0415  (direct light builds on no solve)

        self.texels, self.smooth = texels, smooth
        self.rho, self.direct = rho.detach().cpu().double(), direct.detach().cpu().double()
        # A texel a foot runs through reads as the side its normal faces, as its rays do: its direct light
        # from clear of the other surface, not 0.
        if bool(texels.touching.any()):
            at = texels.rc[texels.touching]
            self.direct = self.direct.clone()
            self.direct[at[:, 0], at[:, 1]] = irradiance(
                texels.reads.lifted[texels.touching].to(direct.device), scene.atlas.normal[at[:, 0], at[:, 1]],
                lights.to(direct.device), scene=scene, samples_per_side=samples_per_side).detach().cpu().double()
        self.indirect = smooth(start)
        self.gathered = None

    def bounce(self, patch_values: torch.Tensor) -> None:
        """The next bounce, from the patch solve's indirect irradiance ``[Q]`` of that bounce."""
        self.gathered = TexelRadiosity.of(self.rho * (self.direct + self.indirect), self.texels.readable)
        self.indirect = self.smooth(patch_values)
        self.indirect[self.texels.rc[:, 0], self.texels.rc[:, 1]] = self.texels.reads.gather(self.gathered)


@dataclass
class ReadCache:
    """The :class:`Reads` of the last few point sets read from one gather's simulations (a locate reads
    the same vote points in every pass, each light's column at the same fit points): their rays depend
    on the points, the ray count and the scene alone. ``radius``: m, the near test's ball."""

    radius: float
    seed: int
    leaky: torch.Tensor  # [H·W] bool: the texels a closed box's foot may run through (:func:`seal`)
    keep: int = 4
    entries: OrderedDict = field(default_factory=OrderedDict, repr=False)

    def of(self, scene, points: torch.Tensor, normals: torch.Tensor, rays: int) -> Reads:
        """The :class:`Reads` of ``rays`` rays at points ``[N, 3]`` (unit ``normals [N, 3]``)."""
        key = (fingerprint(points, normals), rays)
        if key in self.entries:
            self.entries.move_to_end(key)
            return self.entries[key]
        reads = seal(scene, cast_reads(scene, points, normals, rays=rays, radius=self.radius, seed=self.seed), self.leaky)
        self.entries[key] = reads
        while len(self.entries) > self.keep:
            self.entries.popitem(last=False)
        return reads

"""Forward radiosity with interreflections: Monte Carlo gathering over coarse patches.

    B = ρ·(E_direct + E_indirect),   E_indirect(i) = ∫ B(hit) cos θ dω / π  over i's hemisphere

Direct light is computed exactly at every atlas texel (:mod:`torchlight.forward.direct`). The indirect part is
smooth, so it is gathered on **patches** of ``patch_texels × patch_texels`` texels (default 4 × 4,
40 cm at 10 cm texels): every patch casts ``rays_per_patch`` cosine-weighted rays once, from
stratified points on the patch into stratified directions (open3d raycasting), and keeps the patch
each ray hits. Each bounce is then a gather, E_ind(i) = mean over i's rays of B(hit patch), i.e. a
Jacobi iteration of the radiosity system with Monte Carlo form factors. It stops after ``bounces``
bounces or when the light still to be reflected falls below ``tolerance`` of the emitted power.
The indirect irradiance is interpolated back to texels (bilinear within each plane) where it changes
slowly; within a patch or so of another surface (a joint, an occluder's foot, inside a closed box) a
texel gathers the last bounces itself over the texels' radiosity, and so does a point read by
:meth:`Simulation.at` near one (:mod:`torchlight.forward.final_gather`).

Energy accounting (W): emitted (the lights), direct on surfaces, absorbed (1 − ρ)·E·A, escaped (rays
from the lights and gather rays that leave the scene or reach a back face:
:mod:`torchlight.forward.escape`), and remaining (reflected light not yet gathered).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import torch
from tqdm.auto import tqdm

from torchlight._open3d import o3d
from torchlight.scene.atlas import plane_bilinear
from torchlight.forward.direct import irradiance, per_vertex, texel_irradiance, vertex_samples
from torchlight.forward.escape import escaped_share
from torchlight.forward.final_gather import (FINAL_BOUNCES, NEAR_PATCHES, NEAR_TEXELS, POINT_READ_RAYS, TEXEL_READ_RAYS,
                                             ReadCache,
                                             TexelBounces, TexelRadiosity, TexelReads, texel_reads)
from torchlight.forward.hemisphere import FaceTexels, about_normals, landing_texels, stratified_hemisphere
from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.intent.intent import Intent
from torchlight.intent.target import Target
from torchlight.forward.visibility import SURFACE_OFFSET
from torchlight.memory import check_memory
from torchlight.progress import checkpoint
from torchlight.scene.lookup import surface_plane


@dataclass
class Patches:
    """``Q`` patches: blocks of texels of one plane that share one indirect irradiance.

    Attributes:
        of_texel: ``[H, W]`` int64 patch of every texel (-1 in gutters).
        area: ``[Q]`` m² of covered surface.
        plane: ``[Q]`` int64.
        albedo: ``[Q]`` area-weighted mean reflectance.
    """

    of_texel: torch.Tensor
    area: torch.Tensor
    plane: torch.Tensor
    albedo: torch.Tensor


def make_patches(scene, texel_albedo: torch.Tensor, patch_texels: int) -> Patches:
    """Groups every plane's texels into ``patch_texels × patch_texels`` blocks."""
    atlas = scene.atlas
    owner = atlas.texel_plane.cpu()
    ij = atlas.texel_ij.cpu() // patch_texels
    blocks_per_row = (atlas.shape[:, 1].cpu() + patch_texels - 1) // patch_texels
    blocks = blocks_per_row * ((atlas.shape[:, 0].cpu() + patch_texels - 1) // patch_texels)
    first = torch.cumsum(blocks, 0) - blocks
    p = owner.clamp_min(0)
    of_texel = torch.where(owner >= 0, first[p] + ij[..., 0] * blocks_per_row[p] + ij[..., 1], torch.full_like(owner, -1))
    count = int(blocks.sum())
    cover = atlas.texel_area().cpu().double()
    ok = owner >= 0
    area = torch.zeros(count, dtype=torch.float64).index_add_(0, of_texel[ok], cover[ok])
    rho = torch.zeros(count, dtype=torch.float64).index_add_(0, of_texel[ok], (cover * texel_albedo.cpu().double())[ok])
    plane = torch.zeros(count, dtype=torch.int64).index_put_((of_texel[ok],), owner[ok])
    return Patches(of_texel, area, plane, rho / area.clamp_min(1e-30))


def texel_albedo_map(scene, albedo) -> torch.Tensor:
    """``[H, W]`` reflectance of every texel from a scalar or a ``[F]`` per-face array (kept faces)."""
    atlas = scene.atlas
    if isinstance(albedo, (int, float)):
        return torch.full(atlas.size, float(albedo))
    per_face = torch.as_tensor(albedo, dtype=torch.float64).cpu()
    rc = torch.nonzero(atlas.mask.cpu())
    centre = atlas.centre.cpu()[rc[:, 0], rc[:, 1]]
    # The face nearest each texel centre carries the texel's reflectance.
    hit = scene.raycaster.compute_closest_points(o3d.core.Tensor(centre.numpy()))
    face = torch.from_numpy(hit["primitive_ids"].numpy().astype(np.int64))
    out = torch.zeros(atlas.size, dtype=torch.float64)
    out[rc[:, 0], rc[:, 1]] = per_face[face]
    return out.float()


def check_albedo(albedo, face_count: int, where: str = "albedo"):
    """A scalar in [0, 1) or ``[F]`` values in [0, 1); raises :class:`TorchlightError` otherwise."""
    if isinstance(albedo, (int, float)) and not isinstance(albedo, bool):
        if not (math.isfinite(albedo) and 0 <= albedo < 1):
            raise TorchlightError(f"{where} = {albedo!r}; expected a reflectance in [0, 1)")
        return float(albedo)
    values = np.asarray(albedo, dtype=np.float64).reshape(-1)
    if values.shape != (face_count,):
        raise TorchlightError(f"{where}: expected one reflectance per face ({face_count} faces), got {values.size}")
    bad = ~(np.isfinite(values) & (values >= 0) & (values < 1))
    if bad.any():
        k = int(np.argmax(bad))
        raise TorchlightError(f"{where}: face {k} has reflectance {float(values[k])!r}; expected values in [0, 1)")
    return values


@dataclass
class GatherRays:
    """Where every patch's rays land: ``hit [Q, M]`` patch index, or -1 for rays that escape or reach a
    back face; ``escaped [Q]`` their fraction."""

    hit: torch.Tensor
    escaped: torch.Tensor


# Bytes per gather ray kept for the whole solve (the patch it lands on), per texel read ray (its texel and where
# in it: final_gather.Reads), and the working memory of one chunk.
BYTES_PER_GATHER_RAY = 8
BYTES_PER_READ_RAY = 6
GATHER_CHUNK_BYTES = 400e6


def check_gather_memory(patches: int, rays_per_patch: int, texels: int = 0) -> None:
    """Refuses gather rays that would not fit in memory, before any is cast, saying how many would
    (``texels``: the covered texels, which may read their own bounce too)."""
    check_memory(patches * rays_per_patch * BYTES_PER_GATHER_RAY + texels * TEXEL_READ_RAYS * BYTES_PER_READ_RAY
                 + GATHER_CHUNK_BYTES, f"--rays-per-patch {rays_per_patch} over {patches} patches",
                 lambda factor: f"at most {int(rays_per_patch / factor)} rays per patch fit (or a larger --patch-texels)")


def cast_gather_rays(scene, patches: Patches, rays_per_patch: int, seed: int = 0, progress: bool | None = None) -> GatherRays:
    """Casts ``rays_per_patch`` stratified cosine-weighted rays from random points of every patch."""
    atlas, planes = scene.atlas, scene.planes
    generator = torch.Generator().manual_seed(seed)
    count = len(patches.area)
    check_gather_memory(count, rays_per_patch, int(atlas.mask.sum()))
    live = torch.nonzero(patches.area > 0)[:, 0]
    hit = torch.full((count, rays_per_patch), -1, dtype=torch.int64)
    owner = atlas.texel_plane.cpu()
    texel_patch = patches.of_texel
    flat_texel_patch = texel_patch.reshape(-1)
    covered = atlas.mask.cpu()
    flat_patch = texel_patch[covered]
    flat_rc = torch.nonzero(covered)
    weight = atlas.coverage.cpu()[covered].double()
    # Texels of each patch, to start rays from random points of it.
    order = torch.argsort(flat_patch, stable=True)
    sorted_patch = flat_patch[order]
    starts = torch.searchsorted(sorted_patch, live)
    ends = torch.searchsorted(sorted_patch, live, right=True)
    origin_p, normal_p = planes.origin.cpu().double(), planes.normal.cpu().double()
    u_p, v_p = planes.u.cpu().double(), planes.v.cpu().double()
    offset = atlas.offset.cpu()
    cum = torch.cumsum(weight[order], 0)  # coverage CDF over texels sorted by patch
    faces = FaceTexels.of(scene)
    chunk = max(1, (1 << 20) // rays_per_patch)
    show = progress if progress is not None else len(live) * rays_per_patch > 8 << 20
    for a in tqdm(range(0, len(live), chunk), desc="gather rays", unit="chunk", disable=not show, leave=False):
        checkpoint("gather rays", fraction=a / max(1, len(live)))
        ids = live[a:a + chunk]
        n = len(ids)
        # A random covered texel of each patch per ray (by coverage), a random point in it.
        s0, s1 = starts[a:a + chunk], ends[a:a + chunk]
        pick_u = torch.rand(n, rays_per_patch, generator=generator, dtype=torch.float64)
        lo = torch.where(s0 > 0, cum[(s0 - 1).clamp_min(0)], torch.zeros(n, dtype=torch.float64))
        hi = cum[s1 - 1]
        target = lo[:, None] + pick_u * (hi - lo)[:, None]
        k = torch.searchsorted(cum, target.reshape(-1)).clamp(max=len(cum) - 1).reshape(n, rays_per_patch)
        k = torch.minimum(torch.maximum(k, s0[:, None]), (s1 - 1)[:, None])
        rc = flat_rc[order[k]]  # [n, M, 2]
        p = owner[rc[..., 0], rc[..., 1]]
        jj = (rc[..., 0] - offset[p, 0]).double() + torch.rand(n, rays_per_patch, generator=generator, dtype=torch.float64)
        ii = (rc[..., 1] - offset[p, 1]).double() + torch.rand(n, rays_per_patch, generator=generator, dtype=torch.float64)
        start = origin_p[p] + (ii * atlas.texel)[..., None] * u_p[p] + (jj * atlas.texel)[..., None] * v_p[p]
        n_p = normal_p[patches.plane[ids]]
        direction = about_normals(stratified_hemisphere(n, rays_per_patch, generator), n_p)
        start = start + SURFACE_OFFSET * n_p[:, None]
        texel, _ = landing_texels(scene, torch.cat([start, direction], -1).reshape(-1, 6).float(), faces,
                                  atlas.size[1])
        landed = torch.where(texel >= 0, flat_texel_patch[texel.clamp_min(0)], -1)
        hit[ids] = landed.reshape(n, rays_per_patch)
    escaped = (hit < 0).double().mean(1)
    return GatherRays(hit, escaped)


@dataclass
class Simulation(Target):
    """Result of :func:`simulate`; also a :class:`torchlight.Target` (a forward simulation as target).

    Attributes:
        direct, indirect, irradiance: ``[H, W]`` irradiance per atlas texel (W/m²), 0 outside covered texels.
        radiosity: ``[H, W]`` B = ρ·E (W/m²).
        albedo: ``[H, W]`` reflectance per texel.
        energy: W: ``emitted``, ``direct_on_surfaces``, ``absorbed``, ``escaped``, ``remaining``.
        bounces: bounces gathered; residual: light still to be reflected when it stopped, / emitted.
        gathered: the texels' radiosity the last bounce gathered, which points near other surfaces
            gather again where they are read (None without interreflections).
        reads: where those points' rays land, kept per point set for the simulations of one gather.
    """

    scene: object = field(repr=False)
    lights: Lights = field(repr=False)
    direct: torch.Tensor = field(repr=False)
    indirect: torch.Tensor = field(repr=False)
    albedo: torch.Tensor = field(repr=False)
    energy: dict = field(default_factory=dict)
    bounces: int = 0
    residual: float = 0.0
    samples_per_side: int = 3
    gathered: TexelRadiosity | None = field(default=None, repr=False)
    reads: ReadCache | None = field(default=None, repr=False)

    @property
    def irradiance(self) -> torch.Tensor:
        return self.direct + self.indirect

    @property
    def radiosity(self) -> torch.Tensor:
        return self.albedo.to(self.direct) * self.irradiance

    def indirect_at_surface(self, points: torch.Tensor, normals: torch.Tensor, plane: torch.Tensor | None = None, *,
                            rays: int = POINT_READ_RAYS) -> torch.Tensor:
        """Indirect irradiance ``[N]`` at surface points ``[N, 3]`` with unit normals ``[N, 3]``, on the
        plane their normal says they lie on (on edges and in corners too) or on ``plane [N]``: gathered
        at the point itself with ``rays`` rays near another surface (:mod:`torchlight.forward.final_gather`),
        elsewhere (everywhere with ``rays=0``) bilinear in the simulated map."""
        if not bool(self.indirect.any()):
            return torch.zeros(points.shape[0], device=points.device)
        plane = surface_plane(self.scene, points, normals) if plane is None else plane
        near = torch.zeros(points.shape[0], dtype=torch.bool)
        if self.gathered is not None and self.reads is not None and rays > 0:
            reads = self.reads.of(self.scene, points, normals, rays)
            near = reads.near
        values = np.zeros(points.shape[0])
        far = (~near).numpy()
        values[far] = plane_bilinear(self.scene, self.indirect, plane.cpu().numpy()[far],
                                     points.detach().cpu().double().numpy()[far])
        if bool(near.any()):
            values[near.numpy()] = reads.gather(self.gathered).numpy()
        return torch.from_numpy(values).float().to(points.device)

    def at_vertices(self, vertices=None, faces=None, face_plane=None) -> torch.Tensor:
        """Total irradiance ``[V]`` at every input vertex (area-weighted over the planes meeting there), or
        at the ``vertices [V, 3]`` of another tessellation ``faces [F, 3]`` of the scene's surfaces whose
        faces lie on ``face_plane [F]`` (see :meth:`Scene.subdivided`)."""
        points, normals, plane, vertex, weight = vertex_samples(self.scene, vertices, faces, face_plane)
        device = self.direct.device
        points, normals = points.to(device), normals.to(device)
        direct = irradiance(points, normals, self.lights.to(device), scene=self.scene,
                            samples_per_side=self.samples_per_side)
        count = None if vertices is None else len(vertices)
        # Vertices are a map, as texels are: read near surfaces with as many rays as a texel.
        indirect = self.indirect_at_surface(points, normals, plane, rays=TEXEL_READ_RAYS)
        return per_vertex(self.scene, vertex, weight, direct + indirect, count)

    def at_texels(self, scene) -> torch.Tensor:
        """Total irradiance at the atlas texels ``[H, W]`` (``scene`` must be the simulated scene)."""
        if scene is not self.scene:
            raise TorchlightError("Simulation.at_texels: give the scene that was simulated")
        return self.irradiance

    def intent_at_texels(self, scene, index=None):
        """The simulation as an exact intent at the covered texels (order of ``scene.texel_points()``)."""
        rc, _, _ = scene.texel_points()
        if index is not None:
            rc = rc[index]
        return Intent.exact(self.at_texels(scene)[rc[:, 0], rc[:, 1]])

    def at(self, points: torch.Tensor, normals: torch.Tensor, *, rays: int = POINT_READ_RAYS) -> torch.Tensor:
        """Total irradiance ``[N]`` at surface points ``[N, 3]`` with normals ``[N, 3]``: exact direct light
        plus the indirect light of the surface the point lies on (told by its normal, on edges too),
        gathered at the point itself with ``rays`` rays near other surfaces (``rays=0``: read from the
        simulated map; :meth:`indirect_at_surface`)."""
        from torchlight.forward.visibility import off_other_surfaces

        # A point on an edge or in a corner is lit as the surface its normal says it is on: its shadow rays
        # start clear of the adjacent surfaces, its indirect light is that surface's.
        direct = irradiance(off_other_surfaces(self.scene, points, normals), normals, self.lights.to(points.device),
                            scene=self.scene, samples_per_side=self.samples_per_side)
        return direct + self.indirect_at_surface(points, normals, rays=rays)


@dataclass
class Gather:
    """The patches of a scene (their albedo included), where their gather rays land, and where the rays
    of the texels and points near other surfaces land: what every solve with the same albedo, patch
    size, ray count and seed shares (:func:`make_gather`)."""

    patches: Patches
    rays: GatherRays
    rho: torch.Tensor  # [H, W] the texels' reflectance
    taps: PatchTaps
    texels: TexelReads
    reads: ReadCache  # of the points read from its simulations


def make_gather(scene, albedo, *, patch_texels: int = 4, rays_per_patch: int = 256, seed: int = 0,
                progress: bool | None = None) -> Gather:
    """The :class:`Gather` :func:`simulate` makes for these settings (the same rays, to the bit)."""
    rho = texel_albedo_map(scene, check_albedo(albedo, len(scene.mesh.faces)))
    return _gather_of(scene, rho, patch_texels, rays_per_patch, seed, progress)


def _gather_of(scene, rho: torch.Tensor, patch_texels: int, rays_per_patch: int, seed: int, progress) -> Gather:
    """The patches of the texels' reflectance ``rho [H, W]``, their gather rays and the texels' reads."""
    patches = make_patches(scene, rho, patch_texels)
    rays = cast_gather_rays(scene, patches, rays_per_patch, seed=seed, progress=progress)
    radius = NEAR_PATCHES * patch_texels * scene.atlas.texel
    checkpoint("texel reads")
    texels = texel_reads(scene, rays=TEXEL_READ_RAYS, radius=radius, seed=seed)
    return Gather(patches, rays, rho, patch_taps(scene, patches.of_texel, patch_texels), texels,
                  ReadCache(min(radius, NEAR_TEXELS * scene.atlas.texel), seed, texels.leaky))


def simulate(scene, lights: Lights, *, bounces: int = 8, albedo=0.7, patch_texels: int = 4, rays_per_patch: int = 256,
             tolerance: float = 1e-3, samples_per_side: int = 3, seed: int = 0, progress: bool | None = None,
             gather: Gather | None = None) -> Simulation:
    """Forward radiosity: direct light plus ``bounces`` interreflected bounces (on patches; the texels
    near other surfaces gather the last bounces themselves: :mod:`torchlight.forward.final_gather`).

    Args:
        scene: a :class:`torchlight.Scene`; lights: the lights.
        bounces: most indirect bounces (0 = direct light only).
        albedo: reflectance in [0, 1), one for all surfaces or ``[F]`` per face (the scene's kept faces).
        patch_texels: patch edge in texels for the indirect part.
        rays_per_patch: gather rays per patch (stratified, cosine-weighted).
        tolerance: stop when the light still to be reflected is below this fraction of the emitted power.
        seed: seed of the gather rays.
        gather: the :func:`make_gather` of this scene with the same ``albedo``, ``patch_texels``,
            ``rays_per_patch`` and ``seed``, to reuse (several light sets in one scene); None makes it.
    """
    if not (isinstance(bounces, int) and not isinstance(bounces, bool) and bounces >= 0):
        raise TorchlightError(f"bounces = {bounces!r}; expected a whole number >= 0 (0 = direct light only)")
    if not (isinstance(patch_texels, int) and patch_texels >= 1 and isinstance(rays_per_patch, int) and rays_per_patch >= 1):
        raise TorchlightError("patch_texels and rays_per_patch must be positive integers")
    albedo = check_albedo(albedo, len(scene.mesh.faces))
    checkpoint("direct light")
    direct = texel_irradiance(scene, lights, samples_per_side=samples_per_side, progress=progress)
    rho = (texel_albedo_map(scene, albedo) if gather is None else gather.rho).to(direct.device)
    emitted = float(lights.power.sum())
    area_texel = scene.atlas.texel_area().to(direct)
    energy = {"emitted": emitted, "direct_on_surfaces": float((direct * area_texel).sum())}
    # The lights' own light that no surface receives, by rays from them (the texels' sum of E·A is a
    # quadrature that can exceed what the lights emit: emitted less it went negative).
    escaped_direct = float((escaped_share(scene, lights, seed=seed) * lights.power.detach().cpu().double()).sum())
    indirect, gathered = torch.zeros_like(direct), None
    done, residual = 0, 0.0
    reflect_now = float((rho * direct * area_texel).sum())
    if bounces > 0 and reflect_now > 0:
        if gather is None:
            gather = _gather_of(scene, rho, patch_texels, rays_per_patch, seed, progress)
        patches, rays = gather.patches, gather.rays
        of_texel = patches.of_texel
        ok = of_texel >= 0
        e_direct = torch.zeros(len(patches.area), dtype=torch.float64).index_add_(
            0, of_texel[ok], (direct.cpu().double() * area_texel.cpu().double())[ok]) / patches.area.clamp_min(1e-30)
        e_ind = torch.zeros_like(e_direct)
        hit = rays.hit
        valid = hit >= 0
        safe = hit.clamp_min(0)
        # The texels near other surfaces gather the last FINAL_BOUNCES bounces themselves, from the patch solve's
        # map of the bounce before them: keep the patches' last few bounces.
        iterates = [e_ind]
        for done in range(1, bounces + 1):
            checkpoint("bounces", fraction=(done - 1) / bounces)
            b = patches.albedo * (e_direct + e_ind)
            new = torch.where(valid, b[safe], torch.zeros(())).mean(1)
            # What this bounce still adds: light reflected once more than last time.
            residual = float(((new - e_ind) * patches.area).sum()) / max(emitted, 1e-30)
            e_ind = new
            iterates = (iterates + [e_ind])[-(FINAL_BOUNCES + 1):]
            if residual < tolerance:
                break
        texels = TexelBounces(scene, gather.texels, gather.taps.smooth, rho, direct, lights, samples_per_side,
                              iterates[0])
        for patch_values in iterates[1:]:
            texels.bounce(patch_values)
        indirect, gathered = texels.indirect.to(direct), texels.gathered
        e_total = e_direct + e_ind
        reflected = (patches.albedo * e_total * patches.area)
        energy["absorbed"] = float(((1 - patches.albedo) * e_total * patches.area).sum())
        energy["escaped"] = escaped_direct + float((reflected * rays.escaped).sum())
    else:  # direct light only: what the surfaces reflect is left "remaining"
        energy["absorbed"] = float(((1 - rho) * direct * area_texel).sum())
        energy["escaped"] = escaped_direct
    energy["remaining"] = emitted - energy["absorbed"] - energy["escaped"]
    return Simulation(scene=scene, lights=lights, direct=direct, indirect=indirect * scene.atlas.mask.to(direct),
                      albedo=rho, energy=energy, bounces=done, residual=residual, samples_per_side=samples_per_side,
                      gathered=gathered, reads=None if gather is None else gather.reads)


def light_columns(scene, lights: Lights, points: torch.Tensor, normals: torch.Tensor, *, bounces: int = 8, albedo=0.7,
                  samples_per_side: int = 3, gather: Gather | None = None, rays: int = POINT_READ_RAYS) -> torch.Tensor:
    """``[N, L]`` irradiance at surface points ``[N, 3]`` (unit ``normals [N, 3]``) from each light alone
    at unit power, interreflections included (:meth:`Simulation.at` with ``rays``, :func:`simulate`'s
    defaults): radiosity is linear in the light, so the lights' powers weigh these columns into their
    simulation. The gather rays are cast once (``gather``, or made here)."""
    gather = make_gather(scene, albedo) if gather is None else gather
    unit = replace(lights, power=torch.ones_like(lights.power))
    columns = [simulate(scene, unit.subset(torch.tensor([k])), bounces=bounces, albedo=albedo, gather=gather,
                        samples_per_side=samples_per_side, progress=False).at(points, normals, rays=rays)
               for k in range(len(lights))]
    return torch.stack(columns, 1) if columns else points.new_zeros((points.shape[0], 0))


@dataclass
class PatchTaps:
    """Where every plane texel (``rc [T, 2]``) reads a patch map bilinearly: the patches whose centres
    surround it (``patch [4, T]``, same plane only) with their weights ``[4, T]``, and its own
    ``own [T]``; ``size`` the atlas's (H, W)."""

    rc: torch.Tensor
    patch: torch.Tensor
    weight: torch.Tensor
    own: torch.Tensor
    size: tuple

    def smooth(self, values: torch.Tensor) -> torch.Tensor:
        """``[H, W]`` float64 texel map of the patches' ``values [Q]``: each texel interpolates between
        the values at the centres of the patches around it (those that are 0 left out)."""
        total = torch.zeros(len(self.rc), dtype=torch.float64)
        weight = torch.zeros(len(self.rc), dtype=torch.float64)
        for w, patch in zip(self.weight, self.patch):
            value = values[patch]
            has = value > 0
            total += w * value * has
            weight += w * has
        out = torch.zeros(self.size, dtype=torch.float64)
        out[self.rc[:, 0], self.rc[:, 1]] = torch.where(weight > 0, total / weight.clamp_min(1e-30), values[self.own])
        return out


def patch_taps(scene, of_texel: torch.Tensor, patch_texels: int) -> PatchTaps:
    """The :class:`PatchTaps` of the patches ``of_texel [H, W]`` of ``patch_texels`` texels (one tap,
    the texel's own patch, for 1-texel patches)."""
    atlas = scene.atlas
    rc = torch.nonzero(atlas.texel_plane.cpu() >= 0)
    own = of_texel[rc[:, 0], rc[:, 1]]
    if patch_texels == 1:
        return PatchTaps(rc, own[None], torch.ones(1, len(rc), dtype=torch.float64), own, atlas.size)
    plane = atlas.texel_plane.cpu()[rc[:, 0], rc[:, 1]]
    j = (rc[:, 0] - atlas.offset[plane, 0].cpu()).double()
    i = (rc[:, 1] - atlas.offset[plane, 1].cpu()).double()
    k = float(patch_texels)
    # Coordinates in patch units, centred on patch centres.
    pj, pi = (j + 0.5) / k - 0.5, (i + 0.5) / k - 0.5
    rows = (atlas.shape[plane, 0].cpu() + patch_texels - 1) // patch_texels
    cols = (atlas.shape[plane, 1].cpu() + patch_texels - 1) // patch_texels
    pj = torch.minimum(pj.clamp_min(0), (rows - 1).double())
    pi = torch.minimum(pi.clamp_min(0), (cols - 1).double())
    j0, i0 = pj.floor().long(), pi.floor().long()
    patches, weights = [], []
    for dj in (0, 1):
        for di in (0, 1):
            jj = torch.minimum(j0 + dj, rows - 1)
            ii = torch.minimum(i0 + di, cols - 1)
            weights.append((1 - (pj - (j0 + dj)).abs()).clamp_min(0) * (1 - (pi - (i0 + di)).abs()).clamp_min(0))
            # Any texel of that patch tells which it is; take its first texel.
            tr = atlas.offset[plane, 0].cpu() + torch.minimum(jj * patch_texels, atlas.shape[plane, 0].cpu() - 1)
            tc = atlas.offset[plane, 1].cpu() + torch.minimum(ii * patch_texels, atlas.shape[plane, 1].cpu() - 1)
            patches.append(of_texel[tr, tc])
    return PatchTaps(rc, torch.stack(patches), torch.stack(weights), own, atlas.size)


def form_factors(scene, *, patch_texels: int = 4, rays_per_patch: int = 1024, seed: int = 0) -> torch.Tensor:
    """Plane-to-plane form factors ``[P, P]`` from the solver's own gather rays: the area-weighted
    fraction of plane p's cosine-weighted rays that land on plane q (F_pq)."""
    patches = make_patches(scene, torch.zeros(scene.atlas.size), patch_texels)
    rays = cast_gather_rays(scene, patches, rays_per_patch, seed=seed)
    count = scene.num_planes
    landed = torch.where(rays.hit >= 0, patches.plane[rays.hit.clamp_min(0)], torch.full_like(rays.hit, count))
    share = torch.zeros(len(patches.area), count + 1, dtype=torch.float64)
    share.scatter_add_(1, landed, torch.full(landed.shape, 1.0 / rays_per_patch, dtype=torch.float64))
    F = torch.zeros(count, count + 1, dtype=torch.float64).index_add_(0, patches.plane, share * patches.area[:, None])
    area = torch.zeros(count, dtype=torch.float64).index_add_(0, patches.plane, patches.area)
    return (F[:, :count] / area.clamp_min(1e-30)[:, None]).float()


def indirect_of_irradiance(scene, total: torch.Tensor, albedo, *, bounces: int | None = None, patch_texels: int = 4,
                           rays_per_patch: int = 256, seed: int = 0, texels: TexelReads | None = None) -> Simulation:
    """The indirect part of a known total irradiance ``[H, W]`` (W/m²) that holds ``bounces`` bounces
    (None: all of them), without knowing any light.

    With G one gather of the reflected light (E -> irradiance of the radiosity ρ·E), a target of N bounces
    is E = (1 + G + ... + G^N) E_d, so E_d = (1 - G)(1 - G^(N+1))^-1 E and the indirect part is
    I = E - E_d = G S - (S - E), with S = E + G^(N+1) E + G^(2(N+1)) E + ... (just G E for all bounces).
    The texels near other surfaces gather G S themselves over the texels' radiosity (a simulation's
    final gather, :mod:`torchlight.forward.final_gather`; ``texels``: their reads, cast here if None).
    Returned as a :class:`Simulation` with no lights and no direct light, for its ``indirect`` map and
    lookups.
    """
    rho = texel_albedo_map(scene, albedo).to(total.device)
    patches = make_patches(scene, rho, patch_texels)
    rays = cast_gather_rays(scene, patches, rays_per_patch, seed=seed)
    of_texel = patches.of_texel
    ok = of_texel >= 0
    area_texel = scene.atlas.texel_area().cpu().double()
    e = torch.zeros(len(patches.area), dtype=torch.float64).index_add_(
        0, of_texel[ok], (total.cpu().double() * area_texel)[ok]) / patches.area.clamp_min(1e-30)
    valid, safe = rays.hit >= 0, rays.hit.clamp_min(0)

    def gather(x):  # patch irradiance -> the irradiance its reflected light gives every patch
        return torch.where(valid, (patches.albedo * x)[safe], torch.zeros(())).mean(1)

    # Near a joint, a foot or inside a box the patches' gather is wrong where the light changes fast (and
    # a simulation's target has it right there): those texels gather from the texels themselves, the last
    # gather of G S and of every term of S - E (whose patch values there are off by as much).
    if texels is None:
        texels = texel_reads(scene, rays=TEXEL_READ_RAYS, radius=NEAR_PATCHES * patch_texels * scene.atlas.texel,
                             seed=seed)
    taps = patch_taps(scene, of_texel, patch_texels)
    rho64 = rho.cpu().double()

    def near_gather(texel_map):  # an [H, W] irradiance map -> the near texels' gather of its radiosity
        return texels.reads.gather(TexelRadiosity.of(rho64 * texel_map, texels.readable))

    near = len(texels.rc) > 0
    extra = torch.zeros_like(e)  # S - E, at the patches
    extra_near = torch.zeros(len(texels.rc), dtype=torch.float64)  # ... and at the near texels
    if bounces is not None:
        term = e
        for _ in range(100):  # the terms shrink like ρ^(N+1)
            for _ in range(bounces):
                term = gather(term)
            if near:
                extra_near += near_gather(taps.smooth(term))
            term = gather(term)
            extra += term
            if float((term * patches.area).sum()) <= 1e-4 * float((e * patches.area).sum()):
                break
    indirect_patch = (gather(e + extra) - extra).clamp_min(0)
    smooth = taps.smooth(indirect_patch)
    if near:
        gathered = near_gather(total.cpu().double() + taps.smooth(extra))
        smooth[texels.rc[:, 0], texels.rc[:, 1]] = (gathered - extra_near).clamp_min(0)
    indirect = (smooth.float() * scene.atlas.mask.cpu()).to(total.device)
    none = Lights(torch.zeros(0, 3), torch.zeros(0, 3), torch.zeros(0), torch.zeros(0))
    return Simulation(scene=scene, lights=none, direct=torch.zeros_like(indirect), indirect=indirect,
                      albedo=rho.to(indirect))

"""Interreflections as one linear operator, for many lights at once.

Radiosity is linear in the light: the indirect irradiance every patch receives, all bounces, is
``X = (1 - Gρ)⁻¹ Gρ E_d`` for the direct irradiance ``E_d`` of the patches, with ``G`` the patches'
gather (the share of each patch's cosine-weighted rays that land on every other: the solver's own rays,
:func:`torchlight.forward.radiosity.make_gather`). :func:`simulate` solves it for one light set and
gathers again near joints; a design weighs hundreds of candidate lights, each at unit flux, and needs
only their total light at its calculation points: the patches' direct light from each candidate (at one
point per patch), one linear solve for every column at once, and the points reading the patch map
bilinearly (between patch centres, as :func:`simulate`'s map does away from joints).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from torchlight.forward.direct import irradiance
from torchlight.forward.lights import Lights
from torchlight.forward.radiosity import Gather
from torchlight.scene.atlas import BilinearTaps
from torchlight.scene.lookup import surface_plane

TOLERANCE = 1e-4  # stop when a bounce adds less than this share of the light reflected so far
MAX_BOUNCES = 200
DENSE_PATCHES = 3000  # up to this many patches the system is solved dense (72 MB), beyond iterated


@dataclass
class Transport:
    """The linear interreflection operator of one :class:`Gather` (its albedo, patches and rays).

    Attributes:
        gather: the patches and their rays.
        live: ``[Q']`` the patches that cover surface.
        point, normal: ``[Q', 3]`` one point on each live patch (its covered texel nearest the patch's
            centroid) and its plane's normal, where the patch's direct light is taken.
        reflect: ``[Q, Q]`` sparse float64 ``Gρ``: a patch's irradiance -> the irradiance its reflected
            light gives every patch.
    """

    gather: Gather
    live: torch.Tensor
    point: torch.Tensor
    normal: torch.Tensor
    reflect: torch.Tensor
    _factors: tuple | None = field(default=None, init=False, repr=False)  # LU of 1 - Gρ, made on first use

    @classmethod
    def of(cls, scene, gather: Gather) -> "Transport":
        patches, hit = gather.patches, gather.rays.hit
        count, rays = hit.shape
        valid = hit >= 0
        rows = torch.arange(count)[:, None].expand_as(hit)[valid]
        cols = hit[valid]
        values = patches.albedo[cols] / rays
        reflect = torch.sparse_coo_tensor(torch.stack([rows, cols]), values, (count, count), check_invariants=False).coalesce()
        live = torch.nonzero(patches.area > 0)[:, 0]
        point, normal = _patch_points(scene, patches, live)
        return cls(gather, live, point, normal, reflect)

    def indirect_of_direct(self, direct: torch.Tensor, bounces: int | None = None) -> torch.Tensor:
        """``[Q, L]`` float64 indirect irradiance of every patch, all bounces (or the first ``bounces``),
        from its direct irradiance ``direct [Q, L]`` (one column per light set)."""
        direct = direct.double()
        if bounces is not None:
            return _bounces(self.reflect, direct, most=bounces)
        if self.factor():  # (1 - Gρ) X = Gρ E_d: a triangular solve per call
            return torch.linalg.lu_solve(*self._factors, self.reflect @ direct)
        return _bounces(self.reflect, direct)  # else bounce by bounce on the sparse gather: memory in Q·L, not Q²

    def factor(self) -> bool:
        """Factors ``1 - Gρ`` (LU, once: a few tenths of a second) where the patches are few enough to hold
        it dense (:data:`DENSE_PATCHES`): the studio asks for a few lights at a time, many times. Whether
        it is factored."""
        if self._factors is None and self.reflect.shape[0] <= DENSE_PATCHES:
            reflect = self.reflect.to_dense()
            self._factors = torch.linalg.lu_factor(torch.eye(len(reflect), dtype=torch.float64) - reflect)
        return self._factors is not None

    def read_indirect(self, read: torch.Tensor, bounces: int | None = None) -> torch.Tensor:
        """``[N, Q]`` float64: what points reading the patch map through ``read [N, Q]`` (sparse,
        :meth:`reader`) receive, all bounces (or the first ``bounces``), per unit of every patch's direct
        irradiance: ``read · X`` for the operator ``X = (1 - Gρ)⁻¹ Gρ`` of :meth:`indirect_of_direct`,
        bounced from the points' side (``Xᵀ · readᵀ``: one column per point, not per light)."""
        most = MAX_BOUNCES if bounces is None else bounces
        return _bounces(self.reflect.t().coalesce(), read.to_dense().T.contiguous(), most=most).T

    def indirect_columns(self, scene, lights: Lights, points: torch.Tensor, normals: torch.Tensor,
                         read: torch.Tensor | None = None, bounces: int | None = None) -> torch.Tensor:
        """``[N, L]`` float64 interreflected irradiance at the points from each light alone, all bounces
        (or the first ``bounces``; ``read``: the points' :meth:`reader`, where the caller keeps it)."""
        count = len(self.gather.patches.area)
        direct = self.patch_direct(scene, lights)
        read = self.reader(scene, points, normals) if read is None else read
        if count > DENSE_PATCHES and len(points) < len(lights):
            # Bounced from the points' side: a large room's hundreds of candidate lights cost as many
            # sparse bounces as its few hundred calculation points (a 20 × 12 m hall: 15.5 s -> a few).
            return self.read_indirect(read, bounces) @ direct
        return read @ self.indirect_of_direct(direct, bounces)

    def patch_direct(self, scene, lights: Lights) -> torch.Tensor:
        """``[Q, L]`` float64 each light's direct irradiance on every patch (0 on patches that cover no
        surface), at its patch point, in the point form: what a patch's mean of smooth light needs (and 30
        times cheaper near a luminaire)."""
        at_patches = irradiance(self.point, self.normal, lights, scene=scene, samples_per_side=1, per_light=True,
                                point_form=True, progress=False).double().cpu()
        direct = torch.zeros(len(self.gather.patches.area), len(lights), dtype=torch.float64)
        direct[self.live] = at_patches
        return direct

    def reader(self, scene, points: torch.Tensor, normals: torch.Tensor) -> torch.Tensor:
        """``[N, Q]`` sparse float64: the points' bilinear read of a patch map (through their texels'
        taps of the patch centres, on their own plane)."""
        plane = surface_plane(scene, points, normals).cpu().numpy()
        texel = BilinearTaps.of(scene, plane, points.detach().cpu().double().numpy())
        taps = self.gather.taps
        height, width = taps.size
        where = torch.full((height * width,), -1, dtype=torch.int64)
        where[taps.rc[:, 0] * width + taps.rc[:, 1]] = torch.arange(len(taps.rc))
        rows, cols, values = [], [], []
        n = points.shape[0]
        for r, c, w in zip(texel.rows, texel.cols, texel.weights):
            k = where[torch.from_numpy(r * width + c)]
            ok = (k >= 0) & torch.from_numpy(w > 0)
            for patch, weight in zip(taps.patch, taps.weight):
                rows.append(torch.arange(n)[ok])
                cols.append(patch[k[ok]])
                values.append(torch.from_numpy(w)[ok] * weight[k[ok]])
        rows, cols, values = torch.cat(rows), torch.cat(cols), torch.cat(values)
        live = self.gather.patches.area[cols] > 0
        rows, cols, values = rows[live], cols[live], values[live]
        total = torch.zeros(n, dtype=torch.float64).index_add_(0, rows, values)
        values = values / total[rows].clamp_min(1e-30)
        count = len(self.gather.patches.area)
        return torch.sparse_coo_tensor(torch.stack([rows, cols]), values, (n, count), check_invariants=False).coalesce()


def _bounces(reflect: torch.Tensor, start: torch.Tensor, most: int = MAX_BOUNCES) -> torch.Tensor:
    """``Σ_{k ≥ 1} reflectᵏ · start`` (``reflect [Q, Q]`` sparse, ``start [Q, M]`` dense float64), bounce
    by bounce until one adds less than ``TOLERANCE`` of the first (at most ``most``)."""
    total = torch.zeros_like(start)
    term, first = start, None
    for _ in range(most):
        term = reflect @ term
        size = float(term.abs().sum())
        first = size if first is None else first
        total += term
        if size <= TOLERANCE * max(first, 1e-30):
            break
    return total


def _patch_points(scene, patches, live: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """One surface point per live patch (its covered texel whose centre is nearest the patch's
    coverage-weighted centroid) and the patch plane's normal."""
    atlas = scene.atlas
    covered = atlas.mask.cpu()
    of_texel = patches.of_texel[covered]
    centre = atlas.centre.cpu()[covered].double()
    weight = atlas.coverage.cpu()[covered].double()
    count = len(patches.area)
    total = torch.zeros(count, dtype=torch.float64).index_add_(0, of_texel, weight)
    centroid = torch.zeros(count, 3, dtype=torch.float64).index_add_(0, of_texel, centre * weight[:, None])
    centroid = centroid / total.clamp_min(1e-30)[:, None]
    distance = (centre - centroid[of_texel]).norm(dim=1)
    # The nearest texel of each patch: sort by (patch, distance) and take each patch's first.
    order = np.lexsort((distance.numpy(), of_texel.numpy()))
    sorted_patch = of_texel.numpy()[order]
    first = order[np.searchsorted(sorted_patch, live.numpy())]
    device = scene.planes.normal.device
    point = centre[torch.from_numpy(first)].float().to(device)
    normal = scene.planes.normal[patches.plane[live].to(device)].float()
    return point, normal

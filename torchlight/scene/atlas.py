"""The texel atlas: every plane's voting/illumination bitmap packed into one 2D tensor with gutters."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from torchlight.memory import check_memory
from torchlight.ops import texel_coverage
from torchlight.scene.planes import Planes


@dataclass
class Atlas:
    """All planes' texels in one ``[H, W]`` grid, planes separated by ``gutter`` empty texels.

    Texel ``(j, i)`` of plane ``p`` (row ``j`` along ``v``, column ``i`` along ``u``) sits at atlas
    ``(offset[p, 0] + j, offset[p, 1] + i)``; its square spans ``origin + [i, i+1]·texel·u + [j, j+1]·texel·v``.
    A filter up to ``2·gutter + 1`` texels wide never mixes two planes.

    Attributes:
        texel: texel edge length, metres.
        gutter: empty texels around every plane.
        offset: ``[P, 2]`` int64 atlas (row, col) of each plane's texel (0, 0).
        shape: ``[P, 2]`` int64 (rows, cols) of each plane.
        texel_plane: ``[H, W]`` int64 plane of each texel, -1 in gutters.
        texel_ij: ``[H, W, 2]`` int64 (j, i) of each texel within its plane, -1 in gutters.
        centre: ``[H, W, 3]`` float32 world position of each texel centre (0 in gutters), metres.
        normal: ``[H, W, 3]`` float32 plane normal at each texel (0 in gutters).
        coverage: ``[H, W]`` float32 fraction of the texel covered by its plane's triangles.
        mask: ``[H, W]`` bool, ``coverage > 0``.
    """

    texel: float
    gutter: int
    offset: torch.Tensor
    shape: torch.Tensor
    texel_plane: torch.Tensor
    texel_ij: torch.Tensor
    centre: torch.Tensor
    normal: torch.Tensor
    coverage: torch.Tensor
    mask: torch.Tensor

    @property
    def size(self) -> tuple[int, int]:
        return tuple(self.texel_plane.shape)

    def texel_area(self, dtype: torch.dtype | None = None) -> torch.Tensor:
        """``[H, W]`` the surface each texel stands for, m²: its covered share of a ``texel``-wide square
        (in ``dtype``; default the coverage's float32)."""
        coverage = self.coverage if dtype is None else self.coverage.to(dtype)
        return coverage * self.texel ** 2

    def plane_texels(self, planes: Planes, plane, points: torch.Tensor,
                     dtype: torch.dtype | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Where world points lie in their plane's texel grid: :func:`plane_texels` of this atlas's texel."""
        return plane_texels(planes, plane, points, self.texel, dtype)

    def plane_view(self, values: torch.Tensor, plane: int) -> torch.Tensor:
        """The ``[rows, cols, ...]`` block of an atlas-shaped tensor that belongs to ``plane``."""
        (r, c), (h, w) = self.offset[plane].tolist(), self.shape[plane].tolist()
        return values[r:r + h, c:c + w]

    def to(self, device) -> "Atlas":
        fields = {k: (v.to(device) if torch.is_tensor(v) else v) for k, v in self.__dict__.items()}
        return Atlas(**fields)


def plane_texels(planes: Planes, plane, points: torch.Tensor, texel: float,
                 dtype: torch.dtype | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Where world points ``[..., 3]`` lie in the texel grid of their plane ``plane`` (an index, or one per
    point ``[...]``): ``x`` along the plane's ``u`` (its columns) and ``y`` along ``v`` (its rows), in texels
    of ``texel`` m from its corner, so texel ``(j, i)`` spans ``i <= x < i + 1``, ``j <= y < j + 1`` (add the
    plane's ``offset`` for atlas coordinates). ``[...]`` each on the points' device, in ``dtype`` (default
    the points'; the distances along ``u`` and ``v`` are taken in the points' precision)."""
    rel = points - planes.origin[plane].to(points)
    x, y = (rel * planes.u[plane].to(points)).sum(-1), (rel * planes.v[plane].to(points)).sum(-1)
    return x.to(dtype or x.dtype) / texel, y.to(dtype or y.dtype) / texel


# Bytes per atlas texel at the peak of building it (float64 frames and centres) and of the per-texel work
# after (irradiance, its visibility); a refusal below this is certain to have run out.
BYTES_PER_TEXEL = 256


def check_fits(texels: float, texel: float) -> None:
    """Refuses an atlas of ``texels`` texels of ``texel`` m that would not fit in half the memory this
    machine has available, before anything is allocated, saying which texel size would."""
    check_memory(texels * BYTES_PER_TEXEL, f"texel {texel:g} m: the atlas would hold {texels:.3g} texels",
                 lambda factor: f"a texel of at least {texel * math.sqrt(factor):.2g} m fits")


def _shelf_pack(shape: np.ndarray, gutter: int) -> tuple[np.ndarray, int, int]:
    """Places ``[P, 2]`` (rows, cols) rectangles on shelves, tallest first; returns offsets and atlas size."""
    padded = shape + gutter
    width = int(max(padded[:, 1].max(), math.ceil(1.2 * math.sqrt(float((padded[:, 0] * padded[:, 1]).sum()))))) + gutter
    order = np.lexsort((np.arange(len(shape)), -shape[:, 0]))  # tallest first, ties by index
    offset = np.zeros_like(shape)
    row, col, shelf = gutter, gutter, 0
    for p in order:
        if col + padded[p, 1] > width:
            row, col, shelf = row + shelf, gutter, 0
        offset[p] = (row, col)
        col += padded[p, 1]
        shelf = max(shelf, padded[p, 0])
    return offset, row + shelf, width


def build_atlas(planes: Planes, plane_triangles: list[torch.Tensor], texel: float, gutter: int) -> Atlas:
    """Packs the planes and rasterizes each plane's triangles into texel coverage.

    Args:
        planes: ``P`` planes (frames and extents).
        plane_triangles: per plane, ``[T_p, 3, 3]`` world-space triangles that make up its surface.
        texel: texel size, metres; gutter: empty texels between planes.
    """
    extent = planes.extent.double().cpu().numpy()
    shape = np.maximum(np.ceil(extent / texel - 1e-6), 1).astype(np.int64)[:, ::-1].copy()  # (rows, cols)
    check_fits(float(((shape + gutter).prod(1)).sum()), texel)
    offset, height, width = _shelf_pack(shape, gutter)

    texel_plane = torch.full((height, width), -1, dtype=torch.int64)
    texel_ij = torch.full((height, width, 2), -1, dtype=torch.int64)
    # Every plane's block at once (a loop over planes cost 4 small tensor ops each: 30 ms for 650 planes):
    # texel k of plane p's block is its row k // cols, column k % cols.
    blocks = torch.from_numpy(shape)
    size = blocks[:, 0] * blocks[:, 1]
    plane_of = torch.repeat_interleave(torch.arange(len(shape)), size)
    local = torch.arange(len(plane_of)) - torch.repeat_interleave(torch.cumsum(size, 0) - size, size)
    cols = blocks[plane_of, 1]
    jj, ii = torch.div(local, cols, rounding_mode="floor"), local % cols
    at = torch.from_numpy(offset)[plane_of]
    texel_plane[at[:, 0] + jj, at[:, 1] + ii] = plane_of
    texel_ij[at[:, 0] + jj, at[:, 1] + ii] = torch.stack([jj, ii], -1)

    owned = texel_plane >= 0
    p_of = texel_plane.clamp_min(0)
    ij = texel_ij.clamp_min(0).double() + 0.5
    origin, u, v, n = (t.double().cpu() for t in (planes.origin, planes.u, planes.v, planes.normal))
    centre = origin[p_of] + ij[..., 1:] * texel * u[p_of] + ij[..., :1] * texel * v[p_of]
    centre = torch.where(owned[..., None], centre, torch.zeros(()).double()).float()
    normal = torch.where(owned[..., None], n[p_of], torch.zeros(()).double()).float()

    # Triangles in atlas texel units (x = column, y = row), grouped by plane, for the coverage op.
    tri_xy, counts = [], []
    for p, tris in enumerate(plane_triangles):
        x, y = plane_texels(planes, p, tris.double().cpu(), texel)
        tri_xy.append(torch.stack([x + float(offset[p, 1]), y + float(offset[p, 0])], -1))
        counts.append(len(tris))
    tri_xy = torch.cat(tri_xy).float() if tri_xy else torch.zeros(0, 3, 2)
    offsets = torch.zeros(len(counts) + 1, dtype=torch.int64)
    offsets[1:] = torch.cumsum(torch.tensor(counts, dtype=torch.int64), 0)
    coverage = texel_coverage(tri_xy, offsets, texel_plane)
    return Atlas(texel=float(texel), gutter=int(gutter), offset=torch.from_numpy(offset),
                 shape=torch.from_numpy(shape), texel_plane=texel_plane, texel_ij=texel_ij, centre=centre,
                 normal=normal, coverage=coverage, mask=coverage > 0)


@dataclass
class BilinearTaps:
    """The four texels each of ``N`` world points reads in :func:`plane_bilinear` (rows, columns ``[4, N]``)
    and their weights ``[4, N]`` (0 on texels their plane does not cover): found once for points that
    look up several maps (the pictures of one view)."""

    rows: np.ndarray
    cols: np.ndarray
    weights: np.ndarray

    @classmethod
    def of(cls, scene, plane: np.ndarray, points: np.ndarray) -> "BilinearTaps":
        atlas = scene.atlas
        mask = atlas.mask.cpu().numpy()
        offset, shape = atlas.offset.cpu().numpy()[plane], atlas.shape.cpu().numpy()[plane]
        # From the texel centres: a point at a centre reads that texel alone.
        x, y = (c.cpu().numpy() - 0.5 for c in atlas.plane_texels(scene.planes, torch.as_tensor(plane, dtype=torch.int64),
                                                                   torch.from_numpy(np.asarray(points, dtype=np.float64))))
        x = np.clip(x, 0, shape[:, 1] - 1)
        y = np.clip(y, 0, shape[:, 0] - 1)
        x0, y0 = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
        rows, cols, weights = [], [], []
        for dy in (0, 1):
            for dx in (0, 1):
                xi = np.minimum(x0 + dx, shape[:, 1] - 1)
                yi = np.minimum(y0 + dy, shape[:, 0] - 1)
                w = (1 - np.abs(x - (x0 + dx))) * (1 - np.abs(y - (y0 + dy)))
                r, c = offset[:, 0] + yi, offset[:, 1] + xi
                rows.append(r)
                cols.append(c)
                weights.append(w * mask[r, c])
        return cls(np.stack(rows), np.stack(cols), np.stack(weights))

    def lookup(self, texel_values: torch.Tensor) -> np.ndarray:
        """``[N]`` the map ``[H, W]`` at the points (0 where no tap is covered)."""
        values = texel_values.detach().float().cpu().numpy()
        total, weight = np.zeros(self.rows.shape[1]), np.zeros(self.rows.shape[1])
        for r, c, w in zip(self.rows, self.cols, self.weights):
            total += w * values[r, c]
            weight += w
        return np.where(weight > 0, total / np.maximum(weight, 1e-12), 0.0)


def plane_bilinear(scene, texel_values: torch.Tensor, plane: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Bilinear lookup of an atlas-shaped ``[H, W]`` map at world points ``[N, 3]`` on planes ``[N]``,
    using only covered texels of each point's own plane."""
    return BilinearTaps.of(scene, plane, points).lookup(texel_values)

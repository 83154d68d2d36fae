"""Receiver-light pairs that a solid wall hides wholly, found without tracing their shadow rays.

In a building of many rooms most shadow rays end on a wall: a receiver in one room gets nothing from the
lights of the others. For a tile of nearby receivers and one light, a ray from the tile to the light's
centre (and one back) names a candidate plane, its first hit. Every shadow ray of the tile to the light
runs from the tile's box of ray starts to the light's square of nodes, so it crosses that plane inside
the crossings of the 8 × 4 corner-to-corner segments (the convex hull of both ends, cut by the plane). If
every texel under those crossings is wholly covered by the plane's faces, every such ray is blocked: the
test is conservative (exact), never a cut-off; pairs it does not settle are traced ray by ray as before.

A texel counts as solid when its coverage is 1, no boundary edge of its plane's faces (a hole's rim, a
crack between faces) passes through it or next to it, and its plane's faces do not overlap (so coverage
is area, not a sum of duplicates). A plane's faces lie within ``deviation`` metres of it; the crossings
are widened by what that can shift them, and both ends of every segment must clear the plane by twice it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from torchlight._open3d import o3d
from torchlight import ops
from torchlight.scene.rows import unique_rows

# Receivers are grouped into cubes of these edges (metres), coarse first: smaller tiles settle more
# pairs near doors, larger ones cost fewer tests, so a room's worth of receivers behind a wall is
# settled by a few 2 m tiles and only the rest is tested again in half-metre tiles.
TILES = (2.0, 0.5)
# Segments must cross the plane at least this steeply (cosine to its normal): a grazing ray's crossing
# moves far along the plane for the faces' small deviation from it.
MIN_COSINE = 0.2
# A tested (tile, light) must stand for this many (receiver, light) pairs on average, or the test is skipped:
# it costs about what tracing four pairs' 3 x 3 rays does.
MIN_PAIRS_PER_TEST = 4
# (tile, light) tests per batch.
BLOCK_ROWS = 1 << 16
# Coverage this close to 1 is full (float32 sums of a few clipped triangle areas).
FULL = 1.0 - 1e-5


@dataclass
class SolidTexels:
    """Which atlas texels an opaque plane's faces cover wholly, for box queries.

    Attributes:
        atlas: the atlas it was made for (a scene's atlas is rebuilt when mid-air planes are added).
        offset, shape: ``[P, 2]`` int64 the atlas's plane blocks (on the CPU, where the test runs).
        origin: ``[P, 3]`` float64 the planes' origins; axes: ``[P, 3, 3]`` float64 their u, v, normal.
        holes: ``[H + 1, W + 1]`` int64 summed-area table of texels that are not solid.
        deviation: ``[P]`` float64 largest distance of a plane's face corners from the plane, metres
            (``inf`` for mid-air planes, which block nothing).
    """

    atlas: object
    offset: torch.Tensor
    shape: torch.Tensor
    origin: torch.Tensor
    axes: torch.Tensor
    holes: torch.Tensor
    deviation: torch.Tensor

    def all_solid(self, plane: torch.Tensor, lo: torch.Tensor, hi: torch.Tensor) -> torch.Tensor:
        """``[M]`` bool: every texel of ``plane [M]`` whose square meets the box ``lo..hi [M, 2]`` (plane
        texel units, x along u, y along v) is solid; False where the box leaves the plane's rectangle."""
        c0, r0 = torch.floor(lo[:, 0]).long(), torch.floor(lo[:, 1]).long()
        c1, r1 = torch.floor(hi[:, 0]).long(), torch.floor(hi[:, 1]).long()
        rows, cols = self.shape[plane, 0], self.shape[plane, 1]
        inside = (c0 >= 0) & (r0 >= 0) & (c1 < cols) & (r1 < rows)
        r0, c0 = (r0.clamp(min=0) + self.offset[plane, 0]), (c0.clamp(min=0) + self.offset[plane, 1])
        r1 = torch.minimum(r1, rows - 1).clamp(min=0) + self.offset[plane, 0] + 1
        c1 = torch.minimum(c1, cols - 1).clamp(min=0) + self.offset[plane, 1] + 1
        h = self.holes
        count = h[r1, c1] - h[r0, c1] - h[r1, c0] + h[r0, c0]
        return inside & (count == 0)


def solid_texels(scene) -> SolidTexels:
    """The scene's :class:`SolidTexels`, made once per atlas."""
    cached = getattr(scene, "_solid_texels", None)
    if cached is not None and cached.atlas is scene.atlas:
        return cached
    atlas, planes = scene.atlas, scene.planes
    texel_plane, offset, shape = atlas.texel_plane.cpu(), atlas.offset.cpu(), atlas.shape.cpu()
    P = len(planes)
    origin, u, v, n = (t.cpu().double() for t in (planes.origin, planes.u, planes.v, planes.normal))
    vertices = torch.from_numpy(np.asarray(scene.mesh.vertices, dtype=np.float64))
    faces = torch.from_numpy(np.asarray(scene.mesh.faces, dtype=np.int64))
    face_plane = scene.face_plane.cpu()
    corners = vertices[faces]  # [F, 3, 3]
    off = ((corners - origin[face_plane][:, None]) * n[face_plane][:, None]).sum(-1).abs().amax(1)
    deviation = torch.full((P,), math.inf, dtype=torch.float64)
    mesh_planes = scene.num_mesh_planes
    deviation[:mesh_planes] = torch.zeros(mesh_planes, dtype=torch.float64).scatter_reduce(0, face_plane, off, "amax")

    # Faces that overlap make coverage a sum of duplicates: such a plane has no solid texel.
    cross = torch.linalg.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    face_area = 0.5 * (cross * n[face_plane]).sum(-1).abs()  # projected onto the plane, as coverage counts
    area = torch.zeros(P, dtype=torch.float64).index_add_(0, face_plane, face_area)
    owned = texel_plane >= 0
    covered = torch.zeros(P, dtype=torch.float64).index_add_(
        0, texel_plane[owned], atlas.texel_area(torch.float64).cpu()[owned])
    honest = (area <= covered * (1 + 1e-3) + 1e-9) & ~planes.midair.cpu()
    solid = owned & (atlas.coverage.cpu() >= FULL) & honest[texel_plane.clamp(min=0)]

    # Boundary edges (used by one face of their plane): the texels they pass through, and their
    # neighbours, are not solid. Samples every quarter texel find every texel within an eighth of one.
    # Corners at the same place are one vertex here (an STL repeats them per face).
    _, welded = unique_rows(np.round(np.asarray(scene.mesh.vertices) / 1e-7))
    welded = torch.from_numpy(welded.reshape(-1).astype(np.int64))[faces]
    edges = torch.cat([welded[:, [0, 1]], welded[:, [1, 2]], welded[:, [2, 0]]])
    edge_plane = face_plane.repeat(3)
    ends_sorted = torch.sort(edges, 1).values
    V = int(welded.max()) + 1
    if V * V * P < 1 << 62:  # one integer per (edge, plane): a plain sort, not rows'
        key = (ends_sorted[:, 0] * V + ends_sorted[:, 1]) * P + edge_plane
        _, inverse, counts = torch.unique(key, return_inverse=True, return_counts=True)
    else:
        key = torch.cat([ends_sorted, edge_plane[:, None]], 1)
        _, inverse, counts = torch.unique(key, dim=0, return_inverse=True, return_counts=True)
    rim = counts[inverse] == 1
    ends = torch.cat([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])[rim]
    a, b, p = vertices[ends[:, 0]], vertices[ends[:, 1]], edge_plane[rim]
    steps = torch.ceil((b - a).norm(dim=1) / (0.25 * atlas.texel)).long().clamp(min=1)
    which = torch.repeat_interleave(torch.arange(len(steps)), steps + 1)
    start = torch.cumsum(steps + 1, 0) - (steps + 1)
    t = (torch.arange(len(which)) - start[which]).double() / steps[which].double()
    point = a[which] + t[:, None] * (b - a)[which]
    pw = p[which]
    x, y = atlas.plane_texels(planes, pw, point)
    col, row = torch.floor(x).long(), torch.floor(y).long()
    H, W = atlas.size
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            r = torch.minimum((row + dr).clamp(min=0), shape[pw, 0] - 1) + offset[pw, 0]
            c = torch.minimum((col + dc).clamp(min=0), shape[pw, 1] - 1) + offset[pw, 1]
            solid[r.clamp(0, H - 1), c.clamp(0, W - 1)] = False

    holes = torch.zeros((H + 1, W + 1), dtype=torch.int64)
    holes[1:, 1:] = (~solid).long().cumsum(0).cumsum(1)
    result = SolidTexels(atlas=atlas, offset=offset, shape=shape, origin=origin, axes=torch.stack([u, v, n], 1),
                         holes=holes, deviation=deviation)
    scene._solid_texels = result
    return result


def walled_off(scene, starts: torch.Tensor, corners: torch.Tensor, centres: torch.Tensor,
               wanted: torch.Tensor | None = None) -> torch.Tensor:
    """``[N, L]`` bool: True where a solid wall blocks every segment from ray start ``starts[n]`` to any
    point of light ``l``'s node square (``corners [L, 4, 3]``, lifted off the light like the rays' ends;
    ``centres [L, 3]`` a point inside it). False says nothing (trace those rays).

    Args:
        scene: a :class:`torchlight.Scene`; starts ``[N, 3]`` metres (already lifted off their surfaces).
        wanted: ``[N, L]`` bool, the pairs whose answer is needed (others may come out False).
    """
    N, L = starts.shape[0], corners.shape[0]
    walled = torch.zeros((N, L), dtype=torch.bool)
    if N == 0 or L == 0:
        return walled.to(starts.device)
    s = starts.detach().cpu().double()
    corners, centres = corners.detach().cpu().double(), centres.detach().cpu().double()
    open_ = torch.ones((N, L), dtype=torch.bool) if wanted is None else wanted.detach().cpu().clone()
    for size in TILES:  # each tile size asks only about the pairs the larger ones left open
        found = _walled_in_tiles(scene, s, size, corners, centres, open_)
        walled |= found
        open_ &= ~found
    return walled.to(starts.device)


def _walled_in_tiles(scene, s, size: float, corners, centres, wanted) -> torch.Tensor:
    """:func:`walled_off` for receivers grouped into tiles of edge ``size``: ``[N, L]`` bool (CPU, float64
    inputs), the pairs in ``wanted`` that a wall hides from their whole tile."""
    N, L = wanted.shape
    tile, lo, hi = _tiles(scene, s, size)
    T = len(lo)
    per_tile = torch.zeros((T, L)).index_add_(0, tile, wanted.float())
    ti, li = torch.nonzero(per_tile > 0).unbind(1)
    if len(ti) == 0 or float(per_tile.sum()) < MIN_PAIRS_PER_TEST * len(ti):
        # Receivers too sparse for their tiles (a coarse lattice, a few probes): tracing their rays costs less.
        return torch.zeros((N, L), dtype=torch.bool)
    # One ray each way between every tile's middle and every light's centre names the candidate planes.
    solid = solid_texels(scene)
    a, b = 0.5 * (lo + hi)[ti], centres[li]
    face_plane = scene.face_plane.cpu()
    settled = torch.zeros(len(ti), dtype=torch.bool)
    for first, second in ((a, b), (b, a)):  # the second only for the pairs the first did not settle
        rows = torch.nonzero(~settled)[:, 0]
        rays = torch.cat([first[rows], second[rows] - first[rows]], 1).float().numpy()
        hit = scene.raycaster.cast_rays(o3d.core.Tensor.from_numpy(np.ascontiguousarray(rays)))
        t_hit = torch.from_numpy(hit["t_hit"].numpy())
        ids = torch.from_numpy(hit["primitive_ids"].numpy().astype(np.int64))
        keep = t_hit < 1
        rows, ids = rows[keep], ids[keep]
        for c in range(0, len(rows), BLOCK_ROWS):  # bounded [rows, 8, 4] work arrays
            r, i = rows[c:c + BLOCK_ROWS], ids[c:c + BLOCK_ROWS]
            settled[r] = _blocks(solid, face_plane[i], lo[ti[r]], hi[ti[r]], corners[li[r]])
    walled = torch.zeros((T, L), dtype=torch.bool)
    walled[ti, li] = settled
    return walled[tile] & wanted


def _tiles(scene, s: torch.Tensor, size: float) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The cubes of edge ``size`` (m) that hold ray starts ``s [N, 3]`` (float64): each start's tile
    ``[N]`` and the tiles' boxes ``lo``, ``hi`` ``[T, 3]``. The last point set's tiles are kept on the
    scene: the residual passes ask about the same vote points once per light they try."""
    cache = getattr(scene, "_wall_tiles", None)
    if cache is None or cache[0].shape != s.shape or not torch.equal(cache[0], s):
        cache = scene._wall_tiles = (s.clone(), {})
    if size in cache[1]:
        return cache[1][size]
    cell = torch.floor(s / size).long()
    cell -= cell.amin(0)
    span = cell.amax(0) + 1
    key = (cell[:, 0] * span[1] + cell[:, 1]) * span[2] + cell[:, 2]
    cells = int(span.prod())
    if cells <= max(1 << 20, 4 * len(s)):  # a building's cells: numbered through a dense table, no sort
        present = torch.zeros(cells, dtype=torch.bool)
        present[key] = True
        tile = (torch.cumsum(present, 0) - 1)[key]
    else:
        _, tile = torch.unique(key, return_inverse=True)
    T = int(tile.max()) + 1
    lo = torch.full((T, 3), math.inf, dtype=torch.float64).scatter_reduce(0, tile[:, None].expand(-1, 3), s, "amin")
    hi = torch.full((T, 3), -math.inf, dtype=torch.float64).scatter_reduce(0, tile[:, None].expand(-1, 3), s, "amax")
    cache[1][size] = (tile, lo, hi)
    return tile, lo, hi


def _blocks(solid: SolidTexels, plane, lo, hi, square) -> torch.Tensor:
    """``[M]`` bool: every segment from box ``lo..hi [M, 3]`` to the convex hull of ``square [M, 4, 3]``
    crosses ``plane [M]`` within its solid texels, both ends clear of it (:func:`torchlight.ops.wall_blocks`)."""
    return ops.wall_blocks(plane, lo, hi, square, origin=solid.origin, axes=solid.axes, deviation=solid.deviation,
                           holes=solid.holes, offset=solid.offset, shape=solid.shape, texel=solid.atlas.texel,
                           min_cosine=MIN_COSINE)

"""Pure-torch references of the ops in :mod:`torchlight.ops`, written for clarity, not speed.

Tests compare every kernel (CPU and CUDA) with these on the same inputs.
"""
from __future__ import annotations

import math

import torch

from torchlight.contour import brightest_offset_at


def _clip(polygon: list[tuple[float, float]], axis: int, bound: float, sign: float) -> list[tuple[float, float]]:
    """Part of a convex polygon where ``sign * (coord[axis] - bound) <= 0`` (one Sutherland-Hodgman step)."""
    out = []
    for k, a in enumerate(polygon):
        b = polygon[(k + 1) % len(polygon)]
        da, db = sign * (a[axis] - bound), sign * (b[axis] - bound)
        if da <= 0:
            out.append(a)
        if da * db < 0:
            t = da / (da - db)
            out.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
    return out


def _area(polygon: list[tuple[float, float]]) -> float:
    return 0.5 * abs(sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(polygon, polygon[1:] + polygon[:1])))


def texel_coverage_reference(tri_xy: torch.Tensor, plane_tri_offsets: torch.Tensor,
                             texel_plane: torch.Tensor) -> torch.Tensor:
    """Same function as :func:`torchlight.ops.texel_coverage`, in float64 Python (small inputs only)."""
    tri = tri_xy.detach().double().cpu().tolist()
    offsets = plane_tri_offsets.cpu().tolist()
    owner = texel_plane.cpu()
    coverage = torch.zeros(owner.shape, dtype=torch.float64)
    for row, col in torch.nonzero(owner >= 0).tolist():
        p = int(owner[row, col])
        total = 0.0
        for t in range(offsets[p], offsets[p + 1]):
            poly = [tuple(c) for c in tri[t]]
            for axis, bound, sign in ((0, col, -1.0), (0, col + 1, 1.0), (1, row, -1.0), (1, row + 1, 1.0)):
                poly = _clip(poly, axis, bound, sign) if poly else poly
            total += _area(poly) if len(poly) >= 3 else 0.0
        coverage[row, col] = min(total, 1.0)
    return coverage.to(tri_xy.device)


def point_irradiance_reference(s, n_s, c, n_c):
    """Paper eq. 2 per unit power, broadcasting ``[..., 3]`` tensors (float64)."""
    d = c - s
    r2 = (d * d).sum(-1)
    cos_s = (n_s * d).sum(-1)
    cos_c = -(n_c * d).sum(-1)
    lit = (cos_s > 0) & (cos_c > 0) & (r2 > 1e-24)
    return torch.where(lit, cos_s * cos_c / (torch.pi * r2.clamp_min(1e-24) ** 2), torch.zeros((), dtype=d.dtype))


def _pairs(vote_pos, vote_normal, vote_irradiance, vote_plane, plane_frame, plane_grid, plane_allowed):
    """Every (lit vote, allowed other plane) pair, in the kernels' order, in float64:
    ``(vote, s, n_s, E_s, origin, u, v, n_c, (row0, col0, rows, cols))``."""
    P = plane_frame.shape[0]
    allowed = torch.ones(P, dtype=torch.bool) if plane_allowed is None else plane_allowed
    for sv in range(vote_pos.shape[0]):
        s, n_s, e_s = vote_pos[sv].double(), vote_normal[sv].double(), float(vote_irradiance[sv])
        if e_s <= 0:
            continue
        for p in range(P):
            if p != int(vote_plane[sv]) and bool(allowed[p]):
                yield (sv, s, n_s, e_s, *plane_frame[p].double(), plane_grid[p].tolist())


def _candidates(votes: list, texels: list) -> tuple[torch.Tensor, torch.Tensor]:
    """The per-pair lists of votes and flat texels joined into ``(vote_index [K], texel_index [K])``."""
    if not votes:
        return torch.zeros(0, dtype=torch.int64), torch.zeros(0, dtype=torch.int64)
    return torch.cat(votes), torch.cat(texels)


def _straddling(f: torch.Tensor, row0: int, col0: int, W: int, texel_mask: torch.Tensor) -> torch.Tensor:
    """The flat atlas texels of a plane (its grid at ``row0``, ``col0``) whose corner values ``f [rows + 1,
    cols + 1]`` are not all on one side of 0 (>= 0 inside), and that the mask keeps."""
    inside = (f >= 0).to(torch.int64)
    count = inside[:-1, :-1] + inside[1:, :-1] + inside[:-1, 1:] + inside[1:, 1:]
    rr, cc = torch.nonzero((count > 0) & (count < 4), as_tuple=True)
    flat = (row0 + rr) * W + (col0 + cc)
    return flat[texel_mask.reshape(-1)[flat]]


def _contour_reference(light, vote_pos, vote_normal, vote_irradiance, vote_plane, plane_frame, plane_grid,
                       texel_mask, texel, plane_allowed):
    """Every pair's straddling texels for a light of illuminance ``light(s, n_s, corners, n_c, u, v)``
    at every corner of every plane, in float64: ``(vote_index [K], texel_index [K])``."""
    W = texel_mask.shape[1]
    votes, texels = [], []
    for sv, s, n_s, e_s, origin, u, v, n_c, (row0, col0, rows, cols) in _pairs(
            vote_pos, vote_normal, vote_irradiance, vote_plane, plane_frame, plane_grid, plane_allowed):
        jj, ii = torch.meshgrid(torch.arange(rows + 1, dtype=torch.float64),
                                torch.arange(cols + 1, dtype=torch.float64), indexing="ij")
        corners = origin + (ii * texel)[..., None] * u + (jj * texel)[..., None] * v
        flat = _straddling(light(s, n_s, corners, n_c, u, v) - e_s, row0, col0, W, texel_mask)
        votes.append(torch.full_like(flat, sv))
        texels.append(flat)
    return _candidates(votes, texels)


def contour_candidates_reference(vote_pos, vote_normal, vote_irradiance, vote_plane, plane_frame, plane_grid,
                                 texel_mask, *, texel, power, plane_allowed=None, contour="exact"):
    """Same function as :func:`torchlight.ops.contour_candidates` (without the pair count): every corner
    of every plane evaluated in float64, no culling, no bounding boxes."""
    assert contour == "exact"
    return _contour_reference(lambda s, n_s, c, n_c, u, v: power * point_irradiance_reference(s, n_s, c, n_c),
                              vote_pos, vote_normal, vote_irradiance, vote_plane, plane_frame, plane_grid, texel_mask,
                              texel, plane_allowed)


def max_normalised_irradiance(cos_a: torch.Tensor, sin_a: torch.Tensor) -> torch.Tensor:
    """Closed-form brightest e = E·π·h²/Φ on a plane seen at angle α (docs/how-it-works.md, "The brightest point"), as the C++ kernel
    computes it (``max_normalised_irradiance`` in ``csrc/contour_math.h``)."""
    vq = brightest_offset_at(cos_a, sin_a, 1e-30)
    lit = vq * sin_a + cos_a
    e = lit / (1 + vq**2) ** 2
    return torch.where(lit > 0, e, torch.zeros_like(e))  # (the offset's denominator is 0 only where lit <= 0)


def ellipse_candidates_reference(vote_pos, vote_normal, vote_irradiance, vote_plane, plane_frame, plane_grid,
                                 texel_mask, *, texel, power, plane_allowed=None):
    """Same function as :func:`torchlight.ops.contour_candidates` with ``contour="ellipse-fit"``: the
    kernel's pair culling, the pure-torch fit of :mod:`torchlight.contour` per pair, and eq. 3 drawn at
    the kernel's parameter steps (at most a quarter texel apart) into the plane's grid."""
    from torchlight.contour import fit_contour_ellipses  # noqa: PLC0415  (contour imports ops)

    W = texel_mask.shape[1]
    votes, texels = [], []
    for sv, s, n_s, e_t, origin, u, v, n_c, (row0, col0, rows, cols) in _pairs(
            vote_pos, vote_normal, vote_irradiance, vote_plane, plane_frame, plane_grid, plane_allowed):
        rel = s - origin
        h, foot_x, foot_y = float(rel @ n_c), float(rel @ u), float(rel @ v)
        cos_a, tilt_x, tilt_y = float(-(n_s @ n_c)), float(n_s @ u), float(n_s @ v)
        tilt = math.hypot(tilt_x, tilt_y)
        alpha = math.atan2(tilt, cos_a)
        e_max = float(max_normalised_irradiance(torch.tensor(cos_a, dtype=torch.float64),
                                                torch.tensor(tilt, dtype=torch.float64)))
        e_s = e_t * math.pi * h * h / power
        if not (h > 0 and 0 < e_s < e_max):
            continue
        corners = [origin + i * cols * texel * u + j * rows * texel * v for i in (0, 1) for j in (0, 1)]
        if max(float(n_s @ (c - s)) for c in corners) <= 0:
            continue  # the plane is behind the receiver
        radius = h * math.sqrt(max(e_s ** (-2.0 / 3.0) - 1, 0.0))
        i0, i1 = max(math.floor((foot_x - radius) / texel) - 1, 0), min(math.ceil((foot_x + radius) / texel) + 1, cols)
        j0, j1 = max(math.floor((foot_y - radius) / texel) - 1, 0), min(math.ceil((foot_y + radius) / texel) + 1, rows)
        if i1 <= i0 or j1 <= j0:
            continue
        a, b, d, y_m = fit_contour_ellipses(torch.tensor([alpha], dtype=torch.float64),
                                            torch.tensor([e_s / e_max], dtype=torch.float64))[0].tolist()
        speed = h * math.hypot(a, b * (1 + 2 * abs(d)))
        n = int(min(max(math.ceil(2 * math.pi * speed / (0.25 * texel)), 16), 4e6))
        t = torch.arange(n, dtype=torch.float64) * (2 * math.pi / n)
        x, y = a * torch.sin(t), y_m + b * (torch.cos(t) + d * torch.cos(2 * t))
        tx, ty = (tilt_x / tilt, tilt_y / tilt) if tilt > 1e-12 else (0.0, 1.0)
        px, py = foot_x + h * (x * ty + y * tx), foot_y + h * (-x * tx + y * ty)
        i, j = torch.floor(px / texel), torch.floor(py / texel)
        keep = (i >= 0) & (j >= 0) & (i < cols) & (j < rows)
        local = torch.unique(j[keep].long() * cols + i[keep].long())
        flat = (row0 + local // cols) * W + (col0 + local % cols)
        flat = flat[texel_mask.reshape(-1)[flat]]
        votes.append(torch.full_like(flat, sv))
        texels.append(flat)
    return _candidates(votes, texels)


def luminaire_irradiance_reference(s, n_s, c, n_c, u, v, power, c_grid, gamma_grid, table):
    """A luminaire's illuminance at receiver ``s`` (normal ``n_s``) from ``c`` on a plane (axis ``n_c``,
    C = 0 along ``u``, C = 90 along ``-v``: ``u x n_c``), flux ``power``, intensity per lumen ``table [NC, NG]`` on
    ``c_grid``, ``gamma_grid`` (degrees); broadcasting ``[..., 3]`` (float64). Light leaves only into the
    plane's front half-space."""
    d = s - c  # luminaire -> receiver
    r2 = (d * d).sum(-1)
    r = r2.clamp_min(1e-24).sqrt()
    cos_s = -(n_s * d).sum(-1) / r
    front = (n_c * d).sum(-1)
    gamma = torch.rad2deg(torch.acos((front / r).clamp(-1, 1)))
    cdeg = torch.remainder(torch.rad2deg(torch.atan2(-(d * v).sum(-1), (d * u).sum(-1))), 360.0)
    i = (torch.searchsorted(c_grid, cdeg.reshape(-1), right=True) - 1).clamp(0, len(c_grid) - 2).reshape(cdeg.shape)
    j = (torch.searchsorted(gamma_grid, gamma.reshape(-1), right=True) - 1).clamp(0, len(gamma_grid) - 2).reshape(gamma.shape)
    tc = (cdeg - c_grid[i]) / (c_grid[i + 1] - c_grid[i])
    tg = (gamma - gamma_grid[j]) / (gamma_grid[j + 1] - gamma_grid[j])
    low = table[i, j] * (1 - tg) + table[i, j + 1] * tg
    high = table[i + 1, j] * (1 - tg) + table[i + 1, j + 1] * tg
    intensity = low * (1 - tc) + high * tc
    lit = (cos_s > 0) & (front > 0) & (r2 > 1e-24)
    return torch.where(lit, power * intensity * cos_s / r2.clamp_min(1e-24), torch.zeros((), dtype=d.dtype))


def luminaire_contour_candidates_reference(vote_pos, vote_normal, vote_irradiance, vote_plane, plane_frame, plane_grid,
                                           texel_mask, *, texel, power, c_grid, gamma_grid, table, plane_allowed=None):
    """Same function as :func:`torchlight.ops.luminaire_contour_candidates` (without the pair count):
    every corner of every plane evaluated in float64, no culling."""
    c_grid, gamma_grid, table = c_grid.double(), gamma_grid.double(), table.double()
    return _contour_reference(
        lambda s, n_s, c, n_c, u, v: luminaire_irradiance_reference(s, n_s, c, n_c, u, v, power, c_grid, gamma_grid, table),
        vote_pos, vote_normal, vote_irradiance, vote_plane, plane_frame, plane_grid, texel_mask, texel, plane_allowed)


def poisson_disc_reference(position: torch.Tensor, plane: torch.Tensor, order: torch.Tensor, radius: float) -> torch.Tensor:
    """:func:`torchlight.ops.poisson_disc` by another route: every pair of a plane closer than ``radius``
    (the same float32 ``(dx² + dy²) + dz² < r²``), then parallel rounds (Luby) that keep each undecided
    point no undecided neighbour precedes in ``order`` and drop the neighbours of kept ones, which ends
    where one dart after another would. ``[N]`` bool."""
    position, count = position.float(), len(position)
    rank = torch.empty(count, dtype=torch.int64)
    rank[order] = torch.arange(count)
    src, dst = [], []
    for p in torch.unique(plane).tolist():
        own = torch.nonzero(plane == p)[:, 0]
        d = position[own][:, None, :] - position[own][None, :, :]
        near = (d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]) + d[..., 2] * d[..., 2] < torch.tensor(radius, dtype=torch.float32) ** 2
        near.fill_diagonal_(False)
        i, j = torch.nonzero(near, as_tuple=True)
        src.append(own[i])
        dst.append(own[j])
    src, dst = torch.cat(src) if src else torch.zeros(0, dtype=torch.int64), torch.cat(dst) if dst else torch.zeros(0, dtype=torch.int64)
    state = torch.zeros(count, dtype=torch.int8)  # 0 undecided, 1 kept, -1 dropped
    while bool((state == 0).any()):
        undecided = state == 0
        live = undecided[src] & undecided[dst]
        first = torch.full((count,), count, dtype=torch.int64).scatter_reduce(0, src[live], rank[dst[live]], reduce="amin")
        keep = undecided & (rank < first)
        state[keep] = 1
        near_kept = torch.zeros(count, dtype=torch.bool)
        near_kept[src[keep[dst]]] = True
        state[undecided & ~keep & near_kept] = -1
    return state == 1


def wall_blocks_reference(plane, lo, hi, square, *, origin, axes, deviation, holes, offset, shape, texel, min_cosine):
    """:func:`torchlight.ops.wall_blocks` in float64 torch, row by row as tensors. ``[M]`` bool."""
    bits = torch.tensor([[(k >> d) & 1 for d in range(3)] for k in range(8)], dtype=torch.float64)  # [8, 3]
    o, ax, dev = origin[plane], axes[plane], deviation[plane]  # [M, 3], [M, 3, 3], [M]
    corner = lo[:, None] + bits[None] * (hi - lo)[:, None]  # [M, 8, 3]
    box = torch.einsum("mkc,mac->mak", corner - o[:, None], ax)  # [M, 3, 8]
    far = torch.einsum("mjc,mac->maj", square - o[:, None], ax)  # [M, 3, 4]
    clear = 2 * dev + 2e-4
    sa, sb = box[:, 2], far[:, 2]
    apart = (((sa > clear[:, None]).all(1) & (sb < -clear[:, None]).all(1))
             | ((sa < -clear[:, None]).all(1) & (sb > clear[:, None]).all(1))) & torch.isfinite(dev)
    dx, dy = far[:, 0, None, :] - box[:, 0, :, None], far[:, 1, None, :] - box[:, 1, :, None]  # [M, 8, 4]
    ds = sb[:, None, :] - sa[:, :, None]
    cosine = ds.abs().amin((1, 2)) / (dx * dx + dy * dy + ds * ds).amax((1, 2)).sqrt().clamp_min(1e-12)
    frac = sa[:, :, None] / -ds
    px, py = (box[:, 0, :, None] + frac * dx).flatten(1), (box[:, 1, :, None] + frac * dy).flatten(1)
    tangent = torch.sqrt((1 - cosine.clamp(max=1) ** 2).clamp_min(0)) / cosine.clamp_min(min_cosine)
    margin = (clear * tangent + 1e-4) / texel
    c0, r0 = torch.floor(px.amin(1) / texel - margin).long(), torch.floor(py.amin(1) / texel - margin).long()
    c1, r1 = torch.floor(px.amax(1) / texel + margin).long(), torch.floor(py.amax(1) / texel + margin).long()
    rows, cols = shape[plane, 0], shape[plane, 1]
    inside = (c0 >= 0) & (r0 >= 0) & (c1 < cols) & (r1 < rows)
    R0, C0 = (r0 + offset[plane, 0]).clamp(0, holes.shape[0] - 1), (c0 + offset[plane, 1]).clamp(0, holes.shape[1] - 1)
    R1 = (r1 + offset[plane, 0] + 1).clamp(0, holes.shape[0] - 1)
    C1 = (c1 + offset[plane, 1] + 1).clamp(0, holes.shape[1] - 1)
    count = holes[R1, C1] - holes[R0, C1] - holes[R1, C0] + holes[R0, C0]
    return apart & (cosine >= min_cosine) & inside & (count == 0)

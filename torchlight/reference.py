"""Pure-torch references of the ops in :mod:`torchlight.ops`, written for clarity, not speed.

Tests compare every kernel (CPU and CUDA) with these on the same inputs.
"""
from __future__ import annotations

import torch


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

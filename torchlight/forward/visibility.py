"""Visibility of segments through the scene's occluders (open3d / Embree raycasting, CPU)."""
from __future__ import annotations

import numpy as np
import torch

from torchlight._open3d import o3d

# Endpoints are pushed this far off their surfaces along the normals, so a segment does not hit the
# surface it starts or ends on (metres; well above float32 resolution in rooms tens of metres wide).
SURFACE_OFFSET = 1e-3
CHUNK_RAYS = 1 << 21


def segments_visible(raycaster: o3d.t.geometry.RaycastingScene, start: torch.Tensor, end: torch.Tensor) -> torch.Tensor:
    """Whether each segment ``start -> end`` is free of occluders.

    Args:
        raycaster: the scene's occluders.
        start, end: ``[N, 3]`` endpoints, metres (any device; raycasting runs on the CPU).

    Returns:
        ``[N]`` bool on ``start``'s device, True where nothing blocks the open segment.
    """
    s = start.detach().float().cpu()
    rays = torch.empty((s.shape[0], 6))
    rays[:, :3] = s
    # Directions are not normalised, so t in [0, 1] spans exactly the segment.
    torch.sub(end.detach().float().cpu(), s, out=rays[:, 3:])
    return rays_visible(raycaster, rays).to(start.device)


def rays_visible(raycaster: o3d.t.geometry.RaycastingScene, rays: torch.Tensor) -> torch.Tensor:
    """Whether each ray ``[R, 6]`` (float32 on the CPU: start, end - start) is free of occluders between
    its start and its end: ``[R]`` bool on the CPU."""
    count = rays.shape[0]
    out = torch.empty(count, dtype=torch.bool)
    for a in range(0, count, CHUNK_RAYS):
        b = min(count, a + CHUNK_RAYS)
        chunk = o3d.core.Tensor.from_numpy(rays[a:b].contiguous().numpy())
        out[a:b] = torch.from_numpy(~raycaster.test_occlusions(chunk, tnear=0.0, tfar=1.0).numpy())
    return out


def surface_plane(scene, points: torch.Tensor, normals: torch.Tensor, tolerance: float = 2e-3,
                  chunk: int = 4096) -> torch.Tensor:
    """``[N]`` int64 the plane each surface point (``[N, 3]``, unit ``normals [N, 3]``) lies on, told by
    its normal: a plane facing the same way (within 8°) within ``tolerance`` m of it and whose bounding
    rectangle holds it; where none does, the plane of the nearest face. A point on an edge (the floor at
    the foot of a wall) belongs to the surface its normal says, not to whichever face is nearest."""
    planes = scene.planes
    solid = ~planes.midair.cpu()
    origin, u, v, n = (t.cpu().double() for t in (planes.origin, planes.u, planes.v, planes.normal))
    extent = planes.extent.cpu().double()
    p, pn = points.detach().cpu().double(), normals.detach().cpu().double()
    out = torch.full((len(p),), -1, dtype=torch.int64)
    for a in range(0, len(p), chunk):
        # Only the planes facing the point's way can hold it: in a room most face elsewhere, so the
        # distances are taken for those (point, plane) pairs alone.
        i, k = torch.nonzero(((pn[a:a + chunk] @ n.T) > 0.99) & solid[None], as_tuple=True)  # by point, then plane
        rel = p[a + i] - origin[k]
        x, y, h = (rel * u[k]).sum(-1), (rel * v[k]).sum(-1), (rel * n[k]).sum(-1)
        fits = (h.abs() < tolerance) & (x > -tolerance) & (y > -tolerance) & (x < extent[k, 0] + tolerance) \
            & (y < extent[k, 1] + tolerance)
        i, k, score = i[fits], k[fits], h.abs()[fits]
        # Per point the nearest such plane; of planes equally near, the first.
        nearest = score.new_full((len(p[a:a + chunk]),), float("inf")).scatter_reduce(0, i, score, "amin")
        tie = score == nearest[i]
        first = i.new_full(nearest.shape, len(n)).scatter_reduce(0, i[tie], k[tie], "amin")
        out[a:a + chunk] = torch.where(first < len(n), first, torch.full_like(first, -1))
    missing = out < 0
    if bool(missing.any()):
        hit = scene.raycaster.compute_closest_points(o3d.core.Tensor(p[missing].float().numpy()))
        out[missing] = scene.face_plane[torch.from_numpy(hit["primitive_ids"].numpy().astype(np.int64))]
    return out.to(points.device)


def off_other_surfaces(scene, points: torch.Tensor, normals: torch.Tensor, offset: float = SURFACE_OFFSET) -> torch.Tensor:
    """``[N, 3]`` the points moved so that their shadow rays (which start ``offset`` along the normal)
    start clear of every other surface too: a point on an edge or in a corner would start its rays on
    the adjacent wall, and every ray would hit it at once (the point comes out dark). Where the lifted
    start still touches a surface, it is pushed ``offset`` along that face's normal (twice: a corner
    touches two)."""
    start = (points.detach().cpu().double() + offset * normals.detach().cpu().double())
    face_normal = scene.planes.normal.cpu().double()[scene.face_plane]  # [F, 3] as the faces are oriented
    for _ in range(2):
        hit = scene.raycaster.compute_closest_points(o3d.core.Tensor(start.float().numpy()))
        touching = torch.from_numpy((np.linalg.norm(hit["points"].numpy() - start.float().numpy(), axis=1)
                                     < 0.5 * offset))
        if not bool(touching.any()):
            break
        face = torch.from_numpy(hit["primitive_ids"].numpy().astype(np.int64))[touching]
        start[touching] += offset * face_normal[face]
    return (start - offset * normals.detach().cpu().double()).to(points)

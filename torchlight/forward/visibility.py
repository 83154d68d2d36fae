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

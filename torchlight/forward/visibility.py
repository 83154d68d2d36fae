"""Visibility of segments through the scene's occluders (open3d / Embree raycasting, CPU)."""
from __future__ import annotations

import numpy as np
import open3d as o3d
import torch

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
    count = start.shape[0]
    out = torch.empty(count, dtype=torch.bool)
    s = start.detach().float().cpu()
    d = end.detach().float().cpu() - s
    for a in range(0, count, CHUNK_RAYS):
        b = min(count, a + CHUNK_RAYS)
        rays = np.ascontiguousarray(torch.cat([s[a:b], d[a:b]], 1).numpy())
        # Directions are not normalised, so t in [0, 1] spans exactly the segment.
        occluded = raycaster.test_occlusions(o3d.core.Tensor(rays), tnear=0.0, tfar=1.0).numpy()
        out[a:b] = torch.from_numpy(~occluded)
    return out.to(start.device)

"""Cosine-weighted rays over a surface's hemisphere and the atlas texel each one reaches: what the patch
solve's gather rays (:mod:`torchlight.forward.radiosity`) and the final gather's read rays
(:mod:`torchlight.forward.final_gather`) share."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from torchlight._open3d import o3d
from torchlight.scene.planes import tangent_frame


def stratified_hemisphere(sets: int, count: int, generator: torch.Generator, dtype=torch.float64) -> torch.Tensor:
    """``[sets, count, 3]`` cosine-weighted unit directions about +z, stratified per set (a jittered
    grid on the unit disk, lifted to the hemisphere: Malley's method)."""
    side = max(1, int(math.sqrt(count)))
    i, j = torch.meshgrid(torch.arange(side), torch.arange(side), indexing="ij")
    cells = torch.stack([i.reshape(-1), j.reshape(-1)], 1).to(dtype)  # [side², 2]
    extra = count - side * side  # leftovers: plain random
    base = torch.cat([cells / side, torch.zeros(extra, 2, dtype=dtype)]) if extra else cells / side
    scale = torch.cat([torch.full((side * side, 1), 1.0 / side, dtype=dtype),
                       torch.ones(extra, 1, dtype=dtype)]) if extra else torch.full((side * side, 1), 1.0 / side, dtype=dtype)
    u = base[None] + scale[None] * torch.rand(sets, count, 2, generator=generator, dtype=dtype)
    r, phi = torch.sqrt(u[..., 0]), 2 * math.pi * u[..., 1]
    return torch.stack([r * torch.cos(phi), r * torch.sin(phi), torch.sqrt(torch.clamp(1 - u[..., 0], min=0))], -1)


def about_normals(local: torch.Tensor, normals: torch.Tensor) -> torch.Tensor:
    """Directions ``local [S, M, 3]`` about +z turned about unit ``normals [S, 3]``, in the frame
    :func:`torchlight.scene.planes.tangent_frame` gives them: ``[S, M, 3]``."""
    frame_u, frame_v = tangent_frame(normals, torch.tensor([0.0, 0.0, 1.0], dtype=normals.dtype))
    return local[..., :1] * frame_u[:, None] + local[..., 1:2] * frame_v[:, None] + local[..., 2:] * normals[:, None]


@dataclass
class FaceTexels:
    """Per mesh face, what :func:`landing_texels` reads: ``table [F, 8]`` float32, the atlas texel
    coordinates of its corners within its plane (column x0, x1 - x0, x2 - x0, then row y0, y1 - y0,
    y2 - y0: a point at barycentric (a, b) lies at x0 + a (x1 - x0) + b (x2 - x0)) and the largest
    column and row of its plane (a hair under their ends), and ``base [F]`` int64, the flat atlas index
    of its plane's texel (0, 0)."""

    table: torch.Tensor
    base: torch.Tensor

    @classmethod
    def of(cls, scene) -> "FaceTexels":
        atlas, planes = scene.atlas, scene.planes
        plane = scene.face_plane
        x, y = atlas.plane_texels(planes, plane[:, None], torch.from_numpy(scene.mesh.vertices[scene.mesh.faces]).double())
        shape, offset = atlas.shape.cpu()[plane].double(), atlas.offset.cpu()[plane]
        end = shape - 1e-3  # a hit on a plane's far edge lands in its last texel
        table = torch.cat([x[:, :1], x[:, 1:] - x[:, :1], y[:, :1], y[:, 1:] - y[:, :1], end[:, 1:], end[:, :1]], 1)
        return cls(table.float(), offset[:, 0] * atlas.size[1] + offset[:, 1])


def landing_texels(scene, rays: torch.Tensor, faces: FaceTexels, width: int):
    """Where ``rays [R, 6]`` (float32: start, direction; metres) first reach the front of a face: ``[R]``
    int64 the flat atlas index (row · ``width`` + column) of the texel, -1 where the ray leaves the
    scene, -2 where it reaches the back of a face; and ``[R, 2]`` float32 where in that texel (column,
    row offsets from its centre, in texels: -0.5 to 0.5)."""
    result = scene.raycaster.cast_rays(o3d.core.Tensor.from_numpy(np.ascontiguousarray(rays.numpy())))
    found = torch.from_numpy(np.isfinite(result["t_hit"].numpy()))
    # Misses carry open3d's INVALID_ID: read face 0 for them, then drop it.
    face = torch.where(found, torch.from_numpy(result["primitive_ids"].numpy().astype(np.int64)), 0)
    front = found & (torch.einsum("rc,rc->r", torch.from_numpy(result["primitive_normals"].numpy()), rays[:, 3:]) < 0)
    ab = torch.from_numpy(result["primitive_uvs"].numpy())
    t = faces.table.index_select(0, face)
    x = torch.minimum((t[:, 0] + ab[:, 0] * t[:, 1] + ab[:, 1] * t[:, 2]).clamp_min(0), t[:, 6])
    y = torch.minimum((t[:, 3] + ab[:, 0] * t[:, 4] + ab[:, 1] * t[:, 5]).clamp_min(0), t[:, 7])
    col, row = x.floor(), y.floor()
    texel = faces.base.index_select(0, face) + row.long() * width + col.long()
    texel = torch.where(front, texel, torch.where(found, -2, -1))
    return texel, torch.stack([x - col - 0.5, y - row - 0.5], 1)

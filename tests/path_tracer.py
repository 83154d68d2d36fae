"""A brute-force path tracer on open3d rays, used only in tests: a third estimator of interreflected light,
independent of torchlight's radiosity (patches, gathering, interpolation) and of Radiance's irradiance
cache. Direct light at every path vertex is torchlight's exact model (checked against Radiance -ab 0 in
tests/test_radiance.py).

    E(x) = E_d(x) + E[ sum_k rho^k E_d(y_k) ]

over cosine-weighted paths x -> y_1 -> ... -> y_bounces (the k-th surface a path reaches; a path that
leaves the scene or reaches the back of a face ends there), every vertex's direct light counted, so a
path of B vertices is B bounces of interreflection.
"""
from __future__ import annotations

import math

import numpy as np
import open3d as o3d
import torch

from torchlight.forward.direct import irradiance
from torchlight.forward.visibility import SURFACE_OFFSET, off_other_surfaces


def _cosine_directions(normals: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One cosine-weighted direction about each of ``normals [N, 3]``."""
    r = np.sqrt(rng.random(len(normals)))
    phi = 2 * math.pi * rng.random(len(normals))
    helper = np.where(np.abs(normals[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    u = np.cross(normals, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(normals, u)
    z = np.sqrt(np.maximum(0.0, 1.0 - r * r))
    return (r * np.cos(phi))[:, None] * u + (r * np.sin(phi))[:, None] * v + z[:, None] * normals


def direct_at(scene, lights, points: np.ndarray, normals: np.ndarray, chunk: int = 200_000) -> np.ndarray:
    """torchlight's exact direct irradiance ``[N]`` at surface points (edges and corners handled)."""
    out = np.zeros(len(points))
    for a in range(0, len(points), chunk):
        p = torch.from_numpy(points[a:a + chunk]).float()
        n = torch.from_numpy(normals[a:a + chunk]).float()
        out[a:a + chunk] = irradiance(off_other_surfaces(scene, p, n), n, lights, scene=scene, samples_per_side=3,
                                      progress=False).double().numpy()
    return out


def indirect(scene, lights, points: np.ndarray, normals: np.ndarray, *, albedo: float, bounces: int = 2,
             paths: int = 4096, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``(mean [N], standard error [N])`` of the interreflected irradiance (W/m²) at ``points [N, 3]``
    with unit ``normals [N, 3]``, from ``paths`` paths each of up to ``bounces`` surface vertices, on a
    scene of uniform reflectance ``albedo``."""
    rng = np.random.default_rng(seed)
    n_points = len(points)
    origin = np.repeat(points + SURFACE_OFFSET * normals, paths, 0)
    normal = np.repeat(normals, paths, 0)
    owner = np.repeat(np.arange(n_points), paths)
    total = np.zeros(len(origin))
    throughput = np.ones(len(origin))
    alive = np.arange(len(origin))
    face_normals = scene.mesh.face_normals
    for _ in range(bounces):
        direction = _cosine_directions(normal, rng)
        rays = np.concatenate([origin, direction], 1).astype(np.float32)
        result = scene.raycaster.cast_rays(o3d.core.Tensor(rays))
        t = result["t_hit"].numpy().astype(np.float64)
        face = result["primitive_ids"].numpy().astype(np.int64)
        found = np.isfinite(t)
        hit_normal = face_normals[np.where(found, face, 0)]
        front = found & ((hit_normal * direction).sum(1) < 0)
        origin, normal = (origin + t[:, None] * direction)[front], hit_normal[front]
        alive, throughput = alive[front], throughput[front] * albedo
        if len(alive) == 0:
            break
        total[alive] += throughput * direct_at(scene, lights, origin, normal)
        origin = origin + SURFACE_OFFSET * normal
    per_path = total.reshape(n_points, paths)
    return per_path.mean(1), per_path.std(1) / math.sqrt(paths)

"""Where the lights' own flux goes first: the share of each light's flux whose first hit is no surface
(an opening, an open side) or the back of a face.

A direct simulation's escaped flux cannot be the emitted flux less the texels' sum of E·A: that sum is a
quadrature of the irradiance at texel centres, which counts a light a few centimetres from a surface
high (the light under a ceiling a texel from the wall it meets) and made "escaped" negative. Rays from
the lights themselves count what leaves: each light's emission, cosine-weighted about its normal for a
Lambertian square, its luminous intensity for a luminaire (uniform directions weighted by I(C, γ)).
"""
from __future__ import annotations

import math

import numpy as np
import torch

from torchlight._open3d import o3d
from torchlight.forward.hemisphere import about_normals, stratified_hemisphere
from torchlight.scene.planes import tangent_frame

ESCAPE_RAYS = 4096  # per light: a share known to about 1/sqrt(4096) of the escaping part, ±0.8 % of a light's flux
START_OFF = 1e-4  # m: rays start this far in front of the light, clear of the surface it is mounted on


def emission(lights, rays: int = ESCAPE_RAYS, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """Directions ``[L, R, 3]`` (float64, unit) out of each light and their shares ``[L, R]`` of its
    flux (each row sums to 1): stratified cosine-weighted about the normal, equal shares (a Lambertian
    square); uniform over the sphere, shares ∝ the luminaire's intensity (a luminaire)."""
    generator = torch.Generator().manual_seed(seed)
    normal = lights.normal.detach().cpu().double()
    count = len(normal)
    if lights.luminaire is None:
        directions = about_normals(stratified_hemisphere(count, rays, generator), normal)
        return directions, torch.full((count, rays), 1.0 / rays, dtype=torch.float64)
    from torchlight.forward.luminaire import photometric_frame

    # Uniform directions on the sphere (z = cos γ uniform in [-1, 1], stratified; azimuth random).
    z = 1 - 2 * (torch.arange(rays, dtype=torch.float64) + torch.rand(count, rays, generator=generator,
                                                                        dtype=torch.float64)) / rays
    phi = 2 * math.pi * torch.rand(count, rays, generator=generator, dtype=torch.float64)
    s = torch.sqrt((1 - z * z).clamp_min(0))
    axis, aim, across = photometric_frame(normal, lights.aims().detach().cpu().double())
    directions = (z[..., None] * axis[:, None] + (s * torch.cos(phi))[..., None] * aim[:, None]
                  + (s * torch.sin(phi))[..., None] * across[:, None])
    intensity = lights.luminaire.intensity(torch.rad2deg(phi), torch.rad2deg(torch.acos(z.clamp(-1, 1))))
    total = intensity.sum(1, keepdim=True)
    shares = torch.where(total > 0, intensity / total.clamp_min(1e-300), torch.full_like(intensity, 1.0 / rays))
    return directions, shares


def emitting_points(lights, rays: int, seed: int = 0) -> torch.Tensor:
    """``[L, R, 3]`` float64 points the rays leave from: uniform over each Lambertian square (a light
    that overlaps a wall sends part of its light behind it), the centre of a point light or a luminaire
    (its opening is a few centimetres), :data:`START_OFF` in front of it."""
    generator = torch.Generator().manual_seed(seed + 1)
    normal = lights.normal.detach().cpu().double()
    centre = lights.position.detach().cpu().double() + START_OFF * normal
    size = lights.size.detach().cpu().double() if lights.luminaire is None else torch.zeros(len(normal), dtype=torch.float64)
    u, v = tangent_frame(normal, torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64))
    a, b = (torch.rand(len(normal), rays, generator=generator, dtype=torch.float64) - 0.5 for _ in range(2))
    return centre[:, None] + size[:, None, None] * (a[..., None] * u[:, None] + b[..., None] * v[:, None])


def escaped_share(scene, lights, rays: int = ESCAPE_RAYS, seed: int = 0) -> torch.Tensor:
    """``[L]`` float64: the share of each light's flux whose first hit is no surface or the back of a
    face (light that no surface of the scene receives)."""
    if len(lights) == 0:
        return torch.zeros(0, dtype=torch.float64)
    if lights.mixed:  # each product's lights with its own distribution
        share = torch.zeros(len(lights), dtype=torch.float64)
        for index, part in lights.kinds():
            share[index.cpu()] = escaped_share(scene, part, rays, seed)
        return share
    directions, shares = emission(lights, rays, seed)
    start = emitting_points(lights, rays, seed)
    batch = torch.cat([start, directions], -1).reshape(-1, 6).float().numpy()
    result = scene.raycaster.cast_rays(o3d.core.Tensor(np.ascontiguousarray(batch)))
    hit = torch.from_numpy(np.isfinite(result["t_hit"].numpy()))
    facing = (torch.from_numpy(result["primitive_normals"].numpy()).double() * directions.reshape(-1, 3)).sum(1) < 0
    lost = (~(hit & facing)).reshape(shares.shape).double()
    return (lost * shares).sum(1)

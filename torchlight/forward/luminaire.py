"""Direct light of manufacturers' luminaires: their intensity distribution I(C, γ) (an IES or EULUMDAT
file's :class:`torchlight.photometry.Photometry`), with shadows.

A luminaire sits at ``position`` and shines along its ``axis`` (γ = 0: a downlight's nadir); ``aim`` is
its C = 0 direction (its length), and C = 90 lies along ``aim x axis``: counterclockwise seen from behind
the luminaire (for a downlight aimed down with C = 0 along +x, C = 90 is +y, as IES files and Radiance's
ies2rad have it). Scaled to the luminaire's flux Φ, a receiver
at distance d and angle θ to the direction of the light gets ``E = Φ · I₁(C, γ) · cos θ / d²`` (I₁ the
intensity per lumen), where it sees the luminaire. Closer than ``NEAR`` opening sizes, the opening is
integrated instead: ``NEAR_NODES²`` points over it, each with its share of the intensity and its own
shadow ray.
"""
from __future__ import annotations

import math

import torch

from torchlight.errors import TorchlightError
from torchlight.forward.visibility import SURFACE_OFFSET, segments_visible

NEAR = 5.0  # opening sizes: closer than this, the opening is integrated
NEAR_NODES = 6  # per side of the opening
CHUNK_PAIRS = 1 << 20  # receiver-node pairs at a time


class Luminaire:
    """A :class:`Photometry` as torch tables: intensity per lumen of the luminaire's flux (cd/lm) on its
    (C, γ) grid (degrees), and its luminous opening; ``flux`` (lm) is what the file's candela emit."""

    def __init__(self, photometry):
        shape = photometry.per_lumen()
        self.photometry = photometry
        self.flux = photometry.flux
        self.name = photometry.source
        self.c = torch.tensor(shape.c, dtype=torch.float64)
        self.gamma = torch.tensor(shape.gamma, dtype=torch.float64)
        self.table = torch.tensor(shape.candela, dtype=torch.float64)  # [NC, NG]
        self.opening = photometry.opening
        # Most files are rotationally symmetric on an evenly spaced γ grid: then a lookup needs neither the
        # C interpolation nor a search (the same values, a third of the time).
        self.symmetric = bool((self.table == self.table[:1]).all())  # the same at every C
        self._c_step, self._gamma_step = _even_step(self.c), _even_step(self.gamma)

    @classmethod
    def from_file(cls, path: str) -> "Luminaire":
        from torchlight.photometry import read_photometry

        return cls(read_photometry(path))

    def intensity(self, c: torch.Tensor, gamma: torch.Tensor) -> torch.Tensor:
        """I₁ at ``c``, ``gamma`` (degrees, same shape), cd/lm: bilinear on the grid, as the file's own
        readers interpolate."""
        g64 = gamma.double().clamp(0.0, 180.0)
        j = _interval(self.gamma, g64, self._gamma_step)
        tg = (g64 - self.gamma[j]) / (self.gamma[j + 1] - self.gamma[j])
        t = self.table
        if self.symmetric:
            return (t[0, j] * (1 - tg) + t[0, j + 1] * tg).to(c.dtype)
        c64 = torch.remainder(c.double(), 360.0)
        i = _interval(self.c, c64, self._c_step)
        tc = (c64 - self.c[i]) / (self.c[i + 1] - self.c[i])
        low = t[i, j] * (1 - tg) + t[i, j + 1] * tg
        high = t[i + 1, j] * (1 - tg) + t[i + 1, j + 1] * tg
        return (low * (1 - tc) + high * tc).to(c.dtype)

    @property
    def peak(self) -> float:
        """The largest intensity per lumen, cd/lm (a Lambertian emitter's is 1/π)."""
        return float(self.table.max())

    def opening_nodes(self, count: int = NEAR_NODES) -> torch.Tensor:
        """``[K, 2]`` points over the opening in its own frame (along C = 0, along C = 90), m, each
        standing for an equal share of it: a grid over a rectangle, a concentric map onto a disc or
        ellipse (the other shapes by their footprint); ``[[0, 0]]`` for a point."""
        o = self.opening
        if o.shape == "point" or o.size == 0:
            return torch.zeros(1, 2, dtype=torch.float64)
        s = (torch.arange(count, dtype=torch.float64) + 0.5) / count * 2 - 1
        a, b = torch.meshgrid(s, s, indexing="ij")
        a, b = a.reshape(-1), b.reshape(-1)
        if "rectangle" in o.shape:
            return torch.stack([0.5 * o.length * a, 0.5 * o.width * b], 1)
        # Shirley and Chiu's concentric map: the square's equal areas onto the disc's.
        first = a.abs() > b.abs()
        radius = torch.where(first, a, b)
        angle = torch.where(first, (math.pi / 4) * b / a.where(first, torch.ones_like(a)),
                            math.pi / 2 - (math.pi / 4) * a / b.where(~first, torch.ones_like(b)))
        return torch.stack([0.5 * o.length * radius * torch.cos(angle), 0.5 * o.width * radius * torch.sin(angle)], 1)


def _even_step(grid: torch.Tensor) -> float | None:
    """The spacing of an evenly spaced grid (degrees), or None."""
    if len(grid) < 2:
        return None
    step = (grid[1:] - grid[:-1])
    return float(step[0]) if bool(torch.allclose(step, step[0], rtol=0, atol=1e-9)) and float(step[0]) > 0 else None


def _interval(grid: torch.Tensor, x: torch.Tensor, step: float | None) -> torch.Tensor:
    """``[...]`` int64 the grid interval each of ``x`` falls in (clamped to the grid's ends)."""
    if step is not None:
        k = torch.floor((x - grid[0]) / step).long()
    else:
        k = torch.searchsorted(grid, x.reshape(-1), right=True).reshape(x.shape) - 1
    return k.clamp(0, len(grid) - 2)


def photometric_frame(axis: torch.Tensor, aim: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``[..., 3]`` unit γ = 0, C = 0 and C = 90 directions of luminaires with ``axis`` and ``aim`` (the
    aim made perpendicular to the axis)."""
    axis = axis / axis.norm(dim=-1, keepdim=True)
    aim = aim - (aim * axis).sum(-1, keepdim=True) * axis
    if bool((aim.norm(dim=-1) < 1e-6).any()):
        raise TorchlightError("a luminaire's aim (its C = 0 direction) must not lie along its axis")
    aim = aim / aim.norm(dim=-1, keepdim=True)
    return axis, aim, torch.cross(aim, axis, dim=-1)


def per_lumen(d: torch.Tensor, normal: torch.Tensor, axis: torch.Tensor, aim: torch.Tensor, across: torch.Tensor,
              luminaire: Luminaire) -> torch.Tensor:
    """Illuminance per lumen of the luminaire's flux (lx/lm, unshadowed, point form) at receivers ``d``
    away from it (luminaire -> receiver, m) with unit ``normal``; its frame ``axis``, ``aim``,
    ``across`` from :func:`photometric_frame`. All ``[..., 3]``, broadcast; ``[...]``. Differentiable
    in ``d`` away from the axis itself (the refinement moves luminaires through it)."""
    dist = d.norm(dim=-1).clamp_min(1e-9)
    unit = d / dist[..., None]
    # acos' is infinite at ±1: a hair inside, so a receiver right under the light has a finite gradient.
    cos_gamma = (unit * axis).sum(-1).clamp(-1.0 + 1e-7, 1.0 - 1e-7)
    gamma = torch.rad2deg(torch.acos(cos_gamma))
    # (a table the same at every C needs no C: any will do)
    c = gamma if luminaire.symmetric else torch.rad2deg(torch.atan2((unit * across).sum(-1), (unit * aim).sum(-1) + 1e-12))
    cos_receiver = (-(unit * normal).sum(-1)).clamp_min(0.0)
    return luminaire.intensity(c, gamma) * cos_receiver / dist.pow(2)


def luminaire_irradiance(points: torch.Tensor, normals: torch.Tensor, position: torch.Tensor, axis: torch.Tensor,
                         aim: torch.Tensor, flux: torch.Tensor, luminaire: Luminaire, *, scene=None,
                         per_light: bool = False, point_form: bool = False) -> torch.Tensor:
    """Direct illuminance of ``L`` luminaires of one kind at ``N`` receivers.

    Args:
        points, normals: ``[N, 3]`` receivers (m) and their unit normals.
        position, axis, aim: ``[L, 3]``: where each luminaire is, its γ = 0 direction and its C = 0
            direction (made perpendicular to the axis here).
        flux: ``[L]`` each luminaire's flux, lm (W gives W/m²).
        luminaire: their :class:`Luminaire`; scene: casts shadows when given.
        per_light: ``[N, L]`` contributions instead of their sum.
        point_form: every receiver sees the opening's centre only (near ones too): what smooth light,
            gathered over patches, can take.

    Returns:
        ``[N]`` (or ``[N, L]``) illuminance, lx.
    """
    dtype = points.dtype
    axis, aim, across = photometric_frame(axis, aim)
    nodes = (torch.zeros(1, 2) if point_form else luminaire.opening_nodes()).to(dtype)  # [K, 2]
    size = luminaire.opening.size
    N, L, K = points.shape[0], position.shape[0], nodes.shape[0]
    out = points.new_zeros(N, L)
    rows = max(1, CHUNK_PAIRS // max(1, L))
    for a in range(0, N, rows):
        p, n = points[a:a + rows], normals[a:a + rows]  # [n, 3]
        d = p[:, None] - position[None]  # [n, L, 3] luminaire centre -> receiver
        # Far receivers see the centre only; near ones (closer than NEAR opening sizes) integrate the opening.
        near = d.norm(dim=-1) < NEAR * size if K > 1 else torch.zeros(d.shape[:2], dtype=torch.bool, device=d.device)
        e = per_lumen(d, n[:, None], axis[None], aim[None], across[None], luminaire)
        e = torch.where(near, torch.zeros((), dtype=dtype), e)
        if scene is not None:
            e = e * _seen(scene, position[None].expand_as(d), axis[None].expand_as(d), p[:, None].expand_as(d),
                          n[:, None].expand_as(d), e > 0)
        if bool(near.any()):
            i, j = torch.nonzero(near, as_tuple=True)
            parts = []
            for b in range(0, len(i), max(1, CHUNK_PAIRS // K)):  # [P, K] receiver-node pairs at a time
                ii, jj = i[b:b + CHUNK_PAIRS // K], j[b:b + CHUNK_PAIRS // K]
                source = (position[jj][:, None] + nodes[None, :, :1] * aim[jj][:, None]
                          + nodes[None, :, 1:] * across[jj][:, None])  # [P, K, 3]
                en = per_lumen(p[ii][:, None] - source, n[ii][:, None], axis[jj][:, None], aim[jj][:, None],
                               across[jj][:, None], luminaire) / K
                if scene is not None:
                    en = en * _seen(scene, source, axis[jj][:, None].expand_as(source),
                                    p[ii][:, None].expand_as(source), n[ii][:, None].expand_as(source), en > 0)
                parts.append(en.sum(-1))
            e = e.index_put((i, j), torch.cat(parts))
        out[a:a + rows] = e * flux[None].to(dtype)
    return out if per_light else out.sum(-1)


def _seen(scene, source: torch.Tensor, axis: torch.Tensor, receiver: torch.Tensor, normal: torch.Tensor,
          lit: torch.Tensor) -> torch.Tensor:
    """``[...]`` float 1 where the segment from ``source`` (just off the luminaire, along its ``axis``) to
    ``receiver`` (just off its surface, along ``normal``) is clear, for the ``lit`` pairs (0 elsewhere);
    all ``[..., 3]``."""
    start = (source + SURFACE_OFFSET * axis).reshape(-1, 3)
    end = (receiver + SURFACE_OFFSET * normal).reshape(-1, 3)
    flat = lit.reshape(-1)
    visible = torch.zeros_like(flat)
    visible[flat] = segments_visible(scene.raycaster, start[flat].detach(), end[flat].detach())
    return visible.reshape(lit.shape).to(source.dtype)

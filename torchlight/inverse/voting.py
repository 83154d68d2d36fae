"""Casting votes: cull (vote point, plane) pairs and rasterize contours (one op), test visibility, accumulate.

Every vote point s with target E_s votes for the texels where a standard light would give it exactly
E_s (paper §4.1), as far as the segment s → texel is unblocked (mid-air planes never block).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import torch
from tqdm.auto import tqdm

from torchlight.ops import contour_candidates, luminaire_contour_candidates
from torchlight.forward.visibility import SURFACE_OFFSET, segments_visible
from torchlight.progress import checkpoint

# Vote points per chunk: bounds the (vote, plane) pair and candidate lists in memory.
CHUNK_VOTES = 4096


@dataclass
class VoteStats:
    """Counts and seconds of one vote, per stage."""

    vote_points: int = 0
    pairs: int = 0
    candidates: int = 0
    rays: int = 0
    seconds: dict = field(default_factory=lambda: {"culling + contour raster": 0.0, "visibility": 0.0,
                                                    "accumulation": 0.0})

    def add(self, other: "VoteStats") -> None:
        self.vote_points += other.vote_points
        self.pairs += other.pairs
        self.candidates += other.candidates
        self.rays += other.rays
        for k, v in other.seconds.items():
            self.seconds[k] = self.seconds.get(k, 0.0) + v


def plane_tables(scene) -> tuple[torch.Tensor, torch.Tensor]:
    """The vote op's plane inputs: ``plane_frame [P, 4, 3]`` (origin, u, v, normal) and ``plane_grid
    [P, 4]`` int64 (atlas row0, col0, rows, cols)."""
    planes, atlas = scene.planes, scene.atlas
    return (torch.stack([planes.origin, planes.u, planes.v, planes.normal], 1),
            torch.cat([atlas.offset, atlas.shape], 1))


def cast_votes(scene, position, normal, own_plane, irradiance, *, power: float, contour: str = "exact",
               allowed_planes: torch.Tensor | None = None, texel_mask: torch.Tensor | None = None,
               progress: bool | None = None, luminaire=None) -> tuple[torch.Tensor, VoteStats]:
    """Accumulates the votes of ``S`` vote points into a vote atlas.

    Args:
        scene: the :class:`torchlight.Scene`.
        position, normal: ``[S, 3]`` vote points; own_plane: ``[S]`` their planes (never voted for).
        irradiance: ``[S]`` target E_s each must receive from one standard light (W/m²).
        power: the standard light's power Φ (lm).
        contour: ``"exact"`` (iso-line sign change over texel corners), ``"ellipse"`` or ``"ellipse-fit"``
            (the paper's deformed ellipse from the vote table, or fitted per vote).
        allowed_planes: ``[P]`` bool, vote only for these planes (default all).
        texel_mask: ``[H, W]`` bool, vote only for these texels (default the covered ones; a mount).
        luminaire: the standard light is this :class:`torchlight.forward.luminaire.Luminaire` (aimed along
            each plane's normal, C = 0 along its u; exact contours only), not a Lambertian square.

    Returns:
        votes ``[H, W]`` float32 (visible contour texels per vote, summed) and the stage statistics.
    """
    atlas = scene.atlas
    device = position.device
    H, W = atlas.size
    votes = torch.zeros(H * W, dtype=torch.float32, device=device)
    frame, grid = plane_tables(scene)
    grid = grid.to(device)
    # Segments run between points lifted off their surfaces: lifted once here, gathered per candidate.
    texel_end = (atlas.centre + SURFACE_OFFSET * atlas.normal).reshape(-1, 3)
    vote_start = position + SURFACE_OFFSET * normal
    stats = VoteStats(vote_points=int(position.shape[0]))
    count = position.shape[0]
    chunks = range(0, count, CHUNK_VOTES)
    show = progress if progress is not None else count > 4 * CHUNK_VOTES
    for a in tqdm(chunks, desc="voting", unit="chunk", disable=not show, leave=False):
        b = min(count, a + CHUNK_VOTES)
        checkpoint()
        t = time.perf_counter()
        mask = atlas.mask if texel_mask is None else texel_mask
        if luminaire is not None:
            vote, texel, pairs = luminaire_contour_candidates(position[a:b], normal[a:b], irradiance[a:b], own_plane[a:b],
                                                              frame, grid, mask, luminaire, texel=atlas.texel, power=power,
                                                              plane_allowed=allowed_planes)
        else:
            vote, texel, pairs = contour_candidates(position[a:b], normal[a:b], irradiance[a:b], own_plane[a:b], frame,
                                                    grid, mask, texel=atlas.texel, power=power,
                                                    plane_allowed=allowed_planes, contour=contour)
        vote = vote + a
        stats.pairs += pairs
        stats.candidates += int(vote.shape[0])
        stats.seconds["culling + contour raster"] += time.perf_counter() - t
        t = time.perf_counter()
        visible = segments_visible(scene.raycaster, vote_start.index_select(0, vote), texel_end.index_select(0, texel))
        stats.rays += int(vote.shape[0])
        stats.seconds["visibility"] += time.perf_counter() - t
        t = time.perf_counter()
        votes += torch.bincount(texel[visible], minlength=H * W).to(votes)
        stats.seconds["accumulation"] += time.perf_counter() - t
    return votes.reshape(H, W), stats

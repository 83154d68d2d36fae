"""``torch.ops.torchlight`` wrappers, their fake (meta) kernels, and input checks.

The kernels live in ``csrc/`` (CPU always, CUDA when built with it); the dispatcher picks one by the
device of the inputs. Pure-torch references of the same functions are in :mod:`torchlight.reference`.
"""
from __future__ import annotations

import torch

try:
    from torchlight import _C  # noqa: F401  (loading it registers the ops)
except ImportError as error:  # pragma: no cover - only when the build is missing or stale
    hint = " (the extension was built against another torch: rebuild it)" if "undefined symbol" in str(error) else ""
    raise ImportError(
        f"torchlight's op library could not be loaded{hint}: {error}\n"
        "Build it with: pip install --no-build-isolation -e ."
    ) from error


@torch.library.register_fake("torchlight::texel_coverage")
def _texel_coverage_fake(tri_xy, plane_tri_offsets, texel_plane):
    torch._check(tri_xy.dim() == 3 and tri_xy.shape[1] == 3 and tri_xy.shape[2] == 2)
    torch._check(texel_plane.dim() == 2)
    return tri_xy.new_empty(texel_plane.shape)


def texel_coverage(tri_xy: torch.Tensor, plane_tri_offsets: torch.Tensor, texel_plane: torch.Tensor) -> torch.Tensor:
    """Covered fraction of every atlas texel by its own plane's triangles.

    Args:
        tri_xy: ``[T, 3, 2]`` float32 triangle corners in atlas texel units (x = column, y = row);
            texel ``(row, col)`` is the unit square ``[col, col+1] x [row, row+1]``.
        plane_tri_offsets: ``[P + 1]`` int64; plane ``p`` owns triangles ``offsets[p]:offsets[p+1]``.
        texel_plane: ``[H, W]`` int64 plane owning each texel, ``-1`` for gutters.

    Returns:
        ``[H, W]`` float32 in ``[0, 1]``: the area of the texel inside its plane's triangles.
    """
    if tri_xy.dim() != 3 or tri_xy.shape[1:] != (3, 2):
        raise ValueError(f"texel_coverage: tri_xy must have shape [T, 3, 2], got {tuple(tri_xy.shape)}")
    if plane_tri_offsets.dim() != 1 or texel_plane.dim() != 2:
        raise ValueError("texel_coverage: plane_tri_offsets must be [P + 1] and texel_plane [H, W]")
    device = texel_plane.device
    return torch.ops.torchlight.texel_coverage(
        tri_xy.to(device=device, dtype=torch.float32),
        plane_tri_offsets.to(device=device, dtype=torch.int64),
        texel_plane.to(torch.int64),
    )


CONTOURS = ("exact",)


@torch.library.register_fake("torchlight::contour_candidates")
def _contour_candidates_fake(vote_pos, vote_normal, vote_irradiance, pair_vote, pair_plane, plane_frame, plane_grid,
                             texel_mask, texel, power, contour):
    count = torch.library.get_ctx().new_dynamic_size()
    return pair_vote.new_empty((count,)), pair_vote.new_empty((count,))


def contour_candidates(vote_pos: torch.Tensor, vote_normal: torch.Tensor, vote_irradiance: torch.Tensor,
                       pair_vote: torch.Tensor, pair_plane: torch.Tensor, plane_frame: torch.Tensor,
                       plane_grid: torch.Tensor, texel_mask: torch.Tensor, *, texel: float, power: float,
                       contour: str = "exact") -> tuple[torch.Tensor, torch.Tensor]:
    """Texels crossed by the iso-irradiance contour of each (vote point, plane) pair.

    Vote point s with target E_s votes for texel x of plane P when ``E(s, ·) − E_s`` (paper eq. 2, a
    light of power ``power`` on P) changes sign over x's four corners (``contour="exact"``).

    Args:
        vote_pos, vote_normal: ``[S, 3]`` vote points (metres) and unit normals.
        vote_irradiance: ``[S]`` target E_s (W/m²).
        pair_vote, pair_plane: ``[M]`` int64 (vote, plane) pairs to rasterize (already culled).
        plane_frame: ``[P, 4, 3]`` origin, u, v, normal per plane.
        plane_grid: ``[P, 4]`` int64 atlas (row0, col0, rows, cols) per plane.
        texel_mask: ``[H, W]`` bool, texels that may receive votes.
        texel: texel size (m); power: standard light power (W).

    Returns:
        ``(pair_index [K], texel_index [K])`` int64: the pair and the flat atlas texel ``row·W + col``,
        ordered by pair, then row, then column.
    """
    if contour not in CONTOURS:
        raise ValueError(f"contour must be one of {CONTOURS}, got {contour!r}")
    device = vote_pos.device
    # Until a device has its own kernel, run there on the CPU kernel (a host round trip).
    run_on = device if has_kernel("contour_candidates", device) else torch.device("cpu")
    f32 = lambda t: t.to(device=run_on, dtype=torch.float32).contiguous()  # noqa: E731
    i64 = lambda t: t.to(device=run_on, dtype=torch.int64)  # noqa: E731
    pair, texel_index = torch.ops.torchlight.contour_candidates(
        f32(vote_pos), f32(vote_normal), f32(vote_irradiance), i64(pair_vote), i64(pair_plane), f32(plane_frame),
        i64(plane_grid), texel_mask.to(device=run_on, dtype=torch.bool), float(texel), float(power), contour)
    return pair.to(device), texel_index.to(device)


def has_kernel(op: str, device: torch.device) -> bool:
    """Whether ``torchlight::op`` has a kernel for ``device``'s type in this build."""
    key = {"cpu": "CPU", "cuda": "CUDA"}.get(device.type)
    return key is not None and torch._C._dispatch_has_kernel_for_dispatch_key(f"torchlight::{op}", key)

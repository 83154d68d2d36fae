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

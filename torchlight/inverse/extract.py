"""Light extraction from the vote atlas (paper §4.2): smoothing, non-maxima suppression, threshold,
sub-texel peak refinement, 3D positions, and the merge of peaks that stand for one light.

Smoothing: the paper names a "Laplace filter" for it; a Laplacian is a high-pass that would amplify
single-vote noise, while the text asks for smoothing that enhances clusters, so torchlight uses a
Gaussian low-pass (5 × 5, σ = 1 texel; it fits inside the atlas's 2-texel gutters, so planes never mix).

Mid-air stacks (paper §4.3, Fig. 5) are a voting volume: their slices' votes, stacked, go through 3D
non-maxima suppression (3 slices × 5 × 5 texels), so a light is found once, on the slice where its
cluster is in focus. The focus measure is the smoothed vote count itself: the contours of the points a
light shines on pass through one point only at its height; above or below they spread into a ring
and the count at the centre falls. A parabola through the counts on the slices below and above puts
the height between slices.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

# kornia (its filters and non-maximum suppression) is imported where it is used: a design or a simulation,
# which cast no votes, never loads it (0.2 s of every command's start).

@dataclass
class Peaks:
    """``N`` vote peaks, strongest first.

    Attributes:
        strength: ``[N]`` smoothed votes at the peak texel.
        row, col: ``[N]`` int64 atlas texel.
        plane: ``[N]`` int64 plane.
        position, normal: ``[N, 3]`` light centre (metres, sub-texel) and the plane normal.
    """

    strength: torch.Tensor
    row: torch.Tensor
    col: torch.Tensor
    plane: torch.Tensor
    position: torch.Tensor
    normal: torch.Tensor

    def __len__(self) -> int:
        return self.strength.shape[0]

    def subset(self, keep) -> "Peaks":
        return Peaks(*(t[keep] for t in (self.strength, self.row, self.col, self.plane, self.position, self.normal)))


def smooth_votes(votes: torch.Tensor, mask: torch.Tensor, sigma: float = 1.0) -> torch.Tensor:
    """Gaussian-smoothed votes ``[H, W]``, zero outside covered texels."""
    kernel = 2 * int(round(2 * sigma)) + 1
    import kornia
    smoothed = kornia.filters.gaussian_blur2d(votes[None, None].float(), (kernel, kernel), (sigma, sigma),
                                              border_type="constant")[0, 0]
    return smoothed * mask


def _quadratic_offset(left, centre, right):
    """Vertex of the parabola through three samples at -1, 0, +1, clamped to ±0.5."""
    curvature = left - 2 * centre + right
    offset = torch.where(curvature < 0, 0.5 * (left - right) / curvature.clamp(max=-1e-12), torch.zeros_like(centre))
    return offset.clamp(-0.5, 0.5)


def find_peaks(scene, smoothed: torch.Tensor, *, threshold: float, nms_size: int = 5, volume: bool = True,
               origin: tuple[int, int] = (0, 0), stack_ends: bool = False) -> Peaks:
    """Local maxima of the smoothed vote atlas at or above ``threshold`` (votes), strongest first.

    Positions are refined below the texel by a parabola through each peak and its neighbours on the
    same plane, then mapped to 3D on the peak's plane; the light normal is the plane normal.
    ``smoothed`` may be a window of the atlas (``[h, w]`` from row, column ``origin``) that holds every
    texel with votes and ``nms_size // 2`` texels around them (:func:`vote_peaks`); mid-air stacks are
    then not searched as volumes. ``stack_ends``: a stack's end slices hold the maxima of its volume there
    (a painted intent's, see :func:`_stack_maxima`).
    """
    atlas, planes = scene.atlas, scene.planes
    r0, c0 = origin
    # kornia's nms2d keeps no maximum within half a window of the map's border: pad so the atlas's
    # outer planes are searched like the others.
    half = nms_size // 2
    # nms2d keeps strict maxima only, so a plateau of equal votes (common: votes are counts) would vanish;
    # a ramp far below any real difference breaks such ties, deterministically (by atlas texel, so a
    # window breaks them as the whole atlas does).
    H, W = atlas.size
    h, w = smoothed.shape
    rows = torch.arange(r0, r0 + h, device=smoothed.device)
    cols = torch.arange(c0, c0 + w, device=smoothed.device)
    ramp = (rows[:, None] * W + cols[None, :]).double() / (H * W)
    untied = smoothed.double() + ramp * (1e-4 * float(smoothed.max()))
    padded = torch.nn.functional.pad(untied[None, None], (half, half, half, half))
    import kornia
    maxima = kornia.geometry.subpix.nms2d(padded, (nms_size, nms_size), mask_only=True)[0, 0, half:-half, half:-half]
    stacks = scene.midair_stacks if volume and (h, w) == (H, W) else []
    for stack in stacks:
        _stack_maxima(atlas, untied, maxima, stack, nms_size, stack_ends)
    row, col = torch.nonzero(maxima & (smoothed >= threshold) & (smoothed > 0), as_tuple=True)
    strength = smoothed[row, col]
    order = torch.argsort(strength, descending=True, stable=True)
    row, col, strength = row[order] + r0, col[order] + c0, strength[order]  # atlas texels
    plane = atlas.texel_plane[row, col]

    def neighbour(dr, dc):
        r, c = (row + dr).clamp(0, H - 1), (col + dc).clamp(0, W - 1)
        same = (atlas.texel_plane[r, c] == plane) & atlas.mask[r, c]
        # (a peak lies half an NMS window inside the window, so its neighbours are in it)
        return torch.where(same, smoothed[(r - r0).clamp(0, h - 1), (c - c0).clamp(0, w - 1)], strength)

    dx = _quadratic_offset(neighbour(0, -1), strength, neighbour(0, 1))
    dy = _quadratic_offset(neighbour(-1, 0), strength, neighbour(1, 0))
    j = (row - atlas.offset[plane, 0]).to(smoothed.dtype) + 0.5 + dy
    i = (col - atlas.offset[plane, 1]).to(smoothed.dtype) + 0.5 + dx
    position = planes.origin[plane] + (i * atlas.texel)[:, None] * planes.u[plane] + (j * atlas.texel)[:, None] * planes.v[plane]
    for stack in stacks:  # heights between the slices of a stack
        position = _stack_heights(atlas, planes, smoothed, stack, row, col, plane, strength, position)
    return Peaks(strength, row, col, plane, position, planes.normal[plane])


def vote_peaks(scene, votes: torch.Tensor, mask: torch.Tensor, *, threshold: float, volume: bool = True,
               sigma: float = 1.0, nms_size: int = 5, stack_ends: bool = False) -> Peaks:
    """``find_peaks(scene, smooth_votes(votes, mask, sigma), ...)``, the maxima searched on the window of
    the atlas that holds the smoothed votes: the same peaks, bit for bit (the search compares values and
    breaks ties by texel), at the cost of the window. A light's refit votes on its own plane: a few
    thousand texels of the floor's 358k, whose search took 8 ms a refit. The smoothing stays on the whole
    atlas: a convolution's last bits depend on the image's shape."""
    smoothed = smooth_votes(votes, mask, sigma)
    voted = smoothed != 0
    rows, cols = torch.nonzero(voted.any(1))[:, 0], torch.nonzero(voted.any(0))[:, 0]
    if (volume and len(scene.midair_stacks) > 0) or len(rows) == 0:  # a stack is searched as one volume
        return find_peaks(scene, smoothed, threshold=threshold, nms_size=nms_size, volume=volume, stack_ends=stack_ends)
    # A maximum is judged over half an NMS window around it: beyond that the window's zero border is what
    # the atlas holds.
    margin = nms_size // 2
    H, W = smoothed.shape
    r0, r1 = max(0, int(rows[0]) - margin), min(H, int(rows[-1]) + 1 + margin)
    c0, c1 = max(0, int(cols[0]) - margin), min(W, int(cols[-1]) + 1 + margin)
    return find_peaks(scene, smoothed[r0:r1, c0:c1], threshold=threshold, nms_size=nms_size, volume=volume,
                      origin=(r0, c0))


def _stack_region(atlas, stack):
    """Row and column offsets ``[Z]`` of a stack's slices, and their common shape."""
    offset, shape = atlas.offset[stack], atlas.shape[stack]
    if not bool((shape == shape[0]).all()):
        raise ValueError("the planes of a mid-air stack must share one footprint")
    return offset[:, 0].tolist(), offset[:, 1].tolist(), int(shape[0, 0]), int(shape[0, 1])


def _stack_maxima(atlas, untied, maxima, stack, nms_size, ends: bool = False) -> None:
    """Replaces, in ``maxima [H, W]``, the stack's 2D maxima by those of its volume (3D NMS): on its inner
    slices, and with ``ends`` on its end slices too."""
    rows, cols, h, w = _stack_region(atlas, stack)
    volume = torch.stack([untied[r:r + h, c:c + w] for r, c in zip(rows, cols)])  # [Z, h, w]
    half = nms_size // 2
    padded = torch.nn.functional.pad(volume[None, None], (half, half, half, half, 1, 1))  # kornia's border quirk
    import kornia
    peaks = kornia.geometry.subpix.nms3d(padded, (3, nms_size, nms_size), mask_only=True)[0, 0, 1:-1, half:-half, half:-half]
    for z, (r, c) in enumerate(zip(rows, cols)):
        # In focus means counts falling on both sides: the end slices cannot show that (the focus may be
        # beyond the stack), so a light's votes there hold no peak. Paint has no focus: its counts often
        # fall from one end of the stack to the other (a floor lit as asked from any height up to some),
        # and a pendant at the end of the heights allowed is then the answer (``ends``).
        maxima[r:r + h, c:c + w] = peaks[z] if ends or 0 < z < len(stack) - 1 else False


def _stack_heights(atlas, planes, smoothed, stack, row, col, plane, strength, position):
    """Moves peaks on a stack's slices by the parabola through their counts on the slices around."""
    rows, cols, _, _ = _stack_region(atlas, stack)
    slice_of = {p: z for z, p in enumerate(stack)}
    position = position.clone()
    for k in range(len(row)):
        z = slice_of.get(int(plane[k]))
        if z is None or not 0 < z < len(stack) - 1:
            continue
        r, c = int(row[k]) - rows[z], int(col[k]) - cols[z]
        below = smoothed[rows[z - 1] + r, cols[z - 1] + c]
        above = smoothed[rows[z + 1] + r, cols[z + 1] + c]
        step = 0.5 * (planes.origin[stack[z + 1]] - planes.origin[stack[z - 1]])
        position[k] = position[k] + _quadratic_offset(below, strength[k], above) * step
    return position


def merge_peaks(peaks: Peaks, radius: float) -> Peaks:
    """Keeps the strongest of peaks closer than ``radius`` metres (a light near a corner shows on both
    planes). ``peaks`` must be strongest first."""
    keep = np.ones(len(peaks), dtype=bool)
    if len(peaks) > 1:
        # On the CPU in numpy: a refit's window has a few hundred peaks, one small step each.
        close = (torch.cdist(peaks.position, peaks.position) < radius).cpu().numpy()
        for k in range(len(peaks)):
            if keep[k]:
                keep[k + 1:] &= ~close[k, k + 1:]
    return peaks.subset(torch.from_numpy(keep).to(peaks.strength.device))

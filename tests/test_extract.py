"""Extraction: smoothing, NMS, threshold, sub-texel refinement, 3D positions, cross-plane merge."""
import math

import pytest
import torch

from tests.conftest import box_room
from torchlight.inverse.extract import find_peaks, merge_peaks, smooth_votes, vote_peaks
from torchlight.scene import Scene


def blob(scene, plane, x, y, sigma=1.5, height=100.0):
    """Votes shaped like a Gaussian around plane coordinates (x, y) metres."""
    a = scene.atlas
    votes = torch.zeros(a.size)
    block = a.plane_view(votes, plane)
    jj, ii = torch.meshgrid(torch.arange(block.shape[0]), torch.arange(block.shape[1]), indexing="ij")
    cx, cy = x / a.texel - 0.5, y / a.texel - 0.5
    block += height * torch.exp(-((ii - cx) ** 2 + (jj - cy) ** 2) / (2 * sigma**2))
    return votes


def test_peak_found_below_the_texel_on_its_plane():
    scene = Scene.from_mesh(box_room((6, 4, 3)))
    ceiling = int(torch.nonzero(scene.planes.normal[:, 2] < -0.9)[0])
    votes = blob(scene, ceiling, 2.137, 1.281)
    peaks = find_peaks(scene, smooth_votes(votes, scene.atlas.mask), threshold=10.0)
    assert len(peaks) == 1 and int(peaks.plane[0]) == ceiling
    p = scene.planes
    want = p.origin[ceiling] + 2.137 * p.u[ceiling] + 1.281 * p.v[ceiling]
    assert (peaks.position[0] - want).norm() < 0.1 * scene.texel  # sub-texel
    assert torch.allclose(peaks.normal[0], p.normal[ceiling])


def test_threshold_and_merge_across_planes():
    scene = Scene.from_mesh(box_room((6, 4, 3)))
    p = scene.planes
    ceiling = int(torch.nonzero(p.normal[:, 2] < -0.9)[0])
    wall = int(torch.nonzero(p.normal[:, 0] > 0.9)[0])  # the wall x = 0
    # A light near the ceiling-wall corner shows on both; a weak cluster elsewhere is below threshold.
    corner = torch.tensor([0.05, 2.0, 2.95])
    def plane_xy(k, point):
        rel = point - p.origin[k]
        return float(rel @ p.u[k]), float(rel @ p.v[k])
    votes = blob(scene, ceiling, *plane_xy(ceiling, corner), height=100.0)
    votes += blob(scene, wall, *plane_xy(wall, corner), height=80.0)
    votes += blob(scene, ceiling, *plane_xy(ceiling, torch.tensor([4.0, 2.0, 3.0])), height=5.0)
    peaks = find_peaks(scene, smooth_votes(votes, scene.atlas.mask), threshold=20.0)
    assert len(peaks) == 2 and peaks.strength[0] > peaks.strength[1]
    merged = merge_peaks(peaks, radius=0.3)
    assert len(merged) == 1 and int(merged.plane[0]) == ceiling
    assert (merged.position[0] - corner).norm() < 0.1


def test_smoothing_stays_within_planes():
    scene = Scene.from_mesh(box_room((6, 4, 3)))
    votes = torch.zeros(scene.atlas.size)
    votes[scene.atlas.mask] = 1.0
    smoothed = smooth_votes(votes, scene.atlas.mask)
    assert (smoothed[~scene.atlas.mask] == 0).all()
    # Deep inside a plane a flat field stays flat (the kernel sums to one).
    r, c = (scene.atlas.offset[0] + 10).tolist()
    assert math.isclose(float(smoothed[r, c]), 1.0, rel_tol=1e-5)


def _assert_same_peaks(got, want):
    for name in ("strength", "row", "col", "plane", "position", "normal"):
        a, b = getattr(got, name), getattr(want, name)
        assert a.shape == b.shape and torch.equal(a, b), name


@pytest.mark.parametrize("seed", range(6))
def test_peaks_of_the_votes_window_are_the_whole_atlas_peaks(seed):
    # vote_peaks searches only the window of the atlas that holds the smoothed votes (a refit's votes fall
    # on one plane): its peaks must be the whole atlas's, bit for bit, wherever the votes are (planes at
    # the atlas's border included), however sparse, with plateaus of equal counts.
    from torchlight.examples import scenes

    scene = Scene.from_mesh(scenes.get("office").mesh, texel=0.1)
    g = torch.Generator().manual_seed(seed)
    a = scene.atlas
    solid = torch.nonzero(~scene.planes.midair)[:, 0]
    for trial in range(4):
        votes = torch.zeros(a.size)
        for plane in solid[torch.randint(len(solid), (1 + trial % 2,), generator=g)].tolist():
            block = a.plane_view(votes, plane)
            h, w = block.shape
            r0, c0 = int(torch.randint(h, (1,), generator=g)), int(torch.randint(w, (1,), generator=g))
            r1, c1 = min(h, r0 + 1 + int(torch.randint(30, (1,), generator=g))), min(w, c0 + 1 + int(torch.randint(30, (1,), generator=g)))
            block[r0:r1, c0:c1] += torch.randint(0, 4, (r1 - r0, c1 - c0), generator=g).float()  # counts: ties
        votes *= a.mask
        mask = a.mask if trial < 2 else a.mask & (torch.rand(a.size, generator=g) < 0.9)
        for threshold in (1e-6, 2.0):
            want = find_peaks(scene, smooth_votes(votes, mask), threshold=threshold)
            _assert_same_peaks(vote_peaks(scene, votes, mask, threshold=threshold), want)
    empty = torch.zeros(a.size)
    assert len(vote_peaks(scene, empty, a.mask, threshold=0.0)) == len(find_peaks(scene, smooth_votes(empty, a.mask), threshold=0.0)) == 0


def test_peaks_of_a_midair_stack_are_searched_as_a_volume_by_both():
    # A stack's peaks come from 3D NMS over its slices: vote_peaks leaves the window to find_peaks there.
    scene = Scene.from_mesh(box_room((6, 4, 3)))
    scene.add_midair_stack(2.0, 2.6, 0.2)
    stack = scene.midair_stacks[0]
    votes = sum(blob(scene, plane, 3.0, 2.0, height=h) for plane, h in zip(stack, (40.0, 90.0, 60.0, 30.0)))
    want = find_peaks(scene, smooth_votes(votes, scene.atlas.mask), threshold=10.0)
    assert len(want) == 1
    _assert_same_peaks(vote_peaks(scene, votes, scene.atlas.mask, threshold=10.0), want)
    flat = find_peaks(scene, smooth_votes(votes, scene.atlas.mask), threshold=10.0, volume=False)
    _assert_same_peaks(vote_peaks(scene, votes, scene.atlas.mask, threshold=10.0, volume=False), flat)

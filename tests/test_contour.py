"""The contour_candidates op: its pure-torch reference, closed forms, scale invariance, opcheck."""
import math

import pytest
import torch

from torchlight import ops
from torchlight.reference import contour_candidates_reference, max_normalised_irradiance, point_irradiance_reference


def random_case(seed, votes=12, planes=5, size=24, texel=0.1, dim=False):
    """Random planes (random frames, side by side in an atlas) and random vote points in front of them."""
    g = torch.Generator().manual_seed(seed)
    frames, grids = [], []
    for p in range(planes):
        n = torch.nn.functional.normalize(torch.randn(3, generator=g), dim=0)
        a = torch.nn.functional.normalize(torch.cross(n, torch.randn(3, generator=g), dim=0), dim=0)
        b = torch.cross(n, a, dim=0)
        frames.append(torch.stack([torch.randn(3, generator=g), a, b, n]))
        grids.append([2, 2 + p * (size + 2), size, size])
    frame, grid = torch.stack(frames), torch.tensor(grids)
    mask = torch.rand(size + 4, planes * (size + 2) + 2, generator=g) > 0.1
    pos, nrm = [], []
    for k in range(votes):
        p = k % planes
        o, a, b, n = frame[p]
        pos.append(o + a * size * texel * torch.rand(1, generator=g) + b * size * texel * torch.rand(1, generator=g)
                   + n * (0.3 + 2 * torch.rand(1, generator=g)))
        nrm.append(torch.nn.functional.normalize(-n + 0.8 * torch.randn(3, generator=g), dim=0))
    pos, nrm = torch.stack(pos), torch.stack(nrm)
    irr = (0.3 + 3 * torch.rand(votes, generator=g)) if dim else (2.0 + 20 * torch.rand(votes, generator=g))
    irr[0] = 0.0  # an unlit point casts no votes
    own = torch.arange(votes) % planes  # each vote sits in front of plane k % P, and belongs to another one
    own = (own + 1 + torch.arange(votes) % 2) % planes
    return (pos, nrm, irr, own, frame, grid, mask), dict(texel=texel, power=100.0)


@pytest.mark.parametrize("seed", range(4))
def test_matches_reference(seed, device):
    args, kw = random_case(seed)
    got = ops.contour_candidates(*(a.to(device) for a in args), **kw)
    want = contour_candidates_reference(*args, **kw)
    assert len(want[0]) > 50  # the case exercises real contours
    assert torch.equal(got[0].cpu(), want[0]) and torch.equal(got[1].cpu(), want[1])
    assert 0 < got[2] <= args[0].shape[0] * (args[4].shape[0] - 1)


@pytest.mark.parametrize("seed", range(3))
def test_matches_reference_on_large_contours(seed):
    # Dim targets on big planes: contours span hundreds of texels, so the kernel's row march runs
    # (boxes over 400 corners); it must mark exactly the texels the dense reference marks.
    args, kw = random_case(seed, votes=8, planes=3, size=90, texel=0.05, dim=True)
    got = ops.contour_candidates(*args, **kw)
    want = contour_candidates_reference(*args, **kw)
    assert len(want[0]) > 500
    assert torch.equal(got[0], want[0]) and torch.equal(got[1], want[1])


def test_allowed_planes_and_own_plane():
    args, kw = random_case(1)
    allowed = torch.zeros(args[4].shape[0], dtype=torch.bool)
    allowed[2] = True
    vote, texel, _ = ops.contour_candidates(*args, **kw, plane_allowed=allowed)
    want = contour_candidates_reference(*args, **kw, plane_allowed=allowed)
    assert torch.equal(vote, want[0]) and torch.equal(texel, want[1])
    grid, W = args[5], args[6].shape[1]
    col = texel % W
    assert ((col >= grid[2, 1]) & (col < grid[2, 1] + grid[2, 3])).all()  # only plane 2's texels
    assert not (args[3][vote] == 2).any()  # never a vote's own plane


def test_opcheck():
    args, kw = random_case(0, votes=4, planes=2, size=10)
    pos, nrm, irr, own, frame, grid, mask = args
    allowed = torch.ones(frame.shape[0], dtype=torch.bool)
    torch.library.opcheck(torch.ops.torchlight.contour_candidates.default,
                          (pos, nrm, irr, own, frame, grid, allowed, mask, kw["texel"], kw["power"], "exact"),
                          test_utils=("test_schema", "test_faketensor"))


def single_plane(size=200, texel=0.05):
    frame = torch.tensor([[[-5.0, -5.0, 0.0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]])  # plane z = 0 facing up
    grid = torch.tensor([[0, 0, size, size]])
    return frame, grid, torch.ones(size, size, dtype=torch.bool)


def marked_centres(pos, nrm, irr, frame, grid, mask, texel, power=100.0):
    own = torch.full((pos.shape[0],), -1, dtype=torch.int64)  # the vote belongs to no plane here
    _, flat, _ = ops.contour_candidates(pos, nrm, irr, own, frame, grid, mask, texel=texel, power=power)
    W = mask.shape[1]
    row, col = flat // W, flat % W
    return torch.stack([frame[0, 0, 0] + (col + 0.5) * texel, frame[0, 0, 1] + (row + 0.5) * texel], 1), flat


def test_facing_contour_is_the_closed_form_circle():
    # Receiver facing the plane (alpha = 0): e = 1 / (1 + rho²)², so the iso-line is the circle
    # rho = h·sqrt(e_s^(-1/2) - 1) around the foot point.
    frame, grid, mask = single_plane()
    h, power, e_s = 2.0, 100.0, 0.3
    irr = torch.tensor([e_s * power / (math.pi * h * h)])
    pos, nrm = torch.tensor([[0.3, -0.2, h]]), torch.tensor([[0.0, 0.0, -1.0]])
    centres, _ = marked_centres(pos, nrm, irr, frame, grid, mask, texel=0.05)
    radius = h * math.sqrt(e_s**-0.5 - 1)
    dist = (centres - pos[0, :2]).norm(dim=1)
    assert (dist - radius).abs().max() <= 0.05 * math.sqrt(2) / 2 + 1e-6  # each texel touches the circle
    assert len(centres) >= 0.9 * 2 * math.pi * radius / 0.05  # and the whole circle is drawn


def test_scale_invariance():
    # Height x k and E_s / k² give the same contour scaled by k (docs/how-it-works.md, "Scale invariance"): same texels at texel x k.
    frame, grid, mask = single_plane(size=160)
    pos, nrm, irr = torch.tensor([[0.11, 0.07, 1.3]]), torch.nn.functional.normalize(torch.tensor([[0.5, 0.2, -1.0]]), dim=1), torch.tensor([6.0])
    _, a = marked_centres(pos, nrm, irr, frame, grid, mask, texel=0.05)
    k = 2.0
    frame2 = frame.clone()
    frame2[0, 0] *= k
    _, b = marked_centres(pos * k, nrm, irr / k**2, frame2, grid, mask, texel=0.05 * k)
    assert len(a) > 100
    assert torch.equal(a, b)


@pytest.mark.parametrize("alpha_deg", [0, 20, 45, 70, 89])
def test_closed_form_maximum(alpha_deg):
    alpha = math.radians(alpha_deg)
    # Brute force over the (u, v) plane in units of h.
    u, v = torch.meshgrid(torch.linspace(-3, 3, 1201, dtype=torch.float64), torch.linspace(-3, 3, 1201, dtype=torch.float64), indexing="ij")
    e = torch.clamp(v * math.sin(alpha) + math.cos(alpha), min=0) / (1 + u**2 + v**2) ** 2
    closed = max_normalised_irradiance(torch.tensor(math.cos(alpha), dtype=torch.float64), torch.tensor(math.sin(alpha), dtype=torch.float64))
    assert float(closed) == pytest.approx(float(e.max()), rel=1e-4)
    # The same maximum from eq. 2 directly (float64 reference), and the op's empty-contour rule.
    h, power = 1.5, 100.0
    s = torch.tensor([0.0, 0.0, h], dtype=torch.float64)
    n_s = torch.tensor([0.0, math.sin(alpha), -math.cos(alpha)], dtype=torch.float64)
    c = torch.stack([u * h, v * h, torch.zeros_like(u)], -1)
    E = power * point_irradiance_reference(s, n_s, c, torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64))
    E_max = float(closed) * power / (math.pi * h * h)
    assert float(E.max()) == pytest.approx(E_max, rel=1e-4)
    frame, grid, mask = single_plane(size=200, texel=0.05)
    frame[0, 0] = torch.tensor([-5.0, -5.0, 0.0])
    for factor, expect_votes in ((0.98, True), (1.02, False)):
        _, flat = marked_centres(s[None].float(), n_s[None].float(), torch.tensor([factor * E_max]), frame, grid, mask, 0.05)
        assert (len(flat) > 0) == expect_votes


@pytest.mark.parametrize("seed", range(3))
def test_culling_keeps_every_pair_with_a_contour_and_drops_others(seed):
    # Against the reference (no culling, every corner of every plane): the pairs left after culling hold
    # every (vote, plane) pair the reference finds texels for, and are fewer than all lit pairs (random
    # planes face every way: many are behind a vote or it behind them). "cull" mode counts the same.
    args, kw = random_case(seed)
    pos, nrm, irr, own, frame, grid, mask = args
    vote, texel, pairs = ops.contour_candidates(*args, **kw)
    ref_vote, ref_texel = contour_candidates_reference(*args, **kw)
    plane_of_texel = torch.full(mask.shape, -1, dtype=torch.int64)
    for p, (r, c, h, w) in enumerate(grid.tolist()):
        plane_of_texel[r:r + h, c:c + w] = p
    with_contour = {(int(v), int(plane_of_texel.reshape(-1)[t])) for v, t in zip(ref_vote, ref_texel)}
    lit_pairs = int((irr > 0).sum()) * (len(frame) - 1)
    assert len(with_contour) <= pairs < lit_pairs, (len(with_contour), pairs, lit_pairs)
    culled_vote, culled_texel, culled = ops.contour_candidates(*args, **kw, contour="cull")
    assert culled == pairs and len(culled_vote) == 0 and len(culled_texel) == 0


def test_bad_contour_mode():
    args, kw = random_case(0, votes=2, planes=1, size=4)
    with pytest.raises(ValueError, match="contour must be one of"):
        ops.contour_candidates(*args, **kw, contour="spline")


needs_cuda = pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA GPU")


@needs_cuda
@pytest.mark.parametrize("seed", range(3))
def test_cuda_exact_equals_cpu_on_large_contours(seed):
    # The GPU scans every box texel; the CPU marches rows on big boxes: the same texels, in the same order.
    args, kw = random_case(seed, votes=8, planes=3, size=90, texel=0.05, dim=True)
    cpu = ops.contour_candidates(*args, **kw)
    gpu = ops.contour_candidates(*(a.cuda() for a in args), **kw)
    assert torch.equal(cpu[0], gpu[0].cpu()) and torch.equal(cpu[1], gpu[1].cpu()) and cpu[2] == gpu[2]
    assert gpu[0].device.type == "cuda"


@needs_cuda
def test_cuda_cull_counts_and_opcheck():
    args, kw = random_case(2)
    cuda_args = [a.cuda() for a in args]
    assert ops.contour_candidates(*cuda_args, **kw, contour="cull")[2] == ops.contour_candidates(*args, **kw)[2]
    pos, nrm, irr, own, frame, grid, mask = cuda_args
    allowed = torch.ones(frame.shape[0], dtype=torch.bool, device="cuda")
    for mode in ("exact", "ellipse"):
        torch.library.opcheck(torch.ops.torchlight.contour_candidates.default,
                              (pos, nrm, irr, own, frame, grid, allowed, mask, kw["texel"], kw["power"], mode),
                              test_utils=("test_schema", "test_faketensor"))

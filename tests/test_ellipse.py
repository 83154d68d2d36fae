"""The paper's deformed ellipse (eqs. 3, 4, 8) and its vote table: fit quality against the true
contour, the C++ kernel against the pure-torch reference, the table against direct fits, the
ellipse modes of the vote op."""
import math

import pytest
import torch

from tests.test_contour import marked_centres, random_case, single_plane
from torchlight import contour, ops
from torchlight.reference import ellipse_candidates_reference


def grid(alphas_deg, ratios):
    a, r = torch.meshgrid(torch.deg2rad(torch.tensor(alphas_deg, dtype=torch.float64)),
                          torch.tensor(ratios, dtype=torch.float64), indexing="ij")
    return a.reshape(-1), r.reshape(-1)


# The acceptance domain: alpha in [0, 90] degrees, e / e_max in [5 %, 95 %].
ALPHAS = [0.0, 7.5, 15, 22.5, 30, 37.5, 45, 52.5, 60, 67.5, 75, 82.5, 90]
RATIOS = [0.05, 0.15, 0.25, 0.35, 0.45, 0.55, 0.65, 0.75, 0.85, 0.95]


def test_kernel_fit_matches_torch_reference():
    alpha, ratio = grid([0, 20, 45, 70, 90, 120, 149], [0.001, 0.05, 0.3, 0.7, 0.99])
    kernel = contour.deformed_ellipses(alpha, ratio, "fit")
    reference = contour.fit_contour_ellipses(alpha, ratio)
    scale = kernel[:, :2].abs().max(1, keepdim=True).values
    assert ((kernel - reference).abs() / scale).max() < 1e-6


def test_line_search_samples_lie_on_the_contour():
    alpha, ratio = grid([0, 45, 90, 135], [0.05, 0.5, 0.95])
    x, y = contour.contour_samples(alpha, ratio)
    e = contour.normalised_irradiance(x, y, alpha[:, None])
    target = (ratio * contour.brightest(alpha))[:, None]
    assert ((e - target).abs() / target).max() < 1e-9


def test_facing_fit_is_the_closed_form_circle():
    # alpha = 0: e = 1 / (1 + rho²)², so the contour is the circle rho = sqrt(ratio^(-1/2) - 1), d = 0.
    ratio = torch.tensor([0.05, 0.5, 0.95], dtype=torch.float64)
    p = contour.deformed_ellipses(torch.zeros(3, dtype=torch.float64), ratio, "fit")
    radius = torch.sqrt(ratio ** -0.5 - 1)
    assert torch.allclose(p[:, 0], radius, rtol=1e-9) and torch.allclose(p[:, 1], radius, rtol=1e-9)
    assert p[:, 2].abs().max() < 1e-9 and p[:, 3].abs().max() < 1e-9


def test_fit_quality_against_the_true_contour():
    # Mean distance of the fitted curve to the true contour (traced by 720 line searches), in % of 2a.
    alpha, ratio = grid(ALPHAS, RATIOS)
    error = 100 * contour.fit_error(alpha, ratio, contour.deformed_ellipses(alpha, ratio, "fit"))
    table = error.reshape(len(ALPHAS), len(RATIOS))
    print("\nfit error, mean distance to the true contour in % of 2a (rows alpha in degrees, columns e/e_max):")
    print("alpha " + "".join(f"{r:>7.2f}" for r in RATIOS))
    for a, row in zip(ALPHAS, table):
        print(f"{a:>5.1f} " + "".join(f"{v:>7.3f}" for v in row))
    worst = int(error.argmax())
    print(f"mean over the domain {error.mean():.3f} %, worst {error.max():.3f} % at alpha "
          f"{math.degrees(alpha[worst]):.1f}, e/e_max {ratio[worst]:.2f}")
    a, r = alpha[worst:worst + 1], ratio[worst:worst + 1]
    dense = 100 * contour.fit_error(a, r, contour.fit_ellipses(*contour.contour_samples(a, r, 256)))
    print(f"the worst cell fitted to 256 samples instead of 20: {float(dense):.3f} %")
    assert error.mean() < 0.2
    assert error.max() < 0.5  # the model's limit: dim targets at grazing angles
    assert table[0].max() < 1e-3  # alpha = 0 is a circle, which eq. 3 represents exactly


def test_vote_table_matches_direct_fits():
    # Seeded random (alpha, ratio) off the table's grid nodes, over the whole table range.
    g = torch.Generator().manual_seed(7)
    n = 400
    alpha = torch.rand(n, generator=g, dtype=torch.float64) * math.radians(150)
    ratio = 10 ** (-4 + 4 * torch.rand(n, generator=g, dtype=torch.float64)).clamp(max=0.999)
    ratio = torch.cat([ratio, torch.rand(n, generator=g, dtype=torch.float64) * 0.9 + 0.05])
    alpha = torch.cat([alpha, torch.rand(n, generator=g, dtype=torch.float64) * math.radians(90)])
    fitted = contour.deformed_ellipses(alpha, ratio, "fit")
    looked_up = contour.deformed_ellipses(alpha, ratio, "table")
    ex, ey = contour.ellipse_points(looked_up, 256)
    fx, fy = contour.ellipse_points(fitted, 256)
    gap = 100 * contour.curve_distance(ex, ey, fx, fy) / (2 * fitted[:, 0])
    domain = (alpha <= math.radians(90)) & (ratio >= 0.05) & (ratio <= 0.95)
    print(f"\nvote table vs direct fit, mean curve distance in % of 2a: acceptance domain max {gap[domain].max():.4f} "
          f"(mean {gap[domain].mean():.4f}), whole table max {gap.max():.4f}")
    assert gap[domain].max() < 0.1
    assert gap.max() < 0.2
    # Outside the table the kernel fits directly, so both methods agree exactly there.
    outside = torch.tensor([math.radians(170), 0.3], dtype=torch.float64), torch.tensor([0.5, 0.9999], dtype=torch.float64)
    assert torch.equal(contour.deformed_ellipses(*outside, "table"), contour.deformed_ellipses(*outside, "fit"))


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("large", [False, True])
def test_ellipse_fit_raster_matches_reference(seed, large):
    args, kw = random_case(seed, votes=8, planes=3, size=90, texel=0.05, dim=True) if large else random_case(seed)
    got = ops.contour_candidates(*args, **kw, contour="ellipse-fit")
    want = ellipse_candidates_reference(*args, **kw)
    assert len(want[0]) > (500 if large else 50)
    assert torch.equal(got[0], want[0]) and torch.equal(got[1], want[1])


def _within_one_texel(a, b, W):
    """Fraction of (vote, texel) pairs in a that have a pair of b in the same vote within one texel."""
    near = {(v, f + dr * W + dc) for v, f in b for dr in (-1, 0, 1) for dc in (-1, 0, 1)}
    return sum(x in near for x in a) / len(a)


@pytest.mark.parametrize("seed", range(3))
def test_ellipse_votes_follow_the_exact_contour(seed):
    # Dim targets on big planes at random angles: contours of a few metres on a 5 cm grid. The eq. 3
    # model's error (up to about 0.4 % of 2a) moves votes by up to one texel (docs/how-it-works.md, "The deformed ellipse").
    args, kw = random_case(seed, votes=8, planes=3, size=90, texel=0.05, dim=True)
    W = args[6].shape[1]
    exact = set(zip(*(t.tolist() for t in ops.contour_candidates(*args, **kw)[:2])))
    for mode in ("ellipse", "ellipse-fit"):
        drawn = set(zip(*(t.tolist() for t in ops.contour_candidates(*args, **kw, contour=mode)[:2])))
        same, near = len(drawn & exact) / len(drawn), _within_one_texel(drawn, exact, W)
        print(f"\nseed {seed}, {mode}: {100 * same:.1f} % of the drawn texels are exact-contour texels, "
              f"{100 * near:.2f} % within one texel of one")
        assert len(drawn & exact) >= 0.8 * len(exact)
        assert near >= 0.995 and _within_one_texel(exact, drawn, W) >= 0.995


def test_facing_ellipse_is_the_closed_form_circle():
    frame, grid_, mask = single_plane()
    h, power, e_s = 2.0, 100.0, 0.3
    irr = torch.tensor([e_s * power / (math.pi * h * h)])
    pos, nrm = torch.tensor([[0.3, -0.2, h]]), torch.tensor([[0.0, 0.0, -1.0]])
    own = torch.full((1,), -1, dtype=torch.int64)
    _, flat, _ = ops.contour_candidates(pos, nrm, irr, own, frame, grid_, mask, texel=0.05, power=power,
                                        contour="ellipse")
    centres, exact_flat = marked_centres(pos, nrm, irr, frame, grid_, mask, texel=0.05)
    W = mask.shape[1]
    drawn = torch.stack([frame[0, 0, 0] + (flat % W + 0.5) * 0.05, frame[0, 0, 1] + (flat // W + 0.5) * 0.05], 1)
    radius = h * math.sqrt(e_s**-0.5 - 1)
    dist = (drawn - pos[0, :2]).norm(dim=1)
    assert (dist - radius).abs().max() <= 0.05 * math.sqrt(2) / 2 + 1e-6  # each texel touches the circle
    assert set(flat.tolist()) <= set(exact_flat.tolist())
    assert len(flat) >= 0.9 * 2 * math.pi * radius / 0.05


def test_opcheck():
    alpha, ratio = grid([10, 60], [0.2, 0.7])
    for method in ("fit", "table"):
        torch.library.opcheck(torch.ops.torchlight.deformed_ellipses.default, (alpha, ratio, method),
                              test_utils=("test_schema", "test_faketensor"))
    args, kw = random_case(0, votes=4, planes=2, size=10)
    pos, nrm, irr, own, frame, grid_, mask = args
    allowed = torch.ones(frame.shape[0], dtype=torch.bool)
    torch.library.opcheck(torch.ops.torchlight.contour_candidates.default,
                          (pos, nrm, irr, own, frame, grid_, allowed, mask, kw["texel"], kw["power"], "ellipse"),
                          test_utils=("test_schema", "test_faketensor"))


def test_bad_input():
    with pytest.raises(ValueError, match="method must be one of"):
        contour.deformed_ellipses(torch.tensor([0.1]), torch.tensor([0.5]), "spline")
    with pytest.raises(ValueError, match="ratio must lie in"):
        contour.deformed_ellipses(torch.tensor([0.1]), torch.tensor([1.0]))
    with pytest.raises(ValueError, match="alpha must lie in"):
        contour.deformed_ellipses(torch.tensor([-0.1]), torch.tensor([0.5]))
    with pytest.raises(ValueError, match="must be \\[N\\]"):
        contour.deformed_ellipses(torch.tensor([0.1, 0.2]), torch.tensor([0.5]))
    with pytest.raises(RuntimeError, match="outside"):  # the kernel checks too
        torch.ops.torchlight.deformed_ellipses(torch.tensor([0.1], dtype=torch.float64),
                                               torch.tensor([1.5], dtype=torch.float64), "fit")


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA GPU")
def test_cuda_equals_cpu():
    alpha, ratio = grid(ALPHAS + [120, 149, 170], [1e-4, 0.05, 0.5, 0.95, 0.9999])
    for method in ("fit", "table"):
        cpu = contour.deformed_ellipses(alpha, ratio, method)
        gpu = contour.deformed_ellipses(alpha.cuda(), ratio.cuda(), method).cpu()
        assert torch.allclose(gpu, cpu, rtol=1e-6, atol=1e-9)  # FMA contraction on the GPU


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA GPU")
@pytest.mark.parametrize("mode", ["ellipse", "ellipse-fit"])
def test_cuda_ellipse_raster_equals_cpu(mode):
    # The GPU draws every step in parallel and sorts the texels; the CPU draws step by step. Device
    # sin/cos may differ from the host's in the last bit, so a texel on a boundary may flip: at most 0.1 %.
    for seed in range(3):
        args, kw = random_case(seed, votes=8, planes=3, size=90, texel=0.05, dim=True)
        cpu = ops.contour_candidates(*args, **kw, contour=mode)
        gpu = ops.contour_candidates(*(a.cuda() for a in args), **kw, contour=mode)
        a = set(zip(cpu[0].tolist(), cpu[1].tolist()))
        b = set(zip(gpu[0].cpu().tolist(), gpu[1].cpu().tolist()))
        assert len(a ^ b) <= 0.001 * len(a) and cpu[2] == gpu[2]
        if a == b:  # and in the CPU's order: by vote, plane, row, column
            assert torch.equal(cpu[0], gpu[0].cpu()) and torch.equal(cpu[1], gpu[1].cpu())

"""torchlight::texel_coverage against its pure-torch reference and closed forms."""
import pytest
import torch

import torchlight.ops as ops
from torchlight.reference import texel_coverage_reference


def random_case(seed, planes=3, tris=4, size=6):
    """Planes laid side by side in an atlas, each with random triangles inside its block."""
    g = torch.Generator().manual_seed(seed)
    height, width = size, planes * (size + 2)
    texel_plane = torch.full((height, width), -1, dtype=torch.int64)
    tri_xy, offsets = [], [0]
    for p in range(planes):
        c0 = p * (size + 2) + 1
        texel_plane[:, c0:c0 + size] = p
        corners = torch.rand(tris, 3, 2, generator=g) * torch.tensor([size, size]) + torch.tensor([c0, 0.0])
        tri_xy.append(corners)
        offsets.append(offsets[-1] + tris)
    return torch.cat(tri_xy), torch.tensor(offsets), texel_plane


@pytest.mark.parametrize("seed", range(5))
def test_matches_reference(seed, device):
    tri_xy, offsets, owner = random_case(seed)
    got = ops.texel_coverage(tri_xy.to(device), offsets.to(device), owner.to(device)).cpu()
    want = texel_coverage_reference(tri_xy, offsets, owner).float()
    assert torch.allclose(got, want, atol=2e-6), (got - want).abs().max()


def test_disjoint_triangles_conserve_area():
    # A tessellated rectangle: its triangles tile it, so coverage sums to the rectangle's area.
    xs, ys = torch.linspace(0.3, 4.7, 7), torch.linspace(0.2, 3.9, 5)
    tris = []
    for i in range(6):
        for j in range(4):
            a, b = torch.tensor([xs[i], ys[j]]), torch.tensor([xs[i + 1], ys[j]])
            c, d = torch.tensor([xs[i + 1], ys[j + 1]]), torch.tensor([xs[i], ys[j + 1]])
            tris += [torch.stack([a, b, c]), torch.stack([a, c, d])]
    tri_xy = torch.stack(tris)
    owner = torch.zeros(5, 6, dtype=torch.int64)
    cov = ops.texel_coverage(tri_xy, torch.tensor([0, len(tris)]), owner)
    assert cov.sum().item() == pytest.approx((4.7 - 0.3) * (3.9 - 0.2), rel=1e-5)
    assert cov.max().item() <= 1.0
    # Texels entirely inside the rectangle are fully covered (closed form: 1), the corner texel 0.7·0.8.
    assert torch.allclose(cov[1:3, 1:4], torch.ones(2, 3), atol=1e-5)
    assert cov[0, 0].item() == pytest.approx(0.7 * 0.8, abs=1e-5)


def test_only_owned_texels_are_written():
    tri_xy = torch.tensor([[[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]]])
    owner = torch.full((4, 4), -1, dtype=torch.int64)
    owner[:, :2] = 0
    cov = ops.texel_coverage(tri_xy, torch.tensor([0, 1]), owner)
    assert (cov[:, 2:] == 0).all() and cov[0, 0] == 1.0


def test_opcheck():
    tri_xy, offsets, owner = random_case(0)
    torch.library.opcheck(torch.ops.torchlight.texel_coverage.default, (tri_xy, offsets, owner))


def test_bad_shapes_raise():
    with pytest.raises(ValueError, match=r"\[T, 3, 2\]"):
        ops.texel_coverage(torch.zeros(2, 3), torch.tensor([0, 2]), torch.zeros(2, 2, dtype=torch.int64))
    with pytest.raises(RuntimeError, match="offsets must start at 0"):
        ops.texel_coverage(torch.zeros(2, 3, 2), torch.tensor([0, 1]), torch.zeros(2, 2, dtype=torch.int64))


@pytest.mark.parametrize("device", ["cpu", pytest.param("cuda", marks=pytest.mark.skipif(
    not torch.cuda.is_available(), reason="needs a CUDA GPU"))])
def test_bad_values_are_refused_on_every_device(device):
    # One checked path: values a kernel would index with out of bounds are refused on the CPU and on CUDA.
    tri_xy, offsets, owner = random_case(3, planes=3, tris=4, size=8)
    cases = {
        "non-decreasing": (tri_xy, torch.tensor([0, 8, 4, len(tri_xy)]), owner),
        "non-finite": (torch.where(torch.arange(tri_xy.numel()).reshape(tri_xy.shape) == 5,
                                   torch.tensor(float("nan")), tri_xy), offsets, owner),
        "names a plane": (tri_xy, offsets, torch.where(owner == 0, torch.tensor(7), owner)),
    }
    for message, args in cases.items():
        with pytest.raises(RuntimeError, match=message):
            ops.texel_coverage(*(a.to(device) for a in args))


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA GPU")
def test_cuda_equals_cpu():
    tri_xy, offsets, owner = random_case(7, planes=8, tris=20, size=16)
    cpu = ops.texel_coverage(tri_xy, offsets, owner)
    gpu = ops.texel_coverage(tri_xy.cuda(), offsets.cuda(), owner.cuda()).cpu()
    assert torch.allclose(cpu, gpu, atol=1e-6)


def test_op_library_loads_without_the_scene_stack():
    # A GPU machine may have torch but not open3d (scripts/gpu_check.sh): torchlight imports, the ops
    # load and run, and building a scene (its first ray) says what is missing, every time it is tried.
    import subprocess
    import sys

    code = ("import sys; sys.modules['open3d'] = None\n"
            "import torch, torchlight\n"
            "from torchlight import contour, ops\n"
            "print(contour.deformed_ellipses(torch.tensor([0.5]), torch.tensor([0.5])).shape)\n"
            "from torchlight.examples import scenes\n"
            "for _ in range(2):\n"
            "    try:\n        torchlight.Scene.from_mesh(scenes.get('room').mesh)\n"
            "    except ImportError as e:\n        print('ImportError:', e)\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "torch.Size([1, 4])" in result.stdout
    said = [line for line in result.stdout.splitlines() if line.startswith("ImportError:")]
    assert len(said) == 2 and all("torchlight's scenes need open3d" in line and "open3d is not installed" in line
                                  for line in said), result.stdout

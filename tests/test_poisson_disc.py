"""torchlight::poisson_disc (dart throwing) against its pure-torch reference, the neighbour search it
replaced (open3d's), closed-form boundary cases and the disc property."""
import math

import numpy as np
import open3d as o3d
import pytest
import torch

import torchlight.ops as ops
from torchlight.reference import poisson_disc_reference


def random_case(seed, count=3000, planes=4):
    """Candidates on a few planes (tilted ones too, and some exact duplicates), a dart order and a radius."""
    g = torch.Generator().manual_seed(seed)
    plane = torch.randint(0, planes, (count,), generator=g)
    uv = torch.rand(count, 2, generator=g, dtype=torch.float64) * 4 - 2
    tilt = torch.rand(planes, generator=g, dtype=torch.float64) * math.pi
    u = torch.stack([torch.cos(tilt), torch.zeros(planes, dtype=torch.float64), torch.sin(tilt)], 1)
    v = torch.tensor([0.0, 1.0, 0.0], dtype=torch.float64).expand(planes, 3)
    origin = torch.rand(planes, 3, generator=g, dtype=torch.float64)  # planes overlap in space
    position = (origin[plane] + uv[:, :1] * u[plane] + uv[:, 1:] * v[plane]).float()
    position[: count // 50] = position[count // 50: 2 * (count // 50)]
    plane[: count // 50] = plane[count // 50: 2 * (count // 50)]
    return position, plane, torch.randperm(count, generator=g), 0.05 + 0.2 * float(torch.rand(1, generator=g))


@pytest.mark.parametrize("seed", range(6))
def test_matches_reference(seed):
    position, plane, order, radius = random_case(seed)
    kept = ops.poisson_disc(position, plane, order, radius)
    assert torch.equal(kept, poisson_disc_reference(position, plane, order, radius))
    assert 0 < int(kept.sum()) < len(kept)


@pytest.mark.parametrize("seed", range(3))
def test_disc_property_and_maximality(seed):
    position, plane, order, radius = random_case(seed, count=2000)
    kept = ops.poisson_disc(position, plane, order, radius)
    same = plane[:, None] == plane[None]
    d = torch.cdist(position.double(), position.double())
    close = same & (d < radius * (1 - 1e-6))
    close.fill_diagonal_(False)
    assert not (close & kept[:, None] & kept[None]).any()  # no two kept points of a plane within r
    rank = torch.empty_like(order)
    rank[order] = torch.arange(len(order))
    # Every dropped point has a kept point of its plane within r that landed before it.
    near = same & (d < radius * (1 + 1e-6)) & kept[None] & (rank[None] < rank[:, None])
    assert near[~kept].any(1).all()


def test_boundary_is_strict_in_float32():
    # Two points float32(r) apart: their float32 squared distance is float32(r)² itself, so both stay; a
    # float32 step closer, the second dart is dropped.
    radius = 0.15205262246998572
    r32 = np.float32(radius)
    for gap, both in ((r32, True), (np.nextafter(r32, np.float32(0)), False)):
        position = torch.tensor([[0.0, 0.0, 0.0], [float(gap), 0.0, 0.0]], dtype=torch.float32)
        kept = ops.poisson_disc(position, torch.zeros(2, dtype=torch.int64), torch.tensor([1, 0]), radius)
        assert kept.tolist() == ([True, True] if both else [False, True])


def test_same_answer_as_open3d_neighbour_search():
    # The previous sampler: open3d's hybrid search (planes 1 m apart in a 4th coordinate) then parallel
    # rounds. Its result is the op's, also for pairs within a float32 step of the radius.
    rng = np.random.default_rng(4)
    radius, pairs = 0.68 / math.sqrt(20), 4000
    base = rng.uniform(-5, 5, size=(pairs, 3)).astype(np.float32)
    direction = rng.normal(size=(pairs, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    other = (base + direction * (radius * (1 + rng.uniform(-3e-7, 3e-7, size=pairs)))[:, None]).astype(np.float32)
    position = torch.from_numpy(np.concatenate([base, other]))
    plane = torch.arange(pairs).repeat(2)
    keyed = np.ascontiguousarray(np.concatenate([position.numpy(), plane.numpy()[:, None].astype(np.float32)], 1))
    index = o3d.core.nns.NearestNeighborSearch(o3d.core.Tensor(keyed))
    index.hybrid_index(radius)
    found = torch.from_numpy(index.hybrid_search(o3d.core.Tensor(keyed), radius, 32)[0].numpy()).long()
    open3d_close = (found[:pairs] == (torch.arange(pairs) + pairs)[:, None]).any(1)
    assert 0 < int(open3d_close.sum()) < pairs  # both sides of the boundary occur
    # Pair k's second point lands first, so it is dropped exactly when its partner is within r.
    order = torch.cat([torch.arange(pairs), torch.arange(pairs) + pairs])
    kept = ops.poisson_disc(position, plane, order, radius)
    assert torch.equal(~kept[pairs:], open3d_close)
    assert kept[:pairs].all()


def test_bad_input_is_refused():
    position, plane = torch.zeros(3, 3), torch.zeros(3, dtype=torch.int64)
    with pytest.raises(RuntimeError, match="permutation"):
        ops.poisson_disc(position, plane, torch.tensor([0, 0, 2]), 0.1)
    with pytest.raises(RuntimeError, match="positive"):
        ops.poisson_disc(position, plane, torch.arange(3), 0.0)
    with pytest.raises(RuntimeError, match="not finite"):
        ops.poisson_disc(torch.tensor([[0.0, math.nan, 0.0]] * 3), plane, torch.arange(3), 0.1)
    with pytest.raises(ValueError, match=r"\[N, 3\]"):
        ops.poisson_disc(torch.zeros(3, 2), plane, torch.arange(3), 0.1)
    assert ops.poisson_disc(torch.zeros(0, 3), torch.zeros(0, dtype=torch.int64), torch.zeros(0, dtype=torch.int64),
                            0.1).shape == (0,)


def test_opcheck():
    position, plane, order, radius = random_case(0, count=300)
    torch.library.opcheck(torch.ops.torchlight.poisson_disc.default, (position, plane, order, radius))

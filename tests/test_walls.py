"""Pairs a solid wall hides wholly (torchlight.forward.walls) are ones every shadow ray would find
blocked: checked against the rays themselves in a building of rooms with doors and furniture, and on a
wall with a door, a crack and duplicated faces, where the shortcut must leave the pair to the rays."""
import numpy as np
import pytest
import torch

from torchlight.forward import direct
from torchlight.forward.direct import irradiance, light_sample_points, visibility
from torchlight.forward.lights import Lights
from torchlight.forward.visibility import SURFACE_OFFSET
from torchlight.forward.walls import solid_texels, walled_off
from torchlight.examples import scenes
from torchlight.scene import Scene
from torchlight.scene.builder import MeshBuilder


def shortcut(scene, points, normals, lights, samples_per_side=3):
    """``walled_off`` as visibility calls it: ``[N, L]``."""
    samples, _ = light_sample_points(lights, samples_per_side)
    lifted = samples + SURFACE_OFFSET * lights.normal[:, None]
    k = samples_per_side
    corners = lifted[:, [0, k - 1, k * k - k, k * k - 1]]
    return walled_off(scene, points + SURFACE_OFFSET * normals, corners, lifted.mean(1))


@pytest.fixture(scope="module")
def building():
    built = scenes.building(3, 2, furniture=12)
    return Scene.from_mesh(built.mesh), built.lights


@pytest.mark.parametrize("seed", range(3))
def test_walled_pairs_are_blocked_for_every_ray(building, seed):
    scene, lights = building
    _, centre, normal = scene.texel_points()
    g = torch.Generator().manual_seed(seed)
    pick = torch.randperm(len(centre), generator=g)[:20000]
    points, normals = centre[pick], normal[pick]
    walled = shortcut(scene, points, normals, lights)
    samples, _ = light_sample_points(lights, 3)
    cos_s, cos_c, _ = direct._geometry(points, normals, samples, lights.normal)
    lit = ((cos_s > 0) & (cos_c > 0)).any(-1)
    # The rays alone, with the shortcut off.
    traced = visibility(scene, points, normals, lights)
    with_rays = lit & ~traced.any(-1)  # pairs facing the light that no ray reaches
    assert not bool((walled & traced.any(-1)).any())  # never a pair some ray gets through
    # And it is worth having: most of the hidden pairs of a building of rooms are settled.
    assert int((walled & lit).sum()) > 0.6 * int(with_rays.sum())


def test_irradiance_is_the_same_with_and_without_the_shortcut(building, monkeypatch):
    scene, lights = building
    _, centre, normal = scene.texel_points()
    fast = irradiance(centre, normal, lights, scene=scene, per_light=True)
    monkeypatch.setattr(direct, "WALL_TEST_PAIRS", 1 << 62)  # every pair traced
    plain = irradiance(centre, normal, lights, scene=scene, per_light=True)
    torch.testing.assert_close(fast, plain, rtol=0, atol=0)
    assert float(plain.sum()) > 0


def wall_scene(wall_parts):
    """A 6 x 4 x 3 m room split at x = 3 by a wall of the given ``(y0, y1, z0, z1)`` pieces (0.25 m cells)."""
    b = MeshBuilder()
    b.box([0, 0, 0], [6, 4, 3], cell=0.5, inward=True)
    for y0, y1, z0, z1 in wall_parts:
        b.quad([3, y0, z0], [0, y1 - y0, 0], [0, 0, z1 - z0], cell=0.25)
    return Scene.from_mesh(b.build())


def light_at(x, y):
    return Lights(torch.tensor([[x, y, 2.99]]), torch.tensor([[0.0, 0.0, -1.0]]), torch.tensor([100.0]),
                  torch.tensor([0.2]))


def floor_receivers(x, y, count=5):
    points = torch.tensor([[x + 0.1 * k, y, 0.0] for k in range(count)])
    return points, torch.tensor([[0.0, 0.0, 1.0]]).expand(count, 3).contiguous()


def test_a_whole_wall_hides_the_light_on_its_other_side():
    scene = wall_scene([(0, 4, 0, 3)])
    points, normals = floor_receivers(1.0, 2.0)
    walled = shortcut(scene, points, normals, light_at(4.5, 2.0))
    assert bool(walled.all())
    assert not bool(visibility(scene, points, normals, light_at(4.5, 2.0)).any())
    # The same light on the receivers' side: nothing between them.
    assert not bool(shortcut(scene, points, normals, light_at(1.5, 2.0)).any())


@pytest.mark.parametrize("gap", [0.9, 1e-3])  # a door, a crack between two pieces
def test_a_door_or_a_crack_in_the_way_is_left_to_the_rays(gap):
    scene = wall_scene([(0, 2 - gap / 2, 0, 3), (2 + gap / 2, 4, 0, 3)])
    points, normals = floor_receivers(1.0, 2.0)
    light = light_at(4.5, 2.0)
    walled = shortcut(scene, points, normals, light)
    assert not bool(walled.any())
    if gap > 0.5:  # the door lets light through: the rays say so
        assert bool(visibility(scene, points, normals, light).any())
    # Away from the gap, the same wall hides the light.
    far, far_n = floor_receivers(1.0, 0.5)
    assert bool(shortcut(scene, far, far_n, light_at(4.5, 0.5)).all())


def test_duplicated_faces_make_no_texel_solid():
    # Coverage sums the faces' areas: with every face twice, a hole could hide under coverage 1.
    b = MeshBuilder()
    b.box([0, 0, 0], [6, 4, 3], cell=0.5, inward=True)
    b.quad([3, 0, 0], [0, 4, 0], [0, 0, 3], cell=0.25)
    b.quad([3, 0, 0], [0, 4, 0], [0, 0, 3], cell=0.25)
    scene = Scene.from_mesh(b.build())
    wall = int(scene.face_plane[-1])
    solid = solid_texels(scene)
    atlas = scene.atlas
    rows, cols = atlas.shape[wall].tolist()
    lo = torch.tensor([[0.0, 0.0]])
    hi = torch.tensor([[cols - 1.0, rows - 1.0]])
    assert not bool(solid.all_solid(torch.tensor([wall]), lo, hi).any())
    points, normals = floor_receivers(1.0, 2.0)
    assert not bool(shortcut(scene, points, normals, light_at(4.5, 2.0)).any())
    assert not bool(visibility(scene, points, normals, light_at(4.5, 2.0)).any())  # the rays still find it


@pytest.mark.parametrize("seed", range(3))
def test_the_wall_op_matches_its_reference(building, seed, monkeypatch):
    # The rows a wall test in the building asks (the tiles' boxes and the lights' squares on their candidate
    # planes), jittered so some fall either side of each of the op's tests, against the float64 torch reference.
    from torchlight import ops
    from torchlight.forward import walls
    from torchlight.reference import wall_blocks_reference

    scene, lights = building
    asked = []
    monkeypatch.setattr(walls, "_blocks", lambda solid, *row: asked.append(row) or ops.wall_blocks(
        *row, origin=solid.origin, axes=solid.axes, deviation=solid.deviation, holes=solid.holes, offset=solid.offset,
        shape=solid.shape, texel=solid.atlas.texel, min_cosine=walls.MIN_COSINE))
    _, centre, normal = scene.texel_points()
    shortcut(scene, centre, normal, lights)
    plane, lo, hi, square = (torch.cat(t) for t in zip(*asked))
    g = torch.Generator().manual_seed(seed)
    jitter = lambda t, s: t + s * torch.randn(t.shape, generator=g, dtype=t.dtype)  # noqa: E731
    lo, square = jitter(lo, 0.2), jitter(square, 0.3)
    hi = torch.maximum(lo, jitter(hi, 0.2))
    solid = solid_texels(scene)
    options = dict(origin=solid.origin, axes=solid.axes, deviation=solid.deviation, holes=solid.holes,
                   offset=solid.offset, shape=solid.shape, texel=solid.atlas.texel, min_cosine=walls.MIN_COSINE)
    got = ops.wall_blocks(plane, lo, hi, square, **options)
    assert torch.equal(got, wall_blocks_reference(plane, lo, hi, square, **options))
    assert 0.05 * len(got) < int(got.sum()) < 0.95 * len(got)

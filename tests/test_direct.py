"""Forward direct illumination against closed forms."""
import math

import numpy as np
import pytest
import torch
import trimesh

from tests.conftest import box_room, quad
from torchlight.forward.direct import irradiance, texel_irradiance, vertex_irradiance, visibility
from torchlight.forward.lights import Lights
from torchlight.scene import Scene


def test_point_light_inverse_square_and_both_cosines():
    g = np.random.default_rng(0)
    c = g.uniform(-1, 1, (20, 3)) + [0, 0, 3]
    n_c = g.normal(size=(20, 3))
    n_c /= np.linalg.norm(n_c, axis=1, keepdims=True)
    s = g.uniform(-2, 2, (50, 3))
    n_s = g.normal(size=(50, 3))
    n_s /= np.linalg.norm(n_s, axis=1, keepdims=True)
    power = g.uniform(10, 200, 20)
    lights = Lights.create(c, n_c, power, 0.0, dtype=torch.float64)
    got = irradiance(torch.tensor(s), torch.tensor(n_s), lights, samples_per_side=1, per_light=True).numpy()
    # Reference from angles: Φ/π · cosθ_c · cosθ_s / r², zero when either side faces away.
    for i in range(50):
        for k in range(20):
            r = c[k] - s[i]
            dist = np.linalg.norm(r)
            theta_s = math.acos(np.clip(np.dot(n_s[i], r) / dist, -1, 1))
            theta_c = math.acos(np.clip(np.dot(n_c[k], -r) / dist, -1, 1))
            want = power[k] / math.pi * max(0, math.cos(theta_c)) * max(0, math.cos(theta_s)) / dist**2
            assert got[i, k] == pytest.approx(want, rel=1e-9, abs=1e-12)


def test_design_example_100w_at_3m():
    lights = Lights.create([[0, 0, 3]], [0, 0, -1], 100.0, 0.2)
    e = irradiance(torch.tensor([[0.0, 0, 0]]), torch.tensor([[0.0, 0, 1]]), lights, samples_per_side=1)
    assert e.item() == pytest.approx(3.54, abs=0.005)


def test_square_light_centre():
    # 1 x 1 m square of radiance L at 1 m: E = 0.752275 L on its axis (closed form); power = π·L·A.
    lights = Lights.create([[0, 0, 1]], [0, 0, -1], math.pi * 1.0, 1.0, dtype=torch.float64)
    e = irradiance(torch.tensor([[0.0, 0, 0]]).double(), torch.tensor([[0.0, 0, 1]]).double(), lights,
                   samples_per_side=4)
    print(f"\nsquare light's centre, 4 x 4 nodes: {e.item():.6f} against 0.752275 "
          f"({100 * abs(e.item() / 0.752275 - 1):.3f} % off)")
    assert e.item() == pytest.approx(0.752275, rel=5e-3)
    # The closed form itself: E/L = 4·(x/√(1+x²))·atan(x/√(1+x²)) with x = a / 2h, for a square.
    x = 0.5
    assert 4 * x / math.sqrt(1 + x * x) * math.atan(x / math.sqrt(1 + x * x)) == pytest.approx(0.752275, rel=1e-6)


@pytest.mark.parametrize("radius, height", [(1.0, 1.0), (0.5, 2.0), (2.0, 0.7)])
def test_coaxial_disk_form_factor(radius, height):
    # The disk as many small point emitters (midpoint rule in polar coordinates), radiance L = 1.
    nr, nt = 200, 256
    r = (np.arange(nr) + 0.5) * radius / nr
    t = (np.arange(nt) + 0.5) * 2 * math.pi / nt
    rr, tt = np.meshgrid(r, t, indexing="ij")
    area = (rr * (radius / nr) * (2 * math.pi / nt)).reshape(-1)
    pos = np.stack([rr * np.cos(tt), rr * np.sin(tt), np.full_like(rr, height)], -1).reshape(-1, 3)
    lights = Lights.create(pos, [0, 0, -1], math.pi * area, 0.0, dtype=torch.float64)
    e = irradiance(torch.tensor([[0.0, 0, 0]]).double(), torch.tensor([[0.0, 0, 1]]).double(), lights,
                   samples_per_side=1)
    form_factor = e.item() / math.pi  # E = π·L·F
    assert form_factor == pytest.approx(radius**2 / (radius**2 + height**2), rel=5e-3)


def _segment_hits_box(p, q, lo, hi):
    """Slab test: does the segment p -> q pass through the axis-aligned box [lo, hi]?"""
    d = q - p
    t0, t1 = 0.0, 1.0
    for a in range(3):
        if abs(d[a]) < 1e-15:
            if not lo[a] <= p[a] <= hi[a]:
                return False
            continue
        ta, tb = sorted(((lo[a] - p[a]) / d[a], (hi[a] - p[a]) / d[a]))
        t0, t1 = max(t0, ta), min(t1, tb)
        if t0 > t1:
            return False
    return True


def test_occluder_shadow_where_geometry_says():
    lo, hi = np.array([1.5, 1.5, 1.0]), np.array([2.5, 2.2, 1.4])
    occluder = trimesh.creation.box(hi - lo)
    occluder.apply_translation((lo + hi) / 2)
    floor = quad([0, 0, 0], [4, 0, 0], [0, 4, 0], cells=4)
    scene = Scene.from_mesh(trimesh.util.concatenate([floor, occluder]))
    light_pos = np.array([2.2, 1.9, 2.8])
    lights = Lights.create([light_pos], [0, 0, -1], 100.0, 0.0)
    g = np.random.default_rng(1)
    pts = np.concatenate([g.uniform(0.05, 3.95, (3000, 2)), np.zeros((3000, 1))], 1)
    e = irradiance(torch.tensor(pts).float(), torch.tensor([[0.0, 0, 1]]).expand(3000, 3), lights, scene=scene,
                   samples_per_side=1).numpy()
    unshadowed = irradiance(torch.tensor(pts).float(), torch.tensor([[0.0, 0, 1]]).expand(3000, 3), lights,
                            samples_per_side=1).numpy()
    blocked = np.array([_segment_hits_box(p, light_pos, lo, hi) for p in pts])
    # Points whose ray grazes the box edge within a millimetre are left out: the offset decides those.
    margin = np.array([_segment_hits_box(p, light_pos, lo - 2e-3, hi + 2e-3) != _segment_hits_box(p, light_pos, lo + 2e-3, hi - 2e-3)
                       for p in pts])
    assert blocked.sum() > 100 and (~blocked).sum() > 100
    assert (e[blocked & ~margin] == 0).all()
    np.testing.assert_allclose(e[~blocked & ~margin], unshadowed[~blocked & ~margin], rtol=1e-6)


def test_gradients_match_finite_differences():
    pts = torch.tensor([[0.3, 0.2, 0.0], [1.0, -0.5, 0.0], [0.0, 1.0, 1.0]], dtype=torch.float64)
    nrm = torch.tensor([[0.0, 0, 1], [0, 0, 1], [0, -0.6, 0.8]], dtype=torch.float64)
    pos = torch.tensor([[0.1, 0.4, 2.5], [1.2, 0.3, 2.0]], dtype=torch.float64, requires_grad=True)
    power = torch.tensor([80.0, 120.0], dtype=torch.float64, requires_grad=True)
    normal = torch.tensor([[0.0, 0, -1], [0.3, 0, -1]], dtype=torch.float64)
    normal = normal / normal.norm(dim=1, keepdim=True)
    size = torch.full((2,), 0.3, dtype=torch.float64)
    visible = torch.ones(3, 2, 9, dtype=torch.bool)
    visible[0, 1, :4] = False  # held fixed, partly shadowed

    def f(p, w):
        return irradiance(pts, nrm, Lights(p, normal, w, size), visible=visible, samples_per_side=3).sum()

    assert torch.autograd.gradcheck(f, (pos, power))


def test_vertex_irradiance_matches_points():
    floor = quad([0, 0, 0], [4, 0, 0], [0, 4, 0], cells=4)
    wall = quad([0, 0, 0], [0, 4, 0], [0, 0, 3])  # shares the floor's edge x = 0 (separate vertices)
    scene = Scene.from_mesh(trimesh.util.concatenate([floor, wall]))
    lights = Lights.create([[1.3, 2.1, 2.5]], [0, 0, -1], 100.0, 0.2)
    ev = vertex_irradiance(scene, lights).numpy()
    v = torch.tensor(scene.mesh.vertices).float()
    on_floor = torch.arange(len(floor.vertices))
    want = irradiance(v[on_floor], torch.tensor([[0.0, 0, 1]]).expand(len(on_floor), 3), lights).numpy()
    np.testing.assert_allclose(ev[on_floor.numpy()], want, rtol=3e-3)  # evaluated 1 mm inside a face
    on_wall = torch.arange(len(floor.vertices), len(v))
    want = irradiance(v[on_wall], torch.tensor([[1.0, 0, 0]]).expand(len(on_wall), 3), lights).numpy()
    np.testing.assert_allclose(ev[on_wall.numpy()], want, rtol=3e-3, atol=1e-4)


def test_vertex_shared_by_two_planes_gets_their_area_weighted_mean():
    # Floor and wall share the vertices of the edge x = 0: each such vertex averages both planes.
    b = trimesh.Trimesh(vertices=[[0, 0, 0], [0, 2, 0], [2, 0, 0], [0, 0, 2]], faces=[[0, 2, 1], [0, 1, 3]],
                        process=False)
    scene = Scene.from_mesh(b)
    lights = Lights.create([[0.7, 0.8, 1.5]], [-0.6, 0, -0.8], 100.0, 0.0)
    ev = vertex_irradiance(scene, lights, samples_per_side=1).numpy()
    p = torch.tensor([[0.0, 0, 0], [0, 2, 0]])
    e_floor = irradiance(p, torch.tensor([[0.0, 0, 1]]).expand(2, 3), lights, samples_per_side=1).numpy()
    e_wall = irradiance(p, torch.tensor([[1.0, 0, 0]]).expand(2, 3), lights, samples_per_side=1).numpy()
    np.testing.assert_allclose(ev[[0, 1]], 0.5 * (e_floor + e_wall), rtol=3e-3)  # both faces have area 2


def test_texel_irradiance_is_zero_off_mask_and_positive_under_light():
    scene = Scene.from_mesh(box_room())
    lights = Lights.create([[3.0, 2.0, 3.0]], [0, 0, -1], 100.0, 0.2)
    e = texel_irradiance(scene, lights)
    assert (e[~scene.atlas.mask] == 0).all()
    floor = int(torch.nonzero(scene.planes.normal[:, 2] > 0.9)[0])
    block = scene.atlas.plane_view(e, floor)
    # The brightest floor texels are the four around the point under the light: Φ/(π h²) there.
    assert block.max().item() == pytest.approx(100 / (math.pi * 9), rel=0.01)


def test_visibility_per_node_is_the_segments_geometry():
    # A light square 2 m over a floor point, half hidden by a plate at 1 m covering x < 1: a node is
    # hidden exactly when the segment from the point to it crosses z = 1 at x < 1, i.e. when the node's
    # own x is below 1 (the crossing is halfway). Counted per node, from the nodes' own coordinates.
    from torchlight.forward.direct import light_sample_points

    floor = quad([-2, -2, 0], [6, 0, 0], [0, 6, 0])
    plate = quad([-1, -1, 1.0], [0, 3, 0], [2, 0, 0])  # facing down; x from -1 to 1, y from -1 to 2
    scene = Scene.from_mesh(trimesh.util.concatenate([floor, plate]))
    lights = Lights.create([[1.0, 0.5, 2.0]], [0, 0, -1], 100.0, 0.4)
    point = torch.tensor([[1.0, 0.5, 0.0]])
    vis = visibility(scene, point, torch.tensor([[0.0, 0, 1]]), lights, samples_per_side=4)  # [1, 1, 16]
    nodes, _ = light_sample_points(lights, 4)
    crossing = 0.5 * (point[0, 0] + nodes[0, :, 0])  # x where each segment meets z = 1
    assert torch.equal(vis[0, 0], crossing >= 1.0) and 0 < int(vis.sum()) < 16


def test_visibility_mask_shape_and_open_sky():
    scene = Scene.from_mesh(quad([0, 0, 0], [2, 0, 0], [0, 2, 0]))
    lights = Lights.create([[1.0, 1.0, 2.0], [1.0, 1.0, -2.0]], [[0, 0, -1], [0, 0, 1]], 50.0, 0.1)
    pts = torch.tensor([[0.5, 0.5, 0.0]])
    vis = visibility(scene, pts, torch.tensor([[0.0, 0, 1]]), lights, samples_per_side=2)
    assert vis.shape == (1, 2, 4)
    assert vis[0, 0].all() and not vis[0, 1].any()  # the second light is behind the receiver


def _office_receivers(scene, g, on_surfaces: int, in_air: int):
    """Receivers ``[N, 3]`` and unit normals: random covered texel centres of ``scene`` and points in the
    office's air facing anywhere."""
    _, centre, normal = scene.texel_points()
    pick = torch.randperm(len(centre), generator=g)[:on_surfaces]
    free = torch.rand(in_air, 3, generator=g) * torch.tensor([8.0, 6.0, 3.0])
    facing = torch.nn.functional.normalize(torch.randn(in_air, 3, generator=g), dim=1)
    return torch.cat([centre[pick], free]), torch.cat([normal[pick], facing])


def _tilted_lights(g, count: int, power: float | None = None) -> Lights:
    """``count`` lights under the office's ceiling, tilted, of random sizes and (``power`` None) powers."""
    tilt = torch.nn.functional.normalize(torch.randn(count, 3, generator=g) * 0.3 + torch.tensor([0.0, 0, -1]), dim=1)
    position = torch.rand(count, 3, generator=g) * torch.tensor([8.0, 6.0, 0.5]) + torch.tensor([0.0, 0, 2.45])
    watts = 50 + 100 * torch.rand(count, generator=g) if power is None else torch.full((count,), power)
    return Lights(position, tilt, watts, 0.05 + 0.5 * torch.rand(count, generator=g))


@pytest.mark.parametrize("seed", range(3))
def test_shadow_rays_in_the_op_library_give_the_torch_models_light(seed, monkeypatch):
    # The shadowed model runs its (pair, node) geometry and rays in one op (torchlight::shadow_rays) where
    # no gradient is asked of the geometry; the torch expressions it replaces are the reference: the same
    # visibility node for node, the same irradiance (float32 in the same order: to the last bit here;
    # asserted within float32's rounding), penumbrae included, on a furnished room with lights of several
    # sizes, tilts and powers, receivers on every surface and in the air facing anywhere.
    import torchlight.forward.direct as direct
    from torchlight.examples import scenes

    scene = Scene.from_mesh(scenes.get("office").mesh, texel=0.1)
    g = torch.Generator().manual_seed(seed)
    points, normals = _office_receivers(scene, g, 6000, 1000)
    lights = _tilted_lights(g, 7)
    assert direct._plain(points, normals, lights)
    fast = irradiance(points, normals, lights, scene=scene, per_light=True)
    seen = visibility(scene, points, normals, lights, samples_per_side=4)
    monkeypatch.setattr(direct, "_plain", lambda *args: False)
    want = irradiance(points, normals, lights, scene=scene, per_light=True)
    assert torch.equal(seen, visibility(scene, points, normals, lights, samples_per_side=4))
    shadowed = (want > 0) & (want < irradiance(points, normals, lights, per_light=True) * 0.999)
    assert want.count_nonzero() > 5000 and shadowed.sum() > 500 and 0 < int(seen.sum()) < seen.numel()
    torch.testing.assert_close(fast, want, rtol=1e-6, atol=1e-9)


def test_the_shadowed_model_keeps_its_gradients_in_the_geometry():
    # Where a gradient is asked of the lights' positions the torch expressions run (the op has none).
    import torchlight.forward.direct as direct

    scene = Scene.from_mesh(box_room())
    pts = torch.tensor([[1.0, 1.0, 0.0], [3.0, 2.0, 0.0], [5.0, 3.0, 0.0]])
    nrm = torch.tensor([[0.0, 0, 1]]).expand(3, 3)
    pos = torch.tensor([[2.0, 2.0, 2.9]], requires_grad=True)
    lights = Lights(pos, torch.tensor([[0.0, 0, -1]]), torch.tensor([100.0]), torch.tensor([0.3]))
    assert not direct._plain(pts, nrm, lights)
    (grad,) = torch.autograd.grad(irradiance(pts, nrm, lights, scene=scene).sum(), pos)
    with torch.no_grad():
        assert direct._plain(pts, nrm, lights)
        step = 1e-3
        moved = [irradiance(pts, nrm, Lights(pos + step * e, lights.normal, lights.power, lights.size), scene=scene).sum()
                 - irradiance(pts, nrm, Lights(pos - step * e, lights.normal, lights.power, lights.size), scene=scene).sum()
                 for e in torch.eye(3)]
    torch.testing.assert_close(grad[0], torch.stack(moved) / (2 * step), rtol=2e-2, atol=1e-3)


@pytest.mark.parametrize("samples_per_side", [1, 16])
def test_paired_rays_in_the_op_library_see_what_the_torch_rays_see(samples_per_side, monkeypatch):
    # paired_visibility (each pair with its own light: candidate lights, penumbrae) builds its rays in one
    # op (torchlight::paired_rays) from float32 CPU inputs; its torch expressions are the reference: the
    # same nodes seen, node for node, receivers on every surface and in the air, lights tilted and sized.
    import torchlight.forward.direct as direct
    from torchlight.forward.direct import paired_visibility
    from torchlight.examples import scenes

    scene = Scene.from_mesh(scenes.get("office").mesh, texel=0.1)
    g = torch.Generator().manual_seed(samples_per_side)
    points, normals = _office_receivers(scene, g, 3000, 500)
    lights = _tilted_lights(g, len(points), power=100.0)  # light p for receiver p
    assert direct._plain_tensors(points, normals, lights.position, lights.normal)
    _, _, fast = paired_visibility(scene, points, normals, lights, samples_per_side=samples_per_side)
    monkeypatch.setattr(direct, "_plain_tensors", lambda *tensors: False)
    _, _, want = paired_visibility(scene, points, normals, lights, samples_per_side=samples_per_side)
    assert 0 < int(want.sum()) < want.numel() and torch.equal(fast, want)

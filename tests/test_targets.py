"""Targets: PLY properties, vertex colours, sample files, simulation; lookups anywhere and at texels."""
import numpy as np
import pytest
import torch

from tests.conftest import box_room
from torchlight.examples import scenes
from torchlight.errors import TorchlightError
from torchlight.scene.mesh import write_ply
from torchlight.inverse.sampling import uniform_surface_points
from torchlight.scene import Scene
from torchlight.forward.simulated import SimulatedTarget
from torchlight.intent.load import load_target
from torchlight.intent.samples import write_samples_csv
from torchlight.intent.targets import SampleTarget, VertexTarget


def linear_field(p):
    return 1.0 + 0.5 * p[..., 0] + 0.25 * p[..., 1] + 0.1 * p[..., 2]


@pytest.fixture
def office_ply(tmp_path):
    """The office as a PLY with a linear per-vertex property 'lux' and a negative one 'bad'."""
    mesh = scenes.office().mesh
    v = np.asarray(mesh.vertices)
    bad = linear_field(v)
    bad[3] = -1.0
    path = tmp_path / "office.ply"
    write_ply(str(path), v, np.asarray(mesh.faces), {"lux": linear_field(v), "bad": bad})
    return path


def test_ply_property_interpolates_linear_field_exactly(office_ply):
    scene = Scene.from_mesh(office_ply)
    target = load_target("vertex:lux", scene)
    points, normals = uniform_surface_points(scene, 500)
    # Barycentric interpolation reproduces a linear function of position exactly.
    np.testing.assert_allclose(target.at(points, normals).numpy(), linear_field(points.numpy()), rtol=1e-5)
    texels = target.at_texels(scene)
    mask = scene.atlas.mask
    inside = mask & (scene.atlas.coverage > 0.999)  # texel centre certainly on its own polygon
    want = linear_field(scene.atlas.centre[inside].numpy())
    np.testing.assert_allclose(texels[inside].numpy(), want, rtol=1e-5)
    assert (texels[~mask] == 0).all() and (texels[mask] > 0).all()


def test_ply_missing_or_negative_property(office_ply):
    scene = Scene.from_mesh(office_ply)
    with pytest.raises(TorchlightError, match=r"office.ply: no vertex property 'lumens' \(vertex properties: bad, lux\)"):
        load_target("vertex:lumens", scene)
    with pytest.raises(TorchlightError, match=r"office.ply: vertex property 'bad' is negative at index 3"):
        load_target("vertex:bad", scene)


def test_vertex_colours_are_luminance_over_albedo(tmp_path):
    import trimesh

    mesh = box_room()
    rgb = np.tile(np.array([[200, 120, 40, 255]], dtype=np.uint8), (len(mesh.vertices), 1))
    mesh.visual = trimesh.visual.ColorVisuals(mesh, vertex_colors=rgb)
    path = tmp_path / "painted.ply"
    mesh.export(path)
    scene = Scene.from_mesh(path)
    lin = lambda c: ((c / 255 + 0.055) / 1.055) ** 2.4  # noqa: E731  sRGB decode (all above the linear toe)
    want = (0.2126 * lin(200) + 0.7152 * lin(120) + 0.0722 * lin(40)) / 0.5
    target = VertexTarget.from_colors(scene, albedo=0.5)
    points, normals = uniform_surface_points(scene, 20)
    np.testing.assert_allclose(target.at(points, normals).numpy(), want, rtol=1e-5)
    # Per-face albedo: the same everywhere gives the same target; a vertex takes its faces' mean.
    faces = len(scene.mesh.faces)
    same = VertexTarget.from_colors(scene, albedo=np.full(faces, 0.5))
    np.testing.assert_allclose(same.values.numpy(), target.values.numpy(), rtol=1e-6)
    half = np.where(np.arange(faces) % 2 == 0, 0.4, 0.8)
    mixed = VertexTarget.from_colors(scene, albedo=half).values.numpy()
    area = scene.mesh.face_areas
    v = int(scene.mesh.faces[0, 0])
    around = (scene.mesh.faces == v).any(1)
    rho_v = (area[around] * half[around]).sum() / area[around].sum()
    assert mixed[v] == pytest.approx(want * 0.5 / rho_v, rel=1e-5)
    with pytest.raises(TorchlightError, match="albedo must be in"):
        VertexTarget.from_colors(scene, albedo=np.zeros(faces))


def test_samples_csv_and_npz_round_trip(tmp_path):
    scene = Scene.from_mesh(box_room())
    points, normals = uniform_surface_points(scene, 4000, seed=3)
    values = linear_field(points.numpy())
    csv_path, npz_path = tmp_path / "s.csv", tmp_path / "s.npz"
    write_samples_csv(str(csv_path), points.numpy(), normals.numpy(), values)
    np.savez(npz_path, points=points.numpy(), normals=normals.numpy(), irradiance=values)
    query, qn = uniform_surface_points(scene, 300, seed=4)
    for path in (csv_path, npz_path):
        target = load_target(str(path), scene)
        assert isinstance(target, SampleTarget)
        # At the samples themselves the lookup returns the sample value.
        np.testing.assert_allclose(target.at(points[:50], normals[:50]).numpy(), values[:50], rtol=1e-4)
        # Elsewhere the local least-squares plane reproduces a linear field (samples ~5 cm apart); points
        # near a room edge, whose neighbours sit on one side only, may fall back to inverse distance.
        err = np.abs(target.at(query, qn).numpy() - linear_field(query.numpy()))
        assert np.median(err) < 1e-4 and np.quantile(err, 0.9) < 0.02


def test_coarse_sample_grid_is_interpolated_linearly():
    # A 0.3 m grid on a floor: the moving least-squares plane is exact for a linear field and beats
    # inverse distance weighting (its flat spots) on a curved one.
    xs, ys = np.meshgrid(np.arange(0.0, 3.01, 0.3), np.arange(0.0, 3.01, 0.3))
    grid = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], 1)
    up = np.tile([0.0, 0.0, 1.0], (len(grid), 1))
    rng = np.random.default_rng(0)
    query = np.stack([rng.uniform(0.45, 2.55, 500), rng.uniform(0.45, 2.55, 500), np.zeros(500)], 1)
    qn = torch.tensor(np.tile([0.0, 0.0, 1.0], (500, 1)), dtype=torch.float32)
    target = SampleTarget(grid, up, linear_field(grid))
    np.testing.assert_allclose(target.at(torch.tensor(query, dtype=torch.float32), qn).numpy(), linear_field(query),
                               rtol=1e-5)
    curved = lambda p: 10.0 / (1.0 + ((p[:, 0] - 1.5) ** 2 + (p[:, 1] - 1.4) ** 2))  # noqa: E731  a light's bump
    mls = SampleTarget(grid, up, curved(grid)).at(torch.tensor(query, dtype=torch.float32), qn).numpy()
    ref = torch.tensor(query, dtype=torch.float32)
    d2 = ((ref[:, None, :2] - torch.tensor(grid[None, :, :2], dtype=torch.float32)) ** 2).sum(-1)
    d2, idx = d2.topk(4, largest=False)  # inverse distance over the 4 nearest, the simplest alternative
    w = 1 / (d2 + 1e-6)
    idw = ((w * torch.tensor(curved(grid), dtype=torch.float32)[idx]).sum(1) / w.sum(1)).numpy()
    truth = curved(query)
    rms = lambda v: float(np.sqrt(np.mean((v - truth) ** 2)))  # noqa: E731
    median = lambda v: float(np.median(np.abs(v - truth)))  # noqa: E731
    print(f"\nbump on a 0.3 m grid: RMS error {rms(mls):.4f} (least-squares plane) vs {rms(idw):.4f} (inverse distance), "
          f"median {median(mls):.4f} vs {median(idw):.4f}")
    assert rms(mls) < 0.9 * rms(idw) and median(mls) < 0.9 * median(idw)


def test_sample_lookup_respects_normals():
    # Two samples at the same spot on a wall corner with different normals: each normal gets its own.
    target = SampleTarget([[0.0, 0, 1], [0.0, 0, 1]], [[1.0, 0, 0], [0, 1.0, 0]], [5.0, 9.0], neighbours=2)
    got = target.at(torch.tensor([[0.0, 0.01, 1], [0.01, 0, 1]]), torch.tensor([[1.0, 0, 0], [0, 1.0, 0]]))
    assert got.tolist() == pytest.approx([5.0, 9.0])


@pytest.mark.parametrize("content, message", [
    ("x,y,z,nx,ny,E\n0,0,0,0,0,1\n", r"lacks column\(s\) nz"),
    ("x,y,z,nx,ny,nz,E\n0,0,0,0,0,1,abc\n", r"line 2, column E = 'abc'; expected a number"),
    ("x,y,z,nx,ny,nz,E\n0,0,0,0,0,1,-2\n", r"E is negative at index 0"),
    ("x,y,z,nx,ny,nz,E\n0,0,0,0,0,1,nan\n", r"every sample is unpainted"),
    ("x,y,z,nx,ny,nz,E\n0,0,0,0,0,1,inf\n", r"E has a non-finite value at index 0"),
    ("x,y,z,nx,ny,nz,E,E_min,E_max\n0,0,0,0,0,1,,300,200\n", r"the minimum 300 is above the maximum 200"),
    ("x,y,z,nx,ny,nz,E,weight\n0,0,0,0,0,1,5,-1\n", r"weight at point 0 is -1"),
    ("x,y,z,nx,ny,nz,E\n0,0,0,0,0,0,1\n", r"sample 0 has a zero normal"),
    ("x,y,z,nx,ny,nz,E\n", r"no samples after the header"),
])
def test_bad_samples_csv(tmp_path, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(TorchlightError, match=message):
        SampleTarget.from_file(str(path))


def test_bad_samples_npz_and_missing_file(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, points=np.zeros((3, 3)), normals=np.ones((3, 3)))
    with pytest.raises(TorchlightError, match="missing array 'irradiance'"):
        SampleTarget.from_file(str(path))
    with pytest.raises(TorchlightError, match="samples file not found"):
        SampleTarget.from_file(str(tmp_path / "none.csv"))


def test_simulated_target_is_the_closed_form_light_of_its_lights():
    # One small Lambertian square (2 cm) 2 m over a floor: E = Φ/π · cos θ · cos θ' / d² = Φ h² / (π d⁴),
    # at the texel centres and at points between them (the square differs from a point by ~(s/d)²).
    from tests.conftest import quad
    from torchlight.forward.lights import Lights

    scene = Scene.from_mesh(quad([0, 0, 0], [4, 0, 0], [0, 4, 0], cells=4))
    flux, light = 100.0, torch.tensor([1.5, 2.0, 2.0])
    target = SimulatedTarget(scene, Lights.create(light[None], [0, 0, -1.0], flux, 0.02))

    def closed_form(points):
        h = light[2] - points[:, 2]
        return flux * h ** 2 / (torch.pi * (points - light).pow(2).sum(1) ** 2)

    rc, centre, _ = scene.texel_points()
    assert torch.allclose(target.at_texels(scene)[rc[:, 0], rc[:, 1]], closed_form(centre), rtol=1e-3)
    points, normals = uniform_surface_points(scene, 100)
    assert torch.allclose(target.at(points, normals), closed_form(points), rtol=1e-3)

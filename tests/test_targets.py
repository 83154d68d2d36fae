"""Targets: PLY properties, vertex colours, sample files, simulation; lookups anywhere and at texels."""
import numpy as np
import pytest
import torch

from tests.conftest import box_room
from torchlight import scenes
from torchlight.direct import irradiance, texel_irradiance
from torchlight.errors import TorchlightError
from torchlight.mesh import write_ply
from torchlight.scene import Scene
from torchlight.targets import SampleTarget, SimulatedTarget, VertexTarget, load_target, write_samples_csv


def linear_field(p):
    return 1.0 + 0.5 * p[..., 0] + 0.25 * p[..., 1] + 0.1 * p[..., 2]


def random_surface_points(scene, count, seed=0):
    """Area-uniform points on the scene's faces, with the faces' normals."""
    g = np.random.default_rng(seed)
    mesh = scene.mesh
    face = g.choice(len(mesh.faces), count, p=mesh.face_areas / mesh.face_areas.sum())
    a, b = g.random(count), g.random(count)
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    c = mesh.vertices[mesh.faces[face]]
    points = c[:, 0] + a[:, None] * (c[:, 1] - c[:, 0]) + b[:, None] * (c[:, 2] - c[:, 0])
    return torch.tensor(points).float(), torch.tensor(mesh.face_normals[face]).float()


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
    points, normals = random_surface_points(scene, 500)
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
    points, normals = random_surface_points(scene, 20)
    np.testing.assert_allclose(target.at(points, normals).numpy(), want, rtol=1e-5)


def test_samples_csv_and_npz_round_trip(tmp_path):
    scene = Scene.from_mesh(box_room())
    points, normals = random_surface_points(scene, 4000, seed=3)
    values = linear_field(points.numpy())
    csv_path, npz_path = tmp_path / "s.csv", tmp_path / "s.npz"
    write_samples_csv(str(csv_path), points.numpy(), normals.numpy(), values)
    np.savez(npz_path, points=points.numpy(), normals=normals.numpy(), irradiance=values)
    query, qn = random_surface_points(scene, 300, seed=4)
    for path in (csv_path, npz_path):
        target = load_target(str(path), scene)
        assert isinstance(target, SampleTarget)
        # At the samples themselves the lookup returns the sample value.
        np.testing.assert_allclose(target.at(points[:50], normals[:50]).numpy(), values[:50], rtol=1e-4)
        # Elsewhere inverse-distance weighting of a smooth field stays close to it (samples ~5 cm apart).
        err = np.abs(target.at(query, qn).numpy() - linear_field(query.numpy()))
        assert np.median(err) < 0.02


def test_sample_lookup_respects_normals():
    # Two samples at the same spot on a wall corner with different normals: each normal gets its own.
    target = SampleTarget([[0.0, 0, 1], [0.0, 0, 1]], [[1.0, 0, 0], [0, 1.0, 0]], [5.0, 9.0], neighbours=2)
    got = target.at(torch.tensor([[0.0, 0.01, 1], [0.01, 0, 1]]), torch.tensor([[1.0, 0, 0], [0, 1.0, 0]]))
    assert got.tolist() == pytest.approx([5.0, 9.0])


@pytest.mark.parametrize("content, message", [
    ("x,y,z,nx,ny,E\n0,0,0,0,0,1\n", r"lacks column\(s\) nz"),
    ("x,y,z,nx,ny,nz,E\n0,0,0,0,0,1,abc\n", r"line 2, column E = 'abc'; expected a number"),
    ("x,y,z,nx,ny,nz,E\n0,0,0,0,0,1,-2\n", r"E is negative at index 0"),
    ("x,y,z,nx,ny,nz,E\n0,0,0,0,0,1,nan\n", r"E has a non-finite value at index 0"),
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


def test_simulated_target_equals_forward_model():
    built = scenes.office()
    scene = Scene.from_mesh(built.mesh)
    target = SimulatedTarget(scene, built.lights)
    assert torch.allclose(target.at_texels(scene), texel_irradiance(scene, built.lights))
    points, normals = random_surface_points(scene, 100)
    assert torch.allclose(target.at(points, normals), irradiance(points, normals, built.lights, scene=scene))

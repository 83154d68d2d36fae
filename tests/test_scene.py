"""Scene model: mesh reading, plane grouping, atlas, mid-air planes, built-in scenes."""

import numpy as np
import pytest
import torch
import trimesh

from tests.conftest import box_room, quad
from torchlight.examples import scenes
from torchlight.forward.direct import irradiance
from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.scene.mesh import load_mesh
from torchlight.scene import Scene
from torchlight.forward.visibility import segments_visible


def test_box_has_six_planes_with_orthonormal_frames():
    scene = Scene.from_mesh(box_room((6, 4, 3)))
    assert scene.num_mesh_planes == 6
    p = scene.planes
    for a, b in ((p.u, p.v), (p.u, p.normal), (p.v, p.normal)):
        assert torch.allclose((a * b).sum(1), torch.zeros(6), atol=1e-6)
    assert torch.allclose(torch.cross(p.u, p.v, dim=1), p.normal, atol=1e-6)
    # Inward normals: the floor faces up, the ceiling down.
    assert sorted(p.normal[:, 2].round().tolist()) == [-1, 0, 0, 0, 0, 1]
    areas = sorted((p.extent[:, 0] * p.extent[:, 1]).tolist())
    assert areas == pytest.approx([12, 12, 18, 18, 24, 24])


def test_subdivided_wall_is_one_plane():
    wall = quad([0, 0, 0], [5, 0, 0], [0, 0, 3], cells=20)
    assert len(wall.faces) > 100
    assert Scene.from_mesh(wall).num_mesh_planes == 1


def test_two_coplanar_desks_that_do_not_touch_are_two_planes():
    a = quad([0, 0, 0.75], [1.6, 0, 0], [0, 0.8, 0])
    b = quad([2.0, 0, 0.75], [1.6, 0, 0], [0, 0.8, 0])
    assert Scene.from_mesh(trimesh.util.concatenate([a, b])).num_mesh_planes == 2


def test_lone_triangle_and_tolerance():
    tri = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False)
    assert Scene.from_mesh(tri).num_mesh_planes == 1
    # Two triangles sharing an edge with a 2° kink: one plane at 3° tolerance, two at 1°.
    z = np.tan(np.radians(2.0))
    kink = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, z]], [[0, 1, 2], [0, 2, 3]], process=False)
    assert Scene.from_mesh(kink, angle_tol_deg=1.0).num_mesh_planes == 2
    assert Scene.from_mesh(kink, angle_tol_deg=3.0, distance_tol=0.1).num_mesh_planes == 1


def test_curved_strip_is_split_though_each_kink_is_small():
    # A cylinder strip of 0.5° steps: neighbours agree within 1°, but no plane holds 40° of arc.
    angles = np.radians(np.arange(0, 40.5, 0.5))
    pts = np.concatenate([np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], 1),
                          np.stack([np.cos(angles), np.sin(angles), np.ones_like(angles)], 1)])
    n = len(angles)
    faces = [[i, i + 1, n + i + 1] for i in range(n - 1)] + [[i, n + i + 1, n + i] for i in range(n - 1)]
    scene = Scene.from_mesh(trimesh.Trimesh(pts * 10, faces, process=False), distance_tol=1e-2)
    assert scene.num_mesh_planes > 3
    normals = torch.from_numpy(scene.mesh.face_normals).float()
    for p in range(scene.num_mesh_planes):
        members = normals[scene.face_plane == p]
        assert (members @ scene.planes.normal[p] > np.cos(np.radians(1.0))).all()


def test_every_covered_texel_maps_to_one_plane_and_coverage_is_area():
    built = scenes.office()
    scene = Scene.from_mesh(built.mesh)
    atlas = scene.atlas
    assert (atlas.texel_plane[atlas.mask] >= 0).all()
    # Coverage adds up, per plane, to the area of the plane's faces (texel² per texel).
    face_area = torch.from_numpy(scene.mesh.face_areas)
    for p in range(scene.num_mesh_planes):
        covered = atlas.coverage[atlas.texel_plane == p].double().sum() * atlas.texel**2
        assert covered.item() == pytest.approx(face_area[scene.face_plane == p].sum().item(), rel=1e-4)
    # texel_ij inverts the packing.
    rows, cols = torch.nonzero(atlas.texel_plane >= 0, as_tuple=True)
    p = atlas.texel_plane[rows, cols]
    assert torch.equal(atlas.offset[p, 0] + atlas.texel_ij[rows, cols, 0], rows)
    assert torch.equal(atlas.offset[p, 1] + atlas.texel_ij[rows, cols, 1], cols)


def test_gutters_separate_planes():
    scene = Scene.from_mesh(scenes.office().mesh)
    owner = scene.atlas.texel_plane
    g = scene.atlas.gutter
    h, w = owner.shape
    padded = torch.full((h + 2 * g, w + 2 * g), -1, dtype=torch.int64)
    padded[g:g + h, g:g + w] = owner
    # No texel within `gutter` steps (any direction) belongs to another plane.
    for dr in range(-g, g + 1):
        for dc in range(-g, g + 1):
            other = padded[g + dr:g + dr + h, g + dc:g + dc + w]
            clash = (owner >= 0) & (other >= 0) & (other != owner)
            assert not clash.any()


def test_texel_centres_lie_on_their_planes():
    scene = Scene.from_mesh(scenes.office().mesh)
    a, p = scene.atlas, scene.planes
    owner = a.texel_plane[a.mask]
    offset = ((a.centre[a.mask] - p.origin[owner]) * p.normal[owner]).sum(1)
    assert offset.abs().max() < 1e-5
    assert torch.equal(a.normal[a.mask], p.normal[owner])


@pytest.mark.parametrize("suffix", ["obj", "ply", "stl", "off", "glb"])
def test_formats_keep_vertex_order(tmp_path, suffix):
    mesh = scenes.room(cell=1.0).mesh
    path = tmp_path / f"room.{suffix}"
    mesh.export(path)
    data = load_mesh(path)
    scene = Scene(data)
    assert scene.num_mesh_planes == 6
    if suffix == "stl":  # STL stores three vertices per face, in face order
        np.testing.assert_allclose(data.vertices, mesh.vertices[mesh.faces].reshape(-1, 3), atol=1e-6)
    else:
        np.testing.assert_allclose(data.vertices, mesh.vertices, atol=1e-6)
        np.testing.assert_array_equal(data.faces, mesh.faces)


def test_degenerate_faces_dropped_with_warning():
    v = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]]
    mesh = trimesh.Trimesh(v, [[0, 1, 2], [0, 1, 3], [1, 1, 2]], process=False)  # collinear, repeated vertex
    with pytest.warns(UserWarning, match="dropped 2 degenerate"):
        data = load_mesh(mesh)
    assert data.face_index.tolist() == [0] and len(data.input_faces) == 3


def test_midair_plane_has_texels_and_never_blocks():
    scene = Scene.from_mesh(box_room((6, 4, 3)))
    index = scene.add_midair_plane(2.3)
    assert index == 6 and scene.num_planes == 7 and bool(scene.planes.midair[index])
    assert scene.planes.normal[index].tolist() == pytest.approx([0, 0, -1])
    assert scene.planes.origin[index, 2].item() == pytest.approx(2.3)
    block = scene.atlas.plane_view(scene.atlas.coverage, index)
    assert block.sum().item() * scene.texel**2 == pytest.approx(24.0, rel=1e-4)
    # A ray from the floor to the ceiling crosses the mid-air plane unblocked.
    ok = segments_visible(scene.raycaster, torch.tensor([[3.0, 2.0, 0.01]]), torch.tensor([[3.0, 2.0, 2.99]]))
    assert ok.item()
    lights = Lights.create([[3.0, 2.0, 3.0]], [0, 0, -1], 100.0, 0.2)
    e = irradiance(torch.tensor([[3.0, 2.0, 0.0]]), torch.tensor([[0.0, 0, 1]]), lights, scene=scene)
    assert e.item() > 3.0


def test_midair_rectangle_and_errors():
    scene = Scene.from_mesh(box_room((6, 4, 3)))
    k = scene.add_midair_rectangle([1, 1, 2.0], [0, 1, 0], [1, 0, 0])  # normal (0,1,0)x(1,0,0) = -z
    assert scene.planes.normal[k].tolist() == pytest.approx([0, 0, -1])
    with pytest.raises(TorchlightError, match="outside the scene"):
        scene.add_midair_plane(5.0)
    with pytest.raises(TorchlightError, match="outside the scene"):
        scene.add_midair_rectangle([10, 10, 1], [1, 0, 0], [0, 1, 0])
    with pytest.raises(TorchlightError, match="parallel or zero"):
        scene.add_midair_rectangle([1, 1, 1], [1, 0, 0], [2, 0, 0])


def test_bad_texel():
    with pytest.raises(TorchlightError, match="larger than the whole scene"):
        Scene.from_mesh(box_room((6, 4, 3)), texel=50.0)
    with pytest.raises(TorchlightError, match="positive size"):
        Scene.from_mesh(box_room(), texel=0.0)


def test_builtin_scenes_are_deterministic_and_at_the_papers_scale():
    a, b = scenes.teaser(), scenes.teaser()
    np.testing.assert_array_equal(a.mesh.vertices, b.mesh.vertices)
    assert torch.equal(a.lights.position, b.lights.position)
    teaser = Scene.from_mesh(a.mesh)
    assert abs(len(a.mesh.faces) - 14612) / 14612 < 0.03 and abs(teaser.num_mesh_planes - 517) / 517 < 0.03
    floor = scenes.floor()
    assert abs(len(floor.mesh.faces) - 46080) / 46080 < 0.03 and len(floor.lights) == 20
    assert abs(Scene.from_mesh(floor.mesh).num_mesh_planes - 649) / 649 < 0.03
    office = Scene.from_mesh(scenes.office().mesh)
    # Office: 6 shell planes, 4 desks with 5 visible faces each, a partition wall with 4.
    assert office.num_mesh_planes == 30


def test_builtin_lights_lie_on_surfaces_facing_into_the_room():
    for name in ("room", "office", "teaser"):
        built = scenes.get(name)
        scene = Scene.from_mesh(built.mesh)
        # The closest mesh point to each light is at the light, with the same normal.
        import open3d as o3d

        q = o3d.core.Tensor(built.lights.position.numpy())
        hit = scene.raycaster.compute_closest_points(q)
        assert np.abs(hit["points"].numpy() - built.lights.position.numpy()).max() < 1e-4
        assert (np.sum(hit["primitive_normals"].numpy() * built.lights.normal.numpy(), 1) > 0.999).all()

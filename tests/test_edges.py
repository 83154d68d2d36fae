"""Calculation points on edges and in corners (a designer's grid covers whole rooms): a point is lit as
the surface its normal says it lies on. The reference is the same surface 1 and 2 cm in from the edge,
extrapolated linearly to it: light varies smoothly along a surface up to its edge (a wall's light goes
to 0 where it meets the ceiling its lights are on, as cos θ of the light does)."""
import numpy as np
import pytest
import torch

from torchlight.forward.radiosity import simulate
from torchlight.scene.lookup import surface_plane
from torchlight.examples import scenes
from torchlight.scene import Scene

INSET = 0.01  # m: the reference points' distances from the edge (1 and 2 of these), along their own surface

# (point on an edge or corner, its normal, the direction into its own surface)
ROOM_POINTS = [
    ((0.0, 2.0, 0.0), (0, 0, 1), (1, 0, 0)),      # floor at the foot of a wall
    ((0.0, 2.0, 0.0), (1, 0, 0), (0, 0, 1)),      # that wall at the floor
    ((3.0, 0.0, 3.0), (0, 1, 0), (0, 0, -1)),     # a wall where it meets the ceiling
    ((6.0, 2.0, 3.0), (-1, 0, 0), (0, 0, -1)),    # the opposite wall at the ceiling
    ((0.0, 0.0, 0.0), (0, 0, 1), (1, 1, 0)),      # the floor in a corner
    ((6.0, 4.0, 0.0), (-1, 0, 0), (0, -1, 1)),    # a wall in the opposite corner, at the floor
    ((6.0, 4.0, 3.0), (0, -1, 0), (-1, 0, -1)),   # a wall in a corner at the ceiling
]
# The desk (a box 1.6 x 1.0 x 0.75 m centred at (3, 2)): its top's edges and corner, a side at the top.
DESK_POINTS = [
    ((2.2, 2.0, 0.75), (0, 0, 1), (1, 0, 0)),
    ((3.0, 2.5, 0.75), (0, 0, 1), (0, -1, 0)),
    ((3.8, 1.5, 0.75), (0, 0, 1), (-1, 1, 0)),
    ((3.8, 2.0, 0.75), (1, 0, 0), (0, 0, -1)),
]


def points_and_references(cases):
    """``point, normal, one, two`` ``[N, 3]``: the edge points, their normals, and the points INSET and
    twice INSET in along their own surfaces."""
    point, normal, inward = (torch.tensor([c[k] for c in cases], dtype=torch.float32) for k in range(3))
    inward = inward / inward.norm(dim=1, keepdim=True)
    return point, normal, point + INSET * inward, point + 2 * INSET * inward


@pytest.mark.parametrize("name, cases", [("room", ROOM_POINTS), ("room_with_desk", DESK_POINTS)])
@pytest.mark.parametrize("bounces", [0, 2])
def test_points_on_edges_and_corners_get_their_surfaces_light(name, cases, bounces):
    built = getattr(scenes, name)()
    scene = Scene.from_mesh(built.mesh)
    sim = simulate(scene, built.lights, bounces=bounces, albedo=0.5, progress=False)
    point, normal, one, two = points_and_references(cases)
    on_edge, e1, e2 = (sim.at(p, normal).numpy() for p in (point, one, two))
    reference = 2 * e1 - e2  # extrapolated to the edge
    # 3 %, and what the measured gradient changes over 1.5 mm (the edge's shadow rays start 1 mm off
    # the adjacent surface too).
    allowed = 0.03 * np.maximum(e1, e2) + 0.15 * np.abs(e1 - e2)
    print(f"\n{name}, {bounces} bounces: on the edge {np.round(on_edge, 4)}, extrapolated {np.round(reference, 4)}")
    assert np.all(e2 > 0)
    assert np.all(np.abs(on_edge - reference) <= allowed), (on_edge, reference, allowed)


def test_an_edge_point_belongs_to_the_plane_its_normal_says():
    scene = Scene.from_mesh(scenes.room().mesh)
    point, normal, inside, _ = points_and_references(ROOM_POINTS)
    on_edge, reference = surface_plane(scene, point, normal), surface_plane(scene, inside, normal)
    assert torch.equal(on_edge, reference)
    assert torch.allclose(scene.planes.normal[on_edge], normal)


def room_grid(size=(6.0, 4.0, 3.0), step: float = 0.25):
    """A designer's calculation grid over every surface of a box room, edges and corners included:
    ``[N, 3]`` points and their inward normals."""
    points, normals = [], []
    for axis in range(3):
        a, b = [k for k in range(3) if k != axis]
        ga = np.linspace(0, size[a], round(size[a] / step) + 1)
        gb = np.linspace(0, size[b], round(size[b] / step) + 1)
        A, B = (m.reshape(-1) for m in np.meshgrid(ga, gb, indexing="ij"))
        for side, inward in ((0.0, 1.0), (size[axis], -1.0)):
            p = np.zeros((len(A), 3))
            p[:, a], p[:, b], p[:, axis] = A, B, side
            n = np.zeros((len(A), 3))
            n[:, axis] = inward
            points.append(p)
            normals.append(n)
    return np.concatenate(points), np.concatenate(normals)


def test_a_full_room_grid_matches_radiance():
    # Direct light on a grid over the whole room, a sixth of its points on edges or in corners, against
    # Radiance (rtrace -I -ab 0 on the same surfaces and light squares).
    from torchlight.io.radiance import rtrace_irradiance, scene_to_rad

    built = scenes.room()
    scene = Scene.from_mesh(built.mesh)
    points, normals = room_grid()
    edge = ((np.isclose(points, 0) | np.isclose(points, [6.0, 4.0, 3.0])).sum(1) >= 2)
    sim = simulate(scene, built.lights, bounces=0, progress=False)
    ours = sim.at(torch.from_numpy(points).float(), torch.from_numpy(normals).float()).numpy()
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, built.lights, light_lift=0.0, efficacy=1.0)
    theirs = rtrace_irradiance(rad, points + 1e-3 * normals, normals,
                               params=["-ab", "0", "-ds", "0.01", "-dj", "0", "-dt", "0", "-dc", "1"])
    lit = theirs > 0.05 * theirs.max()
    off = np.abs(ours - theirs) > 0.05 * np.maximum(theirs, 1e-12)
    print(f"\nfull-room grid: {len(points)} points, {int(edge.sum())} on edges; of {int(lit.sum())} lit, "
          f"{int((off & lit).sum())} off by more than 5 % ({int((off & lit & edge).sum())} of them on edges)")
    assert edge.sum() > 0.1 * len(points) and lit.sum() > 0.5 * len(points)
    assert (off & lit).sum() < 0.01 * lit.sum()

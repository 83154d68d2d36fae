"""Vote points: Poisson-disc property, density, determinism, independence of the tessellation."""
import math

import pytest
import torch

from tests.conftest import box_room, quad
from torchlight.examples import scenes
from torchlight.errors import TorchlightError
from torchlight.inverse.sampling import DISC_CONSTANT, MIN_VOTE_POINTS, vote_points
from torchlight.scene import Scene
from torchlight.intent.target import Target


class Flat(Target):
    def at(self, points, normals):
        return torch.ones(points.shape[0])


def min_same_plane_distance(vp):
    d = torch.cdist(vp.position.double(), vp.position.double())
    d[vp.plane[:, None] != vp.plane[None]] = math.inf
    d.fill_diagonal_(math.inf)
    return float(d.min())


@pytest.mark.parametrize("density", [5.0, 20.0])
def test_density_and_disc_property(density):
    scene = Scene.from_mesh(scenes.office().mesh)
    vp = vote_points(scene, Flat(), density=density, seed=3)
    area = float(scene.mesh.face_areas.sum())
    assert len(vp) / area == pytest.approx(density, rel=0.12)
    assert vp.area == pytest.approx(area / len(vp))
    assert min_same_plane_distance(vp) >= DISC_CONSTANT / math.sqrt(density) * (1 - 1e-3)
    # Points lie on their planes, with their planes' normals.
    rel = ((vp.position - scene.planes.origin[vp.plane]) * scene.planes.normal[vp.plane]).sum(1)
    assert rel.abs().max() < 1e-4
    assert torch.allclose(vp.normal, scene.planes.normal[vp.plane], atol=1e-5)


def test_deterministic_per_seed():
    scene = Scene.from_mesh(box_room())
    a, b = vote_points(scene, Flat(), seed=1), vote_points(scene, Flat(), seed=1)
    c = vote_points(scene, Flat(), seed=2)
    assert torch.equal(a.position, b.position)
    assert not torch.equal(a.position[: len(c)], c.position[: len(a)])


def test_independent_of_tessellation():
    coarse = Scene.from_mesh(quad([0, 0, 0], [6, 0, 0], [0, 4, 0], cells=1))
    fine = Scene.from_mesh(quad([0, 0, 0], [6, 0, 0], [0, 4, 0], cells=30))
    a, b = vote_points(coarse, Flat(), seed=0), vote_points(fine, Flat(), seed=0)
    assert len(b) == pytest.approx(len(a), rel=0.03)
    # Uniform over the surface either way: the points of each 1 x 1 m cell stay near their mean (the 24 m²
    # quad gets the floor of MIN_VOTE_POINTS, about 42 per m², rather than 20).
    assert len(a) >= 0.85 * MIN_VOTE_POINTS
    for vp in (a, b):
        cells = (vp.position[:, 0].floor() * 4 + vp.position[:, 1].floor()).long()
        counts = torch.bincount(cells, minlength=24).float()
        mean = len(vp) / 24
        assert counts.min() >= 0.6 * mean and counts.max() <= 1.5 * mean


def test_bad_density():
    scene = Scene.from_mesh(box_room())
    with pytest.raises(TorchlightError, match="density must be a positive"):
        vote_points(scene, Flat(), density=0.0)


def _grid_target(built, step: float, keep=None):
    """A calculation grid of ``built``'s known lights' direct light (what ``simulate --at`` gives) on the
    faces ``keep`` accepts: the scene, the target and the true light at any points."""
    from torchlight.forward.simulated import SimulatedTarget
    from torchlight.forward.visibility import off_other_surfaces
    from torchlight.intent.grid import surface_lattice
    from torchlight.intent.targets import SampleTarget

    scene = Scene.from_mesh(built.mesh)
    truth = SimulatedTarget(scene, built.lights)
    points, normals = (torch.from_numpy(a).float() for a in surface_lattice(scene.mesh, step, 0.05, keep))
    level = truth.at(off_other_surfaces(scene, points, normals), normals)
    return scene, SampleTarget(points, normals, level), truth


def test_votes_on_a_grid_are_its_own_samples_without_a_dim_fringe():
    """A 10 cm grid votes at a Poisson-disc subset of its own samples, each with its own value, about
    20 per m²; the lookup between samples it replaces lights points at shadow edges where no light
    shines (the baseline, in the same run)."""
    from torchlight.inverse.problem import at_samples, prepare
    from torchlight.inverse.sampling import sample_surface

    scene, target, truth = _grid_target(scenes.office(), 0.1)
    assert at_samples(scene, target, 20.0)
    problem = prepare(scene, target, seed=3)
    votes = problem.votes
    assert problem.exact  # the grid paints every texel, with levels alone
    area = float(scene.mesh.face_areas.sum())
    assert len(votes) / area == pytest.approx(20.0, rel=0.15)
    assert float(votes.area.sum()) == pytest.approx(float(target.spacing().pow(2).sum()), rel=1e-4)
    assert min_same_plane_distance(votes) >= DISC_CONSTANT / math.sqrt(20.0) * (1 - 1e-2)
    # Each vote point is a sample (nudged off other surfaces at joints by under a millimetre), with its value.
    distance, nearest = torch.cdist(votes.position.double(), target.points.double()).min(1)
    assert float(distance.max()) < 1e-3
    assert torch.equal(votes.intent.level, target.intent.level[nearest])
    on_plane = ((votes.position - scene.planes.origin[votes.plane]) * scene.planes.normal[votes.plane]).sum(1)
    assert float(on_plane.abs().max()) < 2e-3
    # No vote point asks for light where none falls; looked up between the samples, some do.
    true = truth.at(votes.position, votes.normal)
    assert int(((votes.irradiance > 0) & (true <= 0)).sum()) == 0
    position, normal, _, _ = sample_surface(scene, density=20.0, seed=3)
    looked_up = target.intent_at(position, normal).vote_level
    assert int(((looked_up > 0) & (truth.at(position, normal) <= 0)).sum()) > 0
    # Deterministic per seed, and another seed another subset.
    again, other = prepare(scene, target, seed=3).votes, prepare(scene, target, seed=4).votes
    assert torch.equal(again.position, votes.position)
    assert not torch.equal(other.position[: len(votes)], votes.position[: len(other)])


def test_a_sparse_grid_is_looked_up_and_a_partial_one_is_not_exact():
    from torchlight.inverse.problem import at_samples, prepare

    built = scenes.office()
    scene, sparse, _ = _grid_target(built, 0.5)  # 4 samples per m²: votes between them, as before
    assert not at_samples(scene, sparse, 20.0)
    assert len(prepare(scene, sparse).votes) / float(scene.mesh.face_areas.sum()) == pytest.approx(20.0, rel=0.15)
    scene, floor, _ = _grid_target(built, 0.1, keep=lambda centre, n: n[2] > 0.9 and centre[2] < 0.01)
    assert at_samples(scene, floor, 20.0)
    problem = prepare(scene, floor)
    assert bool((problem.votes.normal[:, 2] > 0.9).all())
    assert not problem.exact  # the floor alone: the rest of the room is not asked for

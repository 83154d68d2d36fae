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

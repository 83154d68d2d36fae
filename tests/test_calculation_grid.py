"""Calculation points as EN 12464-1 lays them out: p = 0.2 · 5^log10(d), cell centres, a 0.5 m band
left out of floor grids, and no floor point under furniture."""
import math

import numpy as np
import pytest

from torchlight.examples import scenes
from torchlight.intent.calculation_grid import calculation_grid, spacing
from torchlight.intent.load import load_target
from torchlight.scene import Scene


def test_spacing_is_the_standards():
    for d, p in ((1.0, 0.2), (10.0, 1.0), (100.0, 5.0), (1e6, 10.0)):
        assert spacing(d) == pytest.approx(p)


def test_office_grids_cells_band_and_furniture():
    scene = Scene.from_mesh(scenes.get("office").mesh)
    grid = calculation_grid(scene, load_target("builtin:office-requirements", scene))
    assert grid.names == ["floor", "desks", "walls", "ceiling"]
    count = lambda name: int((grid.region == grid.names.index(name)).sum())  # noqa: E731
    # The ceiling (8 x 6 m): p for d = 8 m, cells of equal size, one point in each.
    p = 0.2 * 5 ** math.log10(8.0)
    assert count("ceiling") == math.ceil(8 / p) * math.ceil(6 / p)
    ceiling = grid.position[grid.region == grid.names.index("ceiling")].numpy()
    assert np.allclose(np.sort(np.unique(ceiling[:, 0].round(4))),
                       (np.arange(math.ceil(8 / p)) + 0.5) * 8 / math.ceil(8 / p), atol=1e-3)
    # The floor without its 0.5 m band (7 x 5 m left) and without what the desks cover.
    floor = grid.position[grid.region == grid.names.index("floor")].numpy()
    assert floor[:, 0].min() >= 0.5 - 1e-4 and floor[:, 0].max() <= 7.5 + 1e-4
    assert floor[:, 1].min() >= 0.5 - 1e-4 and floor[:, 1].max() <= 5.5 + 1e-4
    q = 0.2 * 5 ** math.log10(7.0)
    full = math.ceil(7 / q) * math.ceil(5 / q)
    mesh = scene.mesh
    tops = mesh.face_normals[:, 2] > 0.9
    heights = mesh.vertices[mesh.faces][:, :, 2].mean(1)
    desk = tops & (np.abs(heights - 0.75) < 0.01)
    corners = mesh.vertices[mesh.faces[desk]].reshape(-1, 3)
    under = np.zeros(len(floor), dtype=bool)
    for face in mesh.faces[desk]:
        xy = mesh.vertices[face][:, :2]
        lo, hi = xy.min(0), xy.max(0)
        under |= (floor[:, 0] > lo[0]) & (floor[:, 0] < hi[0]) & (floor[:, 1] > lo[1]) & (floor[:, 1] < hi[1])
    assert len(corners) and not under.any()
    assert 0 < full - count("floor") < full / 3
    # Each point stands for its cell: the ceiling's points add up to its area.
    own = grid.region == grid.names.index("ceiling")
    assert float(grid.area[own].sum()) == pytest.approx(48.0, rel=1e-6)


def test_strips_get_no_grid_where_the_region_has_walls():
    """The corridor's door jambs (0.1 m strips facing into their niches) get no points: every wall point
    lies on a wall at least 0.25 m wide, facing into the corridor."""
    import torch

    from torchlight.intent.paint import PaintSpec

    scene = Scene.from_mesh(scenes.get("corridor").mesh)
    spec = PaintSpec(scene, {"rules": [{"name": "walls", "select": {"facing": "walls"}, "mean_min": 50}]})
    grid = calculation_grid(scene, spec)
    from torchlight.scene.lookup import surface_plane

    planes = surface_plane(scene, grid.position, grid.normal)
    extent = scene.planes.extent[planes]
    assert len(grid) > 50 and bool((extent.min(1).values >= 0.25).all())
    centre = torch.tensor([8.0, 1.1, 1.3])
    assert bool((((centre - grid.position) * grid.normal).sum(1) > 0).all())  # every point faces the corridor

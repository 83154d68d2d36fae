"""The plan (plan.png): round ticks, isolux lines where the light crosses them, luminaires at their
places from above, written by every locate."""
import json

import numpy as np
import pytest
import torch
from PIL import Image

from torchlight.cli import main
from torchlight.examples import scenes
from torchlight.io.plan import MARGIN, MARKER, isolux_mask, render_plan
from torchlight.io.render import nice_ticks
from torchlight.scene import Scene


@pytest.mark.parametrize("top, ticks", [(512, [100, 200, 300, 400, 500]), (0.47, [0.1, 0.2, 0.3, 0.4]),
                                        (2400, [500, 1000, 1500, 2000]), (99, [20, 40, 60, 80]), (0, [])])
def test_round_ticks(top, ticks):
    assert nice_ticks(top) == pytest.approx(ticks)


def test_isolux_lines_lie_where_the_light_crosses_their_level():
    values = np.tile(np.arange(20, dtype=float), (5, 1))  # lx rising by 1 per column
    valid = np.ones_like(values, dtype=bool)
    mask = isolux_mask(values, valid, 10.5)
    assert np.array_equal(np.nonzero(mask.any(0))[0], [10]) and mask[:, 10].all()
    valid[:, 11] = False  # nothing drawn against a pixel that shows no surface
    assert not isolux_mask(values, valid, 10.5).any()


def test_plan_shows_each_luminaire_at_its_place(tmp_path):
    built = scenes.room()  # 6 x 4 m, two lights at (2, 2) and (4, 2)
    scene = Scene.from_mesh(built.mesh)
    achieved = torch.where(scene.atlas.mask, torch.tensor(150.0), torch.tensor(0.0))
    render_plan(scene, achieved, built.lights, str(tmp_path / "plan.png"), pixels_per_metre=100)
    image = np.asarray(Image.open(tmp_path / "plan.png").convert("RGB"))
    assert image.shape[0] == 400 + 2 * MARGIN and image.shape[1] >= 600 + 2 * MARGIN
    for x, y in built.lights.position[:, :2].tolist():
        col, row = MARGIN + round(x * 100), MARGIN + round((4.0 - y) * 100)
        ring = image[row - 8:row + 9, col - 8:col + 9]
        assert (ring == MARKER).all(-1).any()  # the marker's ring around the light's place
    assert not (image[MARGIN + 100, MARGIN + 100] == MARKER).all()  # and no ring where no light is


def test_locate_writes_the_plan(tmp_path, capsys):
    sim = tmp_path / "sim"
    built = scenes.room()
    built.mesh.export(tmp_path / "room.ply")
    built.lights.to_json(str(tmp_path / "lights.json"))
    assert main(["simulate", str(tmp_path / "room.ply"), "--lights", str(tmp_path / "lights.json"), "--out", str(sim),
                 "--quiet"]) == 0
    assert main(["locate", "--direct-only", str(tmp_path / "room.ply"), "--target", str(sim / "samples.csv"), "--power", "100",
                 "--out", str(tmp_path / "out"), "--quiet"]) == 0
    assert "plan.png" in capsys.readouterr().out
    assert Image.open(tmp_path / "out" / "plan.png").size[0] > 600
    assert len(json.loads((tmp_path / "out" / "lights.json").read_text())["lights"]) == 2


def test_the_plan_sees_from_above_what_the_general_tracer_sees():
    # The plan casts once on the faces facing up; the pictures' general tracer (back faces seen through,
    # layer by layer) must find the same first faces and points for the same rays straight down.
    from torchlight.io.plan import _hits_from_above
    from torchlight.io.render import _front_hits

    scene = Scene.from_mesh(scenes.office().data)  # a ceiling to see through, desks and a partition under it
    rng = np.random.default_rng(0)
    lo, hi = scene.bounds
    eye = np.column_stack([rng.uniform(lo[0], hi[0], 4000), rng.uniform(lo[1], hi[1], 4000), np.full(4000, hi[2] + 1)])
    down = np.array([0.0, 0.0, -1.0])
    prim, point = _hits_from_above(scene, eye, down)
    want_prim, want_point = _front_hits(scene.raycaster, eye, np.repeat(down[None], len(eye), 0))
    assert (prim >= 0).all() and np.array_equal(prim, want_prim)
    np.testing.assert_allclose(point, want_point, atol=1e-4)
    heights = np.round(point[:, 2], 3)
    assert {0.0, 0.75, 2.0} <= set(heights.tolist())  # the floor, the desk tops, the partition's top

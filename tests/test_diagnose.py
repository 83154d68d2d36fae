"""Reading the vote patterns: the reach measure against closed forms, and the verdicts on scenes with
known lights at a quarter, one and four times their power."""
import math

import pytest
import torch

from torchlight.examples import scenes
from torchlight.cli import main
from torchlight.inverse.diagnose import LARGE_FACTOR, SMALL_REACH, diagnose, reach_ratio
from torchlight.io.render import render_diagnosis
from torchlight.forward.lights import Lights
from torchlight.scene import Scene
from torchlight.forward.simulated import SimulatedTarget
from tests.conftest import box_room, strict_json


def test_reach_in_a_box_is_the_closed_form_maximum():
    # Floor points of a 6 x 4 x 3 m box, facing up. The ceiling can give at most power / (pi h²) (a light
    # straight above, alpha = 0); a wall at distance d at most e_max(90°) power / (pi d²), with
    # e_max(90°) = v_q / (1 + v_q²)², v_q = 1/sqrt(3), at height d v_q (inside the wall here).
    scene = Scene.from_mesh(box_room())
    floor = int(torch.argmax(scene.planes.normal[:, 2] * (scene.planes.origin[:, 2] < 0.1)))
    power, vq = 100.0, 1 / math.sqrt(3)
    wall = vq / (1 + vq**2) ** 2
    pos = torch.tensor([[2.0, 1.5, 0.0], [3.0, 2.0, 0.0], [0.5, 3.2, 0.0]])
    nrm = torch.tensor([[0.0, 0.0, 1.0]]).expand(3, 3)
    e = torch.tensor([1.0, 2.0, 3.0])
    best = []
    for x, y, _ in pos.tolist():
        d = min(x, 6 - x, y, 4 - y)
        best.append(max(power / (math.pi * 3.0**2), wall * power / (math.pi * d * d)))
    q = reach_ratio(scene, pos, nrm, torch.full((3,), floor), e, power=power)
    assert torch.allclose(q, e / torch.tensor(best), rtol=1e-5)
    assert best[0] > power / (math.pi * 9) > best[1] * 0.999  # one point nearer a wall, one best under the ceiling


def test_one_standard_light_never_exceeds_reach_one():
    # The reach of a point is the most any standard light can give it, so the light of one standard
    # light, simulated with shadows and area, stays at or under it (point form within 1 %).
    built = scenes.office()
    scene = Scene.from_mesh(built.mesh)
    light = Lights.create([[2.5, 2.0, 2.999]], [0.0, 0.0, -1.0], 100.0, 0.01)
    target = SimulatedTarget(scene, light)
    from torchlight.inverse.problem import sample_vote_points

    pts = sample_vote_points(scene, target, 20.0, 0)
    lit = pts.irradiance > 0
    q = reach_ratio(scene, pts.position[lit], pts.normal[lit], pts.plane[lit], pts.irradiance[lit], 100.0)
    assert q.max() <= 1.01
    assert q.max() >= 0.8  # and some point is near the brightest a light can make it


CASES = {"room, 2 lights": ("room", None), "office, 4 lights": ("office", "4 lights"),
         "office, 8 lights": ("office", "8 lights"), "teaser": ("teaser", None)}


@pytest.mark.parametrize("case", list(CASES))
def test_quarter_true_and_four_times_the_power(case):
    name, light_set = CASES[case]
    built = scenes.get(name)
    truth = scenes.office_light_sets()[light_set] if light_set else built.lights
    scene = Scene.from_mesh(built.mesh)
    target = SimulatedTarget(scene, truth)
    seen = {}
    for factor, expected in ((0.25, "too small"), (1.0, "fine"), (4.0, "too large")):
        d = diagnose(scene, target, 100.0 * factor, progress=False)
        seen[factor] = d
        print(f"\n{case}, {100 * factor:g} W: {d.verdict}; reach {d.reach:.2f} (too small over {SMALL_REACH:g}), "
              f"power factor {d.power_factor:.2f} (too large under {LARGE_FACTOR:g}), "
              f"{100 * d.unreached:.1f} % of the lit points without an ellipse, "
              f"{sum(c.verdict != 'noise' for c in d.clusters)} clusters that are not noise")
        assert d.verdict == expected
    assert seen[0.25].reach == pytest.approx(4 * seen[1.0].reach, rel=1e-4)  # q is linear in 1 / power


def test_no_cluster_is_unclear_not_fine():
    built = scenes.room()
    scene = Scene.from_mesh(built.mesh)
    d = diagnose(scene, SimulatedTarget(scene, built.lights), 100.0, threshold=1e9, progress=False)
    assert d.verdict == "unclear" and not d.clusters and "no cluster" in d.summary()


def test_picture_and_command(tmp_path, capsys):
    built = scenes.room()
    scene = Scene.from_mesh(built.mesh)
    d = diagnose(scene, SimulatedTarget(scene, built.lights), 400.0, progress=False)
    render_diagnosis(scene, d, str(tmp_path / "d.png"))
    assert (tmp_path / "d.png").stat().st_size > 10_000
    # The command: a samples target, a power four times too large.
    assert main(["scene", "room", "--out", str(tmp_path / "room")]) == 0
    assert main(["simulate", str(tmp_path / "room" / "room.ply"), "--lights", str(tmp_path / "room" / "lights.json"),
                 "--out", str(tmp_path / "sim"), "--quiet"]) == 0
    capsys.readouterr()
    out = tmp_path / "diag"
    assert main(["diagnose", str(tmp_path / "room" / "room.ply"), "--target", str(tmp_path / "sim" / "samples.csv"),
                 "--power", "400", "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "standard power 400 W looks too large" in text
    assert sorted(p.name for p in out.iterdir()) == ["diagnosis.json", "diagnosis.png"]
    data = strict_json(out / "diagnosis.json")
    assert data["verdict"] == "too large" and data["power"] == 400.0 and data["clusters"]
    with pytest.raises(SystemExit):  # --power is required
        main(["diagnose", str(tmp_path / "room" / "room.ply"), "--target", str(tmp_path / "sim" / "samples.csv"),
              "--out", str(tmp_path / "x")])

"""The inverse pipeline end to end: round trips on built-in scenes, mid-air lights, bad input."""
import numpy as np
import pytest
import torch
from scipy.optimize import linear_sum_assignment

from torchlight import scenes
from torchlight.direct import texel_irradiance
from torchlight.errors import TorchlightError
from torchlight.lights import Lights
from torchlight.locate import locate
from torchlight.scene import Scene
from torchlight.targets import SimulatedTarget, Target


def match(truth: Lights, found: Lights, radius: float = 0.15):
    """One-to-one matching (Hungarian): recall, precision, and the matched distances (m)."""
    d = torch.cdist(truth.position.double(), found.position.double()).numpy()
    rows, cols = linear_sum_assignment(d)
    hits = d[rows, cols] <= radius
    return hits.sum() / len(truth), hits.sum() / max(1, len(found)), d[rows, cols][hits]


CASES = {k: v for k, v in scenes.office_light_sets().items() if k in ("1 light", "4 lights", "8 lights")}


def round_trip(truth, midair=None, **options):
    scene = Scene.from_mesh(scenes.office().mesh)  # desks and a partition wall occlude
    for z in midair or []:
        scene.add_midair_plane(z)
    target = SimulatedTarget(scene, truth)
    result = locate(scene, target, 100.0, progress=False, **options)
    E_target = target.at_texels(scene)
    E_found = texel_irradiance(scene, result.lights)
    mask = scene.atlas.mask
    rmse = float((E_found - E_target)[mask].norm() / E_target[mask].norm())
    return result, rmse


@pytest.mark.parametrize("name", list(CASES))
def test_round_trip(name):
    truth = CASES[name]
    result, rmse = round_trip(truth)
    recall, precision, errors = match(truth, result.lights)
    print(f"\n{name}: recall {recall:.0%}, precision {precision:.0%}, median {100 * np.median(errors):.2f} cm, "
          f"RMSE {100 * rmse:.2f} %, {result.timings['total']:.1f} s")
    assert recall == 1 and precision == 1
    assert np.median(errors) <= 0.02
    assert rmse <= 0.02
    # Every found light sits on the plane it names, facing along its normal.
    planes = Scene.from_mesh(scenes.office().mesh).planes
    lights = result.lights
    off_plane = ((lights.position - planes.origin[lights.plane]) * planes.normal[lights.plane]).sum(1)
    assert off_plane.abs().max() < 1e-4 and torch.allclose(lights.normal, planes.normal[lights.plane])


def test_midair_pendants():
    # Three pendants 0.7 m below the 3 m ceiling, 1.2 m apart, a mid-air plane at their height.
    truth = scenes.office_light_sets()["3 pendants"]
    result, rmse = round_trip(truth, midair=[2.3])
    recall, precision, errors = match(truth, result.lights)
    assert recall == 1 and precision == 1 and np.median(errors) <= 0.02
    assert bool(result.lights.midair.all())


def test_single_pass_is_available_and_residual_voting_beats_it():
    truth = CASES["4 lights"]
    single, _ = round_trip(truth, passes=1, refine=False)
    residual, _ = round_trip(truth)
    assert single.stats["passes"] == 1 and len(single.lights) >= 1
    assert residual.forward_error < single.forward_error


def test_result_reports_stages_and_counts():
    result, _ = round_trip(CASES["1 light"])
    for stage in ("sampling", "target lookup", "culling + contour raster", "visibility", "accumulation", "extraction",
                  "residual passes", "refinement", "total"):
        assert stage in result.timings and result.timings[stage] >= 0
    assert result.stats["rays"] == result.stats["candidates"] > 0
    stages = sum(v for k, v in result.timings.items() if k != "total")
    assert stages == pytest.approx(result.timings["total"], rel=0.05)  # the stages add up
    assert 0 < result.stats["first_pass_seconds"] < result.timings["total"]
    assert result.votes.shape == Scene.from_mesh(scenes.office().mesh).atlas.size
    assert result.lights.votes is not None and result.lights.plane is not None


class Dark(Target):
    def at(self, points, normals):
        return torch.zeros(points.shape[0])


def test_bad_input():
    scene = Scene.from_mesh(scenes.room().mesh)
    target = SimulatedTarget(scene, scenes.room().lights)
    for power in (0.0, -5.0, float("nan")):
        with pytest.raises(TorchlightError, match="power must be a positive number"):
            locate(scene, target, power)
    with pytest.raises(TorchlightError, match="target is dark everywhere"):
        locate(scene, Dark(), 100.0)
    with pytest.raises(TorchlightError, match="passes must be a positive integer"):
        locate(scene, target, 100.0, passes=0)
    with pytest.raises(TorchlightError, match="outside the scene"):
        scene.add_midair_plane(3.5)

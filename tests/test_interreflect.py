"""Interreflections in the inverse loop: round trips on targets simulated with interreflections."""
import numpy as np
import pytest

from tests.test_locate import match
from torchlight import scenes
from torchlight.interreflect import locate_interreflected
from torchlight.radiosity import simulate
from torchlight.scene import Scene


@pytest.mark.parametrize("rho", [0.5, 0.7])
@pytest.mark.parametrize("case", ["4 lights", "8 lights"])
def test_round_trip_with_interreflections(rho, case):
    truth = scenes.office_light_sets()[case]
    scene = Scene.from_mesh(scenes.office().mesh)  # desks and a partition wall occlude
    target_sim = simulate(scene, truth, bounces=8, albedo=rho, seed=1, progress=False)
    # A simulation is a target (its own gather seed, not the one locate uses).
    found = locate_interreflected(scene, target_sim, 100.0, albedo=rho, progress=False)
    recall, precision, errors = match(truth, found.lights)
    mask = scene.atlas.mask
    rmse = float((found.simulation.irradiance - target_sim.irradiance)[mask].norm() / target_sim.irradiance[mask].norm())
    print(f"\nrho {rho}, {case}: recall {recall:.0%}, precision {precision:.0%}, median {100 * np.median(errors):.2f} cm, "
          f"forward RMSE with interreflections {100 * rmse:.2f} %, passes {found.passes}")
    assert recall == 1 and precision == 1
    assert np.median(errors) <= 0.03
    assert rmse <= 0.03
    assert found.passes[0]["error_after"] is not None and found.passes[0]["error_before"] is None


def test_direct_only_voting_fails_on_interreflected_target():
    # Why the loop exists (DESIGN.md §2.7): the same target located as if it were direct light.
    from torchlight.locate import locate

    truth = scenes.office_light_sets()["4 lights"]
    scene = Scene.from_mesh(scenes.office().mesh)
    target = simulate(scene, truth, bounces=8, albedo=0.5, seed=1, progress=False)
    naive = locate(scene, target, 100.0, progress=False)
    recall, precision, _ = match(truth, naive.lights)
    assert recall < 1 or precision < 1

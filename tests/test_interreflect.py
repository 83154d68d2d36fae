"""Interreflections in the inverse loop: round trips on targets simulated with interreflections."""
import numpy as np
import pytest

from tests.test_locate import match
from torchlight.scene import scenes
from torchlight.inverse.interreflect import locate_interreflected
from torchlight.forward.radiosity import simulate
from torchlight.scene import Scene


@pytest.mark.parametrize("power", [100.0, None], ids=["power 100", "power unknown"])
@pytest.mark.parametrize("rho", [0.5, 0.7])
@pytest.mark.parametrize("case", ["4 lights", "8 lights"])
def test_round_trip_with_interreflections(rho, case, power):
    truth = scenes.office_light_sets()[case]  # 100 W lights
    scene = Scene.from_mesh(scenes.office().mesh)  # desks and a partition wall occlude
    target_sim = simulate(scene, truth, bounces=8, albedo=rho, seed=1, progress=False)
    # A simulation is a target (its own gather seed, not the one locate uses).
    found = locate_interreflected(scene, target_sim, power, albedo=rho, bounces=8, progress=False)
    recall, precision, errors = match(truth, found.lights)
    mask = scene.atlas.mask
    rmse = float((found.simulation.irradiance - target_sim.irradiance)[mask].norm() / target_sim.irradiance[mask].norm())
    chosen = found.power_choice["power"] if power is None else power
    print(f"\nrho {rho}, {case}, standard power {chosen:.1f} W: recall {recall:.0%}, precision {precision:.0%}, "
          f"median {100 * np.median(errors):.2f} cm, forward RMSE with interreflections {100 * rmse:.2f} %, "
          f"powers {found.lights.power.round().tolist()}, passes {found.passes}")
    assert recall == 1 and precision == 1
    assert np.median(errors) <= 0.03
    assert rmse <= 0.03
    assert found.passes[0]["error_after"] is not None and found.passes[0]["error_before"] is None
    assert abs(chosen / 100.0 - 1) <= 0.15


def test_indirect_estimate_of_a_truncated_target():
    # A target of N bounces: the light-free estimate must hold N bounces too, not all of them (against the
    # solver's own indirect part, from the same lights).
    from torchlight.forward.radiosity import indirect_of_irradiance

    truth = scenes.office_light_sets()["4 lights"]
    scene = Scene.from_mesh(scenes.office().mesh)
    mask = scene.atlas.mask
    for bounces in (1, 2, 8):
        sim = simulate(scene, truth, bounces=bounces, albedo=0.7, tolerance=0.0, rays_per_patch=1024, progress=False)
        estimate = indirect_of_irradiance(scene, sim.irradiance, 0.7, bounces=bounces, rays_per_patch=1024, seed=3)
        everything = indirect_of_irradiance(scene, sim.irradiance, 0.7, bounces=None, rays_per_patch=1024, seed=3)
        total = float(sim.indirect[mask].sum())
        ratio, all_ratio = float(estimate.indirect[mask].sum()) / total, float(everything.indirect[mask].sum()) / total
        print(f"\n{bounces} bounces: estimate / solver {ratio:.4f}; one gather of rho E (all bounces) {all_ratio:.4f}")
        assert abs(ratio - 1) <= 0.01
        assert all_ratio > 1 + 0.3 * 0.7 ** (bounces + 1)  # the next bounce, which the target does not hold


def test_direct_only_voting_fails_on_interreflected_target():
    # Why the loop exists (DESIGN.md §2.7): the same target located as if it were direct light.
    from torchlight.inverse.locate import locate

    truth = scenes.office_light_sets()["4 lights"]
    scene = Scene.from_mesh(scenes.office().mesh)
    target = simulate(scene, truth, bounces=8, albedo=0.5, seed=1, progress=False)
    naive = locate(scene, target, 100.0, progress=False)
    recall, precision, _ = match(truth, naive.lights)
    # The interreflected light is explained by extra dim lights (17 for 4 when measured), and still poorly.
    assert len(naive.lights) >= 2 * len(truth) and precision < 0.5 and naive.forward_error > 0.05

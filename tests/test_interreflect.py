"""Interreflections in the inverse loop: round trips on targets simulated with interreflections, paint
read as total light, and the solver's per-light columns and shared gather rays."""
from dataclasses import replace

import numpy as np
import pytest
import torch

from tests.matching import match
from torchlight.examples import scenes
from torchlight.inverse.interreflect import INDIRECT_NOISE, locate_interreflected
from torchlight.forward.radiosity import simulate
from torchlight.scene import Scene


# Half of the 2 x 2 x 2 grid of lights, albedo and power (each level of each twice, each pair of levels
# once): the whole grid took 175 s of CI's 20 minutes, and its other half passed wherever these did.
@pytest.mark.parametrize("case, rho, power", [("4 lights", 0.5, None), ("4 lights", 0.7, 100.0),
                                              ("8 lights", 0.5, 100.0), ("8 lights", 0.7, None)],
                         ids=["4 lights-0.5-power unknown", "4 lights-0.7-power 100", "8 lights-0.5-power 100",
                              "8 lights-0.7-power unknown"])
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
    # Why the loop exists (docs/how-it-works.md, "Interreflections"): the same target located as if it were direct light.
    from torchlight.inverse.locate import locate

    truth = scenes.office_light_sets()["4 lights"]
    scene = Scene.from_mesh(scenes.office().mesh)
    target = simulate(scene, truth, bounces=8, albedo=0.5, seed=1, progress=False)
    naive = locate(scene, target, 100.0, progress=False)
    recall, precision, _ = match(truth, naive.lights)
    # The interreflected light is explained by extra dim lights (17 for 4 when measured), and still poorly.
    assert len(naive.lights) >= 2 * len(truth) and precision < 0.5 and naive.forward_error > 0.05


def test_simulate_with_a_gather_made_before_is_the_same_to_the_bit():
    from torchlight.forward.radiosity import make_gather

    truth = scenes.room().lights
    scene = Scene.from_mesh(scenes.room().mesh)
    alone = simulate(scene, truth, bounces=8, albedo=0.5, progress=False)
    shared = simulate(scene, truth, bounces=8, albedo=0.5, progress=False, gather=make_gather(scene, 0.5))
    assert torch.equal(alone.irradiance, shared.irradiance) and alone.energy == shared.energy


def test_light_columns_weigh_into_the_simulation_of_the_set():
    # Radiosity is linear in the light: each light's column at unit power, weighed by the powers, is the
    # set's own simulation (up to where each solve stops bouncing).
    from torchlight.forward.radiosity import light_columns

    truth = scenes.office_light_sets()["4 lights"]
    truth.power = torch.tensor([40.0, 100.0, 160.0, 70.0])
    scene = Scene.from_mesh(scenes.office().mesh)
    _, points, normals = scene.texel_points()
    pick = torch.randperm(len(points), generator=torch.Generator().manual_seed(0))[:3000]
    points, normals = points[pick], normals[pick]
    columns = light_columns(scene, truth, points, normals, bounces=8, albedo=0.6)
    whole = simulate(scene, truth, bounces=8, albedo=0.6, progress=False).at(points, normals)
    assert columns.shape == (3000, 4) and bool((columns >= 0).all())
    error = float((columns @ truth.power - whole).norm() / whole.norm())
    assert error <= 2e-3, error


def test_painted_intent_with_interreflections_gets_the_dense_optimum():
    # Paint read as total light (an albedo given): the lights' powers are fitted to the total, so the outer
    # passes do not swing between too much light and too little (before: 73 %, 63 %, 66 %, 58 % with
    # 1-5 lights). Against every place of a 0.8 m grid on the mount, each light simulated alone with
    # interreflections (simulate itself, on one set of gather rays: the test above shows that is the same
    # to the bit) and powers by the intent's least squares, in the same run.
    from dataclasses import replace

    from torchlight.forward.radiosity import make_gather
    from torchlight.examples.specs import SPECS
    from torchlight.intent.paint import PaintSpec
    from torchlight.inverse.baseline import grid_candidates
    from torchlight.inverse.interreflect import forward_error
    from torchlight.inverse.problem import prepare
    from torchlight.inverse.powers import intent_powers

    spec = SPECS["accent"]
    scene = Scene.from_mesh(scenes.get(spec["scene"]).mesh)
    target = PaintSpec(scene, {k: v for k, v in spec.items() if k != "scene"}, where="accent")
    found = locate_interreflected(scene, target, albedo=0.5, bounces=8, progress=False)
    fit = prepare(scene, target).fit
    error = forward_error(simulate(scene, found.lights, bounces=8, albedo=0.5, progress=False), fit)

    grid = grid_candidates(scene, prepare(scene, target).mount, 0.8)
    unit = replace(grid, power=torch.ones_like(grid.power))
    gather = make_gather(scene, 0.5)
    columns = torch.stack([simulate(scene, unit.subset(torch.tensor([k])), bounces=8, albedo=0.5, progress=False,
                                    gather=gather).at(fit.position, fit.normal) for k in range(len(grid))], 1)
    dense = fit.intent.relative_error(columns @ intent_powers(columns, fit.intent, fit.area), fit.area)
    errors = [p["error_after"] for p in found.passes]
    print(f"\naccent, albedo 0.5: {len(found.lights)} lights, {100 * error:.1f} % with interreflections; "
          f"dense ({len(grid)} places) {100 * dense:.1f} %; passes {[round(100 * e, 1) for e in errors]}")
    assert error <= 1.1 * dense
    assert max(errors) <= 1.2 * min(errors)  # no swing


def test_params_and_keywords_are_one_run():
    # locate_interreflected(params=...) is the keywords' run: a power in params is the run's power, an
    # explicit power wins over it, and the loop's completion threshold is its own unless one is given.
    from torchlight.inverse.params import LocateParams

    built = scenes.room()
    scene = Scene.from_mesh(built.mesh)
    target = simulate(scene, built.lights, bounces=2, albedo=0.5, seed=1, progress=False)
    common = dict(albedo=0.5, bounces=2, outer_passes=1, progress=False)
    by_keywords = locate_interreflected(scene, target, 100.0, seed=2, **common)
    by_params = locate_interreflected(scene, target, params=LocateParams(power=100.0, seed=2), **common)
    overridden = locate_interreflected(scene, target, 100.0, params=LocateParams(power=50.0, seed=2), **common)
    for found in (by_params, overridden):
        assert torch.equal(found.lights.position, by_keywords.lights.position)
        assert torch.equal(found.lights.power, by_keywords.lights.power)
        assert found.result.params == by_keywords.result.params
    assert by_keywords.result.params.power == 100.0 and by_keywords.result.params.seed == 2
    assert by_keywords.result.params.complete_exact_above == INDIRECT_NOISE


def test_total_columns_calibrated_on_one_set_give_another_sets_light():
    # The painted loop's model of each light's total light: its direct light at the points plus the gather's
    # linear operator read there, scaled point by point to a full simulation of the lights of the pass. On
    # that set it gives the simulation's light exactly (the scale is the ratio); on the same lights at other
    # powers (another mix of their light at every point) it stays close to that set's own simulation, and
    # closer than the operator alone, which misses the final gather near joints.
    from torchlight.forward.radiosity import make_gather
    from torchlight.forward.transport import Transport
    from torchlight.inverse.interreflect import AT_TEXELS, TotalColumns
    from torchlight.inverse.sampling import VotePoints

    truth = scenes.office_light_sets()["4 lights"]
    scene = Scene.from_mesh(scenes.office().mesh)
    _, centre, normal = scene.texel_points()
    pick = torch.randperm(len(centre), generator=torch.Generator().manual_seed(0))[:3000]
    points = VotePoints(centre[pick], normal[pick], torch.zeros(3000, dtype=torch.int64), torch.zeros(3000), 1.0)
    gather = make_gather(scene, 0.6)
    total = TotalColumns(scene, Transport.of(scene, gather), points, samples_per_side=3, bounces=8)

    def simulated(lights):  # the set's direct light as the columns take it, its interreflected light as simulated
        sim = simulate(scene, lights, bounces=8, albedo=0.6, progress=False, gather=gather)
        indirect = sim.indirect_at_surface(points.position, points.normal, rays=AT_TEXELS)
        return points.light_of(scene, lights).sum(1).double() + indirect.double(), sim

    def error(lights):
        reference, _ = simulated(lights)
        return float((total(lights).double() @ lights.power.double() - reference).norm() / reference.norm())

    other = replace(truth, power=torch.tensor([40.0, 100.0, 160.0, 70.0]))
    alone = error(other)
    total.calibrate(simulated(truth)[1])
    assert error(truth) <= 1e-4
    calibrated = error(other)
    print(f"\nthe other powers' light: operator alone {100 * alone:.2f} %, calibrated on the first set "
          f"{100 * calibrated:.2f} % relative RMSE at 3000 texels")
    assert calibrated <= 0.5 * alone and calibrated <= 0.01


@pytest.mark.parametrize("fixed", [{"layout": "array"}, {"snap": 0.6}])
def test_a_painted_intents_lights_that_must_stay_are_not_moved_by_a_warm_pass(fixed):
    # A warm pass refines the lights of the pass before, but not a regular array's nor lights on modules:
    # theirs only fits the powers again (no light moves between passes).
    from torchlight.examples.specs import SPECS
    from torchlight.intent.paint import PaintSpec

    spec = SPECS["accent"]
    scene = Scene.from_mesh(scenes.get(spec["scene"]).mesh)
    target = PaintSpec(scene, {k: v for k, v in spec.items() if k != "scene"}, where="accent")
    found = locate_interreflected(scene, target, albedo=0.5, bounces=8, progress=False, **fixed)
    assert len(found.passes) >= 2
    assert all(p["moved_m"] in (None, 0.0) for p in found.passes), found.passes

"""`locate` on painted intents, with no power given: the office of the issue (ceiling lights only,
painted error <= 36 %) for several seeds, a painted intent against the dense-grid + NNLS optimum and the
greedy knee computed in the same run, a light budget, ceiling modules, and the report of what each
light buys. Errors are measured here, by the forward model at every painted texel."""
import pytest
import torch

from torchlight.forward.direct import irradiance
from torchlight.examples.specs import SPECS
from torchlight.intent.paint import PaintSpec
from torchlight.inverse.baseline import candidate_columns, dense, greedy, grid_candidates
from torchlight.inverse.locate import locate
from torchlight.inverse.mounts import make_mount
from torchlight.inverse.params import LocateParams
from torchlight.inverse.sampling import texel_points
from torchlight.inverse.snap import module_centres
from torchlight.inverse.standard_power import choose_power
from torchlight.examples import scenes
from torchlight.scene import Scene


def painted(name):
    spec = SPECS[name]
    scene = Scene.from_mesh(scenes.get(spec["scene"]).mesh)
    target = PaintSpec(scene, {k: v for k, v in spec.items() if k not in ("scene", "midair")}, where=name)
    return scene, target, texel_points(scene, target, painted_only=True)


@pytest.fixture(scope="module")
def office():
    return painted("office")


def error_of(scene, fit, lights) -> float:
    model = irradiance(fit.position, fit.normal, lights, scene=scene, progress=False)
    return fit.intent.relative_error(model, fit.area)


@pytest.mark.parametrize("seed", [0, 3, 7])
def test_office_painted_gets_ceiling_lights_within_36_percent(office, seed):
    scene, target, fit = office
    result = locate(scene, target, progress=False, seed=seed)
    assert len(result.lights) >= 4
    assert torch.all(result.lights.normal[:, 2] < -0.99), result.lights.position  # facing down: on the ceiling
    assert torch.all((result.lights.position[:, 2] - 3.0).abs() < 1e-4)
    assert error_of(scene, fit, result.lights) <= 0.36
    # What each light buys is measured, and every one buys something.
    gains = result.completion.gains
    assert len(gains) == len(result.lights) and min(gains) > 0
    # The timings are the whole run's (the sweep's other runs and the completion in it), not the chosen
    # run's alone: the stages add up to the total.
    t = result.timings
    assert t["power sweep"] > 0 and t["completion"] > 0
    assert sum(v for k, v in t.items() if k != "total") == pytest.approx(t["total"], rel=1e-6)
    assert t["total"] > t["completion"] + t["power sweep"]


def test_painted_intent_against_the_dense_optimum_and_greedy_knee():
    scene, target, fit = painted("contradictory")
    mount = make_mount(scene)
    candidates = grid_candidates(scene, mount)
    columns = candidate_columns(scene, fit, candidates)
    best = dense(fit, candidates, columns)
    knee = greedy(fit, candidates, columns, stop_error=1.05 * best.error)
    for seed in (0, 1):
        result = locate(scene, target, progress=False, seed=seed)
        assert error_of(scene, fit, result.lights) <= 1.1 * best.error
        assert len(result.lights) <= 2 * len(knee.lights)


@pytest.fixture(scope="module")
def office_under_a_short_stack():
    """The office painted as in its spec, a mid-air stack from 2.0 to 2.6 m, and the dense baseline's
    error with lights on that stack only."""
    spec = SPECS["office"]
    scene = Scene.from_mesh(scenes.get(spec["scene"]).mesh)
    scene.add_midair_stack(2.0, 2.6, 0.2)
    target = PaintSpec(scene, {k: v for k, v in spec.items() if k != "scene"}, where="office")
    fit = texel_points(scene, target, painted_only=True)
    candidates = grid_candidates(scene, make_mount(scene, ["midair"]))
    return scene, target, fit, dense(fit, candidates, candidate_columns(scene, fit, candidates))


@pytest.mark.parametrize("seed", [0, 4])
def test_pendants_of_a_short_stack_over_painted_desks(office_under_a_short_stack, seed):
    # Pendants between 2.0 and 2.6 m over the office's painted desks and floor, nothing else allowed. Paint
    # has no focus: the votes fall from the stack's lowest slice to its highest, where a light's would peak
    # inside the stack, and the run found no light at any power. Against the dense grid on the same mount.
    scene, target, fit, best = office_under_a_short_stack
    result = locate(scene, target, progress=False, seed=seed, mounts=("midair",))
    height = result.lights.position[:, 2]
    assert len(result.lights) >= 4 and bool(result.lights.midair.all())
    assert bool(((height >= 2.0 - 1e-4) & (height <= 2.6 + 1e-4)).all()), height
    assert error_of(scene, fit, result.lights) <= 1.1 * best.error


def test_light_budget(office):
    scene, target, fit = office
    result = locate(scene, target, progress=False, max_lights=4)
    assert 1 <= len(result.lights) <= 4
    mount = make_mount(scene)
    candidates = grid_candidates(scene, mount)
    columns = candidate_columns(scene, fit, candidates)
    four = greedy(fit, candidates, columns, stop_error=0.0, max_lights=4)
    assert error_of(scene, fit, result.lights) <= 1.1 * four.error


def test_snap_puts_lights_on_module_centres(office):
    scene, target, fit = office
    result = locate(scene, target, progress=False, snap=0.6)
    lights = result.lights
    assert len(lights) >= 4
    assert torch.allclose(module_centres(scene, lights, 0.6), lights.position, atol=1e-4)
    assert error_of(scene, fit, lights) <= 0.40  # modules cost a little of the free optimum


@pytest.mark.parametrize("name", ["contradictory", "corridor", "teaser"])
def test_decisions_are_judged_on_a_share_that_stands_for_every_plane(name):
    """The completion decides on a share of the painted texels: every plane keeps its area (a one-texel
    strip of wall included), and a set of lights' error there, powers fitted, is its error at every
    texel within 3 %. A stride over all texels fails it on contradictory (a one-texel strip of wall
    skipped) and the corridor, a regular sub-lattice on the corridor (-17 %: it aliases with regular walls)."""
    from torchlight.inverse.complete import DECISION_POINTS
    from torchlight.inverse.sampling import decision_points
    from torchlight.inverse.lightset import standard_lights
    from torchlight.inverse.powers import intent_powers

    scene, target, fit = painted(name)
    decide = decision_points(scene, fit, DECISION_POINTS)
    assert len(decide) <= 1.1 * DECISION_POINTS < len(fit)
    planes = torch.unique(fit.plane)
    assert torch.equal(torch.unique(decide.plane), planes)
    for p in planes.tolist():
        whole, share = float(fit.area[fit.plane == p].sum()), float(decide.area[decide.plane == p].sum())
        assert abs(share - whole) <= 1e-5 * whole
    # Lights on a 1.5 m grid under the ceiling, powers fitted at every texel.
    (x0, y0, _), (x1, y1, z1) = scene.mesh.vertices.min(0), scene.mesh.vertices.max(0)
    xs, ys = torch.arange(float(x0) + 0.75, float(x1), 1.5), torch.arange(float(y0) + 0.75, float(y1), 1.5)
    position = torch.stack(torch.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2)
    position = torch.cat([position, torch.full((len(position), 1), float(z1) - 1e-3)], 1).float()
    ceiling = int(torch.argmin(scene.planes.normal[:, 2]))  # facing down
    lights = standard_lights(scene, position, torch.full((len(position),), ceiling), 1.0, 0.2)
    columns = irradiance(fit.position, fit.normal, lights, scene=scene, per_light=True, progress=False)
    model = columns @ intent_powers(columns, fit.intent, fit.area)
    kept = torch.cdist(decide.position, fit.position).argmin(1)  # the decision points among the texels
    assert torch.equal(fit.position[kept], decide.position)
    errors = fit.intent.relative_error(model, fit.area), decide.intent.relative_error(model[kept], decide.area)
    assert abs(errors[1] - errors[0]) <= 0.03 * errors[0], errors


@pytest.mark.parametrize("seed", [1, 2])
def test_a_painted_sweep_ends_at_its_first_run_that_does_not_improve(seed):
    # The gallery at these seeds: the second run does not improve on the first. A sweep that waits for a
    # second such run (the rule for targets made by known lights), computed here too, runs a third power
    # and still chooses the first: the same power, lights and error, one run fewer.
    scene, target, fit = painted("gallery")
    choice = choose_power(scene, target, LocateParams(seed=seed), progress=False)
    patient = choose_power(scene, target, LocateParams(seed=seed), progress=False, painted_patience=2)
    errors = [r["forward_error"] for r in choice.sweep]
    for k in range(1, len(errors) - 1):  # every run but the last improves on the best before it
        assert errors[k] <= 0.8 * min(errors[:k]) - 0.002
    assert len(choice.sweep) < len(patient.sweep)
    assert choice.power == patient.power and len(choice.result.lights) == len(patient.result.lights)
    torch.testing.assert_close(choice.result.lights.position, patient.result.lights.position)
    assert error_of(scene, fit, choice.result.lights) == pytest.approx(error_of(scene, fit, patient.result.lights))

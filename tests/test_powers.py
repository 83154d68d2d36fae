"""Lights of different power and an unknown standard power: fitting, merging, sweeping, round trips."""
import numpy as np
import pytest
import torch
from scipy.optimize import lsq_linear, nnls

from tests.matching import match, power_errors
from torchlight.examples import scenes
from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.inverse.locate import locate
from torchlight.inverse.params import LocateParams
from torchlight.inverse.refine import merge_close_lights, refine_positions
from torchlight.intent.intent import Intent
from torchlight.inverse import powers
from torchlight.inverse.powers import nonnegative_least_squares
from torchlight.scene import Scene
from torchlight.inverse.standard_power import choose_power
from torchlight.forward.simulated import SimulatedTarget


@pytest.mark.parametrize("seed", range(6))
def test_nnls_matches_scipy(seed):
    g = torch.Generator().manual_seed(seed)
    columns = torch.rand(200, 7, generator=g, dtype=torch.float64)
    columns[:, 3] = columns[:, 2] + 1e-3 * columns[:, 3]  # two nearly equal columns, like two close lights
    target = columns @ torch.tensor([1.0, 0.0, 2.0, 0.5, 0.0, 3.0, 0.2], dtype=torch.float64)
    target += 0.3 * torch.randn(200, generator=g, dtype=torch.float64)
    ours = nonnegative_least_squares(columns, target).numpy()
    theirs, _ = nnls(columns.numpy(), target.numpy())
    assert (ours >= 0).all()
    # Same optimum (the residual norm; the point itself is ill-conditioned along the near-equal pair).
    assert np.linalg.norm(columns.numpy() @ ours - target.numpy()) == pytest.approx(
        np.linalg.norm(columns.numpy() @ theirs - target.numpy()), rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_powers_within_a_dimming_range_match_scipy(seed):
    """A dimmable product's powers: the intent's least squares with every power in [lower, upper], from
    no guess and from one, against scipy's bounded least squares; pinned (lower = upper) is exact."""
    g = torch.Generator().manual_seed(seed)
    lights = 2 + seed
    columns = torch.rand(120, lights, generator=g, dtype=torch.float64).pow(2)
    truth = 2 * torch.rand(lights, generator=g, dtype=torch.float64)
    target = columns @ truth + 0.3 * torch.randn(120, generator=g, dtype=torch.float64)
    intent, area = Intent.exact(target.float()), torch.ones(120, dtype=torch.float64)
    lower, upper = 0.5, (1.5 if seed % 2 else None)
    theirs = lsq_linear(columns.numpy(), target.numpy(), bounds=(lower, np.inf if upper is None else upper), tol=1e-12).x
    best = np.linalg.norm(columns.numpy() @ theirs - target.numpy())
    for start in (None, 2 * torch.rand(lights, generator=g, dtype=torch.float64)):
        ours = powers.intent_powers(columns, intent, area, lower=lower, upper=upper, start=start).numpy()
        assert (ours >= lower).all() and (upper is None or (ours <= upper).all())
        assert np.linalg.norm(columns.numpy() @ ours - target.numpy()) == pytest.approx(best, rel=1e-9)
    pinned = powers.intent_powers(columns, intent, area, lower=1.25, upper=1.25)
    assert torch.equal(pinned, torch.full((lights,), 1.25, dtype=torch.float64))


@pytest.mark.parametrize("seed", range(6))
def test_nnls_from_a_guess_reaches_the_same_optimum(seed):
    # A guess (the powers before a light was added or removed: some zero, some off) changes where the active
    # set starts, not where it ends: scipy's optimum, with and without an upper bound.
    g = torch.Generator().manual_seed(200 + seed)
    columns = torch.rand(150, 9, generator=g, dtype=torch.float64)
    target = columns @ torch.tensor([1.0, 0.0, 2.0, 0.5, 0.0, 3.0, 0.2, 0.0, 1.2], dtype=torch.float64)
    target += 0.3 * torch.randn(150, generator=g, dtype=torch.float64)
    guess = 2 * torch.rand(9, generator=g, dtype=torch.float64) * (torch.rand(9, generator=g) > 0.4)
    theirs, _ = nnls(columns.numpy(), target.numpy())
    ours = nonnegative_least_squares(columns, target, start=guess).numpy()
    assert (ours >= 0).all()
    np.testing.assert_allclose(ours, theirs, atol=1e-8)
    bounded = nonnegative_least_squares(columns, target, upper=1.0, start=guess).numpy()
    np.testing.assert_allclose(bounded, lsq_linear(columns.numpy(), target.numpy(), bounds=(0, 1)).x, atol=1e-6)


@pytest.mark.parametrize("seed", range(3))
def test_nnls_with_hundreds_of_lights_in_its_support_matches_scipy(seed):
    # The completion's reach: thousands of grid places, hundreds of them lit. The active set's gradient
    # reads only the rows of lights that have been in the support (some leave it and come back), and its
    # solves grow a Cholesky factor (made afresh when lights leave; solved afresh where two lights stand
    # in one place); the optimum is scipy's, from nothing and from a guess.
    g = torch.Generator().manual_seed(300 + seed)
    columns = torch.rand(600, 400, generator=g, dtype=torch.float64).pow(4)  # each lights some points most
    columns[:, 1] = columns[:, 0]  # two lights in one place
    truth = 3 * torch.rand(400, generator=g, dtype=torch.float64) * (torch.rand(400, generator=g) > 0.5)
    target = columns @ truth + 0.5 * torch.randn(600, generator=g, dtype=torch.float64)
    theirs, _ = nnls(columns.numpy(), target.numpy(), maxiter=10_000)
    best = np.linalg.norm(columns.numpy() @ theirs - target.numpy())
    guess = truth * (torch.rand(400, generator=g, dtype=torch.float64) > 0.3)
    guess[:2] = 1.0  # the two in one place start passive together
    for start in (None, guess):
        ours = nonnegative_least_squares(columns, target, start=start).numpy()
        assert (ours >= 0).all() and (ours > 0).sum() > 100
        assert np.linalg.norm(columns.numpy() @ ours - target.numpy()) == pytest.approx(best, rel=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_a_large_intent_fit_updates_its_normal_equations_to_the_same_powers(seed, monkeypatch):
    # A painted intent's fit over a grid of places: levels on some points, floors and ceilings on others,
    # so the bounds that bind change from one linearisation to the next. Its normal equations are formed
    # from the points that weigh something and then updated where weights change; the same fit solved as
    # a small one is (from every point, afresh at every linearisation and step) gives the same powers.
    g = torch.Generator().manual_seed(400 + seed)
    columns = torch.rand(900, 160, generator=g, dtype=torch.float64).pow(6).float()
    made_by = torch.rand(160, generator=g, dtype=torch.float64) * (torch.rand(160, generator=g) > 0.7)
    target = columns.double() @ made_by
    kind = torch.randint(0, 3, (900,), generator=g)
    nan = torch.full((900,), float("nan"))
    intent = Intent(torch.where(kind == 0, target.float(), nan), torch.where(kind == 1, 1.3 * target.float(), nan),
                    torch.where(kind == 2, 0.6 * target.float(), nan), torch.ones(900))
    area = torch.rand(900, generator=g, dtype=torch.float64) + 0.5
    made = []
    real = powers._normal_equations
    monkeypatch.setattr(powers, "_normal_equations", lambda *a: made.append(a[3] is not None) or real(*a))
    large = powers.intent_powers(columns, intent, area)
    monkeypatch.setattr(powers, "LARGE_FIT", 10 ** 9)
    small = powers.intent_powers(columns, intent, area)
    assert sum(made) >= 2  # linearised again, more than once
    assert int((large > 0).sum()) > 20
    torch.testing.assert_close(large, small, rtol=1e-5, atol=1e-7 * float(small.max()))


@pytest.mark.parametrize("seed", range(4))
def test_bounded_fit_matches_scipy(seed):
    g = torch.Generator().manual_seed(100 + seed)
    columns = torch.rand(300, 5, generator=g, dtype=torch.float64)
    target = columns @ torch.tensor([2.0, 0.5, 0.0, 1.5, 0.8], dtype=torch.float64)
    ours = nonnegative_least_squares(columns, target, upper=1.0).numpy()
    theirs = lsq_linear(columns.numpy(), target.numpy(), bounds=(0, 1)).x
    assert ((ours >= 0) & (ours <= 1)).all()
    np.testing.assert_allclose(ours, theirs, atol=1e-6)


def test_merge_close_lights_sums_power_at_weighted_mean():
    lights = Lights.create([[0, 0, 3], [0.2, 0, 3], [2, 0, 3]], [0, 0, -1], [100.0, 300.0, 50.0],
                           plane=torch.tensor([5, 5, 5]), votes=torch.zeros(3), midair=torch.zeros(3, dtype=torch.bool))
    merged = merge_close_lights(lights, 0.3)
    assert len(merged) == 2
    torch.testing.assert_close(merged.power, torch.tensor([400.0, 50.0]))
    torch.testing.assert_close(merged.position[0], torch.tensor([0.15, 0.0, 3.0]))
    other_plane = Lights.create(lights.position[:2], [0, 0, -1], 100.0, plane=torch.tensor([5, 6]))
    assert len(merge_close_lights(other_plane, 0.3)) == 2  # never across planes


def test_refinement_recovers_power_and_position():
    truth = scenes.office_light_sets()["mixed powers"]
    scene = Scene.from_mesh(scenes.office().mesh)
    points, normals = scene.texel_points()[1:]
    values = SimulatedTarget(scene, truth).at(points, normals)
    plane = torch.full((len(truth),), int(torch.argmax(scene.planes.origin[:, 2] * (scene.planes.normal[:, 2] < -0.9))))
    start = Lights(truth.position + torch.tensor([0.12, -0.08, 0.0]), truth.normal, torch.full((3,), 100.0),
                   truth.size, plane=plane)
    fixed = refine_positions(scene, points, normals, values, start)
    fitted = refine_positions(scene, points, normals, values, start, fit_power=True)
    # Visibility is held at the start positions (14 cm off): a second round, as locate runs, uses the new ones.
    fitted = refine_positions(scene, points, normals, values, fitted, fit_power=True)
    torch.testing.assert_close(fixed.power, start.power)  # without fit_power the power is held
    torch.testing.assert_close(fitted.power, truth.power, rtol=0.01, atol=0)
    assert float((fitted.position - truth.position).norm(dim=1).max()) < 0.01


@pytest.mark.parametrize("case", ["mixed powers", "6 mixed powers"])
@pytest.mark.parametrize("power", [100.0, None])
def test_mixed_powers_round_trip(case, power):
    truth = scenes.office_light_sets()[case]  # 50, 100 and 200 W lights, desks and a partition occlude
    scene = Scene.from_mesh(scenes.office().mesh)
    result = locate(scene, SimulatedTarget(scene, truth), power, progress=False)
    recall, precision, errors = match(truth, result.lights)
    power_error = power_errors(truth, result.lights)
    chosen = result.power_choice["power"] if power is None else power
    print(f"\n{case}, standard power {chosen:.1f} W: recall {recall:.0%}, precision {precision:.0%}, "
          f"largest error {100 * errors.max():.1f} cm, powers {result.lights.power.round().tolist()}, "
          f"largest power error {100 * power_error.max():.1f} %")
    assert recall == 1 and precision == 1  # positions within 15 cm, no extra lights
    assert power_error.max() <= 0.10


# Vote-point seeds where earlier rules missed (scripts/round_trip_seeds.py): the 50 W wall light never
# found and the set left at 12.6 % error, not completed; the sweep stopped at 199 W on four merged lights.
@pytest.mark.parametrize("case,power,seed", [("6 mixed powers", 100.0, 1), ("6 mixed powers", None, 3),
                                             ("8 lights", None, 2)])
def test_round_trip_at_seeds_that_once_missed(case, power, seed):
    truth = scenes.office_light_sets()[case]
    scene = Scene.from_mesh(scenes.office().mesh)
    result = locate(scene, SimulatedTarget(scene, truth), power, progress=False, seed=seed)
    recall, precision, errors = match(truth, result.lights)
    assert recall == 1 and precision == 1 and np.median(errors) <= 0.02
    assert power_errors(truth, result.lights).max() <= 0.10


def test_same_power_keeps_the_standard_power():
    truth = scenes.office_light_sets()["mixed powers"]
    scene = Scene.from_mesh(scenes.office().mesh)
    target = SimulatedTarget(scene, truth)
    same = locate(scene, target, 100.0, fit_power=False, progress=False)
    assert torch.all(same.lights.power == 100.0)
    # One standard power cannot give lights of 50, 100 and 200 lm: against the same run with powers
    # fitted (the baseline, which meets the target), its lights explain it poorly.
    fitted = locate(scene, target, 100.0, progress=False)
    assert match(truth, fitted.lights)[:2] == (1, 1) and fitted.forward_error < 0.01
    assert same.forward_error > 0.05 and match(truth, same.lights)[0] < 1


@pytest.mark.parametrize("case", ["1 light", "4 lights", "8 lights", "3 pendants"])
def test_unknown_power_round_trip(case):
    truth = scenes.office_light_sets()[case]
    scene = Scene.from_mesh(scenes.office().mesh)
    if case == "3 pendants":
        scene.add_midair_plane(2.3)
    choice = choose_power(scene, SimulatedTarget(scene, truth), progress=False)
    recall, precision, errors = match(truth, choice.result.lights)
    print(f"\n{case}: chosen {choice.power:.1f} W of 100 W (received {choice.received:.0f} W), sweep "
          + ", ".join(f"{r['power']:.0f} W: {r['lights']} lights {100 * r['forward_error']:.2f} %" for r in choice.sweep))
    assert recall == 1 and precision == 1
    assert abs(choice.power / 100.0 - 1) <= 0.15
    assert choice.result.power_choice["power"] == choice.power
    # The first run is one light carrying all the received flux (the lights' total: a target made by known
    # lights), at least what one light needs to reach 90 % of the lit points; the sweep halves from there.
    assert choice.sweep[0]["power"] == pytest.approx(choice.start)
    assert choice.start == pytest.approx(max(choice.received, choice.one_light_power))


def test_choose_power_bad_input():
    scene = Scene.from_mesh(scenes.room().mesh)
    dark = SimulatedTarget(scene, Lights.create([[3.0, 2.0, 3.0]], [0, 0, -1], 0.0))
    with pytest.raises(TorchlightError, match="dark everywhere"):
        choose_power(scene, dark, progress=False)
    lit = SimulatedTarget(scene, scenes.room().lights)
    with pytest.raises(TorchlightError, match="chooses the power"):
        choose_power(scene, lit, LocateParams(power=100.0), progress=False)

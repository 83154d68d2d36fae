"""The intent type: penalty, its linearisation, residual sign, vote levels, the fitted powers (against
scipy's bounded minimiser of the same penalty) and the report's region numbers (against sums by hand)."""
import math

import numpy as np
import pytest
import torch

from torchlight.errors import TorchlightError
from torchlight.intent.intent import Intent, check_intent
from torchlight.intent.report import make_report, regions_of
from torchlight.inverse.powers import intent_powers

NAN = float("nan")


def mixed_intent():
    """Five points: a level, a minimum, a maximum, a range, unpainted."""
    return Intent(level=torch.tensor([100.0, NAN, NAN, NAN, NAN]), lower=torch.tensor([NAN, 50.0, NAN, 20.0, NAN]),
                  upper=torch.tensor([NAN, NAN, 30.0, 40.0, NAN]), weight=torch.tensor([1.0, 2.0, 1.0, 1.0, 1.0]))


def test_penalty_is_squared_error_and_squared_hinges():
    intent = mixed_intent()
    model = torch.tensor([90.0, 40.0, 35.0, 10.0, 1e6])
    expected = [1 * 10 ** 2, 2 * 10 ** 2, 1 * 5 ** 2, 1 * 10 ** 2, 0.0]
    assert intent.penalty(model).tolist() == pytest.approx(expected)
    # Bounds that hold cost nothing.
    assert intent.penalty(torch.tensor([100.0, 60.0, 20.0, 30.0, 0.0])).tolist() == pytest.approx([0.0] * 5)
    assert intent.painted.tolist() == [True, True, True, True, False]
    assert intent.weight[4] == 0  # nothing painted: weight 0 whatever was given


def test_deviation_is_the_signed_miss_over_what_is_asked():
    # The studio's difference view: a level's miss, a bound's where it is broken, 0 where bounds hold,
    # each over the point's reference (level, else minimum, else maximum); NaN where nothing is painted.
    intent = mixed_intent()
    got = intent.deviation(torch.tensor([90.0, 40.0, 35.0, 10.0, 1e6])).tolist()
    assert got[:4] == pytest.approx([-10 / 100, -10 / 50, 5 / 30, -10 / 20]) and math.isnan(got[4])
    held = intent.deviation(torch.tensor([100.0, 60.0, 20.0, 45.0, 0.0])).tolist()
    assert held[:4] == pytest.approx([0.0, 0.0, 0.0, 5 / 20])
    # A level with bounds: the broken bound is what the view shows, else the level's miss.
    both = Intent(level=torch.tensor([100.0, 100.0]), lower=torch.tensor([80.0, 80.0]), upper=torch.tensor([120.0, 120.0]),
                  weight=torch.ones(2))
    assert both.deviation(torch.tensor([70.0, 110.0])).tolist() == pytest.approx([-10 / 100, 10 / 100])


def test_linearisation_matches_the_penalty_and_residual_is_goal_minus_model():
    intent = mixed_intent()
    model = torch.tensor([90.0, 40.0, 35.0, 10.0, 7.0])
    goal, omega = intent.linearised(model)
    for step in (-0.5, 0.3):  # small moves keep every bound on its side: the square is the penalty
        moved = model + step
        assert (omega * (goal - moved).pow(2)).tolist() == pytest.approx(intent.penalty(moved).tolist(), rel=1e-5)
    residual = intent.residual(model)
    assert residual.tolist() == pytest.approx([10.0, 10.0, -5.0, 10.0, 0.0])  # positive where light is missing


def test_vote_levels_and_reference():
    intent = mixed_intent()
    # level; the minimum; a maximum alone votes for nothing; a range its middle; unpainted nothing
    assert intent.vote_level.tolist() == pytest.approx([100.0, 50.0, 0.0, 30.0, 0.0])
    assert intent.reference.tolist() == pytest.approx([100.0, 50.0, 30.0, 20.0, 0.0])


def test_exact_intent_and_relative_error():
    values = torch.tensor([1.0, 2.0, 3.0])
    intent = Intent.exact(values)
    assert intent.is_exact and not mixed_intent().is_exact
    assert intent.relative_error(values) == 0.0
    model = values * 1.1
    area = torch.tensor([1.0, 2.0, 3.0])
    expected = math.sqrt(float((area * (0.1 * values) ** 2).sum() / (area * values ** 2).sum()))
    assert intent.relative_error(model, area) == pytest.approx(expected, rel=1e-6)


def test_meets_within_tolerance():
    intent = mixed_intent()
    assert intent.meets(torch.tensor([119.0, 41.0, 35.0, 17.0, 0.0])).tolist() == [True, True, True, True, False]
    assert intent.meets(torch.tensor([121.0, 39.0, 37.0, 49.0, 0.0])).tolist() == [False, False, False, False, False]


@pytest.mark.parametrize("field, value, message", [
    ("level", -1.0, "level at point 1 is -1"), ("upper", math.inf, "upper at point 1 is inf"),
    ("weight", -2.0, "weight at point 1 is -2"),
])
def test_check_intent_names_the_bad_point(field, value, message):
    intent = Intent.exact(torch.tensor([1.0, 2.0]))
    getattr(intent, field)[1] = value
    with pytest.raises(TorchlightError, match=message):
        check_intent(intent, "file.csv")


def test_check_intent_refuses_crossed_bounds():
    intent = Intent(torch.tensor([NAN]), torch.tensor([5.0]), torch.tensor([4.0]), torch.ones(1))
    with pytest.raises(TorchlightError, match="minimum 5 is above the maximum 4"):
        check_intent(intent, "file.csv")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_intent_powers_minimise_the_penalty(seed):
    """The fitted powers against scipy's L-BFGS-B on the same area-weighted penalty, powers >= 0."""
    from scipy.optimize import minimize

    g = torch.Generator().manual_seed(seed)
    n, lights = 60, 4
    columns = torch.rand(n, lights, generator=g, dtype=torch.float64)
    area = 0.5 + torch.rand(n, generator=g, dtype=torch.float64)
    level = torch.full((n,), NAN, dtype=torch.float64)
    lower, upper = level.clone(), level.clone()
    level[:20] = 2.0 + torch.rand(20, generator=g, dtype=torch.float64)
    lower[20:40] = 1.5
    upper[40:] = 0.5
    intent = Intent(level, lower, upper, torch.ones(n, dtype=torch.float64))
    watts = intent_powers(columns, intent, area)
    assert (watts >= 0).all()

    def objective(w):
        model = columns @ torch.from_numpy(w)
        return float((area * intent.penalty(model)).sum())

    best = minimize(objective, np.ones(lights), method="L-BFGS-B", bounds=[(0, None)] * lights,
                    options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 10000})
    assert objective(watts.double().numpy()) <= best.fun * (1 + 1e-4) + 1e-9


def test_report_regions_by_hand():
    intent = Intent(level=torch.tensor([100.0, 100.0, NAN, NAN, NAN]), lower=torch.full((5,), NAN),
                    upper=torch.tensor([NAN, NAN, 30.0, 30.0, NAN]), weight=torch.ones(5))
    model = torch.tensor([90.0, 130.0, 20.0, 40.0, 5.0])
    area = torch.tensor([1.0, 3.0, 2.0, 2.0, 1.0])
    region, names = regions_of(intent)
    assert sorted(names) == ["100 lx", "at most 30 lx"] and int(region[4]) == -1

    class NoLights:
        power = torch.zeros(0)

        def __len__(self):
            return 0

    report = make_report(intent, model, area, NoLights())
    by_name = {r.name: r for r in report.regions}
    level = by_name["100 lx"]
    assert level.mean == pytest.approx((90 + 3 * 130) / 4) and level.min == 90 and level.max == 130
    assert level.u0 == pytest.approx(90 / level.mean)
    assert level.within == pytest.approx(1 / 4)  # 90 is within ±20 %, 130 is not
    darker = by_name["at most 30 lx"]
    assert darker.above == pytest.approx(0.5) and darker.worst == pytest.approx(10.0)
    assert darker.within == pytest.approx(0.5)  # 40 is more than 20 % over 30
    expected = math.sqrt((1 * 10 ** 2 + 3 * 30 ** 2 + 2 * 10 ** 2) / (1 * 100 ** 2 + 3 * 100 ** 2 + 2 * 30 ** 2 + 2 * 30 ** 2))
    assert report.error == pytest.approx(expected, rel=1e-6)
    assert report.within == pytest.approx((1 + 2) / 8)

"""UGR (CIE 117) against a case worked by hand, the background luminance in a closed box of uniform
radiosity (closed form: B / π), and the spec's observers checked at the boundary."""
import math
from types import SimpleNamespace

import pytest
import torch

from tests.conftest import box_room
from torchlight.errors import TorchlightError
from torchlight.forward.glare import background_luminance, glare_terms, position_index, ugr
from torchlight.forward.lights import Lights
from torchlight.intent.requirements import observers_of
from torchlight.scene import Scene


def test_ugr_of_one_square_worked_by_hand():
    """A 0.6 m Lambertian square of 3,000 lm facing down at (2, 0, 3), an eye at (0, 0, 1.2) looking along
    +x, a background of 40 cd/m²."""
    lights = Lights.create([[2.0, 0.0, 3.0]], [0.0, 0.0, -1.0], 3000.0, 0.6)
    eye, view = torch.tensor([0.0, 0.0, 1.2]), torch.tensor([1.0, 0.0, 0.0])
    # By hand: the light 2 m ahead and 1.8 m up.
    d2 = 2.0 ** 2 + 1.8 ** 2
    cos_theta = 1.8 / math.sqrt(d2)  # between the light's normal and the way to the eye
    intensity = 3000.0 / math.pi * cos_theta  # Lambertian: I = Φ/π · cos θ
    seen = 0.6 ** 2 * cos_theta  # the area seen from the eye
    luminance, solid_angle = intensity / seen, seen / d2
    beta = math.degrees(math.acos(2.0 / math.sqrt(d2)))  # from the line of sight; alpha = 0 (straight above it)
    p = math.exp((35.2 - 1.22) * 1e-3 * beta + 21e-5 * beta ** 2)
    by_hand = 8 * math.log10(0.25 / 40.0 * luminance ** 2 * solid_angle / p ** 2)
    assert by_hand == pytest.approx(12.835, abs=0.01)  # the numbers written out: 2,653 cd/m², 0.0333 sr, p 6.03
    terms = glare_terms(eye, view, lights)
    assert ugr(terms, 40.0) == pytest.approx(by_hand, abs=1e-6)
    # Behind the observer, below the line of sight: no glare.
    behind = Lights.create([[-2.0, 0.0, 3.0], [2.0, 0.0, 0.5]], [[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]], 3000.0, 0.6)
    assert torch.equal(glare_terms(eye, view, behind), torch.zeros(2, dtype=torch.float64))
    assert math.isnan(ugr(glare_terms(eye, view, behind), 40.0))


def test_position_index_grows_away_from_the_line_of_sight():
    beta = torch.tensor([0.0, 10.0, 30.0, 60.0])
    p = position_index(torch.zeros(4), beta)
    assert float(p[0]) == pytest.approx(1.0) and bool((p[1:] > p[:-1]).all())
    # At the side (alpha 90) a source at the same beta has a smaller index than one straight above the line
    # of sight (Guth's table): it glares more.
    assert float(position_index(torch.tensor(90.0), torch.tensor(30.0))) < float(position_index(torch.tensor(0.0),
                                                                                                 torch.tensor(30.0)))


def test_background_in_a_box_of_uniform_radiosity_is_b_over_pi():
    scene = Scene.from_mesh(box_room())
    radiosity = torch.where(scene.atlas.mask, torch.tensor(50.0), torch.tensor(0.0))
    simulation = SimpleNamespace(scene=scene, radiosity=radiosity)
    lb = background_luminance(simulation, torch.tensor([3.0, 2.0, 1.2]), torch.tensor([1.0, 0.3, 0.0]))
    assert lb == pytest.approx(50.0 / math.pi, rel=0.01)


@pytest.mark.parametrize("spec, message", [
    ({"observers": {"eye": [0, 0, 1]}}, "observers must be a list"),
    ({"observers": [{"eye": [0, 0], "view": [1, 0, 0]}]}, "observers[0].eye = [0, 0]; expected three numbers"),
    ({"observers": [{"eye": [0, 0, 1], "view": [0, 0, 0]}]}, "observers[0].view is zero"),
    ({"observers": [{"eye": [0, 0, 1], "view": [1, 0, 0], "height": 1}]}, "observers[0]: expected"),
    ({"ugr_max": 19}, "ugr_max needs observers"),
])
def test_bad_observers_are_one_line(spec, message):
    with pytest.raises(TorchlightError, match=message.replace("[", r"\[").replace("]", r"\]")):
        observers_of(spec, "spec.json")


def test_locate_rates_glare_at_the_spec_observers(tmp_path, capsys):
    import json

    from torchlight.cli import main
    from torchlight.examples import scenes

    scenes.room().mesh.export(tmp_path / "room.ply")
    spec = {"rules": [{"name": "floor", "select": {"facing": "up"}, "level": 150}], "ugr_max": 30,
            "observers": [{"eye": [1.0, 2.0, 1.2], "view": [1, 0, 0]}, {"eye": [5.0, 2.0, 1.2], "view": [-1, 0, 0],
                                                                         "ugr_max": 10}]}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    assert main(["locate", "--direct-only", str(tmp_path / "room.ply"), "--target", str(tmp_path / "spec.json"), "--power", "6000",
                 "--out", str(tmp_path / "out"), "--quiet"]) == 0
    out = capsys.readouterr().out
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    found = Lights.from_json(str(tmp_path / "out" / "lights.json"))
    scene = Scene.from_mesh(str(tmp_path / "room.ply"))
    rows = report["glare"]
    assert [row["ugr_max"] for row in rows] == [30, 10]
    for row in rows:  # the lights as handed back, at the background the run found
        terms = glare_terms(torch.tensor(row["eye"]), torch.tensor(row["view"]), found, scene)
        assert row["ugr"] == pytest.approx(ugr(terms, row["background"]), abs=1e-6)
        assert 0 < row["background"] < 1000
    checks = [c for c in report["compliance"] if c["requirement"] == "ugr"]
    assert [c["pass"] for c in checks] == [rows[0]["ugr"] <= 30, rows[1]["ugr"] <= 10]
    assert "UGR <= 30" in out and "UGR <= 10" in out


def test_glare_with_a_point_luminaire_is_refused_before_the_run(tmp_path, capsys):
    import json

    from tests.photometry_files import ies_text
    from torchlight.cli import main
    from torchlight.examples import scenes

    scenes.room().mesh.export(tmp_path / "room.ply")
    (tmp_path / "point.ies").write_text(ies_text(lumens=-1, exponent=2.0, peak=500.0))  # no luminous opening
    spec = {"rules": [{"select": {"facing": "up"}, "level": 150}], "observers": [{"eye": [1, 2, 1.2], "view": [1, 0, 0]}]}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    code = main(["locate", "--direct-only", str(tmp_path / "room.ply"), "--target", str(tmp_path / "spec.json"), "--luminaire",
                 str(tmp_path / "point.ies"), "--out", str(tmp_path / "out")])
    assert code == 2 and "UGR needs the luminaire's luminous area" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()

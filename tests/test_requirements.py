"""Requirements as the standard writes them: a rule's `mean_min` (Ēm) and `uniformity` (U0 = Emin / Ē),
the compliance table judged on the report's points, and a regular array of a product that meets every
requirement with the fewest luminaires (every smaller array fails by the forward model)."""
import json

import pytest
import torch

from tests.photometry_files import downlight_room
from torchlight.cli import main
from torchlight.errors import TorchlightError
from torchlight.examples import scenes
from torchlight.forward.direct import irradiance
from torchlight.forward.luminaire import Luminaire
from torchlight.intent.paint import PaintSpec
from torchlight.intent.samples import read_samples
from torchlight.inverse.array import MAX_ACROSS, MAX_ALONG, array_places, best_array
from torchlight.inverse.lightset import standard_lights
from torchlight.inverse.params import LocateParams
from torchlight.inverse.problem import prepare
from torchlight.scene import Scene

REQUIRED = {"rules": [{"name": "floor", "select": {"facing": "up"}, "mean_min": 150, "uniformity": 0.4}]}


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    return downlight_room(tmp_path_factory.mktemp("requirements"), REQUIRED)


def test_rules_take_requirements_and_aim_at_them():
    scene = Scene.from_mesh(scenes.room().mesh)
    spec = PaintSpec(scene, REQUIRED)
    (rule,) = spec.rules
    assert (rule.mean_min, rule.uniformity, rule.level, rule.lower) == (150, 0.4, 150, pytest.approx(60))
    assert [(r.region, r.mean_min, r.uniformity) for r in spec.requirements] == [("floor", 150, 0.4)]
    for rule, message in (({"select": "all", "mean_min": 100, "uniformity": 1.5}, "uniformity = 1.5; expected Emin / Emean in [0, 1]"),
                          ({"select": "all", "uniformity": 0.5}, "paints nothing"),
                          ({"select": "all", "mean_min": -3}, "mean_min = -3")):
        with pytest.raises(TorchlightError, match=message.replace("[", r"\[").replace("]", r"\]")):
            PaintSpec(scene, {"rules": [rule]})


def test_compliance_table_against_the_simulated_light_and_the_fewest_luminaires(room, tmp_path, capsys):
    mesh, ies = str(room / "room.ply"), str(room / "down.ies")
    assert main(["locate", mesh, "--target", str(room / "floor.json"), "--luminaire", ies, "--layout", "array",
                 "--out", str(tmp_path / "req"), "--quiet"]) == 0
    out = capsys.readouterr().out
    report = json.loads((tmp_path / "req" / "report.json").read_text())
    assert list(report)[0] == "compliance" and "compliance: 2 of 2 requirements met" in out
    rows = {row["requirement"]: row for row in report["compliance"]}
    assert rows["mean"]["pass"] and rows["uniformity"]["pass"]
    # The achieved figures are the found lights' light on the floor's texels, simulated again.
    assert main(["simulate", mesh, "--lights", str(tmp_path / "req" / "lights.json"), "--luminaire", ies,
                 "--out", str(tmp_path / "sim"), "--quiet"]) == 0
    samples = read_samples(str(tmp_path / "sim" / "samples.csv"))
    floor = (samples["normals"][:, 2] > 0.9) & (samples["points"][:, 2] < 0.01)
    e = samples["irradiance"][floor]
    assert rows["mean"]["achieved"] == pytest.approx(float(e.mean()), rel=0.01)
    assert rows["uniformity"]["achieved"] == pytest.approx(float(e.min() / e.mean()), abs=0.02)
    # No array with fewer luminaires meets both, by the forward model at the fit points.
    found = json.loads((tmp_path / "req" / "lights.json").read_text())["lights"]
    scene = Scene.from_mesh(mesh)
    problem = prepare(scene, PaintSpec(scene, REQUIRED))
    luminaire = Luminaire.from_file(ies)
    judge = problem.requirements_at(problem.fit)
    plane = int(found[0]["plane"])
    fewer = 0
    for along in range(1, MAX_ALONG + 1):
        for across in range(1, min(along, MAX_ACROSS) + 1):
            if along * across >= len(found):
                continue
            places = array_places(scene, problem.mount, plane, along, across)
            lights = standard_lights(scene, places, torch.full((len(places),), plane), luminaire.flux, 0.2,
                                     luminaire=luminaire)
            model = irradiance(problem.fit.position, problem.fit.normal, lights, scene=scene, progress=False)
            assert not judge.met(model, problem.fit.area), (along, across)
            fewer += 1
    assert fewer > 0


def test_dimming_meets_the_requirements_with_less_power(room, tmp_path, capsys):
    mesh, ies = str(room / "room.ply"), str(room / "down.ies")
    scene = Scene.from_mesh(mesh)
    problem = prepare(scene, PaintSpec(scene, REQUIRED))
    luminaire = Luminaire.from_file(ies)
    full = best_array(scene, problem.fit, LocateParams(luminaire=luminaire, flux_range=(luminaire.flux,) * 2),
                      problem.mount, problem.requirements)
    dimmed = best_array(scene, problem.fit, LocateParams(luminaire=luminaire, flux_range=(0.2 * luminaire.flux,
                                                                                          luminaire.flux)),
                        problem.mount, problem.requirements)
    judge = problem.requirements_at(problem.fit)
    for layout in (full, dimmed):
        model = irradiance(problem.fit.position, problem.fit.normal, layout.lights, scene=scene, progress=False)
        assert judge.met(model, problem.fit.area)
    assert len(dimmed.lights) <= len(full.lights)
    assert float(dimmed.lights.power.sum()) < float(full.lights.power.sum())
    assert bool((dimmed.lights.power >= 0.2 * luminaire.flux - 1e-3).all())

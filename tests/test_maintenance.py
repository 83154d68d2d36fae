"""The maintenance factor: a target read as maintained illuminance is met by lights of 1/MF times the
flux a target of new luminaires needs (closed form: every light transport is linear in flux), and
`simulate --maintenance` gives the maintained light back."""
import json

import numpy as np
import pytest
import torch

from tests.matching import pairs
from torchlight.cli import main
from torchlight.examples import scenes
from torchlight.intent.samples import read_samples


def test_maintained_target_asks_initial_flux_over_mf_and_simulates_back(tmp_path, capsys):
    built = scenes.room()  # two lights of 100 lm
    built.mesh.export(tmp_path / "room.ply")
    built.lights.to_json(str(tmp_path / "truth.json"))
    mesh = str(tmp_path / "room.ply")
    assert main(["simulate", mesh, "--lights", str(tmp_path / "truth.json"), "--out", str(tmp_path / "sim"),
                 "--quiet"]) == 0
    target = str(tmp_path / "sim" / "samples.csv")
    # The truth's light as the maintained target at MF 0.8: lights of 125 lm where the truth's are.
    assert main(["locate", "--direct-only", mesh, "--target", target, "--maintenance", "0.8", "--out", str(tmp_path / "mf"),
                 "--quiet"]) == 0
    out = capsys.readouterr().out
    found = json.loads((tmp_path / "mf" / "lights.json").read_text())["lights"]
    position = torch.tensor([light["position"] for light in found])
    power = np.array([light["power"] for light in found])
    rows, cols, distance = pairs(built.lights.position, position)
    assert len(found) == 2 and distance.max() < 0.02
    np.testing.assert_allclose(power[cols], built.lights.power.numpy()[rows] / 0.8, rtol=0.02)
    report = json.loads((tmp_path / "mf" / "report.json").read_text())
    assert report["maintenance_factor"] == 0.8
    assert report["total_power"] == pytest.approx(power.sum(), rel=1e-6)
    assert report["total_power_maintained"] == pytest.approx(0.8 * power.sum(), rel=1e-6)
    assert [light["maintained_power"] for light in report["lights"]] == pytest.approx(list(0.8 * power), rel=1e-6)
    assert "lm initial in all" in out and "MF 0.8" in out and "achieved (maintained) mean" in out
    assert json.loads((tmp_path / "mf" / "locate.json").read_text())["maintenance_factor"] == 0.8
    # The found lights' maintained light is the target again, where it was given.
    assert main(["simulate", mesh, "--lights", str(tmp_path / "mf" / "lights.json"), "--maintenance", "0.8",
                 "--at", target, "--out", str(tmp_path / "back"), "--quiet"]) == 0
    assert "lm maintained (MF 0.8)" in capsys.readouterr().out
    want, got = read_samples(target)["irradiance"], read_samples(str(tmp_path / "back" / "samples.csv"))["irradiance"]
    lit = want > 0.05 * want.max()
    assert float(np.median(np.abs(got[lit] / want[lit] - 1))) < 0.01

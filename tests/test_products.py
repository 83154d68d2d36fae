"""Luminaires as products: `locate --luminaire FILE` places the product at its output (the file's flux),
`--dimming MIN:MAX` bounds each light's output, and every light names its product, output and watts."""
import json

import numpy as np
import pytest
import torch

from tests.matching import pairs
from tests.photometry_files import downlight_room
from torchlight.cli import main
from torchlight.examples import scenes

FLUX, WATTS = 1000.0, 10.0  # the downlight's, about (cos² γ: peak · 2π / 3 lm; its file's table integrates to
# within 0.05 % of that: `rated` is what the file emits)


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    return downlight_room(tmp_path_factory.mktemp("products"),
                          {"rules": [{"name": "floor", "select": {"facing": "up"}, "level": 200}]}, FLUX, WATTS)


def _lights(folder):
    return json.loads((folder / "lights.json").read_text())["lights"]


def rated(room) -> float:
    from torchlight.forward.luminaire import Luminaire

    return Luminaire.from_file(str(room / "down.ies")).flux


def test_a_product_at_its_output_round_trips_and_names_itself(room, tmp_path, capsys):
    truth = scenes.room().lights  # two lights, here the downlight at its output
    truth.power = torch.full_like(truth.power, rated(room))
    truth.to_json(str(tmp_path / "truth.json"))
    mesh, ies = str(room / "room.ply"), str(room / "down.ies")
    assert main(["simulate", mesh, "--lights", str(tmp_path / "truth.json"), "--luminaire", ies,
                 "--out", str(tmp_path / "sim"), "--quiet"]) == 0
    assert main(["locate", "--direct-only", mesh, "--target", str(tmp_path / "sim" / "samples.csv"), "--luminaire", ies,
                 "--out", str(tmp_path / "found"), "--quiet"]) == 0
    out = capsys.readouterr().out
    found = _lights(tmp_path / "found")
    _, _, distance = pairs(truth.position, torch.tensor([light["position"] for light in found]))
    assert len(found) == 2 and distance.max() < 0.02
    for light in found:
        assert light["power"] == pytest.approx(rated(room), rel=1e-6) and light["output"] == pytest.approx(1.0, rel=1e-6)
        assert light["product"] == "down.ies" and light["watts"] == pytest.approx(WATTS, rel=1e-6)
    report = json.loads((tmp_path / "found" / "report.json").read_text())
    assert report["total_watts"] == pytest.approx(2 * WATTS, rel=1e-6)
    assert "each down.ies at its full output, 1000 lm" in out and "down.ies at 100 % (1000 lm, 10 W)" in out


def test_full_output_and_dimming_are_honoured_on_a_painted_floor(room, tmp_path, capsys):
    mesh, ies = str(room / "room.ply"), str(room / "down.ies")
    for name, extra, low in (("full", [], 1.0), ("dimmed", ["--dimming", "0.2:1"], 0.2)):
        assert main(["locate", "--direct-only", mesh, "--target", str(room / "floor.json"), "--luminaire", ies, *extra,
                     "--out", str(tmp_path / name), "--quiet"]) == 0
        power = np.array([light["power"] for light in _lights(tmp_path / name)])
        assert len(power) >= 4  # 4,800 lm asked on the floor: no one product meets it
        full = rated(room)
        assert (power >= low * full * (1 - 1e-6)).all() and (power <= full * (1 + 1e-6)).all(), (name, power)
        # No two luminaires on one place.
        position = torch.tensor([light["position"] for light in _lights(tmp_path / name)])
        assert float((torch.cdist(position, position) + 10 * torch.eye(len(position))).min()) >= 0.3
    capsys.readouterr()


@pytest.mark.parametrize("extra, message", [
    (["--luminaire", "{ies}", "--dimming", "0.5:0.2"], "--dimming 0.5:0.2; expected MIN:MAX fractions of full output"),
    (["--luminaire", "{ies}", "--dimming", "half"], "--dimming half; expected MIN:MAX fractions of full output"),
    (["--dimming", "0.2:1"], "--dimming bounds a product's output: give its photometry with --luminaire FILE"),
])
def test_bad_dimming_is_one_line(room, tmp_path, capsys, extra, message):
    extra = [e.format(ies=room / "down.ies") for e in extra]
    code = main(["locate", "--direct-only", str(room / "room.ply"), "--target", str(room / "floor.json"), *extra,
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.strip().startswith(f"torchlight: error: {message}")
    assert not (tmp_path / "out").exists()

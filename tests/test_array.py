"""Regular arrays (`locate --layout array`): rows × columns at equal spacing on the ceiling, each light in
the middle of its cell, the best of all arrays up to 8 × 6 by the same forward model."""
import json

import numpy as np
import pytest
import torch

from tests.photometry_files import downlight_room
from torchlight.cli import main
from torchlight.examples import scenes
from torchlight.forward.direct import irradiance
from torchlight.forward.luminaire import Luminaire
from torchlight.inverse.array import MAX_ACROSS, MAX_ALONG, array_places, best_array, ceiling_plane
from torchlight.inverse.lightset import standard_lights
from torchlight.inverse.params import LocateParams
from torchlight.inverse.problem import prepare
from torchlight.scene import Scene

SPEC = {"rules": [{"name": "floor", "select": {"facing": "up"}, "level": 200}]}


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    return downlight_room(tmp_path_factory.mktemp("array"), SPEC)


def test_places_are_the_middles_of_equal_cells():
    scene = Scene.from_mesh(scenes.room().mesh)  # 6 x 4 x 3 m
    problem = prepare(scene, _floor_target(scene))
    plane = ceiling_plane(scene, problem.mount)
    assert float(scene.planes.normal[plane, 2]) < -0.9
    places = array_places(scene, problem.mount, plane, 3, 2)
    xy = sorted((round(float(x), 4), round(float(y), 4)) for x, y in places[:, :2])
    assert xy == sorted((x, y) for x in (1.0, 3.0, 5.0) for y in (1.0, 3.0))
    assert torch.allclose(places[:, 2], torch.full((6,), 3.0))


def _floor_target(scene):
    from torchlight.intent.paint import PaintSpec

    return PaintSpec(scene, SPEC)


def test_best_array_is_the_best_of_every_array_by_the_forward_model(room):
    """Each array's error recomputed here (its lights' direct light at the fit points), the price of a
    light added: none beats the one chosen."""
    scene = Scene.from_mesh(str(room / "room.ply"))
    problem = prepare(scene, _floor_target(scene))
    luminaire = Luminaire.from_file(str(room / "down.ies"))
    params = LocateParams(luminaire=luminaire, flux_range=(luminaire.flux, luminaire.flux))
    chosen = best_array(scene, problem.fit, params, problem.mount)
    assert torch.allclose(chosen.lights.power, torch.full((len(chosen.lights),), luminaire.flux))
    fit, plane = problem.fit, chosen.plane
    price = {}
    for along in range(1, MAX_ALONG + 1):
        for across in range(1, min(along, MAX_ACROSS) + 1):
            places = array_places(scene, problem.mount, plane, along, across)
            lights = standard_lights(scene, places, torch.full((len(places),), plane), luminaire.flux, params.light_size,
                                     luminaire=luminaire)
            model = irradiance(fit.position, fit.normal, lights, scene=scene, progress=False)
            price[(along, across)] = fit.intent.relative_error(model, fit.area) + params.min_gain * len(places)
    best = min(price.values())
    assert price[(chosen.along, chosen.across)] <= best + 0.01  # ranked on a share of the fit points
    assert chosen.error + params.min_gain * len(chosen.lights) == pytest.approx(price[(chosen.along, chosen.across)],
                                                                              abs=1e-4)


def test_cli_layout_array_and_a_mount_without_ceiling(room, tmp_path, capsys):
    args = ["locate", "--direct-only", str(room / "room.ply"), "--target", str(room / "floor.json"), "--luminaire",
            str(room / "down.ies"), "--quiet"]
    assert main([*args, "--layout", "array", "--out", str(tmp_path / "array")]) == 0
    out = capsys.readouterr().out
    assert "layout: a regular array of" in out
    lights = json.loads((tmp_path / "array" / "lights.json").read_text())["lights"]
    xs = sorted({round(light["position"][0], 3) for light in lights})
    ys = sorted({round(light["position"][1], 3) for light in lights})
    assert len(xs) * len(ys) == len(lights)  # a full rows x columns grid
    assert np.allclose(np.diff(xs), 6.0 / len(xs)) and np.allclose(np.diff(ys), 4.0 / len(ys))
    summary = json.loads((tmp_path / "array" / "locate.json").read_text())
    assert summary["layout"].startswith("a regular array of") and summary["params"]["layout"] == "array"
    code = main([*args, "--layout", "array", "--mount", "walls", "--out", str(tmp_path / "walls")])
    err = capsys.readouterr().err
    assert code == 2 and "the mount has no ceiling a regular array fits on" in err
    assert not (tmp_path / "walls").exists()

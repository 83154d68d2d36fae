"""A calculation grid as the target: the 10 cm grid a designer's tool computes on the floor, the desks and
the walls up to 2 m (not on the texel centres, and with points on the joints), rendered by Radiance
(rtrace -I -ab 0). The true lights must explain it where it was computed, and locate must find them:
read at texels 3-5 cm from its points, the grid's shadow edges land half a cell off and leave 4-7 % of
error that no light can remove (it once did, and the completion then added lights that are not there)."""
import json

import numpy as np
import pytest
import torch

from torchlight.cli import main
from torchlight.forward.lights import Lights
from torchlight.intent.grid import surface_lattice
from torchlight.intent.load import load_target
from torchlight.intent.samples import write_samples_csv
from torchlight.io.radiance import WHITE_EFFICACY, rtrace_irradiance, scene_to_rad
from torchlight.inverse.problem import fit_points_of
from torchlight.inverse.sampling import texel_points
from torchlight.examples import scenes
from torchlight.scene import Scene

pytest.importorskip("pyradiance", reason="pyradiance is a test dependency: pip install -e .[test]")

STEP = 0.1
RTRACE = ["-ab", "0", "-ds", "0.001", "-dj", "0", "-dt", "0", "-dc", "1", "-dr", "0", "-st", "0", "-lr", "0", "-n", "2"]


@pytest.fixture(scope="module", params=[0.0, 0.03])
def office_grid(request, tmp_path_factory):
    """The office's floor, desk tops and walls below 2 m on a 10 cm lattice (offset 0: points on the joints;
    0.03: off the texel centres everywhere), Radiance's direct light of its five lights there."""
    built = scenes.office()
    scene = Scene.from_mesh(built.mesh)
    points, normals = surface_lattice(scene.mesh, STEP, request.param,
                                      lambda c, n: n[2] > 0.9 or (abs(n[2]) < 0.1 and c[2] < 2.0))
    lights = Lights.create(built.lights.position + 1e-3 * built.lights.normal, built.lights.normal, built.lights.power,
                           built.lights.size)
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, light_lift=0.0)
    lux = WHITE_EFFICACY * rtrace_irradiance(rad, points + 1e-4 * normals, normals, params=RTRACE)
    folder = tmp_path_factory.mktemp("grid")
    write_samples_csv(str(folder / "samples.csv"), points, normals, lux)
    built.mesh.export(folder / "office.ply")
    return folder, scene, built.lights, request.param


def test_the_true_lights_explain_a_grid_where_it_was_computed(office_grid):
    folder, scene, truth, offset = office_grid
    target = load_target(str(folder / "samples.csv"), scene)
    fit = fit_points_of(scene, target, 8192)
    error = fit.intent.relative_error(fit.light_of(scene, truth, 3).sum(1), fit.area)
    texels = texel_points(scene, target, max_points=8192, painted_only=True)
    looked_up = texels.intent.relative_error(texels.light_of(scene, truth, 3).sum(1), texels.area)
    print(f"\ngrid offset {offset} m: the true lights at the grid's own points {100 * error:.2f} %, at texels "
          f"looked up from it {100 * looked_up:.2f} %")
    assert error <= 0.01
    assert looked_up > 3 * error  # the lookup's own error, which the fit no longer carries
    # Each point stands for its share of the surface: the painted area of the grid.
    painted = float(scene.mesh.face_areas[(scene.mesh.face_normals[:, 2] > 0.9)].sum())
    assert float(fit.area.sum()) > painted


def test_locate_on_a_grid_finds_every_light_and_no_other(office_grid, tmp_path):
    folder, scene, truth, offset = office_grid
    out = tmp_path / "out"
    assert main(["locate", "--direct-only", str(folder / "office.ply"), "--target", str(folder / "samples.csv"), "--power", "100",
                 "--out", str(out), "--quiet"]) == 0
    found = torch.tensor([light["position"] for light in json.loads((out / "lights.json").read_text())["lights"]])
    distance = torch.cdist(truth.position, found)
    assert len(found) == len(truth), found
    assert float(distance.min(1).values.max()) < 0.05, distance.min(1).values
    report = json.loads((out / "report.json").read_text())
    located = json.loads((out / "locate.json").read_text())
    # One error: the report judges the grid where locate does.
    assert report["error"] == pytest.approx(located["forward_error"], abs=0.005) and report["error"] <= 0.015

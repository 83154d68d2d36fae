"""The inverse pipeline with a manufacturer's luminaire as the standard light: round trips on the office
(targets made by known luminaires, so the truth is the answer), the refinement's own convergence, the
unknown flux, and the CLI's --luminaire."""
import json
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
import torch

from tests.photometry_files import ies_text
from tests.matching import match
from torchlight.errors import TorchlightError
from torchlight.forward.direct import texel_irradiance
from torchlight.forward.lights import Lights
from torchlight.forward.luminaire import Luminaire
from torchlight.forward.simulated import SimulatedTarget
from torchlight.inverse.locate import locate
from torchlight.inverse.refine import refine_positions
from torchlight.inverse.sampling import texel_points
from torchlight.examples import scenes
from torchlight.scene import Scene

FLUX = 2000.0  # lm, each luminaire's
# The office's light sets hang luminaires on its walls too: named, as a luminaire's default mount is its ceilings.
WALLS_TOO = ("ceiling", "walls")
BEAMS = {"wide": 2.0, "narrow": 20.0}  # I = peak · cos^n γ: about 45° and 15° from the axis to half the peak


def downlight(folder, name: str) -> str:
    """An IES file of a rotationally symmetric downlight I ∝ cos^n γ emitting ``FLUX`` lm."""
    n = BEAMS[name]
    path = os.path.join(folder, f"{name}.ies")
    with open(path, "w", encoding="utf-8") as f:
        f.write(ies_text(exponent=n, gamma=np.arange(0, 90.01, 1.0), lumens=FLUX, peak=FLUX * (n + 1) / (2 * np.pi)))
    return path


@pytest.fixture(scope="module")
def luminaires(tmp_path_factory):
    folder = tmp_path_factory.mktemp("luminaires")
    return {name: Luminaire.from_file(downlight(str(folder), name)) for name in BEAMS}


def round_trip(truth: Lights, luminaire, seed: int = 0):
    scene = Scene.from_mesh(scenes.office().mesh)  # desks and a partition wall cast hard shadows
    truth = replace(truth, power=torch.full_like(truth.power, FLUX), luminaire=luminaire)
    target = SimulatedTarget(scene, truth)
    result = locate(scene, target, FLUX, progress=False, luminaire=luminaire, seed=seed, mounts=WALLS_TOO)
    mask = scene.atlas.mask
    E_target, E_found = target.at_texels(scene), texel_irradiance(scene, result.lights)
    return truth, result, float((E_found - E_target)[mask].norm() / E_target[mask].norm())


@pytest.mark.parametrize("beam", list(BEAMS))
@pytest.mark.parametrize("name", ["4 lights", "8 lights"])
def test_round_trip_with_a_luminaire(luminaires, name, beam):
    truth, result, rmse = round_trip(scenes.office_light_sets()[name], luminaires[beam])
    recall, precision, errors = match(truth, result.lights)
    print(f"\n{name}, {beam} downlight: recall {recall:.0%}, precision {precision:.0%}, median "
          f"{100 * np.median(errors):.2f} cm, max {100 * errors.max():.2f} cm, RMSE {100 * rmse:.2f} %, "
          f"locate {result.timings['total']:.1f} s")
    assert recall == 1 and precision == 1  # every light within 15 cm, none extra
    assert np.median(errors) <= 0.02
    assert rmse <= 0.03  # hard shadows of a point source: a texel at a shadow's edge flips with a millimetre
    lights = result.lights
    assert lights.luminaire is luminaires[beam]
    assert torch.allclose(lights.power, torch.full_like(lights.power, FLUX), rtol=0.05)
    # Aimed as the vote op drew them: along the plane's normal, C = 0 along the plane's u.
    planes = Scene.from_mesh(scenes.office().mesh).planes
    assert torch.allclose(lights.normal, planes.normal[lights.plane])
    assert torch.allclose(lights.aims(), planes.u[lights.plane])


@pytest.mark.parametrize("seed", [1, 2])
def test_round_trip_holds_for_other_seeds(luminaires, seed):
    truth, result, rmse = round_trip(scenes.office_light_sets()["8 lights"], luminaires["wide"], seed=seed)
    recall, precision, errors = match(truth, result.lights)
    assert recall == 1 and precision == 1 and np.median(errors) <= 0.02 and rmse <= 0.03


def test_office_lights_round_trip_through_the_partitions_shadows(luminaires):
    # Two lights 1.2 m apart beside a 2 m partition: the refinement starts with the shadows softened,
    # or the points a nearly-placed light lights inside the target's hard shadows pull it away (15-24 cm).
    truth, result, rmse = round_trip(scenes.office().lights, luminaires["wide"])
    recall, precision, errors = match(truth, result.lights, radius=0.02)
    assert recall == 1 and precision == 1, errors
    assert rmse <= 0.03


def test_refinement_moves_a_luminaire_back_onto_its_place(luminaires):
    # Against the truth that made the target: 25 cm and half the flux off, in a room with a desk.
    scene = Scene.from_mesh(scenes.room_with_desk().mesh)
    luminaire = luminaires["narrow"]
    truth = Lights.create([[2.4, 1.6, 3.0]], [0.0, 0.0, -1.0], FLUX, 0.2, luminaire=luminaire)
    truth = replace(truth, plane=torch.tensor([int(torch.argmin((scene.planes.origin[:, 2] - 3.0).abs()
                                                                  + (scene.planes.normal[:, 2] + 1).abs() * 10))]))
    fit = texel_points(scene, SimulatedTarget(scene, truth), max_points=4096, painted_only=True)
    start = replace(truth, position=truth.position + torch.tensor([[0.15, -0.2, 0.0]]), power=truth.power * 0.5)
    lights = start
    for _ in range(4):  # rounds, visibility recomputed at each start (as refine does)
        lights = refine_positions(scene, fit.position, fit.normal, None, lights, intent=fit.intent, area=fit.area,
                                  fit_power=True, iterations=20)
    assert float((lights.position - truth.position).norm()) < 1e-3
    assert float(lights.power[0]) == pytest.approx(FLUX, rel=1e-3)


def test_unknown_flux_is_found(luminaires):
    scene = Scene.from_mesh(scenes.office().mesh)
    truth = replace(scenes.office_light_sets()["4 lights"], luminaire=luminaires["wide"])
    truth = replace(truth, power=torch.full_like(truth.power, FLUX))
    result = locate(scene, SimulatedTarget(scene, truth), None, progress=False, luminaire=luminaires["wide"],
                    mounts=WALLS_TOO)
    recall, precision, errors = match(truth, result.lights)
    assert recall == 1 and precision == 1 and np.median(errors) <= 0.02
    assert torch.allclose(result.lights.power, torch.full_like(result.lights.power, FLUX), rtol=0.02)


def test_a_luminaire_votes_with_exact_contours_only(luminaires):
    scene = Scene.from_mesh(scenes.room().mesh)
    target = SimulatedTarget(scene, scenes.room().lights)
    with pytest.raises(TorchlightError, match="exact contours"):
        locate(scene, target, 100.0, progress=False, luminaire=luminaires["wide"], contour="ellipse")


def cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "torchlight.cli", *args], cwd=cwd, capture_output=True, text=True)


def test_cli_simulates_and_locates_with_a_luminaire(tmp_path):
    ies = downlight(str(tmp_path), "wide")
    truth = replace(scenes.office_light_sets()["4 lights"], luminaire=None)
    truth.to_json(str(tmp_path / "truth.json"))
    run = cli("simulate", "builtin:office", "--lights", "truth.json", "--luminaire", ies, "--out", "sim", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    run = cli("locate", "--direct-only", "builtin:office", "--target", "sim/samples.csv", "--luminaire", ies, "--power", "100",
              "--mount", "ceiling", "--mount", "walls", "--out", "found", "--quiet", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    with open(tmp_path / "found" / "lights.json", encoding="utf-8") as f:
        entries = json.load(f)["lights"]
    assert {e["luminaire"] for e in entries} == {os.path.abspath(ies)} and all("aim" in e for e in entries)
    found = Lights.from_json(str(tmp_path / "found" / "lights.json"))
    assert found.luminaire is not None and found.luminaire.photometry.flux == pytest.approx(FLUX, rel=2e-3)
    recall, precision, errors = match(truth, found)
    assert recall == 1 and precision == 1 and np.median(errors) <= 0.02
    with open(tmp_path / "found" / "locate.json", encoding="utf-8") as f:
        assert json.load(f)["params"]["luminaire"] == os.path.abspath(ies)
    # A bad luminaire file: one line naming it, exit 2, nothing written.
    (tmp_path / "bad.ies").write_text("IESNA:LM-63-2002\nTILT=NONE\n1 1000 1 x\n")
    run = cli("locate", "--direct-only", "builtin:office", "--target", "sim/samples.csv", "--luminaire", "bad.ies", "--power", "100",
              "--out", "bad", "--quiet", cwd=tmp_path)
    assert run.returncode == 2 and "bad.ies" in run.stderr and "Traceback" not in run.stderr
    assert not (tmp_path / "bad").exists()
    run = cli("locate", "--direct-only", "builtin:office", "--target", "sim/samples.csv", "--luminaire", ies, "--contour", "ellipse",
              "--power", "100", "--out", "ellipse", "--quiet", cwd=tmp_path)
    assert run.returncode == 2 and "exact contours" in run.stderr


def test_a_narrow_beam_meets_a_painted_accent_better_than_the_lambertian_light(luminaires):
    # The accent spec: a 2 x 1 m patch of 300 lx on a wall, the rest of it at most 100 lx. A square spills
    # over the whole wall; a narrow beam puts its light on the patch. Baseline: the same run, Lambertian.
    from torchlight.intent.load import load_target

    errors = {}
    for name, luminaire in (("lambertian", None), ("narrow", luminaires["narrow"])):
        scene = Scene.from_mesh(scenes.get("room").mesh)
        result = locate(scene, load_target("builtin:accent", scene), None, progress=False, luminaire=luminaire,
                        mounts=WALLS_TOO)  # both on the same mount
        errors[name] = result.forward_error
    print(f"\naccent: painted error {100 * errors['lambertian']:.1f} % with the Lambertian light, "
          f"{100 * errors['narrow']:.1f} % with the narrow beam")
    assert errors["narrow"] < 0.9 * errors["lambertian"]

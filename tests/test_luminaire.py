"""Direct light of IES luminaires against Radiance (ies2rad + rtrace -I on the same files): a narrow and
a wide downlight in a room with a desk (its shadow included), far from and close to the opening."""
import os
import subprocess

import numpy as np
import pytest
import torch

from tests.photometry_files import ies_text
from torchlight.forward.luminaire import Luminaire, luminaire_irradiance
from torchlight.io.radiance import WHITE_EFFICACY, _radiance_env, rtrace_irradiance, scene_to_rad
from torchlight.forward.lights import Lights
from torchlight.scene import Scene, scenes


def downlights(tmp_path, name: str, exponent: float, opening=(0.0, 0.0, 0.0), symmetry: str = "rotational"):
    path = tmp_path / f"{name}.ies"
    path.write_text(ies_text(exponent=exponent, gamma=np.arange(0, 90.01, 1.0), lumens=2000.0, opening=opening,
                             peak=cone_peak(2000.0, exponent), symmetry=symmetry))
    subprocess.run(["ies2rad", "-dm", "-t", "default", "-o", name, path.name], cwd=tmp_path, env=_radiance_env(),
                   check=True, capture_output=True)
    return path


def cone_peak(flux: float, exponent: float) -> float:
    """The peak of I = peak · cos^n γ that emits ``flux`` lm."""
    return flux * (exponent + 1) / (2 * np.pi)


@pytest.mark.parametrize("name, exponent, opening, first, symmetry", [
    ("narrow", 20.0, (0.0, 0.0, 0.0), 2.0, "rotational"),   # a spot: a narrow beam onto the desk and floor
    ("wide", 2.0, (0.0, 0.0, 0.0), 2.0, "rotational"),      # a wide downlight lighting the walls too
    ("panel", 1.0, (-0.6, -0.6, 0.0), 0.5, "rotational"),   # a 60 cm disc 20 cm from a wall: the wall is near-field
    # I(C) without symmetry (1 + 0.3 cos C + 0.15 sin 2C): C = 90 must lie where Radiance has it, not mirrored.
    ("asymmetric", 2.0, (0.0, 0.0, 0.0), 2.0, "none"),
])
def test_direct_light_matches_radiance(tmp_path, monkeypatch, name, exponent, opening, first, symmetry):
    path = downlights(tmp_path, name, exponent, opening, symmetry)
    luminaire = Luminaire.from_file(str(path))
    assert luminaire.photometry.flux == pytest.approx(2000.0, rel=2e-3)
    scene = Scene.from_mesh(scenes.room_with_desk().mesh)
    position = torch.tensor([[first, 2.0, 2.99], [4.4, 1.4, 2.99]], dtype=torch.float64)
    axis = torch.tensor([[0.0, 0.0, -1.0]] * 2, dtype=torch.float64)
    aim = torch.tensor([[1.0, 0.0, 0.0]] * 2, dtype=torch.float64)
    flux = torch.tensor([2000.0, 2000.0], dtype=torch.float64)
    _, centre, normal = scene.texel_points()
    pick = torch.arange(0, len(centre), max(1, len(centre) // 3000))
    points, normals = centre[pick].double(), normal[pick].double()
    ours = luminaire_irradiance(points, normals, position, axis, aim, flux, luminaire, scene=scene).numpy()
    # Radiance: the same surfaces, each luminaire as ies2rad wrote it (aimed down, C = 0 along +x).
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, Lights.create(torch.zeros(0, 3), torch.zeros(0, 3), 1.0))
    rad += "".join(f"!xform -t {x:.6f} {y:.6f} {z:.6f} {tmp_path / (name + '.rad')}\n" for x, y, z in position.tolist())
    monkeypatch.setenv("RAYPATH", str(tmp_path))
    theirs = WHITE_EFFICACY * rtrace_irradiance(rad, points.numpy() + 1e-3 * normals.numpy(), normals.numpy(),
                                                params=["-ab", "0", "-ds", "0.02", "-dj", "0", "-dt", "0", "-dc", "1"])
    lit = theirs > 0.05 * theirs.max()
    relative = np.abs(ours[lit] - theirs[lit]) / theirs[lit]
    assert lit.sum() > 200
    print(f"{name}: {lit.sum()} lit points, relative difference p50 {np.percentile(relative, 50):.4f}, "
          f"p95 {np.percentile(relative, 95):.4f}, max {relative.max():.4f}; peak {theirs.max():.0f} lx")
    assert np.percentile(relative, 95) <= 0.02, (np.percentile(relative, [50, 95, 100]), theirs.max())
    dark = ~lit  # and where Radiance is dark (the desk's shadow, the ceiling), so is torchlight
    assert np.all(ours[dark] <= 0.05 * theirs.max() * 1.1)


def test_lights_that_are_luminaires_in_lights_json_and_the_cli(tmp_path, capsys):
    import json

    from torchlight.cli import main
    from torchlight.errors import TorchlightError
    from torchlight.forward.direct import texel_irradiance

    path = tmp_path / "spot.ies"
    path.write_text(ies_text(exponent=8.0, lumens=1500.0, peak=cone_peak(1500.0, 8.0)))
    built = scenes.room_with_desk()
    scene = Scene.from_mesh(built.mesh)
    entries = [{"position": [2.0, 2.0, 2.99], "normal": [0, 0, -1], "power": 1500.0, "luminaire": "spot.ies"},
               {"position": [4.0, 1.5, 2.99], "normal": [0, 0, -1], "power": 750.0, "luminaire": "spot.ies",
                "aim": [0, 1, 0]}]
    (tmp_path / "lights.json").write_text(json.dumps({"lights": entries}))
    lights = Lights.from_json(str(tmp_path / "lights.json"))
    assert lights.luminaire is not None and torch.allclose(lights.aims()[0], torch.tensor([1.0, 0.0, 0.0]))
    # The forward model of such lights is the luminaire's, at every texel.
    rc, centre, normal = scene.texel_points()
    theirs = luminaire_irradiance(centre.double(), normal.double(), lights.position.double(), lights.normal.double(),
                                  lights.aims().double(), lights.power.double(), lights.luminaire, scene=scene)
    ours = texel_irradiance(scene, lights)[rc[:, 0], rc[:, 1]]
    assert torch.allclose(ours.double(), theirs, rtol=1e-5, atol=1e-6) and float(ours.max()) > 100
    # Written and read back; the CLI's simulate with them, and with --luminaire on the scene's own lights.
    lights.to_json(str(tmp_path / "again.json"))
    assert Lights.from_json(str(tmp_path / "again.json")).luminaire.name == str(path)
    built.mesh.export(str(tmp_path / "room.ply"))
    assert main(["simulate", str(tmp_path / "room.ply"), "--lights", str(tmp_path / "lights.json"), "--out",
                 str(tmp_path / "a"), "--quiet"]) == 0
    assert "total flux 2250 lm" in capsys.readouterr().out
    assert main(["simulate", "builtin:room", "--luminaire", str(path), "--out", str(tmp_path / "b"), "--quiet"]) == 0
    # Two kinds in one set, or a file named in a message (the studio), are refused in one line.
    entries[1]["luminaire"] = "other.ies"
    (tmp_path / "mixed.json").write_text(json.dumps({"lights": entries}))
    assert main(["simulate", "builtin:room", "--lights", str(tmp_path / "mixed.json"), "--out", str(tmp_path / "c")]) == 2
    assert "the same file for every light" in capsys.readouterr().err
    with pytest.raises(TorchlightError, match="not accepted here"):
        Lights.from_dict({"lights": entries}, "message")

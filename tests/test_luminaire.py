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
from torchlight.examples import scenes
from torchlight.scene import Scene


def downlights(tmp_path, name: str, exponent: float, opening=(0.0, 0.0, 0.0), symmetry: str = "rotational"):
    path = tmp_path / f"{name}.ies"
    path.write_text(ies_text(exponent=exponent, gamma=np.arange(0, 90.01, 1.0), lumens=2000.0, opening=opening,
                             peak=cone_peak(2000.0, exponent), symmetry=symmetry))
    ies2rad(path)
    return path


def ies2rad(path) -> None:
    """Radiance's ies2rad on an IES file: ``NAME.rad`` and its data beside it."""
    subprocess.run(["ies2rad", "-dm", "-t", "default", "-o", path.stem, path.name], cwd=path.parent, env=_radiance_env(),
                   check=True, capture_output=True)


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
    lights = Lights.create([[first, 2.0, 2.99], [4.4, 1.4, 2.99]], [0.0, 0.0, -1.0], 2000.0, dtype=torch.float64,
                           luminaire=luminaire, aim=torch.tensor([[1.0, 0.0, 0.0]] * 2, dtype=torch.float64))
    relative = against_radiance(tmp_path, monkeypatch, name, lights)
    assert np.percentile(relative, 95) <= 0.02


def against_radiance(tmp_path, monkeypatch, name: str, lights: Lights, built=None) -> np.ndarray:
    """The relative difference of the direct light of ``lights`` (one luminaire, ``tmp_path / name``.ies,
    whose ies2rad output lies beside it) at about 3000 texels of ``built`` (a built-in scene; the room
    with a desk if None) from ``rtrace -I`` of each light as ies2rad wrote it, placed at the light
    (aimed down, C = 0 along +x), where Radiance is lit (above 5 % of its peak); where Radiance is dark,
    so must torchlight be."""
    scene = Scene.from_mesh((built or scenes.room_with_desk()).mesh)
    _, centre, normal = scene.texel_points()
    pick = torch.arange(0, len(centre), max(1, len(centre) // 3000))
    points, normals = centre[pick].double(), normal[pick].double()
    position = lights.position.double()
    ours = luminaire_irradiance(points, normals, position, lights.normal.double(), lights.aims().double(),
                                lights.power.double(), lights.luminaire, scene=scene).numpy()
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
    dark = ~lit  # and where Radiance is dark (the desk's shadow, the ceiling), so is torchlight
    assert np.all(ours[dark] <= 0.05 * theirs.max() * 1.1)
    return relative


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
    # Two kinds in one set (a catalogue's mixed design) are read, each file once: a missing one is refused
    # in one line; a file named in a message (the studio) is refused.
    entries[1]["luminaire"] = "other.ies"
    (tmp_path / "mixed.json").write_text(json.dumps({"lights": entries}))
    assert main(["simulate", "builtin:room", "--lights", str(tmp_path / "mixed.json"), "--out", str(tmp_path / "c")]) == 2
    assert "other.ies: photometric file not found" in capsys.readouterr().err
    (tmp_path / "other.ies").write_text(path.read_text())
    assert main(["simulate", "builtin:room", "--lights", str(tmp_path / "mixed.json"), "--out", str(tmp_path / "c"),
                 "--quiet"]) == 0
    assert "total flux 2250 lm" in capsys.readouterr().out
    with pytest.raises(TorchlightError, match="not accepted here"):
        Lights.from_dict({"lights": entries}, "message")


# A manufacturer's file in relative photometry: a 1000 lm lamp, candela multiplier 2 and ballast factor 0.9, its
# round opening written in the older convention (-0.10 0 0); its candela times both give 1572 lm in all.
MADE = dict(exponent=3.0, lumens=1000.0, multiplier=2.0, ballast=0.9, peak=cone_peak(1572.0, 3.0),
            opening=(-0.10, 0.0, 0.0), gamma=np.arange(0, 90.01, 2.5))


def test_a_luminaire_without_power_emits_its_files_candela(tmp_path, capsys):
    """simulate of a lights.json light with a luminaire and no power: E = I(γ) cos³γ / h² on the floor
    below it, I the file's candela times its multiplier and ballast factor (the analytic shape the file
    was written from, at the table's own angles); power = the file's flux gives the same light, half of
    it half the light."""
    import json

    from tests.photometry_files import shape
    from torchlight.cli import main

    (tmp_path / "made.ies").write_text(ies_text(**MADE))
    scenes.room().mesh.export(str(tmp_path / "room.ply"))
    h = 2.99
    gamma = np.array([0.0, 10.0, 20.0, 30.0, 40.0, 50.0])  # on the table's grid: its values are exact there
    points = np.stack([2.0 + h * np.tan(np.radians(gamma)), np.full_like(gamma, 2.0), np.zeros_like(gamma)], 1)
    (tmp_path / "at.csv").write_text("x,y,z,nx,ny,nz\n" + "".join(f"{x},{y},{z},0,0,1\n" for x, y, z in points))
    expected = shape(0.0, gamma, exponent=MADE["exponent"], peak=MADE["peak"]) * np.cos(np.radians(gamma)) ** 3 / h ** 2
    flux = Luminaire.from_file(str(tmp_path / "made.ies")).flux
    assert flux == pytest.approx(1572.0, rel=2e-3) and flux != pytest.approx(1000.0, rel=0.1)
    capsys.readouterr()

    def simulate(name: str, **power) -> np.ndarray:
        light = {"position": [2.0, 2.0, h], "normal": [0, 0, -1], "luminaire": "made.ies", **power}
        (tmp_path / f"{name}.json").write_text(json.dumps({"lights": [light]}))
        assert main(["simulate", str(tmp_path / "room.ply"), "--lights", str(tmp_path / f"{name}.json"), "--at",
                     str(tmp_path / "at.csv"), "--texel", "0.25", "--out", str(tmp_path / name), "--quiet"]) == 0
        return np.loadtxt(tmp_path / name / "samples.csv", delimiter=",", skiprows=1)[:, 6]

    given = simulate("given")
    out, err = capsys.readouterr()
    # 1e-4: the point straight below is read a hair (0.026°) off the axis, which keeps the gradient finite there.
    assert np.allclose(given, expected, rtol=1e-4, atol=0), (given, expected)
    assert f"total flux {flux:.4g} lm" in out
    # The file's older convention is read, and said in one line.
    assert err.splitlines() == [f"torchlight: warning: {tmp_path / 'made.ies'}:5: luminous opening width -0.1, length 0 m: "
                                "read as a disk 0.1 m across (the older convention; LM-63-2002 writes -0.1 -0.1 0)"]
    assert np.allclose(simulate("flux", power=float(f"{flux:.6g}")), given, rtol=1e-5)
    assert np.allclose(simulate("dimmed", power=flux / 2), given / 2, rtol=1e-5)
    # A file that cannot be read: one line naming it, the line and what was expected; exit 2, no output.
    (tmp_path / "made.ies").write_text(ies_text(**MADE).replace(" 1 2 -0.1 0 0", " 1 2 -0.1 0 0.05"))
    capsys.readouterr()
    assert main(["simulate", str(tmp_path / "room.ply"), "--lights", str(tmp_path / "given.json"), "--out",
                 str(tmp_path / "bad"), "--quiet"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"torchlight: error: {tmp_path / 'made.ies'}:5: luminous opening width -0.1, "
                                               "length 0, height 0.05 m: no shape of LM-63-2002 Table 1")
    assert not (tmp_path / "bad").exists()
    # Without a luminaire, a light still needs its power.
    (tmp_path / "plain.json").write_text(json.dumps({"lights": [{"position": [2.0, 2.0, h], "normal": [0, 0, -1]}]}))
    assert main(["simulate", str(tmp_path / "room.ply"), "--lights", str(tmp_path / "plain.json"), "--out",
                 str(tmp_path / "plain"), "--quiet"]) == 2
    assert "lights[0].power is missing" in capsys.readouterr().err


def test_a_disk_written_in_the_older_convention_matches_radiance(tmp_path, monkeypatch, capsys):
    """The file's -0.10 0 0 opening, read as ies2rad reads it (a 10 cm disk), its light given by the file
    alone (lights.json without power), one light 30 cm from a wall; no desk (its shadows' penumbrae, which
    the point form far from the opening does not draw, are not what this test is about)."""
    import json

    path = tmp_path / "made.ies"
    path.write_text(ies_text(**MADE))
    ies2rad(path)
    entries = [{"position": p, "normal": [0, 0, -1], "luminaire": "made.ies"} for p in ([0.3, 2.0, 2.99], [4.4, 1.4, 2.99])]
    (tmp_path / "lights.json").write_text(json.dumps({"lights": entries}))
    lights = Lights.from_json(str(tmp_path / "lights.json"))
    assert lights.luminaire.opening.shape == "circle" and lights.luminaire.opening.width == pytest.approx(0.1)
    assert lights.power.tolist() == pytest.approx([lights.luminaire.flux] * 2) and "read as a disk" in capsys.readouterr().err
    relative = against_radiance(tmp_path, monkeypatch, "made", lights, scenes.room())
    # Its scale is the file's (a wrong factor or flux moves every point); the far field matches to the
    # rounding of the tables, the wall 5-10 diameters away (taken in the point form) to about 1 %.
    assert np.median(relative) <= 1e-3 and np.percentile(relative, 95) <= 0.01

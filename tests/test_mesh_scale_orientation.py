"""Real meshes at other scales and orientations (issue 15, item 5): --unit, the scale hint, faces turned
towards the room, back-to-back faces, the vote-point floor of small scenes, the subdivided irradiance.ply."""
import json
import subprocess
import sys

import numpy as np
import pytest
import torch
import trimesh

from tests import cornell
from torchlight.inverse.sampling import MIN_VOTE_POINTS, sample_surface
from torchlight.examples import scenes
from torchlight.scene import Scene
from torchlight.scene.orient import back_to_back, face_the_room


def run(*args):
    return subprocess.run([sys.executable, "-m", "torchlight.cli", *map(str, args)], capture_output=True, text=True)


def lights_of(folder):
    data = json.loads((folder / "lights.json").read_text())["lights"]
    return torch.tensor([d["position"] for d in data]), torch.tensor([d["power"] for d in data])


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cornell")
    cornell.write_obj(folder / "box_mm.obj")
    cornell.write_obj(folder / "box_m.obj", scale=0.001)
    cornell.write_lights(folder / "lights.json")
    return folder


def test_box_in_millimetres_without_unit_is_refused_with_the_unit_to_give(box, tmp_path):
    result = run("simulate", box / "box_mm.obj", "--up", "y", "--lights", box / "lights.json", "--out", tmp_path / "o")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("torchlight: error:") and "--unit mm" in lines[0]
    assert not (tmp_path / "o").exists()


def test_box_in_millimetres_with_unit_mm_is_the_box_in_metres(box, tmp_path):
    # The same simulation and the same located light, whichever unit the mesh was written in; the files
    # written beside the mesh are in its unit.
    found = {}
    for name, unit in (("box_mm.obj", "mm"), ("box_m.obj", "m")):
        sim, loc = tmp_path / f"sim-{unit}", tmp_path / f"loc-{unit}"
        result = run("simulate", box / name, "--unit", unit, "--up", "y", "--lights", box / "lights.json",
                     "--out", sim, "--quiet")
        assert result.returncode == 0, result.stderr
        assert "faced away" not in result.stderr and "warning" not in result.stderr
        samples = np.genfromtxt(sim / "samples.csv", delimiter=",", names=True)
        scale = 1000.0 if unit == "mm" else 1.0
        assert 0.5 * scale < samples["y"].max() < 0.6 * scale  # texel centres up to the ceiling, in the unit
        # The box is 0.55 m tall: no ceiling or wall of it is 1.8 m up, so the default mount holds nothing.
        result = run("locate", "--direct-only", box / name, "--unit", unit, "--up", "y", "--target", sim / "samples.csv",
                     "--light-size", "0.1", "--mount", "any", "--out", loc, "--quiet")
        assert result.returncode == 0, result.stderr
        found[unit] = lights_of(loc)
    (p_mm, w_mm), (p_m, w_m) = found["mm"], found["m"]
    assert len(p_mm) == len(p_m) == 1
    assert torch.allclose(p_mm, p_m, atol=1e-4) and torch.allclose(w_mm, w_m, rtol=1e-3)
    truth = torch.tensor([p for p, _ in cornell.LIGHTS])
    print(f"\nCornell box, --unit mm: light {100 * float((p_mm - truth).norm()):.2f} cm off, "
          f"{float(w_mm[0]):.3g} lm for {cornell.LIGHTS[0][1]} lm")
    assert float((p_mm - truth).norm()) < 0.01


def test_small_scene_gets_enough_vote_points(box):
    scene = Scene.from_mesh(str(box / "box_m.obj"), up="y")
    area = float(scene.mesh.face_areas.sum())
    points = sample_surface(scene, density=20.0, seed=0)[0]
    assert 20.0 * area < 60  # the paper's density alone: a few dozen points
    assert len(points) >= min(0.85 * MIN_VOTE_POINTS, 0.85 * area / scene.texel ** 2)
    big = Scene.from_mesh(scenes.office().mesh)  # a room: the density as asked
    assert len(sample_surface(big, density=20.0, seed=0)[0]) == pytest.approx(20.0 * big.mesh.face_areas.sum(), rel=0.12)


def test_irradiance_ply_is_subdivided_to_the_texel(box, tmp_path):
    sim = tmp_path / "sim"
    assert run("simulate", box / "box_m.obj", "--up", "y", "--lights", box / "lights.json", "--out", sim,
               "--quiet").returncode == 0
    mesh = trimesh.load(sim / "irradiance.ply", process=False, maintain_order=True)
    source = trimesh.load(box / "box_m.obj", process=False, maintain_order=True)
    assert len(mesh.vertices) > 5 * len(source.vertices)
    np.testing.assert_allclose(mesh.vertices[:len(source.vertices)], source.vertices, atol=1e-6)  # input first
    assert mesh.edges_unique_length.max() <= 0.1 + 1e-6
    # Its values are the light at its vertices: the floor's brightest vertex sits under the light.
    irradiance = mesh.metadata["_ply_raw"]["vertex"]["data"]["irradiance"]
    floor = np.abs(mesh.vertices[:, 1]) < 1e-9
    brightest = mesh.vertices[floor][np.argmax(irradiance[floor])]
    assert np.hypot(brightest[0] - 0.278, brightest[2] - 0.2795) < 0.1
    # And it is a target that finds the light at the default density (the input's 60 vertices found none).
    result = run("locate", "--direct-only", sim / "irradiance.ply", "--up", "y", "--target", "vertex:irradiance", "--light-size", "0.1",
                 "--mount", "any", "--out", tmp_path / "loc", "--quiet")
    assert result.returncode == 0, result.stderr
    position, power = lights_of(tmp_path / "loc")
    truth = torch.tensor([p for p, _ in cornell.LIGHTS])
    print(f"\nCornell box, its irradiance.ply as the target: {len(position)} light(s), "
          f"{100 * float((position[:1] - truth).norm()):.2f} cm off, {float(power[0]):.3g} lm for {cornell.LIGHTS[0][1]} lm")
    assert len(position) == 1 and float((position - truth).norm()) < 0.01


@pytest.mark.parametrize("variant", ["flipped", "doubled"])
def test_office_with_flipped_or_doubled_faces_round_trips_like_the_office(variant, tmp_path):
    built = scenes.office()
    v, f = np.asarray(built.mesh.vertices), np.asarray(built.mesh.faces)
    faces = {"office": f, "flipped": f[:, ::-1], "doubled": np.concatenate([f, f[:, ::-1]])}
    built.lights.to_json(str(tmp_path / "lights.json"))
    found = {}
    for name in ("office", variant):
        trimesh.Trimesh(v, faces[name], process=False).export(tmp_path / f"{name}.ply")
        sim, loc = tmp_path / f"sim-{name}", tmp_path / f"loc-{name}"
        result = run("simulate", tmp_path / f"{name}.ply", "--lights", tmp_path / "lights.json", "--out", sim, "--quiet")
        assert result.returncode == 0, result.stderr
        assert ("faced away from the room" in result.stderr) == (name == "flipped")
        result = run("locate", "--direct-only", tmp_path / f"{name}.ply", "--target", sim / "samples.csv", "--power", "100",
                     "--out", loc, "--quiet")
        assert result.returncode == 0, result.stderr
        found[name] = lights_of(loc)[0]
        painted = [line for line in result.stdout.splitlines() if "painted-area error" in line and "lm in all" in line]
        print(f"\n{name}: {painted[-1] if painted else result.stdout[-200:]}")
    for name, position in found.items():
        assert len(position) == len(built.lights), name
        error = torch.cdist(built.lights.position, position).min(1).values
        assert float(error.max()) < 0.05, (name, error)


def test_orientation_keeps_meshes_that_face_the_room_and_turns_inside_out_ones():
    for name in ("office", "gallery", "teaser"):
        built = scenes.get(name)
        v, f = np.asarray(built.mesh.vertices), np.asarray(built.mesh.faces)
        assert not face_the_room(v, f).turned.any(), name
    built = scenes.office()
    v, f = np.asarray(built.mesh.vertices), np.asarray(built.mesh.faces)
    turned = face_the_room(v, f[:, ::-1].copy())
    assert turned.turned.all()
    np.testing.assert_array_equal(turned.faces, f)
    doubled = face_the_room(v, np.concatenate([f, f[:, ::-1]]))
    assert doubled.two_sided.all() and not doubled.turned.any()
    assert face_the_room(v, f, "keep").faces is f
    np.testing.assert_array_equal(face_the_room(v, f, "flip").faces, f[:, ::-1])


@pytest.mark.parametrize("seed", range(3))
def test_two_sided_faces_judged_for_some_are_those_of_all(seed):
    # face_the_room judges only the faces seen from outside first: each must come out as among all faces.
    built = scenes.teaser()
    v, f = np.asarray(built.mesh.vertices), np.asarray(built.mesh.faces)
    extra = np.random.default_rng(seed).choice(len(f), 300, replace=False)
    f = np.concatenate([f, f[extra][:, ::-1]])  # some faces written twice, back to back
    corners = v[f]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normal = cross / np.linalg.norm(cross, axis=1, keepdims=True)
    every = back_to_back(corners, normal)
    assert every[extra].all() and every.sum() >= 600
    some = np.random.default_rng(seed + 10).random(len(f)) < 0.3
    np.testing.assert_array_equal(back_to_back(corners, normal, only=some), every & some)
    np.testing.assert_array_equal(face_the_room(v, f).two_sided, every)


def test_simulate_warns_when_most_light_reaches_the_backs(tmp_path):
    built = scenes.office()
    v, f = np.asarray(built.mesh.vertices), np.asarray(built.mesh.faces)
    trimesh.Trimesh(v, f[:, ::-1], process=False).export(tmp_path / "flipped.ply")
    built.lights.to_json(str(tmp_path / "lights.json"))
    args = ("simulate", tmp_path / "flipped.ply", "--lights", tmp_path / "lights.json", "--quiet")
    kept = run(*args, "--normals", "keep", "--out", tmp_path / "kept")
    assert kept.returncode == 0 and "reaches the backs of surfaces" in kept.stderr
    turned = run(*args, "--out", tmp_path / "turned")
    assert turned.returncode == 0 and "reaches the backs" not in turned.stderr and "faced away" in turned.stderr

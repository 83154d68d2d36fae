"""The surfaces' reflectances: an OBJ's .mtl Kd (as a luminance), a glTF's base colour, a PLY's
`reflectance` face property, the class defaults where a file gives none, `--reflectance` overrides."""
import json

import numpy as np
import pytest
import trimesh

from torchlight.cli import main
from torchlight.errors import TorchlightError
from torchlight.examples import scenes
from torchlight.intent.samples import read_samples
from torchlight.scene import Scene
from torchlight.scene.mesh import load_mesh
from torchlight.scene.reflectance import CLASSES, DEFAULTS, reflectance_overrides, scene_reflectance, surface_classes


def _box_obj(folder, materials=True):
    """The room box (6 x 4 x 3 m, normals in) as an OBJ: floor, ceiling and walls as objects, each with
    its material."""
    box = scenes.room().mesh
    normals = box.face_normals
    kind = np.where(normals[:, 2] > 0.9, 0, np.where(normals[:, 2] < -0.9, 1, 2))
    names, kd = ["floor", "ceiling", "walls"], {"floor": (0.3, 0.2, 0.1), "ceiling": (0.9, 0.9, 0.9),
                                                 "walls": (0.6, 0.6, 0.5)}
    lines = ["mtllib room.mtl"] if materials else []
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in box.vertices]
    for k, name in enumerate(names):
        lines += [f"o {name}"] + ([f"usemtl {name}"] if materials else [])
        lines += [f"f {a + 1} {b + 1} {c + 1}" for (a, b, c), kk in zip(box.faces, kind) if kk == k]
    (folder / "room.obj").write_text("\n".join(lines) + "\n")
    (folder / "room.mtl").write_text("".join(f"newmtl {n}\nKd {r} {g} {b}\n" for n, (r, g, b) in kd.items()))
    return kd


def test_obj_materials_are_read_as_luminance(tmp_path):
    kd = _box_obj(tmp_path)
    mesh = load_mesh(str(tmp_path / "room.obj"))
    rho = mesh.face_properties["reflectance"]
    for name, (r, g, b) in kd.items():
        assert np.allclose(rho[mesh.parts[name]], 0.2126 * r + 0.7152 * g + 0.0722 * b)
    (tmp_path / "room.mtl").write_text("newmtl floor\nKd 1.5 0 0\n")
    with pytest.raises(TorchlightError, match=r"room.mtl: line 2: Kd = '1.5 0 0'; expected three numbers in \[0, 1\]"):
        load_mesh(str(tmp_path / "room.obj"))
    (tmp_path / "room.mtl").unlink()
    with pytest.warns(UserWarning, match="material library 'room.mtl' is not there"):
        mesh = load_mesh(str(tmp_path / "room.obj"))
    assert np.isnan(mesh.face_properties["reflectance"]).all()


def test_gltf_base_colour_and_ply_property(tmp_path):
    box = trimesh.creation.box((1, 1, 1))
    box.visual = trimesh.visual.TextureVisuals(material=trimesh.visual.material.PBRMaterial(
        baseColorFactor=[0.2, 0.6, 0.4, 1.0]))
    box.export(tmp_path / "box.glb")
    rho = load_mesh(str(tmp_path / "box.glb")).face_properties["reflectance"]
    assert np.allclose(rho, 0.2126 * 51 / 255 + 0.7152 * 153 / 255 + 0.0722 * 102 / 255, atol=1e-3)  # stored as bytes
    # A PLY's own face property of that name.
    from torchlight.scene.mesh import write_ply
    from torchlight.scene.reflectance import has_reflectances

    room = scenes.room().mesh
    values = np.linspace(0.1, 0.6, len(room.faces))
    write_ply(str(tmp_path / "room.ply"), room.vertices, room.faces, {}, {"reflectance": values})
    scene = Scene.from_mesh(str(tmp_path / "room.ply"))
    assert has_reflectances(scene)
    assert np.allclose(scene_reflectance(scene)[0], values[scene.mesh.face_index], atol=1e-6)


def test_classes_and_defaults_on_the_office():
    scene = Scene.from_mesh(scenes.office().mesh)
    classes = surface_classes(scene)
    for part, name in (("floor", "floor"), ("ceiling", "ceiling"), ("walls", "walls"), ("desk", "furniture"),
                       ("partition", "furniture")):
        assert (classes[scene.part_faces(part)] == CLASSES.index(name)).all(), part
    values, lines = scene_reflectance(scene, reflectance_overrides(["ceiling=0.8", "part:partition=0.3"]))
    assert np.allclose(values[scene.part_faces("floor")], DEFAULTS["floor"])
    assert np.allclose(values[scene.part_faces("ceiling")], 0.8) and np.allclose(values[scene.part_faces("partition")], 0.3)
    assert "defaults where the file gives none" in lines[0]
    for bad in ("roof=0.5", "ceiling=1.2", "ceiling"):
        with pytest.raises(TorchlightError, match="--reflectance"):
            reflectance_overrides([bad])


def test_simulate_uses_the_materials_and_the_overrides(tmp_path, capsys):
    _box_obj(tmp_path)
    lights = tmp_path / "lights.json"
    lights.write_text(json.dumps({"lights": [{"position": [3, 2, 3], "normal": [0, 0, -1], "power": 1000}]}))
    base = ["simulate", str(tmp_path / "room.obj"), "--lights", str(lights), "--bounces", "2", "--quiet"]
    assert main([*base, "--out", str(tmp_path / "mtl")]) == 0
    faces = len(scenes.room().mesh.faces)
    assert f"reflectances: {faces} of {faces} faces from" in capsys.readouterr().out
    assert main([*base, "--albedo", "face:reflectance", "--out", str(tmp_path / "face")]) == 0
    a, b = (read_samples(str(tmp_path / d / "samples.csv"))["irradiance"] for d in ("mtl", "face"))
    assert np.array_equal(a, b)  # the materials are what --albedo face:reflectance reads
    assert main([*base, "--reflectance", "ceiling=0.2", "--out", str(tmp_path / "dark")]) == 0
    c = read_samples(str(tmp_path / "dark" / "samples.csv"))["irradiance"]
    assert c.mean() < a.mean()  # a darker ceiling returns less light
    code = main([*base, "--reflectance", "ceiling=0.2", "--albedo", "0.5", "--out", str(tmp_path / "both")])
    assert code == 2 and "--reflectance and --albedo both set" in capsys.readouterr().err

"""`torchlight export` of a located result: the GLB read strictly (and by trimesh), its lights and
illuminance as stated; the Radiance file rendered by rtrace -I against torchlight's simulation."""
import json
import math
import struct

import numpy as np
import pytest
import torch
import trimesh

from torchlight.cli import main
from torchlight.forward.direct import texel_irradiance
from torchlight.forward.lights import Lights
from torchlight.forward.radiosity import simulate
from torchlight.io.radiance import rtrace_irradiance
from torchlight.scene import Scene, scenes

COMPONENT = {5126: ("<f4", 4), 5125: ("<u4", 4)}
WIDTH = {"SCALAR": 1, "VEC3": 3}


def read_glb(path: str) -> tuple[dict, dict]:
    """The JSON and the accessors' arrays of a GLB, checking the container as the spec demands: header,
    a JSON then a BIN chunk, 4-byte alignment, every view inside the buffer, every accessor inside its
    view, POSITION's min and max."""
    data = open(path, "rb").read()
    magic, version, length = struct.unpack("<III", data[:12])
    assert (magic, version, length) == (0x46546C67, 2, len(data))
    json_length, json_type = struct.unpack("<II", data[12:20])
    assert json_type == 0x4E4F534A and json_length % 4 == 0
    document = json.loads(data[20:20 + json_length])
    at = 20 + json_length
    bin_length, bin_type = struct.unpack("<II", data[at:at + 8])
    assert bin_type == 0x004E4942 and at + 8 + bin_length == len(data)
    binary = data[at + 8:]
    assert document["asset"]["version"] == "2.0" and document["buffers"] == [{"byteLength": bin_length}]
    arrays = {}
    for k, accessor in enumerate(document["accessors"]):
        view = document["bufferViews"][accessor["bufferView"]]
        assert view["byteOffset"] % 4 == 0 and view["byteOffset"] + view["byteLength"] <= bin_length
        dtype, size = COMPONENT[accessor["componentType"]]
        width = WIDTH[accessor["type"]]
        assert accessor["count"] * width * size <= view["byteLength"]
        array = np.frombuffer(binary, dtype, accessor["count"] * width, view["byteOffset"]).reshape(accessor["count"], -1)
        if "min" in accessor:
            assert np.allclose(array.min(0), accessor["min"]) and np.allclose(array.max(0), accessor["max"])
        arrays[k] = array
    return document, arrays


@pytest.fixture(scope="module")
def located(tmp_path_factory):
    out = tmp_path_factory.mktemp("located")
    assert main(["locate", "builtin:office", "--target", "builtin:office", "--out", str(out), "--quiet"]) == 0
    return out


def test_gltf_holds_the_mesh_its_illuminance_and_the_lights(located, tmp_path):
    glb = tmp_path / "office.glb"
    assert main(["export", str(located), "--gltf", str(glb), "--quiet"]) == 0
    document, arrays = read_glb(str(glb))
    primitive = document["meshes"][0]["primitives"][0]
    position, color, lux = (arrays[primitive["attributes"][a]] for a in ("POSITION", "COLOR_0", "_ILLUMINANCE"))
    indices = arrays[primitive["indices"]].reshape(-1, 3)
    built = scenes.get("office")
    scene = Scene.from_mesh(built.mesh)
    assert len(position) == len(scene.mesh.vertices) and indices.max() < len(position)
    assert np.array_equal(indices, scene.mesh.input_faces)
    # The illuminance is torchlight's simulation of the located lights at the vertices (direct light).
    lights = Lights.from_json(str(located / "lights.json"))
    expected = simulate(scene, lights, bounces=0, progress=False).at_vertices().numpy()
    assert np.allclose(lux[:, 0], expected, rtol=1e-5, atol=1e-3) and expected.max() > 100
    reference = document["extras"]["color_reference_lux"]
    assert np.allclose(color, np.clip(expected / reference, 0, 1)[:, None], atol=1e-6)
    # The lights: one spot per light, aimed along its normal, its peak intensity in candela (Φ/π).
    spots = document["extensions"]["KHR_lights_punctual"]["lights"]
    assert len(spots) == len(lights) and "KHR_lights_punctual" in document["extensionsUsed"]
    for k, node in enumerate(document["nodes"][1:]):
        assert node["extensions"]["KHR_lights_punctual"]["light"] == k
        assert spots[k]["intensity"] == pytest.approx(float(lights.power[k]) / math.pi, rel=1e-6)
        x, y, z, w = node["rotation"]
        q = trimesh.transformations.quaternion_matrix([w, x, y, z])[:3, :3]
        assert np.allclose(q @ [0, 0, -1], lights.normal[k].numpy(), atol=1e-5)
        assert np.allclose(node["translation"], lights.position[k].numpy(), atol=1e-5)
    loaded = trimesh.load(str(glb), force="mesh")
    assert len(loaded.faces) == len(indices)


def test_radiance_export_renders_as_torchlight_simulates(located, tmp_path):
    rad = tmp_path / "office.rad"
    assert main(["export", str(located), "--radiance", str(rad), "--albedo", "0.5"]) == 0
    scene = Scene.from_mesh(scenes.get("office").mesh)
    lights = Lights.from_json(str(located / "lights.json"))
    rc, centre, normal = scene.texel_points()
    pick = torch.arange(0, len(centre), 7)
    ours = texel_irradiance(scene, lights)[rc[pick, 0], rc[pick, 1]].numpy()
    points, normals = centre[pick].numpy().astype(np.float64), normal[pick].numpy().astype(np.float64)
    theirs = rtrace_irradiance(rad.read_text(), points + 1e-3 * normals, normals,
                               params=["-ab", "0", "-ds", "0.01", "-dj", "0", "-dt", "0", "-dc", "1"])
    lit = theirs > 0.05 * theirs.max()
    relative = np.abs(ours[lit] - theirs[lit]) / theirs[lit]
    print(f"Radiance export: {lit.sum()} lit points, p50 {np.percentile(relative, 50):.4f}, "
          f"p95 {np.percentile(relative, 95):.4f}")
    assert lit.sum() > 500 and np.percentile(relative, 95) <= 0.02, np.percentile(relative, [50, 95])


def test_export_refuses_what_it_cannot_do(located, tmp_path, capsys):
    assert main(["export", str(located)]) == 2
    assert "say what to write" in capsys.readouterr().err
    assert main(["export", str(tmp_path), "--gltf", str(tmp_path / "x.glb")]) == 2
    assert "give --mesh" in capsys.readouterr().err
    assert main(["export", str(tmp_path), "--mesh", "builtin:office", "--gltf", str(tmp_path / "x.glb")]) == 2
    assert "lights file not found" in capsys.readouterr().err
    assert not (tmp_path / "x.glb").exists()

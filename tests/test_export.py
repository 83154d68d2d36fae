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
from torchlight.io.radiance import WHITE_EFFICACY, rtrace_irradiance
from torchlight.examples import scenes
from torchlight.scene import Scene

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
    assert main(["locate", "--direct-only", "builtin:office", "--target", "builtin:office", "--out", str(out), "--quiet"]) == 0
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


def test_gltf_file_is_json_with_the_glb_s_document_and_buffer(located, tmp_path):
    """``--gltf x.gltf`` writes JSON glTF (its buffer embedded as a data URI): the GLB's document and bytes
    in the other container, which trimesh reads as the same mesh; any other suffix is refused."""
    import base64

    glb, gltf = tmp_path / "office.glb", tmp_path / "office.gltf"
    assert main(["export", str(located), "--gltf", str(glb), "--quiet"]) == 0
    assert main(["export", str(located), "--gltf", str(gltf), "--quiet"]) == 0
    document = json.loads(gltf.read_text(encoding="utf-8"))  # text, not GLB bytes
    uri = document["buffers"][0].pop("uri")
    prefix = "data:application/octet-stream;base64,"
    assert uri.startswith(prefix)
    binary = base64.b64decode(uri[len(prefix):])
    glb_document, _ = read_glb(str(glb))
    assert document == glb_document
    data = glb.read_bytes()
    assert binary == data[len(data) - len(binary):] and len(binary) == document["buffers"][0]["byteLength"]
    a, b = trimesh.load(str(glb), force="mesh"), trimesh.load(str(gltf), force="mesh")
    assert np.array_equal(a.faces, b.faces) and np.allclose(a.vertices, b.vertices)
    # Either file opens again with the mesh's named parts, face for face.
    from torchlight.scene.mesh import load_mesh

    parts = Scene.from_mesh(scenes.get("office").mesh).mesh.parts
    for path in (glb, gltf):
        again = load_mesh(str(path))
        assert all(np.array_equal(again.parts.get(name), faces) for name, faces in parts.items()), path
    assert main(["export", str(located), "--gltf", str(tmp_path / "office.obj"), "--quiet"]) == 2
    assert not (tmp_path / "office.obj").exists()


def against_rtrace(scene, lights, text: str, every: int, ds: float, title: str) -> np.ndarray:
    """torchlight's direct light at every ``every``-th texel against ``rtrace -I -ab 0`` on the scene text
    (Radiance's photometric convention, as ies2rad's: lx = 179 x rtrace -I): the relative difference at
    the points Radiance gives over 5 % of its maximum, printed."""
    rc, centre, normal = scene.texel_points()
    pick = torch.arange(0, len(centre), every)
    ours = texel_irradiance(scene, lights)[rc[pick, 0], rc[pick, 1]].numpy()
    points, normals = centre[pick].numpy().astype(np.float64), normal[pick].numpy().astype(np.float64)
    theirs = WHITE_EFFICACY * rtrace_irradiance(text, points + 1e-3 * normals, normals,
                                                params=["-ab", "0", "-ds", f"{ds:g}", "-dj", "0", "-dt", "0", "-dc", "1"])
    lit = theirs > 0.05 * theirs.max()
    relative = np.abs(ours[lit] - theirs[lit]) / theirs[lit]
    print(f"{title}: {lit.sum()} lit points, p50 {np.percentile(relative, 50):.4f}, "
          f"p95 {np.percentile(relative, 95):.4f}, peak {theirs.max():.0f} lx")
    return relative


def test_radiance_export_renders_as_torchlight_simulates(located, tmp_path):
    rad = tmp_path / "office.rad"
    assert main(["export", str(located), "--radiance", str(rad), "--albedo", "0.5"]) == 0
    relative = against_rtrace(Scene.from_mesh(scenes.get("office").mesh), Lights.from_json(str(located / "lights.json")),
                              rad.read_text(), 7, 0.01, "Radiance export")
    assert len(relative) > 500 and np.percentile(relative, 95) <= 0.02, np.percentile(relative, [50, 95])


def test_export_refuses_what_it_cannot_do(located, tmp_path, capsys):
    assert main(["export", str(located)]) == 2
    assert "say what to write" in capsys.readouterr().err
    assert main(["export", str(tmp_path), "--gltf", str(tmp_path / "x.glb")]) == 2
    assert "give --mesh" in capsys.readouterr().err
    assert main(["export", str(tmp_path), "--mesh", "builtin:office", "--gltf", str(tmp_path / "x.glb")]) == 2
    assert "lights file not found" in capsys.readouterr().err
    assert not (tmp_path / "x.glb").exists()


@pytest.fixture(scope="module")
def located_luminaires(tmp_path_factory):
    """A locate with an asymmetric luminaire (I(C) with no symmetry, so a mirrored or turned distribution
    shows) as the standard light, on a target made by four of them, one on a wall."""
    from tests.photometry_files import ies_text

    out = tmp_path_factory.mktemp("luminaires")
    ies = out / "asymmetric.ies"
    ies.write_text(ies_text(exponent=2.0, gamma=np.arange(0, 90.01, 1.0), lumens=2000.0, symmetry="none",
                            peak=2000.0 * 3 / (2 * math.pi)))
    truth = scenes.office_light_sets()["4 lights"]
    truth.to_json(str(out / "truth.json"))
    assert main(["simulate", "builtin:office", "--lights", str(out / "truth.json"), "--luminaire", str(ies),
                 "--out", str(out / "sim"), "--quiet"]) == 0
    assert main(["locate", "--direct-only", "builtin:office", "--target", str(out / "sim" / "samples.csv"), "--luminaire", str(ies),
                 "--power", "100", "--out", str(out / "found"), "--quiet"]) == 0
    return out / "found"


def test_radiance_export_of_luminaires_renders_as_torchlight_simulates(located_luminaires, tmp_path):
    rad = tmp_path / "office.rad"
    assert main(["export", str(located_luminaires), "--radiance", str(rad), "--albedo", "0.5"]) == 0
    text = rad.read_text()
    lights = Lights.from_json(str(located_luminaires / "lights.json"))
    assert lights.luminaire is not None and text.count(" brightdata ") == len(lights) == 4
    assert (tmp_path / "office.dat").exists() and str(tmp_path / "office.dat") in text
    relative = against_rtrace(Scene.from_mesh(scenes.get("office").mesh), lights, text, 7, 0.01,
                              "Radiance export of luminaires")
    assert len(relative) > 500 and np.percentile(relative, 95) <= 0.02, np.percentile(relative, [50, 95])


@pytest.mark.parametrize("shape, opening", [("rectangle", (0.3, 0.6, 0.0)), ("circle", (-0.4, -0.4, 0.0)),
                                            ("ellipse", (-0.3, -0.5, 0.0))])
def test_radiance_export_of_an_opening_renders_as_torchlight_simulates(tmp_path, shape, opening):
    # A luminaire with a luminous opening, turned on a wall, and another on the ceiling: far from the
    # opening both simulators see a point source; the near field (closer than 5 opening sizes) is the
    # opening integrated, in Radiance by its own sampling of the polygon or ring.
    from tests.photometry_files import ies_text
    from torchlight.forward.luminaire import Luminaire
    from torchlight.io.radiance import luminaire_data, scene_to_rad

    path = tmp_path / f"{shape}.ies"
    path.write_text(ies_text(exponent=1.0, gamma=np.arange(0, 90.01, 1.0), lumens=2000.0, symmetry="none",
                             opening=opening, peak=2000.0 / math.pi))
    luminaire = Luminaire.from_file(str(path))
    assert luminaire.opening.shape == shape
    lights = Lights.create([[2.0, 2.0, 3.0], [4.5, 0.0, 2.2]], [[0, 0, -1.0], [0, 1.0, 0]], [2000.0, 1000.0],
                           luminaire=luminaire, aim=torch.tensor([[0.6, 0.8, 0.0], [0.0, 0.0, 1.0]]))
    scene = Scene.from_mesh(scenes.room().mesh)
    data = tmp_path / "lum.dat"
    data.write_text(luminaire_data(luminaire))
    text = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, albedo=0.5, data_file=str(data), light_lift=0.0)
    relative = against_rtrace(scene, lights, text, 3, 0.02, shape)
    assert len(relative) > 300 and np.percentile(relative, 95) <= 0.02, np.percentile(relative, [50, 95])


def test_radiance_export_of_a_mix_of_products_renders_as_torchlight_simulates(tmp_path, capsys):
    # A catalogue's mixed design: two products, each light on its own product's data file. Written by
    # `export` from a lights.json that names both files, rendered by rtrace against torchlight's direct
    # light, which reads each light by its own photometry.
    from tests.photometry_files import ies_text

    narrow, wide = tmp_path / "narrow.ies", tmp_path / "wide.ies"
    narrow.write_text(ies_text(exponent=6.0, gamma=np.arange(0, 90.01, 1.0), lumens=3000.0, peak=3000.0 * 7 / (2 * math.pi)))
    wide.write_text(ies_text(exponent=1.0, gamma=np.arange(0, 90.01, 1.0), lumens=1500.0, peak=1500.0 / math.pi))
    entries = [{"position": p, "normal": [0, 0, -1], "power": w, "luminaire": str(f)} for p, w, f in (
        ([1.5, 1.5, 2.999], 3000.0, narrow), ([3.5, 2.5, 2.999], 1500.0, wide), ([2.0, 3.0, 2.999], 2000.0, narrow))]
    folder = tmp_path / "design"
    folder.mkdir()
    (folder / "lights.json").write_text(json.dumps({"lights": entries}))
    lights = Lights.from_json(str(folder / "lights.json"))
    assert lights.mixed and lights.kind.tolist() == [0, 1, 0]
    rad = tmp_path / "mixed.rad"
    assert main(["export", str(folder), "--mesh", "builtin:room", "--radiance", str(rad), "--albedo", "0.5"]) == 0
    assert "mixed_1.dat" in capsys.readouterr().out and (tmp_path / "mixed_2.dat").exists()
    text = rad.read_text()
    assert text.count("mixed_1.dat") == 2 and text.count("mixed_2.dat") == 1
    scene = Scene.from_mesh(scenes.room().mesh)
    relative = against_rtrace(scene, lights, text, 3, 0.02, "mixed products")
    assert len(relative) > 300 and np.percentile(relative, 95) <= 0.02, np.percentile(relative, [50, 95])
    # Written back, each light names its own file.
    lights.to_json(str(tmp_path / "again.json"))
    again = json.loads((tmp_path / "again.json").read_text())["lights"]
    assert [e["luminaire"] for e in again] == [str(narrow), str(wide), str(narrow)]


def test_gltf_of_luminaires_states_their_peak_candela(located_luminaires, tmp_path):
    # Each spot's intensity is its luminaire's peak in candela at its own flux: the file's largest
    # candela value (the analytic shape it was written from, at the stored angles) per lumen of the file.
    from tests.photometry_files import STORED_C, shape

    glb = tmp_path / "office.glb"
    assert main(["export", str(located_luminaires), "--gltf", str(glb), "--quiet"]) == 0
    document, _ = read_glb(str(glb))
    lights = Lights.from_json(str(located_luminaires / "lights.json"))
    peak_cd = shape(STORED_C["none"][:, None], np.arange(0, 90.01, 1.0)[None], "none", 2.0, 2000.0 * 3 / (2 * math.pi)).max()
    spots = document["extensions"]["KHR_lights_punctual"]["lights"]
    assert len(spots) == len(lights) == 4
    for k, spot in enumerate(spots):
        expected = float(lights.power[k]) * peak_cd / lights.luminaire.photometry.flux
        assert spot["intensity"] == pytest.approx(expected, rel=1e-4)
    assert len(trimesh.load(str(glb), force="mesh").faces) == len(scenes.get("office").mesh.faces)

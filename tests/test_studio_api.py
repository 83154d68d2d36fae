"""The studio's backend through FastAPI's test client: the scene as binary arrays, a locate on faces
painted as the page paints them (the error it reports recomputed here by the forward model), and bad
requests (a file that is no mesh, an oversized upload, malformed paint), each one clear 4xx line after
which the server keeps serving."""
import io
import struct

import numpy as np
import pytest
import torch
from fastapi.testclient import TestClient

from torchlight.forward.direct import irradiance
from torchlight.intent.targets import FaceTarget
from torchlight.inverse.sampling import texel_points
from torchlight.scene import scenes
from torchlight.studio.server import MESH_MAGIC, create_app, paint_message


@pytest.fixture(scope="module")
def client():
    return TestClient(create_app())  # the built-in office


def desks_and_floor(mesh):
    """Per face of ``mesh``: desk tops (up-facing, 0.5-1.2 m high) 500 lx, the floor 300 lx, the rest
    unpainted (NaN)."""
    v = mesh.vertices[mesh.faces]  # [F, 3, 3]
    normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    up = normal[:, 2] / np.linalg.norm(normal, axis=1) > 0.99
    height = v[:, :, 2].mean(1)
    level = np.full(len(mesh.faces), np.nan)
    level[up & (height > 0.5) & (height < 1.2)] = 500.0
    level[up & (height < 1e-3)] = 300.0
    return level


def test_scene_arrives_as_binary_arrays(client):
    summary = client.get("/api/scene").json()
    body = client.get("/api/scene/mesh").content
    assert body[:8] == MESH_MAGIC
    v, f = struct.unpack("<II", body[8:16])
    assert (v, f) == (summary["vertices"], summary["faces"])
    vertices = np.frombuffer(body, "<f4", 3 * v, 16).reshape(v, 3)
    faces = np.frombuffer(body, "<u4", 3 * f, 16 + 12 * v).reshape(f, 3)
    mesh = client.app.state.studio.scene.mesh
    assert np.allclose(vertices, mesh.vertices, atol=1e-6) and np.array_equal(faces, mesh.faces)
    assert len(summary["face_plane"]) == f and summary["mount_planes"]


def test_locate_on_painted_faces(client):
    studio = client.app.state.studio
    scene = studio.scene
    level = desks_and_floor(scene.mesh)
    response = client.post("/api/locate", content=paint_message(level))
    assert response.status_code == 200, response.text
    answer = response.json()
    assert answer["painted_faces"] == int((~np.isnan(level)).sum())  # what the page sent is what locate got
    position = torch.tensor([light["position"] for light in answer["lights"]])
    normal = torch.tensor([light["normal"] for light in answer["lights"]])
    assert len(position) >= 4
    assert torch.all(normal[:, 2] < -0.99) and torch.all((position[:, 2] - 3.0).abs() < 1e-3)  # on the ceiling
    # The reported error, recomputed by the forward model at every painted texel.
    from torchlight.forward.lights import Lights

    lights = Lights.create(position, normal, [light["power"] for light in answer["lights"]],
                           [light["size"] for light in answer["lights"]])
    fit = texel_points(scene, FaceTarget(scene, level), painted_only=True)
    model = irradiance(fit.position, fit.normal, lights, scene=scene, progress=False)
    assert fit.intent.relative_error(model, fit.area) == pytest.approx(answer["error"], rel=1e-3)
    assert answer["error"] <= 0.36


@pytest.mark.parametrize("body, says", [
    (b"nonsense", "TLPAINT1"),
    (paint_message(np.full(5, 100.0)), "the scene has"),
    (paint_message(np.full(5, 100.0))[:-4], "the scene has"),
])
def test_malformed_paint_is_one_clear_error(client, body, says):
    response = client.post("/api/locate", content=body)
    assert response.status_code == 400 and says in response.json()["detail"]
    assert client.get("/api/scene").status_code == 200


def test_bad_levels_and_empty_paint_are_refused(client):
    faces = client.get("/api/scene").json()["faces"]
    negative = np.full(faces, np.nan)
    negative[0] = -5.0
    for level, says in ((negative, "negative"), (np.full(faces, np.nan), "no face is painted")):
        response = client.post("/api/locate", content=paint_message(level))
        assert response.status_code == 400 and says in response.json()["detail"], response.text
    truncated = paint_message(np.full(faces, 100.0))[:-4]
    assert client.post("/api/locate", content=truncated).status_code == 400
    assert client.get("/api/scene").status_code == 200


def test_uploads():
    app = create_app(scenes.get("room").mesh, "builtin:room", max_upload=200_000)
    client = TestClient(app)
    before = client.get("/api/scene").json()
    # Not a mesh file name, bytes that are no mesh, and more than the limit: refused, the scene kept.
    for name, body, status in (("notes.txt", b"hello", 400), ("room.ply", b"this is not a PLY file", 400),
                               ("room.obj", b"v 0 0 0\n" * 50_000, 413)):
        response = client.post(f"/api/scene?name={name}", content=body)
        assert response.status_code == status, response.text
        assert name in response.json()["detail"]
        assert client.get("/api/scene").json() == before
    # A real mesh becomes the scene.
    data = io.BytesIO()
    scenes.get("room").mesh.export(data, file_type="ply")
    response = client.post("/api/scene?name=room.ply", content=data.getvalue())
    assert response.status_code == 200, response.text
    assert response.json()["faces"] == before["faces"] and response.json()["source"] == "room.ply"

"""The studio's backend through FastAPI's test client: the scene as binary arrays, a locate on faces
painted as the page paints them (the error it reports recomputed here by the forward model), and bad
requests (a file that is no mesh, an oversized upload, malformed paint), each one clear 4xx line after
which the server keeps serving."""
import io
import struct

import numpy as np
import pytest
import torch
import trimesh
from fastapi.testclient import TestClient

from torchlight.forward.direct import irradiance
from torchlight.intent.targets import FaceTarget
from torchlight.examples import scenes
from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.studio.messages import MESH_MAGIC, paint_message
from torchlight.studio.server import create_app
from torchlight.studio.state import lights_json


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
    mesh = client.app.state.studio.workspace.scene.mesh
    assert np.allclose(vertices, mesh.vertices, atol=1e-6) and np.array_equal(faces, mesh.faces)
    assert len(summary["face_plane"]) == f and summary["mount_planes"]


def test_locate_on_painted_faces(client):
    from types import SimpleNamespace

    from torchlight.cli.locate import locate_report
    from torchlight.inverse.mounts import make_mount

    studio = client.app.state.studio.workspace
    scene = studio.scene
    level = desks_and_floor(scene.mesh)
    default = make_mount(scene)
    planes = ",".join(str(p) for p in torch.nonzero(default.planes)[:, 0].tolist())
    response = client.post(f"/api/locate?mount={planes}", content=paint_message(level))  # the default, as chosen
    assert response.status_code == 200, response.text
    answer = response.json()
    assert answer["painted_faces"] == int((~np.isnan(level)).sum())  # what the page sent is what locate got
    assert "chosen in the studio" in answer["mount"]
    position = torch.tensor([light["position"] for light in answer["lights"]])
    normal = torch.tensor([light["normal"] for light in answer["lights"]])
    assert len(position) >= 4
    assert torch.all(normal[:, 2] < -0.99) and torch.all((position[:, 2] - 3.0).abs() < 1e-3)  # on the ceiling
    plane = torch.tensor([light["plane"] for light in answer["lights"]])
    assert torch.allclose(default.keep_on(scene, position, plane), position, atol=0.01)  # on the default's texels
    # One error: the answer's is its report's, the report the CLI writes for the same lights (every covered
    # texel), and that error recomputed by the forward model at every covered texel.
    lights = Lights.create(position, normal, [light["power"] for light in answer["lights"]],
                           [light["size"] for light in answer["lights"]])
    cli, _, _ = locate_report(scene, FaceTarget(scene, level), SimpleNamespace(lights=lights, completion=None))
    assert answer["error"] == answer["report"]["error"] == pytest.approx(cli.error, rel=1e-5)
    assert [(r["name"], r["area"]) for r in answer["report"]["regions"]] == [(r.name, r.area) for r in cli.regions]
    for ours, theirs in zip(answer["report"]["regions"], cli.regions):
        assert ours["mean"] == pytest.approx(theirs.mean, rel=1e-5) and ours["u0"] == pytest.approx(theirs.u0, rel=1e-4)
    rc, centre, texel_normal = scene.texel_points()
    model = irradiance(centre, texel_normal, lights, scene=scene, progress=False)
    area = scene.atlas.coverage[rc[:, 0], rc[:, 1]] * scene.atlas.texel ** 2
    intent = FaceTarget(scene, level).intent_at_texels(scene)
    assert intent.relative_error(model, area) == pytest.approx(answer["error"], rel=1e-5)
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
    # The page's files are served, nothing around them.
    assert client.get("/").status_code == 200 and client.get("/static/studio.js").status_code == 200
    for path in ("/static/../server.py", "/static/%2e%2e/server.py", "/static/..%2fserver.py"):
        assert client.get(path).status_code == 404
    # A real mesh becomes the scene.
    data = io.BytesIO()
    scenes.get("room").mesh.export(data, file_type="ply")
    response = client.post("/api/scene?name=room.ply", content=data.getvalue())
    assert response.status_code == 200, response.text
    assert response.json()["faces"] == before["faces"] and response.json()["source"] == "room.ply"


def wait(client, job_id, until, timeout=120.0):
    """Polls the job until ``until(state)``; the last state."""
    import time

    end = time.monotonic() + timeout
    while True:
        state = client.get(f"/api/jobs/{job_id}").json()
        if until(state) or time.monotonic() > end:
            return state
        time.sleep(0.02)


def test_a_locate_cancelled_midway_stops_cleanly_and_the_server_goes_on(client):
    body = paint_message(desks_and_floor(client.app.state.studio.workspace.scene.mesh))
    started = client.post("/api/jobs", content=body)
    assert started.status_code == 202, started.text
    job = started.json()["id"]
    assert client.post("/api/jobs", content=body).status_code == 409  # one locate at a time
    midway = wait(client, job, lambda s: s["status"] != "running" or s["fraction"] > 0.05)
    assert midway["status"] == "running" and midway["stage"] == "power sweep"  # past sampling, not done
    assert client.get("/api/session").json()["job"]["id"] == job  # a page opened now takes it up
    assert client.delete(f"/api/jobs/{job}").status_code == 200
    ended = wait(client, job, lambda s: s["status"] != "running")
    assert ended["status"] == "cancelled" and "result" not in ended
    # Its clock stopped when it did: asked again later, the same elapsed time.
    import time

    time.sleep(0.3)
    assert client.get(f"/api/jobs/{job}").json()["elapsed"] == ended["elapsed"] > 0
    assert client.get("/api/session").json()["job"] is None
    # The server goes on: the next locate runs to its end.
    again = client.post("/api/jobs", content=body).json()["id"]
    done = wait(client, again, lambda s: s["status"] != "running")
    assert done["status"] == "done" and done["fraction"] == 1.0 and len(done["result"]["lights"]) >= 4
    assert client.get("/api/jobs/nonsense").status_code == 404


def test_progress_and_cancel_over_the_websocket(client):
    body = paint_message(desks_and_floor(client.app.state.studio.workspace.scene.mesh))
    job = client.post("/api/jobs", content=body).json()["id"]
    with client.websocket_connect(f"/api/jobs/{job}/watch") as socket:
        states = [socket.receive_json()]
        socket.send_text("what?")  # answered, ignored
        socket.send_bytes(b"\x00\xff")
        warnings = 0
        while warnings < 2:
            message = socket.receive_json()
            if "warning" in message:
                warnings += 1
            else:
                states.append(message)
        while states[-1]["fraction"] <= 0.05:
            states.append(socket.receive_json())
        socket.send_text("cancel")
        while states[-1]["status"] == "running":
            message = socket.receive_json()
            if "warning" not in message:
                states.append(message)
    fractions = [s["fraction"] for s in states]
    assert fractions == sorted(fractions) and states[-1]["status"] == "cancelled"
    with client.websocket_connect("/api/jobs/none/watch") as socket:
        assert socket.receive_json()["status"] == "failed"


def test_a_job_outside_the_server_is_cancelled_at_its_first_checkpoint():
    from torchlight.inverse.locate import locate
    from torchlight.progress import Cancelled, Job

    scene = scenes.get("office")
    from torchlight.scene import Scene

    scene = Scene.from_mesh(scene.mesh)
    job = Job()
    job.cancel()
    with job.running(), pytest.raises(Cancelled):
        locate(scene, FaceTarget(scene, desks_and_floor(scene.mesh)), progress=False)


def test_edits_are_seen_as_a_fresh_scene_computes_them(client):
    from torchlight.studio.workspace import Workspace

    scene = client.app.state.studio.workspace.scene
    level = desks_and_floor(scene.mesh)
    assert client.put("/api/paint", content=paint_message(level)).json()["painted_faces"] == int((~np.isnan(level)).sum())
    lights = [dict(light, power=3000.0) for light in lights_json(scenes.get("office").lights)]  # lm: near the paint
    first = client.post("/api/achieved", json={"lights": lights}).json()
    moved = [dict(light) for light in lights]
    moved[0] = dict(moved[0], position=[moved[0]["position"][0] + 0.4, *moved[0]["position"][1:]], power=2500.0)
    edited = client.post("/api/achieved", json={"lights": moved}).json()  # the others' light from the cache
    fresh = Workspace(scenes.get("office").mesh, "fresh")
    expected = fresh.per_face(fresh.model(Lights.from_dict({"lights": moved}, "moved")))
    assert np.allclose(edited["achieved"], expected.numpy(), rtol=1e-4, atol=1e-3)
    assert not np.allclose(edited["achieved"], first["achieved"], rtol=1e-2)
    # The report's painted error: that at every covered texel, recomputed here by the forward model.
    rc, centre, normal = scene.texel_points()
    model = irradiance(centre, normal, Lights.from_dict({"lights": moved}, "moved"), scene=scene, progress=False)
    intent = FaceTarget(scene, level).intent_at_texels(scene)
    area = scene.atlas.coverage[rc[:, 0], rc[:, 1]] * scene.atlas.texel ** 2
    assert 0.2 < edited["report"]["error"] == pytest.approx(intent.relative_error(model, area), rel=1e-5)
    # The difference view per face: its achieved light against its level (the paint gives levels only).
    painted = ~np.isnan(level)
    deviation = np.array([np.nan if x is None else x for x in edited["deviation"]])
    assert np.array_equal(np.isnan(deviation), ~painted)
    by_hand = (np.array(edited["achieved"])[painted] - level[painted]) / level[painted]
    assert np.allclose(deviation[painted], by_hand, atol=2e-4) and by_hand.min() < -0.1
    # The corners the achieved view is drawn with: the light at each (vertex, plane) pair, as the glTF
    # export evaluates it; each face corner names its pair.
    from torchlight.forward.direct import vertex_samples

    points, normals, _, vertex, _ = vertex_samples(scene)
    corners = irradiance(points, normals, Lights.from_dict({"lights": moved}, "moved"), scene=scene, progress=False)
    assert np.allclose(edited["corners"], corners.numpy(), rtol=1e-4, atol=1e-3) and corners.max() > 100
    pair = np.array(client.get("/api/scene").json()["corner_point"])
    assert np.array_equal(vertex.numpy()[pair], scene.mesh.faces.reshape(-1))
    # Interreflections on request: more light everywhere, the direct part kept.
    bounced = client.post("/api/achieved?bounces=2", json={"lights": moved}).json()
    assert np.all(np.array(bounced["achieved"]) >= np.array(edited["achieved"]) - 1e-3)
    assert np.all(np.array(bounced["corners"]) >= np.array(edited["corners"]) - 1e-3)
    assert np.mean(bounced["achieved"]) > 1.1 * np.mean(edited["achieved"])
    # The finished room's light on request (every bounce at the surfaces' reflectances, through the
    # interreflection operator), against the full radiosity simulation of the same lights there.
    from torchlight.forward.radiosity import simulate
    from torchlight.scene.reflectance import scene_reflectance

    total = client.post("/api/achieved?total=true", json={"lights": moved}).json()
    workspace, light = client.app.state.studio.workspace, Lights.from_dict({"lights": moved}, "moved")
    simulation = simulate(scene, light, bounces=8, albedo=scene_reflectance(scene)[0], progress=False)
    full = workspace.per_face(workspace.model(light, simulation=simulation)).numpy()
    got, area = np.array(total["achieved"]), scene.mesh.face_areas
    assert np.all(got >= np.array(edited["achieved"]) - 1e-3) and total["total"]
    assert abs((got * area).sum() / (full * area).sum() - 1) < 0.02
    assert np.median(np.abs(got - full) / np.maximum(full, 1.0)) < 0.03
    assert client.post("/api/achieved?total=true&bounces=2", json={"lights": moved}).status_code == 400


@pytest.mark.parametrize("body, says", [
    ({"lights": [{"position": [1, 1, 3], "normal": [0, 0, -1], "power": -4}]}, "lights[0].power"),
    ({"lights": [{"position": [1, 1], "normal": [0, 0, -1], "power": 4}]}, "lights[0].position"),
    ({"lamps": []}, "expected an object"),
])
def test_malformed_lights_are_one_clear_error(client, body, says):
    response = client.post("/api/achieved", json=body)
    assert response.status_code == 400 and says in response.json()["detail"], response.text
    assert client.post("/api/achieved", content=b"{not json").status_code == 400
    assert client.post("/api/achieved?bounces=99", json={"lights": []}).status_code == 400
    assert client.get("/api/scene").status_code == 200


def test_a_saved_spec_paints_what_the_page_painted(client):
    from torchlight.intent.paint import PaintSpec

    scene = client.app.state.studio.workspace.scene
    level = desks_and_floor(scene.mesh)
    lower, upper = np.full_like(level, np.nan), np.full_like(level, np.nan)
    walls = np.abs(scene.mesh.face_normals[:, 2]) < 0.1
    lower[walls], upper[walls & (scene.mesh.vertices[scene.mesh.faces][:, :, 1].mean(1) < 1.0)] = 75.0, 150.0
    body = paint_message(level, lower, upper)
    spec = client.post("/api/spec/save", content=body).json()
    painted = PaintSpec(scene, spec)
    faces = painted.intent_at_faces()
    for got, want in ((faces.level, level), (faces.lower, lower), (faces.upper, upper)):
        assert np.array_equal(np.isnan(got.numpy()), np.isnan(want)) and np.allclose(got.numpy()[~np.isnan(want)], want[~np.isnan(want)])
    # What the CLI's locate gets from the file is what the page's paint gives it.
    texels, page = painted.intent_at_texels(scene), FaceTarget(scene, level, lower=lower, upper=upper).intent_at_texels(scene)
    for name in ("level", "lower", "upper"):
        ours, theirs = getattr(texels, name), getattr(page, name)
        assert torch.equal(torch.isnan(ours), torch.isnan(theirs)) and torch.equal(ours.nan_to_num(-1), theirs.nan_to_num(-1))
    assert torch.equal(texels.weight > 0, page.weight > 0)
    loaded = client.post("/api/spec/load", json=spec)
    assert loaded.status_code == 200 and loaded.content[:len(body)] == body  # the same paint, and the rules' names
    from torchlight.studio.messages import parse_paint

    named = parse_paint(loaded.content, len(level))
    assert named.names == [rule["name"] for rule in spec["rules"]]
    for k, rule in enumerate(spec["rules"]):
        assert np.array_equal(np.sort(scene.mesh.face_index[named.region == k]), np.sort(rule["select"]["faces"]))
    bad = client.post("/api/spec/load", json={"rules": [{"select": {"faces": [10 ** 7]}, "level": 5}]})
    assert bad.status_code == 400 and "faces" in bad.json()["detail"]


def test_midair_planes_and_the_radiance_export():
    client = TestClient(create_app(scenes.get("room").mesh, "builtin:room"))
    before = client.get("/api/scene").json()
    after = client.post("/api/midair", json={"heights": [2.2]}).json()
    assert after["planes"] == before["planes"] + 1 and before["planes"] in after["mount_planes"]
    assert after["plane_heights"][-1] == pytest.approx(2.2)
    for body in ({"heights": [9.0]}, {"heights": "high"}, {"stacks": [[1, 2]]}):
        assert client.post("/api/midair", json=body).status_code == 400
        assert client.get("/api/scene").json()["planes"] == after["planes"]

    lights = lights_json(scenes.get("room").lights)
    text = client.post("/api/export/radiance", json={"lights": lights}).text
    assert text.count(" polygon light") == len(lights) and text.count(" polygon face") == before["faces"]
    glb = client.post("/api/export/gltf", json={"lights": lights})
    assert glb.status_code == 200 and glb.content[:4] == b"glTF"
    loaded = trimesh.load(io.BytesIO(glb.content), file_type="glb", force="mesh")
    assert len(loaded.faces) == before["faces"]


def test_a_studio_with_a_luminaire_locates_shows_and_exports_it(tmp_path):
    # torchlight studio --luminaire FILE: the lights found, shown and exported are that luminaire, aimed
    # as locate aims them; the page never names the file. Checked against the luminaire's forward model.
    from dataclasses import replace

    from tests.photometry_files import ies_text
    from torchlight.forward.luminaire import Luminaire

    path = tmp_path / "spot.ies"
    path.write_text(ies_text(exponent=8.0, gamma=np.arange(0, 90.01, 1.0), lumens=1500.0, peak=1500.0 * 9 / (2 * np.pi)))
    luminaire = Luminaire.from_file(str(path))
    client = TestClient(create_app(scenes.get("room").mesh, "builtin:room", luminaire=luminaire))
    scene = client.app.state.studio.workspace.scene
    v = scene.mesh.vertices[scene.mesh.faces]
    floor = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])[:, 2] > 0
    level = np.where(floor & (v[:, :, 2].max(1) < 1e-3), 300.0, np.nan)
    answer = client.post("/api/locate", content=paint_message(level)).json()
    assert answer["lights"] and all("aim" in light and "luminaire" not in light for light in answer["lights"])
    lights = replace(Lights.from_dict({"lights": answer["lights"]}, "answer"), luminaire=luminaire)
    rc, centre, normal = scene.texel_points()  # the error at every covered texel, as the luminaire lights it
    model = irradiance(centre, normal, lights, scene=scene, progress=False)
    area = scene.atlas.coverage[rc[:, 0], rc[:, 1]] * scene.atlas.texel ** 2
    intent = FaceTarget(scene, level).intent_at_texels(scene)
    assert intent.relative_error(model, area) == pytest.approx(answer["error"], rel=1e-4)
    # An edit is seen as the luminaire lights it (not as a square of the same flux).
    shown = client.post("/api/achieved", json={"lights": answer["lights"]}).json()
    square = client.app.state.studio.workspace.per_face(
        client.app.state.studio.workspace.model(replace(lights, luminaire=None, aim=None)))
    assert not np.allclose(shown["achieved"], square.numpy(), rtol=0.05)
    assert answer["report"]["error"] == pytest.approx(shown["report"]["error"], rel=1e-6)
    glb = client.post("/api/export/gltf", json={"lights": answer["lights"]})
    assert glb.status_code == 200 and glb.content[:4] == b"glTF"
    refused = client.post("/api/export/radiance", json={"lights": answer["lights"]})
    assert refused.status_code == 400 and "torchlight export" in refused.json()["detail"]


def test_a_loaded_specs_rule_names_are_the_reports_regions(client):
    # The office's built-in spec loaded in the studio: its rules' names are the report's regions (as the
    # CLI's report names them), a saved spec keeps them, and faces painted over on the page lose theirs.
    from types import SimpleNamespace

    from torchlight.cli.locate import locate_report
    from torchlight.examples.specs import SPECS
    from torchlight.intent.paint import PaintSpec
    from torchlight.studio.messages import parse_paint

    scene = client.app.state.studio.workspace.scene
    spec = {"units": "lux", "rules": SPECS["office"]["rules"]}
    body = client.post("/api/spec/load", json=spec).content
    assert client.put("/api/paint", content=body).status_code == 200
    lights = [dict(light, power=3000.0) for light in lights_json(scenes.get("office").lights)]
    shown = client.post("/api/achieved", json={"lights": lights}).json()["report"]
    cli, _, _ = locate_report(scene, PaintSpec(scene, spec), SimpleNamespace(lights=Lights.from_dict({"lights": lights}, "l"),
                                                                             completion=None))
    assert [r["name"] for r in shown["regions"]] == [r.name for r in cli.regions] == ["floor", "desks"]
    for ours, theirs in zip(shown["regions"], cli.regions):
        assert ours["area"] == pytest.approx(theirs.area) and ours["mean"] == pytest.approx(theirs.mean, rel=1e-5)
    saved = client.post("/api/spec/save", content=body).json()
    assert sorted(rule["name"] for rule in saved["rules"]) == ["desks", "floor"]
    paint = parse_paint(body, len(scene.mesh.faces))
    desks = paint.region == 1
    paint.level[desks], paint.region[desks] = 400.0, -1  # repainted on the page
    repainted = paint_message(paint.level, paint.lower, paint.upper, paint.region, paint.names)
    client.put("/api/paint", content=repainted)
    shown = client.post("/api/achieved", json={"lights": lights}).json()["report"]
    assert [r["name"] for r in shown["regions"]] == ["floor", "400 lx"]
    outside = paint_message(paint.level, paint.lower, paint.upper, np.where(desks, 7, paint.region), paint.names)
    for bad, says in ((body[:-3], "rule names"), (outside, "outside")):
        response = client.put("/api/paint", content=bad)
        assert response.status_code == 400 and says in response.json()["detail"], response.text


def test_messages_name_the_scene_not_an_object():
    client = TestClient(create_app(scenes.get("room").mesh, "builtin:room"))
    response = client.post("/api/spec/load", json={"rules": [{"select": {"part": "nope"}, "level": 5}]})
    detail = response.json()["detail"]
    assert response.status_code == 400 and "builtin:room" in detail and "<" not in detail, detail


def test_a_page_opened_later_takes_up_the_session():
    # What the page painted, showed and chose stays on the server (a reload loses nothing): the paint as
    # sent, the lights as last shown, the mount; mid-air planes keep the paint and lights; an upload starts over.
    client = TestClient(create_app(scenes.get("room").mesh, "builtin:room"))
    assert client.get("/api/paint").status_code == 204
    assert client.get("/api/session").json() == {"lights": [], "mount": None, "job": None}
    scene = client.app.state.studio.workspace.scene
    level = desks_and_floor(scene.mesh)
    body = paint_message(level, region=np.full(len(level), -1), names=["unused"])
    client.put("/api/paint", content=body)
    lights = [dict(light, power=1200.0) for light in lights_json(scenes.get("room").lights)]
    client.post("/api/achieved", json={"lights": lights})
    summary = client.get("/api/scene").json()
    wall = next(p for p in summary["mount_planes"] if p != summary["face_plane"][0])
    assert client.put("/api/mount", json={"planes": summary["mount_planes"], "whole": [wall]}).status_code == 200
    session = client.get("/api/session").json()
    assert client.get("/api/paint").content == body and session["lights"] == lights
    assert session["mount"] == {"planes": sorted(summary["mount_planes"]), "whole": [wall]}
    for bad in ({"planes": [999]}, {"planes": "all"}, {"walls": []}, [1, 2]):
        assert client.put("/api/mount", json=bad).status_code == 400
    assert client.post("/api/jobs?mount=1&whole=x", content=body).status_code == 400
    assert client.put("/api/mount", json={}).json() == {"mount": None}
    client.post("/api/midair", json={"heights": [2.2]})
    assert client.get("/api/paint").content == body and client.get("/api/session").json()["lights"] == lights
    data = io.BytesIO()
    scenes.get("room").mesh.export(data, file_type="ply")
    client.post("/api/scene?name=room.ply", content=data.getvalue())
    assert client.get("/api/paint").status_code == 204 and client.get("/api/session").json()["lights"] == []


def test_the_mount_the_page_chose(client):
    # On a plane the page keeps, the default rules' texels (a wall from 1.8 m, not all of it); a plane
    # chosen whole, all of it; a plane the rules give nothing to, all of it.
    from torchlight.inverse.mounts import make_mount

    workspace = client.app.state.studio.workspace
    scene, atlas = workspace.scene, workspace.scene.atlas
    default = make_mount(scene)
    planes = torch.nonzero(default.planes)[:, 0].tolist()
    assert torch.equal(workspace.mount(planes).texels, default.texels)
    banded = [p for p in planes if bool(((atlas.texel_plane == p) & atlas.mask & ~default.texels).any())]
    assert banded  # walls: mountable from 1.8 m only
    kept = [p for p in planes if p != banded[0]]
    assert torch.equal(workspace.mount(kept).texels, default.texels & (atlas.texel_plane != banded[0]))
    whole = workspace.mount(kept, whole=[banded[0]])
    assert torch.equal(whole.texels, default.texels | (atlas.mask & (atlas.texel_plane == banded[0])))
    floor = int(scene.face_plane[int(np.argmin(scene.mesh.vertices[scene.mesh.faces][:, :, 2].max(1)))])
    assert not default.planes[floor]
    assert torch.equal(workspace.mount([floor]).texels, atlas.mask & (atlas.texel_plane == floor))
    with pytest.raises(TorchlightError, match="no plane chosen"):
        workspace.mount([])


def test_a_studio_glb_opens_with_its_parts():
    client = TestClient(create_app(scenes.get("room").mesh, "builtin:room"))
    before = client.get("/api/scene").json()["parts"]
    lights = lights_json(scenes.get("room").lights)
    glb = client.post("/api/export/gltf", json={"lights": lights}).content
    after = client.post("/api/scene?name=scene.glb", content=glb).json()["parts"]
    assert {k: v for k, v in after.items() if k in before} == before and set(before) == {"room", "walls", "floor", "ceiling"}


@pytest.mark.parametrize("body, says", [
    ({"spec": "builtin:nope"}, "unknown built-in paint spec"),
    ({"spec": {"rules": []}}, '"rules" must be a non-empty list'),
    ({"spec": {"rules": [{"select": {"part": "floor"}, "level": 300}]}}, "requirements only"),
    ({"spec": {"rules": [{"select": {"part": "nope"}, "mean_min": 300}]}}, "no part named 'nope'"),
    ({"spec": "builtin:office-requirements", "maintenance": 0}, "maintenance factor in (0, 1]"),
    ({"spec": "builtin:office-requirements", "maintenance": "0.8"}, "maintenance factor in (0, 1]"),
    ({"spec": "builtin:office-requirements", "extra": 1}, 'expected {"spec"'),
    ([], 'expected {"spec"'),
])
def test_a_bad_design_request_is_one_clear_error(client, body, says):
    response = client.post("/api/design", json=body)
    detail = response.json()["detail"]
    assert response.status_code == 400 and says in detail and "\n" not in detail, response.text
    assert client.get("/api/scene").status_code == 200


def test_no_plan_before_a_design():
    assert TestClient(create_app(scenes.get("room").data, "builtin:room")).get("/api/design/plan.png").status_code == 404


def test_a_design_is_shown_in_the_light_its_edits_show():
    # The design's view (from its full simulation) and the view of an edit of its lights (through the
    # interreflection operator, at the lights' initial flux as lights.json holds it) are the same light:
    # not the maintained light for one and the initial for the other (1/MF apart).
    client = TestClient(create_app(scenes.get("room").data, "builtin:room"))
    spec = {"rules": [{"name": "floor", "select": {"part": "floor"}, "mean_min": 300, "uniformity": 0.4}]}
    design = client.post("/api/design", json={"spec": spec, "maintenance": 0.8}).json()
    assert design["meets"] and design["compliance"][0]["achieved"] >= 300
    shown = client.post("/api/achieved?total=true", json={"lights": design["lights"]}).json()
    ratio = np.array(shown["achieved"]) / np.maximum(np.array(design["achieved"]), 1e-9)
    assert abs(np.median(ratio) - 1) < 0.03, np.median(ratio)

"""The studio in a real browser: Debian's Chromium driven by Playwright, WebGL through SwiftShader.

`torchlight studio` is started on a free loopback port; the test paints the office's desk tops by mouse
drags, presses Locate and waits for the markers. It checks what the server received against what the
page painted, that every light is on the mount (the same mount rules, recomputed here), that the achieved
view differs from the painted one by the report's error, and that the screenshots show the scene.
Never skipped: scripts/install.sh installs the browser (apt's chromium) and Playwright.
"""
import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest
import torch
from PIL import Image

from torchlight.inverse.mounts import make_mount
from torchlight.scene import Scene, scenes
from torchlight.studio.messages import paint_message

CHROMIUM = "/usr/bin/chromium"
# Chromium as root, headless, on a machine with no network and no GPU (the machine notes' flags).
ARGS = ["--no-sandbox", "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run", "--disable-quic", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


VIEWPORT = {"width": 1280, "height": 860}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server():
    port = free_port()
    log = open(os.path.join(os.environ.get("TMPDIR", "/tmp"), f"studio-{port}.log"), "w")
    process = subprocess.Popen([sys.executable, "-m", "torchlight.cli", "studio", "--port", str(port)],
                               stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    for _ in range(300):
        try:
            urllib.request.urlopen(url + "/api/scene", timeout=1)
            break
        except OSError:
            assert process.poll() is None, open(log.name).read()
            time.sleep(0.1)
    yield url
    process.terminate()
    process.wait(10)
    log.close()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    assert os.path.exists(CHROMIUM), "Chromium is missing: run scripts/install.sh"
    with sync_playwright() as p:
        launched = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
        yield launched
        launched.close()


def send(url: str, method: str, body: bytes, kind: str = "application/octet-stream") -> None:
    request = urllib.request.Request(url, data=body, method=method, headers={"Content-Type": kind})
    urllib.request.urlopen(request, timeout=30).read()


def reset(server) -> None:
    """The session as a fresh server has it (the server keeps what a page painted, showed and chose for
    the next page): nothing painted, no lights, the default mount."""
    faces = json.load(urllib.request.urlopen(server + "/api/scene", timeout=30))["faces"]
    send(server + "/api/paint", "PUT", paint_message(np.full(faces, np.nan)))
    send(server + "/api/achieved", "POST", json.dumps({"lights": []}).encode(), "application/json")
    send(server + "/api/mount", "PUT", b"{}", "application/json")


def open_studio(browser, server, errors=None):
    """A new page on the studio (its session reset), once it has built the scene; ``(page, face centroids
    [F, 3], normals [F, 3])``."""
    reset(server)
    page = browser.new_page(viewport=VIEWPORT)
    if errors is not None:
        page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(server + "/")
    page.wait_for_function("window.studio && window.studio.ready", timeout=60_000)
    geometry = page.evaluate("studio.faceGeometry()")
    return page, np.array(geometry["centroid"]).reshape(-1, 3), np.array(geometry["normal"]).reshape(-1, 3)


def not_blank(path: str) -> None:
    pixels = np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)
    colours = len(np.unique(pixels.reshape(-1, 3), axis=0))
    assert pixels.std() > 20 and colours > 200, f"{path}: looks blank ({colours} colours, std {pixels.std():.1f})"


def test_paint_desks_locate_and_see(server, browser, tmp_path):
    errors = []
    page, centroid, normal = open_studio(browser, server, errors)
    desk_top = (normal[:, 2] > 0.99) & (centroid[:, 2] > 0.5) & (centroid[:, 2] < 1.2)
    assert desk_top.sum() > 0
    page.fill("#level", "500")
    page.select_option("#mode", "level")
    page.fill("#radius", "0.4")
    # One drag per desk: along its top's face centroids, in screen pixels.
    tops = centroid[desk_top]
    desks = np.unique(np.round(tops[:, :2] / 1.2).astype(int), axis=0, return_inverse=True)[1].reshape(-1)
    for d in np.unique(desks):
        own = tops[desks == d]
        path = own[np.lexsort((own[:, 1], own[:, 0]))]
        points = [page.evaluate("p => studio.screenOf(p)", p.tolist()) for p in path]
        page.mouse.move(*points[0])
        page.mouse.down()
        for x, y in points[1:]:
            page.mouse.move(x, y, steps=2)
        page.mouse.up()
    painted = page.evaluate("studio.paintedFaces()")
    level = np.array(page.evaluate("Array.from(studio.level)"), dtype=np.float64)
    on_top = ~np.isnan(level)
    # The drags painted desk tops, and only desk tops, at the level set.
    assert painted == int(on_top.sum()) and on_top.sum() >= 0.8 * desk_top.sum()
    assert not (on_top & ~desk_top).any() and np.all(level[on_top] == 500)
    # The floor at 300 lx with one click of the plane fill.
    floor = (normal[:, 2] > 0.99) & (np.abs(centroid[:, 2]) < 1e-3)
    page.fill("#level", "300")
    page.click("[data-tool=fill]")
    spot = centroid[floor][np.argmin(np.linalg.norm(centroid[floor] - [4.0, 0.6, 0.0], axis=1))]
    page.mouse.click(*page.evaluate("p => studio.screenOf(p)", spot.tolist()))
    level = np.array(page.evaluate("Array.from(studio.level)"), dtype=np.float64)
    assert np.all(level[floor] == 300) and np.all(level[desk_top & on_top] == 500)
    painted = page.evaluate("studio.paintedFaces()")
    assert painted == int((~np.isnan(level)).sum()) == int(floor.sum() + on_top.sum())
    page.screenshot(path=str(tmp_path / "painted.png"))

    page.click("#locate")
    page.wait_for_function("studio.report !== null && studio.locateError !== null", timeout=240_000)
    state = page.evaluate("({received: studio.received, lights: studio.lights, error: studio.report.error, "
                          "page: studio.pageError(), markers: studio.markerCount(), locate: studio.locateError})")
    assert state["received"] == painted  # what the server located for is what the page painted
    lights = state["lights"]
    assert len(lights) >= 1 and state["markers"] == len(lights)
    # Every light on the mount: the CLI's default rules on the same scene, recomputed here.
    scene = Scene.from_mesh(scenes.get("office").mesh)
    mount = make_mount(scene)
    position = torch.tensor([light["position"] for light in lights], dtype=torch.float32)
    plane = torch.tensor([light["plane"] for light in lights])
    assert bool(mount.planes[plane].all())
    assert torch.allclose(mount.keep_on(scene, position, plane), position, atol=0.01)
    # The achieved view against the painted one, per face on the page: the report's error (at the texels).
    assert state["page"] == pytest.approx(state["error"], rel=0.1, abs=0.01)
    assert state["error"] == pytest.approx(state["locate"], rel=0.15, abs=0.01)
    shot = tmp_path / "achieved.png"
    page.screenshot(path=str(shot))
    not_blank(str(tmp_path / "painted.png"))
    not_blank(str(shot))
    before = np.asarray(Image.open(tmp_path / "painted.png").convert("RGB"), dtype=np.int16)
    after = np.asarray(Image.open(shot).convert("RGB"), dtype=np.int16)
    assert (np.abs(before - after).sum(2) > 30).mean() > 0.05  # the achieved view is on screen
    # The exports the page offers, as the browser downloads them.
    for button, starts in (("#save-lights", b'{\n  "lights"'), ("#save-glb", b"glTF"), ("#save-spec", b"{")):
        with page.expect_download() as download:
            page.click(button)
        assert open(download.value.path(), "rb").read().startswith(starts), button
    saved = json.load(open(download.value.path()))
    assert sum(len(rule["select"]["faces"]) for rule in saved["rules"]) == painted
    # Edit and see: a light at twice its power, and the achieved view and report follow.
    power = lights[0]["power"]
    page.fill("#lights tbody tr:first-child input", str(round(2 * power)))
    page.press("#lights tbody tr:first-child input", "Enter")
    page.wait_for_function(f"studio.report.error !== {state['error']}", timeout=30_000)
    edited = page.evaluate("({error: studio.report.error, page: studio.pageError(), power: studio.lights[0].power})")
    assert edited["power"] == round(2 * power)
    assert edited["page"] == pytest.approx(edited["error"], rel=0.1, abs=0.01)
    assert not errors, errors
    if os.environ.get("TORCHLIGHT_SCREENSHOT"):  # the README's picture
        shutil.copy(shot, os.environ["TORCHLIGHT_SCREENSHOT"])
    page.close()


def test_undo_redo_eraser_eyedropper_and_mount_toggles(server, browser):
    page, centroid, normal = open_studio(browser, server)
    floor = np.nonzero((normal[:, 2] > 0.99) & (np.abs(centroid[:, 2]) < 1e-3))[0]
    at = lambda f: page.evaluate("p => studio.screenOf(p)", centroid[f].tolist())  # noqa: E731
    # A floor face in view, its neighbours within a metre floor too: a clear spot of floor.
    clear = [f for f in floor if page.evaluate("([x, y]) => studio.faceAt(x, y)", at(f)) == f
             and np.isin(np.nonzero(np.linalg.norm(centroid - centroid[f], axis=1) < 1.2)[0], floor).all()]
    spot = clear[len(clear) // 2]
    page.fill("#level", "120")
    page.select_option("#mode", "min")
    page.fill("#radius", "1.0")
    x, y = at(spot)
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 40, y, steps=4)
    page.mouse.up()
    painted = page.evaluate("studio.paintedFaces()")
    lower = np.array(page.evaluate("Array.from(studio.lower)"))
    assert painted > 4 and np.all(lower[~np.isnan(lower)] == 120) and np.isin(np.nonzero(~np.isnan(lower))[0], floor).all()
    page.click("#undo")
    assert page.evaluate("studio.paintedFaces()") == 0
    page.click("#redo")
    assert page.evaluate("studio.paintedFaces()") == painted
    page.click("[data-tool=erase]")  # a click of the eraser on the spot, a smaller radius
    page.fill("#radius", "0.3")
    page.mouse.click(x, y)
    erased = page.evaluate("studio.paintedFaces()")
    assert 0 < erased < painted and np.isnan(page.evaluate(f"studio.lower[{spot}]"))
    painted_face = int(np.nonzero(~np.isnan(np.array(page.evaluate("Array.from(studio.lower)"))))[0][0])
    page.fill("#level", "999")
    page.select_option("#mode", "level")
    page.click("[data-tool=pick]")
    page.mouse.click(*at(painted_face))
    assert page.input_value("#level") == "120" and page.input_value("#mode") == "min"
    assert page.evaluate("studio.tool") == "brush"
    # Add a light on the ceiling (seen from above, through it), then drag it along the ceiling.
    page.click("[data-tool=add]")
    page.mouse.click(*page.evaluate("p => studio.screenOf(p)", [4.6, 3.2, 3.0]))
    page.wait_for_function("studio.lights.length === 1 && studio.achieved !== null", timeout=30_000)
    light = page.evaluate("studio.lights[0]")
    assert light["position"][2] == pytest.approx(3.0, abs=1e-3) and light["normal"][2] == pytest.approx(-1.0)
    assert np.allclose(light["position"][:2], [4.6, 3.2], atol=0.05)
    before = page.evaluate("Array.from(studio.achieved)")
    page.click("[data-tool=move]")
    start = page.evaluate("p => studio.screenOf(p)", light["position"])
    end = page.evaluate("p => studio.screenOf(p)", [5.6, 2.2, 3.0])
    page.mouse.move(*start)
    page.mouse.down()
    page.mouse.move(*end, steps=8)
    page.mouse.up()
    page.wait_for_function("studio.lights[0].position[0] > 5.5", timeout=30_000)
    moved = page.evaluate("studio.lights[0]")
    assert np.allclose(moved["position"], [5.6, 2.2, 3.0], atol=0.05) and moved["plane"] == light["plane"]
    page.wait_for_function(f"studio.achieved[{spot}] !== {before[spot]}", timeout=30_000)
    floor_plane = page.evaluate(f"studio.summary.face_plane[{spot}]")
    assert not page.evaluate(f"studio.mount.has({floor_plane})")
    page.click("[data-tool=mount]")
    page.mouse.click(x, y)
    assert page.evaluate(f"studio.mount.has({floor_plane}) && studio.mountChanged")
    page.close()


def test_a_mesh_dropped_on_the_page_opens(server, browser):
    import base64
    import io

    page, _, _ = open_studio(browser, server)
    office_faces = page.evaluate("studio.F")

    def drop(name: str, data: bytes) -> None:
        transfer = page.evaluate_handle(
            """([b64, name]) => { const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
                                  const t = new DataTransfer(); t.items.add(new File([bytes], name)); return t; }""",
            [base64.b64encode(data).decode(), name])
        page.dispatch_event("#view", "drop", {"dataTransfer": transfer})

    drop("notes.txt", b"not a mesh")  # refused in one line; the scene stays
    page.wait_for_function("document.getElementById('message').textContent.includes('expected a mesh file')")
    assert page.evaluate("studio.F") == office_faces
    room = scenes.get("room").mesh
    ply = io.BytesIO()
    room.export(ply, file_type="ply")
    drop("room.ply", ply.getvalue())
    page.wait_for_function("studio.ready && studio.summary.source === 'room.ply'", timeout=60_000)
    assert page.evaluate("studio.F") == len(room.faces) and page.evaluate("studio.paintedFaces()") == 0
    page.close()

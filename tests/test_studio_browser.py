"""The studio in a real browser: Debian's Chromium driven by Playwright, WebGL through SwiftShader.

`torchlight studio` is started on a free loopback port; every test drives the page with real mouse and
keyboard events and reads the app's state (window.studio) back. The first paints the office's desk tops
by mouse drags, presses Locate and waits for the markers: what the server received against what the page
painted, every light on the mount (the same mount rules, recomputed here), one error (the report's) on
the page, the colour scale, the achieved view per vertex against the forward model, the screenshots.
The others: picking a light by its marker as drawn, the view's aids (the mouse buttons, the brush's
outline), one undo history with Ctrl+Z and Ctrl+Y, the mount tool on a wall's band, a reload during a
locate, messages over the view, specs and meshes opened. Each test starts from a fresh session (the
server keeps what a page painted, showed and chose for the next page).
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
from torchlight.examples import scenes
from torchlight.scene import Scene
from torchlight.studio.messages import paint_message

CHROMIUM = "/usr/bin/chromium"
# Chromium as root, headless, on a machine with no network and no GPU (the machine notes' flags).
ARGS = ["--no-sandbox", "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run", "--disable-quic", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


VIEWPORT = {"width": 1280, "height": 860}
PANEL = 300  # px: the side panel's width; the 3D view is right of it


def view_error(page) -> float:
    """The painted-area error of the page's achieved view per face against its paint, by the intent's own
    penalty (torchlight.intent.Intent), face areas as weights."""
    from torchlight.intent.intent import Intent

    shown = page.evaluate("({level: Array.from(studio.level), lower: Array.from(studio.lower), "
                          "upper: Array.from(studio.upper), achieved: Array.from(studio.achieved), "
                          "area: studio.summary.face_area})")
    level, lower, upper, achieved, area = (torch.tensor(shown[k], dtype=torch.float64)
                                           for k in ("level", "lower", "upper", "achieved", "area"))
    return Intent(level, lower, upper, torch.ones_like(level)).relative_error(achieved, area)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# `torchlight studio` whose locates wait while the file argv[1] is missing (checking for a cancel as a
# locate does): a test holds a locate running for as long as it needs, on any machine however fast. The
# file is there unless a test removes it, so the other tests' locates run at once.
HELD_STUDIO = """
import os, sys, time
from torchlight.cli import main
from torchlight.progress import Cancelled
from torchlight.studio.jobs import Jobs

gate, run = sys.argv[1], Jobs._run

def held(entry, work):
    def waiting():
        while not os.path.exists(gate):
            if entry.job.cancelled:
                raise Cancelled("cancelled")
            time.sleep(0.02)
        return work()
    run(entry, waiting)

Jobs._run = staticmethod(held)
sys.exit(main(sys.argv[2:]))
"""


@pytest.fixture(scope="module")
def gate(tmp_path_factory):
    """The file whose absence holds the studio's locates (see HELD_STUDIO)."""
    path = tmp_path_factory.mktemp("gate") / "open"
    path.touch()
    return path


@pytest.fixture(scope="module")
def server(gate):
    port = free_port()
    log = open(os.path.join(os.environ.get("TMPDIR", "/tmp"), f"studio-{port}.log"), "w")
    process = subprocess.Popen([sys.executable, "-c", HELD_STUDIO, str(gate), "studio", "--port", str(port)],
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


def turbo(x: np.ndarray) -> np.ndarray:
    """The page's colour map (Turbo's polynomial fit), ``[..., 3]`` in [0, 1]."""
    x = np.clip(x, 0, 1)[..., None]
    c = np.array([[0.13572138, 4.61539260, -42.66032258, 132.13108234, -152.94239396, 59.28637943],
                  [0.09140261, 2.19418839, 4.84296658, -14.18503333, 4.27729857, 2.82956604],
                  [0.10667330, 12.64194608, -60.58204836, 110.36276771, -89.90310912, 27.34824973]])
    return np.clip(sum(c[:, k] * x ** k for k in range(6)), 0, 1)


def numbers(text: str, unit: str) -> list[float]:
    """The figures before ``unit`` in ``text`` ("33.6 %" -> 33.6)."""
    import re

    return [float(x) for x in re.findall(r"(\d+(?:\.\d+)?) " + re.escape(unit), text)]


def test_paint_desks_locate_and_see(server, browser, tmp_path):
    errors = []
    page, centroid, normal = open_studio(browser, server, errors)
    # Before anything is painted, the legend has no scale to show (not 0-100 lx).
    assert "nothing painted" in page.inner_text("#legend-labels") and not numbers(page.inner_text("#legend-labels"), "lx")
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
    desk = int(np.nonzero(desk_top & on_top)[0][0])
    scale = page.evaluate(f"({{top: studio.vmax, desk: studio.colourAt({desk}, 0)}})")
    labels = page.inner_text("#legend-labels")
    assert scale["top"] == 1000 and numbers(labels, "lx") == [0, 500, 1000]  # twice the brightest paint

    started = time.monotonic()
    page.click("#locate")
    page.wait_for_function("studio.report !== null && studio.locateError !== null", timeout=240_000)
    waited = time.monotonic() - started
    state = page.evaluate("({received: studio.received, lights: studio.lights, error: studio.report.error, "
                          "markers: studio.markerCount(), locate: studio.locateError, "
                          "status: document.getElementById('status').textContent, "
                          "line: document.getElementById('error-line').textContent})")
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
    # One error on the page: the locate's is its report's, shown once, with the lights shown now; the
    # status line says how long the job took (not a figure that goes stale) and stops counting.
    assert state["locate"] == state["error"] and numbers(state["line"], "%")[0] == round(100 * state["error"], 1)
    assert numbers(state["line"], "lights,") == [len(lights)] and "%" not in state["status"]
    assert 0 < numbers(state["status"], "s")[0] <= waited + 0.5
    # The achieved view against the painted one, per face on the page: the report's error (at the texels).
    assert view_error(page) == pytest.approx(state["error"], rel=0.1, abs=0.01)
    shot = tmp_path / "achieved.png"
    page.screenshot(path=str(shot))
    not_blank(str(tmp_path / "painted.png"))
    not_blank(str(shot))
    before = np.asarray(Image.open(tmp_path / "painted.png").convert("RGB"), dtype=np.int16)
    after = np.asarray(Image.open(shot).convert("RGB"), dtype=np.int16)
    assert (np.abs(before - after).sum(2) > 30).mean() > 0.05  # the achieved view is on screen
    # Drawn per vertex: each corner shows the light at its (vertex, plane) pair, the forward model's there.
    from torchlight.forward.direct import irradiance, vertex_samples
    from torchlight.forward.lights import Lights

    shown = page.evaluate("({corners: Array.from(studio.corners), pair: studio.summary.corner_point, top: studio.vmax,"
                          " colours: Array.from({length: studio.F}, (_, f) => [0, 1, 2].map((k) => studio.colourAt(f, k)))})")
    points, normals, _, _, _ = vertex_samples(scene)
    expected = irradiance(points, normals, Lights.from_dict({"lights": lights}, "page"), scene=scene, progress=False)
    assert np.allclose(shown["corners"], expected.numpy(), rtol=1e-3, atol=0.05)
    colours = np.array(shown["colours"])  # [F, 3 corners, rgb]
    want = turbo(np.array(shown["corners"])[np.array(shown["pair"])].reshape(-1, 3) / shown["top"])
    assert np.allclose(colours, want, atol=1e-5) and shown["top"] == scale["top"]
    assert (np.ptp(colours[floor], axis=1).max(1) > 0.01).mean() > 0.5  # most floor faces shaded across
    # The painted view keeps its scale and colours after the locate.
    page.click("[data-view=painted]")
    kept = page.evaluate(f"({{top: studio.vmax, desk: studio.colourAt({desk}, 0)}})")
    assert kept["top"] == scale["top"] and np.allclose(kept["desk"], scale["desk"])
    page.click("[data-view=achieved]")
    # The exports the page offers, as the browser downloads them.
    for button, starts in (("#save-lights", b'{\n  "lights"'), ("#save-glb", b"glTF"), ("#save-spec", b"{")):
        with page.expect_download() as download:
            page.click(button)
        assert open(download.value.path(), "rb").read().startswith(starts), button
    saved = json.load(open(download.value.path()))
    assert sum(len(rule["select"]["faces"]) for rule in saved["rules"]) == painted
    # Edit and see: a light at twice its power, and the achieved view, the report and the one line follow.
    power = lights[0]["power"]
    page.fill("#lights tbody tr:first-child input", str(round(2 * power)))
    page.press("#lights tbody tr:first-child input", "Enter")
    page.wait_for_function(f"studio.report.error !== {state['error']}", timeout=30_000)
    edited = page.evaluate("({error: studio.report.error, power: studio.lights[0].power, "
                           "line: document.getElementById('error-line').textContent, "
                           "status: document.getElementById('status').textContent})")
    assert edited["power"] == round(2 * power)
    assert view_error(page) == pytest.approx(edited["error"], rel=0.1, abs=0.01)
    assert numbers(edited["line"], "%")[0] == round(100 * edited["error"], 1) and edited["status"] == state["status"]
    assert not errors, errors
    if os.environ.get("TORCHLIGHT_SCREENSHOT"):  # the README's picture
        shutil.copy(shot, os.environ["TORCHLIGHT_SCREENSHOT"])
    # Clear: nothing painted, so no error at all (not 0 %), and the lights stay.
    page.click("#clear")
    page.wait_for_function("studio.report === null && studio.paintedFaces() === 0", timeout=30_000)
    line = page.inner_text("#error-line")
    assert "%" not in line and "nothing painted" in line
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
    assert not page.evaluate(f"studio.isMountFace({spot})") and page.evaluate("studio.mountChoice()") is None
    page.click("[data-tool=mount]")
    page.mouse.click(x, y)
    assert page.evaluate(f"studio.isMountFace({spot})") and floor_plane in page.evaluate("studio.mountChoice().whole")
    page.close()


def visible_over_the_view(page, selector: str) -> dict:
    """``selector``'s box, asserted shown within the window and over the 3D view (not in the panel)."""
    assert page.is_visible(selector), selector
    box = page.locator(selector).bounding_box()
    assert box["x"] >= PANEL and box["y"] >= 0 and box["x"] + box["width"] <= VIEWPORT["width"], box
    assert box["y"] + box["height"] <= VIEWPORT["height"], box
    return box


def add_light(page, point) -> None:
    count = page.evaluate("studio.lights.length")
    page.click("[data-tool=add]")
    page.mouse.click(*page.evaluate("p => studio.screenOf(p)", point))
    page.wait_for_function(f"studio.lights.length === {count + 1} && studio.achieved !== null", timeout=30_000)


def test_picking_the_view_aids_and_the_lights_table(server, browser):
    page, centroid, normal = open_studio(browser, server)
    screen = lambda p: np.array(page.evaluate("p => studio.screenOf(p)", list(p)))  # noqa: E731
    # Picking is by the marker as drawn: a click a metre from a light adds one, on the light selects it.
    a, b = [4.6, 3.2, 3.0], [5.6, 3.2, 3.0]
    add_light(page, a)
    assert np.linalg.norm(screen(b) - screen(page.evaluate("studio.lights[0].position"))) > 40  # px
    add_light(page, b)
    lights = page.evaluate("studio.lights")
    assert len(lights) == 2 and np.allclose(lights[1]["position"], b, atol=0.05)
    page.mouse.click(*screen(lights[0]["position"]))
    assert page.evaluate("studio.lights.length") == 2 and page.evaluate("studio.selected") == 0
    # A Move press a metre from every light grabs none: nothing moves.
    page.click("[data-tool=move]")
    start, end = screen([4.6, 2.2, 3.0]), screen([3.6, 1.6, 3.0])
    page.mouse.move(*start)
    page.mouse.down()
    page.mouse.move(*end, steps=6)
    page.mouse.up()
    page.wait_for_timeout(200)
    assert page.evaluate("studio.lights") == lights
    # The mouse buttons' roles are written over the view, and do what it says.
    hint = page.inner_text("#hint")
    visible_over_the_view(page, "#hint")
    assert all(word in hint for word in ("right-drag: orbit", "middle-drag: pan", "wheel: zoom"))
    middle = [PANEL + (VIEWPORT["width"] - PANEL) / 2, VIEWPORT["height"] / 2]
    before = page.evaluate("studio.cameraState()")
    for button in ("right", "middle"):
        page.mouse.move(*middle)
        page.mouse.down(button=button)
        page.mouse.move(middle[0] + 60, middle[1] + 20, steps=5)
        page.mouse.up(button=button)
    after = page.evaluate("studio.cameraState()")
    page.mouse.wheel(0, -300)
    page.wait_for_timeout(100)
    zoomed = page.evaluate("studio.cameraState()")
    distance = lambda c: np.linalg.norm(np.subtract(c["position"], c["target"]))  # noqa: E731
    assert not np.allclose(after["position"], before["position"]) and not np.allclose(after["target"], before["target"])
    assert distance(zoomed) < 0.95 * distance(after)
    # The brush's outline follows the pointer over a surface, at the brush's radius; off the view it goes.
    floor = np.nonzero((normal[:, 2] > 0.99) & (np.abs(centroid[:, 2]) < 1e-3))[0]
    in_view = lambda f: page.evaluate("([x, y]) => studio.faceAt(x, y)", screen(centroid[f]).tolist()) == f  # noqa: E731
    spot = next(f for f in floor[len(floor) // 3:] if in_view(f))
    page.fill("#radius", "0.7")
    page.click("[data-tool=brush]")
    page.mouse.move(*screen(centroid[spot]))
    outline = page.evaluate("studio.brushOutline()")
    assert outline["visible"] and outline["radius"] == pytest.approx(0.7)
    assert np.allclose(outline["centre"], centroid[spot], atol=0.02)
    page.mouse.move(PANEL / 2, VIEWPORT["height"] / 2)  # into the panel
    assert not page.evaluate("studio.brushOutline().visible")
    # The table says its units; a power refused leaves the box showing the power the light keeps.
    headers = page.eval_on_selector_all("#lights th", "cells => cells.map((c) => c.textContent)")
    assert headers[1:5] == ["x (m)", "y (m)", "z (m)", "power (lm)"]
    box = "#lights tbody tr:first-child input"
    page.fill(box, "-5")
    page.press(box, "Enter")
    assert page.input_value(box) == str(round(lights[0]["power"]))
    assert page.evaluate("studio.lights[0].power") == lights[0]["power"]
    assert "positive" in page.inner_text("#message")
    visible_over_the_view(page, "#message")
    page.close()


def test_one_history_for_paint_mount_and_lights_and_the_keys(server, browser):
    page, centroid, normal = open_studio(browser, server)
    screen = lambda p: page.evaluate("p => studio.screenOf(p)", list(p))  # noqa: E731
    # Typed into the Level field, then a stroke: Ctrl+Z undoes the stroke, not the field's typing.
    page.click("#level")
    page.keyboard.press("Control+A")
    page.keyboard.type("250")
    floor = np.nonzero((normal[:, 2] > 0.99) & (np.abs(centroid[:, 2]) < 1e-3))[0]
    in_view = lambda f: page.evaluate("([x, y]) => studio.faceAt(x, y)", screen(centroid[f])) == f  # noqa: E731
    spot = next(f for f in floor[len(floor) // 2:] if in_view(f))
    x, y = screen(centroid[spot])
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 30, y, steps=3)
    page.mouse.up()
    painted = page.evaluate("studio.paintedFaces()")
    assert painted > 0 and page.evaluate(f"studio.level[{spot}]") == 250
    page.keyboard.press("Control+z")
    assert page.evaluate("studio.paintedFaces()") == 0 and page.input_value("#level") == "250"
    page.keyboard.press("Control+y")
    assert page.evaluate("studio.paintedFaces()") == painted
    # Light edits are in the same history: added, moved, re-powered, each undone in turn.
    add_light(page, [4.6, 3.2, 3.0])
    added = page.evaluate("studio.lights[0]")
    page.click("[data-tool=move]")
    page.mouse.move(*screen(added["position"]))
    page.mouse.down()
    page.mouse.move(*screen([5.4, 2.4, 3.0]), steps=6)
    page.mouse.up()
    moved = page.evaluate("studio.lights[0]")
    assert np.allclose(moved["position"], [5.4, 2.4, 3.0], atol=0.05)
    box = "#lights tbody tr:first-child input"
    page.click(box)
    page.keyboard.press("Control+A")
    page.keyboard.type("1234")
    page.keyboard.press("Enter")
    page.wait_for_function("studio.lights[0].power === 1234")
    page.keyboard.press("Control+z")  # the focus still in the power box: the studio's undo, not the box's
    assert page.evaluate("studio.lights[0]") == moved and page.input_value(box) == str(round(moved["power"]))
    page.keyboard.press("Control+z")
    assert page.evaluate("studio.lights[0].position") == added["position"]
    page.keyboard.press("Control+z")
    assert page.evaluate("studio.lights.length") == 0 and page.evaluate("studio.paintedFaces()") == painted
    page.keyboard.press("Control+z")
    assert page.evaluate("studio.paintedFaces()") == 0
    for _ in range(3):
        page.keyboard.press("Control+y")
    assert page.evaluate("studio.paintedFaces()") == painted and page.evaluate("studio.lights[0]") == moved
    # And a mount toggle.
    page.click("[data-tool=mount]")
    page.mouse.click(x, y)
    assert page.evaluate(f"studio.isMountFace({spot})")
    page.keyboard.press("Control+z")
    assert not page.evaluate(f"studio.isMountFace({spot})") and page.evaluate("studio.mountChoice()") is None
    assert page.evaluate("studio.history()")["undo"] == ["paint", "add light", "move light"]
    # A message shows where the eye is, over the view.
    page.click("#clear")
    page.click("#locate")
    assert "paint some surfaces first" in page.inner_text("#message")
    visible_over_the_view(page, "#message")
    page.close()


def test_the_mount_tool_keeps_a_walls_band(server, browser):
    page, centroid, normal = open_studio(browser, server)
    summary = page.evaluate("studio.summary")
    plane, band = np.array(summary["face_plane"]), set(summary["mount_faces"])
    on_screen = lambda f: page.evaluate("([x, y]) => studio.faceAt(x, y)",  # noqa: E731
                                        page.evaluate("p => studio.screenOf(p)", centroid[f].tolist())) == f
    # A wall mountable from 1.8 m: faces of its plane below the band, in view, and faces in the band.
    walls = [p for p in summary["mount_planes"] if any(f not in band for f in np.nonzero(plane == p)[0])]
    wall = next(p for p in walls if any(on_screen(f) for f in np.nonzero(plane == p)[0] if centroid[f, 2] < 1.2))
    faces = np.nonzero(plane == wall)[0]
    low = next(f for f in faces if centroid[f, 2] < 1.2 and on_screen(f))
    high = next(f for f in faces if f in band and on_screen(f))
    mounted = lambda: [page.evaluate(f"studio.isMountFace({f})") for f in (low, high)]  # noqa: E731
    assert mounted() == [False, True]
    page.click("[data-tool=mount]")
    click = lambda f: page.mouse.click(*page.evaluate("p => studio.screenOf(p)", centroid[f].tolist()))  # noqa: E731
    click(low)  # below the band: all of the wall carries lights now (the band is not taken off)
    assert mounted() == [True, True] and wall in page.evaluate("studio.mountChoice().whole")
    click(low)  # on a mount face: the wall is off
    assert mounted() == [False, False] and wall not in page.evaluate("studio.mountChoice().planes")
    click(high)  # back as the rules have it: the band from 1.8 m
    assert mounted() == [False, True] and page.evaluate("studio.mountChoice()") is None
    page.keyboard.press("Control+z")
    assert mounted() == [False, False]
    page.close()


def test_a_reload_during_a_locate_keeps_the_work_and_the_job(server, browser, gate):
    page, centroid, normal = open_studio(browser, server)
    gate.unlink()  # this test's locates run until it cancels them, however fast the machine
    # Pendants on a mid-air stack (a longer locate), the floor at 200 lx by one click of the fill, a light.
    page.click("#add-stack")
    page.wait_for_function("studio.summary.stacks.length === 1", timeout=60_000)
    floor = np.nonzero((normal[:, 2] > 0.99) & (np.abs(centroid[:, 2]) < 1e-3))[0]
    page.fill("#level", "200")
    page.click("[data-tool=fill]")
    page.mouse.click(*page.evaluate("p => studio.screenOf(p)", centroid[floor[len(floor) // 2]].tolist()))
    add_light(page, [4.6, 3.2, 3.0])
    paint = np.array(page.evaluate("Array.from(studio.level)"), dtype=np.float64)
    assert (paint[floor] == 200).all()
    lights = page.evaluate("studio.lights")
    page.click("#locate")
    page.wait_for_function("studio.job !== null", timeout=30_000)
    job = page.evaluate("studio.job")
    page.reload()
    page.wait_for_function("window.studio && window.studio.ready", timeout=60_000)
    # The new page has the paint and the lights, and took up the running locate: it can cancel it.
    assert np.array_equal(page.evaluate("Array.from(studio.level)"), paint, equal_nan=True)
    assert page.evaluate("studio.lights") == lights
    assert page.evaluate("studio.job") == job and page.is_enabled("#cancel") and not page.is_enabled("#locate")
    page.click("#cancel")
    page.wait_for_function("studio.job === null", timeout=60_000)
    assert page.inner_text("#status").startswith("cancelled")
    # The next locate is taken (not refused as one already running); cancelled too.
    page.click("#locate")
    page.wait_for_function(f"studio.job !== null && studio.job !== '{job}'", timeout=30_000)
    assert not page.is_visible("#message")
    page.click("#cancel")
    page.wait_for_function("studio.job === null", timeout=60_000)
    page.click("#clear-midair")
    page.wait_for_function("studio.summary.stacks.length === 0", timeout=60_000)
    gate.touch()
    page.close()


def test_a_design_for_requirements_is_the_commands(server, browser, tmp_path):
    # The Design panel hands back what `torchlight locate` does for the same spec and factor, run here as a
    # baseline: the same luminaires and each requirement's achieved value; the page shows the compliance
    # table and the plan, marks the lights, and the design is one edit Ctrl+Z takes back.
    out = tmp_path / "cli"
    run = subprocess.run([sys.executable, "-m", "torchlight", "locate", "builtin:office", "--target",
                          "builtin:office-requirements", "--maintenance", "0.8", "--out", str(out), "--quiet"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    command = json.loads((out / "report.json").read_text())
    lights = json.loads((out / "lights.json").read_text())["lights"]

    errors = []
    page, _, _ = open_studio(browser, server, errors)
    page.fill("#maintenance", "0.8")
    page.click("#design")
    page.wait_for_function("studio.design && document.getElementById('plan').complete && "
                           "document.getElementById('plan').naturalWidth > 0", timeout=120_000)
    design = page.evaluate("studio.design")
    assert design["luminaires"] == len(lights) == page.evaluate("studio.markerCount()")
    np.testing.assert_allclose(sorted(light["position"] for light in design["lights"]),
                               sorted(light["position"] for light in lights), atol=1e-5)
    np.testing.assert_allclose([light["power"] for light in sorted(design["lights"], key=lambda l: l["position"])],
                               [light["power"] for light in sorted(lights, key=lambda l: l["position"])], rtol=1e-5)
    assert [(r["region"], r["text"], r["pass"]) for r in design["compliance"]] == \
        [(r["region"], r["text"], r["pass"]) for r in command["compliance"]]
    np.testing.assert_allclose([r["achieved"] for r in design["compliance"]],
                               [r["achieved"] for r in command["compliance"]], rtol=1e-4)
    rows = page.eval_on_selector_all("#compliance tbody tr", "rows => rows.map((r) => r.innerText)")
    assert len(rows) == len(command["compliance"]) and all(("pass" in r) == row["pass"]
                                                           for r, row in zip(rows, command["compliance"]))
    summary = page.inner_text("#design-summary")
    assert f"{len(lights)} luminaires" in summary and "requirements met" in summary, summary
    shot = tmp_path / "plan.png"
    shot.write_bytes(urllib.request.urlopen(server + "/api/design/plan.png", timeout=30).read())
    not_blank(str(shot))
    assert page.evaluate("studio.view") == "achieved" and page.evaluate("studio.history()")["undo"][-1] == "design"
    page.keyboard.press("Control+z")
    page.wait_for_function("studio.lights.length === 0")
    # A spec with a level is no design: one line, the lights stay as they were.
    level = tmp_path / "level.json"
    level.write_text(json.dumps({"rules": [{"select": {"part": "floor"}, "level": 300}]}))
    page.set_input_files("#design-file", str(level))
    page.wait_for_timeout(200)
    page.click("#design")
    page.wait_for_function("document.getElementById('message').textContent.includes('requirements only')")
    assert page.evaluate("studio.lights.length") == 0 and not errors, errors
    page.close()


def test_specs_files_and_a_mesh_dropped_on_the_page(server, browser, tmp_path):
    import base64
    import io

    from torchlight.examples.specs import SPECS

    page, _, _ = open_studio(browser, server)
    office_faces = page.evaluate("studio.F")
    # A spec naming no part of the scene: one line, naming the scene as the page does.
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"rules": [{"select": {"part": "nope"}, "level": 5}]}))
    page.set_input_files("#load-spec", str(bad))
    page.wait_for_function("document.getElementById('message').textContent.includes('nope')")
    text = page.inner_text("#message")
    assert "builtin:office" in text and "<" not in text, text
    # The office's spec: its rules' names are the report's regions, as the page shows them.
    spec = tmp_path / "office.json"
    spec.write_text(json.dumps({"rules": SPECS["office"]["rules"]}))
    page.set_input_files("#load-spec", str(spec))
    page.wait_for_function("studio.paintedFaces() > 0")
    add_light(page, [4.6, 3.2, 3.0])
    page.wait_for_function("studio.report !== null", timeout=30_000)
    bars = page.inner_text("#bars")
    assert [line.split(":")[0] for line in bars.splitlines() if ": mean" in line] == ["floor", "desks"]
    # The studio's own glTF export opens again with the scene's parts.
    with page.expect_download() as download:
        page.click("#save-glb")
    exported = open(download.value.path(), "rb").read()

    def drop(name: str, data: bytes) -> None:
        transfer = page.evaluate_handle(
            """([b64, name]) => { const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
                                  const t = new DataTransfer(); t.items.add(new File([bytes], name)); return t; }""",
            [base64.b64encode(data).decode(), name])
        page.dispatch_event("#view", "drop", {"dataTransfer": transfer})

    drop("notes.txt", b"not a mesh")  # refused in one line; the scene stays
    page.wait_for_function("document.getElementById('message').textContent.includes('expected a mesh file')")
    visible_over_the_view(page, "#message")
    assert page.evaluate("studio.F") == office_faces
    drop("scene.glb", exported)
    page.wait_for_function("studio.ready && studio.summary.source === 'scene.glb'", timeout=60_000)
    parts = page.eval_on_selector_all("#part option", "options => options.map((o) => o.value)")
    assert set(scenes.get("office").mesh.metadata["parts"]) <= set(parts) and page.evaluate("studio.F") == office_faces
    room = scenes.get("room").mesh
    ply = io.BytesIO()
    room.export(ply, file_type="ply")
    drop("room.ply", ply.getvalue())
    page.wait_for_function("studio.ready && studio.summary.source === 'room.ply'", timeout=60_000)
    assert page.evaluate("studio.F") == len(room.faces) and page.evaluate("studio.paintedFaces()") == 0
    assert page.evaluate("studio.lights.length") == 0  # a new scene starts over
    page.close()

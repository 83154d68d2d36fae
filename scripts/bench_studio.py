#!/usr/bin/env python
"""Benchmark of the studio against a running server: what a designer waits for.

    python scripts/bench_studio.py [--scenes office,teaser] [--edits 20] [--locates 3]
                                   [--json bench_results/studio.json]

For each built-in scene it starts `torchlight studio SCENE` on a free loopback port and measures, over
HTTP and the WebSocket (the page's own requests):

- page load (HTTP): the page, its scripts (three.js, three-mesh-bvh), the scene summary and the mesh;
- page load (browser): Chromium (Debian's, through Playwright) from navigation until the page has built
  the scene and its BVH (skipped with --no-browser or without /usr/bin/chromium);
- edit: one light moved and its power changed, until the achieved view (lux per face) and the report
  are back: median and worst of --edits edits, the other lights' light cached as in the page's use;
  the same in the finished room's light (``?total=true``: every bounce at the surfaces' reflectances),
  its first request (which makes the interreflection operator) apart;
- locate: the desk tops at 500 lx and the floor at 300 lx (the office; the teaser: its floor at 300 lx),
  from POST /api/jobs until the WebSocket brings the result: the median of --locates (and the worst).

Budgets (issue 13): edit <= 100 ms on the office and <= 0.5 s on the teaser, locate on the office <= 2 s,
page load of the teaser <= 3 s; (issue 41) an edit in the finished room's light <= 0.3 s on the office.
Table on stdout, JSON on disk.
"""
import argparse
import asyncio
import json
import os
import platform
import socket
import statistics
import subprocess
import sys
import time
import urllib.request

import numpy as np

from _report import write_json
from torchlight.examples import scenes
from torchlight.studio.messages import paint_message
from torchlight.studio.state import lights_json

BUDGETS = {("office", "edit"): 0.1, ("teaser", "edit"): 0.5, ("office", "locate"): 2.0, ("teaser", "page load (browser)"): 3.0,
           ("office", "edit (finished room)"): 0.3}
CHROMIUM = "/usr/bin/chromium"
PAGE_FILES = ["/", "/static/studio.js", "/static/view.js", "/static/paint.js", "/static/history.js", "/static/colours.js",
              "/static/studio.css", "/static/vendor/three/three.module.js",
              "/static/vendor/three/three.core.js", "/static/vendor/three/addons/controls/OrbitControls.js",
              "/static/vendor/three-mesh-bvh/index.module.js", "/api/scene", "/api/scene/mesh"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get(url: str) -> bytes:
    with urllib.request.urlopen(url, timeout=60) as response:
        return response.read()


def post(url: str, body: bytes, method: str = "POST", content_type: str = "application/octet-stream") -> bytes:
    request = urllib.request.Request(url, data=body, method=method, headers={"Content-Type": content_type})
    with urllib.request.urlopen(request, timeout=300) as response:
        return response.read()


def paint(mesh, scene_name: str) -> np.ndarray:
    """Per face: desk tops (up-facing, 0.5-1.2 m) 500 lx and the floor 300 lx (the teaser: its floor)."""
    v = mesh.vertices[mesh.faces]
    normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    up = normal[:, 2] / np.linalg.norm(normal, axis=1) > 0.99
    height = v[:, :, 2].mean(1)
    level = np.full(len(mesh.faces), np.nan)
    if scene_name == "office":
        level[up & (height > 0.5) & (height < 1.2)] = 500.0
    level[up & (height < 1e-3)] = 300.0
    return level


async def locate_over_websocket(base: str, body: bytes) -> tuple[float, dict]:
    import websockets

    t = time.perf_counter()
    job = json.loads(post(base + "/api/jobs", body))["id"]
    async with websockets.connect(base.replace("http", "ws") + f"/api/jobs/{job}/watch") as ws:
        while True:
            state = json.loads(await ws.recv())
            if state.get("status") not in (None, "running"):
                break
    seconds = time.perf_counter() - t
    if state["status"] != "done":
        raise RuntimeError(f"locate ended {state['status']}: {state.get('error')}")
    return seconds, state["result"]


def browser_load(base: str) -> float:
    from playwright.sync_api import sync_playwright

    args = ["--no-sandbox", "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--no-first-run", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=args, headless=True)
        page = browser.new_page(viewport={"width": 1280, "height": 860})
        page.goto("about:blank")
        t = time.perf_counter()
        page.goto(base + "/")
        page.wait_for_function("window.studio && window.studio.ready", timeout=60_000)
        seconds = time.perf_counter() - t
        browser.close()
    return seconds


def bench_scene(name: str, edits: int, locates: int, browser: bool, seed: int) -> dict:
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    server = subprocess.Popen([sys.executable, "-m", "torchlight.cli", "studio", f"builtin:{name}", "--port", str(port)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    try:
        for _ in range(600):
            try:
                get(base + "/api/scene")
                break
            except OSError:
                if server.poll() is not None:
                    raise RuntimeError(f"torchlight studio builtin:{name} exited with {server.returncode}")
                time.sleep(0.1)
        out = {"scene": name}
        t = time.perf_counter()
        sizes = sum(len(get(base + path)) for path in PAGE_FILES)
        out["page load (HTTP)"], out["page bytes"] = time.perf_counter() - t, sizes
        if browser:
            out["page load (browser)"] = browser_load(base)
        builtin = scenes.get(name)
        level = paint(builtin.mesh, name)
        post(base + "/api/paint", paint_message(level), method="PUT")
        # Edits: the built-in lights, one moved 5-25 cm along its plane and its power changed per edit.
        # (each pass its own moves: the second's lights are none the first cached)
        for offset, (query, column) in enumerate((("", "edit"), ("?total=true", "edit (finished room)"))):
            lights = lights_json(builtin.lights)
            t = time.perf_counter()
            post(base + "/api/achieved" + query, json.dumps({"lights": lights}).encode(), content_type="application/json")
            out[f"{column} first"] = time.perf_counter() - t  # (the finished room's: its operator made once)
            rng = np.random.default_rng(seed + 1000 * offset)
            seconds = []
            for e in range(edits):
                k = e % len(lights)
                normal = np.array(lights[k]["normal"])
                step = rng.uniform(-0.25, 0.25, 3)
                step -= normal * (step @ normal)  # along the light's own plane
                lights[k] = dict(lights[k], position=(np.array(lights[k]["position"]) + step).tolist(),
                                 power=lights[k]["power"] * rng.uniform(0.8, 1.25))
                t = time.perf_counter()
                answer = json.loads(post(base + "/api/achieved" + query, json.dumps({"lights": lights}).encode(),
                                         content_type="application/json"))
                seconds.append(time.perf_counter() - t)
                assert len(answer["achieved"]) == len(builtin.mesh.faces) and "report" in answer
            out[column], out[f"{column} worst"] = statistics.median(seconds), max(seconds)
        runs = [asyncio.run(locate_over_websocket(base, paint_message(level))) for _ in range(locates)]
        seconds = [s for s, _ in runs]
        result = runs[0][1]
        out["locate"], out["locate worst"] = statistics.median(seconds), max(seconds)
        out["locate lights"], out["locate error"] = len(result["lights"]), result["error"]
        out["locate seconds (server)"] = result["seconds"]
        return out
    finally:
        server.terminate()
        server.wait(10)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument("--scenes", default="office,teaser")
    parser.add_argument("--edits", type=int, default=20)
    parser.add_argument("--locates", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-browser", action="store_true")
    parser.add_argument("--json", default="bench_results/studio.json")
    args = parser.parse_args()
    browser = not args.no_browser and os.path.exists(CHROMIUM)
    rows = [bench_scene(name, args.edits, args.locates, browser, args.seed) for name in args.scenes.split(",")]
    columns = ["page load (HTTP)", "page load (browser)", "edit", "edit worst", "edit (finished room)",
               "edit (finished room) worst", "locate", "locate worst"]
    print(f"{'scene':8s} " + " ".join(f"{c:>20s}" for c in columns) + "   lights  error")
    for row in rows:
        cells = []
        for c in columns:
            value = row.get(c)
            budget = BUDGETS.get((row["scene"], c.removesuffix(" worst")))
            mark = "" if budget is None or value is None else (" ok" if value <= budget else " OVER")
            cells.append(f"{'-' if value is None else f'{value:.3f} s'}{mark}".rjust(20))
        print(f"{row['scene']:8s} " + " ".join(cells) + f"   {row['locate lights']:6d}  {100 * row['locate error']:.1f} %")
    budgets = {f"{s} {c}": {"budget": b, "measured": next((r.get(c) for r in rows if r["scene"] == s), None)}
               for (s, c), b in BUDGETS.items()}
    for key, entry in budgets.items():
        entry["met"] = None if entry["measured"] is None else entry["measured"] <= entry["budget"]
    write_json({"machine": f"{platform.node()} ({os.cpu_count()} CPUs)", "date": time.strftime("%Y-%m-%d"),
                "command": " ".join(sys.argv), "rows": rows, "budgets": budgets}, args.json)


if __name__ == "__main__":
    main()

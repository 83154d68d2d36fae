"""The studio's backend: a small ASGI app (FastAPI) that holds one scene in memory, serves the page, and
locates lights for what the page paints.

The scene (its mesh, atlas and raycaster: a :class:`torchlight.studio.workspace.Workspace`) is built
once, when the server starts, a mesh is uploaded or mid-air planes change, so no request pays for it. The
page paints per mesh face and sends the paint as one binary message (:mod:`torchlight.studio.messages`)
that becomes the same :class:`torchlight.intent.Intent` every other target source gives ``locate``
(:class:`torchlight.intent.targets.FaceTarget`).

Routes:
    GET    /                     the page (and /static/...: its scripts, vendored three.js)
    GET    /api/scene            the scene: faces, planes, parts, the default mount's planes, face areas
    GET    /api/scene/mesh       the mesh as binary arrays
    POST   /api/scene?name=F     a mesh file's bytes (OBJ, PLY, STL, OFF, glTF/GLB; at most ``max_upload``)
    POST   /api/midair           ``{"heights": [m], "stacks": [[bottom, top, step]]}``: the mid-air planes
    PUT    /api/paint            a paint message: the paint edits are judged against
    GET    /api/paint            that paint message again (204: none yet), for a page opened or reloaded
    PUT    /api/mount            ``{"planes": [...], "whole": [...]}`` (plane indices; ``{}``: the default):
                                 the mount the page chose, kept for a page opened later
    GET    /api/session          what a page opened later takes up: ``lights`` (as last shown or located),
                                 ``mount`` (null: the default) and the running ``job`` (its state, or null)
    POST   /api/jobs             a paint message; query ``power`` (lm, default: chosen), ``max_lights``,
                                 ``seed``, ``mount`` (plane indices, comma-separated: on each, the default
                                 rules' texels, or all of a plane they give none) and ``whole`` (planes
                                 mounted whole); default: the CLI's mount: starts a locate, returns its id
    GET    /api/jobs/{id}        its state (stage, fraction, status; the result once done)
    DELETE /api/jobs/{id}        cancels it
    WS     /api/jobs/{id}/watch  its state as it changes, the result at the end; send "cancel" to cancel
    POST   /api/locate           a locate, answered when done (same query and body as /api/jobs)
    POST   /api/achieved         ``{"lights": [...]}`` (lights.json), query ``bounces``: lux per face and
                                 per corner, the report (the lights are kept as the page's)
    POST   /api/spec/save        a paint message: the paint spec (JSON) that paints the same faces
    POST   /api/spec/load        a paint spec (JSON): the paint message it paints on this mesh
    POST   /api/export/radiance  ``{"lights": [...]}``: the scene and lights as Radiance scene text
    POST   /api/export/gltf      ``{"lights": [...]}``: a GLB of the mesh, its direct illuminance per vertex
                                 and the lights (:mod:`torchlight.io.gltf`)

A locate's answer and every edit's carry one error and one report: those ``torchlight locate`` gives
the same lights (:func:`torchlight.intent.report.surface_report`, every covered texel).

Every bad request gets one line (``{"detail": ...}``) and a 4xx status; the server keeps serving. It
reads no file but the package's own and the mesh it was started on.
"""
from __future__ import annotations

import asyncio
import dataclasses
import json
import os
import tempfile
import time
from importlib import resources

import numpy as np
from fastapi import FastAPI, HTTPException, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from fastapi.staticfiles import StaticFiles
from starlette.concurrency import run_in_threadpool

from torchlight.errors import TorchlightError
from torchlight.io.json_file import json_safe
from torchlight.studio.jobs import Busy, Jobs, worker
from torchlight.studio.messages import (MESH_MAGIC, PAINT_MAGIC, mesh_message, paint_message,  # noqa: F401
                                        paint_to_spec, parse_paint)
from torchlight.studio.painted import PaintedFaces
from torchlight.studio.workspace import Workspace, check_midair

MAX_UPLOAD = 64 << 20  # bytes: a mesh upload larger than this is refused (413)
MAX_MESSAGE = 16 << 20  # bytes: a paint message, a spec or a lights list larger than this is refused
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb")
WATCH_INTERVAL = 0.1  # s between a watched job's state messages
STATIC = resources.files("torchlight.studio") / "static"


class Studio:
    """The server's state: the workspace (replaced whole on an upload), what the page painted, showed
    and chose (kept for a page opened later: a reload loses nothing), the jobs."""

    def __init__(self, workspace: Workspace, executor, jobs: Jobs | None = None, luminaire=None):
        self.workspace = workspace
        self.luminaire = luminaire  # the standard light (a Luminaire given at start), or None: Lambertian squares
        self.target = None  # the PaintedFaces of the last paint the page sent
        self.paint_body = None  # that paint message, as sent
        self.lights = []  # the page's lights (lights.json entries) as last shown or located
        self.mount = None  # the mount the page chose ({"planes": [...], "whole": [...]}), None: the default
        self.executor = executor  # the one thread all torch work runs on (torchlight.studio.jobs)
        self.jobs = jobs or Jobs(executor)  # kept across scenes: one locate at a time, whichever scene

    def carried(self, workspace: Workspace) -> "Studio":
        """This studio on a rebuilt ``workspace`` of the same mesh (mid-air planes changed): the paint and
        the lights stay, the mount is the new scene's default."""
        studio = Studio(workspace, self.executor, self.jobs, self.luminaire)
        if self.paint_body is not None:
            studio.paint(self.paint_body)
        studio.lights = self.lights
        return studio

    async def run(self, function, *args):
        """``function(*args)`` on the worker thread, awaited."""
        return await asyncio.get_running_loop().run_in_executor(self.executor, lambda: function(*args))

    def paint(self, body: bytes, where: str = "paint message") -> PaintedFaces:
        target = PaintedFaces(self.workspace.scene, parse_paint(body, len(self.workspace.scene.mesh.faces)), where=where)
        self.target, self.paint_body = target, body
        return target

    def locate(self, target, workspace: Workspace, *, power=None, max_lights=None, seed=0, mount=None) -> dict:
        """Lights for ``target`` (a :class:`PaintedFaces` on ``workspace``'s scene; ``mount``: a Mount or
        None, the default), with what the page shows; its ``error`` is its report's."""
        from torchlight.inverse.locate import locate

        t = time.perf_counter()
        painted = int(target.intent.painted.sum())
        if painted == 0:
            raise TorchlightError("paint message: no face is painted (give a level, a minimum or a maximum)")
        options = {"seed": seed}
        if max_lights is not None:
            options["max_lights"] = max_lights
        if mount is not None:
            options["mounts"] = mount
        result = locate(workspace.scene, target, power, progress=False, luminaire=self.luminaire, **options)
        located = time.perf_counter() - t
        lights = result.lights
        completion = result.completion
        gains = completion.gains if completion is not None and len(completion.gains) == len(lights) else None
        shown = workspace.evaluate(target, lights, gains=gains)
        self.lights = lights_json(lights)
        return json_safe({
            "painted_faces": painted, "error": shown["report"]["error"], "mount": result.mount.describe(),
            "mount_planes": [int(p) for p in result.mount.planes.nonzero()[:, 0].tolist()],
            "lights": self.lights, **shown,
            "seconds": {"locate": located, "shown": time.perf_counter() - t - located}})


def lights_json(lights) -> list[dict]:
    """The page's lights (a luminaire's aim too; never its file, which only the server names)."""
    entries = [{"position": [float(x) for x in lights.position[k]], "normal": [float(x) for x in lights.normal[k]],
                "power": float(lights.power[k]), "size": float(lights.size[k]),
                "plane": int(lights.plane[k]) if lights.plane is not None else -1} for k in range(len(lights))]
    if lights.luminaire is not None:
        for entry, aim in zip(entries, lights.aims().tolist()):
            entry["aim"] = [float(x) for x in aim]
    return entries


def create_app(source=None, name: str | None = None, *, max_upload: int = MAX_UPLOAD, luminaire=None) -> FastAPI:
    """The studio app on ``source`` (a mesh path or ``trimesh.Trimesh``; default: the built-in office).
    ``luminaire`` (a :class:`torchlight.forward.luminaire.Luminaire`): every light located, shown and
    exported is that luminaire, not a Lambertian square."""
    if source is None:
        from torchlight.scene import scenes

        source, name = scenes.get("office").mesh, "builtin:office"
    app = FastAPI(title="torchlight studio")
    executor = worker()
    app.state.studio = Studio(executor.submit(Workspace, source, name or str(source)).result(), executor,
                              luminaire=luminaire)
    # Imported now, not by the first request: a locate pays for no import.
    import torchlight.intent.paint  # noqa: F401
    import torchlight.inverse.locate  # noqa: F401
    import torchlight.inverse.standard_power  # noqa: F401

    def bad(error, status: int = 400):
        text = str(error).splitlines()[0] if str(error) else type(error).__name__
        return HTTPException(status_code=status, detail=text)

    async def read_body(request: Request, limit: int, what: str) -> bytes:
        declared = request.headers.get("content-length")
        if declared is not None and declared.isdigit() and int(declared) > limit:
            raise bad(f"{what}: {int(declared)} bytes, at most {limit} allowed", 413)
        body = bytearray()
        async for chunk in request.stream():
            body += chunk
            if len(body) > limit:
                raise bad(f"{what}: more than {limit} bytes, at most {limit} allowed", 413)
        return bytes(body)

    async def read_json(request: Request, what: str):
        body = await read_body(request, MAX_MESSAGE, what)
        try:
            return json.loads(body)
        except (json.JSONDecodeError, UnicodeDecodeError) as error:
            raise bad(f"{what}: not valid JSON ({error})")

    def read_lights(data, where: str = "lights"):
        from torchlight.forward.lights import Lights

        luminaire = app.state.studio.luminaire
        try:
            lights = Lights.from_dict(data, where, luminaire=luminaire)
        except TorchlightError as error:
            raise bad(error)
        if luminaire is None:
            return lights
        # The server's luminaire, aimed where the page says (a light it added: along its plane's first axis).
        return dataclasses.replace(lights, aim=lights.aims())

    def plane_list(values, what: str) -> list[int]:
        planes = app.state.studio.workspace.scene.num_planes
        if not all(isinstance(p, int) and not isinstance(p, bool) and 0 <= p < planes for p in values):
            raise bad(f"{what}: expected plane indices 0..{planes - 1}")
        return sorted(set(values))

    def mount_choice(mount: str | None, whole: str | None) -> dict | None:
        """The page's mount from a query's ``mount`` and ``whole`` (None: the default)."""
        if not mount and not whole:
            return None
        chosen = {}
        for key, name, text in (("planes", "mount", mount), ("whole", "whole", whole)):
            try:
                values = [int(p) for p in text.split(",")] if text else []
            except ValueError:
                raise bad(f"{name} = {text!r}; expected plane indices separated by commas")
            chosen[key] = plane_list(values, f"{name} = {text!r}")
        return chosen

    # -- the page ------------------------------------------------------------------------------------
    @app.get("/", include_in_schema=False)
    def page():
        return FileResponse(str(STATIC / "index.html"), media_type="text/html")

    app.mount("/static", StaticFiles(directory=str(STATIC)), name="static")

    # -- the scene -----------------------------------------------------------------------------------
    @app.get("/api/scene")
    def scene_summary():
        return app.state.studio.workspace.summary

    @app.get("/api/scene/mesh")
    def scene_mesh():
        mesh = app.state.studio.workspace.scene.mesh
        return Response(mesh_message(mesh.vertices, mesh.faces), media_type="application/octet-stream")

    @app.post("/api/scene")
    async def upload_scene(request: Request, name: str = ""):
        suffix = os.path.splitext(name)[1].lower()
        if suffix not in MESH_SUFFIXES:
            raise bad(f"upload {name!r}: expected a mesh file named *{', *'.join(MESH_SUFFIXES)}")
        body = await read_body(request, max_upload, f"upload {name!r}")
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "upload" + suffix)
            with open(path, "wb") as f:
                f.write(body)
            try:  # read and built off the event loop: the server keeps answering while a large mesh loads
                from torchlight.scene.mesh import load_mesh

                mesh = await run_in_threadpool(load_mesh, path)
                mesh.source = name
                workspace = await app.state.studio.run(Workspace, mesh, name)
            except TorchlightError as error:
                raise bad(f"upload {name!r}: {str(error).replace(path, name)}")
            except Exception as error:  # a parser's own error on bytes that are no mesh of that kind
                raise bad(f"upload {name!r}: not a readable {suffix[1:].upper()} mesh ({type(error).__name__}: {error})")
        app.state.studio = Studio(workspace, executor, app.state.studio.jobs, luminaire)
        return workspace.summary

    @app.post("/api/midair")
    async def set_midair(request: Request):
        heights, stacks = _checked(check_midair, await read_json(request, "mid-air planes"), "mid-air planes", bad)
        old = app.state.studio.workspace
        try:
            workspace = await app.state.studio.run(Workspace, old.source, old.name, heights, stacks)
        except TorchlightError as error:
            raise bad(f"mid-air planes: {error}")
        app.state.studio = await app.state.studio.run(app.state.studio.carried, workspace)
        return workspace.summary

    # -- paint and locate ----------------------------------------------------------------------------
    async def painted_target(request: Request):
        studio = app.state.studio
        body = await read_body(request, MAX_MESSAGE, "paint message")
        try:
            return studio, studio.paint(body)
        except TorchlightError as error:
            raise bad(error)

    @app.put("/api/paint")
    async def put_paint(request: Request):
        studio, target = await painted_target(request)
        return {"painted_faces": int(target.intent.painted.sum())}

    @app.get("/api/paint")
    def get_paint():
        body = app.state.studio.paint_body
        if body is None:
            return Response(status_code=204)
        return Response(body, media_type="application/octet-stream")

    @app.put("/api/mount")
    async def put_mount(request: Request):
        data = await read_json(request, "mount")
        if not isinstance(data, dict) or set(data) - {"planes", "whole"} or not all(
                isinstance(v, list) for v in data.values()):
            raise bad('mount: expected {"planes": [plane, ...], "whole": [plane, ...]} ({} for the default)')
        chosen = {key: plane_list(data.get(key, []), f"mount: {key}") for key in ("planes", "whole")}
        app.state.studio.mount = chosen if data else None
        return {"mount": app.state.studio.mount}

    @app.get("/api/session")
    def session():
        studio = app.state.studio
        running = studio.jobs.running()
        return {"lights": studio.lights, "mount": studio.mount,
                "job": running.state(with_result=False) if running is not None else None}

    @app.post("/api/jobs", status_code=202)
    async def start_job(request: Request, power: float | None = None, max_lights: int | None = None, seed: int = 0,
                        mount: str | None = None, whole: str | None = None):
        studio, target = await painted_target(request)
        options = _locate_options(power, max_lights, seed, mount_choice(mount, whole), bad)
        if int(target.intent.painted.sum()) == 0:
            raise bad("paint message: no face is painted (give a level, a minimum or a maximum)")
        try:
            entry = studio.jobs.start(located(studio, target, options))
        except Busy as error:
            raise bad(error, 409)
        return entry.state()

    def located(studio: Studio, target, options: dict):
        """The job's work: the mount the page chose made on the worker, then the locate."""
        workspace, chosen = studio.workspace, options.pop("mount")

        def work():
            mount = None if chosen is None else workspace.mount(chosen["planes"], chosen["whole"])
            return studio.locate(target, workspace, mount=mount, **options)

        return work

    def job(job_id: str):
        entry = app.state.studio.jobs.get(job_id)
        if entry is None:
            raise bad(f"no job {job_id!r}", 404)
        return entry

    @app.get("/api/jobs/{job_id}")
    def job_state(job_id: str):
        return job(job_id).state()

    @app.delete("/api/jobs/{job_id}")
    def cancel_job(job_id: str):
        entry = job(job_id)
        entry.job.cancel()
        return entry.state(with_result=False)

    @app.websocket("/api/jobs/{job_id}/watch")
    async def watch_job(socket: WebSocket, job_id: str):
        await socket.accept()
        entry = app.state.studio.jobs.get(job_id)
        if entry is None:
            await socket.send_json({"status": "failed", "error": f"no job {job_id!r}"})
            await socket.close(code=1008)
            return

        async def listen():  # "cancel" cancels; anything else (bytes too) is answered and ignored
            while True:
                message = await socket.receive()
                if message["type"] == "websocket.disconnect":
                    return
                text = message.get("text")
                if text is not None and text.strip() == "cancel":
                    entry.job.cancel()
                else:
                    shown = repr(text[:40]) if text is not None else f"{len(message.get('bytes') or b'')} bytes"
                    await socket.send_json({"warning": f"unknown message {shown}; send \"cancel\" to cancel"})

        listener = asyncio.ensure_future(listen())
        try:
            last = None
            while not entry.finished.is_set():
                state = entry.state(with_result=False)
                if state != last:
                    await socket.send_json(state)
                    last = state
                await asyncio.sleep(WATCH_INTERVAL)
            await socket.send_json(entry.state())
            await socket.close()
        except (WebSocketDisconnect, RuntimeError):  # the page went away: the job goes on
            pass
        finally:
            listener.cancel()

    @app.post("/api/locate")
    async def locate_now(request: Request, power: float | None = None, max_lights: int | None = None, seed: int = 0,
                         mount: str | None = None, whole: str | None = None):
        studio, target = await painted_target(request)
        options = _locate_options(power, max_lights, seed, mount_choice(mount, whole), bad)
        try:
            entry = studio.jobs.start(located(studio, target, options))
        except Busy as error:
            raise bad(error, 409)
        await run_in_threadpool(entry.finished.wait)
        if entry.status != "done":
            raise bad(entry.error or entry.status, 400)
        return entry.result

    # -- edit and see, save, export ------------------------------------------------------------------
    @app.post("/api/achieved")
    async def achieved(request: Request, bounces: int = 0):
        if not 0 <= bounces <= 16:
            raise bad(f"bounces = {bounces}; expected 0 (direct light) to 16")
        data = await read_json(request, "lights")
        lights = read_lights(data)
        studio = app.state.studio
        answer = await studio.run(studio.workspace.evaluate, studio.target, lights, bounces)
        studio.lights = data["lights"]  # read: the page's lights, for a page opened later
        return JSONResponse(json_safe(answer))

    @app.post("/api/spec/save")
    async def save_spec(request: Request):
        studio = app.state.studio
        body = await read_body(request, MAX_MESSAGE, "paint message")
        mesh = studio.workspace.scene.mesh
        try:
            return paint_to_spec(parse_paint(body, len(mesh.faces)), mesh.face_index, studio.workspace.name)
        except TorchlightError as error:
            raise bad(error)

    @app.post("/api/spec/load")
    async def load_spec(request: Request):
        from torchlight.intent.paint import PaintSpec

        spec = await read_json(request, "paint spec")
        try:
            scene = app.state.studio.workspace.scene
            spec = await app.state.studio.run(lambda: PaintSpec(scene, spec, where="paint spec"))
            intent, region = await app.state.studio.run(lambda: (spec.intent_at_faces(), spec.rules_at_faces()))
        except TorchlightError as error:
            raise bad(error)
        return Response(paint_message(intent.level.numpy(), intent.lower.numpy(), intent.upper.numpy(), region.numpy(),
                                      spec.region_names), media_type="application/octet-stream")

    @app.post("/api/export/radiance")
    async def export_radiance(request: Request, albedo: float = 0.5):
        from torchlight.io.radiance import scene_to_rad

        lights = read_lights(await read_json(request, "lights"))
        if not 0 <= albedo < 1:
            raise bad(f"albedo = {albedo}; expected 0 <= albedo < 1")
        mesh = app.state.studio.workspace.scene.mesh
        if lights.luminaire is not None:
            raise bad("the Radiance export of luminaires writes their distribution beside the scene: save lights.json "
                      "and run torchlight export DIR --radiance FILE.rad")
        try:
            text = scene_to_rad(mesh.vertices, mesh.faces, lights, albedo=albedo)
        except TorchlightError as error:
            raise bad(error)
        return PlainTextResponse(text, headers={"Content-Disposition": 'attachment; filename="scene.rad"'})

    @app.post("/api/export/gltf")
    async def export_gltf(request: Request):
        from torchlight.forward.radiosity import simulate
        from torchlight.io.gltf import glb_bytes

        lights = read_lights(await read_json(request, "lights"))
        workspace = app.state.studio.workspace
        mesh = workspace.scene.mesh

        def build() -> bytes:
            lux = simulate(workspace.scene, lights, bounces=0, progress=False).at_vertices().numpy()
            return glb_bytes(mesh.vertices, mesh.input_faces, lux, lights, name=workspace.name, parts=mesh.input_parts())

        return Response(await app.state.studio.run(build), media_type="model/gltf-binary",
                        headers={"Content-Disposition": 'attachment; filename="scene.glb"'})

    return app


def _checked(check, data, where: str, bad):
    try:
        return check(data, where)
    except TorchlightError as error:
        raise bad(error)


def _locate_options(power, max_lights, seed, mount: dict | None, bad) -> dict:
    if power is not None and not (np.isfinite(power) and power > 0):
        raise bad(f"power = {power}; expected a positive number of lumens (or none: chosen)")
    if max_lights is not None and not 1 <= max_lights <= 256:
        raise bad(f"max_lights = {max_lights}; expected 1 to 256")
    return {"power": power, "max_lights": max_lights, "seed": seed, "mount": mount}


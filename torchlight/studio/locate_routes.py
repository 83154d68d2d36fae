"""The studio's paint and locate routes: the paint and the mount the page chose, the session a page opened
later takes up, locate jobs (started, watched over a WebSocket, cancelled) and a locate answered when done."""
from __future__ import annotations

import asyncio

from fastapi import APIRouter, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool

from torchlight.errors import TorchlightError
from torchlight.studio.jobs import Busy
from torchlight.studio.requests import (MAX_MESSAGE, bad, locate_query, mount_choice, plane_list, read_body,
                                        read_json)
from torchlight.studio.state import Studio

WATCH_INTERVAL = 0.1  # s between a watched job's state messages

router = APIRouter()


async def painted_target(request: Request):
    """The studio and the :class:`PaintedFaces` of the paint message in the request's body (kept as the page's)."""
    studio = request.app.state.studio
    body = await read_body(request, MAX_MESSAGE, "paint message")
    try:
        return studio, studio.paint(body)
    except TorchlightError as error:
        raise bad(error)


@router.put("/api/paint")
async def put_paint(request: Request):
    studio, target = await painted_target(request)
    return {"painted_faces": int(target.intent.painted.sum())}


@router.get("/api/paint")
def get_paint(request: Request):
    body = request.app.state.studio.paint_body
    if body is None:
        return Response(status_code=204)
    return Response(body, media_type="application/octet-stream")


@router.put("/api/mount")
async def put_mount(request: Request):
    studio = request.app.state.studio
    data = await read_json(request, "mount")
    if not isinstance(data, dict) or set(data) - {"planes", "whole"} or not all(
            isinstance(v, list) for v in data.values()):
        raise bad('mount: expected {"planes": [plane, ...], "whole": [plane, ...]} ({} for the default)')
    chosen = {key: plane_list(studio, data.get(key, []), f"mount: {key}") for key in ("planes", "whole")}
    studio.mount = chosen if data else None
    return {"mount": studio.mount}


@router.get("/api/session")
def session(request: Request):
    studio = request.app.state.studio
    running = studio.jobs.running()
    return {"lights": studio.lights, "mount": studio.mount,
            "job": running.state(with_result=False) if running is not None else None}


def located(studio: Studio, target, query: dict):
    """The job's work: the mount the page chose made on the worker, then the locate (``query``: what
    :func:`torchlight.studio.requests.locate_query` checked)."""
    workspace, chosen = studio.workspace, query.pop("mount")

    def work():
        mount = None if chosen is None else workspace.mount(chosen["planes"], chosen["whole"])
        return studio.locate(target, workspace, mount=mount, **query)

    return work


async def started(request: Request, power, max_lights, seed, mount, whole):
    """A locate of the request's paint started on the worker: its job entry (409 while another runs)."""
    studio, target = await painted_target(request)
    query = locate_query(power, max_lights, seed, mount_choice(studio, mount, whole))
    if int(target.intent.painted.sum()) == 0:
        raise bad("paint message: no face is painted (give a level, a minimum or a maximum)")
    try:
        return studio.jobs.start(located(studio, target, query))
    except Busy as error:
        raise bad(error, 409)


@router.post("/api/jobs", status_code=202)
async def start_job(request: Request, power: float | None = None, max_lights: int | None = None, seed: int = 0,
                    mount: str | None = None, whole: str | None = None):
    entry = await started(request, power, max_lights, seed, mount, whole)
    return entry.state()


def job(request, job_id: str):
    entry = request.app.state.studio.jobs.get(job_id)
    if entry is None:
        raise bad(f"no job {job_id!r}", 404)
    return entry


@router.get("/api/jobs/{job_id}")
def job_state(request: Request, job_id: str):
    return job(request, job_id).state()


@router.delete("/api/jobs/{job_id}")
def cancel_job(request: Request, job_id: str):
    entry = job(request, job_id)
    entry.job.cancel()
    return entry.state(with_result=False)


@router.websocket("/api/jobs/{job_id}/watch")
async def watch_job(socket: WebSocket, job_id: str):
    await socket.accept()
    entry = socket.app.state.studio.jobs.get(job_id)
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


@router.post("/api/locate")
async def locate_now(request: Request, power: float | None = None, max_lights: int | None = None, seed: int = 0,
                     mount: str | None = None, whole: str | None = None):
    entry = await started(request, power, max_lights, seed, mount, whole)
    await run_in_threadpool(entry.finished.wait)
    if entry.status != "done":
        raise bad(entry.error or entry.status, 400)
    return entry.result

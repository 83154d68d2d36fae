"""The studio server's state: the workspace, what the page painted, showed and chose, the jobs."""
from __future__ import annotations

import asyncio
import dataclasses
import time

from torchlight.errors import TorchlightError
from torchlight.io.json_file import json_safe
from torchlight.studio.jobs import Jobs
from torchlight.studio.messages import parse_paint
from torchlight.studio.painted import PaintedFaces
from torchlight.studio.workspace import Workspace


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
        self.plan = None  # the PNG of the last design's plan (torchlight.studio.design), None before one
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
        from torchlight.inverse.params import LocateParams

        t = time.perf_counter()
        painted = int(target.intent.painted.sum())
        if painted == 0:
            raise TorchlightError("paint message: no face is painted (give a level, a minimum or a maximum)")
        params = LocateParams(power=power, seed=seed, mounts=mount, luminaire=self.luminaire)
        if max_lights is not None:
            params = dataclasses.replace(params, max_lights=max_lights)
        result = locate(workspace.scene, target, params=params, progress=False)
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

"""Reading the studio's requests: bodies within their limits, JSON, lights, plane lists and the locate's
query, each refused with one line (an :class:`fastapi.HTTPException` whose ``detail`` is that line)."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
from fastapi import HTTPException, Request

from torchlight.errors import TorchlightError

MAX_MESSAGE = 16 << 20  # bytes: a paint message, a spec or a lights list larger than this is refused


def bad(error, status: int = 400) -> HTTPException:
    """The one-line answer to a bad request (``error``: a message or an exception)."""
    text = str(error).splitlines()[0] if str(error) else type(error).__name__
    return HTTPException(status_code=status, detail=text)


def checked(check, data, where: str):
    """``check(data, where)``, its :class:`TorchlightError` as a bad request."""
    try:
        return check(data, where)
    except TorchlightError as error:
        raise bad(error)


async def read_body(request: Request, limit: int, what: str) -> bytes:
    """The request's bytes; 413 as soon as they pass ``limit`` (declared or streamed)."""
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


def read_lights(studio, data, where: str = "lights"):
    """``data`` (lights.json's content) as the studio's :class:`Lights`: its luminaire where it has one."""
    from torchlight.forward.lights import Lights

    luminaire = studio.luminaire
    try:
        lights = Lights.from_dict(data, where, luminaire=luminaire)
    except TorchlightError as error:
        raise bad(error)
    if luminaire is None:
        return lights
    # The server's luminaire, aimed where the page says (a light it added: along its plane's first axis).
    return dataclasses.replace(lights, aim=lights.aims())


def plane_list(studio, values, what: str) -> list[int]:
    """``values`` as sorted distinct plane indices of the studio's scene."""
    planes = studio.workspace.scene.num_planes
    if not all(isinstance(p, int) and not isinstance(p, bool) and 0 <= p < planes for p in values):
        raise bad(f"{what}: expected plane indices 0..{planes - 1}")
    return sorted(set(values))


def mount_choice(studio, mount: str | None, whole: str | None) -> dict | None:
    """The page's mount from a query's ``mount`` and ``whole`` (None: the default)."""
    if not mount and not whole:
        return None
    chosen = {}
    for key, name, text in (("planes", "mount", mount), ("whole", "whole", whole)):
        try:
            values = [int(p) for p in text.split(",")] if text else []
        except ValueError:
            raise bad(f"{name} = {text!r}; expected plane indices separated by commas")
        chosen[key] = plane_list(studio, values, f"{name} = {text!r}")
    return chosen


def locate_query(power, max_lights, seed, mount: dict | None) -> dict:
    """A locate's query, checked: ``power`` (lm or None: chosen), ``max_lights``, ``seed``, ``mount``."""
    if power is not None and not (np.isfinite(power) and power > 0):
        raise bad(f"power = {power}; expected a positive number of lumens (or none: chosen)")
    if max_lights is not None and not 1 <= max_lights <= 256:
        raise bad(f"max_lights = {max_lights}; expected 1 to 256")
    return {"power": power, "max_lights": max_lights, "seed": seed, "mount": mount}

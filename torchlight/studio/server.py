"""The studio's backend: a small ASGI app (FastAPI) that holds one scene in memory and locates lights for
what the page paints.

The scene (its mesh, atlas and raycaster) is built once, when the server starts or a mesh is uploaded, so
no request pays for it. The page paints per mesh face; it sends the paint as one binary message
(:func:`parse_paint`) that becomes the same :class:`torchlight.intent.Intent` every other target source
gives `locate` (:class:`torchlight.intent.targets.FaceTarget`).

Routes:
    GET  /api/scene           the scene: source, faces, vertices, planes, the default mount's planes
    GET  /api/scene/mesh      the mesh as binary arrays (:func:`mesh_message`)
    POST /api/scene?name=F    a mesh file's bytes as the body (OBJ, PLY, STL, OFF, glTF/GLB; at most
                              ``max_upload`` bytes): the new scene
    POST /api/locate          a paint message as the body; query ``power`` (W, default: chosen),
                              ``max_lights``, ``seed``: the lights, the painted error, the painted faces

Every bad request gets one line (``{"detail": ...}``) and a 4xx status; the server keeps serving.
"""
from __future__ import annotations

import os
import struct
import tempfile
import threading

import numpy as np
from fastapi import FastAPI, HTTPException, Request
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool

from torchlight.errors import TorchlightError

PAINT_MAGIC = b"TLPAINT1"
MESH_MAGIC = b"TLMESH01"
MAX_UPLOAD = 64 << 20  # bytes: a mesh upload larger than this is refused (413)
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb")


def mesh_message(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """``MESH_MAGIC``, uint32 V, uint32 F, float32 vertices ``[V, 3]`` (m), uint32 faces ``[F, 3]``;
    little-endian."""
    v = np.ascontiguousarray(vertices, dtype="<f4")
    f = np.ascontiguousarray(faces, dtype="<u4")
    return MESH_MAGIC + struct.pack("<II", len(v), len(f)) + v.tobytes() + f.tobytes()


def paint_message(level: np.ndarray, lower: np.ndarray | None = None, upper: np.ndarray | None = None) -> bytes:
    """The paint of ``F`` faces as the page sends it: ``PAINT_MAGIC``, uint32 F, then float32 ``level``,
    ``lower`` (minimum) and ``upper`` (maximum), ``[F]`` each, lux, NaN where not given (a face with none
    of them is unpainted); little-endian."""
    level = np.asarray(level, dtype="<f4")
    nan = np.full(len(level), np.nan, dtype="<f4")
    parts = [level, nan if lower is None else np.asarray(lower, dtype="<f4"), nan if upper is None else np.asarray(upper, dtype="<f4")]
    return PAINT_MAGIC + struct.pack("<I", len(level)) + b"".join(p.tobytes() for p in parts)


def parse_paint(body: bytes, faces: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(level, lower, upper)`` ``[F]`` float64 from a :func:`paint_message` for a mesh of ``faces``
    faces; a :class:`TorchlightError` naming what is wrong otherwise."""
    head = len(PAINT_MAGIC) + 4
    if len(body) < head or body[:len(PAINT_MAGIC)] != PAINT_MAGIC:
        raise TorchlightError(f"paint message: expected it to start with {PAINT_MAGIC.decode()} and a face count")
    (count,) = struct.unpack("<I", body[len(PAINT_MAGIC):head])
    if count != faces:
        raise TorchlightError(f"paint message: it paints {count} faces, the scene has {faces}")
    if len(body) != head + 12 * count:
        raise TorchlightError(f"paint message: expected {head + 12 * count} bytes for {count} faces, got {len(body)}")
    arrays = np.frombuffer(body, dtype="<f4", offset=head).astype(np.float64).reshape(3, count)
    return arrays[0], arrays[1], arrays[2]


class Studio:
    """The scene the studio works on, built once per mesh; one locate at a time."""

    def __init__(self, source, name: str):
        from torchlight.scene import Scene

        self.scene = Scene.from_mesh(source)
        self.name = name
        self.busy = threading.Lock()
        self.summary = self._summary()  # once: the default mount's wall rule is the costly part

    def _summary(self) -> dict:
        from torchlight.inverse.mounts import make_mount

        mesh, mount = self.scene.mesh, make_mount(self.scene)
        return {"source": self.name, "faces": int(len(mesh.faces)), "vertices": int(len(mesh.vertices)),
                "planes": self.scene.num_planes, "mount": mount.describe(),
                "mount_planes": [int(p) for p in mount.planes.nonzero()[:, 0].tolist()],
                "face_plane": [int(p) for p in self.scene.face_plane.tolist()]}

    def locate(self, level, lower, upper, **options) -> dict:
        from torchlight.intent.targets import FaceTarget
        from torchlight.inverse.locate import locate

        target = FaceTarget(self.scene, level, lower=lower, upper=upper, where="paint message")
        painted = int(target.intent.painted.sum())
        if painted == 0:
            raise TorchlightError("paint message: no face is painted (give a level, a minimum or a maximum)")
        result = locate(self.scene, target, options.pop("power", None), progress=False, **options)
        lights = result.lights
        return {"painted_faces": painted, "error": float(result.forward_error), "mount": result.mount.describe(),
                "lights": [{"position": [float(x) for x in lights.position[k]],
                            "normal": [float(x) for x in lights.normal[k]],
                            "power": float(lights.power[k]), "size": float(lights.size[k]), "plane": int(lights.plane[k])}
                           for k in range(len(lights))]}


def create_app(source=None, name: str | None = None, *, max_upload: int = MAX_UPLOAD) -> FastAPI:
    """The studio app on ``source`` (a mesh path or ``trimesh.Trimesh``; default: the built-in office)."""
    if source is None:
        from torchlight.scene import scenes

        source, name = scenes.get("office").mesh, "builtin:office"
    app = FastAPI(title="torchlight studio")
    app.state.studio = Studio(source, name or str(source))

    def bad(error: Exception, status: int = 400):
        return HTTPException(status_code=status, detail=str(error).splitlines()[0] if str(error) else type(error).__name__)

    @app.get("/api/scene")
    def scene_summary():
        return app.state.studio.summary

    @app.get("/api/scene/mesh")
    def scene_mesh():
        mesh = app.state.studio.scene.mesh
        return Response(mesh_message(mesh.vertices, mesh.faces), media_type="application/octet-stream")

    @app.post("/api/scene")
    async def upload_scene(request: Request, name: str = ""):
        suffix = os.path.splitext(name)[1].lower()
        if suffix not in MESH_SUFFIXES:
            raise bad(f"upload {name!r}: expected a mesh file named *{', *'.join(MESH_SUFFIXES)}")
        declared = request.headers.get("content-length")
        if declared is not None and declared.isdigit() and int(declared) > max_upload:
            raise bad(f"upload {name!r}: {int(declared)} bytes, at most {max_upload} allowed", 413)
        body = bytearray()
        async for chunk in request.stream():
            body += chunk
            if len(body) > max_upload:
                raise bad(f"upload {name!r}: more than {max_upload} bytes, at most {max_upload} allowed", 413)
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "upload" + suffix)
            with open(path, "wb") as f:
                f.write(body)
            try:  # built off the event loop: the server keeps answering while a large mesh loads
                studio = await run_in_threadpool(Studio, path, name)
            except TorchlightError as error:
                raise bad(f"upload {name!r}: {error}")
            except Exception as error:  # a parser's own error on bytes that are no mesh of that kind
                raise bad(f"upload {name!r}: not a readable {suffix[1:].upper()} mesh ({type(error).__name__}: {error})")
        app.state.studio = studio
        return studio.summary

    @app.post("/api/locate")
    async def locate_paint(request: Request, power: float | None = None, max_lights: int | None = None, seed: int = 0):
        studio = app.state.studio
        body = await request.body()
        try:
            level, lower, upper = parse_paint(body, len(studio.scene.mesh.faces))
        except TorchlightError as error:
            raise bad(error)
        if not studio.busy.acquire(blocking=False):
            raise bad("a locate is already running", 409)
        try:
            options = {"seed": seed, "power": power}
            if max_lights is not None:
                options["max_lights"] = max_lights
            return await run_in_threadpool(studio.locate, level, lower, upper, **options)
        except TorchlightError as error:
            raise bad(error)
        finally:
            studio.busy.release()

    return app

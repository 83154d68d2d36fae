"""The studio's scene routes: the page, the scene's summary and mesh, a mesh uploaded, the mid-air planes."""
from __future__ import annotations

import os
import tempfile
from importlib import resources

from fastapi import APIRouter, Request
from fastapi.responses import FileResponse, Response
from starlette.concurrency import run_in_threadpool

from torchlight.errors import TorchlightError
from torchlight.studio.messages import mesh_message
from torchlight.studio.requests import bad, checked, read_body, read_json
from torchlight.studio.state import Studio
from torchlight.studio.workspace import Workspace, check_midair

MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb")
STATIC = resources.files("torchlight.studio") / "static"

router = APIRouter()


@router.get("/", include_in_schema=False)
def page():
    return FileResponse(str(STATIC / "index.html"), media_type="text/html")


@router.get("/api/scene")
def scene_summary(request: Request):
    return request.app.state.studio.workspace.summary


@router.get("/api/scene/mesh")
def scene_mesh(request: Request):
    mesh = request.app.state.studio.workspace.scene.mesh
    return Response(mesh_message(mesh.vertices, mesh.faces), media_type="application/octet-stream")


@router.post("/api/scene")
async def upload_scene(request: Request, name: str = ""):
    suffix = os.path.splitext(name)[1].lower()
    if suffix not in MESH_SUFFIXES:
        raise bad(f"upload {name!r}: expected a mesh file named *{', *'.join(MESH_SUFFIXES)}")
    body = await read_body(request, request.app.state.max_upload, f"upload {name!r}")
    studio = request.app.state.studio
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "upload" + suffix)
        with open(path, "wb") as f:
            f.write(body)
        try:  # read and built off the event loop: the server keeps answering while a large mesh loads
            from torchlight.scene.mesh import load_mesh

            mesh = await run_in_threadpool(load_mesh, path)
            mesh.source = name
            workspace = await studio.run(Workspace, mesh, name)
        except TorchlightError as error:
            raise bad(f"upload {name!r}: {str(error).replace(path, name)}")
        except Exception as error:  # a parser's own error on bytes that are no mesh of that kind
            raise bad(f"upload {name!r}: not a readable {suffix[1:].upper()} mesh ({type(error).__name__}: {error})")
    request.app.state.studio = Studio(workspace, studio.executor, studio.jobs, studio.luminaire)
    return workspace.summary


@router.post("/api/midair")
async def set_midair(request: Request):
    heights, stacks = checked(check_midair, await read_json(request, "mid-air planes"), "mid-air planes")
    studio = request.app.state.studio
    old = studio.workspace
    try:
        workspace = await studio.run(Workspace, old.source, old.name, heights, stacks)
    except TorchlightError as error:
        raise bad(f"mid-air planes: {error}")
    request.app.state.studio = await studio.run(studio.carried, workspace)
    return workspace.summary

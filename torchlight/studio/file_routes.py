"""The studio's edit, save and export routes: the achieved light of the page's lights, the paint spec saved
and loaded, the scene with its lights as Radiance scene text and as glTF."""
from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse, PlainTextResponse, Response

from torchlight.errors import TorchlightError
from torchlight.io.json_file import json_safe
from torchlight.studio.messages import paint_message, paint_to_spec, parse_paint
from torchlight.studio.requests import MAX_MESSAGE, bad, read_body, read_json, read_lights

router = APIRouter()


@router.post("/api/achieved")
async def achieved(request: Request, bounces: int = 0, total: bool = False):
    if not 0 <= bounces <= 16:
        raise bad(f"bounces = {bounces}; expected 0 (direct light) to 16")
    if total and bounces:
        raise bad("total (the finished room's light, every bounce) and bounces: give one")
    studio = request.app.state.studio
    data = await read_json(request, "lights")
    lights = read_lights(studio, data)
    try:  # (the finished room's light reads the surfaces' reflectances: a file's may be out of range)
        answer = await studio.run(studio.workspace.evaluate, studio.target, lights, bounces, None, total)
    except TorchlightError as error:
        raise bad(error)
    studio.lights = data["lights"]  # read: the page's lights, for a page opened later
    return JSONResponse(json_safe(answer))


@router.post("/api/spec/save")
async def save_spec(request: Request):
    studio = request.app.state.studio
    body = await read_body(request, MAX_MESSAGE, "paint message")
    mesh = studio.workspace.scene.mesh
    try:
        return paint_to_spec(parse_paint(body, len(mesh.faces)), mesh.face_index, studio.workspace.name)
    except TorchlightError as error:
        raise bad(error)


@router.post("/api/spec/load")
async def load_spec(request: Request):
    from torchlight.intent.paint import PaintSpec

    studio = request.app.state.studio
    spec = await read_json(request, "paint spec")
    try:
        scene = studio.workspace.scene
        spec = await studio.run(lambda: PaintSpec(scene, spec, where="paint spec"))
        intent, region = await studio.run(lambda: (spec.intent_at_faces(), spec.rules_at_faces()))
    except TorchlightError as error:
        raise bad(error)
    return Response(paint_message(intent.level.numpy(), intent.lower.numpy(), intent.upper.numpy(), region.numpy(),
                                  spec.region_names), media_type="application/octet-stream")


@router.post("/api/export/radiance")
async def export_radiance(request: Request, albedo: float = 0.5):
    from torchlight.io.radiance import scene_to_rad

    studio = request.app.state.studio
    lights = read_lights(studio, await read_json(request, "lights"))
    if not 0 <= albedo < 1:
        raise bad(f"albedo = {albedo}; expected 0 <= albedo < 1")
    mesh = studio.workspace.scene.mesh
    if lights.luminaire is not None:
        raise bad("the Radiance export of luminaires writes their distribution beside the scene: save lights.json "
                  "and run torchlight export DIR --radiance FILE.rad")
    try:
        text = scene_to_rad(mesh.vertices, mesh.faces, lights, albedo=albedo)
    except TorchlightError as error:
        raise bad(error)
    return PlainTextResponse(text, headers={"Content-Disposition": 'attachment; filename="scene.rad"'})


@router.post("/api/export/gltf")
async def export_gltf(request: Request):
    from torchlight.forward.radiosity import simulate
    from torchlight.io.gltf import glb_bytes

    studio = request.app.state.studio
    lights = read_lights(studio, await read_json(request, "lights"))
    workspace = studio.workspace
    mesh = workspace.scene.mesh

    def build() -> bytes:
        lux = simulate(workspace.scene, lights, bounces=0, progress=False).at_vertices().numpy()
        return glb_bytes(mesh.vertices, mesh.input_faces, lux, lights, name=workspace.name, parts=mesh.input_parts())

    return Response(await studio.run(build), media_type="model/gltf-binary",
                    headers={"Content-Disposition": 'attachment; filename="scene.glb"'})

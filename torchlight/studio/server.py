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
    POST   /api/achieved         ``{"lights": [...]}`` (lights.json), query ``bounces`` (direct light and that
                                 many bounces at 0.7) or ``total`` (the finished room's light: every bounce at
                                 the surfaces' reflectances): lux per face and per corner, the report (the
                                 lights are kept as the page's)
    POST   /api/design           ``{"spec": {...} | "builtin:NAME", "maintenance": MF}``: the design for a spec
                                 of requirements: lights, compliance, watts, W/m², achieved light per face
    GET    /api/design/plan.png  the last design's plan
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

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles

from torchlight.studio import design_routes, file_routes, locate_routes, scene_routes
from torchlight.studio.jobs import worker
from torchlight.studio.messages import paint_message
from torchlight.studio.scene_routes import STATIC
from torchlight.studio.state import Studio
from torchlight.studio.workspace import Workspace

__all__ = ["create_app", "paint_message"]  # paint_message: what the API's callers send

MAX_UPLOAD = 64 << 20  # bytes: a mesh upload larger than this is refused (413)


def create_app(source=None, name: str | None = None, *, max_upload: int = MAX_UPLOAD, luminaire=None) -> FastAPI:
    """The studio app on ``source`` (a mesh path, a read ``MeshData`` or a ``trimesh.Trimesh``; default: the
    built-in office).
    ``luminaire`` (a :class:`torchlight.forward.luminaire.Luminaire`): every light located, shown and
    exported is that luminaire, not a Lambertian square. The routes (by concern: :mod:`scene_routes`,
    :mod:`locate_routes`, :mod:`design_routes`, :mod:`file_routes`) read the state from ``app.state.studio``."""
    if source is None:
        from torchlight.examples import scenes

        source, name = scenes.get("office").data, "builtin:office"
    app = FastAPI(title="torchlight studio")
    executor = worker()
    name = name or getattr(source, "source", None) or str(source)  # (a MeshData names its own file)
    app.state.studio = Studio(executor.submit(Workspace, source, name).result(), executor,
                              luminaire=luminaire)
    app.state.max_upload = max_upload
    # Imported now, not by the first request: a locate pays for no import.
    import torchlight.intent.paint  # noqa: F401
    import torchlight.inverse.locate  # noqa: F401
    import torchlight.inverse.standard_power  # noqa: F401

    for routes in (scene_routes, locate_routes, design_routes, file_routes):
        app.include_router(routes.router)
    app.mount("/static", StaticFiles(directory=str(STATIC)), name="static")
    return app

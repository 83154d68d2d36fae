"""The studio's design routes: a design for a spec of requirements (:mod:`torchlight.studio.design`) and
the plan of the last one."""
from __future__ import annotations

import math

from fastapi import APIRouter, Request
from fastapi.responses import Response

from torchlight.errors import TorchlightError
from torchlight.studio.requests import bad, read_json

router = APIRouter()


@router.post("/api/design")
async def post_design(request: Request):
    """Body ``{"spec": {...} | "builtin:NAME", "maintenance": MF}``: the design's answer (the lights, the
    compliance table, watts, each face's light); its plan at ``/api/design/plan.png``."""
    from torchlight.studio.design import design

    studio = request.app.state.studio
    data = await read_json(request, "design")
    if not isinstance(data, dict) or "spec" not in data or set(data) - {"spec", "maintenance"}:
        raise bad('design: expected {"spec": {...} or "builtin:NAME", "maintenance": 0.8}')
    factor = data.get("maintenance", 1.0)
    if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not math.isfinite(factor):
        raise bad("design: maintenance: expected a maintenance factor in (0, 1] (e.g. 0.8)")
    workspace = studio.workspace
    try:
        answer, plan = await studio.run(design, workspace, data["spec"], factor, studio.luminaire)
    except TorchlightError as error:
        raise bad(error)
    studio.plan, studio.lights = plan, answer["lights"]
    return answer


@router.get("/api/design/plan.png")
def get_plan(request: Request):
    plan = request.app.state.studio.plan
    if plan is None:
        return Response(status_code=404)
    return Response(plan, media_type="image/png", headers={"Cache-Control": "no-store"})

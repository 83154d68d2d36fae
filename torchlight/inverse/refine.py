"""Joint refinement of lights through the forward model, and the pruning of lights that do not earn
their place.

The refinement is least squares on the intent (levels squared, bounds as squared hinges, area-weighted)
through the differentiable forward model: every light moves within its plane (a stacked pendant in
height too) and scales its power; visibility is held per round and recomputed while lights still move.
Lights the others make redundant are dropped, lights drawn together merged, lights that left their
mount put back on it.
"""
from __future__ import annotations

import math
from dataclasses import replace

import torch

from torchlight.forward.direct import light_sample_points, paired_irradiance, transfer, visibility
from torchlight.forward.lights import Lights
from torchlight.intent.intent import Intent
from torchlight.inverse.mounts import Region, footprint_margin
from torchlight.inverse.powers import power_cost
from torchlight.progress import checkpoint

CONVERGING = 0.25  # a refinement round that cuts the error by this share earns another (see refine)
PENUMBRA_SAMPLES = 16  # nodes per light edge where a receiver sees part of a light (as direct.irradiance)


def refine_positions(scene, points: torch.Tensor, normals: torch.Tensor, values: torch.Tensor | None, lights: Lights, *,
                     intent: Intent | None = None, area: torch.Tensor | None = None, samples_per_side: int = 3,
                     iterations: int = 10, max_shift: float = 0.5, fit_power: bool = False,
                     free_height: torch.Tensor | None = None, region=None, power_cost=0.0,
                     errors: dict | None = None, tolerance: float = 1e-4, shadow_size: float = 0.0) -> Lights:
    """Joint least squares: moves every light within its plane (at most ``max_shift`` m; along its
    normal too where ``free_height [L]`` is True, for a light in a mid-air stack), and with ``fit_power``
    scales its power, so the simulated irradiance at ``points`` ``[N, 3]`` (normals ``[N, 3]``) best
    meets the intent: ``values [N]`` painted exactly, or ``intent`` (bounds as squared hinges), each
    point weighted by ``area [N]`` (default 1), plus ``power_cost`` per watt emitted (a number, or a
    function of the start's model ``[N]``: :func:`torchlight.inverse.powers.power_cost`). Lights stay
    on ``region`` (a
    :class:`torchlight.inverse.mounts.Region`; default: their planes' covered texels): a step that
    takes one off is projected back, so the held visibility never meets a light beyond a wall's edge.
    ``errors`` (a dict) receives the objective at the ``start`` and the ``end``. It stops when a step
    improves the objective by less than ``tolerance`` of it. ``shadow_size`` (m): a luminaire's
    shadows softened as a square's of that edge would be (0: as they are).

    Levenberg–Marquardt on the forward model, visibility held at the start positions, over the
    (point, light) pairs that see each other. A light's parameters (two in-plane shifts, one along its
    normal, the log of its power's scale) change only its own contribution, so giving every pair its own
    copy of them makes one autograd backward pass return the whole Jacobian.
    """
    planes = scene.planes
    intent = intent if intent is not None else Intent.exact(values)
    n = len(intent)
    area = torch.ones(n, device=points.device) if area is None else torch.as_tensor(area, device=points.device).expand(n)
    start = lights.position.detach()
    count = len(lights)
    height = torch.zeros(count, dtype=start.dtype, device=start.device) if free_height is None \
        else free_height.to(start.device, start.dtype)
    heights = bool(height.any())
    pairs = _luminaire_pairs if lights.luminaire is not None else _lambertian_pairs
    found = pairs(scene, points, normals, lights, height, samples_per_side, shadow_size)
    if found is None:
        return lights
    pn, pl, pair_irradiance = found

    def model_of(shift):  # shift [L, 4] -> [N]
        return torch.zeros(n, dtype=points.dtype, device=points.device).index_add_(0, pn, pair_irradiance(shift[pl]))

    def error_of(model, shift) -> float:  # the area-weighted penalty, W²/m⁴·m², and the power's price
        return float((area * intent.penalty(model)).sum()) + power_cost * float((lights.power * torch.exp(shift[:, 3])).sum())

    # The parameters that move: in-plane shifts always, the height and the power when asked.
    active = [0, 1] + ([2] if heights else []) + ([3] if fit_power else [])
    dims = len(active)
    shift = torch.zeros(count, 4, dtype=start.dtype, device=start.device)
    # Bounds: shifts within max_shift, powers between 1/64 and 16 times the start.
    low = torch.tensor([-max_shift, -max_shift, -max_shift, math.log(1 / 64)], dtype=start.dtype, device=start.device)
    high = torch.tensor([max_shift, max_shift, max_shift, math.log(16)], dtype=start.dtype, device=start.device)
    region = region if region is not None else Region(scene, scene.atlas.mask, margin=0.5 * float(lights.size.max()))
    u_l, v_l = planes.u[lights.plane], planes.v[lights.plane]

    def projected(trial):  # the in-plane shifts of lights that left the region, pulled back onto it
        position = start + trial[:, :1] * u_l + trial[:, 1:2] * v_l
        moved = region.project(position, lights.plane) - start
        trial = trial.clone()
        trial[:, 0], trial[:, 1] = (moved * u_l).sum(1), (moved * v_l).sum(1)
        return trial

    damping = 1e-3
    with torch.no_grad():
        model = model_of(shift)
    if callable(power_cost):  # priced by the misfit at the start
        power_cost = power_cost(model)
    error = error_of(model, shift)
    if errors is not None:
        errors["start"] = error
    for _ in range(iterations):
        goal, omega = intent.linearised(model)
        w = (omega.double() * area.double()).sqrt()
        residual = w * (goal - model).double()  # goal - model, weighted: positive where light is missing
        per_pair = shift[pl].detach().requires_grad_(True)
        (grad,) = torch.autograd.grad(pair_irradiance(per_pair).sum(), per_pair)  # [P, 4]: d E_pair / d param
        J = torch.zeros(n, count, dims, dtype=torch.float64, device=points.device)
        J[pn, pl] = grad[:, active].double()
        J = (w[:, None, None] * J).reshape(n, dims * count)
        A, g = J.T @ J, J.T @ residual
        if fit_power and power_cost:  # the price's gradient in the log scales: power_cost · P_k (halved, as J.T r)
            g = g.reshape(count, dims)
            g[:, dims - 1] -= 0.5 * power_cost * (lights.power * torch.exp(shift[:, 3])).double()
            g = g.reshape(-1)
        A = A + damping * torch.diag(A.diagonal().clamp_min(1e-12))
        step = torch.zeros_like(shift)
        step[:, active] = torch.linalg.solve(A, g).reshape(count, dims).to(shift)
        trial = projected(torch.maximum(torch.minimum(shift + step, high), low))
        with torch.no_grad():
            trial_model = model_of(trial)
        trial_error = error_of(trial_model, trial)
        if trial_error < error:
            old, new = math.sqrt(error), math.sqrt(trial_error)
            shift, model, error, damping = trial, trial_model, trial_error, damping / 3
            if old - new < tolerance * old or float(step.abs().max()) < 1e-5:
                break  # converged: the last step changed the fit by less than the tolerance
        else:
            damping *= 4
    if errors is not None:
        errors["end"] = error
    position = start + shift[:, :1] * planes.u[lights.plane] + shift[:, 1:2] * planes.v[lights.plane] \
        + shift[:, 2:3] * height[:, None] * lights.normal
    return replace(lights, position=position, power=lights.power * torch.exp(shift[:, 3]))


def _lambertian_pairs(scene, points, normals, lights: Lights, height: torch.Tensor, samples_per_side: int,
                      shadow_size: float = 0.0):
    """The (point, light) pairs that see each other (visibility of the start positions, K nodes per
    light) and their light as a function of every pair's own parameters: ``(pn [P], pl [P], E(shift
    [P, 4]) -> [P])`` with shift (along u, along v, along the normal where ``height [L]`` frees it, log
    of the power's scale), or None when no pair sees. ``shadow_size`` is unused: a square has its own
    penumbrae."""
    planes = scene.planes
    visible = visibility(scene, points, normals, lights, samples_per_side=samples_per_side)
    pn, pl = torch.nonzero(visible.any(-1), as_tuple=True)  # the P pairs that see each other
    if len(pn) == 0:
        return None
    vis = visible[pn, pl]  # [P, K]
    start = lights.position.detach()
    u, v = planes.u[lights.plane][pl], planes.v[lights.plane][pl]  # [P, 3]
    unit = Lights(torch.zeros_like(start), lights.normal, lights.power, torch.ones_like(lights.size))
    offsets, weights = light_sample_points(unit, samples_per_side)
    receiver, receiver_n = points[pn][:, None, :], normals[pn][:, None, :]
    emitter_n, power = lights.normal[pl][:, None, :], lights.power[pl]
    normal_shift = (lights.normal * height[:, None])[pl]  # [P, 3], zero where the height is held
    nodes = (start[:, None] + lights.size[:, None, None] * offsets)[pl]  # [P, K, 3] at the start positions

    def pair_irradiance(shift):
        moved = nodes + (shift[:, :1] * u + shift[:, 1:2] * v + shift[:, 2:3] * normal_shift)[:, None, :]
        e = (transfer(moved - receiver, receiver_n, emitter_n) * weights * vis).sum(-1) * power
        return e * torch.exp(shift[:, 3]) * correction

    # A point that sees part of a light lies in a penumbra whose edge K nodes resolve to 1/K of the light
    # only: there the pair's light is scaled to what the forward model's finer penumbra rule gives at the
    # round's start (as direct.irradiance), so the fit and the simulation that judges it agree.
    correction = torch.ones(len(pn), dtype=points.dtype, device=points.device)
    partial = torch.nonzero(~vis.all(-1))[:, 0]
    if len(partial):
        with torch.no_grad():
            coarse = pair_irradiance(torch.zeros(len(pn), 4, dtype=start.dtype, device=start.device))[partial]
        fine = paired_irradiance(scene, points[pn[partial]], normals[pn[partial]], lights.subset(pl[partial]),
                                 samples_per_side=PENUMBRA_SAMPLES).to(coarse)
        correction[partial] = torch.where(coarse > 0, fine / coarse.clamp_min(1e-30), torch.ones_like(coarse))
    return pn, pl, pair_irradiance


def _luminaire_pairs(scene, points, normals, lights: Lights, height: torch.Tensor, samples_per_side: int,
                     shadow_size: float = 0.0):
    """:func:`_lambertian_pairs` for luminaires (``lights.luminaire``): the pairs whose receiver faces
    the luminaire with the segment to its centre clear at the start positions; their light in the point
    form, I₁(C, γ) cos θ / d² held to the start's aim. A pair closer than the near field's reach is
    scaled to what the forward model's integral over the opening (its own shadow rays) gives at the
    start, as a penumbra is for a square. With ``shadow_size`` > 0 the visibility is instead the share of
    ``samples_per_side²`` nodes of a square of that edge around the luminaire that the receiver sees:
    shadows with penumbrae, smooth in where the light is (no near-field scaling then)."""
    from torchlight.forward.luminaire import NEAR, luminaire_irradiance, per_lumen, photometric_frame
    from torchlight.forward.visibility import SURFACE_OFFSET, segments_visible

    planes, luminaire = scene.planes, lights.luminaire
    dtype = torch.float64  # angles through acos and atan2: their gradients want the headroom
    start = lights.position.detach().double()
    axis, aim, across = photometric_frame(lights.normal.double(), lights.aims().double())
    p, n = points.double(), normals.double()
    d = p[:, None] - start[None]  # [N, L] luminaire -> receiver
    facing = (d * n[:, None]).sum(-1) < 0  # the receiver faces the luminaire (which may shine past 90°)
    pn, pl = torch.nonzero(facing, as_tuple=True)
    if shadow_size > 0:
        s = ((torch.arange(samples_per_side, dtype=dtype) + 0.5) / samples_per_side - 0.5) * shadow_size
        a, b = (t.reshape(-1) for t in torch.meshgrid(s, s, indexing="ij"))
        nodes = start[:, None] + a[None, :, None] * aim[:, None] + b[None, :, None] * across[:, None]  # [L, K, 3]
    else:
        nodes = start[:, None]  # [L, 1, 3]: the centre
    K = nodes.shape[1]
    seen = torch.zeros(len(pn), K, dtype=torch.bool, device=points.device)
    if len(pn):
        ends = (points[pn] + SURFACE_OFFSET * normals[pn])[:, None].expand(-1, K, -1).reshape(-1, 3)
        seen = segments_visible(scene.raycaster, (nodes[pl] + SURFACE_OFFSET * axis[pl, None]).reshape(-1, 3).to(points.dtype),
                                ends).reshape(-1, K)
    clear = seen.any(-1)
    pn, pl, share = pn[clear], pl[clear], seen[clear].to(dtype).mean(-1)
    if len(pn) == 0:
        return None
    u, v = planes.u[lights.plane][pl].to(dtype), planes.v[lights.plane][pl].to(dtype)
    normal_shift = (axis * height.to(dtype)[:, None])[pl]
    power = lights.power[pl].to(dtype)
    correction = share  # [P] the share of the light's nodes each receiver sees (1 without softening)

    def pair_irradiance(shift):
        shift = shift.to(dtype)
        moved = start[pl] + shift[:, :1] * u + shift[:, 1:2] * v + shift[:, 2:3] * normal_shift
        e = per_lumen(p[pn] - moved, n[pn], axis[pl], aim[pl], across[pl], luminaire) * power
        return (e * torch.exp(shift[:, 3]) * correction).to(points.dtype)

    near = torch.nonzero(d[pn, pl].norm(dim=-1) < NEAR * luminaire.opening.size)[:, 0]
    if len(near) and shadow_size <= 0:
        with torch.no_grad():
            coarse = pair_irradiance(torch.zeros(len(pn), 4, dtype=dtype, device=points.device))[near].double()
        fine = torch.empty(len(near), dtype=dtype, device=points.device)
        for k in torch.unique(pl[near]).tolist():  # per light: its near receivers, through its opening
            rows = torch.nonzero(pl[near] == k)[:, 0]
            one = lights.subset(torch.tensor([k]))
            fine[rows] = luminaire_irradiance(points[pn[near[rows]]], normals[pn[near[rows]]], one.position, one.normal,
                                              one.aims(), one.power, luminaire, scene=scene).double()
        correction[near] = torch.where(coarse > 0, fine / coarse.clamp_min(1e-30), torch.ones_like(coarse))
    return pn, pl, pair_irradiance


def refine(scene, points, lights: Lights, params, mount=None, rounds: int = 6, drop: bool = True,
           reach: float = 0.5, tolerance: float = 1e-4) -> Lights:
    """Rounds of :func:`refine_positions` on ``points`` (:class:`VotePoints`, their intent and areas;
    visibility is held per round, so recomputed while lights still move), dropping lights whose power
    fits below ``drop_power`` of the standard power (unless ``drop`` is False: a completion's lights are
    judged by what they buy), merging lights drawn together, and keeping lights on ``mount``. A light
    moves at most ``reach`` m per round (halved after a round that made the fit worse); ``tolerance``: of
    :func:`refine_positions`."""
    region = Region(scene, scene.atlas.mask if mount is None else mount.texels,
                    margin=footprint_margin(params.light_size, params.luminaire))

    def round_of(lights, iterations=10, max_shift=0.5, shadow_size=0.0):
        stacked = torch.tensor([scene.stack_of(int(p)) is not None for p in lights.plane], dtype=torch.bool)
        errors = {}
        lights = refine_positions(scene, points.position, points.normal, None, lights, intent=points.intent,
                                  area=points.area, samples_per_side=params.samples_per_side, iterations=iterations,
                                  max_shift=max_shift, fit_power=params.fit_power, free_height=stacked, region=region,
                                  power_cost=lambda model: power_cost(points.intent, points.area, params.power_cost,
                                                                      model), errors=errors, tolerance=tolerance,
                                  shadow_size=shadow_size)
        return lights, errors

    # A round's end is judged with visibility held from its start; the next round's start, with the
    # visibility of where the lights went, is the truth. A round that made it worse (shadows the held
    # visibility did not see: a room full of furniture) is undone and tried again with half the reach.
    # Rounds go on past ``rounds`` (up to twice as many) while each still cuts the fit's error by a quarter:
    # lights a round's held visibility and penumbrae move only part of the way (a pendant stack's height).
    def settle(lights, reach, shadow_size=0.0):
        best, done, limit = None, 0, rounds
        while done < limit:
            checkpoint()
            done += 1
            before = lights
            lights, errors = round_of(lights, max_shift=reach, shadow_size=shadow_size)
            if "start" in errors and best is not None and errors["start"] > best[0]:
                lights, reach = best[1], reach / 2
                if reach < 0.05:
                    break
                continue
            if "start" in errors and best is not None and errors["start"] < (1 - CONVERGING) * best[0] and done == limit:
                limit = min(limit + 1, 2 * rounds)
            if "start" in errors:
                best = (errors["start"], before)
            lights = nearest_slices(scene, lights)
            keep = lights.power >= (params.drop_power * params.power if drop else 0.0)
            if not bool(keep.all()):  # a light the others made redundant
                lights = lights.subset(keep)
                continue
            merged = merge_close_lights(lights, params.merge_radius, scene)
            if len(merged) < len(lights):  # two lights drawn together are one brighter light
                lights = merged
                continue
            if len(lights) == 0:
                break
            moved = float((lights.position - before.position).norm(dim=1).max())
            rescaled = float((lights.power / before.power - 1).abs().max())
            # Penumbrae are modelled at the round's start positions: stop once a round hardly moves anything,
            # or hardly improves the fit (a painted intent no setup meets: millimetres buy nothing there).
            settled = errors.get("start", 0.0) - errors.get("end", 0.0) < 5e-3 * errors.get("start", 0.0)
            if (moved < 0.002 and rescaled < 0.005) or settled:
                break
        if best is not None and len(lights) and objective(lights, shadow_size) > best[0]:
            return best[1]  # where the last round ended, as it is, is worse than where it started
        return lights

    def objective(lights, shadow_size):
        """The objective a round starts from, at ``lights`` (through the forward model, whose light at the
        points is kept for the significance and the errors that follow)."""
        if lights.luminaire is not None or shadow_size > 0:
            return round_of(lights, iterations=0, shadow_size=shadow_size)[1].get("start", 0.0)
        model = points.light_of(scene, lights, params.samples_per_side).sum(1)
        price = power_cost(points.intent, points.area, params.power_cost, model)
        return float((points.area * points.intent.penalty(model)).sum()) + price * float(lights.power.sum())

    if lights.luminaire is not None and params.light_size > 0:
        # A luminaire's point source casts hard shadows: a light a little off its place leaves points lit
        # that the target has in shadow, and a fit on them is pulled away from the truth. Settled first
        # with the shadows softened (visibility the share of a light_size square's nodes), then as they are.
        lights = settle(lights, reach, shadow_size=params.light_size)
    return settle(lights, reach)


def nearest_slices(scene, lights: Lights) -> Lights:
    """Lights in a mid-air stack, moved in height by the refinement, kept within the stack's heights (its
    bottom and top slices: the range the user gave) and naming the slice nearest to them."""
    plane, position = lights.plane.clone(), lights.position.clone()
    for k in range(len(lights)):
        stack = scene.stack_of(int(plane[k]))
        if stack is not None:
            up = torch.as_tensor(scene.up, dtype=position.dtype, device=position.device)
            heights = scene.planes.origin[stack].to(position) @ up  # [Z] bottom to top
            height = float(position[k] @ up)
            clamped = min(max(height, float(heights.min())), float(heights.max()))
            position[k] = position[k] + (clamped - height) * up
            plane[k] = stack[int(torch.argmin((heights - clamped).abs()))]
    return replace(lights, plane=plane, position=position)


def significance(scene, points, lights: Lights, samples_per_side: int = 3) -> tuple[torch.Tensor, torch.Tensor]:
    """How much each light matters, around it (the points it gives over 20 % of its maximum): ``[L]``
    the intent's error there without it over the error with all lights, and ``[L]`` its share of the
    target there (RMS over RMS). A light that explains light no other does leaves a hole (a large
    ratio); one that only soaks up noise in the target (interpolation, a simulator's own noise) changes
    little (a ratio near 1) and gives a small share."""
    each = points.light_of(scene, lights, samples_per_side)  # [S, L]
    model = each.sum(1)
    intent, area = points.intent, points.area
    with_all = area * intent.penalty(model)
    reference = area * intent.weight * intent.reference.pow(2)
    ratio, share = torch.empty(len(lights)), torch.empty(len(lights))
    for k in range(len(lights)):
        near = each[:, k] > 0.2 * each[:, k].max()
        without = area[near] * intent.subset(near).penalty(model[near] - each[near, k])
        ratio[k] = (without.sum() / with_all[near].sum().clamp_min(1e-30)).sqrt()
        share[k] = ((area[near] * intent.weight[near] * each[near, k].pow(2)).sum()
                    / reference[near].sum().clamp_min(1e-30)).sqrt()
    return ratio, share


def merge_close_lights(lights: Lights, radius: float, scene=None) -> Lights:
    """Lights on the same plane (or the same mid-air stack of ``scene``) closer than ``radius`` m become
    one: powers summed, placed at their power-weighted mean."""
    position, power, keep = lights.position.clone(), lights.power.clone(), torch.ones(len(lights), dtype=torch.bool)
    # A stack is one group, named by its lowest plane.
    group = [min((scene.stack_of(int(p)) if scene is not None else None) or [int(p)]) for p in lights.plane]
    for a in range(len(lights)):
        for b in range(a + 1, len(lights)):
            if keep[a] and keep[b] and group[a] == group[b] and float((position[a] - position[b]).norm()) < radius:
                position[a] = (power[a] * position[a] + power[b] * position[b]) / (power[a] + power[b])
                power[a] = power[a] + power[b]
                keep[b] = False
    return replace(lights, position=position, power=power).subset(keep.to(position.device))

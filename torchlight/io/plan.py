"""The plan a designer hands in: the room seen from above (ceilings seen through), the achieved light
on the surfaces below in false colour with isolux lines at round values, every luminaire numbered as in
``lights.json`` and dimensioned to the walls in metres, and the compliance table where there is one."""
from __future__ import annotations

import numpy as np
import torch
from PIL import Image, ImageDraw

from torchlight._open3d import o3d
from torchlight.io.render import PNG_COMPRESSION, _font, nice_ticks, turbo
from torchlight.scene.atlas import BilinearTaps

MARGIN = 70  # px around the plan for the dimension chains
MARKER = (255, 255, 255)  # a luminaire's ring and number
WORK_ZONE = 1.2  # m above the floor: the surfaces the plan colours (the floor, desk tops); higher ones grey


def isolux_mask(values: np.ndarray, valid: np.ndarray, level: float) -> np.ndarray:
    """``[H, W]`` bool: the pixels where ``values`` crosses ``level`` to a valid right or lower neighbour."""
    above = values >= level
    line = np.zeros_like(valid)
    right = valid[:, :-1] & valid[:, 1:] & (above[:, :-1] != above[:, 1:])
    down = valid[:-1] & valid[1:] & (above[:-1] != above[1:])
    line[:, :-1] |= right
    line[:-1] |= down
    return line


def _hits_from_above(scene, eye: np.ndarray, down: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first face facing up under each of the points ``eye [R, 3]`` straight ``down [3]``: its index
    ``[R]`` (-1 for none) and the hit ``[R, 3]``. Ceilings and other faces facing down are seen through
    (a plan opens the room from above), so one cast on the faces facing up finds it."""
    normals = scene.mesh.face_normals
    facing_up = np.nonzero(normals @ -down > 0)[0]
    prim, point = np.full(len(eye), -1, dtype=np.int64), np.zeros((len(eye), 3))
    if len(facing_up) == 0:
        return prim, point
    caster = o3d.t.geometry.RaycastingScene()
    caster.add_triangles(o3d.core.Tensor(scene.mesh.vertices.astype(np.float32)),
                         o3d.core.Tensor(scene.mesh.faces[facing_up].astype(np.uint32)))
    rays = np.empty((len(eye), 6), dtype=np.float32)
    rays[:, :3], rays[:, 3:] = eye, down
    hit = caster.cast_rays(o3d.core.Tensor(rays))
    t = hit["t_hit"].numpy()
    found = np.isfinite(t)
    prim[found] = facing_up[hit["primitive_ids"].numpy()[found].astype(np.int64)]
    point[found] = eye[found] + t[found, None].astype(np.float64) * down
    return prim, point


def render_plan(scene, achieved: torch.Tensor, lights, path: str, *, compliance: list | None = None, unit: str = "lx",
                pixels_per_metre: float | None = None) -> None:
    """Writes the plan (``plan.png``) of ``lights`` over ``achieved`` (``[H, W]`` atlas of irradiance) on
    ``scene``; ``compliance``: the report's table, listed beside it."""
    up = np.asarray(scene.up, dtype=np.float64)
    axis = int(np.argmax(np.abs(up)))
    a, b = [k for k in range(3) if k != axis]
    lo, hi = (np.asarray(x, dtype=np.float64) for x in scene.bounds)
    size = hi - lo
    scale = pixels_per_metre or min(900 / max(size[a], 1e-6), 700 / max(size[b], 1e-6))
    width, height = max(1, round(size[a] * scale)), max(1, round(size[b] * scale))
    # Straight down from above the scene, through the ceilings (back faces are seen through).
    xs = lo[a] + (np.arange(width) + 0.5) / scale
    ys = hi[b] - (np.arange(height) + 0.5) / scale  # row 0 at the far wall: north up
    gx, gy = np.meshgrid(xs, ys)
    eye = np.zeros((height * width, 3))
    eye[:, a], eye[:, b], eye[:, axis] = gx.reshape(-1), gy.reshape(-1), hi[axis] + 1.0
    prim, point = _hits_from_above(scene, eye, -up)
    hit = prim >= 0
    values = np.full(len(prim), np.nan)
    if hit.any():
        taps = BilinearTaps.of(scene, scene.face_plane.numpy()[prim[hit]], point[hit])
        values[hit] = taps.lookup(achieved.detach().cpu().float())
    # The floor and what stands on it up to the work plane's zone (desk tops): higher tops (a partition's,
    # a shelf's) next to a wall light would set the scale, and are not where people work.
    low_enough = (point @ up - scene.floor_height) <= WORK_ZONE
    values[~low_enough] = np.nan
    values = values.reshape(height, width)
    valid = np.isfinite(values)
    ticks = nice_ticks(float(np.quantile(values[valid], 0.995)) if valid.any() else 0.0)
    top = ticks[-1] * 1.25 if ticks else 1.0
    picture = np.full((height, width, 3), 60.0)
    picture[valid] = turbo(np.minimum(values[valid] / top, 1.0)) * 255
    for level in ticks:
        picture[isolux_mask(values, valid, level)] = 20.0
    side = 330 if compliance else 0
    canvas = Image.new("RGB", (width + 2 * MARGIN + 90 + side, height + 2 * MARGIN), (31, 31, 31))
    canvas.paste(Image.fromarray(picture.astype(np.uint8)), (MARGIN, MARGIN))
    draw = ImageDraw.Draw(canvas)
    font, small = _font(14), _font(12)
    to_pixel = lambda p: (MARGIN + (p[a] - lo[a]) * scale, MARGIN + (hi[b] - p[b]) * scale)  # noqa: E731
    for level in ticks:  # each isolux line labelled once, where it is longest in a column
        mask = isolux_mask(values, valid, level)
        cols = np.nonzero(mask.any(0))[0]
        if len(cols):
            c = int(cols[len(cols) // 2])
            r = int(np.nonzero(mask[:, c])[0][0])
            draw.text((MARGIN + c + 3, MARGIN + r - 7), f"{level:g}", fill=(10, 10, 10), font=small)
    position = lights.position.detach().cpu().double().numpy() if len(lights) else np.zeros((0, 3))
    for k, p in enumerate(position):
        x, y = to_pixel(p)
        draw.ellipse([x - 7, y - 7, x + 7, y + 7], outline=MARKER, width=2)
        draw.text((x + 9, y - 16), str(k), fill=MARKER, font=font)
    _dimensions(draw, _distinct(position[:, a]), lo[a], hi[a], scale, MARGIN, True, small)
    _dimensions(draw, _distinct(position[:, b]), lo[b], hi[b], scale, MARGIN, False, small)
    _colour_ticks(canvas, ticks, top, MARGIN + width + 24, MARGIN, height, unit)
    draw.text((MARGIN, MARGIN + height + 28), f"plan: {len(lights)} luminaires, numbered as in lights.json; "
              + (f"isolux lines every {ticks[0]:g} {unit}; " if ticks else "") + "dimensions in m",
              fill=(240, 240, 240), font=font)
    if compliance:
        x0, y = MARGIN + width + 110, MARGIN
        draw.text((x0, y), "compliance", fill=(240, 240, 240), font=font)
        for row in compliance[:24]:
            y += 20
            achieved_text = "-" if row["achieved"] is None else f"{row['achieved']:.3g}"
            colour = (120, 220, 130) if row["pass"] else (240, 110, 100)
            text = row["text"].replace("Ē", "E")  # (the picture's font has no macron)
            draw.text((x0, y), f"{row['region'][:14]:<14} {text:<16} {achieved_text:>6} "
                      f"{'pass' if row['pass'] else 'FAIL'}", fill=colour, font=small)
    canvas.save(path, format="PNG", compress_level=PNG_COMPRESSION)  # (path: a file name or a binary file)


def _distinct(values: np.ndarray, tolerance: float = 0.005) -> list[float]:
    """The ``values`` (m) with those within ``tolerance`` of a smaller one left out, ascending."""
    out = []
    for v in sorted(float(x) for x in values):
        if not out or v - out[-1] > tolerance:
            out.append(v)
    return out


def _dimensions(draw, places: list[float], low: float, high: float, scale: float, margin: int,
                horizontal: bool, font) -> None:
    """A dimension chain from wall to wall through the luminaires' ``places`` along one axis (m), above
    the plan (``horizontal``) or left of it, each span labelled in metres."""
    stops = [low] + [p for p in places if low < p < high] + [high]
    at = lambda v: margin + (v - low) * scale  # noqa: E731
    line = margin - 30
    for v in stops:
        if horizontal:
            draw.line([at(v), line - 6, at(v), line + 6], fill=(220, 220, 220))
        else:
            y = margin + (high - v) * scale
            draw.line([line - 6, y, line + 6, y], fill=(220, 220, 220))
    for v0, v1 in zip(stops, stops[1:]):
        if horizontal:
            draw.line([at(v0), line, at(v1), line], fill=(220, 220, 220))
            draw.text((0.5 * (at(v0) + at(v1)) - 14, line - 20), f"{v1 - v0:.2f}", fill=(220, 220, 220), font=font)
        else:
            y0, y1 = margin + (high - v0) * scale, margin + (high - v1) * scale
            draw.line([line, y0, line, y1], fill=(220, 220, 220))
            draw.text((4, 0.5 * (y0 + y1) - 6), f"{v1 - v0:.2f}", fill=(220, 220, 220), font=font)


def _colour_ticks(canvas, ticks: list[float], top: float, x0: int, y0: int, height: int, unit: str) -> None:
    """A colour bar for 0 .. ``top`` with the round ``ticks``."""
    draw = ImageDraw.Draw(canvas)
    bar = (turbo(np.linspace(1, 0, height))[:, None, :].repeat(18, 1) * 255).astype(np.uint8)
    canvas.paste(Image.fromarray(bar), (x0, y0))
    font = _font(12)
    for value in [0.0] + ticks:
        y = y0 + height - round(height * value / top)
        draw.line([x0 + 18, y, x0 + 24, y], fill=(230, 230, 230))
        draw.text((x0 + 27, y - 7), f"{value:g}", fill=(230, 230, 230), font=font)
    draw.text((x0 - 4, y0 - 20), unit, fill=(230, 230, 230), font=font)

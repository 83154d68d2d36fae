"""Pictures: false-colour renders of a lit scene, with a colour bar (numpy + open3d raycasting + Pillow)."""
from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass, field

import numpy as np
import torch
from PIL import Image, ImageDraw, ImageFont

from torchlight._open3d import o3d
from torchlight.scene.atlas import BilinearTaps
from torchlight.units import unit_names

# zlib level of the pictures: Pillow's default (6) takes twice as long to write a report for files about
# 15 % smaller; the pixels are the same.
PNG_COMPRESSION = 3


def turbo(x: np.ndarray) -> np.ndarray:
    """Turbo colour map (polynomial fit by its authors): ``[...]`` in [0, 1] -> ``[..., 3]`` in [0, 1]."""
    x = np.clip(x, 0.0, 1.0)[..., None]
    c = np.array([[0.13572138, 0.09140261, 0.10667330], [4.61539260, 2.19418839, 12.64194608],
                  [-42.66032258, 4.84296658, -60.58204836], [132.13108234, -14.18503333, 110.36276771],
                  [-152.94239396, 4.27729857, -89.90310912], [59.28637943, 2.82956604, 27.34824973]])
    value = c[5] * x
    for k in range(4, 0, -1):  # Horner's rule: no powers of the whole array
        value = (value + c[k]) * x
    return np.clip(value + c[0], 0.0, 1.0)


def default_camera(bounds: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eye and look-at point of a bird's-eye view from one corner, framing the whole scene."""
    lo, hi = bounds
    centre = 0.5 * (lo + hi)
    size = hi - lo
    axis = int(np.argmax(up))
    horizontal = np.ones(3)
    horizontal[axis] = 0.0
    direction = -np.array([0.45, 1.0, 0.0]) * horizontal if axis == 2 else -np.array([0.45, 0.0, 1.0]) * horizontal
    direction = direction / np.linalg.norm(direction) + 1.5 * up
    direction /= np.linalg.norm(direction)
    distance = 1.25 * np.linalg.norm(size) / (2 * np.tan(np.radians(25)))
    return centre + distance * direction, centre


def _camera_rays(eye, target, up, width, height, fov_deg):
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    f = 0.5 * height / np.tan(np.radians(fov_deg) / 2)
    xs, ys = np.meshgrid(np.arange(width) + 0.5 - width / 2, np.arange(height) + 0.5 - height / 2)
    d = forward * f + xs[..., None] * right - ys[..., None] * true_up
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    project = lambda p: (  # noqa: E731  world point -> pixel (x, y), depth
        f * ((p - eye) @ right) / ((p - eye) @ forward) + width / 2,
        -f * ((p - eye) @ true_up) / ((p - eye) @ forward) + height / 2, (p - eye) @ forward)
    return d.reshape(-1, 3), project


def _front_hits(raycaster, eye, dirs, max_layers: int = 8):
    """First hit of each ray from ``eye`` (``[3]``, or ``[R, 3]`` one per ray) along ``dirs [R, 3]`` on a
    face that faces it (back faces are seen through, which opens rooms like a doll's house). Returns
    primitive ids ``[R]`` (-1 for none) and hit points ``[R, 3]``."""
    count = len(dirs)
    # One float32 [R, 6] block of rays, cast as it is and then only where a back face was hit (a plan's
    # rays all go through the ceiling first): the picture's 600,000 rays are cheap to cast, not to copy.
    rays = np.empty((count, 6), dtype=np.float32)
    rays[:, :3], rays[:, 3:] = eye, dirs
    prim = np.full(count, -1, dtype=np.int64)
    point = np.zeros((count, 3))
    todo = None  # all rays
    for _ in range(max_layers):
        block = rays if todo is None else rays[todo]
        if len(block) == 0:
            break
        hit = raycaster.cast_rays(o3d.core.Tensor(block))
        t = hit["t_hit"].numpy()
        found = np.isfinite(t)
        facing = np.einsum("ij,ij->i", hit["primitive_normals"].numpy(), block[:, 3:])
        front = found & (facing < 0)
        index = np.arange(count) if todo is None else todo
        done = index[front]
        prim[done] = hit["primitive_ids"].numpy()[front]
        point[done] = block[front, :3] + t[front, None] * block[front, 3:]
        back = found & ~front
        todo = index[back]
        rays[todo, :3] += (t[back, None] + 1e-4) * block[back, 3:]
    return prim, point


def _font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has one fixed-size bitmap font
        return ImageFont.load_default()


def nice_ticks(top: float, count: int = 5) -> list[float]:
    """Round values for a scale up to ``top``, about ``count`` of them (up to a quarter more): steps of
    1, 2, 2.5 or 5 times a power of ten, from one step up to ``top`` (512 lx: 100, 200, 300, 400, 500)."""
    if not (math.isfinite(top) and top > 0):
        return []
    raw = top / count / 1.25
    power = 10 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 2.5, 5, 10) if m * power >= raw * (1 - 1e-9))
    return [round(k * step, 10) for k in range(1, int(top / step + 1e-9) + 1)]


def colour_bar(image: Image.Image, vmax: float, label: str, x0: int, y0: int, height: int, *, colours=turbo,
               symmetric: bool = False) -> None:
    """Draws a vertical colour bar for ``0 .. vmax`` (``-vmax .. vmax`` if ``symmetric``) with ticks at
    round values (:func:`nice_ticks`) and ``label`` on ``image``."""
    draw = ImageDraw.Draw(image)
    low = -1.0 if symmetric else 0.0
    bar = (colours(np.linspace(1, low, height))[:, None, :].repeat(18, 1) * 255).astype(np.uint8)
    image.paste(Image.fromarray(bar), (x0, y0))
    draw.rectangle([x0 - 1, y0 - 1, x0 + 18, y0 + height], outline=(230, 230, 230))
    font = _font(14)
    ticks = nice_ticks(vmax)
    values = ([-t for t in reversed(ticks)] if symmetric else []) + [0.0] + ticks
    for value in values:
        y = y0 + height - round(height * (value / vmax - low) / (1 - low)) if vmax > 0 else y0 + height
        draw.line([x0 + 18, y, x0 + 24, y], fill=(230, 230, 230))
        draw.text((x0 + 28, y - 8), f"{value:g}", fill=(230, 230, 230), font=font)
    draw.text((x0 - 10, y0 - 28), label, fill=(230, 230, 230), font=font)


@dataclass
class View:
    """What a camera sees of a scene, for pictures that colour it differently: per pixel the ray
    direction ``dirs [R, 3]``, the front face hit ``prim [R]`` (-1: none) and where ``point [R, 3]``;
    ``project`` maps world points to pixels (x, y, depth)."""

    width: int
    height: int
    dirs: np.ndarray
    project: object
    prim: np.ndarray
    point: np.ndarray
    _taps: BilinearTaps | None = field(default=None, repr=False)

    def taps(self, scene) -> BilinearTaps:
        """The atlas texels the hit points read, for every picture of this view (found once)."""
        if self._taps is None:
            hit = self.prim >= 0
            self._taps = BilinearTaps.of(scene, scene.face_plane.numpy()[self.prim[hit]], self.point[hit])
        return self._taps


def camera_view(scene, camera: tuple[np.ndarray, np.ndarray] | None = None, width: int = 960, height: int = 640,
                fov_deg: float = 50.0) -> View:
    """The scene through ``camera`` (``(eye, target)``, None: :func:`default_camera`), a picture of
    ``width`` x ``height`` pixels and ``fov_deg`` vertical field of view: traced once for every
    :func:`render_scene` given it."""
    eye, target = camera if camera is not None else default_camera(scene.bounds, scene.up)
    dirs, project = _camera_rays(np.asarray(eye, float), np.asarray(target, float), scene.up, width, height, fov_deg)
    prim, point = _front_hits(scene.raycaster, np.asarray(eye, float), dirs)
    return View(width, height, dirs, project, prim, point)


def render_scene(scene, texel_values: torch.Tensor | None, path: str | None, *, lights=None, title: str = "",
                 label: str = "E (lx)", vmax: float | None = None, width: int = 960, height: int = 640,
                 camera: tuple[np.ndarray, np.ndarray] | None = None, fov_deg: float = 50.0,
                 markers: list | None = None, colours=turbo, symmetric: bool = False,
                 view: View | None = None) -> Image.Image:
    """Renders the scene coloured by an atlas-shaped map (e.g. irradiance) to a PNG with a colour bar.

    Args:
        texel_values: ``[H, W]`` values on the atlas (as from :func:`torchlight.forward.direct.texel_irradiance`),
            or None for plain grey geometry (no colour bar).
        path: where to write the PNG (None: only return the picture).
        lights: optional :class:`torchlight.Lights`, drawn as white dots.
        vmax: top of the colour scale (default: 99.5th percentile of the visible values).
        camera: ``(eye, target)``; default :func:`default_camera`.
        markers: more ``(Lights, (r, g, b))`` to draw as dots of that colour.
        colours: the colour map, ``[...]`` in [0, 1] (or [-1, 1] with ``symmetric``) -> ``[..., 3]``.
        symmetric: values run from ``-vmax`` to ``vmax`` (a difference).
        view: a :func:`camera_view` already traced (pictures of one view trace it once); it stands for
            ``camera``, ``width``, ``height`` and ``fov_deg``.

    NaN texels (unpainted) are drawn grey.

    Returns:
        the picture.
    """
    view = view if view is not None else camera_view(scene, camera, width, height, fov_deg)
    dirs, project, prim, width, height = view.dirs, view.project, view.prim, view.width, view.height
    hit = prim >= 0
    normals = scene.mesh.face_normals[prim[hit]]
    shade = 0.7 + 0.3 * np.abs((normals * dirs[hit]).sum(1))
    rgb = np.full((len(dirs), 3), 0.12)
    if texel_values is not None:
        values = np.zeros(len(dirs))
        taps = view.taps(scene)
        weight = taps.lookup((~torch.isnan(texel_values)).float())  # how much of the lookup is painted
        values[hit] = taps.lookup(texel_values.nan_to_num(0.0)) / np.maximum(weight, 1e-9)
        shown = np.zeros(len(dirs), dtype=bool)
        shown[hit] = weight > 0.5
        if vmax is None:
            vmax = float(np.percentile(np.abs(values[shown]), 99.5)) if shown.any() else 1.0
        vmax = vmax if vmax > 0 else 1.0
        rgb[hit] = 0.45 * shade[:, None]
        rgb[shown] = colours(values[shown] / vmax) * shade[shown[hit]][:, None]
    else:
        rgb[hit] = 0.75 * shade[:, None]
    canvas = Image.new("RGB", (width + (130 if texel_values is not None else 0), height), (31, 31, 31))
    canvas.paste(Image.fromarray((rgb.reshape(height, width, 3) * 255).astype(np.uint8)), (0, 0))
    draw = ImageDraw.Draw(canvas)
    for group, colour in ([(lights, (255, 255, 255))] if lights is not None else []) + list(markers or []):
        if group is None or not len(group):
            continue
        px, py, depth = project(group.position.detach().cpu().double().numpy())
        for x, y, z in zip(px, py, depth):
            if z > 0:
                draw.ellipse([x - 6, y - 6, x + 6, y + 6], fill=colour, outline=(0, 0, 0), width=2)
    if title:
        draw.text((12, 10), title, fill=(240, 240, 240), font=_font(16))
    if texel_values is not None:
        colour_bar(canvas, vmax, label, width + 30, 60, height - 120, colours=colours, symmetric=symmetric)
    if path is not None:
        canvas.save(path, compress_level=PNG_COMPRESSION)
    return canvas


def render_votes(scene, votes: torch.Tensor, path: str, *, lights=None, title: str = "votes", zoom: int = 2,
                 colours: list | None = None, legend: list | None = None) -> None:
    """The vote atlas as a heat map (like the paper's Fig. 4), every plane outlined and labelled with its
    index, found lights circled.

    Args:
        votes: ``[H, W]`` vote atlas; lights: optional lights with ``plane`` set.
        colours: optional RGB circle colour per light (None in the list: not drawn); default white.
        legend: optional ``(text, RGB)`` lines drawn under the title.
    """
    atlas = scene.atlas
    v = votes.detach().float().cpu().numpy()
    covered = atlas.mask.cpu().numpy()
    vmax = float(np.percentile(v[covered & (v > 0)], 99.9)) if (covered & (v > 0)).any() else 1.0
    rgb = turbo(v / max(vmax, 1e-12))
    rgb[~covered] = 0.08
    rgb[atlas.texel_plane.cpu().numpy() < 0] = 0.0
    h, w = v.shape
    image = Image.fromarray((rgb * 255).astype(np.uint8)).resize((w * zoom, h * zoom), Image.NEAREST)
    legend = [(line, colour) for text, colour in legend or []
              for line in textwrap.wrap(text, max(40, (w * zoom + 110) // 7))]
    canvas = Image.new("RGB", (w * zoom + 130, max(h * zoom, 360) + 40 + 16 * len(legend) + (8 if legend else 0)),
                       (31, 31, 31))
    canvas.paste(image, (0, 40))
    draw = ImageDraw.Draw(canvas)
    font = _font(11)
    for p, ((r, c), (rows, cols)) in enumerate(zip(atlas.offset.tolist(), atlas.shape.tolist())):
        box = [c * zoom - 1, 40 + r * zoom - 1, (c + cols) * zoom, 40 + (r + rows) * zoom]
        draw.rectangle(box, outline=(110, 110, 110))
        if cols * zoom >= 24 and rows * zoom >= 14:
            label = f"{p}" + (" mid-air" if bool(scene.planes.midair[p]) and cols * zoom > 70 else "")
            draw.text((box[0] + 3, box[1] + 2), label, fill=(230, 230, 230), font=font)
    if lights is not None and lights.plane is not None:
        planes = scene.planes
        for k in range(len(lights)):
            colour = (255, 255, 255) if colours is None else colours[k]
            if colour is None:
                continue
            p = int(lights.plane[k])
            tx, ty = atlas.plane_texels(planes, p, lights.position[k].detach().cpu(), torch.float64)
            x = (atlas.offset[p, 1].item() + float(tx)) * zoom
            y = 40 + (atlas.offset[p, 0].item() + float(ty)) * zoom
            draw.ellipse([x - 7, y - 7, x + 7, y + 7], outline=colour, width=2)
    draw.text((12, 12), title, fill=(240, 240, 240), font=_font(16))
    for k, (text, colour) in enumerate(legend):
        draw.text((12, max(h * zoom, 360) + 44 + 16 * k), text, fill=colour, font=_font(13))
    colour_bar(canvas, vmax, "votes", w * zoom + 30, 70, max(h * zoom, 360) - 80)
    canvas.save(path, compress_level=PNG_COMPRESSION)


VERDICT_COLOURS = {"fine": (90, 230, 90), "too small": (255, 90, 90), "too large": (90, 170, 255), "noise": None}


def render_diagnosis(scene, diagnosis, path: str, *, zoom: int = 2) -> None:
    """A :class:`torchlight.inverse.diagnose.Diagnosis` drawn: the voting pass's atlas (paper Fig. 4) with
    every cluster circled in its verdict's colour (green fine, red too small, blue too large; noise not
    drawn) and the reading written under it."""
    colours = [VERDICT_COLOURS[c.verdict] for c in diagnosis.clusters]
    counts = {v: sum(c.verdict == v for c in diagnosis.clusters) for v in VERDICT_COLOURS}
    legend = [(diagnosis.summary(), (240, 240, 240)),
              (f"clusters: {counts['fine']} fine (green), {counts['too small']} too small (red), {counts['too large']} "
               f"too large (blue), {counts['noise']} noise (not drawn)", (200, 200, 200))]
    render_votes(scene, diagnosis.votes, path, lights=diagnosis.lights, colours=colours, zoom=zoom, legend=legend,
                 title=f"votes at a standard power of {diagnosis.power:.4g} W: {diagnosis.verdict}")


def diverging(x: np.ndarray) -> np.ndarray:
    """Blue (-1) through near-white (0) to red (+1): ``[...]`` -> ``[..., 3]`` in [0, 1]."""
    x = np.clip(x, -1.0, 1.0)[..., None]
    blue, white, red = np.array([0.23, 0.35, 0.85]), np.array([0.93, 0.93, 0.93]), np.array([0.85, 0.2, 0.15])
    return np.where(x < 0, white + (blue - white) * -x, white + (red - white) * x)


def render_report(scene, report, painted: torch.Tensor, achieved: torch.Tensor, path: str, *, lights=None,
                  title: str = "") -> None:
    """``report.png`` of a :class:`torchlight.intent.report.Report`: the painted target and the achieved irradiance in one false-colour scale (unpainted
    grey), their difference (achieved − painted; blue too dark, red too bright), and per region a bar of
    what it got against what was painted.

    Args:
        painted: ``[H, W]`` atlas of the painted level (the bound where only bounds are painted; NaN
            unpainted); achieved: ``[H, W]`` the lights' irradiance.
    """
    unit = unit_names(report.units)["illuminance"]
    if report.requirements_only:
        return _render_design(scene, report, painted, achieved, path, lights=lights, unit=unit)
    mask = scene.atlas.mask & ~torch.isnan(painted)
    top = float(torch.quantile(torch.cat([painted[mask], achieved[mask]]).float(), 0.995)) if bool(mask.any()) else 1.0
    view = camera_view(scene, width=720, height=480)  # the three panels show one view: traced once
    a = render_scene(scene, painted, None, title="(a) painted (grey: unpainted)", label=f"E ({unit})", vmax=top,
                     view=view)
    b = render_scene(scene, torch.where(torch.isnan(painted), torch.full_like(achieved, float("nan")), achieved), None,
                     markers=[(lights, (255, 255, 255))] if lights is not None else None,
                     title=f"(b) achieved on the painted area, {len(report.lights)} lights", label=f"E ({unit})",
                     vmax=top, view=view)
    difference = torch.where(torch.isnan(painted), torch.full_like(achieved, float("nan")), achieved - painted)
    c = render_scene(scene, difference, None, title="(c) achieved - painted (blue: too dark, red: too bright)",
                     label=f"± {unit}", vmax=top / 2, colours=diverging, symmetric=True, view=view)
    d = _bars(report, a.width, a.height, unit)
    canvas = Image.new("RGB", (2 * a.width, 2 * a.height + 36), (31, 31, 31))
    for k, panel in enumerate((a, b, c, d)):
        canvas.paste(panel, ((k % 2) * a.width, 36 + (k // 2) * a.height))
    draw = ImageDraw.Draw(canvas)
    draw.text((12, 8), title or f"painted-area error {100 * report.error:.1f} %, {100 * report.within:.0f} % within ±20 %, "
              f"{report.total_power:.4g} {report.power_unit} in all", fill=(240, 240, 240), font=_font(18))
    canvas.save(path, compress_level=PNG_COMPRESSION)


def _render_design(scene, report, required: torch.Tensor, achieved: torch.Tensor, path: str, *, lights, unit: str):
    """``report.png`` of a design for requirements (no level painted, nothing to subtract): (a) each
    region's required mean, (b) the achieved light there with the luminaires, (c) the compliance table,
    (d) per region the achieved mean against the required one."""
    mask = scene.atlas.mask & ~torch.isnan(required)
    top = float(torch.quantile(achieved[mask].float(), 0.995)) if bool(mask.any()) else 1.0
    view = camera_view(scene, width=720, height=480)
    maintained = " (maintained)" if report.maintenance_factor != 1.0 else ""
    a = render_scene(scene, required, None, title="(a) required mean Em per region (grey: none)", label=f"E ({unit})",
                     vmax=top, view=view)
    b = render_scene(scene, torch.where(torch.isnan(required), torch.full_like(achieved, float("nan")), achieved), None,
                     markers=[(lights, (255, 255, 255))] if lights is not None else None,
                     title=f"(b) achieved{maintained}, {len(report.lights)} luminaires", label=f"E ({unit})", vmax=top,
                     view=view)
    c, d = _compliance_table(report.compliance, a.width, a.height, unit), _mean_bars(report.compliance, a.width,
                                                                                      a.height, unit)
    canvas = Image.new("RGB", (2 * a.width, 2 * a.height + 36), (31, 31, 31))
    for k, panel in enumerate((a, b, c, d)):
        canvas.paste(panel, ((k % 2) * a.width, 36 + (k // 2) * a.height))
    met = sum(row["pass"] for row in report.compliance)
    watts = "" if report.total_watts is None else f", {report.total_watts:.4g} W"
    ImageDraw.Draw(canvas).text((12, 8), f"design: {met} of {len(report.compliance)} requirements met{maintained}, "
                                f"{len(report.lights)} luminaires, {report.total_power:.4g} {report.power_unit}{watts}",
                                fill=(240, 240, 240), font=_font(18))
    canvas.save(path, compress_level=PNG_COMPRESSION)


PASS, FAIL = (120, 220, 130), (240, 110, 100)


def _compliance_table(rows: list, width: int, height: int, unit: str):
    """(c) the compliance table: region, requirement, achieved, pass or fail."""
    image = Image.new("RGB", (width, height), (31, 31, 31))
    draw = ImageDraw.Draw(image)
    font, small = _font(14), _font(13)
    draw.text((12, 10), "(c) compliance at the calculation points (EN 12464-1)", fill=(240, 240, 240), font=font)
    y = 44
    for column, x in (("region", 12), ("requirement", 230), ("achieved", 430), ("", 560)):
        draw.text((x, y), column, fill=(180, 180, 180), font=small)
    for row in rows[:18]:
        y += 22
        value = row["achieved"]
        shown = "-" if value is None else "no glare" if value != value else (
            f"{value:.4g} {unit}" if row["requirement"] == "mean" else f"{value:.2f}")
        colour = PASS if row["pass"] else FAIL
        text = row["text"].replace("Ē", "E")  # (the picture's font has no macron)
        for cell, x in ((row["region"][:26], 12), (text, 230), (shown, 430), ("pass" if row["pass"] else "FAIL", 560)):
            draw.text((x, y), cell, fill=colour if x == 560 else (230, 230, 230), font=small)
    return image


def _mean_bars(rows: list, width: int, height: int, unit: str):
    """(d) per region with a mean requirement: the achieved mean (a bar, green where met) and the
    required mean (a line)."""
    image = Image.new("RGB", (width, height), (31, 31, 31))
    draw = ImageDraw.Draw(image)
    draw.text((12, 10), "(d) per region: achieved mean (bar), required mean (line)", fill=(240, 240, 240), font=_font(14))
    means = [row for row in rows if row["requirement"] == "mean"][:12]
    if not means:
        return image
    top = max(max(row["required"], row["achieved"] or 0.0) for row in means) * 1.15 or 1.0
    x0, x1, y = 190, width - 70, 50
    step = min(34, (height - 70) // len(means))
    scale = lambda v: x0 + (x1 - x0) * min(max(v / top, 0.0), 1.0)  # noqa: E731
    font = _font(12)
    for row in means:
        draw.text((12, y + 4), row["region"][:26], fill=(230, 230, 230), font=font)
        mid = y + step // 2 - 2
        draw.rectangle([x0, mid - 5, scale(row["achieved"] or 0.0), mid + 5], fill=PASS if row["pass"] else FAIL)
        draw.line([scale(row["required"]), y - 2, scale(row["required"]), y + step - 4], fill=(240, 240, 240), width=2)
        shown = "-" if row["achieved"] is None else f"{row['achieved']:.4g}"
        draw.text((x1 + 8, y + 4), shown, fill=(230, 230, 230), font=font)
        y += step
    _value_axis(draw, scale, top, x1, y, unit, font)
    return image


def _value_axis(draw, scale, top: float, x1: float, y: float, unit: str, font) -> None:
    """The bars' axis under them at ``y``: five ticks from 0 to ``top`` (``scale``: value -> x) and the unit."""
    for k in range(5):
        v = top * k / 4
        draw.line([scale(v), y + 2, scale(v), y + 8], fill=(180, 180, 180))
        draw.text((scale(v) - 12, y + 10), f"{v:.3g}", fill=(180, 180, 180), font=font)
    draw.text((x1 - 20, y + 24), unit, fill=(180, 180, 180), font=font)


def _bars(report, width: int, height: int, unit: str):
    """Fulfilment bars: per region the achieved mean (bar), min to max (whisker), the painted level with
    its ±20 % band or the bounds (green), and the share met."""
    image = Image.new("RGB", (width, height), (31, 31, 31))
    draw = ImageDraw.Draw(image)
    draw.text((12, 10), "(d) per region: achieved mean (bar), min-max, painted (green), share within ±20 %",
              fill=(240, 240, 240), font=_font(14))
    regions = report.regions[:12]
    if not regions:
        return image
    top = max(max(r.max, r.level if not math.isnan(r.level) else 0, r.upper if not math.isnan(r.upper) else 0,
                  r.lower if not math.isnan(r.lower) else 0) for r in regions) * 1.1 or 1.0
    x0, x1, y = 190, width - 70, 50
    row = min(34, (height - 70) // len(regions))
    scale = lambda v: x0 + (x1 - x0) * min(max(v / top, 0.0), 1.0)  # noqa: E731
    font = _font(12)
    for r in regions:
        draw.text((12, y + 4), r.name[:26], fill=(230, 230, 230), font=font)
        mid = y + row // 2 - 2
        green = (90, 210, 110)
        if not math.isnan(r.level):
            draw.rectangle([scale(0.8 * r.level), y, scale(1.2 * r.level), y + row - 6], fill=(40, 80, 50))
            draw.line([scale(r.level), y - 2, scale(r.level), y + row - 4], fill=green, width=3)
        for bound in (r.lower, r.upper):
            if not math.isnan(bound):
                draw.line([scale(bound), y - 2, scale(bound), y + row - 4], fill=green, width=2)
        colour = (90, 150, 240) if r.within >= 0.8 else (240, 180, 60) if r.within >= 0.5 else (240, 90, 80)
        draw.rectangle([x0, mid - 5, scale(r.mean), mid + 5], fill=colour)
        draw.line([scale(r.min), mid, scale(r.max), mid], fill=(230, 230, 230), width=1)
        for v in (r.min, r.max):
            draw.line([scale(v), mid - 4, scale(v), mid + 4], fill=(230, 230, 230), width=1)
        draw.text((x1 + 8, y + 4), f"{100 * r.within:.0f} %", fill=(230, 230, 230), font=font)
        y += row
    _value_axis(draw, scale, top, x1, y, unit, font)
    return image

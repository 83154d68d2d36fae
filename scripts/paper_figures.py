#!/usr/bin/env python
"""The paper's Figs. 2-5, reproduced with torchlight on built-in scenes, as PNGs.

    python scripts/paper_figures.py [--out docs/figures] [--only 2,3,4,5]

- Fig. 2 (``paper_fig2_contours.png``): irradiance from a unit light 1 m from a plane at 90° to it,
  colour-coded, with iso-irradiance contours (exact, from eq. 2).
- Fig. 3 (``paper_fig3_ellipses.png``): the k = 20 line-search samples of contours of several
  intensities (crosses), the true contours (grey) and the deformed ellipses fitted per eq. 8 (red), at
  alpha = 90° and 60°, with each fit's mean distance to its contour in % of 2a.
- Fig. 4 (``paper_fig4_intensity.png``): one voting pass on the office with one 100 W light, the
  ceiling's votes at a standard power of 100 W (a clear cluster), 25 W (too small: a hole ringed by
  fronts), 400 W and 1600 W (too large: crossings everywhere), each with torchlight's diagnosis.
- Fig. 5 (``paper_fig5_stack.png``): the dining room's middle pendant (2.5 m), one voting pass on a
  stack of five mid-air planes 10 cm apart, from the top one down: ring, closing, in focus at 2.5 m,
  dispersing. (With all three pendants the table under them is brighter than one light can make it,
  so the middle of every slice stays empty: the hole of Fig. 7.)
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import replace

import numpy as np
import torch
from PIL import Image, ImageDraw

from torchlight import contour
from torchlight.examples import scenes
from torchlight.inverse.diagnose import diagnose
from torchlight.inverse.extract import smooth_votes
from torchlight.inverse.locate import locate
from torchlight.io.render import _font, colour_bar, turbo
from torchlight.scene import Scene
from torchlight.forward.simulated import SimulatedTarget

BACKGROUND = (31, 31, 31)
TEXT = (235, 235, 235)


def _heat(values: np.ndarray, vmax: float) -> np.ndarray:
    return (turbo(values / max(vmax, 1e-12)) * 255).astype(np.uint8)


def figure_2(path: str) -> str:
    """Irradiance on the receiver plane z = 0 from a unit light at height 1 m whose plane is vertical
    (normal +y): E = y / (pi (x² + y² + 1)²) for y > 0 (eq. 2 with I0 = 1)."""
    scale = 120  # pixels per metre
    xs = np.linspace(-2.5, 2.5, 5 * scale)
    ys = np.linspace(3.0, -0.5, int(3.5 * scale))
    x, y = np.meshgrid(xs, ys)
    e = np.clip(y, 0, None) / (math.pi * (x * x + y * y + 1) ** 2)
    vmax = float(e.max())
    rgb = _heat(e, vmax)
    levels = vmax * np.array([0.05, 0.1, 0.2, 0.35, 0.5, 0.7, 0.9])
    for level in levels:  # a pixel is on the contour when the field crosses the level to its right or below
        above = e >= level
        edge = np.zeros_like(above)
        edge[:, :-1] |= above[:, :-1] != above[:, 1:]
        edge[:-1, :] |= above[:-1, :] != above[1:, :]
        rgb[edge] = 255
    h, w = e.shape
    canvas = Image.new("RGB", (w + 150, h + 70), BACKGROUND)
    canvas.paste(Image.fromarray(rgb), (10, 50))
    draw = ImageDraw.Draw(canvas)
    draw.text((10, 10), "Fig. 2: irradiance on a plane from a unit light 1 m away, its plane at 90°; "
              "iso-irradiance contours (white)", fill=TEXT, font=_font(15))
    origin_x, origin_y = 10 + int(2.5 * scale), 50 + int(3.0 * scale)  # (x, y) = (0, 0): below the light
    draw.line([origin_x - 6, origin_y, origin_x + 6, origin_y], fill=TEXT)
    draw.line([origin_x, origin_y - 6, origin_x, origin_y + 6], fill=TEXT)
    draw.text((origin_x + 8, origin_y + 2), "foot of the light (1 m above)", fill=TEXT, font=_font(12))
    colour_bar(canvas, vmax, "E, W/m2", w + 40, 80, h - 60)
    canvas.save(path)
    return f"max {vmax:.4f} W/m² at y = {float(y.flat[e.argmax()]):.3f} m (closed form 1/sqrt(3) = 0.577)"


def _panel_fig3(alpha_deg: float, ratios, size: int = 420):
    alpha = torch.full((len(ratios),), math.radians(alpha_deg), dtype=torch.float64)
    ratio = torch.tensor(ratios, dtype=torch.float64)
    fitted = contour.deformed_ellipses(alpha, ratio, "fit")
    errors = contour.fit_error(alpha, ratio, fitted)
    sx, sy = contour.contour_samples(alpha, ratio)
    tx, ty = contour.contour_samples(alpha, ratio, 720)
    ex, ey = contour.ellipse_points(fitted, 720)
    half_width, lo_y, hi_y = float(tx.abs().max()), float(ty.min()), float(ty.max())
    scale = min(0.9 * size / (2 * half_width), (size - 70) / (hi_y - lo_y))  # pixels per unit, both axes
    to_px = lambda x, y: (size / 2 + x * scale, size - 20 - (y - lo_y) * scale)  # noqa: E731
    image = Image.new("RGB", (size, size), BACKGROUND)
    draw = ImageDraw.Draw(image)
    for k in range(len(ratios)):
        draw.line([to_px(float(a), float(b)) for a, b in zip(tx[k], ty[k])] + [to_px(float(tx[k, 0]), float(ty[k, 0]))],
                  fill=(150, 150, 150), width=1)
        draw.line([to_px(float(a), float(b)) for a, b in zip(ex[k], ey[k])] + [to_px(float(ex[k, 0]), float(ey[k, 0]))],
                  fill=(255, 70, 70), width=2)
        for a, b in zip(sx[k], sy[k]):
            px, py = to_px(float(a), float(b))
            draw.line([px - 4, py - 4, px + 4, py + 4], fill=TEXT)
            draw.line([px - 4, py + 4, px + 4, py - 4], fill=TEXT)
    qx, qy = to_px(0.0, float(contour.brightest_offset(alpha[:1])))
    draw.ellipse([qx - 3, qy - 3, qx + 3, qy + 3], fill=(255, 220, 0))
    draw.text((8, 6), f"alpha = {alpha_deg:g}°, e/e_max = " + ", ".join(f"{r:g}" for r in ratios), fill=TEXT,
              font=_font(13))
    draw.text((8, 24), "fit error (% of 2a): " + ", ".join(f"{100 * float(v):.3f}" for v in errors), fill=TEXT,
              font=_font(13))
    return image, errors


def figure_3(path: str) -> str:
    ratios = [0.1, 0.3, 0.5, 0.7, 0.9]
    left, e90 = _panel_fig3(90.0, ratios)
    right, e60 = _panel_fig3(60.0, ratios)
    canvas = Image.new("RGB", (left.width + right.width + 30, left.height + 50), BACKGROUND)
    canvas.paste(left, (10, 45))
    canvas.paste(right, (20 + left.width, 45))
    ImageDraw.Draw(canvas).text((10, 10), "Fig. 3: contour samples (crosses, k = 20 line searches from q, yellow), "
                                          "true contours (grey), fitted deformed ellipses (red)", fill=TEXT, font=_font(14))
    canvas.save(path)
    return f"fit error at 90°: {', '.join(f'{100 * float(v):.3f}' for v in e90)} %; at 60°: " \
           f"{', '.join(f'{100 * float(v):.3f}' for v in e60)} % of 2a"


def _plane_votes(scene, votes: torch.Tensor, plane: int) -> np.ndarray:
    smoothed = smooth_votes(votes, scene.atlas.mask)
    r, c = scene.atlas.offset[plane].tolist()
    rows, cols = scene.atlas.shape[plane].tolist()
    return smoothed[r:r + rows, c:c + cols].cpu().numpy()


def _mark(draw, scene, plane, lights, x0, y0, zoom, colour=(255, 255, 255)):
    planes = scene.planes
    for p in lights.position:
        rel = p - planes.origin[plane]
        if abs(float(rel @ planes.normal[plane])) > 0.05:
            continue
        x = x0 + float(rel @ planes.u[plane]) / scene.texel * zoom
        y = y0 + float(rel @ planes.v[plane]) / scene.texel * zoom
        draw.ellipse([x - 6, y - 6, x + 6, y + 6], outline=colour, width=2)


def _panels(tiles, title: str, path: str) -> None:
    """Tiles of (image, caption lines) side by side under a title."""
    width = sum(t.width for t, _ in tiles) + 10 * (len(tiles) + 1)
    lines = max(len(c) for _, c in tiles)
    height = max(t.height for t, _ in tiles) + 50 + 16 * lines + 10
    canvas = Image.new("RGB", (width, height), BACKGROUND)
    draw = ImageDraw.Draw(canvas)
    draw.text((10, 10), title, fill=TEXT, font=_font(15))
    x = 10
    for tile, caption in tiles:
        canvas.paste(tile, (x, 40))
        for k, line in enumerate(caption):
            draw.text((x, 46 + tile.height + 16 * k), line, fill=TEXT, font=_font(12))
        x += tile.width + 10
    canvas.save(path)


def figure_4(path: str) -> str:
    built = scenes.office()
    scene = Scene.from_mesh(built.mesh)
    truth = scenes.office_light_sets()["1 light"]
    target = SimulatedTarget(scene, truth)
    ceiling = int(torch.argmin(scene.planes.normal[:, 2] + 10 * (scene.planes.origin[:, 2] < 2.9)))  # faces down, at the top
    tiles, notes = [], []
    zoom = 3
    for label, power in (("(a)", 100.0), ("(b)", 25.0), ("(c)", 400.0), ("(d)", 1600.0)):
        d = diagnose(scene, target, power, progress=False)
        v = _plane_votes(scene, d.votes, ceiling)
        image = Image.fromarray(_heat(v, float(np.percentile(v, 99.8)))).resize((v.shape[1] * zoom, v.shape[0] * zoom),
                                                                                 Image.NEAREST)
        _mark(ImageDraw.Draw(image), scene, ceiling, truth, 0, 0, zoom)
        tiles.append((image, [f"{label} {power:g} W: {d.verdict}", f"reach {d.reach:.2f}, power factor {d.power_factor:.2f}"]))
        notes.append(f"{power:g} W {d.verdict}")
    _panels(tiles, "Fig. 4: the ceiling's votes after one pass, office with one 100 W light (white circle), at four "
                   "standard powers, and torchlight's reading", path)
    return "; ".join(notes)


def figure_5(path: str) -> str:
    built = scenes.dining()
    scene = Scene.from_mesh(built.mesh)
    stack = scene.add_midair_stack(2.3, 2.7, 0.1)
    pendant = built.lights.subset(torch.tensor([1]))
    target = SimulatedTarget(scene, pendant)
    result = locate(scene, target, 100.0, passes=1, refine=False, fit_power=False, progress=False)
    tiles, peaks = [], []
    zoom = 3
    vmax = max(float(_plane_votes(scene, result.votes, p).max()) for p in stack)
    for plane in reversed(stack):  # from the ceiling downwards, as in the paper
        v = _plane_votes(scene, result.votes, plane)
        image = Image.fromarray(_heat(v, vmax)).resize((v.shape[1] * zoom, v.shape[0] * zoom), Image.NEAREST)
        height = float(scene.planes.origin[plane, 2])
        footprint = pendant.position.clone()
        footprint[:, 2] = height  # the pendant's footprint on every slice
        _mark(ImageDraw.Draw(image), scene, plane, replace(pendant, position=footprint), 0, 0, zoom)
        rel = footprint[0] - scene.planes.origin[plane]
        i = int(float(rel @ scene.planes.u[plane]) / scene.texel)
        j = int(float(rel @ scene.planes.v[plane]) / scene.texel)
        at = float(v[max(j - 1, 0):j + 2, max(i - 1, 0):i + 2].max())  # votes at the pendant's footprint
        tiles.append((image, [f"z = {height:.1f} m", f"{at:.0f} votes at the pendant"]))
        peaks.append(f"{height:.1f} m: {at:.0f}")
    _panels(tiles, "Fig. 5: one voting pass on five mid-air planes 10 cm apart, top to bottom; a pendant at 2.5 m "
                   "(white circle: its footprint)", path)
    return "smoothed votes at the pendant per slice, " + ", ".join(peaks)


FIGURES = {"2": ("paper_fig2_contours.png", figure_2), "3": ("paper_fig3_ellipses.png", figure_3),
           "4": ("paper_fig4_intensity.png", figure_4), "5": ("paper_fig5_stack.png", figure_5)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser.add_argument("--out", default=os.path.join(root, "docs", "figures"))
    parser.add_argument("--only", default="2,3,4,5", help="comma-separated figure numbers (2,3,4,5)")
    args = parser.parse_args()
    wanted = [f.strip() for f in args.only.split(",") if f.strip()]
    unknown = [f for f in wanted if f not in FIGURES]
    if unknown:
        parser.error(f"--only: unknown figure(s) {', '.join(unknown)}; choose from 2, 3, 4, 5")
    os.makedirs(args.out, exist_ok=True)
    for number in wanted:
        name, make = FIGURES[number]
        t = time.perf_counter()
        note = make(os.path.join(args.out, name))
        print(f"Fig. {number}: {os.path.join(args.out, name)} ({time.perf_counter() - t:.1f} s): {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

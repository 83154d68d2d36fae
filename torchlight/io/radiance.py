"""Radiance export and irradiance at points by ``rtrace -I`` (via the ``pyradiance`` package).

Radiance is the reference simulator of architectural lighting; torchlight's tests check its own forward
model against it. A standard light becomes a ``light`` polygon of radiance L = Φ / (π·size²), the same
square torchlight integrates (edges along :func:`torchlight.scene.planes.tangent_frame` with world z),
lifted 1 mm off its surface so the two polygons are not coplanar. A manufacturer's luminaire becomes what
Radiance's ies2rad makes of its file: a ``brightdata`` distribution (``source.cal``'s ``src_phi``,
``src_theta``) on a ``light`` of its opening's shape (a tiny sphere for a point, a polygon for a
rectangle, a ring for a circle or, of the same area, an ellipse), turned and placed per light, its
intensity table in a data file.

Values are in Radiance's photometric convention (ies2rad's): light in lumens is written divided by
``WHITE_EFFICACY``, so ``179 × rtrace -I`` is illuminance in lx. ``efficacy=1`` writes the values
as they are (W in, W/m² out: the forward checks).
"""
from __future__ import annotations

import math
import os
import subprocess
import tempfile
from dataclasses import replace

import numpy as np
import torch

from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.scene.planes import tangent_frame

# Radiance's luminous efficacy of its white light, lm/W: its photometric tools (ies2rad) divide candela by
# it, and rtrace -I's irradiance times it is illuminance in lux.
WHITE_EFFICACY = 179.0


def scene_to_rad(vertices: np.ndarray, faces: np.ndarray, lights: Lights, *, albedo=0.5,
                 light_lift: float = 1e-3, efficacy: float = WHITE_EFFICACY, data_file: str | list[str] | None = None) -> str:
    """Radiance scene text: every face a grey ``plastic`` polygon of reflectance ``albedo`` (one for all,
    or ``[len(faces)]`` one per face), every light a one-sided ``light`` square (counter-clockwise seen
    from its front), or, for luminaires, their ``brightdata`` on the opening (:func:`luminaire_to_rad`;
    ``data_file`` the path the scene names for :func:`luminaire_data`'s text; a set that mixes products
    names one per luminaire, in the order of ``lights.luminaire``). Light in lm is written
    divided by ``efficacy``."""
    lines = [f"# torchlight scene: {len(faces)} faces, {len(lights)} lights; light values are lm / {efficacy:g}"
             + (" (Radiance's white efficacy: illuminance in lx = 179 x rtrace -I irradiance)"
                if efficacy == WHITE_EFFICACY else "")]
    per_face = np.broadcast_to(np.round(np.asarray(albedo, dtype=np.float64), 4), (len(faces),))
    values, material = np.unique(per_face, return_inverse=True)
    names = ["surface"] if len(values) == 1 else [f"surface_{k}" for k in range(len(values))]
    lines += [f"void plastic {name} 0 0 5 {rho:g} {rho:g} {rho:g} 0 0" for name, rho in zip(names, values)]
    for k, face in enumerate(faces):
        coords = " ".join(f"{x:.9g}" for x in vertices[face].reshape(-1))
        lines.append(f"{names[material[k]]} polygon face{k} 0 0 9 {coords}")
    if lights.luminaire is not None:
        files = [data_file] if isinstance(data_file, str) else list(data_file or [])
        if len(files) != (len(lights.luminaire) if lights.mixed else 1):
            raise TorchlightError("Radiance export: luminaires need a data file for their distribution (data_file), "
                                  "one per luminaire")
        if not lights.mixed:
            return "\n".join(lines + luminaire_to_rad(lights, files[0], efficacy=efficacy, light_lift=light_lift)) + "\n"
        for j, luminaire in enumerate(lights.luminaire):  # each product's lights on its own data file
            index = (lights.kind == j).nonzero()[:, 0]
            part = replace(lights.subset(index), luminaire=luminaire, kind=None)
            lines += luminaire_to_rad(part, files[j], efficacy=efficacy, light_lift=light_lift, numbers=index.tolist())
        return "\n".join(lines) + "\n"
    normal = lights.normal.detach().double().cpu()
    u, v = tangent_frame(normal, torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64))
    for k in range(len(lights)):
        size = float(lights.size[k])
        if size <= 0:
            raise TorchlightError(f"Radiance export: light {k} has size 0; Radiance needs an area light")
        radiance = float(lights.power[k]) / (efficacy * np.pi * size * size)
        c = lights.position[k].detach().double().cpu() + light_lift * normal[k]
        h = 0.5 * size
        corners = [c + h * (su * u[k] + sv * v[k]) for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        lines.append(f"void light lamp{k} 0 0 3 {radiance:.9g} {radiance:.9g} {radiance:.9g}")
        lines.append(f"lamp{k} polygon light{k} 0 0 12 " + " ".join(f"{float(x):.9g}" for p in corners for x in p))
    return "\n".join(lines) + "\n"


POINT_RADIUS = 5e-4  # m: the sphere ies2rad gives a point source


def luminaire_data(luminaire) -> str:
    """A :class:`torchlight.forward.luminaire.Luminaire`'s intensity per lumen (cd/lm) as a Radiance data
    file: two dimensions, C (``src_phi``) then γ (``src_theta``), at the table's own angles."""
    lines = ["2"]
    for axis in (luminaire.c, luminaire.gamma):
        # Radiance reads the angles in single precision and wants them strictly increasing: a step a hair
        # wide (the edge at the horizon of a downlight's table) is widened to 0.01°.
        angles = axis.double().cpu().numpy().copy()
        for j in range(1, len(angles)):
            angles[j] = max(angles[j], angles[j - 1] + 0.01)
        lines.append(f"0 0 {len(angles)} " + " ".join(f"{x:.9g}" for x in angles))
    table = luminaire.table.double().cpu().numpy()
    lines += [" ".join(f"{x:.9g}" for x in row) for row in table]
    return "\n".join(lines) + "\n"


def luminaire_to_rad(lights: Lights, data_file: str, *, efficacy: float = WHITE_EFFICACY,
                     light_lift: float = 1e-3, numbers: list[int] | None = None) -> list[str]:
    """Radiance lines for luminaires (``lights.luminaire``), one ``brightdata`` each (its flux over the
    opening's area and ``efficacy`` the multiplier of ``data_file``'s cd/lm), the distribution turned
    into place: Radiance's source frame (light along -z, C = 0 along +x, C = 90 along +y) onto the
    light's axis, aim and ``aim x axis``. The opening sits ``light_lift`` m (plus a sphere's radius)
    along the axis from the light's position; ``numbers``: the lights' numbers in the names (``lum3``;
    default 0, 1, ...)."""
    from torchlight.forward.luminaire import photometric_frame

    opening = lights.luminaire.opening
    axis, aim, across = (t.detach().double().cpu() for t in photometric_frame(lights.normal.double(),
                                                                               lights.aims().double()))
    flat = opening.shape != "point" and opening.size > 0
    round_ = flat and "rectangle" not in opening.shape
    if not flat:
        area = math.pi * POINT_RADIUS ** 2  # corr: the sphere's projected area
    elif round_:
        area = math.pi * opening.length * opening.width / 4  # flatcorr: the footprint's
    else:
        area = opening.length * opening.width
    lines = []
    for k in range(len(lights)):
        n = k if numbers is None else numbers[k]
        rotation = torch.stack([aim[k], across[k], -axis[k]], 1).numpy()  # columns: the source frame's axes
        rx, ry, rz = _euler_xyz(rotation)
        lift = light_lift + (0.0 if flat else POINT_RADIUS)
        centre = lights.position[k].detach().double().cpu().numpy() + lift * axis[k].numpy()
        transform = f"-rx {rx:.9g} -ry {ry:.9g} -rz {rz:.9g} -t " + " ".join(f"{x:.9g}" for x in centre)
        multiplier = float(lights.power[k]) / (efficacy * area)
        correction = "flatcorr" if flat else "corr"
        lines.append(f"void brightdata lum{n}_dist {5 + len(transform.split())} {correction} {data_file} source.cal "
                     f"src_phi src_theta {transform} 0 1 {multiplier:.9g}")
        lines.append(f"lum{n}_dist light lum{n}_light 0 0 3 1 1 1")
        if not flat:
            lines.append(f"lum{n}_light sphere lum{n} 0 0 4 " + " ".join(f"{x:.9g}" for x in centre) + f" {POINT_RADIUS:g}")
        elif round_:  # a circle; an ellipse as the circle of its area (Radiance samples many-sided polygons poorly)
            lines.append(f"lum{n}_light ring lum{n} 0 0 8 " + " ".join(f"{x:.9g}" for x in centre) + " "
                         + " ".join(f"{x:.9g}" for x in axis[k].numpy())
                         + f" 0 {0.5 * math.sqrt(opening.length * opening.width):.9g}")
        else:  # a rectangle, counter-clockwise seen from the front (the axis side)
            a = 0.5 * opening.length * np.array([-1, 1, 1, -1])
            b = 0.5 * opening.width * np.array([1, 1, -1, -1])
            corners = centre[None] + a[:, None] * aim[k].numpy() + b[:, None] * across[k].numpy()
            lines.append(f"lum{n}_light polygon lum{n} 0 0 {corners.size} " + " ".join(f"{x:.9g}" for x in corners.reshape(-1)))
    return lines


def _euler_xyz(rotation: np.ndarray) -> tuple[float, float, float]:
    """Degrees (rx, ry, rz) with ``rotation = Rz · Ry · Rx``, the matrix ``xform -rx rx -ry ry -rz rz``
    applies (each about a world axis, in that order)."""
    sy = -rotation[2, 0]
    ry = math.asin(max(-1.0, min(1.0, sy)))
    if abs(sy) < 1 - 1e-9:
        rx = math.atan2(rotation[2, 1], rotation[2, 2])
        rz = math.atan2(rotation[1, 0], rotation[0, 0])
    else:  # gimbal lock: the x and z turns act alike; all of it in x
        rz = 0.0
        rx = math.atan2(-rotation[1, 2], rotation[1, 1])
    return math.degrees(rx), math.degrees(ry), math.degrees(rz)


def _radiance_env():
    try:
        import pyradiance
    except ImportError:
        raise TorchlightError("Radiance is not available: pip install pyradiance") from None
    root = os.path.dirname(pyradiance.__file__)
    env = dict(os.environ)
    env["RAYPATH"] = os.pathsep.join([os.path.join(root, "lib"), env.get("RAYPATH", "")]).rstrip(os.pathsep)
    env["PATH"] = os.pathsep.join([os.path.join(root, "bin"), env.get("PATH", "")])
    return env


def rtrace_irradiance(rad: str, points: np.ndarray, normals: np.ndarray, *, params: list[str]) -> np.ndarray:
    """Irradiance ``[N]`` (W/m², mean of the channels) at points ``[N, 3]`` with normals ``[N, 3]`` by
    ``rtrace -I`` on the scene text ``rad`` with rtrace options ``params`` (e.g. ``-ab 0 -ds 0.01``)."""
    env = _radiance_env()
    with tempfile.TemporaryDirectory() as tmp:
        rad_path, octree = os.path.join(tmp, "scene.rad"), os.path.join(tmp, "scene.oct")
        with open(rad_path, "w") as f:
            f.write(rad)
        with open(octree, "wb") as f:
            subprocess.run(["oconv", rad_path], stdout=f, check=True, env=env)
        rays = "\n".join(" ".join(f"{x:.9g}" for x in row) for row in np.concatenate([points, normals], 1)) + "\n"
        out = subprocess.run(["rtrace", "-h-", "-I", *params, octree], input=rays.encode(), capture_output=True,
                             check=True, env=env).stdout
    values = np.array(out.split(), dtype=np.float64).reshape(-1, 3)
    if len(values) != len(points):
        raise RuntimeError(f"rtrace returned {len(values)} values for {len(points)} points")
    return values.mean(1)


def compare_irradiance(scene, lights: Lights, ours, points: np.ndarray, normals: np.ndarray, *, albedo: float,
                       params: list[str]) -> dict:
    """torchlight's irradiance ``ours`` ``[N]`` at surface points ``[N, 3]`` against ``rtrace -I`` on the
    same scene and lights (Radiance starts 1 mm off the surface).

    Returns:
        ``theirs [N]``, ``bright [N]`` (points above 5 % of Radiance's maximum), ``relative [N]``
        difference, and ``table``: per plane (index, normal, points, mean |difference|, mean E of both)
        over the bright points.
    """
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, albedo=albedo, light_lift=0.0, efficacy=1.0)
    points, normals = np.asarray(points, dtype=np.float64), np.asarray(normals, dtype=np.float64)
    theirs = rtrace_irradiance(rad, points + 1e-3 * normals, normals, params=params)
    ours = np.asarray(ours, dtype=np.float64)
    bright = theirs > 0.05 * theirs.max()
    relative = np.abs(ours - theirs) / np.maximum(theirs, 1e-12)
    from torchlight._open3d import o3d  # noqa: PLC0415

    face = scene.raycaster.compute_closest_points(o3d.core.Tensor(points.astype(np.float32)))["primitive_ids"].numpy()
    plane = scene.face_plane.numpy()[face.astype(np.int64)]
    table = []
    for p in np.unique(plane[bright]):
        m = bright & (plane == p)
        table.append((int(p), scene.planes.normal[p].cpu().numpy().round(2).tolist(), int(m.sum()),
                      float(relative[m].mean()), float(theirs[m].mean()), float(ours[m].mean())))
    return {"theirs": theirs, "bright": bright, "relative": relative, "table": table}


def print_comparison(comparison: dict, title: str) -> None:
    """Prints :func:`compare_irradiance`'s per-surface table."""
    bright, rel = comparison["bright"], comparison["relative"]
    print(f"{title}, {int(bright.sum())} points above 5 % of max:")
    print(f"{'plane':>5} {'normal':>18} {'points':>7} {'mean |diff|':>12} {'mean E Radiance':>16} {'mean E ours':>12}")
    for p, n, count, diff, theirs, ours in comparison["table"]:
        print(f"{p:>5} {str(n):>18} {count:>7} {100 * diff:>11.2f}% {theirs:>16.3f} {ours:>12.3f}")
    print(f"all: mean |diff| {100 * rel[bright].mean():.2f} %, median {100 * np.median(rel[bright]):.2f} %")

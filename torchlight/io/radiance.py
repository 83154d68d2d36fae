"""Radiance export and irradiance at points by ``rtrace -I`` (via the ``pyradiance`` package).

Radiance is the reference simulator of architectural lighting; torchlight's tests check its own forward
model against it. A standard light becomes a ``light`` polygon of radiance L = Φ / (π·size²), the same
square torchlight integrates (edges along :func:`torchlight.scene.planes.tangent_frame` with world z),
lifted 1 mm off its surface so the two polygons are not coplanar.
"""
from __future__ import annotations

import os
import subprocess
import tempfile

import numpy as np
import torch

from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.scene.planes import tangent_frame

# Radiance's luminous efficacy of its white light, lm/W: its photometric tools (ies2rad) divide candela by
# it, and rtrace -I's irradiance times it is illuminance in lux.
WHITE_EFFICACY = 179.0


def scene_to_rad(vertices: np.ndarray, faces: np.ndarray, lights: Lights, *, albedo: float = 0.5,
                 light_lift: float = 1e-3) -> str:
    """Radiance scene text: every face a grey ``plastic`` polygon of reflectance ``albedo``, every light
    a one-sided ``light`` square (counter-clockwise seen from its front)."""
    lines = [f"void plastic surface 0 0 5 {albedo:g} {albedo:g} {albedo:g} 0 0"]
    for k, face in enumerate(faces):
        coords = " ".join(f"{x:.9g}" for x in vertices[face].reshape(-1))
        lines.append(f"surface polygon face{k} 0 0 9 {coords}")
    normal = lights.normal.detach().double().cpu()
    u, v = tangent_frame(normal, torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64))
    for k in range(len(lights)):
        size = float(lights.size[k])
        if size <= 0:
            raise TorchlightError(f"Radiance export: light {k} has size 0; Radiance needs an area light")
        radiance = float(lights.power[k]) / (np.pi * size * size)
        c = lights.position[k].detach().double().cpu() + light_lift * normal[k]
        h = 0.5 * size
        corners = [c + h * (su * u[k] + sv * v[k]) for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        lines.append(f"void light lamp{k} 0 0 3 {radiance:.9g} {radiance:.9g} {radiance:.9g}")
        lines.append(f"lamp{k} polygon light{k} 0 0 12 " + " ".join(f"{float(x):.9g}" for p in corners for x in p))
    return "\n".join(lines) + "\n"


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
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, albedo=albedo, light_lift=0.0)
    points, normals = np.asarray(points, dtype=np.float64), np.asarray(normals, dtype=np.float64)
    theirs = rtrace_irradiance(rad, points + 1e-3 * normals, normals, params=params)
    ours = np.asarray(ours, dtype=np.float64)
    bright = theirs > 0.05 * theirs.max()
    relative = np.abs(ours - theirs) / np.maximum(theirs, 1e-12)
    import open3d as o3d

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

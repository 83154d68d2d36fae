"""Radiance export and irradiance at points by ``rtrace -I`` (via the ``pyradiance`` package).

Radiance is the reference simulator of architectural lighting; torchlight's tests check its own forward
model against it. A standard light becomes a ``light`` polygon of radiance L = Φ / (π·size²), the same
square torchlight integrates (edges along :func:`torchlight.planes.tangent_frame` with world z),
lifted 1 mm off its surface so the two polygons are not coplanar.
"""
from __future__ import annotations

import os
import subprocess
import tempfile

import numpy as np
import torch

from torchlight.errors import TorchlightError
from torchlight.lights import Lights
from torchlight.planes import tangent_frame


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

"""Shared by the benchmark scripts: timing the fastest of several runs, a calculation grid of a built-in
scene's known lights, and writing a report as JSON."""
import json
import os
import time


def best_of(repeat: int, work):
    """``(seconds, result)`` of the fastest of ``repeat`` runs of ``work()`` (results are deterministic)."""
    best = None
    for _ in range(repeat):
        t = time.perf_counter()
        result = work()
        seconds = time.perf_counter() - t
        if best is None or seconds < best[0]:
            best = (seconds, result)
    return best


GRID_OFFSET = 0.03  # m: the calculation grid's lattice, off the texel centres (as another tool's grid is)


def write_known_lights_grid(built, path: str, texel: float = 0.1) -> int:
    """Writes ``path``, a samples CSV of the direct light of the built-in scene ``built``'s known lights
    (``torchlight simulate --at``'s model) on a calculation grid of every surface: a world-aligned
    ``texel`` lattice, ``GRID_OFFSET`` off the atlas's texel centres; returns the number of samples."""
    import torch

    from torchlight.forward.direct import irradiance
    from torchlight.forward.visibility import off_other_surfaces
    from torchlight.intent.grid import surface_lattice
    from torchlight.intent.samples import write_samples_csv
    from torchlight.scene import Scene

    scene = Scene.from_mesh(built.mesh, texel=texel)
    points, normals = (torch.from_numpy(a).float() for a in surface_lattice(scene.mesh, texel, GRID_OFFSET))
    level = irradiance(off_other_surfaces(scene, points, normals), normals, built.lights, scene=scene)
    write_samples_csv(path, points.numpy(), normals.numpy(), level.numpy())
    return len(points)


def write_json(report, path: str) -> None:
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path, "w") as f:
        json.dump(report, f, indent=2)
    print(f"wrote {path}")

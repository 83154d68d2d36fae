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


def write_known_lights_grid(built, path: str, texel: float = 0.1) -> int:
    """Writes ``path``, a samples CSV (as ``torchlight simulate`` writes it) of the direct light of the
    built-in scene ``built``'s known lights at every covered texel centre of its ``texel`` atlas; returns
    the number of samples."""
    from torchlight.intent.targets import SimulatedTarget, write_samples_csv
    from torchlight.scene import Scene

    scene = Scene.from_mesh(built.mesh, texel=texel)
    _, centre, normal = scene.texel_points()
    level = SimulatedTarget(scene, built.lights).at(centre, normal)
    write_samples_csv(path, centre.cpu().numpy(), normal.cpu().numpy(), level.cpu().numpy())
    return len(centre)


def write_json(report, path: str) -> None:
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path, "w") as f:
        json.dump(report, f, indent=2)
    print(f"wrote {path}")

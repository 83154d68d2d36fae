"""The Cornell box as published (millimetres, y up, its walls slightly out of square), for tests."""
from __future__ import annotations

import json

import numpy as np

# Quads, corners in order (from the Cornell University Program of Computer Graphics' data).
WALLS = {
    "floor": [[552.8, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 559.2], [549.6, 0.0, 559.2]],
    "ceiling": [[556.0, 548.8, 0.0], [556.0, 548.8, 559.2], [0.0, 548.8, 559.2], [0.0, 548.8, 0.0]],
    "back": [[549.6, 0.0, 559.2], [0.0, 0.0, 559.2], [0.0, 548.8, 559.2], [556.0, 548.8, 559.2]],
    "right": [[0.0, 0.0, 559.2], [0.0, 0.0, 0.0], [0.0, 548.8, 0.0], [0.0, 548.8, 559.2]],
    "left": [[552.8, 0.0, 0.0], [549.6, 0.0, 559.2], [556.0, 548.8, 559.2], [556.0, 548.8, 0.0]],
}
SHORT_BLOCK_TOP = [[130.0, 165.0, 65.0], [82.0, 165.0, 225.0], [240.0, 165.0, 272.0], [290.0, 165.0, 114.0]]
TALL_BLOCK_TOP = [[423.0, 330.0, 247.0], [265.0, 330.0, 296.0], [314.0, 330.0, 456.0], [472.0, 330.0, 406.0]]
LIGHTS = [([0.278, 0.5478, 0.2795], 20.0)]  # (metres, lm), facing down: where the published light is


def _block(top):
    """The block under ``top`` (its four upper corners): top and four sides, as quads."""
    top = np.asarray(top)
    bottom = top.copy()
    bottom[:, 1] = 0.0
    quads = [top]
    for k in range(4):
        a, b = k, (k + 1) % 4
        quads.append(np.stack([bottom[a], bottom[b], top[b], top[a]]))
    return quads


def quads() -> list[tuple[np.ndarray, bool]]:
    """``(corners [4, 3] mm, inward)``: the room's five walls face in, the blocks' faces out."""
    return [(np.asarray(q), True) for q in WALLS.values()] + \
        [(q, False) for top in (SHORT_BLOCK_TOP, TALL_BLOCK_TOP) for q in _block(top)]


def write_obj(path, scale: float = 1.0) -> None:
    """The box as an OBJ, coordinates in millimetres times ``scale`` (0.001: metres); every quad wound
    to face the room (the walls inwards, the blocks outwards)."""
    centre_room = np.array([278.0, 274.4, 279.6])
    lines, count = [], 0
    for corners, inward in quads():
        centre = corners.mean(0)
        normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
        if inward:
            faces_in = np.dot(normal, centre_room - centre) > 0
        else:
            faces_in = np.dot(normal, centre - _solid_centre(corners)) > 0
        if not faces_in:
            corners = corners[::-1]
        for c in corners:
            lines.append("v " + " ".join(f"{x * scale:.6f}" for x in c))
        lines.append(f"f {count + 1} {count + 2} {count + 3}")
        lines.append(f"f {count + 1} {count + 3} {count + 4}")
        count += 4
    with open(path, "w", encoding="ascii") as f:
        f.write("\n".join(lines) + "\n")


def _solid_centre(corners):
    """A point inside the block a side belongs to (its blocks' axes through the tops' centres)."""
    for top in (SHORT_BLOCK_TOP, TALL_BLOCK_TOP):
        t = np.asarray(top)
        c = t.mean(0)
        if np.allclose(corners[:, 1].max(), t[0, 1]) and np.linalg.norm(corners.mean(0)[[0, 2]] - c[[0, 2]]) < 200:
            return np.array([c[0], c[1] / 2, c[2]])
    raise ValueError("not a block side")


def write_lights(path) -> None:
    """Two Lambertian squares under the ceiling, facing down (metres, lumens)."""
    lights = [{"position": p, "normal": [0.0, -1.0, 0.0], "power": w, "size": 0.1} for p, w in LIGHTS]
    with open(path, "w", encoding="utf-8") as f:
        json.dump({"lights": lights}, f)

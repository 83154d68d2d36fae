"""A mesh file's polygons as triangles: a convex polygon as a fan, any other by ear clipping in its own
plane, so that an L-shaped ceiling written as one hexagon (Blender writes n-gons) covers the L and
nothing outside it. A fan of a polygon that is not convex covers ground outside it, twice over, some
of it facing the other way."""
from __future__ import annotations

import numpy as np


def triangulate(points: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangles ``(i, j, k)`` (indices into ``points [N, 3]``, the polygon's corners in order) that cover
    the polygon, each wound as the polygon is. A convex polygon gives the fan from its first corner."""
    count = len(points)
    if count < 3:
        return []
    if count == 3:
        return [(0, 1, 2)]
    flat = _in_plane(np.asarray(points, dtype=np.float64))
    turns = _turns(flat, list(range(count)))
    if bool((turns >= -1e-12 * _scale(flat)).all()):  # convex (or with corners on straight edges): the fan
        return [(0, k, k + 1) for k in range(1, count - 1)]
    return _ear_clipping(flat)


def _in_plane(points: np.ndarray) -> np.ndarray:
    """``[N, 2]`` the corners in the polygon's own plane (Newell's normal), counter-clockwise."""
    following = np.roll(points, -1, axis=0)
    normal = np.cross(points, following).sum(0)  # twice the vector area
    length = np.linalg.norm(normal)
    if length <= 0:
        return points[:, :2].copy()
    normal = normal / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    return np.stack([points @ u, points @ v], 1)  # (u, v, normal) right-handed: the winding turns left


def _scale(flat: np.ndarray) -> float:
    span = flat.max(0) - flat.min(0)
    return float(span @ span) or 1.0


def _turns(flat: np.ndarray, ring: list[int]) -> np.ndarray:
    """The cross product at every corner of ``ring`` (> 0: turns left, a convex corner)."""
    p = flat[ring]
    a, b = p - np.roll(p, 1, axis=0), np.roll(p, -1, axis=0) - p
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def _ear_clipping(flat: np.ndarray) -> list[tuple[int, int, int]]:
    """Ears cut off one at a time: a convex corner whose triangle holds no other corner."""
    ring = list(range(len(flat)))
    tolerance = 1e-12 * _scale(flat)
    out = []
    while len(ring) > 3:
        turns = _turns(flat, ring)
        for k in range(len(ring)):
            if turns[k] <= tolerance:
                continue  # a reflex corner (or one on a straight edge) is no ear
            a, b, c = ring[k - 1], ring[k], ring[(k + 1) % len(ring)]
            others = [i for i in ring if i not in (a, b, c)]
            if not _any_inside(flat[others], flat[a], flat[b], flat[c], tolerance):
                out.append((a, b, c))
                ring.pop(k)
                break
        else:  # no ear (a self-crossing polygon): the rest as a fan, as it comes
            out += [(ring[0], ring[k], ring[k + 1]) for k in range(1, len(ring) - 1)]
            return out
    out.append((ring[0], ring[1], ring[2]))
    return out


def _any_inside(points: np.ndarray, a, b, c, tolerance: float) -> bool:
    """Whether any of ``points [M, 2]`` lies inside or on the counter-clockwise triangle ``a b c``."""
    if len(points) == 0:
        return False

    def side(p, q):
        return (q[0] - p[0]) * (points[:, 1] - p[1]) - (q[1] - p[1]) * (points[:, 0] - p[0])

    return bool(((side(a, b) >= -tolerance) & (side(b, c) >= -tolerance) & (side(c, a) >= -tolerance)).any())

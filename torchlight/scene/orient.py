"""Which way a mesh's faces face: turned towards the room where that can be told.

torchlight lights the front of a face only (the side its winding's normal points to). Exporters write
rooms as solids, every normal out of the room, and a room facing out comes out black. Each face is
judged by cosine-weighted rays cast from its centroid into both half-spaces:

1. The side nearly all of whose rays escape the scene (``OUTSIDE``), where the other side's rays do so
   less often by half of them, is the outside: a room's shell faces away from it.
2. An object (faces joined by their corners: a desk, a partition, a box) none of whose faces sees out
   faces where the rays from the room come from: the sides decided so far that face the room cast rays,
   and an object those rays reach from behind (``MAJORITY`` times as often as from the front, and at
   least ``MIN_RAYS`` times) is turned, then casts rays itself (a few rounds). A decided side whose
   rays mostly reach the backs of faces is inside a solid (a floor cell under a cabinet) and casts none.
   Rule 2 runs only where rule 1 turned something (an inside-out export).
3. Otherwise (a single-sided table top in a room that faces out on every side, a mesh enclosed in
   another) the face is kept.

Back-to-back faces (two coplanar faces of opposite winding over the same place: a wall written with both
its sides) are the two sides of one surface: both are kept as they are.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from torchlight._open3d import o3d
from torchlight.scene.rows import unique_rows

OUTSIDE = 0.9  # a side whose rays escape this often sees the outside (a box side facing an opening sees less)
ESCAPE_MARGIN = 0.5  # and the other side's escape this much less often: the first faces out
MAJORITY = 3  # rays from the room reach one side of a face this many times as often as the other
MIN_RAYS = 6  # rays from the room that reach a face before its side is judged by them
ROUNDS = 4  # of rule 2: each round reaches faces one reflection farther from the shell
RAY_BUDGET = 400_000  # rays for the whole judgement (both sides of every face; at least 8 per side)
NORMAL_MODES = ("auto", "keep", "flip")


@dataclass
class Orientation:
    """What :func:`face_the_room` did.

    Attributes:
        faces: ``[F, 3]`` int64 the faces, those turned with their winding reversed.
        turned: ``[F]`` bool the faces that were turned.
        two_sided: ``[F]`` bool faces with a back-to-back twin or lying against a larger face (kept as
            they are); found when first asked for where the judgement did not need them (nothing seen
            from outside: nothing to keep from turning).
    """

    faces: np.ndarray
    turned: np.ndarray
    _two_sided: np.ndarray | None = field(default=None, repr=False)
    _given: tuple | None = field(default=None, repr=False)  # (vertices, faces) as given, for two_sided

    @property
    def two_sided(self) -> np.ndarray:
        if self._two_sided is None:
            corners, normal = _corners_and_normals(*self._given)
            self._two_sided = back_to_back(corners, normal)
        return self._two_sided


def face_the_room(vertices: np.ndarray, faces: np.ndarray, mode: str = "auto", seed: int = 0) -> Orientation:
    """Faces ``[F, 3]`` of ``vertices [V, 3]`` (metres) turned to face the room.

    Args:
        mode: ``auto`` (judged per face, see the module), ``keep`` (as given) or ``flip`` (every face
            reversed, for a mesh known to face out).
        seed: of the judging rays (the judgement is clear-cut where it turns anything).
    """
    count = len(faces)
    if mode == "keep":
        return Orientation(faces, np.zeros(count, bool), np.zeros(count, bool))
    if mode == "flip":
        return Orientation(faces[:, ::-1].copy(), np.ones(count, bool), np.zeros(count, bool))
    corners, normal = _corners_and_normals(vertices, faces)
    hit, from_front = _look_both_ways(vertices, faces, corners.mean(1), normal, seed)  # [F, 2, R] each
    escape = (hit < 0).mean(2)  # [F, 2]: front, back
    # Rule 1. decided: +1 faces the room as given, -1 faces away from it, 0 not told yet.
    out_front = (escape[:, 0] >= OUTSIDE) & (escape[:, 0] > escape[:, 1] + ESCAPE_MARGIN)
    out_back = (escape[:, 1] >= OUTSIDE) & (escape[:, 1] > escape[:, 0] + ESCAPE_MARGIN)
    decided = np.where(out_front, -1, np.where(out_back, 1, 0))
    # Two-sided faces are kept as they are. Only faces seen from outside can be turned (rule 2 runs only
    # after rule 1 turned some): those are judged first, and the others only where some are left to turn
    # or when asked for (a building's outside is mostly wall ends lying against its shell: judging all
    # 45,000 faces of one took 0.2 s of its 0.5 s).
    facing_out = decided < 0
    two_sided = back_to_back(corners, normal, only=facing_out)
    decided[two_sided] = 0
    if (decided < 0).any():  # the rest too (each face is judged as among all: the two parts make the whole)
        two_sided |= back_to_back(corners, normal, only=~facing_out)
        decided[two_sided] = 0
    else:
        two_sided = None
    # Rule 2, per object (faces joined by shared corners: a box, a desk): what the rays from the room's side
    # of the decided faces reach, and from which side. A decided side whose rays mostly reach the backs of
    # decided faces is no source: it is inside a solid (a floor cell under a cabinet).
    # Only an inside-out export (its shell faces out) is judged further: a mesh whose shell faces the room
    # was written by a tool that knew which way faces face, and its buried faces (boxes inside boxes) are
    # best left alone.
    obj = _objects(vertices, faces) if (decided < 0).any() else None
    for _ in range(ROUNDS if obj is not None else 0):
        room_side = np.stack([decided > 0, decided < 0], 1)  # [F, 2]: the side of each face that is the room's
        sign = np.where(decided < 0, -1, 1)
        rays, reach_front = hit[room_side], from_front[room_side]  # [K, R]: as the faces are wound
        ok = rays >= 0
        at = np.where(ok, rays, 0)
        told = ok & (decided[at] != 0)
        sees_front = told & (reach_front == (sign[at] > 0))  # as the faces are now oriented
        ok &= (sees_front.sum(1) >= 0.5 * told.sum(1))[:, None]
        open_ = (decided == 0) & ~two_sided
        ok &= open_[at]
        front_count = np.bincount(obj[rays[ok & reach_front]], minlength=obj.max() + 1)
        back_count = np.bincount(obj[rays[ok & ~reach_front]], minlength=obj.max() + 1)
        verdict = np.where(back_count > MAJORITY * front_count, -1,
                           np.where(front_count > MAJORITY * back_count, 1, 0))
        verdict[front_count + back_count < MIN_RAYS] = 0
        new = open_ & (verdict[obj] != 0)
        if not new.any():
            break
        decided = np.where(new, verdict[obj], decided)
    turned = decided < 0
    out = faces.copy()
    out[turned] = faces[turned][:, ::-1]
    return Orientation(out, turned, two_sided, (vertices, faces))


def _corners_and_normals(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``[F, 3, 3]`` the faces' corners and ``[F, 3]`` their unit normals (as wound)."""
    corners = vertices[faces]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    return corners, cross / np.maximum(np.linalg.norm(cross, axis=1, keepdims=True), 1e-300)


def _objects(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``[F]`` int64 label of each face's object: faces joined through corners at the same place."""
    diagonal = float(np.linalg.norm(vertices.max(0) - vertices.min(0)))
    _, vertex = unique_rows(np.round(vertices / max(1e-9, 1e-7 * diagonal)))
    corner = vertex.reshape(-1)[faces]  # [F, 3] merged vertex ids
    label = np.arange(len(faces))
    while True:  # each face takes the smallest label among the faces sharing a corner with it
        at_vertex = np.full(corner.max() + 1, len(faces))
        np.minimum.at(at_vertex, corner.reshape(-1), np.repeat(label, 3))
        new = at_vertex[corner].min(1)
        if np.array_equal(new, label):
            return np.unique(label, return_inverse=True)[1].reshape(-1)
        label = new


def back_to_back(corners: np.ndarray, normal: np.ndarray, tolerance: float = 1e-3,
                 only: np.ndarray | None = None) -> np.ndarray:
    """``[F]`` bool: faces (``corners [F, 3, 3]``, unit ``normal [F, 3]``) whose centroid lies on a
    coplanar face of the opposite winding at least half their size (within ``tolerance`` m and about
    1°): the two sides of one thin surface, or a face lying against another. With ``only [F]`` bool,
    those faces alone are judged (each as among all; the others come out False)."""
    count = len(corners)
    centre = corners.mean(1)
    # Group by the unsigned plane: the normal turned to a canonical sign, and the offset along it.
    sign = np.sign(normal[np.arange(count), np.abs(normal).argmax(1)])
    canonical = normal * sign[:, None]
    offset = (centre * canonical).sum(1)
    key = np.concatenate([np.round(canonical / 0.01), np.round(offset / (10 * tolerance))[:, None]], 1)
    _, group = unique_rows(key)
    out = _same_corners_reversed(corners, tolerance)
    order = np.argsort(group, kind="stable")
    bounds = np.nonzero(np.diff(group[order]))[0] + 1
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    for members in np.split(order, bounds):
        up, down = members[sign[members] > 0], members[sign[members] < 0]
        if len(up) == 0 or len(down) == 0 or len(up) * len(down) > 50_000_000:
            continue  # (a huge plane written twice: its twins share corners, found above)
        for a, b in ((up, down), (down, up)):
            axis = canonical[a[0]]  # (the group's first face's, judged or not)
            if only is not None:
                a = a[only[a]]
                if len(a) == 0:
                    continue
            # A face on one at least half its size: its twin, or a larger face it lies against (a cabinet's
            # back on a wall, hidden). A large face with a small one on it (the wall) is judged as usual.
            holder = _holder(centre[a], corners[b], axis, tolerance)
            found = holder >= 0
            out[a] |= found & (area[b[np.where(found, holder, 0)]] > 0.5 * area[a])
    return out if only is None else out & only


def _same_corners_reversed(corners: np.ndarray, tolerance: float) -> np.ndarray:
    """``[F]`` bool: faces another face repeats corner for corner in the opposite winding."""
    key = np.round(corners / tolerance).astype(np.int64)  # [F, 3, 3]
    flat = key.reshape(-1, 3)
    rank = np.empty(len(flat), dtype=np.int64)
    rank[np.lexsort(flat.T[::-1])] = np.arange(len(flat))  # every corner's place in x, y, z order
    rank = rank.reshape(-1, 3)

    def rotation_free(k, r):  # each winding written from its first corner in that order: [F, 9]
        first = r.argmin(1)
        order = (first[:, None] + np.arange(3)[None]) % 3
        return np.take_along_axis(k, order[..., None], 1).reshape(len(k), 9)

    own, back = rotation_free(key, rank), rotation_free(key[:, ::-1], rank[:, ::-1])
    _, ids = unique_rows(np.concatenate([own, back]))
    return np.isin(ids[len(own):], ids[:len(own)])


def _holder(points: np.ndarray, triangles: np.ndarray, axis: np.ndarray, tolerance: float,
            chunk: int = 1_000_000) -> np.ndarray:
    """``[N]`` int64: for each of ``points [N, 3]``, one of ``triangles [M, 3, 3]`` (all nearly in one plane
    of normal ``axis``) that holds it, judged in that plane within ``tolerance`` of its offset; -1: none."""
    u = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    p2 = np.stack([points @ u, points @ v], -1)  # [N, 2]
    t2 = np.stack([triangles @ u, triangles @ v], -1)  # [M, 3, 2]
    edge = np.roll(t2, -1, axis=1) - t2  # [M, 3, 2]
    slack = tolerance * np.linalg.norm(edge, axis=-1)[None]
    near = np.abs(points @ axis - (triangles.mean(1) @ axis).mean()) < 10 * tolerance
    out = np.full(len(points), -1, dtype=np.int64)
    step = max(1, chunk // max(1, len(t2)))
    for a in range(0, len(p2), step):
        rel = p2[a:a + step, None, None, :] - t2[None]  # [n, M, 3, 2]
        side = edge[None, ..., 0] * rel[..., 1] - edge[None, ..., 1] * rel[..., 0]  # [n, M, 3]
        inside = (side >= -slack).all(-1) | (side <= slack).all(-1)  # [n, M]
        out[a:a + step] = np.where(inside.any(1), inside.argmax(1), -1)
    return np.where(near, out, -1)


def _look_both_ways(vertices, faces, centre, normal, seed: int):
    """``(hit [F, 2, R], from_front [F, 2, R])``: for the front (0) and back (1) of each face, the face each
    of its ``R`` cosine-weighted rays from the centroid hits (-1: it leaves the scene), and whether it
    reaches that face's front (as its winding has it)."""
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(vertices.astype(np.float32)), o3d.core.Tensor(faces.astype(np.uint32)))
    n = len(centre)
    rays = int(min(64, max(8, RAY_BUDGET // (2 * n))))
    rng = np.random.default_rng(seed)
    # Stratified cosine-weighted directions about +z, the same for every face, turned onto each normal.
    k = np.arange(rays)
    r = np.sqrt((k + rng.random(rays)) / rays)
    phi = 2 * math.pi * ((k * 0.6180339887498949 + rng.random()) % 1.0)
    local = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(0.0, 1 - r * r))], -1)  # [R, 3]
    helper = np.where(np.abs(normal[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    tu = np.cross(normal, helper)
    tu /= np.linalg.norm(tu, axis=1, keepdims=True)
    tv = np.cross(normal, tu)
    diagonal = float(np.linalg.norm(vertices.max(0) - vertices.min(0)))
    start = max(1e-4, 1e-5 * diagonal)
    hit = np.full((n, 2, rays), -1, dtype=np.int64)
    from_front = np.zeros((n, 2, rays), dtype=bool)
    for side, sign in enumerate((1.0, -1.0)):
        axis = sign * normal
        direction = (local[None, :, :1] * tu[:, None] + local[None, :, 1:2] * tv[:, None]
                     + local[None, :, 2:] * axis[:, None])  # [F, R, 3]
        origin = np.broadcast_to((centre + start * axis)[:, None], direction.shape)
        batch = np.concatenate([origin, direction], -1).reshape(-1, 6).astype(np.float32)
        result = scene.cast_rays(o3d.core.Tensor(batch))
        ok = np.isfinite(result["t_hit"].numpy()).reshape(n, rays)
        face = result["primitive_ids"].numpy().astype(np.int64).reshape(n, rays)
        hit[:, side] = np.where(ok, face, -1)
        from_front[:, side] = ok & ((direction * normal[np.where(ok, face, 0)]).sum(-1) < 0)
    return hit, from_front


def share_on_backs(scene, lights, rays: int = 1024, seed: int = 0) -> float:
    """The share of the lights' flux (cosine-weighted about each light's normal) whose first hit is the
    back of a face: near 1 where the faces face away from the room. 0 without lights or hits."""
    if len(lights) == 0:
        return 0.0
    position = lights.position.detach().double().cpu().numpy()
    normal = lights.normal.detach().double().cpu().numpy()
    power = lights.power.detach().double().cpu().numpy()
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.random((len(position), rays)))
    phi = 2 * math.pi * rng.random((len(position), rays))
    helper = np.where(np.abs(normal[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    tu = np.cross(normal, helper)
    tu /= np.linalg.norm(tu, axis=1, keepdims=True)
    tv = np.cross(normal, tu)
    direction = ((r * np.cos(phi))[..., None] * tu[:, None] + (r * np.sin(phi))[..., None] * tv[:, None]
                 + np.sqrt(np.maximum(0.0, 1 - r * r))[..., None] * normal[:, None])  # [L, R, 3]
    origin = np.broadcast_to((position + 1e-4 * normal)[:, None], direction.shape)
    batch = np.concatenate([origin, direction], -1).reshape(-1, 6).astype(np.float32)
    result = scene.raycaster.cast_rays(o3d.core.Tensor(batch))
    hit = np.isfinite(result["t_hit"].numpy()).reshape(len(position), rays)
    face = result["primitive_ids"].numpy().astype(np.int64).reshape(len(position), rays)
    face_normal = scene.mesh.face_normals[np.where(hit, face, 0)]
    back = hit & ((direction * face_normal).sum(-1) > 0)
    hits = (hit.mean(1) * power).sum()
    return float((back.mean(1) * power).sum() / hits) if hits > 0 else 0.0

"""Planes: faces grouped into coplanar, connected regions, each with an orthonormal frame."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from torchlight.scene.rows import unique_rows

AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def up_vector(up: str) -> np.ndarray:
    """The world's up axis (``"x"``, ``"y"`` or ``"z"``) as a unit ``[3]`` vector."""
    if up not in AXES:
        raise ValueError(f"up must be one of 'x', 'y', 'z', got {up!r}")
    return np.array(AXES[up])


def tangent_frame(normal: torch.Tensor, up: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Deterministic in-plane axes for unit normals ``[N, 3]``: ``u`` horizontal, ``v = normal x u``.

    On walls ``u`` is horizontal and ``v`` points up; on floors and ceilings (normal along ``up``) ``u``
    is the first world axis that is not ``up``. ``(u, v, normal)`` is right-handed.
    """
    up = up.to(normal)
    across = torch.cross(up.expand_as(normal), normal, dim=-1)
    flat = across.norm(dim=-1) < 1e-3
    first = torch.zeros_like(up)
    first[int(torch.argmin(up.abs()))] = 1.0
    projected = first - (normal * first).sum(-1, keepdim=True) * normal
    u = torch.where(flat[:, None], projected, across)
    u = u / u.norm(dim=-1, keepdim=True)
    return u, torch.cross(normal, u, dim=-1)


@dataclass
class Planes:
    """``P`` planes: mesh planes first, then mid-air planes.

    Attributes:
        origin: ``[P, 3]`` corner of the plane's bounding rectangle, metres (the texel grid starts here).
        u, v, normal: ``[P, 3]`` right-handed orthonormal frame; lights on the plane face ``normal``.
        extent: ``[P, 2]`` size of the bounding rectangle along ``u`` and ``v``, metres.
        midair: ``[P]`` bool, True for non-occluding mid-air planes.
    """

    origin: torch.Tensor
    u: torch.Tensor
    v: torch.Tensor
    normal: torch.Tensor
    extent: torch.Tensor
    midair: torch.Tensor

    def __len__(self) -> int:
        return self.origin.shape[0]

    def cat(self, other: "Planes") -> "Planes":
        return Planes(*(torch.cat([a, b]) for a, b in zip(self.fields(), other.fields())))

    def fields(self) -> tuple[torch.Tensor, ...]:
        return self.origin, self.u, self.v, self.normal, self.extent, self.midair

    def to(self, device) -> "Planes":
        return Planes(*(t.to(device) for t in self.fields()))


def _components(count: int, pairs: np.ndarray) -> np.ndarray:
    """Connected components of a graph on ``count`` nodes: ``[count]`` labels, each its smallest node."""
    labels = np.arange(count)
    if len(pairs) == 0:
        return labels
    a, b = pairs[:, 0], pairs[:, 1]
    while True:
        low = np.minimum(labels[a], labels[b])
        new = labels.copy()
        for nodes in (a, b, labels[a], labels[b]):  # hook nodes and their roots to the smaller label
            np.minimum.at(new, nodes, low)
        while not np.array_equal(new[new], new):  # pointer jumping
            new = new[new]
        if np.array_equal(new, labels):
            return labels
        labels = new


def _grow_regions(faces_in: np.ndarray, neighbours: dict, normals, centroids, vertices, faces, cos_tol, dist_tol):
    """Splits one chained-but-curved component by region growing from seed faces (rare, slow path)."""
    labels = {}
    for seed in faces_in:
        if seed in labels:
            continue
        labels[seed] = seed
        n0, c0, stack = normals[seed], centroids[seed], [seed]
        while stack:
            f = stack.pop()
            for g in neighbours.get(f, ()):
                if g in labels or normals[g] @ n0 < cos_tol:
                    continue
                if np.abs((vertices[faces[g]] - c0) @ n0).max() > dist_tol:
                    continue
                labels[g] = seed
                stack.append(g)
    return labels


def _edge_neighbours(faces: np.ndarray, most: int = 8) -> np.ndarray:
    """``[E, 2]`` pairs of faces sharing an edge, an edge shared by more than two faces included (a wall
    written with both its sides: four faces on each edge; trimesh's face adjacency skips those)."""
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 3, 2), axis=2).reshape(-1, 2)
    owner = np.repeat(np.arange(len(faces)), 3)
    _, group = unique_rows(edges)
    order = np.argsort(group, kind="stable")
    group, owner = group[order], owner[order]
    starts = np.r_[0, np.nonzero(np.diff(group))[0] + 1]
    counts = np.diff(np.r_[starts, len(group)])
    pairs = []
    for k in range(2, most + 1):  # edges shared by k faces: every pair of them
        first = starts[counts == k]
        if len(first) == 0:
            continue
        for i in range(k):
            for j in range(i + 1, k):
                pairs.append(np.stack([owner[first + i], owner[first + j]], 1))
    pairs = np.concatenate(pairs) if pairs else np.zeros((0, 2), dtype=np.int64)
    return pairs[pairs[:, 0] != pairs[:, 1]]


def _normals_and_areas(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals ``[F', 3]`` of the non-degenerate triangles ``[F, 3, 3]`` and every area ``[F]``,
    computed as trimesh.triangles.normals and area do (the same floats, without importing trimesh)."""
    triangles = np.asarray(triangles, dtype=np.float64)
    vectors = triangles[:, 1:, :] - triangles[:, :2, :]
    crosses = np.cross(vectors[:, 0], vectors[:, 1])
    norm = np.sqrt(np.dot(crosses * crosses, [1.0, 1.0, 1.0]))
    valid = norm > np.finfo(np.float64).resolution * 100
    norm[valid] **= -1
    unit = crosses * norm.reshape((-1, 1))
    return unit[valid], np.sqrt((crosses ** 2).sum(axis=1)) / 2.0


def group_faces(vertices: np.ndarray, faces: np.ndarray, *, angle_tol_deg: float = 1.0,
                distance_tol: float = 1e-3) -> np.ndarray:
    """Groups faces into planes: connected through shared edges, normals within ``angle_tol_deg``, and
    every vertex within ``distance_tol`` metres of the plane. A lone triangle is its own plane.

    Args:
        vertices: ``[V, 3]`` metres; faces: ``[F, 3]`` vertex indices.

    Returns:
        ``[F]`` int64 plane index per face, numbered by first face (deterministic).
    """
    normals, areas = _normals_and_areas(vertices[faces])
    centroids = vertices[faces].mean(axis=1)
    # Shared edges are found on positions, not indices: STL and many OBJ files repeat vertices per face.
    _, merged = unique_rows(np.round(vertices / (0.1 * distance_tol)))
    merged_faces = merged.reshape(-1)[faces]
    pairs = _edge_neighbours(merged_faces)
    cos_tol = np.cos(np.radians(angle_tol_deg))
    if len(pairs):
        a, b = pairs[:, 0], pairs[:, 1]
        ok = (normals[a] * normals[b]).sum(1) >= cos_tol
        ok &= np.abs(((centroids[b] - centroids[a]) * normals[a]).sum(1)) <= distance_tol
        pairs = pairs[ok]
    labels = _components(len(faces), pairs)

    # Coplanarity is not transitive: check every component against its own mean plane.
    uniq, inverse = np.unique(labels, return_inverse=True)
    mean_n = np.zeros((len(uniq), 3))
    np.add.at(mean_n, inverse, normals * areas[:, None])
    mean_n /= np.maximum(np.linalg.norm(mean_n, axis=1, keepdims=True), 1e-300)
    mean_c = np.zeros((len(uniq), 3))
    np.add.at(mean_c, inverse, centroids * areas[:, None])
    mean_c /= np.maximum(np.bincount(inverse, weights=areas, minlength=len(uniq)), 1e-300)[:, None]
    dist = np.abs(((vertices[faces] - mean_c[inverse][:, None]) * mean_n[inverse][:, None]).sum(-1)).max(1)
    bad_face = ((normals * mean_n[inverse]).sum(1) < cos_tol) | (dist > distance_tol)
    bad = np.unique(inverse[bad_face])
    if len(bad):
        neighbours: dict[int, list[int]] = {}
        for x, y in pairs:
            neighbours.setdefault(int(x), []).append(int(y))
            neighbours.setdefault(int(y), []).append(int(x))
        for component in bad:
            members = np.nonzero(inverse == component)[0]
            for face, label in _grow_regions(members, neighbours, normals, centroids, vertices, faces,
                                             cos_tol, distance_tol).items():
                labels[face] = label
    _, first_index, renumbered = np.unique(labels, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first_index))  # number planes by their first face
    return order[renumbered].astype(np.int64)


def plane_frames(vertices: np.ndarray, faces: np.ndarray, face_plane: np.ndarray, up: np.ndarray) -> Planes:
    """Frame and bounding rectangle of every plane from its faces (area-weighted normal)."""
    count = int(face_plane.max()) + 1
    normals, areas = _normals_and_areas(vertices[faces])
    normal = np.zeros((count, 3))
    np.add.at(normal, face_plane, normals * areas[:, None])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    centre = np.zeros((count, 3))
    np.add.at(centre, face_plane, vertices[faces].mean(1) * areas[:, None])
    centre /= np.bincount(face_plane, weights=areas, minlength=count)[:, None]
    n64 = torch.from_numpy(normal)
    u, v = (t.numpy() for t in tangent_frame(n64, torch.from_numpy(up).double()))
    corners = vertices[faces]  # [F, 3, 3]
    cu = ((corners - centre[face_plane][:, None]) * u[face_plane][:, None]).sum(-1)
    cv = ((corners - centre[face_plane][:, None]) * v[face_plane][:, None]).sum(-1)
    lo = np.full((count, 2), np.inf)
    hi = np.full((count, 2), -np.inf)
    np.minimum.at(lo, face_plane, np.stack([cu.min(1), cv.min(1)], 1))
    np.maximum.at(hi, face_plane, np.stack([cu.max(1), cv.max(1)], 1))
    origin = centre + lo[:, :1] * u + lo[:, 1:] * v
    f32 = lambda a: torch.from_numpy(np.ascontiguousarray(a)).float()  # noqa: E731
    return Planes(origin=f32(origin), u=f32(u), v=f32(v), normal=f32(normal), extent=f32(hi - lo),
                  midair=torch.zeros(count, dtype=torch.bool))

"""Calculation grids as lighting tools lay them out: the points of a world-aligned lattice on a mesh's
faces (a samples target of the designer's own points, not of torchlight's texels)."""
from __future__ import annotations

import numpy as np


def surface_lattice(mesh, step: float, offset: float = 0.0, keep=None) -> tuple[np.ndarray, np.ndarray]:
    """The points ``offset + k·step`` (m, on each face's two axes that are not its normal's largest) on
    every face of ``mesh`` (``vertices``, ``faces``, ``face_normals``) that ``keep(centroid [3], normal
    [3])`` accepts (default: all): ``[M, 3]`` points, each on a shared edge once per facing, and their
    faces' normals ``[M, 3]``. An offset of 0 puts points on the joints of walls at lattice lines."""
    points, normals = [], []
    for face, n in zip(mesh.faces, mesh.face_normals):
        tri = mesh.vertices[face]
        if keep is not None and not keep(tri.mean(0), n):
            continue
        a, b = [i for i in range(3) if i != int(np.argmax(np.abs(n)))]
        flat = tri[:, [a, b]]
        lo, hi = flat.min(0), flat.max(0)
        ticks = [np.arange(np.ceil((lo[i] - offset) / step - 1e-9), np.floor((hi[i] - offset) / step + 1e-9) + 1) * step
                 + offset for i in range(2)]
        grid = np.stack(np.meshgrid(*ticks, indexing="ij"), -1).reshape(-1, 2)
        basis = np.array([flat[1] - flat[0], flat[2] - flat[0]]).T
        if len(grid) == 0 or abs(np.linalg.det(basis)) < 1e-12:
            continue
        lam = np.linalg.solve(basis, (grid - flat[0]).T).T
        lam = lam[(lam >= -1e-9).all(1) & (lam.sum(1) <= 1 + 1e-9)]
        points.append(tri[0] + lam[:, :1] * (tri[1] - tri[0]) + lam[:, 1:] * (tri[2] - tri[0]))
        normals.append(np.repeat(n[None], len(lam), 0))
    if not points:
        return np.zeros((0, 3)), np.zeros((0, 3))
    points, normals = np.concatenate(points), np.concatenate(normals)
    _, first = np.unique(np.round(np.concatenate([points, normals], 1), 6), axis=0, return_index=True)
    first = np.sort(first)
    return points[first], normals[first]

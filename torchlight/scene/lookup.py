"""Where a surface point lies in the scene: the plane it is on (told by its normal, on edges too), the mesh
face closest to it, and the face under each covered texel."""
from __future__ import annotations

import math

import numpy as np
import torch

from torchlight._open3d import o3d

PLANE_TOLERANCE = 2e-3  # m: how far off its plane a surface point may lie
FACING_COSINE = 0.99  # a point's normal within about 8 degrees of its plane's


def surface_plane(scene, points: torch.Tensor, normals: torch.Tensor, tolerance: float = PLANE_TOLERANCE,
                  chunk: int = 4096) -> torch.Tensor:
    """``[N]`` int64 the plane each surface point (``[N, 3]``, unit ``normals [N, 3]``) lies on, told by
    its normal: a plane facing the same way (within 8°) within ``tolerance`` m of it and whose bounding
    rectangle holds it (the nearest such, the first of equals); where none does, the plane of the nearest
    face. A point on an edge (the floor at the foot of a wall) belongs to the surface its normal says,
    not to whichever face is nearest."""
    p, pn = points.detach().cpu().double(), normals.detach().cpu().double()
    hit = scene.raycaster.compute_closest_points(o3d.core.Tensor(p.float().numpy()))
    nearest = scene.face_plane.cpu()[torch.from_numpy(hit["primitive_ids"].numpy().astype(np.int64))]
    # Most points lie on their nearest face's plane, and where no other plane's box of points it could
    # hold meets that plane's, no other plane can hold them: the search below is for the rest alone.
    out = nearest.clone()
    unsure = ~(_holds(scene.planes, nearest, p, pn, tolerance) & ~_rivalled(scene, tolerance)[nearest])
    if bool(unsure.any()):
        held = _nearest_holding_plane(scene.planes, p[unsure], pn[unsure], tolerance, chunk)
        out[unsure] = torch.where(held >= 0, held, nearest[unsure])
    return out.to(points.device)


def _frames(planes):
    return tuple(t.cpu().double() for t in (planes.origin, planes.u, planes.v, planes.normal, planes.extent))


def _holds(planes, k: torch.Tensor, p: torch.Tensor, pn: torch.Tensor, tolerance: float) -> torch.Tensor:
    """``[N]`` bool: plane ``k[n]`` holds point ``p[n]`` with normal ``pn[n]`` (float64; see
    :func:`surface_plane`)."""
    origin, u, v, n, extent = (t[k] for t in _frames(planes))
    rel = p - origin
    x, y, h = (rel * u).sum(-1), (rel * v).sum(-1), (rel * n).sum(-1)
    return ((pn * n).sum(-1) > FACING_COSINE) & ~planes.midair.cpu()[k] & (h.abs() < tolerance) \
        & (x > -tolerance) & (y > -tolerance) & (x < extent[:, 0] + tolerance) & (y < extent[:, 1] + tolerance)


def _rivalled(scene, tolerance: float) -> torch.Tensor:
    """``[P]`` bool: another plane could hold a point this plane holds (their normals within twice the
    8° of each other and the boxes of points they can hold overlapping), kept for the scene's planes."""
    cached = scene.__dict__.get("_rivalled")
    if cached is not None and cached[0] is scene.planes and cached[1] == tolerance:
        return cached[2]
    origin, u, v, n, extent = _frames(scene.planes)
    # The corners of the box of points each plane can hold, and the world box around them.
    xs = torch.stack([torch.full_like(extent[:, 0], -tolerance), extent[:, 0] + tolerance], 1)  # [P, 2]
    ys = torch.stack([torch.full_like(extent[:, 1], -tolerance), extent[:, 1] + tolerance], 1)
    hs = torch.tensor([-tolerance, tolerance], dtype=torch.float64)
    corners = (origin[:, None, None, None] + xs[:, :, None, None, None] * u[:, None, None, None]
               + ys[:, None, :, None, None] * v[:, None, None, None] + hs[None, None, None, :, None] * n[:, None, None, None])
    corners = corners.reshape(len(n), 8, 3)
    lo, hi = corners.amin(1) - tolerance, corners.amax(1) + tolerance
    solid = ~scene.planes.midair.cpu()
    both_facing = math.cos(2 * math.acos(FACING_COSINE)) - 1e-6
    rivalled = torch.zeros(len(n), dtype=torch.bool)
    for a in range(0, len(n), 1024):
        rows = torch.arange(a, min(a + 1024, len(n)))
        meet = ((lo[rows, None] <= hi[None]) & (lo[None] <= hi[rows, None])).all(-1) & ((n[rows] @ n.T) > both_facing)
        meet &= solid[None] & solid[rows, None]
        meet[torch.arange(len(rows)), rows] = False
        rivalled[rows] = meet.any(1)
    scene.__dict__["_rivalled"] = (scene.planes, tolerance, rivalled)
    return rivalled


def _nearest_holding_plane(planes, p: torch.Tensor, pn: torch.Tensor, tolerance: float, chunk: int) -> torch.Tensor:
    """``[N]`` int64 the nearest plane holding each point (the first of equals), -1 where none does."""
    origin, u, v, n, extent = _frames(planes)
    solid = ~planes.midair.cpu()
    out = torch.full((len(p),), -1, dtype=torch.int64)
    for a in range(0, len(p), chunk):
        # Only the planes facing the point's way can hold it: in a room most face elsewhere, so the
        # distances are taken for those (point, plane) pairs alone.
        i, k = torch.nonzero(((pn[a:a + chunk] @ n.T) > FACING_COSINE) & solid[None], as_tuple=True)  # by point, then plane
        rel = p[a + i] - origin[k]
        x, y, h = (rel * u[k]).sum(-1), (rel * v[k]).sum(-1), (rel * n[k]).sum(-1)
        fits = (h.abs() < tolerance) & (x > -tolerance) & (y > -tolerance) & (x < extent[k, 0] + tolerance) \
            & (y < extent[k, 1] + tolerance)
        i, k, score = i[fits], k[fits], h.abs()[fits]
        # Per point the nearest such plane; of planes equally near, the first.
        nearest = score.new_full((len(p[a:a + chunk]),), float("inf")).scatter_reduce(0, i, score, "amin")
        tie = score == nearest[i]
        first = i.new_full(nearest.shape, len(n)).scatter_reduce(0, i[tie], k[tie], "amin")
        out[a:a + chunk] = torch.where(first < len(n), first, torch.full_like(first, -1))
    return out


def closest_faces(points: torch.Tensor, raycaster, face_ids: torch.Tensor | None = None):
    """The mesh face closest to each of ``points [N, 3]`` (among ``raycaster``'s triangles; ``face_ids``
    maps their indices to the mesh's) and the barycentric (u, v) there: ``[N]`` int64, ``[N, 2]``."""
    q = o3d.core.Tensor(np.ascontiguousarray(points.detach().float().cpu().numpy()))
    hit = raycaster.compute_closest_points(q)
    face = torch.from_numpy(hit["primitive_ids"].numpy().astype(np.int64))
    return (face if face_ids is None else face_ids[face]), torch.from_numpy(hit["primitive_uvs"].numpy())


def faces_on_planes(scene, points: torch.Tensor, plane: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The face of plane ``plane [N]`` closest to each of ``points [N, 3]`` and the barycentric (u, v)
    there: ``[N]`` int64, ``[N, 2]``. A point on an edge where planes meet (a wall standing on the floor)
    is looked up among its own plane's faces, not whichever is nearest."""
    points, plane = points.detach().cpu(), plane.cpu()
    face, uv = closest_faces(points, scene.raycaster)
    for p in torch.unique(plane[scene.face_plane[face] != plane]).tolist():
        redo = (plane == p) & (scene.face_plane[face] != plane)
        ids = torch.nonzero(scene.face_plane == p)[:, 0]
        if len(ids) == 0:  # a mid-air plane: no face of its own (its texels are no surface)
            continue
        own = o3d.t.geometry.RaycastingScene()
        own.add_triangles(o3d.core.Tensor(scene.mesh.vertices.astype(np.float32)),
                          o3d.core.Tensor(scene.mesh.faces[ids.numpy()].astype(np.uint32)))
        face[redo], uv[redo] = closest_faces(points[redo], own, ids)
    return face, uv


def texel_faces(scene) -> tuple[torch.Tensor, torch.Tensor]:
    """The mesh face under each covered texel centre (order of ``scene.texel_points()``) and the
    barycentric (u, v) of the centre on it: ``[N]`` int64, ``[N, 2]``. A centre on an edge where
    another plane meets this one (a wall standing on the floor) is looked up among its own plane's
    faces only. Cached on the scene."""
    cached = getattr(scene, "_texel_faces", None)
    if cached is not None:
        return cached
    rc, centre, _ = scene.texel_points()
    centre = centre.cpu()

    face, uv = faces_on_planes(scene, centre, scene.atlas.texel_plane[rc[:, 0], rc[:, 1]].cpu())
    scene._texel_faces = (face, uv)
    return face, uv

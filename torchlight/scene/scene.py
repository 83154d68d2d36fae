"""Scene: the mesh, its planes and texel atlas, mid-air planes, and the open3d occluder scene."""
from __future__ import annotations

import dataclasses

import numpy as np
import torch

from torchlight._open3d import o3d
from torchlight.scene.atlas import build_atlas
from torchlight.errors import TorchlightError
from torchlight.scene.mesh import MeshData, load_mesh
from torchlight.scene.orient import NORMAL_MODES, face_the_room
from torchlight.units import metres_per, scale_hint
from torchlight.scene.planes import Planes, group_faces, plane_frames, up_vector
from torchlight.scene.rows import unique_rows


class Scene:
    """A room ready for lighting: planes, atlas and occluders.

    Build one with :meth:`Scene.from_mesh`. Mesh planes come first (``0 .. num_mesh_planes - 1``), then
    mid-air planes, which get atlas texels but never block rays.

    Attributes:
        mesh: the mesh as read (input vertex order kept, degenerate faces dropped).
        face_plane: ``[F]`` int64 plane of each kept face.
        planes: all planes' frames and extents (on ``device``).
        atlas: the texel atlas (on ``device``).
        up: ``[3]`` float64 world up axis.
        raycaster: open3d ``RaycastingScene`` of the mesh's faces (the occluders), on the CPU;
            its primitive ids are face indices of ``mesh.faces``.
        orientation: which faces were turned to face the room (:mod:`torchlight.scene.orient`).
        scale_hint: a sentence suggesting another unit when the scene's size is implausible, or None.
    """

    def __init__(self, mesh: MeshData, *, texel: float = 0.1, gutter: int = 2, up: str = "z",
                 angle_tol_deg: float = 1.0, distance_tol: float = 1e-3, normals: str = "auto", device="cpu"):
        if not (isinstance(texel, (int, float)) and np.isfinite(texel) and texel > 0):
            raise TorchlightError(f"texel must be a positive size in metres, got {texel!r}")
        if not (isinstance(gutter, int) and gutter >= 1):
            raise TorchlightError(f"gutter must be a positive number of texels, got {gutter!r}")
        if normals not in NORMAL_MODES:
            raise TorchlightError(f"normals {normals!r}: expected one of {', '.join(NORMAL_MODES)}")
        self.orientation = face_the_room(mesh.vertices, mesh.faces, normals)
        if self.orientation.turned.any():  # the turned faces, as read too (results are written with them)
            input_faces = mesh.input_faces.copy()
            input_faces[mesh.face_index] = self.orientation.faces
            mesh = dataclasses.replace(mesh, faces=self.orientation.faces, input_faces=input_faces)
        self.mesh = mesh
        self.up = up_vector(up)
        self.texel, self.gutter = float(texel), gutter
        self.device = torch.device(device)
        self.bounds = np.stack([mesh.vertices[mesh.faces].reshape(-1, 3).min(0),
                                mesh.vertices[mesh.faces].reshape(-1, 3).max(0)])
        diagonal = float(np.linalg.norm(self.bounds[1] - self.bounds[0]))
        self.scale_hint = scale_hint(diagonal / metres_per(mesh.unit), mesh.unit)
        if texel > diagonal:
            raise TorchlightError(f"texel {texel} m is larger than the whole scene (diagonal {diagonal:.3g} m)"
                                  + (f"; {self.scale_hint}" if self.scale_hint else ""))
        face_plane = group_faces(mesh.vertices, mesh.faces, angle_tol_deg=angle_tol_deg, distance_tol=distance_tol)
        self.face_plane = torch.from_numpy(face_plane)
        self.num_mesh_planes = int(face_plane.max()) + 1
        self._mesh_planes = plane_frames(mesh.vertices, mesh.faces, face_plane, self.up)
        order = np.argsort(face_plane, kind="stable")
        tris = torch.from_numpy(mesh.vertices[mesh.faces[order]])
        counts = np.bincount(face_plane, minlength=self.num_mesh_planes).tolist()
        self._plane_triangles = list(torch.split(tris, counts))
        self._midair = Planes(*(t[:0] for t in self._mesh_planes.fields()))
        self._midair_triangles: list[torch.Tensor] = []
        self.midair_stacks: list[list[int]] = []  # plane indices of each stack, bottom to top
        self.raycaster = o3d.t.geometry.RaycastingScene()
        self.raycaster.add_triangles(o3d.core.Tensor(mesh.vertices.astype(np.float32)),
                                     o3d.core.Tensor(mesh.faces.astype(np.uint32)))
        try:
            self._rebuild()
        except TorchlightError as error:  # an atlas too large for memory: often a mesh in millimetres
            hint = self.scale_hint or "is the mesh in other units than metres? (--unit)"
            raise TorchlightError(f"{error}; {hint}") from None

    @classmethod
    def from_mesh(cls, source, texel: float = 0.1, unit: str = "m", **kwargs) -> "Scene":
        """Scene from a mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or a ``trimesh.Trimesh``.

        Args:
            source: path or ``trimesh.Trimesh``.
            texel: atlas texel size, metres (default 0.1).
            unit: the unit of the mesh's coordinates: ``mm cm m in ft`` (default ``m``).
            **kwargs: ``gutter`` (texels, default 2), ``up`` (``"z"``), ``angle_tol_deg`` (1.0) and
                ``distance_tol`` (metres, 1e-3) for plane grouping, ``normals`` (``auto``: faces turned
                to face the room where that can be told, ``keep``, ``flip``), ``device``.
        """
        return cls(load_mesh(source, unit=unit), texel=texel, **kwargs)

    # -- planes -----------------------------------------------------------------------------------------
    @property
    def num_planes(self) -> int:
        return len(self.planes)

    def add_midair_plane(self, height: float) -> int:
        """Adds a horizontal non-occluding plane at ``height`` (metres, along ``up``) over the scene's
        footprint, facing down (lights on it shine down). Returns its plane index."""
        lo, hi = self.bounds
        axis = int(np.argmax(self.up))
        if not (np.isfinite(height) and lo[axis] < height < hi[axis]):
            raise TorchlightError(f"mid-air plane at height {height} m is outside the scene "
                                  f"(its {'xyz'[axis]} range is {lo[axis]:.3g} .. {hi[axis]:.3g} m)")
        a, b = [k for k in range(3) if k != axis]
        corner = lo.copy()
        corner[axis] = height
        edge_a, edge_b = np.zeros(3), np.zeros(3)
        edge_a[a], edge_b[b] = hi[a] - lo[a], hi[b] - lo[b]
        # Order the edges so that edge_a x edge_b points down.
        if np.dot(np.cross(edge_a, edge_b), self.up) > 0:
            edge_a, edge_b = edge_b, edge_a
        return self.add_midair_rectangle(corner, edge_a, edge_b)

    def add_midair_stack(self, bottom: float, top: float, step: float) -> list[int]:
        """Adds a stack of mid-air planes (:meth:`add_midair_plane`) from ``bottom`` to ``top`` every
        ``step`` metres: a voting volume in which a pendant's height is where its cluster is in focus
        (paper §4.3, Fig. 5). Returns the planes' indices, bottom to top."""
        values = (bottom, top, step)
        if not all(isinstance(v, (int, float)) and np.isfinite(v) for v in values) or step <= 0 or top <= bottom:
            raise TorchlightError(f"mid-air stack {bottom}:{top}:{step}: expected BOTTOM < TOP and STEP > 0, in metres")
        count = int(np.floor((top - bottom) / step + 1e-6)) + 1
        if count < 2 or count > 256:
            raise TorchlightError(f"mid-air stack {bottom}:{top}:{step}: {count} planes; expected 2 to 256")
        lo, hi = self.bounds
        axis = int(np.argmax(self.up))
        heights = bottom + step * np.arange(count)
        if not (lo[axis] < heights[0] and heights[-1] < hi[axis]):
            raise TorchlightError(f"mid-air stack {bottom}:{top}:{step} reaches outside the scene (its "
                                  f"{'xyz'[axis]} range is {lo[axis]:.3g} .. {hi[axis]:.3g} m, ends excluded)")
        indices = [self.add_midair_plane(float(h)) for h in heights]
        self.midair_stacks.append(indices)
        return indices

    def stack_of(self, plane: int) -> list[int] | None:
        """The stack plane ``plane`` belongs to (its planes, bottom to top), or None."""
        for stack in self.midair_stacks:
            if plane in stack:
                return stack
        return None

    def add_midair_rectangle(self, corner, edge_u, edge_v) -> int:
        """Adds the non-occluding rectangle ``corner + s·edge_u + t·edge_v`` (s, t in [0, 1]); its normal
        (the side lights face) is ``edge_u x edge_v``. Returns its plane index."""
        corner, edge_u, edge_v = (np.asarray(x, dtype=np.float64).reshape(3) for x in (corner, edge_u, edge_v))
        if not np.isfinite(np.stack([corner, edge_u, edge_v])).all():
            raise TorchlightError("mid-air rectangle: corner and edges must be finite 3-vectors")
        normal = np.cross(edge_u, edge_v)
        if np.linalg.norm(normal) < 1e-9:
            raise TorchlightError("mid-air rectangle: its edges are parallel or zero")
        lo, hi = self.bounds
        centre = corner + 0.5 * (edge_u + edge_v)
        if not ((centre > lo - 1e-9) & (centre < hi + 1e-9)).all():
            raise TorchlightError(f"mid-air rectangle centred at {centre.round(3).tolist()} is outside the scene "
                                  f"bounds {lo.round(3).tolist()} .. {hi.round(3).tolist()}")
        quad = np.stack([corner, corner + edge_u, corner + edge_u + edge_v, corner + edge_v])
        tris = torch.from_numpy(quad[[[0, 1, 2], [0, 2, 3]]])
        frame = plane_frames(quad, np.array([[0, 1, 2], [0, 2, 3]]), np.zeros(2, dtype=np.int64), self.up)
        frame.midair[:] = True
        self._midair = self._midair.cat(frame)
        self._midair_triangles.append(tris)
        self._rebuild()
        return self.num_planes - 1

    def _rebuild(self) -> None:
        planes = self._mesh_planes.cat(self._midair)
        atlas = build_atlas(planes, self._plane_triangles + self._midair_triangles, self.texel, self.gutter)
        self.planes, self.atlas = planes.to(self.device), atlas.to(self.device)

    def to(self, device) -> "Scene":
        """Moves planes and atlas to ``device`` (raycasting stays on the CPU); returns self."""
        self.device = torch.device(device)
        self.planes, self.atlas = self.planes.to(self.device), self.atlas.to(self.device)
        return self

    # -- named parts and heights ------------------------------------------------------------------------
    @property
    def floor_height(self) -> float:
        """The floor's height along the up axis: the scene's lowest point, m."""
        return float(self.bounds[0] @ self.up)

    def part_faces(self, name: str) -> np.ndarray:
        """``[F]`` bool: the kept faces of part ``name`` (an OBJ object or group, a glTF node or mesh), or
        ``PROPERTY=VALUE``: the faces whose PLY face property equals the number."""
        mesh = self.mesh
        if name in mesh.parts:
            return mesh.parts[name]
        if "=" in name:
            prop, _, value = name.partition("=")
            if prop in mesh.face_properties:
                try:
                    wanted = float(value)
                except ValueError:
                    raise TorchlightError(f"part {name!r}: {value!r} is not a number (face property {prop!r} holds "
                                          "numbers)") from None
                return mesh.face_properties[prop][mesh.face_index] == wanted
        parts = ", ".join(sorted(mesh.parts)[:20]) or "none"
        props = ", ".join(sorted(mesh.face_properties)) or "none"
        raise TorchlightError(f"{mesh.source}: no part named {name!r} (parts: {parts}; face properties for "
                              f"PROPERTY=VALUE: {props})")

    # -- surface samples --------------------------------------------------------------------------------
    def subdivided(self, max_edge: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The mesh's kept faces split until no edge is longer than ``max_edge`` m (default: the texel),
        each plane with vertices of its own: ``(vertices [V', 3], faces [F', 3], parent [F'])``, the input
        vertices first in their order (each for the first plane that uses it; a corner shared by planes
        is repeated after them for the others), ``parent`` the index (into ``mesh.faces``) of the face
        each new face lies in. Per-vertex results on it follow the light across every surface, and each
        surface keeps its own at edges and corners."""
        import trimesh

        vertices, faces, parent = trimesh.remesh.subdivide_to_size(
            self.mesh.vertices, self.mesh.faces, max_edge=max_edge or self.texel, max_iter=12, return_index=True)
        faces, parent = np.asarray(faces, dtype=np.int64), np.asarray(parent, dtype=np.int64)
        plane = self.face_plane.numpy()[parent]
        # One vertex per (vertex, plane): the first plane's keeps the vertex's index, the others get new ones.
        corner_vertex, corner_plane = faces.reshape(-1), np.repeat(plane, 3)
        pairs, pair_of_corner = unique_rows(np.stack([corner_vertex, corner_plane], 1))
        first = np.r_[True, pairs[1:, 0] != pairs[:-1, 0]]  # pairs are sorted by vertex, then plane
        index = np.where(first, pairs[:, 0], len(vertices) + np.cumsum(~first) - 1)
        vertices = np.concatenate([np.asarray(vertices), np.asarray(vertices)[pairs[~first, 0]]])
        return vertices, index[pair_of_corner.reshape(-1)].reshape(-1, 3), parent

    def texel_points(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Covered texels as surface samples: ``(rows_cols [N, 2], centres [N, 3], normals [N, 3])``."""
        rc = torch.nonzero(self.atlas.mask)
        return rc, self.atlas.centre[rc[:, 0], rc[:, 1]], self.atlas.normal[rc[:, 0], rc[:, 1]]

    def __repr__(self) -> str:
        h, w = self.atlas.size
        return (f"Scene({len(self.mesh.faces)} faces, {self.num_mesh_planes} planes + "
                f"{self.num_planes - self.num_mesh_planes} mid-air, atlas {h}x{w} at {self.texel} m, {self.mesh.source})")

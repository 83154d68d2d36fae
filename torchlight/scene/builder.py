"""Meshes built in code: grid-tessellated quads and boxes, each face in named parts (the built-in scenes,
tests)."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from torchlight.scene.mesh import MeshData, mesh_data

if TYPE_CHECKING:
    import trimesh


class MeshBuilder:
    """Accumulates grid-tessellated quads and boxes into one indexed mesh, each face in a named part."""

    def __init__(self):
        self.vertices: list[np.ndarray] = []
        self.faces: list[np.ndarray] = []
        self.face_parts: list[tuple[str, ...]] = []
        self.count = 0

    def quad(self, corner, edge_u, edge_v, cell: float | None = None, part: str | tuple[str, ...] = ()) -> None:
        """Rectangle ``corner + s·edge_u + t·edge_v``, front side ``edge_u x edge_v``, split into cells of
        at most ``cell`` metres (one cell if None), its faces in ``part`` (a name or several)."""
        corner, edge_u, edge_v = (np.asarray(x, dtype=np.float64) for x in (corner, edge_u, edge_v))
        nu = max(1, math.ceil(np.linalg.norm(edge_u) / cell - 1e-9)) if cell else 1
        nv = max(1, math.ceil(np.linalg.norm(edge_v) / cell - 1e-9)) if cell else 1
        s, t = np.meshgrid(np.linspace(0, 1, nu + 1), np.linspace(0, 1, nv + 1), indexing="ij")
        self.vertices.append((corner + s[..., None] * edge_u + t[..., None] * edge_v).reshape(-1, 3))
        idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1) + self.count
        a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
        self.faces.append(np.stack([np.stack([a, b, c], -1), np.stack([a, c, d], -1)], -2).reshape(-1, 3))
        self.face_parts += [(part,) if isinstance(part, str) else tuple(part)] * len(self.faces[-1])
        self.count += (nu + 1) * (nv + 1)

    def box(self, lo, hi, cell: float | None = None, inward: bool = False, skip: tuple[str, ...] = (),
            part: str = "", sides: dict | None = None) -> None:
        """Axis-aligned box; faces point out (or in, for a room shell). ``skip`` names faces to leave out
        (``"-x" "+x" "-y" "+y" "-z" "+z"``); its faces are in ``part`` and a side named in ``sides`` in
        that part too (a room's floor and ceiling, a desk's top)."""
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        size = hi - lo
        ex, ey, ez = np.diag(size)
        sides_of = {  # outward-facing (corner, edge_u, edge_v) with edge_u x edge_v pointing out
            "-x": (lo, ez, ey), "+x": (lo + ex, ey, ez),
            "-y": (lo, ex, ez), "+y": (lo + ey, ez, ex),
            "-z": (lo, ey, ex), "+z": (lo + ez, ex, ey),
        }
        named = sides or {}
        for name, (corner, eu, ev) in sides_of.items():
            if name in skip:
                continue
            side_part = tuple(n for n in (part, named.get(name, "")) if n)
            self.quad(corner, ev, eu, cell, side_part) if inward else self.quad(corner, eu, ev, cell, side_part)

    def parts(self) -> dict[str, np.ndarray]:
        """Every named part: name -> ``[F]`` bool over the faces in the order they were added."""
        names = dict.fromkeys(n for parts in self.face_parts for n in parts)
        return {name: np.array([name in parts for parts in self.face_parts]) for name in names}

    def data(self, source: str = "<built>") -> MeshData:
        """The mesh as :func:`torchlight.scene.mesh.load_mesh` reads one, ``source`` naming it in
        messages (built without importing trimesh, which takes half a second)."""
        return mesh_data(source, np.concatenate(self.vertices), np.concatenate(self.faces), parts=self.parts())

    def build(self) -> trimesh.Trimesh:
        """The mesh as a ``trimesh.Trimesh``; ``metadata["parts"]`` holds every named part as ``[F]`` bool
        (read by :func:`torchlight.scene.mesh.load_mesh`)."""
        import trimesh  # noqa: PLC0415  (only for whoever asks for one)

        mesh = trimesh.Trimesh(np.concatenate(self.vertices), np.concatenate(self.faces), process=False)
        mesh.metadata["parts"] = self.parts()
        return mesh


# A room shell's parts: "room" (all of it), "floor", "ceiling" and "walls".
ROOM_SHELL = {"part": "room", "sides": {"-z": "floor", "+z": "ceiling", "-x": "walls", "+x": "walls", "-y": "walls",
                                        "+y": "walls"}}

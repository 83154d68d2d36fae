"""Built-in scenes with known standard lights, all deterministic.

- ``room``: a plain 6 × 4 × 3 m room, two ceiling lights.
- ``office``: an 8 × 6 × 3 m office with four desks and a partition wall (occlusion), five lights.
- ``dining``, ``gallery``, ``corridor``: a dining room with pendants, a gallery with display panels, a
  corridor with door frames.
- ``teaser`` and ``floor``: generated at the paper's scale (§5.2): about 14,600 triangles on about 517
  planes, and about 46,000 triangles on about 649 planes (a building floor with 20 lights, its Fig. 8).

Walls, floors and ceilings are tessellated on a grid, as CAD exports are; furniture faces point out and
room shells point in, so every surface's normal faces the room.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.scene.builder import ROOM_SHELL, MeshBuilder
from torchlight.scene.mesh import MeshData, mesh_data

if TYPE_CHECKING:
    import trimesh


@dataclass
class BuiltinScene:
    """A built-in scene: its mesh as read (``data``, what ``Scene.from_mesh`` takes), the lights that
    light it, and a line describing it. ``mesh`` is the same mesh as a ``trimesh.Trimesh``, made when
    first asked for (importing trimesh takes half a second the command line need not spend)."""

    name: str
    data: MeshData
    lights: Lights
    description: str

    @cached_property
    def mesh(self) -> trimesh.Trimesh:
        """The mesh as a ``trimesh.Trimesh`` (``metadata["parts"]``: its named parts, ``[F]`` bool)."""
        import trimesh  # noqa: PLC0415

        mesh = trimesh.Trimesh(self.data.vertices, self.data.input_faces, process=False)
        mesh.metadata["parts"] = self.data.input_parts()
        return mesh


def _ceiling_lights(xy, height: float, power=100.0, size: float = 0.2) -> Lights:
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    pos = np.concatenate([xy, np.full((len(xy), 1), height)], 1)
    return Lights.create(pos, [0.0, 0.0, -1.0], power, size)


def _cat(*lights: Lights) -> Lights:
    import torch

    return Lights(*(torch.cat([getattr(x, f) for x in lights]) for f in ("position", "normal", "power", "size")))


def room(width: float = 6.0, depth: float = 4.0, height: float = 3.0, cell: float = 0.5) -> BuiltinScene:
    """A plain box room (floor at z = 0) with two 100 W ceiling lights."""
    b = MeshBuilder()
    b.box([0, 0, 0], [width, depth, height], cell=cell, inward=True, **ROOM_SHELL)
    lights = _ceiling_lights([[width / 3, depth / 2], [2 * width / 3, depth / 2]], height)
    return BuiltinScene("room", b.data("builtin:room"), lights, f"plain {width:g} x {depth:g} x {height:g} m room, 2 ceiling lights")


def room_with_desk() -> BuiltinScene:
    """The plain room with a 1.6 × 1.0 × 0.75 m desk under its two lights (an occluder)."""
    built = room()
    room_faces = built.data.input_faces
    desk = MeshBuilder()
    desk.box([2.2, 1.5, 0.0], [3.8, 2.5, 0.75])  # six sides, outward
    vertices = np.concatenate([built.data.vertices, np.concatenate(desk.vertices)])
    faces = np.concatenate([room_faces, np.concatenate(desk.faces) + len(built.data.vertices)])
    parts = {name: np.concatenate([kept, np.zeros(len(faces) - len(room_faces), dtype=bool)])
             for name, kept in built.data.input_parts().items()}
    return BuiltinScene("room_with_desk", mesh_data("builtin:room_with_desk", vertices, faces, parts=parts), built.lights,
                        "plain 6 x 4 x 3 m room with a desk, 2 ceiling lights")


def office(cell: float = 0.5) -> BuiltinScene:
    """An 8 × 6 × 3 m office: four desks (two pairs of coplanar tops), a 2 m partition wall, five 100 W
    lights: four on the ceiling (two of them 1.2 m apart) and one on a wall."""
    w, d, h = 8.0, 6.0, 3.0
    b = MeshBuilder()
    b.box([0, 0, 0], [w, d, h], cell=cell, inward=True, **ROOM_SHELL)
    for x0, y0 in ((1.0, 1.0), (1.0, 4.2), (5.6, 1.0), (5.6, 4.2)):
        b.box([x0, y0, 0], [x0 + 1.6, y0 + 0.8, 0.75], cell=cell, skip=("-z",), part="desk", sides={"+z": "desk top"})
    b.box([4.45, 0.0, 0.0], [4.55, 3.6, 2.0], cell=cell, skip=("-z", "-y"), part="partition")
    lights = _cat(_ceiling_lights([[2.0, 2.0], [2.4, 4.6], [6.2, 1.8], [6.2, 3.0]], h),
                  Lights.create([[0.0, 3.0, 2.2]], [1.0, 0.0, 0.0], 100.0, 0.2))
    return BuiltinScene("office", b.data("builtin:office"), lights, "8 x 6 x 3 m office, 4 desks, partition wall, 5 lights")


def office_light_sets() -> dict[str, Lights]:
    """Known light sets for round trips in :func:`office`: 1, 4 and 8 lights of 100 W on the ceiling and
    on walls, some closer than 1.5 m to each other, 3 pendants 0.7 m below the ceiling, 1.2 m apart
    (for a mid-air plane at 2.3 m), and lights of different power: 50, 100 and 200 W ("mixed powers"),
    and six of them, two on walls ("6 mixed powers")."""
    walls = lambda pos, normals: Lights.create(pos, normals, 100.0, 0.2)  # noqa: E731
    return {
        "1 light": _ceiling_lights([[2.3, 2.1]], 3.0),
        "4 lights": _cat(_ceiling_lights([[1.5, 1.5], [2.7, 1.5], [6.5, 4.0]], 3.0),
                         walls([[8.0, 2.0, 2.0]], [-1.0, 0.0, 0.0])),
        "8 lights": _cat(_ceiling_lights([[1.2, 1.2], [2.4, 1.4], [1.8, 4.8], [3.0, 4.6], [6.0, 1.5], [7.0, 4.5]], 3.0),
                         walls([[0.0, 3.0, 2.2], [5.0, 6.0, 2.0]], [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])),
        "3 pendants": _ceiling_lights([[2.8, 3.0], [4.0, 3.0], [5.2, 3.0]], 2.3),
        "mixed powers": _ceiling_lights([[1.5, 1.5], [2.7, 4.6], [6.5, 3.0]], 3.0, power=[200.0, 50.0, 100.0]),
        "6 mixed powers": _cat(_ceiling_lights([[1.5, 1.5], [2.7, 1.8], [2.4, 4.6], [6.5, 3.0]], 3.0,
                                               power=[50.0, 200.0, 100.0, 200.0]),
                               Lights.create([[8.0, 2.0, 2.0], [0.0, 4.0, 2.2]], [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
                                             [100.0, 50.0], 0.2)),
    }


def building(rooms_x: int, rooms_y: int, room_size=(5.0, 4.0), height: float = 3.0, corridor: float = 2.0,
             furniture: int = 36, lights_per_room: int = 1, cell: float = 0.5, seed: int = 0) -> BuiltinScene:
    """A building floor: ``rooms_y`` rows of ``rooms_x`` rooms with corridors between the rows, walls with
    door gaps, ``furniture`` random boxes in all (spread over the rooms), ``lights_per_room`` ceiling lights.

    Deterministic for a given ``seed``. Walls are boxes 0.12 m thick; everything is tessellated with ``cell``.
    """
    rng = np.random.default_rng(seed)
    rw, rd = room_size
    t = 0.12
    width = rooms_x * rw
    depth = rooms_y * rd + (rooms_y - 1) * corridor
    b = MeshBuilder()
    b.box([0, 0, 0], [width, depth, height], cell=cell, inward=True, **ROOM_SHELL)
    lights_xy = []
    for j in range(rooms_y):
        y0 = j * (rd + corridor)
        # Wall between the room row and the corridor above it, with one door gap per room.
        if j + 1 < rooms_y:
            for i in range(rooms_x):
                x0 = i * rw
                door = x0 + 0.5 * rw
                b.box([x0 + t / 2, y0 + rd - t, 0], [door - 0.5, y0 + rd, height], cell=cell, skip=("-z", "+z"), part="inner walls")
                b.box([door + 0.5, y0 + rd - t, 0], [x0 + rw - t / 2, y0 + rd, height], cell=cell, skip=("-z", "+z"), part="inner walls")
        if j > 0:
            for i in range(rooms_x):
                x0 = i * rw
                door = x0 + 0.5 * rw
                b.box([x0 + t / 2, y0, 0], [door - 0.5, y0 + t, height], cell=cell, skip=("-z", "+z"), part="inner walls")
                b.box([door + 0.5, y0, 0], [x0 + rw - t / 2, y0 + t, height], cell=cell, skip=("-z", "+z"), part="inner walls")
        for i in range(rooms_x):
            x0 = i * rw
            room_index = j * rooms_x + i
            in_room = furniture // (rooms_x * rooms_y) + (room_index < furniture % (rooms_x * rooms_y))
            if i > 0:  # partition between neighbouring rooms
                b.box([x0 - t / 2, y0, 0], [x0 + t / 2, y0 + rd, height], cell=cell, skip=("-z", "+z"), part="inner walls")
            placed = 0
            while placed < in_room:  # desks, cabinets, shelves away from the walls
                sx, sy = rng.uniform(0.5, 1.6), rng.uniform(0.4, 0.9)
                sz = rng.choice([0.45, 0.75, 0.75, 1.1, 1.8])
                px = rng.uniform(x0 + 0.3, x0 + rw - 0.3 - sx)
                py = rng.uniform(y0 + 0.4, y0 + rd - 0.4 - sy)
                b.box([px, py, 0], [px + sx, py + sy, sz], cell=cell, skip=("-z",), part="furniture",
                      sides={"+z": "furniture top"})
                placed += 1
            for k in range(lights_per_room):
                fx = (k + 0.5) / lights_per_room
                lights_xy.append([x0 + rw * (0.25 + 0.5 * fx), y0 + rd * 0.5 + (0.6 if k % 2 else -0.6) * (lights_per_room > 1)])
    return BuiltinScene("building", b.data("builtin:building"), _ceiling_lights(lights_xy, height),
                        f"{rooms_x} x {rooms_y} rooms of {rw:g} x {rd:g} m, {len(lights_xy)} lights")


def dining() -> BuiltinScene:
    """A 6 × 5 × 3.2 m dining room: a 2.4 × 1.2 m table, three 100 W pendants 0.7 m below the ceiling
    (2.5 m), 1.2 m apart over it (the paper's Fig. 5 setting; locate them with a mid-air stack)."""
    b = MeshBuilder()
    b.box([0, 0, 0], [6.0, 5.0, 3.2], cell=0.5, inward=True, **ROOM_SHELL)
    b.box([1.8, 1.9, 0], [4.2, 3.1, 0.75], cell=0.5, skip=("-z",), part="table", sides={"+z": "table top"})
    lights = _ceiling_lights([[1.8, 2.5], [3.0, 2.5], [4.2, 2.5]], 2.5)
    return BuiltinScene("dining", b.data("builtin:dining"), lights, "6 x 5 x 3.2 m dining room, a table, 3 pendants at 2.5 m")


def gallery() -> BuiltinScene:
    """A 12 × 6 × 3.5 m gallery: bare walls to hang art on, two free-standing 2.2 m display panels, six
    100 W ceiling lights in two rows."""
    b = MeshBuilder()
    b.box([0, 0, 0], [12.0, 6.0, 3.5], cell=0.5, inward=True, **ROOM_SHELL)
    for x0 in (3.9, 7.9):
        b.box([x0, 2.4, 0.0], [x0 + 0.2, 3.6, 2.2], cell=0.5, skip=("-z",), part="panel")
    lights = _ceiling_lights([[x, y] for y in (1.5, 4.5) for x in (2.0, 6.0, 10.0)], 3.5)
    return BuiltinScene("gallery", b.data("builtin:gallery"), lights, "12 x 6 x 3.5 m gallery, two display panels, 6 lights")


def corridor() -> BuiltinScene:
    """A 16 × 2.2 × 2.6 m corridor with door recesses every 4 m on both sides, four 100 W ceiling lights."""
    b = MeshBuilder()
    w, d, h = 16.0, 2.2, 2.6
    b.box([0, 0, 0], [w, d, h], cell=0.5, inward=True, **ROOM_SHELL)
    for x0 in (2.0, 6.0, 10.0, 14.0):  # door frames: 0.1 m deep jambs standing out of the walls
        for y0, y1 in ((0.0, 0.1), (d - 0.1, d)):
            for xj in (x0 - 0.55, x0 + 0.45):
                b.box([xj, y0, 0.0], [xj + 0.1, y1, 2.1], cell=0.5, skip=("-z",), part="door frames")
    lights = _ceiling_lights([[x, d / 2] for x in (2.0, 6.0, 10.0, 14.0)], h)
    return BuiltinScene("corridor", b.data("builtin:corridor"), lights, "16 x 2.2 x 2.6 m corridor, door frames, 4 lights")


def partition() -> BuiltinScene:
    """An 8 × 5 × 3 m room with a free-standing 2 m partition (2.5 × 0.2 m) in its middle and four 100 W
    ceiling lights: the room interreflections are checked on against Radiance and a path tracer."""
    b = MeshBuilder()
    b.box([0, 0, 0], [8.0, 5.0, 3.0], cell=0.5, inward=True, **ROOM_SHELL)
    b.box([3.0, 2.4, 0.0], [5.5, 2.6, 2.0], cell=0.5, skip=("-z",), part="partition")
    lights = _ceiling_lights([[2.0, 1.25], [6.0, 1.25], [2.0, 3.75], [6.0, 3.75]], 3.0)
    return BuiltinScene("partition", b.data("builtin:partition"), lights, "8 x 5 x 3 m room, a free-standing partition, 4 lights")


def teaser() -> BuiltinScene:
    """Paper-scale scene like the paper's teaser: about 14,600 triangles on about 517 planes."""
    s = building(3, 2, room_size=(6.0, 5.0), furniture=90, lights_per_room=1, cell=0.47, seed=1)
    s.name, s.description, s.data.source = "teaser", "paper-scale teaser: " + s.description, "builtin:teaser"
    return s


def floor() -> BuiltinScene:
    """Paper-scale building floor like the paper's Fig. 8: about 46,000 triangles on about 649 planes, 20 lights."""
    s = building(5, 2, room_size=(7.0, 5.5), furniture=106, lights_per_room=2, cell=0.334, seed=2)
    s.name, s.description, s.data.source = "floor", "paper-scale building floor: " + s.description, "builtin:floor"
    return s


BUILTINS = {"room": room, "office": office, "dining": dining, "gallery": gallery, "corridor": corridor,
            "partition": partition, "teaser": teaser, "floor": floor}


def get(name: str) -> BuiltinScene:
    """A built-in scene by name (``room``, ``office``, ``dining``, ``gallery``, ``corridor``, ``teaser``,
    ``floor``)."""
    if name not in BUILTINS:
        raise TorchlightError(f"unknown built-in scene {name!r}; choose one of {', '.join(BUILTINS)}")
    return BUILTINS[name]()

"""Where luminaires may go: mount rules turned into a texel mask of the atlas (docs/guide/mounts.md).

Every real project has mounting surfaces: ceilings, walls above head height, pendants on a mid-air
plane. A light on the floor, on a desk or low on a wall is never a reasonable answer, so votes outside
the mount are masked before extraction and the refinement keeps lights on it.

Rules (``--mount RULE``, repeatable; their union is the mount):

- ``ceiling``: surfaces facing down (within 60° of straight down) at least ``CEILING_MIN_HEIGHT``
  above the floor (the scene's lowest point), so the underside of a table never counts;
- ``walls`` or ``walls:MIN_HEIGHT``: vertical surfaces (within 10°) from that height above the floor
  (default 1.8 m), on planes whose top meets a ceiling (room walls, not the sides of furniture). The
  height holds for the light's centre: only texels wholly above it are on the mount.

The heights are metres in every scene: a scale model is read in its unit with ``--unit``, and where
the default admits no place, :func:`make_mount` says so.
- ``plane:N``: plane N (as numbered in ``votes.png``); ``part:NAME``: a named part of the mesh (OBJ
  object or group, glTF node or mesh, or ``PROPERTY=VALUE`` of a PLY face property);
- ``midair``: the mid-air planes and stacks added to the scene;
- ``any``: every plane (the paper's behaviour).

The default is ``ceiling``, ``walls`` and ``midair``; for a manufacturer's luminaire ``ceiling`` and
``midair`` (its photometry is the product's as it hangs, axis down: on a wall, named with ``walls``, it
is turned to face the room).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from torchlight.errors import TorchlightError


class DefaultRules(tuple):
    """Mount rules that are a default, not the user's: one that holds nothing (no mid-air plane) is no error."""


DEFAULT_MOUNTS = DefaultRules(("ceiling", "walls", "midair"))
LUMINAIRE_MOUNTS = DefaultRules(("ceiling", "midair"))  # a product's: as its photometry hangs (walls when named)
WALL_MIN_HEIGHT = 1.8  # m above the floor: head height, as lighting designers mount wall luminaires
CEILING_MIN_HEIGHT = 1.8  # m: a downward face lower than this is furniture (a table's underside)
CEILING_COS = math.cos(math.radians(60))  # facing down within 60°: flat and sloped ceilings
WALL_SIN = math.sin(math.radians(10))  # vertical within 10°
WALL_TOP_GAP = 0.3  # m: a wall's top is this close to a ceiling


@dataclass
class Mount:
    """The texels that may hold a light.

    Attributes:
        rules: the rules it was made from.
        texels: ``[H, W]`` bool over the atlas (covered texels only).
        planes: ``[P]`` bool, planes with at least one mount texel.
    """

    rules: tuple[str, ...]
    texels: torch.Tensor
    planes: torch.Tensor

    def describe(self) -> str:
        return ", ".join(self.rules)

    def inset(self, scene, margin: float) -> "Mount":
        """This mount less the texels within ``margin`` m of their plane's edge (:class:`Region`): where a
        luminaire's centre may go so that it stays on its surface (:func:`footprint_margin`)."""
        if margin <= 0:
            return self
        texels = Region(scene, self.texels, margin).texels
        planes = torch.zeros_like(self.planes)
        planes[torch.unique(scene.atlas.texel_plane[texels]).to(planes.device)] = True
        return Mount(self.rules, texels, planes & self.planes)

    def keep_on(self, scene, position: torch.Tensor, plane: torch.Tensor, margin: float = 0.0) -> torch.Tensor:
        """``position [L, 3]`` of lights on ``plane [L]`` moved, where they left the mount, back onto it:
        ``[L, 3]`` (see :class:`Region`; ``margin``: half the lights' size)."""
        return Region(scene, self.texels, margin).project(position, plane)


class Region:
    """Texels that lights must stay on (a mount, or every covered texel), at least ``margin`` metres
    from their plane's edge (half a luminaire: its square stays on the plane, not in the wall beside
    it). :meth:`project` moves a light that is not on one of its plane's region texels to the nearest,
    within the plane (a light in a mid-air stack keeps its height: the slices share one footprint)."""

    def __init__(self, scene, texels: torch.Tensor, margin: float = 0.0):
        self.scene, atlas = scene, scene.atlas
        self.texel = atlas.texel
        steps = math.ceil(margin / atlas.texel - 1e-6)
        if steps > 0:  # planes sit apart in the atlas (gutters), so eroding the covered texels works per plane
            uncovered = (~atlas.mask).float()[None, None]
            near_edge = torch.nn.functional.max_pool2d(uncovered, 2 * steps + 1, stride=1, padding=steps)[0, 0] > 0
            inner = texels & ~near_edge
            # A plane too small to keep any texel keeps its texels as they are.
            lost = torch.unique(atlas.texel_plane[texels]).tolist()
            kept = set(torch.unique(atlas.texel_plane[inner]).tolist())
            for p in (p for p in lost if p not in kept):
                inner |= texels & (atlas.texel_plane == p)
            texels = inner
        self.texels = texels
        self.centres: dict[int, torch.Tensor] = {}
        plane_of, centre = atlas.texel_plane[texels], atlas.centre[texels]
        order = torch.argsort(plane_of, stable=True)
        plane_of, centre = plane_of[order], centre[order]
        planes, counts = torch.unique_consecutive(plane_of, return_counts=True)
        for p, c in zip(planes.tolist(), torch.split(centre, counts.tolist())):
            self.centres[p] = c

    def project(self, position: torch.Tensor, plane: torch.Tensor) -> torch.Tensor:
        """``position [L, 3]`` on ``plane [L]``, each on its plane's region: ``[L, 3]``."""
        planes = self.scene.planes
        out = position.clone()
        for k in range(len(position)):
            p = int(plane[k])
            centres = self.centres.get(p)
            if centres is None or self._on_region(position[k], p, self._near(position[k], p)):
                continue  # on a region texel (most lights are: only the few texels around it are looked at)
            offset = centres - position[k]
            du, dv = (offset @ planes.u[p]).abs(), (offset @ planes.v[p]).abs()
            nearest = offset[int((du.pow(2) + dv.pow(2)).argmin())]
            n = planes.normal[p]
            out[k] = position[k] + nearest - (nearest @ n) * n
        return out

    def _near(self, position: torch.Tensor, p: int) -> torch.Tensor:
        """The region texel centres ``[n, 3]`` of plane ``p`` within two texels of the one under ``position``
        (every centre within half a texel of it along u and v is among them)."""
        atlas, planes = self.scene.atlas, self.scene.planes
        x, y = atlas.plane_texels(planes, p, position.double())
        col, row = math.floor(float(x)), math.floor(float(y))
        rows, cols = (int(x) for x in atlas.shape[p])
        r0, c0 = (int(x) for x in atlas.offset[p])
        lo_r, hi_r, lo_c, hi_c = max(row - 2, 0), min(row + 3, rows), max(col - 2, 0), min(col + 3, cols)
        if lo_r >= hi_r or lo_c >= hi_c:
            return atlas.centre.new_zeros((0, 3))
        window = (slice(r0 + lo_r, r0 + hi_r), slice(c0 + lo_c, c0 + hi_c))
        return atlas.centre[window][self.texels[window]]

    def _on_region(self, position: torch.Tensor, p: int, centres: torch.Tensor) -> bool:
        """Whether ``position`` lies on one of ``centres``' texels (within half a texel along u and v)."""
        planes = self.scene.planes
        offset = centres - position
        du, dv = (offset @ planes.u[p]).abs(), (offset @ planes.v[p]).abs()
        return bool(((du <= 0.5 * self.texel + 1e-6) & (dv <= 0.5 * self.texel + 1e-6)).any())


def footprint_margin(light_size: float, luminaire=None) -> float:
    """Metres a light's centre keeps from its plane's edge so that the light stays on its surface (not in
    the wall or the ceiling beside it): half a square of edge ``light_size``, or half a luminaire's
    luminous opening (its longer side: the aim may turn it)."""
    if luminaire is None:
        return 0.5 * float(light_size)
    opening = luminaire.opening
    return 0.5 * max(float(opening.width), float(opening.length))


def texel_heights(scene) -> torch.Tensor:
    """``[H, W]`` every texel centre's height above the floor, m."""
    up = torch.as_tensor(scene.up, dtype=scene.atlas.centre.dtype, device=scene.atlas.centre.device)
    return scene.atlas.centre @ up - scene.floor_height


def texel_lowest(scene) -> torch.Tensor:
    """``[H, W]`` the height above the floor of every texel's lowest corner, m (on a wall, half a texel
    below its centre): a light anywhere on the texel is at least that high."""
    atlas, planes = scene.atlas, scene.planes
    up = torch.as_tensor(scene.up, dtype=atlas.centre.dtype, device=atlas.centre.device)
    p = atlas.texel_plane.clamp_min(0)
    half = 0.5 * atlas.texel * ((planes.u @ up).abs() + (planes.v @ up).abs())
    return texel_heights(scene) - half[p]


def scene_height(scene) -> float:
    """The scene's extent along its up axis, m."""
    lo, hi = scene.bounds
    return float((hi - lo) @ scene.up)


def _ceiling(scene) -> torch.Tensor:
    atlas = scene.atlas
    up = torch.as_tensor(scene.up, dtype=atlas.normal.dtype, device=atlas.normal.device)
    mesh_texel = atlas.mask & ~scene.planes.midair[atlas.texel_plane.clamp_min(0)]
    return mesh_texel & (atlas.normal @ up < -CEILING_COS) & (texel_heights(scene) >= CEILING_MIN_HEIGHT)


def nearest_distance(points: torch.Tensor, to: torch.Tensor) -> torch.Tensor:
    """``[N]`` the distance from each of ``points [N, 3]`` to the nearest of ``to [M, 3]``, m (a k-d tree:
    a building's wall rims against its ceiling texels are millions of pairs)."""
    import numpy as np  # noqa: PLC0415
    from torchlight._open3d import o3d  # noqa: PLC0415

    if len(points) == 0:
        return points.new_zeros(0)
    index = o3d.core.nns.NearestNeighborSearch(o3d.core.Tensor(np.ascontiguousarray(to.detach().float().cpu().numpy())))
    index.knn_index()
    _, d2 = index.knn_search(o3d.core.Tensor(np.ascontiguousarray(points.detach().float().cpu().numpy())), 1)
    return torch.from_numpy(d2.numpy()[:, 0]).to(points).sqrt()


def _vertical(scene) -> torch.Tensor:
    """``[H, W]`` covered texels of the mesh that are vertical (within 10°)."""
    atlas = scene.atlas
    up = torch.as_tensor(scene.up, dtype=atlas.normal.dtype, device=atlas.normal.device)
    return atlas.mask & ~scene.planes.midair[atlas.texel_plane.clamp_min(0)] & ((atlas.normal @ up).abs() < WALL_SIN)


def room_wall_planes(scene) -> torch.Tensor:
    """``[P]`` bool: vertical planes whose top meets a ceiling texel (the room's walls; the sides of
    furniture and low partitions stop short of it)."""
    atlas = scene.atlas
    vertical = _vertical(scene)
    ceiling = atlas.centre[_ceiling(scene)]
    if len(ceiling) == 0 or not bool(vertical.any()):
        return torch.zeros(scene.num_planes, dtype=torch.bool, device=vertical.device)
    # Per plane at once (a building has hundreds of wall planes): its top, its top row of texels (the
    # rim), and the ceiling it meets within the gap above the rim (and a texel or so aside).
    plane, h = atlas.texel_plane[vertical], texel_heights(scene)[vertical]
    top = torch.full((scene.num_planes,), -math.inf, dtype=h.dtype, device=h.device).scatter_reduce(0, plane, h, "amax")
    on_rim = h >= top[plane] - atlas.texel
    rim, rim_plane = atlas.centre[vertical][on_rim], plane[on_rim]
    gap = nearest_distance(rim, ceiling)
    nearest = torch.full_like(top, math.inf).scatter_reduce(0, rim_plane, gap, "amin")
    return nearest <= WALL_TOP_GAP + atlas.texel


def _walls(scene, min_height: float) -> torch.Tensor:
    """Vertical texels wholly above ``min_height``, on the room's walls (:func:`room_wall_planes`)."""
    walls = room_wall_planes(scene)[scene.atlas.texel_plane.clamp_min(0)]
    return _vertical(scene) & walls & (texel_lowest(scene) >= min_height - 1e-6)


def part_texels(scene, name: str) -> torch.Tensor:
    """``[H, W]`` bool: covered texels whose centre lies on a face of part ``name``."""
    from torchlight.scene.lookup import texel_faces

    faces = torch.from_numpy(scene.part_faces(name))
    rc, _, _ = scene.texel_points()
    face, _ = texel_faces(scene)
    out = torch.zeros(scene.atlas.size, dtype=torch.bool)
    out[rc[:, 0].cpu(), rc[:, 1].cpu()] = faces[face]
    return out.to(scene.device)


def _rule_texels(scene, rule: str) -> torch.Tensor:
    atlas = scene.atlas
    kind, _, arg = rule.partition(":")
    if kind == "ceiling" and not arg:
        return _ceiling(scene)
    if kind == "walls":
        try:
            height = float(arg) if arg else WALL_MIN_HEIGHT
        except ValueError:
            raise TorchlightError(f"--mount {rule!r}: expected walls or walls:MIN_HEIGHT in metres") from None
        if not math.isfinite(height):
            raise TorchlightError(f"--mount {rule!r}: expected a finite height in metres")
        return _walls(scene, height)
    if kind == "plane":
        try:
            plane = int(arg)
        except ValueError:
            raise TorchlightError(f"--mount {rule!r}: expected plane:N with N a plane index") from None
        if not 0 <= plane < scene.num_planes:
            raise TorchlightError(f"--mount {rule!r}: the scene has planes 0..{scene.num_planes - 1}")
        return atlas.mask & (atlas.texel_plane == plane)
    if kind == "part" and arg:
        return part_texels(scene, arg)
    if kind == "midair" and not arg:
        return atlas.mask & scene.planes.midair[atlas.texel_plane.clamp_min(0)] & (atlas.texel_plane >= 0)
    if kind == "any" and not arg:
        return atlas.mask.clone()
    raise TorchlightError(f"--mount {rule!r}: unknown rule; expected ceiling, walls[:MIN_HEIGHT], plane:N, part:NAME, "
                          "midair or any")


def make_mount(scene, rules=None) -> Mount:
    """The :class:`Mount` of ``rules`` (default :data:`DEFAULT_MOUNTS`) in ``scene``.

    Raises:
        TorchlightError: an unknown rule, or a rule given explicitly that holds no texel (``midair`` in
            the defaults may hold none when the scene has no mid-air plane); no mount texel at all.
    """
    explicit = rules is not None and len(rules) > 0 and not isinstance(rules, DefaultRules)
    rules = tuple(rules) if explicit else rules if isinstance(rules, DefaultRules) and rules else DEFAULT_MOUNTS
    texels = torch.zeros(scene.atlas.size, dtype=torch.bool, device=scene.device)
    for rule in rules:
        own = _rule_texels(scene, rule)
        if explicit and not bool(own.any()):
            raise TorchlightError(f"--mount {rule!r} holds no plane in this scene: nothing there can carry a light")
        texels |= own
    if not bool(texels.any()):
        if explicit:
            raise TorchlightError(f"no surface can carry a light: the mount ({', '.join(rules)}) holds no plane in this "
                                  "scene; name one with --mount (e.g. --mount any)")
        height = scene_height(scene)
        if "walls" not in rules:  # a luminaire's default
            raise TorchlightError(f"no surface can carry a light: the default mount of a luminaire (ceilings, mid-air "
                                  f"planes) holds no place in this scene, {height:.3g} m tall, which has no ceiling (no "
                                  f"surface facing down {CEILING_MIN_HEIGHT:g} m or more above the floor); name a mount "
                                  "with --mount (e.g. --mount walls, --mount part:NAME) or add mid-air planes (--midair Z)"
                                  + ("" if height >= CEILING_MIN_HEIGHT else "; if its coordinates are not metres give "
                                     "--unit (e.g. --unit mm)"))
        if height >= CEILING_MIN_HEIGHT:  # tall enough: it has no ceiling (an open top), so no room walls either
            raise TorchlightError(f"no surface can carry a light: the default mount (ceilings, and walls from "
                                  f"{WALL_MIN_HEIGHT:g} m where they meet a ceiling) holds no place in this scene, "
                                  f"{height:.3g} m tall, which has no ceiling (no surface facing down "
                                  f"{CEILING_MIN_HEIGHT:g} m or more above the floor); name a mount with --mount (e.g. "
                                  "--mount part:NAME, --mount plane:N, --mount any) or add mid-air planes (--midair Z)")
        raise TorchlightError(f"no surface can carry a light: the default mount (ceilings and walls from "
                              f"{CEILING_MIN_HEIGHT:g} m above the floor, mid-air planes) holds no place in this scene, "
                              f"{height:.3g} m tall; if its coordinates are not metres give --unit (e.g. "
                              "--unit mm), else name a mount with --mount (e.g. --mount any)")
    planes = torch.zeros(scene.num_planes, dtype=torch.bool, device=scene.device)
    planes[torch.unique(scene.atlas.texel_plane[texels])] = True
    return Mount(rules=rules, texels=texels, planes=planes)

"""What the studio works on: one scene, built once, and the light its lights give every mesh face.

The page paints and shows per mesh face. What a face achieves is the area-weighted mean of the direct
light (or the full simulation) at covered texels on it (at most ``TEXELS_PER_FACE``, spread over it,
standing for all of its area), and the report judges the same points, so the page's achieved and
difference views are the report's numbers per face. A face too small to hold a texel centre is
evaluated at its centroid instead (and counts in no report).

A light's light at every point is kept per light (position, normal, size), so an edit recomputes only
the light that changed: the "edit and see" budget (DESIGN.md, issue 13).
"""
from __future__ import annotations

import threading
from collections import OrderedDict

import numpy as np
import torch

from torchlight.errors import TorchlightError

CACHED_LIGHTS = 96  # per-light columns kept (a teaser column is ~0.5 MB)
# Texels a face is judged at: its mean and the report's quadrature. Every covered texel (133k on the
# teaser, 9 shadow rays per light each) made the view of a located set take 8.6 s there; four per face
# (faces of 0.5 m cells, 12 texels) keep the painted-area error within a few per cent of all texels'.
TEXELS_PER_FACE = 4
STUDIO_UNITS = "lux"  # the page paints lux; powers are lumens


class Workspace:
    """A scene (``source``: a mesh path, ``trimesh.Trimesh`` or read :class:`MeshData`; ``midair``: heights
    of mid-air planes, m; ``stacks``: ``(bottom, top, step)`` of mid-air stacks, m) with its evaluation
    points per face, its summary for the page, and a cache of per-light columns.

    Raises:
        TorchlightError: the mesh cannot be read, or a mid-air height lies outside the scene.
    """

    def __init__(self, source, name: str, midair: tuple[float, ...] = (), stacks: tuple = ()):
        from torchlight.intent.targets import texel_faces
        from torchlight.inverse.mounts import make_mount
        from torchlight.scene import Scene

        self.source, self.name = source, name
        self.midair, self.stacks = tuple(float(h) for h in midair), tuple(tuple(map(float, s)) for s in stacks)
        scene = Scene.from_mesh(source)
        for height in self.midair:
            scene.add_midair_plane(height)
        for bottom, top, step in self.stacks:
            scene.add_midair_stack(bottom, top, step)
        self.scene = scene
        mesh = scene.mesh
        faces = len(mesh.faces)
        # Covered surface texels (not mid-air: those are no surface) and the face under each.
        rc, centre, normal = scene.texel_points()
        surface = ~scene.planes.midair[scene.atlas.texel_plane[rc[:, 0], rc[:, 1]]]
        face, _ = texel_faces(scene)
        face = face[surface.cpu()]
        area = (scene.atlas.coverage[rc[:, 0], rc[:, 1]] * scene.atlas.texel ** 2).double().cpu()[surface.cpu()]
        keep, area = _spread(face, area, faces)
        self.rc = rc[surface][keep]
        self.texel_face = face[keep]
        self.texel_area = area
        centre, normal = centre[surface][keep], normal[surface][keep]
        # Faces without a texel: their centroid, with weight 1 for their own mean and none in reports.
        counted = torch.bincount(self.texel_face, minlength=faces) > 0
        bare = torch.nonzero(~counted)[:, 0]
        centroid = torch.from_numpy(mesh.vertices[mesh.faces[bare.numpy()]].mean(1)).to(centre)
        face_normal = torch.from_numpy(mesh.face_normals[bare.numpy()]).to(normal)
        self.points = torch.cat([centre, centroid])  # [M, 3]
        self.normals = torch.cat([normal, face_normal])
        self.point_face = torch.cat([self.texel_face, bare])
        weight = torch.cat([self.texel_area, torch.ones(len(bare), dtype=torch.float64)])
        self.point_weight = weight
        self.face_weight = torch.bincount(self.point_face, weights=weight, minlength=faces)
        self.texels = len(self.rc)
        self.columns: OrderedDict = OrderedDict()
        self._lock = threading.Lock()
        mount = make_mount(scene)
        self.summary = {
            "source": name, "faces": faces, "vertices": int(len(mesh.vertices)), "planes": scene.num_planes,
            "mesh_planes": scene.num_mesh_planes, "midair": list(self.midair),
            "stacks": [list(s) for s in self.stacks], "units": STUDIO_UNITS,
            "mount": mount.describe(), "mount_planes": [int(p) for p in mount.planes.nonzero()[:, 0].tolist()],
            "mount_faces": self._mount_faces(mount, rc[surface], face),
            "face_plane": [int(p) for p in scene.face_plane.tolist()],
            "face_area": [round(float(a), 6) for a in mesh.face_areas],
            "parts": {k: np.nonzero(v)[0].tolist() for k, v in mesh.parts.items()},
            "plane_heights": [round(float(h), 4) for h in self._plane_heights()],
            "bounds": [[float(x) for x in c] for c in scene.bounds]}

    @staticmethod
    def _mount_faces(mount, rc, face) -> list[int]:
        """The faces with a mount texel (``rc [N, 2]`` texels on ``face [N]``): where the CLI's rules
        (a wall from 1.8 m, not all of it) let a light go."""
        on = mount.texels[rc[:, 0], rc[:, 1]].cpu()
        return torch.unique(face[on]).tolist()

    def _plane_heights(self) -> list[float]:
        """Each plane's height above the floor at its origin, m (mid-air planes: their height)."""
        up = torch.as_tensor(self.scene.up, dtype=self.scene.planes.origin.dtype)
        return (self.scene.planes.origin.cpu() @ up - self.scene.floor_height).tolist()

    # -- light at the faces ---------------------------------------------------------------------------
    def _columns(self, lights) -> list[torch.Tensor]:
        """Per light, ``[M]`` float64: its direct irradiance per lumen (per W) at every point; those not
        cached are computed together (one visibility pass) and cached."""
        from torchlight.forward.direct import irradiance
        from torchlight.forward.lights import Lights

        # A luminaire's light depends on its aim too (one luminaire per studio: the kind needs no key).
        aims = lights.aims() if lights.luminaire is not None else torch.zeros_like(lights.position)
        keys = [tuple(round(float(x), 6) for x in (*lights.position[k], *lights.normal[k], lights.size[k], *aims[k]))
                for k in range(len(lights))]
        with self._lock:
            found = {key: self.columns[key] for key in keys if key in self.columns}
        missing = sorted({key for key in keys if key not in found})
        if missing:
            table = torch.tensor(missing, dtype=torch.float32)
            unit = Lights.create(table[:, :3], table[:, 3:6], 1.0, table[:, 6], luminaire=lights.luminaire,
                                 aim=table[:, 7:10] if lights.luminaire is not None else None)
            new = irradiance(self.points, self.normals, unit, scene=self.scene, per_light=True, progress=False)
            found.update({key: new[:, j].double().cpu() for j, key in enumerate(missing)})
        with self._lock:
            for key in keys:
                self.columns[key] = found[key]
                self.columns.move_to_end(key)
            while len(self.columns) > CACHED_LIGHTS:
                self.columns.popitem(last=False)
        return [found[key] for key in keys]

    def model(self, lights, bounces: int = 0, albedo: float = 0.7) -> torch.Tensor:
        """``[M]`` float64 lux at every point: the lights' direct light, or with ``bounces``
        interreflected bounces (forward radiosity at the texels; the bare faces' centroids direct)."""
        model = torch.zeros(len(self.points), dtype=torch.float64)
        for power, column in zip(lights.power.tolist(), self._columns(lights)):
            model += power * column
        if bounces and len(lights):
            from torchlight.forward.radiosity import simulate

            simulation = simulate(self.scene, lights, bounces=bounces, albedo=albedo, progress=False)
            total = simulation.at_texels(self.scene)[self.rc[:, 0], self.rc[:, 1]].double().cpu()
            model[:self.texels] = total
        return model

    def per_face(self, model: torch.Tensor) -> torch.Tensor:
        """``[F]`` float64: the weighted mean of ``model [M]`` over each face's points."""
        faces = len(self.face_weight)
        return torch.bincount(self.point_face, weights=self.point_weight * model, minlength=faces) / self.face_weight

    def report(self, intent, model: torch.Tensor, lights, gains=None):
        """The :class:`torchlight.intent.report.Report` of ``model [M]`` against the per-face ``intent``
        at the covered texels (as ``torchlight locate`` reports it)."""
        from torchlight.intent.report import make_report

        at_texels = intent.subset(self.texel_face)
        return make_report(at_texels, model[:self.texels], self.texel_area, lights, units=STUDIO_UNITS, gains=gains)

    def evaluate(self, intent, lights, bounces: int = 0, gains=None) -> dict:
        """What the page shows for ``lights``: ``achieved`` per face (lux) and the ``report``."""
        model = self.model(lights, bounces)
        out = {"achieved": [round(float(x), 3) for x in self.per_face(model)], "bounces": bounces}
        if intent is not None and bool(intent.painted.any()):
            out["report"] = self.report(intent, model, lights, gains).as_dict()
        return out


def _spread(face: torch.Tensor, area: torch.Tensor, faces: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Of texels on ``face [N]`` with ``area [N]`` (m²): every k-th of each face's (atlas order), at most
    ``TEXELS_PER_FACE`` a face, weighted to stand for the face's whole area. ``(keep [N] bool, area [K])``."""
    order = torch.argsort(face, stable=True)
    count = torch.bincount(face, minlength=faces)
    start = torch.cumsum(count, 0) - count
    rank = torch.empty_like(face)
    rank[order] = torch.arange(len(face)) - start[face[order]]
    step = torch.div(count + TEXELS_PER_FACE - 1, TEXELS_PER_FACE, rounding_mode="floor").clamp_min(1)
    keep = rank % step[face] == 0
    total = torch.bincount(face, weights=area, minlength=faces)
    kept = torch.bincount(face[keep], weights=area[keep], minlength=faces)
    return keep, area[keep] * (total / kept.clamp_min(1e-30))[face[keep]]


def check_midair(data, where: str) -> tuple[tuple[float, ...], tuple]:
    """``(heights, stacks)`` from the page's ``{"heights": [m, ...], "stacks": [[bottom, top, step], ...]}``."""
    number = lambda x: isinstance(x, (int, float)) and not isinstance(x, bool) and bool(np.isfinite(x))  # noqa: E731
    if not isinstance(data, dict) or set(data) - {"heights", "stacks"}:
        raise TorchlightError(f'{where}: expected {{"heights": [m, ...], "stacks": [[bottom, top, step], ...]}}')
    heights, stacks = data.get("heights", []), data.get("stacks", [])
    if not isinstance(heights, list) or not all(number(h) for h in heights) or len(heights) > 64:
        raise TorchlightError(f"{where}: heights: expected a list of at most 64 heights in metres")
    if not isinstance(stacks, list) or len(stacks) > 8 or not all(
            isinstance(s, list) and len(s) == 3 and all(number(x) for x in s) for s in stacks):
        raise TorchlightError(f"{where}: stacks: expected at most 8 [bottom, top, step] in metres")
    return tuple(float(h) for h in heights), tuple(tuple(float(x) for x in s) for s in stacks)

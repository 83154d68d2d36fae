"""What the studio works on: one scene, built once, and the light its lights give every mesh face.

The page paints and shows per mesh face. What a face achieves is the area-weighted mean of the direct
light (or the full simulation) at every covered texel on it, and the report judges those texels as
``torchlight locate`` does (:func:`torchlight.intent.report.surface_report`), so the page's achieved and
difference views are the report's numbers per face. A face too small to hold a texel centre is
evaluated at its centroid instead (and counts in no report). The achieved view is drawn with a value
per corner: the light at each (vertex, plane) pair, as the glTF export evaluates it.

A light's light at every point is kept per light (position, normal, size), so an edit recomputes only
the light that changed.
"""
from __future__ import annotations

import dataclasses
import threading

import numpy as np
import torch

from torchlight.errors import TorchlightError
from torchlight.studio.columns import ColumnCache

CACHED_LIGHTS = 96  # per-light columns kept (float32: an office column is 0.1 MB, a teaser's 0.6 MB)
STUDIO_UNITS = "lux"  # the page paints lux; powers are lumens


class Workspace:
    """A scene (``source``: a mesh path, ``trimesh.Trimesh`` or read :class:`MeshData`; ``midair``: heights
    of mid-air planes, m; ``stacks``: ``(bottom, top, step)`` of mid-air stacks, m) with its evaluation
    points, its summary for the page, and a cache of per-light columns.

    Raises:
        TorchlightError: the mesh cannot be read, or a mid-air height lies outside the scene.
    """

    def __init__(self, source, name: str, midair: tuple[float, ...] = (), stacks: tuple = ()):
        from torchlight.forward.direct import vertex_samples
        from torchlight.inverse.mounts import make_mount
        from torchlight.scene import Scene
        from torchlight.scene.lookup import texel_faces

        self.source, self.name = source, name
        self.midair, self.stacks = tuple(float(h) for h in midair), tuple(tuple(map(float, s)) for s in stacks)
        scene = Scene.from_mesh(source)
        # Messages name the scene as the page does (a built-in one is no file); a copy, not the caller's mesh.
        scene.mesh = dataclasses.replace(scene.mesh, source=name)
        for height in self.midair:
            scene.add_midair_plane(height)
        for bottom, top, step in self.stacks:
            scene.add_midair_stack(bottom, top, step)
        self.scene = scene
        mesh = scene.mesh
        faces = len(mesh.faces)
        # Every covered surface texel (not mid-air: those are no surface) and the face under each.
        rc, centre, normal = scene.texel_points()
        surface = (~scene.planes.midair[scene.atlas.texel_plane[rc[:, 0], rc[:, 1]]]).cpu()
        self.surface = torch.nonzero(surface)[:, 0]  # [T] their index among scene.texel_points()
        self.all_texels = len(rc)
        face, _ = texel_faces(scene)
        self.texel_face = face[surface]
        self.texel_area = scene.atlas.texel_area()[rc[:, 0], rc[:, 1]].double().cpu()[surface]
        self.texels = len(self.surface)
        # Faces without a texel: their centroid, with weight 1 for their own mean and none in reports.
        counted = torch.bincount(self.texel_face, minlength=faces) > 0
        bare = torch.nonzero(~counted)[:, 0]
        centroid = torch.from_numpy(mesh.vertices[mesh.faces[bare.numpy()]].mean(1)).to(centre)
        face_normal = torch.from_numpy(mesh.face_normals[bare.numpy()]).to(normal)
        # The corners: one point per (vertex, plane) pair, and each face corner's pair.
        corner, corner_normal, self.corner_plane, _, _ = vertex_samples(scene)
        self.corners = len(corner)
        self.points = torch.cat([centre[surface.to(centre.device)], centroid, corner.to(centre)])  # [M, 3]
        self.normals = torch.cat([normal[surface.to(normal.device)], face_normal, corner_normal.to(normal)])
        self.point_face = torch.cat([self.texel_face, bare])  # of the face points: the texels, then the bare
        weight = torch.cat([self.texel_area, torch.ones(len(bare), dtype=torch.float64)])
        self.point_weight = weight
        self.face_weight = torch.bincount(self.point_face, weights=weight, minlength=faces)
        self.columns = ColumnCache(CACHED_LIGHTS)
        self._lock = threading.Lock()
        self._total = None  # the finished room's light (total_light), made on first use
        self.default_mount = mount = make_mount(scene)
        self.summary = {
            "source": name, "faces": faces, "vertices": int(len(mesh.vertices)), "planes": scene.num_planes,
            "mesh_planes": scene.num_mesh_planes, "midair": list(self.midair),
            "stacks": [list(s) for s in self.stacks], "units": STUDIO_UNITS,
            "mount": mount.describe(), "mount_planes": [int(p) for p in mount.planes.nonzero()[:, 0].tolist()],
            "mount_faces": self._mount_faces(mount, rc[surface.to(rc.device)], self.texel_face),
            "face_plane": [int(p) for p in scene.face_plane.tolist()],
            "face_area": [round(float(a), 6) for a in mesh.face_areas],
            "corner_point": _corner_pairs(scene).tolist(),
            "parts": {k: np.nonzero(v)[0].tolist() for k, v in mesh.parts.items()},
            "plane_heights": [round(float(h), 4) for h in self._plane_heights()],
            "bounds": [[float(x) for x in c] for c in scene.bounds]}

    def mount(self, planes, whole=()):
        """The :class:`torchlight.inverse.mounts.Mount` the page chose: on each of ``planes`` the texels
        the default rules give it (a wall from 1.8 m; all of a plane they give none), and all of each
        plane in ``whole``.

        Raises:
            TorchlightError: no plane chosen.
        """
        from torchlight.inverse.mounts import Mount

        atlas, default = self.scene.atlas, self.default_mount
        planes, whole = sorted(set(planes)), sorted(set(whole))
        own = set(planes) - set(torch.nonzero(default.planes)[:, 0].tolist())  # no default texel: the plane
        plane = atlas.texel_plane
        chosen = torch.isin(plane, torch.tensor(planes, dtype=plane.dtype, device=plane.device))
        entire = torch.isin(plane, torch.tensor(sorted(own | set(whole)), dtype=plane.dtype, device=plane.device))
        texels = (default.texels & chosen) | (atlas.mask & entire)
        if not bool(texels.any()):
            raise TorchlightError("mount: no plane chosen; a light needs a mount surface (toggle one with the Mount tool)")
        used = torch.zeros(self.scene.num_planes, dtype=torch.bool, device=texels.device)
        used[torch.unique(plane[texels])] = True
        rule = f"{int(used.sum())} planes chosen in the studio" + (f" ({len(whole)} of them whole)" if whole else "")
        return Mount(rules=(rule,), texels=texels, planes=used)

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
    @staticmethod
    def _keys(lights) -> list[tuple]:
        """Each light's cache key: where it is, its normal and size, and (a luminaire's light depends on
        it) its aim; one luminaire per studio, so the kind needs none."""
        aims = lights.aims() if lights.luminaire is not None else torch.zeros_like(lights.position)
        return [tuple(round(float(x), 6) for x in (*lights.position[k], *lights.normal[k], lights.size[k], *aims[k]))
                for k in range(len(lights))]

    def total_light(self):
        """The :class:`torchlight.studio.total_light.TotalLight` of the scene's points, made on first use
        (the gather rays and the interreflection operator: a second or two, once)."""
        from torchlight.studio.total_light import TotalLight

        with self._lock:
            if self._total is None:
                self._total = TotalLight(self.scene, self.points, self.normals)
            return self._total

    def _columns(self, lights, keys: list) -> list[torch.Tensor]:
        """Per light, ``[M]`` float32: its direct irradiance per lumen (per W) at every point; those not
        cached are computed together (one visibility pass) and cached (``keys``: :meth:`_keys`)."""
        from torchlight.forward.direct import irradiance
        from torchlight.forward.lights import Lights

        def compute(missing):
            table = torch.tensor(missing, dtype=torch.float32)
            unit = Lights.create(table[:, :3], table[:, 3:6], 1.0, table[:, 6], luminaire=lights.luminaire,
                                 aim=table[:, 7:10] if lights.luminaire is not None else None)
            new = irradiance(self.points, self.normals, unit, scene=self.scene, per_light=True, progress=False)
            return [new[:, j].cpu() for j in range(len(missing))]

        return self.columns.get(keys, compute)

    def model(self, lights, bounces: int = 0, albedo: float = 0.7, simulation=None, total: bool = False) -> torch.Tensor:
        """``[M]`` float64 lux at every point: the lights' direct light, or with ``bounces``
        interreflected bounces (forward radiosity at the texels and the corners; the bare faces'
        centroids direct); ``simulation``: the lights' simulation already made (its bounces, its albedo);
        ``total``: the finished room's light instead (all bounces at the surfaces' reflectances, through
        the interreflection operator: :mod:`torchlight.studio.total_light`)."""
        model = torch.zeros(len(self.points), dtype=torch.float64)
        keys = self._keys(lights)
        for power, column in zip(lights.power.tolist(), self._columns(lights, keys)):
            model += power * column.double()
        if total and len(lights):
            return model + self.total_light().indirect(lights, keys)
        if (bounces or simulation is not None) and len(lights):
            from torchlight.forward.final_gather import TEXEL_READ_RAYS
            from torchlight.forward.radiosity import simulate

            if simulation is None:
                simulation = simulate(self.scene, lights, bounces=bounces, albedo=albedo, progress=False)
            rc, _, _ = self.scene.texel_points()
            rc = rc[self.surface.to(rc.device)]
            model[:self.texels] = simulation.at_texels(self.scene)[rc[:, 0], rc[:, 1]].double().cpu()
            corners = slice(len(self.points) - self.corners, None)
            # Corner points read as vertices do, near other surfaces from rays of their own (at_vertices).
            plane = self.corner_plane
            normals = self.scene.planes.normal[plane.to(self.scene.planes.normal.device)].to(self.points.device)
            model[corners] += simulation.indirect_at_surface(self.points[corners], normals, plane,
                                                             rays=TEXEL_READ_RAYS).double().cpu()
        return model

    def per_face(self, model: torch.Tensor) -> torch.Tensor:
        """``[F]`` float64: the weighted mean of ``model [M]`` over each face's points."""
        faces, points = len(self.face_weight), len(self.point_face)
        return torch.bincount(self.point_face, weights=self.point_weight * model[:points], minlength=faces) / self.face_weight

    def report(self, target, model: torch.Tensor, lights, gains=None):
        """The :class:`torchlight.intent.report.Report` of ``model [M]`` against ``target`` (a
        :class:`torchlight.studio.painted.PaintedFaces`) at every covered surface texel: the report
        ``torchlight locate`` writes for the same lights."""
        from torchlight.intent.report import surface_report

        at_texels = torch.zeros(self.all_texels, dtype=torch.float64)
        at_texels[self.surface] = model[:self.texels]
        return surface_report(self.scene, target, at_texels, lights, gains=gains)[0]

    def evaluate(self, target, lights, bounces: int = 0, gains=None, total: bool = False) -> dict:
        """What the page shows for ``lights``: ``achieved`` per face and ``corners`` per (vertex, plane)
        pair (lux; ``total``: the finished room's light, else direct with ``bounces``); against ``target``
        (None: nothing painted) the ``report`` and each face's ``deviation``
        (:meth:`torchlight.intent.intent.Intent.deviation` of its achieved light, None unpainted)."""
        model = self.model(lights, bounces, total=total)
        per_face = self.per_face(model)
        out = {"achieved": [round(float(x), 3) for x in per_face],
               "corners": [round(float(x), 3) for x in model[len(self.points) - self.corners:]], "bounces": bounces,
               "total": total}
        if target is not None and bool(target.intent.painted.any()):
            out["report"] = self.report(target, model, lights, gains).as_dict()
            deviation = target.intent.deviation(per_face.to(target.intent.level)).tolist()
            out["deviation"] = [None if x != x else round(x, 4) for x in deviation]
        return out


def _corner_pairs(scene) -> torch.Tensor:
    """``[3F]`` the (vertex, plane) pair of each face corner (face-major), indexing the points of
    :func:`torchlight.forward.direct.vertex_samples` (which orders the pairs the same way)."""
    faces = torch.from_numpy(np.asarray(scene.mesh.faces)).reshape(-1)
    plane = torch.as_tensor(scene.face_plane).cpu().repeat_interleave(3)
    return torch.unique(faces * scene.num_mesh_planes + plane, return_inverse=True)[1]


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

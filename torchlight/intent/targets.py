"""Target irradiance: what the designer wants on the surfaces, looked up anywhere on them.

Sources: a per-vertex float property of a PLY (``vertex:NAME``), vertex colours (painted brightness,
converted by the albedo: E = B / ρ), a samples file (CSV ``x,y,z,nx,ny,nz,E`` or NPZ with ``points``,
``normals``, ``irradiance``), or a forward simulation of known lights.
"""
from __future__ import annotations

import csv
import os

import numpy as np
import open3d as o3d
import torch

from torchlight.errors import TorchlightError

SAMPLE_COLUMNS = ("x", "y", "z", "nx", "ny", "nz", "E")


class Target:
    """Target irradiance E (W/m²) on the scene's surfaces."""

    def at(self, points: torch.Tensor, normals: torch.Tensor) -> torch.Tensor:
        """Target at surface points ``[N, 3]`` with unit normals ``[N, 3]``: ``[N]``."""
        raise NotImplementedError

    def at_texels(self, scene) -> torch.Tensor:
        """Target at every covered atlas texel centre: ``[H, W]`` (0 outside the mask)."""
        rc, centre, normal = scene.texel_points()
        out = torch.zeros(scene.atlas.size, device=centre.device)
        out[rc[:, 0], rc[:, 1]] = self.at(centre, normal).to(out)
        return out


def _check_values(values: np.ndarray, where: str, field: str) -> np.ndarray:
    bad = ~np.isfinite(values)
    if bad.any():
        raise TorchlightError(f"{where}: {field} has a non-finite value at index {int(np.argmax(bad))} "
                              f"({int(bad.sum())} in all); expected finite irradiance >= 0")
    if (values < 0).any():
        k = int(np.argmax(values < 0))
        raise TorchlightError(f"{where}: {field} is negative at index {k} ({values[k]:g}); expected irradiance >= 0")
    return values


# -- samples files ----------------------------------------------------------------------------------------
def read_points_csv(path: str, *, require_irradiance: bool = True) -> dict[str, np.ndarray]:
    """Reads a CSV with header ``x,y,z,nx,ny,nz[,E]`` (any column order, extra columns ignored).

    Returns:
        ``points [N, 3]``, ``normals [N, 3]`` (normalised) and, when present, ``irradiance [N]``.
    """
    if not os.path.isfile(path):
        raise TorchlightError(f"{path}: samples file not found")
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as error:
        raise TorchlightError(f"{path}: could not be read ({error})") from None
    if not rows:
        raise TorchlightError(f"{path}: empty file; expected a header {','.join(SAMPLE_COLUMNS)}")
    header = [h.strip() for h in rows[0]]
    need = SAMPLE_COLUMNS if require_irradiance else SAMPLE_COLUMNS[:6]
    missing = [c for c in need if c not in header]
    if missing:
        raise TorchlightError(f"{path}: header lacks column(s) {', '.join(missing)}; expected "
                              f"{','.join(need)} (got {','.join(header)})")
    columns = [c for c in SAMPLE_COLUMNS if c in header]
    index = [header.index(c) for c in columns]
    data = np.empty((len(rows) - 1, len(columns)))
    for line, row in enumerate(rows[1:], start=2):
        for k, (name, col) in enumerate(zip(columns, index)):
            try:
                data[line - 2, k] = float(row[col])
            except (IndexError, ValueError):
                value = row[col] if col < len(row) else "<missing>"
                raise TorchlightError(f"{path}: line {line}, column {name} = {value!r}; expected a number") from None
    if len(data) == 0:
        raise TorchlightError(f"{path}: no samples after the header")
    out = {"points": data[:, 0:3], "normals": data[:, 3:6]}
    if "E" in columns:
        out["irradiance"] = data[:, 6]
    return _validate_samples(out, path, "E")


def _validate_samples(samples: dict[str, np.ndarray], where: str, irradiance_field: str) -> dict[str, np.ndarray]:
    points, normals = samples["points"], samples["normals"]
    if not np.isfinite(points).all():
        raise TorchlightError(f"{where}: sample {int(np.argmax(~np.isfinite(points).all(1)))} has a non-finite position")
    if not np.isfinite(normals).all():
        raise TorchlightError(f"{where}: sample {int(np.argmax(~np.isfinite(normals).all(1)))} has a non-finite normal")
    length = np.linalg.norm(normals, axis=1)
    if (length < 1e-9).any():
        raise TorchlightError(f"{where}: sample {int(np.argmax(length < 1e-9))} has a zero normal; expected a direction")
    samples["normals"] = normals / length[:, None]
    if "irradiance" in samples:
        _check_values(samples["irradiance"], where, irradiance_field)
    return samples


def read_samples(path: str) -> dict[str, np.ndarray]:
    """Reads a samples file: CSV (``x,y,z,nx,ny,nz,E``) or NPZ (``points``, ``normals``, ``irradiance``)."""
    if path.lower().endswith(".npz"):
        if not os.path.isfile(path):
            raise TorchlightError(f"{path}: samples file not found")
        try:
            with np.load(path) as npz:
                arrays = {k: np.asarray(npz[k], dtype=np.float64) for k in npz.files}
        except Exception as error:  # numpy raises several kinds for a bad archive
            raise TorchlightError(f"{path}: could not be read as NPZ ({error})") from None
        for key, shape in (("points", "[N, 3]"), ("normals", "[N, 3]"), ("irradiance", "[N]")):
            if key not in arrays:
                raise TorchlightError(f"{path}: missing array '{key}' {shape}; has {sorted(arrays)}")
        n = len(arrays["points"])
        if arrays["points"].shape != (n, 3) or arrays["normals"].shape != (n, 3) or arrays["irradiance"].shape != (n,):
            raise TorchlightError(f"{path}: expected points [N, 3], normals [N, 3], irradiance [N]; got "
                                  f"{arrays['points'].shape}, {arrays['normals'].shape}, {arrays['irradiance'].shape}")
        if n == 0:
            raise TorchlightError(f"{path}: no samples")
        return _validate_samples({k: arrays[k] for k in ("points", "normals", "irradiance")}, path, "irradiance")
    if path.lower().endswith(".csv"):
        return read_points_csv(path)
    raise TorchlightError(f"{path}: unknown samples format; expected .csv or .npz")


def write_samples_csv(path: str, points: np.ndarray, normals: np.ndarray, irradiance: np.ndarray) -> None:
    """Writes ``x,y,z,nx,ny,nz,E`` rows (the samples format :func:`read_samples` reads)."""
    table = np.concatenate([points, normals, irradiance[:, None]], axis=1)
    np.savetxt(path, table, delimiter=",", header=",".join(SAMPLE_COLUMNS), comments="", fmt="%.7g")


class SampleTarget(Target):
    """Target given at scattered samples, interpolated over the nearest samples whose normals agree (a 6D
    search on position and ``normal_weight``·normal): a weighted least-squares plane in the query's
    tangent plane (moving least squares of degree 1, exact for linear fields, so a coarse grid of samples
    does not turn into flat spots), kept within the neighbours' range; inverse distance weighting where
    the neighbours do not span the plane."""

    def __init__(self, points, normals, irradiance, *, neighbours: int = 4, normal_weight: float = 1.0):
        self.points = torch.as_tensor(points, dtype=torch.float32)
        self.normals = torch.as_tensor(normals, dtype=torch.float32)
        self.irradiance = torch.as_tensor(irradiance, dtype=torch.float32)
        self.neighbours, self.normal_weight = min(neighbours, len(self.points)), normal_weight
        features = torch.cat([self.points, normal_weight * self.normals], 1).numpy()
        self._index = o3d.core.nns.NearestNeighborSearch(o3d.core.Tensor(np.ascontiguousarray(features)))
        self._index.knn_index()

    @classmethod
    def from_file(cls, path: str, **kwargs) -> "SampleTarget":
        s = read_samples(path)
        return cls(s["points"], s["normals"], s["irradiance"], **kwargs)

    def at(self, points, normals):
        from torchlight.scene.planes import tangent_frame

        p, n = points.detach().float().cpu(), normals.detach().float().cpu()
        q = torch.cat([p, self.normal_weight * n], 1)
        idx, d2 = self._index.knn_search(o3d.core.Tensor(np.ascontiguousarray(q.numpy())), self.neighbours)
        idx, d2 = torch.from_numpy(idx.numpy().astype(np.int64)), torch.from_numpy(d2.numpy())
        agree = (self.normals[idx] * n[:, None]).sum(-1) > 0.5
        values = self.irradiance[idx]  # [N, K]
        weight = agree / (d2 + 1e-6)
        nearest_only = weight.sum(1) == 0
        weight[nearest_only, 0] = 1.0
        idw = (weight * values).sum(1) / weight.sum(1)
        # Degree-1 moving least squares: value ≈ a + b·x + c·y in the query's tangent plane, a at the query.
        u, v = tangent_frame(n, torch.tensor([0.0, 0.0, 1.0]))
        offset = (self.points[idx] - p[:, None]).double()
        basis = torch.stack([torch.ones_like(offset[..., 0]), (offset * u[:, None].double()).sum(-1),
                             (offset * v[:, None].double()).sum(-1)], -1)  # [N, K, 3]
        # Weights for the fit stay finite at a sample (1/d² would make its neighbours count for nothing).
        typical = ((d2 * agree).sum(1) / agree.sum(1).clamp_min(1)).double()
        w = agree / (d2.double() + typical[:, None] + 1e-12)
        normal_matrix = torch.einsum("nk,nki,nkj->nij", w, basis, basis)
        rhs = torch.einsum("nk,nki,nk->ni", w, basis, values.double())
        scale = normal_matrix[:, 0, 0].clamp_min(1e-30)
        # Spanning the plane: the neighbours' weighted spread in both directions is not degenerate.
        spread = torch.linalg.det(normal_matrix[:, 1:, 1:] * scale[:, None, None] - normal_matrix[:, 1:, :1]
                                  * normal_matrix[:, :1, 1:]) / scale.pow(4)
        reach = (d2.double() * agree).amax(1).clamp_min(1e-12)
        ok = (agree.sum(1) >= 3) & (spread > 1e-3 * reach.pow(2))
        safe = normal_matrix + 1e-9 * torch.eye(3, dtype=torch.float64) * scale[:, None, None]
        fitted, info = torch.linalg.solve_ex(safe, rhs[..., None])
        fitted = fitted[:, 0, 0]
        ok = ok & (info == 0) & torch.isfinite(fitted)
        low = torch.where(agree, values, torch.full_like(values, float("inf"))).amin(1).double()
        high = torch.where(agree, values, torch.full_like(values, -float("inf"))).amax(1).double()
        fitted = torch.minimum(torch.maximum(fitted.nan_to_num(0.0), low), high)
        value = torch.where(ok, fitted.float(), idw)
        return value.to(points.device)


# -- vertex values ----------------------------------------------------------------------------------------
class VertexTarget(Target):
    """Target given per mesh vertex, interpolated barycentrically at the closest point of the mesh."""

    def __init__(self, scene, values):
        values = np.asarray(values, dtype=np.float64)
        if values.shape != (len(scene.mesh.vertices),):
            raise TorchlightError(f"vertex target: expected {len(scene.mesh.vertices)} values (one per vertex), "
                                  f"got shape {values.shape}")
        self.scene = scene
        self.values = torch.from_numpy(_check_values(values, scene.mesh.source, "vertex values")).float()
        self._faces = torch.from_numpy(scene.mesh.faces)

    @classmethod
    def from_property(cls, scene, name: str) -> "VertexTarget":
        """Per-vertex float property ``name`` of the scene's PLY."""
        props = scene.mesh.vertex_properties
        if name not in props:
            have = ", ".join(sorted(k for k in props if k != "rgb")) or "none"
            raise TorchlightError(f"{scene.mesh.source}: no vertex property {name!r} (vertex properties: {have})")
        return cls(scene, _check_values(props[name], scene.mesh.source, f"vertex property {name!r}"))

    @classmethod
    def from_colors(cls, scene, *, albedo=0.7, scale: float = 1.0, srgb: bool = True) -> "VertexTarget":
        """Painted brightness from vertex colours: luminance (Rec. 709) × ``scale`` / ``albedo``.

        Args:
            albedo: surface reflectance ρ in (0, 1), or ``[F]`` per kept face (a vertex takes the
                area-weighted mean of its faces'); brightness B = ρ·E, so E = B / ρ.
            scale: brightness (radiosity, W/m²) of a white vertex.
            srgb: colours are sRGB-encoded (as in most files) and are linearised first.
        """
        if "rgb" not in scene.mesh.vertex_properties:
            raise TorchlightError(f"{scene.mesh.source}: the mesh has no vertex colours")
        mesh = scene.mesh
        face_albedo = np.broadcast_to(np.asarray(albedo, dtype=np.float64), (len(mesh.faces),))
        area = mesh.face_areas
        total = np.bincount(mesh.faces.reshape(-1), np.repeat(area * face_albedo, 3), minlength=len(mesh.vertices))
        weight = np.bincount(mesh.faces.reshape(-1), np.repeat(area, 3), minlength=len(mesh.vertices))
        vertex_albedo = np.where(weight > 0, total / np.maximum(weight, 1e-300), float(face_albedo.mean()))
        if not ((vertex_albedo > 0) & (vertex_albedo < 1)).all():
            raise TorchlightError(f"{mesh.source}: albedo must be in (0, 1) to turn painted brightness into "
                                  f"irradiance (E = B / albedo), got {float(vertex_albedo.min()):g} at some vertex")
        rgb = mesh.vertex_properties["rgb"]
        if srgb:
            rgb = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
        luminance = rgb @ np.array([0.2126, 0.7152, 0.0722])
        return cls(scene, scale * luminance / vertex_albedo)

    def _closest(self, points, raycaster=None, face_ids=None):
        """Closest mesh point: face index ``[N]`` and barycentric (u, v) ``[N, 2]``."""
        q = o3d.core.Tensor(np.ascontiguousarray(points.detach().float().cpu().numpy()))
        hit = (raycaster or self.scene.raycaster).compute_closest_points(q)
        face = torch.from_numpy(hit["primitive_ids"].numpy().astype(np.int64))
        if face_ids is not None:
            face = face_ids[face]
        return face, torch.from_numpy(hit["primitive_uvs"].numpy())

    def _interpolate(self, face, uv):
        corner = self.values[self._faces[face]]  # [N, 3]
        return (1 - uv[:, 0] - uv[:, 1]) * corner[:, 0] + uv[:, 0] * corner[:, 1] + uv[:, 1] * corner[:, 2]

    def at(self, points, normals):
        face, uv = self._closest(points)
        return self._interpolate(face, uv).to(points.device)

    def at_texels(self, scene):
        rc, centre, _ = scene.texel_points()
        centre = centre.cpu()
        face, uv = self._closest(centre)
        plane = scene.atlas.texel_plane[rc[:, 0], rc[:, 1]].cpu()
        # A texel centre on an edge where another plane meets this one (a wall standing on the floor)
        # may snap to the other plane: look those up among the faces of their own plane only.
        for p in torch.unique(plane[scene.face_plane[face] != plane]).tolist():
            redo = (plane == p) & (scene.face_plane[face] != plane)
            ids = torch.nonzero(scene.face_plane == p)[:, 0]
            own = o3d.t.geometry.RaycastingScene()
            own.add_triangles(o3d.core.Tensor(scene.mesh.vertices.astype(np.float32)),
                              o3d.core.Tensor(scene.mesh.faces[ids.numpy()].astype(np.uint32)))
            face[redo], uv[redo] = self._closest(centre[redo], own, ids)
        out = torch.zeros(scene.atlas.size)
        out[rc[:, 0].cpu(), rc[:, 1].cpu()] = self._interpolate(face, uv)
        return out.to(scene.device)


# -- simulated --------------------------------------------------------------------------------------------
class SimulatedTarget(Target):
    """Target made by forward simulation of known lights (direct light, with shadows)."""

    def __init__(self, scene, lights, *, samples_per_side: int = 3):
        self.scene, self.lights, self.samples_per_side = scene, lights, samples_per_side

    def at(self, points, normals):
        from torchlight.forward.direct import irradiance

        return irradiance(points, normals, self.lights.to(points.device), scene=self.scene,
                          samples_per_side=self.samples_per_side)


def load_target(spec: str, scene, *, albedo=0.7) -> Target:
    """Target from a command-line spec: ``vertex:NAME`` (PLY property; ``vertex:rgb`` for vertex colours,
    converted by ``albedo``, uniform or ``[F]`` per kept face) or a samples file path (``.csv`` / ``.npz``)."""
    if spec.startswith("vertex:"):
        name = spec[len("vertex:"):]
        if not name:
            raise TorchlightError("target 'vertex:' needs a property name, e.g. vertex:irradiance")
        props = scene.mesh.vertex_properties
        if name == "rgb" or (name in ("color", "colors") and name not in props):
            return VertexTarget.from_colors(scene, albedo=albedo)
        return VertexTarget.from_property(scene, name)
    return SampleTarget.from_file(spec)

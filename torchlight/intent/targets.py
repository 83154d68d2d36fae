"""Targets given by values, each looked up anywhere on the surfaces as an :class:`Intent`: at scattered
samples (a samples file, :mod:`torchlight.intent.samples`), per mesh vertex (a per-vertex float
property of a PLY, ``vertex:NAME``, NaN = unpainted, with optional ``NAME_min`` / ``NAME_max`` /
``NAME_weight`` / ``painted`` companions; or vertex colours, painted brightness converted by the
albedo: E = B / ρ, alpha 0 = unpainted), or per mesh face (what the studio paints). Paint specs are
:mod:`torchlight.intent.paint`, a simulation of known lights :mod:`torchlight.forward.simulated`.

Lookups never carry a level into unpainted points: a point is painted only where the samples (or
vertices) nearest to it are, and its values come from painted ones alone.
"""
from __future__ import annotations

import numpy as np
import torch

from torchlight._open3d import o3d
from torchlight.errors import TorchlightError
from torchlight.intent.intent import Intent
from torchlight.intent.samples import intent_arrays, points_in_scene_unit, read_samples
from torchlight.intent.target import Target
from torchlight.scene.lookup import faces_on_planes, surface_plane, texel_faces

SAMPLE_SMOOTHING = 0.1  # of the neighbours' mean squared distance, added to each one's in the fit's weights
REACH = 2.0  # samples speak for points up to this many of their spacings away (a grid cell's corner: 0.71)


def _element_intent(count: int, each: str, what: str, where: str, names, values, lower, upper, weight) -> Intent:
    """The intent of ``count`` mesh elements (``each``: vertex, face) from ``[count]`` arrays (lower,
    upper, weight may be None), checked: ``what`` names the source in a wrong shape's message, ``where``
    and ``names`` in the values' (:func:`intent_arrays`)."""
    fields = {}
    for name, array in (("values", values), ("lower", lower), ("upper", upper), ("weight", weight)):
        if array is None:
            continue
        array = np.asarray(array, dtype=np.float64)
        if array.shape != (count,):
            raise TorchlightError(f"{what}: expected {count} {name} (one per {each}), got shape {array.shape}")
        fields[name] = array
    checked = intent_arrays(fields["values"], fields.get("lower"), fields.get("upper"), fields.get("weight"), where,
                             names)
    return Intent(*(torch.from_numpy(checked[k]).float() for k in ("level", "lower", "upper", "weight")))


# -- samples -----------------------------------------------------------------------------------------------
class SampleTarget(Target):
    """Target given at scattered samples, interpolated over the nearest samples whose normals agree (a 6D
    search on position and ``normal_weight``·normal): a weighted least-squares plane in the query's
    tangent plane (moving least squares of degree 1, exact for linear fields, so a coarse grid of samples
    does not turn into flat spots), kept within the neighbours' range; inverse distance weighting where
    the neighbours do not span the plane.

    A query is painted where most of its neighbours (by inverse distance) are; its level and bounds then
    come from the painted neighbours that have them, never from unpainted ones.

    Args:
        points, normals: ``[M, 3]`` samples; irradiance: ``[M]`` level (NaN = none);
        lower, upper, weight: ``[M]`` minimum, maximum (NaN = none), weight (default 1).
    """

    def __init__(self, points, normals, irradiance, *, lower=None, upper=None, weight=None, region=None,
                 neighbours: int = 4, normal_weight: float = 1.0):
        self.points = torch.as_tensor(np.asarray(points), dtype=torch.float32)
        self.normals = torch.as_tensor(np.asarray(normals), dtype=torch.float32)
        nan = torch.full((len(self.points),), float("nan"))
        as_field = lambda x, default: default.clone() if x is None else torch.as_tensor(np.asarray(x), dtype=torch.float32)  # noqa: E731
        self.intent = Intent(as_field(irradiance, nan), as_field(lower, nan), as_field(upper, nan),
                             as_field(weight, torch.ones_like(nan)))
        self.neighbours, self.normal_weight = min(neighbours, len(self.points)), normal_weight
        features = torch.cat([self.points, normal_weight * self.normals], 1).numpy()
        self._index = o3d.core.nns.NearestNeighborSearch(o3d.core.Tensor(np.ascontiguousarray(features)))
        self._index.knn_index()
        self._spacing = None
        # Region names (a paint spec's rules, written by `torchlight paint`): in the order first given.
        names = [] if region is None else list(dict.fromkeys(r for r in region if r))
        self.region_names = names or None
        self._region = torch.tensor([names.index(r) if r else -1 for r in region], dtype=torch.int64) if names else None

    @property
    def irradiance(self) -> torch.Tensor:
        """``[M]`` the samples' levels (NaN where none)."""
        return self.intent.level

    def regions_at(self, points: torch.Tensor, normals: torch.Tensor) -> torch.Tensor | None:
        """``[N]`` int64 the region (of :attr:`region_names`) of the sample nearest each point facing its way,
        -1 for none; None where the samples name no regions."""
        if self._region is None:
            return None
        q = torch.cat([points.detach().float().cpu(), self.normal_weight * normals.detach().float().cpu()], 1)
        idx, _ = self._index.knn_search(o3d.core.Tensor(np.ascontiguousarray(q.numpy())), 1)
        return self._region[torch.from_numpy(idx.numpy().astype(np.int64))[:, 0]]

    def spacing(self) -> torch.Tensor:
        """``[M]`` each sample's typical distance to its nearest samples facing its way (the median of up
        to four), m: the side of the square of surface it stands for. A sample alone gets NaN."""
        if self._spacing is None:
            self._spacing = self._spacing_of_samples()
        return self._spacing

    def _spacing_of_samples(self) -> torch.Tensor:
        features = torch.cat([self.points, self.normal_weight * self.normals], 1).numpy()
        k = min(5, len(self.points))
        idx, d2 = self._index.knn_search(o3d.core.Tensor(np.ascontiguousarray(features)), k)
        idx, d2 = torch.from_numpy(idx.numpy().astype(np.int64)), torch.from_numpy(d2.numpy()).double()
        # Distances in position alone, of the neighbours facing the same way (the first is the sample).
        near = (self.points[idx] - self.points[:, None]).double().norm(dim=-1)
        agree = (self.normals[idx] * self.normals[:, None]).sum(-1) > 0.5
        agree[:, 0] = False
        near = torch.where(agree & (near > 0), near, torch.full_like(near, float("nan")))
        return near.nanmedian(dim=1).values

    @classmethod
    def from_file(cls, path: str, *, scene=None, **kwargs) -> "SampleTarget":
        """The samples of ``path``; with ``scene``, their positions are read in its mesh's unit (see
        :func:`points_in_scene_unit`)."""
        s = read_samples(path)
        if scene is not None:
            s["points"] = points_in_scene_unit(s["points"], scene, path)
        target = cls(s["points"], s["normals"], s["irradiance"], lower=s.get("irradiance_min"),
                     upper=s.get("irradiance_max"), weight=s.get("weight"), region=s.get("region"), **kwargs)
        if not bool(target.intent.painted.any()):
            raise TorchlightError(f"{path}: every sample is unpainted (E, E_min and E_max empty or NaN, or weight 0): "
                                  "nothing to light")
        return target

    def intent_at(self, points, normals):
        from torchlight.scene.planes import tangent_frame

        p, n = points.detach().float().cpu(), normals.detach().float().cpu()
        q = torch.cat([p, self.normal_weight * n], 1)
        idx, d2 = self._index.knn_search(o3d.core.Tensor(np.ascontiguousarray(q.numpy())), self.neighbours)
        idx, d2 = torch.from_numpy(idx.numpy().astype(np.int64)), torch.from_numpy(d2.numpy())
        agree = (self.normals[idx] * n[:, None]).sum(-1) > 0.5
        agree[~agree.any(1), 0] = True  # no neighbour faces the same way: the nearest one speaks
        weight = agree / (d2 + 1e-6)
        painted_near = self.intent.painted[idx]  # [N, K]
        painted = (weight * painted_near).sum(1) > 0.5 * weight.sum(1)
        # Beyond the samples' reach (a grid on the floor and the walls says nothing of the ceiling) a point
        # is not painted: its nearest sample facing its way is farther than REACH of its neighbours' spacing.
        distance = torch.where(agree, (self.points[idx] - p[:, None]).norm(dim=-1), torch.full_like(d2, float("inf")))
        spacing = torch.where(agree, self.spacing()[idx], torch.zeros_like(d2))  # NaN: a lone sample, no limit
        painted &= distance.amin(1) <= REACH * spacing.nan_to_num(float("inf")).amax(1)
        u, v = tangent_frame(n, torch.tensor([0.0, 0.0, 1.0]))
        offset = (self.points[idx] - p[:, None]).double()
        basis = torch.stack([torch.ones_like(offset[..., 0]), (offset * u[:, None].double()).sum(-1),
                             (offset * v[:, None].double()).sum(-1)], -1)  # [N, K, 3]

        nan = torch.full((len(p),), float("nan"))

        def interpolate(field: torch.Tensor) -> torch.Tensor:
            if bool(torch.isnan(field).all()):  # a field no sample gives (a grid of levels has no bounds)
                return nan
            values = field[idx]  # [N, K]
            usable = agree & painted_near & ~torch.isnan(values)
            return _moving_least_squares(values, usable, weight, d2, basis)

        level, lower, upper = (torch.where(painted, interpolate(f), nan) for f in
                               (self.intent.level, self.intent.lower, self.intent.upper))
        w_painted = weight * painted_near
        sample_weight = (w_painted * self.intent.weight[idx]).sum(1) / w_painted.sum(1).clamp_min(1e-30)
        intent = Intent(level, lower, upper, torch.where(painted, sample_weight, torch.zeros_like(sample_weight)))
        return intent.to(points.device)


def _moving_least_squares(values, usable, idw_weight, d2, basis) -> torch.Tensor:
    """Degree-1 moving least squares of ``values [N, K]`` over the ``usable [N, K]`` neighbours (offsets
    ``basis [N, K, 3]`` = 1, x, y in the query's tangent plane), clamped to their range; inverse distance
    (``idw_weight``) where they do not span the plane; NaN where none is usable."""
    values = torch.where(usable, values, torch.zeros_like(values))
    w_idw = idw_weight * usable
    idw = (w_idw * values).sum(1) / w_idw.sum(1).clamp_min(1e-30)
    # Weights for the fit stay finite at a sample (1/d² would make its neighbours count for nothing), yet
    # a sample outweighs its neighbours tenfold at its own place: on a coarse grid over a small room (a
    # Cornell box at 10 cm) equal weights blurred the shadow edges and the light came back 4.5 % dim.
    typical = ((d2 * usable).sum(1) / usable.sum(1).clamp_min(1)).double()
    w = usable / (d2.double() + SAMPLE_SMOOTHING * typical[:, None] + 1e-12)
    normal_matrix = torch.einsum("nk,nki,nkj->nij", w, basis, basis)
    rhs = torch.einsum("nk,nki,nk->ni", w, basis, values.double())
    scale = normal_matrix[:, 0, 0].clamp_min(1e-30)
    # Spanning the plane: the neighbours' weighted spread in both directions is not degenerate.
    spread = torch.linalg.det(normal_matrix[:, 1:, 1:] * scale[:, None, None] - normal_matrix[:, 1:, :1]
                              * normal_matrix[:, :1, 1:]) / scale.pow(4)
    reach = (d2.double() * usable).amax(1).clamp_min(1e-12)
    ok = (usable.sum(1) >= 3) & (spread > 1e-3 * reach.pow(2))
    safe = normal_matrix + 1e-9 * torch.eye(3, dtype=torch.float64) * scale[:, None, None]
    fitted, info = torch.linalg.solve_ex(safe, rhs[..., None])
    fitted = fitted[:, 0, 0]
    ok = ok & (info == 0) & torch.isfinite(fitted)
    low = torch.where(usable, values, torch.full_like(values, float("inf"))).amin(1).double()
    high = torch.where(usable, values, torch.full_like(values, -float("inf"))).amax(1).double()
    fitted = torch.minimum(torch.maximum(fitted.nan_to_num(0.0), low), high)
    value = torch.where(ok, fitted.float(), idw)
    return torch.where(usable.any(1), value, torch.full_like(value, float("nan")))


# -- vertex and face values -----------------------------------------------------------------------------
class VertexTarget(Target):
    """Target given per mesh vertex, interpolated barycentrically at the closest point of the mesh.

    A point is painted where the corner of its face nearest to it (largest barycentric weight) is; its
    values interpolate the face's corners that have them (NaN corners left out).

    Args:
        scene: the :class:`Scene` whose mesh the values belong to.
        values: ``[V]`` level per vertex (NaN = unpainted); lower, upper, weight: ``[V]`` or None.
    """

    def __init__(self, scene, values, *, lower=None, upper=None, weight=None, where: str | None = None,
                 names=("vertex values", "vertex minimums", "vertex maximums")):
        self.scene = scene
        self.intent = _element_intent(len(scene.mesh.vertices), "vertex", "vertex target", where or scene.mesh.source,
                                      names, values, lower, upper, weight)
        self._faces = torch.from_numpy(scene.mesh.faces)

    @property
    def values(self) -> torch.Tensor:
        """``[V]`` the vertices' levels (NaN where none)."""
        return self.intent.level

    @classmethod
    def from_property(cls, scene, name: str) -> "VertexTarget":
        """Per-vertex float property ``name`` of the scene's PLY (NaN = unpainted), with the companions
        ``name_min``, ``name_max``, ``name_weight`` (or ``weight``) and ``painted`` (0 = unpainted) where
        the file has them."""
        props, source = scene.mesh.vertex_properties, scene.mesh.source
        if name not in props:
            have = ", ".join(sorted(k for k in props if k not in ("rgb", "alpha"))) or "none"
            raise TorchlightError(f"{source}: no vertex property {name!r} (vertex properties: {have})")
        weight = props.get(f"{name}_weight", props.get("weight"))
        if "painted" in props:
            weight = np.where(props["painted"] > 0, 1.0 if weight is None else weight, 0.0)
        target = cls(scene, props[name], lower=props.get(f"{name}_min"), upper=props.get(f"{name}_max"), weight=weight,
                     where=source, names=tuple(f"vertex property {n!r}" for n in (name, f"{name}_min", f"{name}_max")))
        if not bool(target.intent.painted.any()):
            raise TorchlightError(f"{source}: vertex property {name!r} paints no vertex (all NaN or unpainted): "
                                  "nothing to light")
        return target

    @classmethod
    def from_colors(cls, scene, *, albedo=0.7, scale: float = 1.0, srgb: bool = True) -> "VertexTarget":
        """Painted brightness from vertex colours: luminance (Rec. 709) × ``scale`` / ``albedo``; a vertex
        whose colour has alpha 0 is unpainted.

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
        level = scale * luminance / vertex_albedo
        alpha = mesh.vertex_properties.get("alpha")
        if alpha is not None:
            level = np.where(alpha > 0, level, np.nan)
            if np.isnan(level).all():
                raise TorchlightError(f"{mesh.source}: every vertex colour has alpha 0 (unpainted): nothing to light")
        return cls(scene, level, where=mesh.source, names=("vertex colours", "", ""))

    def _interpolate(self, face, uv) -> Intent:
        corners = self._faces[face]  # [N, 3]
        bary = torch.stack([1 - uv[:, 0] - uv[:, 1], uv[:, 0], uv[:, 1]], 1)  # [N, 3]
        nearest = corners.gather(1, bary.argmax(1, keepdim=True))[:, 0]
        painted = self.intent.painted[nearest]

        def interpolate(field):
            values = field[corners]
            usable = ~torch.isnan(values) & self.intent.painted[corners]
            w = bary * usable
            value = (w * values.nan_to_num(0.0)).sum(1) / w.sum(1).clamp_min(1e-30)
            return torch.where(painted & usable.any(1), value, torch.full_like(value, float("nan")))

        weight = torch.where(painted, interpolate(self.intent.weight), torch.zeros(len(face)))
        return Intent(interpolate(self.intent.level), interpolate(self.intent.lower), interpolate(self.intent.upper),
                      weight.nan_to_num(0.0))

    def intent_at(self, points, normals):
        face, uv = faces_on_planes(self.scene, points, surface_plane(self.scene, points, normals))
        return self._interpolate(face, uv).to(points.device)

    def intent_at_texels(self, scene, index=None):
        face, uv = texel_faces(scene)
        if index is not None:
            face, uv = face[index.cpu()], uv[index.cpu()]
        return self._interpolate(face, uv).to(scene.device)


class FaceTarget(Target):
    """Target given per mesh face (what the studio paints): each point takes the intent of the face it
    lies on (closest face), a texel that of the face under its centre.

    Args:
        scene: the :class:`Scene` whose mesh faces (``scene.mesh.faces``, ``F`` of them) the values belong to.
        values: ``[F]`` level per face (NaN = unpainted); lower, upper, weight: ``[F]`` or None.
    """

    def __init__(self, scene, values, *, lower=None, upper=None, weight=None, where: str = "face target"):
        self.scene = scene
        self.intent = _element_intent(len(scene.mesh.faces), "face", where, where,
                                      ("face levels", "face minimums", "face maximums"), values, lower, upper, weight)

    def intent_at(self, points, normals):
        face, _ = faces_on_planes(self.scene, points, surface_plane(self.scene, points, normals))
        return self.intent.subset(face).to(points.device)

    def intent_at_texels(self, scene, index=None):
        face, _ = texel_faces(scene)
        if index is not None:
            face = face[index.cpu()]
        return self.intent.subset(face).to(scene.device)

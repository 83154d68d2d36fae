"""Forward direct illumination from standard lights, with shadows, differentiable in the lights.

A standard light of power Φ and normal n_c at c gives a receiver s with normal n_s (paper eq. 2)::

    E(s, c) = Φ · max(0, <n_c, s − c>) · max(0, <n_s, c − s>) / (π · |c − s|⁴)

The area form integrates this over the light's square (edge ``size``) with a Gauss–Legendre rule of
``samples_per_side²`` nodes, each node carrying its share of Φ; ``samples_per_side=1`` is the point form.
Shadows come from :mod:`torchlight.forward.visibility`; with a precomputed visibility mask the result is a plain
torch expression, so autograd gives gradients in light positions and powers (visibility held fixed).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import torch
from tqdm.auto import tqdm

from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.scene.mesh import face_normals_and_areas
from torchlight.scene.planes import tangent_frame
from torchlight import ops
from torchlight.forward.visibility import SURFACE_OFFSET, rays_visible, segments_visible
from torchlight.forward.walls import walled_off

# Light squares are oriented by tangent_frame(normal, world z) whatever the scene's up axis, so the
# sample points (and any visibility computed for them) depend on the lights alone.
_LIGHT_FRAME_UP = torch.tensor([0.0, 0.0, 1.0])
# Work per chunk, in (receiver, light sample) pairs: bounds memory at a few hundred MB.
CHUNK_PAIRS = 1 << 22
# (receiver, light) pairs from which visibility first looks for walls that hide whole lights.
WALL_TEST_PAIRS = 1 << 14


@functools.lru_cache(maxsize=None)
def _gauss_legendre(count: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(count)


def light_sample_points(lights: Lights, samples_per_side: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Quadrature nodes on each light's square.

    Returns:
        points ``[L, K, 3]`` (metres, K = samples_per_side²) and weights ``[K]`` summing to 1.
    """
    nodes = _nodes(lights, samples_per_side)
    return nodes.samples, nodes.weights


@dataclass
class _Nodes:
    """The quadrature nodes of :func:`light_sample_points` and their frame: node k of light l lies at
    ``samples[l, k] = position[l] + size[l] · (gx[k] · u[l] + gy[k] · v[l])``.

    Attributes:
        gx, gy: ``[K]`` node coordinates in units of the size; weights: ``[K]``, summing to 1.
        u, v: ``[L, 3]`` each light's in-plane axes; samples: ``[L, K, 3]`` metres.
    """

    gx: torch.Tensor
    gy: torch.Tensor
    weights: torch.Tensor
    u: torch.Tensor
    v: torch.Tensor
    samples: torch.Tensor

    def lifted(self, lights: Lights) -> torch.Tensor:
        """``[L, K, 3]`` where shadow rays end: the nodes, off the light's surface."""
        return self.samples.detach() + SURFACE_OFFSET * lights.normal.detach()[:, None]


def _nodes(lights: Lights, samples_per_side: int) -> _Nodes:
    if samples_per_side < 1:
        raise ValueError(f"samples_per_side must be >= 1, got {samples_per_side}")
    x, w = _gauss_legendre(samples_per_side)
    dev, dt = lights.position.device, lights.position.dtype
    x = torch.as_tensor(0.5 * x, dtype=dt, device=dev)
    w = torch.as_tensor(0.5 * w, dtype=dt, device=dev)
    gx, gy = torch.meshgrid(x, x, indexing="ij")
    weights = (w[:, None] * w[None, :]).reshape(-1)
    u, v = tangent_frame(lights.normal.detach(), _LIGHT_FRAME_UP.to(dev, dt))
    offsets = gx.reshape(1, -1, 1) * u[:, None] + gy.reshape(1, -1, 1) * v[:, None]  # [L, K, 3] per unit size
    samples = lights.position[:, None, :] + lights.size[:, None, None] * offsets
    return _Nodes(gx.reshape(-1), gy.reshape(-1), weights, u, v, samples)


def _chunks(count: int, per_item: int):
    step = max(1, CHUNK_PAIRS // max(1, per_item))
    return [(a, min(count, a + step)) for a in range(0, count, step)]


def _geometry(points, normals, samples, light_normal):
    """Cosines and squared distances for every (receiver, light, node): each ``[n, L, K]`` (the cosines
    times the distance). ``samples`` is ``[L, K, 3]``, or ``[n, L, K, 3]`` to give every receiver its own
    light positions."""
    if samples.dim() == 3:
        return _shared_geometry(points, normals, samples, light_normal)
    d = samples - points[:, None, None, :]  # receiver -> emitter
    r2 = (d * d).sum(-1).clamp_min(1e-12)
    cos_s = (d * normals[:, None, None, :]).sum(-1).clamp_min(0)
    cos_c = -(d * light_normal[None, :, None, :]).sum(-1)
    return cos_s, cos_c.clamp_min(0), r2


def _shared_geometry(points, normals, samples, light_normal):
    """:func:`_geometry` for nodes shared by every receiver (``samples [L, K, 3]``), without the
    ``[n, L, K, 3]`` differences: relative to each light's centre c, a receiver p' = p - c and a node
    q' = q - c (within the square, so q'·n_c = 0) give d = q' - p', |d|² = |p'|² - 2 p'·q' + |q'|²
    (no cancellation: |q'| is the square's size), d·n_s = n_s·q' - n_s·p' and -d·n_c = p'·n_c."""
    centre = samples.mean(1)  # [L, 3]: the Gauss-Legendre nodes are symmetric about it
    q = samples - centre[:, None]  # [L, K, 3]
    p = points[:, None, :] - centre[None]  # [n, L, 3]
    r2 = ((p * p).sum(-1)[..., None] - 2 * torch.einsum("nlc,lkc->nlk", p, q) + (q * q).sum(-1)[None]).clamp_min(1e-12)
    cos_s = (torch.einsum("nc,lkc->nlk", normals, q) - torch.einsum("nc,nlc->nl", normals, p)[..., None]).clamp_min(0)
    cos_c = (p * light_normal[None]).sum(-1)[..., None].expand_as(r2).clamp_min(0)
    return cos_s, cos_c, r2


def visibility(scene, points: torch.Tensor, normals: torch.Tensor, lights: Lights, *, samples_per_side: int = 3,
               progress: bool | None = None) -> torch.Tensor:
    """Which light nodes each receiver sees: ``[N, L, K]`` bool (False also where no light can arrive).

    Args:
        scene: a :class:`torchlight.Scene` (its occluders block; mid-air planes do not).
        points, normals: ``[N, 3]`` receivers (metres, unit normals).
    """
    points, normals = points.detach(), normals.detach()
    nodes = _nodes(lights, samples_per_side)
    starts = points + SURFACE_OFFSET * normals
    out = torch.zeros((points.shape[0],) + nodes.samples.shape[:2], dtype=torch.bool, device=points.device)
    row, col = _open_pairs(scene, points, normals, starts, lights, nodes)
    for a, b, _, seen in _node_terms(scene, points, normals, starts, lights, nodes, row, col, progress):
        out[row[a:b], col[a:b]] = seen.to(out.device)
    return out


def _open_pairs(scene, points, normals, starts, lights: Lights, nodes: _Nodes) -> tuple[torch.Tensor, torch.Tensor]:
    """The (receiver, light) pairs some light may reach: receiver indices ``[P]`` and light indices ``[P]``,
    receiver by receiver. A pair is left out only where no node can give light (:func:`_facing`) or a
    solid wall hides the whole light (:func:`torchlight.forward.walls.walled_off`): both exact.
    ``starts [N, 3]``: the receivers' ray starts."""
    reach = _facing(points, normals, lights)
    # Below WALL_TEST_PAIRS the wall test costs about what it saves.
    if points.shape[0] * len(lights) >= WALL_TEST_PAIRS and bool(reach.any()):
        lifted = nodes.lifted(lights)
        side, count = math.isqrt(lifted.shape[1]), lifted.shape[1]
        corners = lifted[:, [0, side - 1, count - side, count - 1]]  # the nodes' square
        reach &= ~walled_off(scene, starts, corners, lifted.mean(1), wanted=reach)
    row, col = torch.nonzero(reach, as_tuple=True)
    return row, col


def _traced_pairs(scene, points, normals, starts, lights: Lights, nodes: _Nodes, row, col, progress):
    """Shadow rays for receiver-light pairs (``row [P]``, ``col [P]``) on the lights' ``nodes``, from the
    ray ``starts [N, 3]``, chunk by chunk: yields ``(a, b, geometry, visible)`` for pairs ``a:b``, their
    cosines and squared distances (``[n, K]`` each, differentiable where the inputs are) and which nodes
    they see (``[n, K]`` bool).

    Relative to the light's centre c, a receiver p' = p - c and a node q' = q - c = size (gx u + gy v)
    (in the light's plane, so q'·n_c = 0) give d = q' - p', |d|² = |p'|² - 2 p'·q' + |q'|² (no
    cancellation: |q'| is the square's size), d·n_s = n_s·q' - n_s·p' and -d·n_c = p'·n_c; the dot
    products with q' come from those with u and v, so no ``[n, K, 3]`` array is formed."""
    gx, gy, u, v = nodes.gx, nodes.gy, nodes.u, nodes.v
    count = len(gx)
    lifted = nodes.lifted(lights).reshape(-1, 3)
    size = lights.size
    qq = size[:, None] ** 2 * (gx * gx + gy * gy)[None]  # [L, K] |q'|² (u, v orthonormal)
    starts = starts.detach()
    show = progress if progress is not None else len(row) * count > 8 * CHUNK_PAIRS
    for a, b in tqdm(_chunks(len(row), count), desc="shadow rays", unit="chunk", disable=not show, leave=False):
        i, l = row[a:b], col[a:b]
        p, n, ul, vl, sl = points[i] - lights.position[l], normals[i], u[l], v[l], size[l, None]  # [n, 3], [n, 1]
        pq = sl * ((p * ul).sum(-1, keepdim=True) * gx + (p * vl).sum(-1, keepdim=True) * gy)  # [n, K]
        nq = sl * ((n * ul).sum(-1, keepdim=True) * gx + (n * vl).sum(-1, keepdim=True) * gy)
        r2 = ((p * p).sum(-1, keepdim=True) - 2 * pq + qq[l]).clamp_min(1e-12)
        cos_s = (nq - (n * p).sum(-1, keepdim=True)).clamp_min(0)
        cos_c = (p * lights.normal[l]).sum(-1, keepdim=True).clamp_min(0).expand_as(r2)
        lit = (cos_s.detach() > 0) & (cos_c.detach() > 0)  # only these need a ray
        visible = torch.zeros_like(lit)
        flat = torch.nonzero(lit.reshape(-1))[:, 0]  # (pair, node), flattened
        pair = torch.div(flat, count, rounding_mode="floor")
        visible.view(-1)[flat] = segments_visible(scene.raycaster, starts.index_select(0, i.index_select(0, pair)),
                                                  lifted.index_select(0, l.index_select(0, pair) * count + flat % count))
        yield a, b, (cos_s, cos_c, r2), visible


def _plain_tensors(*tensors: torch.Tensor) -> bool:
    """Whether the op library's shadow rays take these as they are: float32 on the CPU."""
    return all(t.dtype == torch.float32 and t.device.type == "cpu" for t in tensors)


def _plain(points: torch.Tensor, normals: torch.Tensor, lights: Lights) -> bool:
    """Whether the shadowed model may run in the op library (:func:`_shadow_terms`): float32 on the CPU,
    and no gradient asked in the geometry (one in the powers still flows: they scale the result)."""
    geometry = (points, normals, lights.position, lights.normal, lights.size)
    return _plain_tensors(*geometry) and not (torch.is_grad_enabled() and any(t.requires_grad for t in geometry))


def _shadow_terms(scene, points, normals, starts, lights: Lights, nodes: _Nodes, row, col, progress):
    """:func:`_traced_pairs` in the op library (:func:`torchlight.ops.shadow_rays`), for
    :func:`_plain` inputs: yields ``(a, b, term, visible)`` for pairs ``a:b``, each node's unshadowed
    irradiance per unit power ``[n, K]`` (quadrature weight included) and which nodes they see."""
    count = len(nodes.gx)
    lifted = nodes.lifted(lights).reshape(-1, 3)
    show = progress if progress is not None else len(row) * count > 8 * CHUNK_PAIRS
    for a, b in tqdm(_chunks(len(row), count), desc="shadow rays", unit="chunk", disable=not show, leave=False):
        term, rays, index = ops.shadow_rays(points, normals, starts, lights.position, lights.normal, nodes.u, nodes.v,
                                            lights.size, nodes.gx, nodes.gy, nodes.weights, lifted, row[a:b], col[a:b])
        visible = torch.zeros(term.shape, dtype=torch.bool)
        visible.view(-1)[index] = rays_visible(scene.raycaster, rays)
        yield a, b, term, visible


def _node_terms(scene, points, normals, starts, lights: Lights, nodes: _Nodes, row, col, progress):
    """Per chunk of pairs ``a:b``: each node's unshadowed irradiance per unit power ``[n, K]`` (quadrature
    weight included; differentiable where the inputs are) and which nodes the receivers see, from the op
    library where the inputs allow (:func:`_shadow_terms`), else from the torch expressions."""
    if _plain(points, normals, lights):
        yield from _shadow_terms(scene, points, normals, starts, lights, nodes, row, col, progress)
        return
    for a, b, (cos_s, cos_c, r2), seen in _traced_pairs(scene, points, normals, starts, lights, nodes, row, col, progress):
        yield a, b, cos_s * cos_c / (math.pi * r2 * r2) * nodes.weights, seen


def _facing(points: torch.Tensor, normals: torch.Tensor, lights: Lights) -> torch.Tensor:
    """``[N, L]`` bool: the receiver may see some node of the light's square. A node lies within
    ``size / sqrt(2)`` of the light's centre, in its plane, so a receiver whose normal keeps the centre
    more than that behind it, or that lies behind the light's plane, gets nothing from it (the test is
    exact, not a cut-off)."""
    # Receiver -> light centre d = c - p per axis ([N, L] each: no [N, L, 3] products to sum over their
    # last axis, which cost half as much again; the same sums, bit for bit), its dot products with both normals.
    c, p, n, nc = (t.detach() for t in (lights.position, points, normals, lights.normal))
    d = [c[None, :, k] - p[:, None, k] for k in range(3)]
    toward = d[0] * n[:, None, 0] + d[1] * n[:, None, 1] + d[2] * n[:, None, 2]
    behind = d[0] * nc[None, :, 0] + d[1] * nc[None, :, 1] + d[2] * nc[None, :, 2]
    return (toward > -math.sqrt(0.5) * lights.size.detach()[None]) & (behind < 0)


def _reachable(points: torch.Tensor, normals: torch.Tensor, lights: Lights) -> torch.Tensor:
    """``[M]`` indices of the receivers some light can reach (:func:`_facing`)."""
    return torch.nonzero(_facing(points, normals, lights).any(1))[:, 0]


def transfer(d: torch.Tensor, n_s: torch.Tensor, n_c: torch.Tensor) -> torch.Tensor:
    """Eq. 2 per unit power for receiver → emitter vectors ``d`` ``[..., 3]``, receiver normals ``n_s`` and
    emitter normals ``n_c`` (broadcast against ``d``): ``[...]``."""
    r2 = (d * d).sum(-1).clamp_min(1e-12)
    cos_s = (d * n_s).sum(-1).clamp_min(0)
    cos_c = -(d * n_c).sum(-1)
    return cos_s * cos_c.clamp_min(0) / (math.pi * r2 * r2)


def node_irradiance(points, normals, samples, weights, lights: Lights, visible=None) -> torch.Tensor:
    """``[n, L]`` irradiance at receivers ``[n, 3]`` from each light, its nodes ``samples`` (``[L, K, 3]``
    or per receiver ``[n, L, K, 3]``) carrying ``weights`` ``[K]`` of its power; ``visible`` ``[n, L, K]``."""
    cos_s, cos_c, r2 = _geometry(points, normals, samples, lights.normal)
    e = cos_s * cos_c / (math.pi * r2 * r2) * weights
    if visible is not None:
        e = e * visible
    return e.sum(-1) * lights.power


def irradiance(points: torch.Tensor, normals: torch.Tensor, lights: Lights, *, scene=None,
               visible: torch.Tensor | None = None, samples_per_side: int = 3, penumbra_samples_per_side: int = 16,
               progress: bool | None = None, per_light: bool = False, point_form: bool = False) -> torch.Tensor:
    """Direct irradiance at receivers.

    Args:
        points, normals: ``[N, 3]`` receiver positions (metres) and unit normals.
        lights: the lights (``L`` of them); gradients flow to ``position`` and ``power``.
        scene: casts shadows when given (and ``visible`` is None); None means no occluders.
        visible: ``[N, L, K]`` bool from :func:`visibility`, to hold visibility fixed.
        samples_per_side: Gauss–Legendre nodes per edge of each light square (1 = point form).
        penumbra_samples_per_side: where ``scene`` casts shadows and a receiver sees only part of a light
            (penumbra), that light is integrated again with this many nodes per edge (0 = never).
        per_light: return ``[N, L]`` contributions instead of their sum.
        point_form: a luminaire's opening seen as its centre by every receiver (a square's form is
            ``samples_per_side=1``).

    Returns:
        ``[N]`` (or ``[N, L]``) irradiance in W/m² (power unit per m²).

    Lights that are a manufacturer's luminaire (``lights.luminaire``) shine by its photometry
    (:func:`torchlight.forward.luminaire.luminaire_irradiance`; the quadrature options are the square's).
    """
    if lights.mixed:  # a catalogue's design: each product's lights by its own photometry
        columns = points.new_zeros((points.shape[0], len(lights)))
        for index, part in lights.kinds():
            columns[:, index.to(points.device)] = irradiance(
                points, normals, part, scene=scene, visible=visible, samples_per_side=samples_per_side,
                progress=progress, per_light=True, point_form=point_form)
        return columns if per_light else columns.sum(-1)
    if lights.luminaire is not None:
        from torchlight.forward.luminaire import luminaire_irradiance

        if visible is not None:
            raise TorchlightError("irradiance: held visibility is for Lambertian lights; a luminaire traces its own")
        return luminaire_irradiance(points, normals, lights.position.to(points), lights.normal.to(points),
                                    lights.aims().to(points), lights.power.to(points), lights.luminaire, scene=scene,
                                    per_light=per_light, point_form=point_form)
    if scene is not None and visible is None:
        e = _shadowed_irradiance(points, normals, lights, scene, samples_per_side, penumbra_samples_per_side, progress)
        return e if per_light else e.sum(-1)
    e = None
    if visible is None and len(lights) and points.shape[0]:
        rows = _reachable(points, normals, lights)
        if len(rows) < 0.9 * points.shape[0]:  # the rest face away from every light, or lie behind it
            e = _unshadowed_irradiance(points[rows], normals[rows], lights, samples_per_side)
            e = e.new_zeros((points.shape[0], len(lights))).index_copy(0, rows, e)
    if e is None:
        e = _unshadowed_irradiance(points, normals, lights, samples_per_side, visible)
    return e if per_light else e.sum(-1)


def _unshadowed_irradiance(points, normals, lights: Lights, samples_per_side: int, visible=None) -> torch.Tensor:
    """:func:`irradiance` of Lambertian squares without shadow rays (none, or ``visible [N, L, K]`` held
    fixed), per light: ``[N, L]``."""
    samples, weights = light_sample_points(lights, samples_per_side)
    out = [node_irradiance(points[a:b], normals[a:b], samples, weights, lights, None if visible is None else visible[a:b])
           for a, b in _chunks(points.shape[0], samples.shape[0] * samples.shape[1])]
    return torch.cat(out) if out else points.new_zeros((0, len(lights)))


def _shadowed_irradiance(points, normals, lights: Lights, scene, samples_per_side: int,
                         penumbra_samples_per_side: int, progress) -> torch.Tensor:
    """:func:`irradiance` of Lambertian squares with shadow rays, per light: ``[N, L]``. Only the pairs
    some node may light are traced (:func:`_open_pairs`); the others are exactly 0."""
    nodes = _nodes(lights, samples_per_side)
    starts = points.detach() + SURFACE_OFFSET * normals.detach()
    row, col = _open_pairs(scene, points, normals, starts, lights, nodes)
    e, partial = _pair_irradiance(scene, points, normals, starts, lights, nodes, row, col, progress)
    if penumbra_samples_per_side > samples_per_side and bool(partial.any()):
        # A shadow edge crosses the light as seen from here: integrate that pair more finely.
        which = torch.nonzero(partial)[:, 0]
        fine, _ = _pair_irradiance(scene, points, normals, starts, lights, _nodes(lights, penumbra_samples_per_side),
                                   row[which], col[which], False)
        e = e.index_put((which,), fine)
    return e.new_zeros((points.shape[0], len(lights))).index_put((row, col), e)


def _pair_irradiance(scene, points, normals, starts, lights: Lights, nodes: _Nodes, row, col, progress):
    """For receiver-light pairs (``row [P]``, ``col [P]``): ``[P]`` irradiance of the light on its
    ``nodes`` with shadows, and ``[P]`` bool where the receiver sees some of its nodes but not all
    (penumbra, or the light crossing its horizon)."""
    out, partial = [], []
    for a, b, term, seen in _node_terms(scene, points, normals, starts, lights, nodes, row, col, progress):
        out.append((term * seen).sum(-1) * lights.power[col[a:b]])
        partial.append(seen.any(-1) & ~seen.all(-1))
    if not out:
        return points.new_zeros(0), torch.zeros(0, dtype=torch.bool, device=points.device)
    return torch.cat(out), torch.cat(partial)


def paired_visibility(scene, points: torch.Tensor, normals: torch.Tensor, lights: Lights, *,
                      samples_per_side: int = 16) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """For ``P`` receiver-light pairs (``points[p]``, normals ``[P, 3]``, light ``p`` of ``lights``): the
    light's quadrature nodes ``[P, K, 3]``, their weights ``[K]`` and which nodes the receiver sees
    ``[P, K]`` bool (False also where no light can arrive), on ``samples_per_side²`` nodes per light."""
    samples, weights = light_sample_points(lights, samples_per_side)  # [P, K, 3]
    samples, normal = samples.detach(), lights.normal.detach()
    visible = torch.zeros(samples.shape[:2], dtype=torch.bool, device=points.device)
    step = max(1, CHUNK_PAIRS // max(1, samples.shape[1]))
    plain = _plain_tensors(points, normals, samples, normal)
    for a in range(0, len(points), step):
        b = min(len(points), a + step)
        p, n = points[a:b].detach(), normals[a:b].detach()
        if plain:  # in the op library: the same rays, without [n, K] tensors
            rays, index = ops.paired_rays(p, n, samples[a:b], normal[a:b], SURFACE_OFFSET)
            visible.view(-1)[a * samples.shape[1] + index] = rays_visible(scene.raycaster, rays)
            continue
        lit = torch.nonzero(transfer(samples[a:b] - p[:, None], n[:, None], normal[a:b, None]) > 0)
        if len(lit):
            start = p[lit[:, 0]] + SURFACE_OFFSET * n[lit[:, 0]]
            end = samples[a:b][lit[:, 0], lit[:, 1]] + SURFACE_OFFSET * normal[a:b][lit[:, 0]]
            visible[a + lit[:, 0], lit[:, 1]] = segments_visible(scene.raycaster, start, end)
    return samples, weights, visible


def paired_irradiance(scene, points: torch.Tensor, normals: torch.Tensor, lights: Lights, *,
                      samples_per_side: int = 16) -> torch.Tensor:
    """``[P]`` irradiance at ``points[p]`` (normals ``[P, 3]``) from light ``p`` of ``lights`` alone (``P``
    of each: a list of receiver-light pairs), with shadows, on ``samples_per_side²`` nodes per light."""
    samples, weights, visible = paired_visibility(scene, points, normals, lights, samples_per_side=samples_per_side)
    e = transfer(samples - points[:, None], normals[:, None], lights.normal[:, None]) * weights * visible
    return e.sum(1) * lights.power


def texel_irradiance(scene, lights: Lights, **kwargs) -> torch.Tensor:
    """Direct irradiance at every covered atlas texel centre: ``[H, W]`` (0 outside the mask)."""
    rc, centre, normal = scene.texel_points()
    values = irradiance(centre, normal, lights.to(centre.device), scene=scene, **kwargs)
    out = torch.zeros(scene.atlas.size, dtype=values.dtype, device=values.device)
    out[rc[:, 0], rc[:, 1]] = values
    return out


def vertex_samples(scene, vertices=None, faces=None, face_plane=None):
    """Where per-vertex results are evaluated: one point per (vertex, plane) pair, a millimetre inside
    one of the plane's faces at that vertex.

    Args:
        scene: the scene; ``vertices [V, 3]`` m, ``faces [F, 3]`` and their ``face_plane [F]``: another
            tessellation of its surfaces (the mesh subdivided), or None for the scene's mesh.

    Returns:
        points ``[M, 3]``, normals ``[M, 3]``, plane ``[M]``, vertex ``[M]`` (input vertex index) and
        weight ``[M]`` (area of the plane's faces at the vertex).
    """
    if vertices is None:
        vertices, faces, face_plane = scene.mesh.vertices, scene.mesh.faces, scene.face_plane
    face_plane = torch.as_tensor(face_plane)
    face_normals, face_areas = face_normals_and_areas(vertices, faces)
    faces = torch.from_numpy(np.asarray(faces))
    corner_vertex = faces.reshape(-1)
    corner_face = torch.arange(len(faces)).repeat_interleave(3)
    key = corner_vertex * scene.num_mesh_planes + face_plane[corner_face]
    uniq, inverse = torch.unique(key, return_inverse=True)
    first = torch.full((len(uniq),), len(corner_vertex), dtype=torch.int64).scatter_reduce(
        0, inverse, torch.arange(len(corner_vertex)), reduce="amin")
    vertices = torch.from_numpy(np.asarray(vertices))
    vertex, face = corner_vertex[first], corner_face[first]
    toward = vertices[faces[face]].mean(1) - vertices[vertex]
    step = torch.clamp(0.25 * toward.norm(dim=-1, keepdim=True), max=1e-3)
    points = (vertices[vertex] + step * toward / toward.norm(dim=-1, keepdim=True).clamp_min(1e-12)).float()
    normals = torch.from_numpy(face_normals).float()[face]
    area = torch.from_numpy(face_areas).float()
    weight = torch.zeros(len(uniq)).index_add_(0, inverse, area[corner_face])
    return points, normals, face_plane[face], vertex, weight


def per_vertex(scene, vertex: torch.Tensor, weight: torch.Tensor, values: torch.Tensor, count: int | None = None) -> torch.Tensor:
    """Area-weighted mean of (vertex, plane) values per vertex: ``[count]`` (default: the scene's input
    vertices; 0 for unused vertices)."""
    count = len(scene.mesh.vertices) if count is None else count
    values = values.detach().float().cpu()
    total = torch.zeros(count).index_add_(0, vertex, values * weight)
    norm = torch.zeros(count).index_add_(0, vertex, weight)
    return torch.where(norm > 0, total / norm.clamp_min(1e-30), torch.zeros(()))


def vertex_irradiance(scene, lights: Lights, **kwargs) -> torch.Tensor:
    """Direct irradiance at every input vertex: ``[V]`` (0 for vertices no face uses).

    A vertex shared by several planes (a room corner) gets the area-weighted mean of the irradiance each
    plane receives there (see :func:`vertex_samples`).
    """
    points, normals, _, vertex, weight = vertex_samples(scene)
    device = scene.device
    values = irradiance(points.to(device), normals.to(device), lights.to(device), scene=scene, **kwargs)
    return per_vertex(scene, vertex, weight, values)

"""``torch.ops.torchlight`` wrappers, their fake (meta) kernels, and input checks.

The kernels live in ``csrc/`` (CPU always, CUDA when built with it); the dispatcher picks one by the
device of the inputs. Pure-torch references of the same functions are in :mod:`torchlight.reference`.
"""
from __future__ import annotations

import numpy as np
import torch

try:
    from torchlight import _C  # noqa: F401  (loading it registers the ops)
except ImportError as error:  # pragma: no cover - only when the build is missing or stale
    hint = " (the extension was built against another torch: rebuild it)" if "undefined symbol" in str(error) else ""
    raise ImportError(
        f"torchlight's op library could not be loaded{hint}: {error}\n"
        "Build it with: pip install --no-build-isolation -e ."
    ) from error


@torch.library.register_fake("torchlight::texel_coverage")
def _texel_coverage_fake(tri_xy, plane_tri_offsets, texel_plane):
    torch._check(tri_xy.dim() == 3 and tri_xy.shape[1] == 3 and tri_xy.shape[2] == 2)
    torch._check(texel_plane.dim() == 2)
    return tri_xy.new_empty(texel_plane.shape)


def texel_coverage(tri_xy: torch.Tensor, plane_tri_offsets: torch.Tensor, texel_plane: torch.Tensor) -> torch.Tensor:
    """Covered fraction of every atlas texel by its own plane's triangles.

    Args:
        tri_xy: ``[T, 3, 2]`` float32 triangle corners in atlas texel units (x = column, y = row);
            texel ``(row, col)`` is the unit square ``[col, col+1] x [row, row+1]``.
        plane_tri_offsets: ``[P + 1]`` int64; plane ``p`` owns triangles ``offsets[p]:offsets[p+1]``.
        texel_plane: ``[H, W]`` int64 plane owning each texel, ``-1`` for gutters.

    Returns:
        ``[H, W]`` float32 in ``[0, 1]``: the area of the texel inside its plane's triangles.
    """
    if tri_xy.dim() != 3 or tri_xy.shape[1:] != (3, 2):
        raise ValueError(f"texel_coverage: tri_xy must have shape [T, 3, 2], got {tuple(tri_xy.shape)}")
    if plane_tri_offsets.dim() != 1 or texel_plane.dim() != 2:
        raise ValueError("texel_coverage: plane_tri_offsets must be [P + 1] and texel_plane [H, W]")
    device = texel_plane.device
    return torch.ops.torchlight.texel_coverage(
        tri_xy.to(device=device, dtype=torch.float32),
        plane_tri_offsets.to(device=device, dtype=torch.int64),
        texel_plane.to(torch.int64),
    )


CONTOUR_MODES = ("exact", "ellipse", "ellipse-fit")  # how the vote op draws a contour (torchlight.inverse.params.LocateParams)
CONTOURS = (*CONTOUR_MODES, "cull")  # "cull": culling only (the pair count), for benchmarks


@torch.library.register_fake("torchlight::contour_candidates")
def _contour_candidates_fake(vote_pos, vote_normal, vote_irradiance, vote_plane, plane_frame, plane_grid, plane_allowed,
                             texel_mask, texel, power, contour):
    count = torch.library.get_ctx().new_dynamic_size()
    return vote_plane.new_empty((count,)), vote_plane.new_empty((count,)), vote_plane.new_empty(())


def contour_candidates(vote_pos: torch.Tensor, vote_normal: torch.Tensor, vote_irradiance: torch.Tensor,
                       vote_plane: torch.Tensor, plane_frame: torch.Tensor, plane_grid: torch.Tensor,
                       texel_mask: torch.Tensor, *, texel: float, power: float, plane_allowed: torch.Tensor | None = None,
                       contour: str = "exact") -> tuple[torch.Tensor, torch.Tensor, int]:
    """Texels crossed by the iso-irradiance contour of every vote point on every other plane.

    Vote point s with target E_s votes for texel x of plane P when ``E(s, ·) − E_s`` (paper eq. 2, a
    light of power ``power`` on P) changes sign over x's four corners (``contour="exact"``), or, with
    ``contour="ellipse"`` / ``"ellipse-fit"``, for the texels that the paper's deformed ellipse (eq. 3,
    from the vote table or fitted per pair; :mod:`torchlight.contour`) passes through. The kernel
    culls (vote, plane) pairs first: the vote's own plane, planes behind the vote's tangent plane, planes
    the vote is behind, and empty contours (closed-form maximum, docs/how-it-works.md, "The brightest point").

    Args:
        vote_pos, vote_normal: ``[S, 3]`` vote points (metres) and unit normals.
        vote_irradiance: ``[S]`` target E_s (W/m²); points with E_s <= 0 cast no votes.
        vote_plane: ``[S]`` int64 each vote's own plane.
        plane_frame: ``[P, 4, 3]`` origin, u, v, normal per plane.
        plane_grid: ``[P, 4]`` int64 atlas (row0, col0, rows, cols) per plane.
        texel_mask: ``[H, W]`` bool, texels that may receive votes.
        texel: texel size (m); power: standard light power (W).
        plane_allowed: ``[P]`` bool, planes that may receive votes (default all).

    Returns:
        ``(vote_index [K], texel_index [K], pairs)``: the vote and the flat atlas texel ``row·W + col`` of
        every candidate, ordered by vote, plane, row, column; and the number of pairs left after culling.
    """
    if contour not in CONTOURS:
        raise ValueError(f"contour must be one of {CONTOURS}, got {contour!r}")
    device = vote_pos.device
    if plane_allowed is None:
        plane_allowed = torch.ones(plane_frame.shape[0], dtype=torch.bool, device=device)
    # Until a device has its own kernel, run there on the CPU kernel (a host round trip).
    run_on = device if has_kernel("contour_candidates", device) else torch.device("cpu")
    f32 = lambda t: t.to(device=run_on, dtype=torch.float32).contiguous()  # noqa: E731
    i64 = lambda t: t.to(device=run_on, dtype=torch.int64)  # noqa: E731
    b8 = lambda t: t.to(device=run_on, dtype=torch.bool)  # noqa: E731
    vote, texel_index, pairs = torch.ops.torchlight.contour_candidates(
        f32(vote_pos), f32(vote_normal), f32(vote_irradiance), i64(vote_plane), f32(plane_frame), i64(plane_grid),
        b8(plane_allowed), b8(texel_mask), float(texel), float(power), contour)
    return vote.to(device), texel_index.to(device), int(pairs)


@torch.library.register_fake("torchlight::luminaire_contour_candidates")
def _luminaire_contour_candidates_fake(vote_pos, vote_normal, vote_irradiance, vote_plane, plane_frame, plane_grid,
                                       plane_allowed, texel_mask, texel, power, c_grid, gamma_grid, table):
    count = torch.library.get_ctx().new_dynamic_size()
    return vote_plane.new_empty((count,)), vote_plane.new_empty((count,)), vote_plane.new_empty(())


def luminaire_contour_candidates(vote_pos: torch.Tensor, vote_normal: torch.Tensor, vote_irradiance: torch.Tensor,
                                 vote_plane: torch.Tensor, plane_frame: torch.Tensor, plane_grid: torch.Tensor,
                                 texel_mask: torch.Tensor, luminaire, *, texel: float, power: float,
                                 plane_allowed: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor, int]:
    """:func:`contour_candidates` (``contour="exact"``) for a photometric luminaire of flux ``power``
    (a :class:`torchlight.forward.luminaire.Luminaire`) mounted on each plane, aimed along the plane's
    normal with C = 0 along its ``u``: texels whose corners straddle E(s, ·) = E_s, E the luminaire's
    illuminance (csrc/luminaire_math.h). Same arguments and result."""
    device = vote_pos.device
    if plane_allowed is None:
        plane_allowed = torch.ones(plane_frame.shape[0], dtype=torch.bool, device=device)
    run_on = device if has_kernel("luminaire_contour_candidates", device) else torch.device("cpu")
    f32 = lambda t: t.to(device=run_on, dtype=torch.float32).contiguous()  # noqa: E731
    f64 = lambda t: t.to(device=run_on, dtype=torch.float64).contiguous()  # noqa: E731
    vote, texel_index, pairs = torch.ops.torchlight.luminaire_contour_candidates(
        f32(vote_pos), f32(vote_normal), f32(vote_irradiance), vote_plane.to(run_on, torch.int64), f32(plane_frame),
        plane_grid.to(run_on, torch.int64), plane_allowed.to(run_on, torch.bool), texel_mask.to(run_on, torch.bool),
        float(texel), float(power), f64(luminaire.c), f64(luminaire.gamma), f64(luminaire.table))
    return vote.to(device), texel_index.to(device), int(pairs)


def has_kernel(op: str, device: torch.device) -> bool:
    """Whether ``torchlight::op`` has a kernel for ``device``'s type in this build."""
    key = {"cpu": "CPU", "cuda": "CUDA"}.get(device.type)
    return key is not None and torch._C._dispatch_has_kernel_for_dispatch_key(f"torchlight::{op}", key)


@torch.library.register_fake("torchlight::deformed_ellipses")
def _deformed_ellipses_fake(alpha, ratio, method):
    torch._check(alpha.dim() == 1 and ratio.dim() == 1)
    return alpha.new_empty((alpha.shape[0], 4), dtype=torch.float64)


@torch.library.register_fake("torchlight::poisson_disc")
def _poisson_disc_fake(position, plane, order, radius):
    torch._check(position.dim() == 2 and position.shape[1] == 3)
    return plane.new_empty(plane.shape, dtype=torch.bool)


def poisson_disc(position: torch.Tensor, plane: torch.Tensor, order: torch.Tensor, radius: float) -> torch.Tensor:
    """Dart throwing: the candidates taken in ``order``, each kept unless an already kept point of its
    own plane lies closer than ``radius`` (squared distance in float32, ``(dx² + dy²) + dz² < r²``).

    Args:
        position: ``[N, 3]`` candidate points (metres).
        plane: ``[N]`` int64 plane of each (>= 0); points of different planes never exclude each other.
        order: ``[N]`` int64, a permutation of ``0..N-1``: the order the darts land in.
        radius: the disc radius (m).

    Returns:
        ``[N]`` bool on the CPU, the kept points (no two of a plane closer than ``radius``, and every
        dropped point within ``radius`` of a kept one that came earlier).
    """
    if position.dim() != 2 or position.shape[1] != 3:
        raise ValueError(f"poisson_disc: position must have shape [N, 3], got {tuple(position.shape)}")
    cpu = torch.device("cpu")
    return torch.ops.torchlight.poisson_disc(position.to(cpu, torch.float32).contiguous(), plane.to(cpu, torch.int64),
                                             order.to(cpu, torch.int64), float(radius))


@torch.library.register_fake("torchlight::wall_blocks")
def _wall_blocks_fake(plane, lo, hi, square, origin, axes, deviation, holes, offset, shape, texel, min_cosine):
    return plane.new_empty(plane.shape, dtype=torch.bool)


def wall_blocks(plane: torch.Tensor, lo: torch.Tensor, hi: torch.Tensor, square: torch.Tensor, *, origin: torch.Tensor,
                axes: torch.Tensor, deviation: torch.Tensor, holes: torch.Tensor, offset: torch.Tensor,
                shape: torch.Tensor, texel: float, min_cosine: float) -> torch.Tensor:
    """Whether plane ``plane[m]`` blocks every segment from the box ``lo[m]..hi[m]`` to the convex hull of
    ``square[m]`` (the wall test of :mod:`torchlight.forward.walls`): both ends of every segment clear the
    plane by twice its ``deviation`` on opposite sides, the corner-to-corner segments cross it at a cosine
    of at least ``min_cosine``, and every texel under their crossings (widened by what the deviation can
    shift them) is solid.

    Args:
        plane: ``[M]`` int64; lo, hi: ``[M, 3]`` and square: ``[M, 4, 3]`` metres.
        origin: ``[P, 3]``; axes: ``[P, 3, 3]`` (u, v, n); deviation: ``[P]`` metres (inf: blocks nothing).
        holes: ``[H + 1, W + 1]`` int64 summed-area table of texels that are not solid.
        offset, shape: ``[P, 2]`` int64 the planes' atlas blocks (row, column); texel: metres.

    Returns:
        ``[M]`` bool on the CPU.
    """
    cpu = torch.device("cpu")
    f64 = lambda t: t.to(cpu, torch.float64).contiguous()  # noqa: E731
    i64 = lambda t: t.to(cpu, torch.int64).contiguous()  # noqa: E731
    return torch.ops.torchlight.wall_blocks(i64(plane), f64(lo), f64(hi), f64(square), f64(origin), f64(axes),
                                            f64(deviation), i64(holes), i64(offset), i64(shape), float(texel),
                                            float(min_cosine))


@torch.library.register_fake("torchlight::shadow_rays")
def _shadow_rays_fake(points, normals, starts, light_position, light_normal, u, v, size, gx, gy, weights, ends, row, col):
    rays = torch.library.get_ctx().new_dynamic_size()
    return (points.new_empty((row.shape[0], gx.shape[0])), points.new_empty((rays, 6)), row.new_empty((rays,)))


def shadow_rays(points, normals, starts, light_position, light_normal, u, v, size, gx, gy, weights, ends, row, col):
    """For receiver-light pairs (receiver ``row[p]``, light ``col[p]``, ``[P]`` int64): each of the light's
    ``K`` quadrature nodes' unshadowed share of its irradiance per unit power, ``term [P, K]``
    (w_k cos_s cos_c / (pi r^4), 0 where the cosines let no light through), and a shadow ray for every
    node that does: ``rays [R, 6]`` (start, end - start, float32) and ``ray_index [R]`` (p * K + k), pair by
    pair. Float32 on the CPU, in the order of :func:`torchlight.forward.direct._traced_pairs`' torch.

    Args:
        points, normals, starts: ``[N, 3]`` receivers, unit normals, lifted ray starts (metres).
        light_position, light_normal, u, v: ``[L, 3]``; size: ``[L]``: the lights' squares.
        gx, gy, weights: ``[K]`` node coordinates (units of the edge) and weights.
        ends: ``[L * K, 3]`` the nodes lifted off their lights, where the rays end.
    """
    cpu = torch.device("cpu")
    f32 = lambda t: t.detach().to(cpu, torch.float32).contiguous()  # noqa: E731
    i64 = lambda t: t.to(cpu, torch.int64).contiguous()  # noqa: E731
    return torch.ops.torchlight.shadow_rays(*(f32(t) for t in (points, normals, starts, light_position, light_normal, u,
                                                                 v, size, gx, gy, weights, ends)), i64(row), i64(col))


@torch.library.register_fake("torchlight::paired_rays")
def _paired_rays_fake(points, normals, samples, light_normal, surface_offset):
    rays = torch.library.get_ctx().new_dynamic_size()
    return points.new_empty((rays, 6)), points.new_empty((rays,), dtype=torch.int64)


def paired_rays(points, normals, samples, light_normal, surface_offset: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Shadow rays of ``P`` receiver-light pairs that each have their own nodes ``samples [P, K, 3]``
    (receivers ``points``, unit ``normals``, the lights' ``light_normal``, ``[P, 3]``): a ray for every
    node whose transfer (:func:`torchlight.forward.direct.transfer`) is positive, both ends lifted by
    ``surface_offset`` m along their normals: ``rays [R, 6]`` (start, end - start, float32)
    and ``ray_index [R]`` (p * K + k), as :func:`torchlight.forward.direct.paired_visibility`'s torch
    computed them, on the CPU."""
    f32 = lambda t: t.detach().to("cpu", torch.float32).contiguous()  # noqa: E731
    return torch.ops.torchlight.paired_rays(f32(points), f32(normals), f32(samples), f32(light_normal),
                                            float(surface_offset))


@torch.library.register_fake("torchlight::best_transfer")
def _best_transfer_fake(points, normals, places, place_normals):
    return points.new_empty((points.shape[0],))


def best_transfer(points, normals, places, place_normals) -> torch.Tensor:
    """``[S]`` float64: the most irradiance per unit power a Lambertian light (eq. 2, no shadows) at any of
    ``places [C, 3]`` (facing ``place_normals``) gives each receiver ``points [S, 3]`` (unit ``normals``);
    0 where none does. Places too far to beat a first estimate are not evaluated (eq. 2 is at most
    1 / (pi r^2)): the same maximum in a fraction of the [S, C] work. On the CPU."""
    f64 = lambda t: t.detach().to("cpu", torch.float64).contiguous()  # noqa: E731
    return torch.ops.torchlight.best_transfer(f64(points), f64(normals), f64(places), f64(place_normals))


@torch.library.register_fake("torchlight::csv_numbers")
def _csv_numbers_fake(text, columns, width):
    rows = torch.library.get_ctx().new_dynamic_size()
    return text.new_empty((rows, len(columns)), dtype=torch.float64), text.new_empty((), dtype=torch.bool)


def csv_numbers(body: str, columns: list[int], width: int) -> np.ndarray | None:
    """``[R, len(columns)]`` float64: cells ``columns`` of the rows of a plain CSV ``body`` (no header), rows
    of ``width`` cells each a decimal number, ``nan`` or empty (NaN), empty lines skipped; None where the
    body is not of that plain form (quotes, a leading ``+``, other text, rows of other lengths: read it
    another way). The same doubles as numpy's reader (both round correctly), in one pass."""
    text = torch.frombuffer(bytearray(body.encode("utf-8")), dtype=torch.uint8) if body else torch.zeros(0, dtype=torch.uint8)
    values, ok = torch.ops.torchlight.csv_numbers(text, [int(c) for c in columns], int(width))
    return values.numpy() if bool(ok) else None

"""The paper's deformed ellipse (eqs. 3, 4, 8) and its vote table, in pure torch and through the op.

All shapes live in the normalised frame of a (vote point, plane) pair (docs/how-it-works.md, "Scale invariance"): plane
coordinates divided by the vote point's height h above the plane, origin at the foot of the
perpendicular, y along the receiver's tilt, x across it. There ``e(x, y) = max(0, y sinα + cosα) /
(1 + x² + y²)²`` and the contour of a target ``e_s = ratio · e_max(α)`` is modelled by eq. 3,
``(x, y) = (a sin t, y_m + b (cos t + d cos 2t))``.

:func:`deformed_ellipses` runs the C++ kernel (``csrc/deformed_ellipse.h``: the paper's per-vote fit
or the vote table); the functions here are its float64 reference and the measures the tests use.
"""
from __future__ import annotations

import math

import torch

from torchlight import ops

SAMPLES = 20          # line searches per fit, the paper's k (Fig. 3); kEllipseSamples in C++
BISECTION_STEPS = 60  # kBisectionSteps
FIT_ITERATIONS = 40   # kFitIterations
METHODS = ("fit", "table")


def brightest_offset(alpha: torch.Tensor) -> torch.Tensor:
    """``v_q`` of the brightest point ``(0, v_q)`` (docs/how-it-works.md, "The brightest point"); ``alpha [N]`` radians."""
    return brightest_offset_at(torch.cos(alpha), torch.sin(alpha))


def brightest_offset_at(cos_a: torch.Tensor, sin_a: torch.Tensor, floor: float = 0.0) -> torch.Tensor:
    """``v_q`` (in heights h) of the brightest point for a plane seen at angle α, given ``cos α`` and
    ``sin α`` (any shape, ``sin α >= 0``: the in-plane tilt of the vote's normal). ``floor``: the least
    denominator, which reaches 0 only for a plane seen from behind (``cos α < 0``) edge on."""
    c, s = cos_a, sin_a
    return s / (2 * c + torch.sqrt(4 * c * c + 3 * s * s)).clamp_min(floor)


def brightest(alpha: torch.Tensor) -> torch.Tensor:
    """``e_max(α)``, the brightest normalised irradiance a plane at angle α can receive."""
    vq = brightest_offset(alpha)
    return (vq * torch.sin(alpha) + torch.cos(alpha)) / (1 + vq * vq) ** 2


def normalised_irradiance(x: torch.Tensor, y: torch.Tensor, alpha: torch.Tensor) -> torch.Tensor:
    """``e(x, y)`` at normalised plane points (broadcasting)."""
    lit = (y * torch.sin(alpha) + torch.cos(alpha)).clamp_min(0)
    return lit / (1 + x * x + y * y) ** 2


def contour_samples(alpha: torch.Tensor, ratio: torch.Tensor, k: int = SAMPLES) -> tuple[torch.Tensor, torch.Tensor]:
    """The paper's k line searches (§3.3): points of the contour ``e = ratio · e_max`` on rays from q at
    angles ``2πi/k`` (direction ``(sin θ, cos θ)``), by bisection.

    Args: ``alpha [N]`` radians, ``ratio [N]`` in (0, 1). Returns ``x, y [N, k]`` float64.
    """
    alpha, ratio = alpha.double()[:, None], ratio.double()[:, None]
    vq = brightest_offset(alpha)
    e_s = ratio * brightest(alpha)
    theta = torch.arange(k, dtype=torch.float64) * (2 * math.pi / k)
    dx, dy = torch.sin(theta), torch.cos(theta)
    lo = torch.zeros(alpha.shape[0], k, dtype=torch.float64)
    hi = (torch.sqrt((e_s ** (-2.0 / 3.0) - 1).clamp_min(0)) + vq.abs()).expand(-1, k).clone()
    for _ in range(BISECTION_STEPS):
        m = 0.5 * (lo + hi)
        inside = normalised_irradiance(m * dx, vq + m * dy, alpha) >= e_s
        lo, hi = torch.where(inside, m, lo), torch.where(inside, hi, m)
    rho = 0.5 * (lo + hi)
    return rho * dx, vq + rho * dy


def sampson_residual(p: torch.Tensor, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """First-order distance of samples ``[N, k]`` to the curve ``p [N, 4]`` = (a, b, d, y_m): eq. 4
    squared, ``(y − y_mid(x))²/b² + x²/a² − 1`` with ``y_mid = y_m + b d (1 − 2x²/a²)``, so one
    function covers both halves (docs/how-it-works.md, "The deformed ellipse"), divided by its gradient's norm."""
    a, b, d, y_m = (p[:, i:i + 1] for i in range(4))
    q = x * x / (a * a)
    dy = y - (y_m + b * d * (1 - 2 * q))
    g = dy * dy / (b * b) + q - 1
    gy = 2 * dy / (b * b)
    gx = gy * 4 * b * d * x / (a * a) + 2 * x / (a * a)
    return g / torch.sqrt(gx * gx + gy * gy + 1e-300)


def fit_ellipses(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Eq. 8: fit (a, b, d, y_m) to contour samples ``x, y [N, k]``, Levenberg-Marquardt on the Sampson
    distances; the same start, steps and stopping rule as ``fit_deformed_ellipse`` in C++.

    Returns ``[N, 4]`` float64.
    """
    n = x.shape[0]
    ymax, ymin = y.max(1).values, y.min(1).values
    b0, m0 = 0.5 * (ymax - ymin), 0.5 * (ymax + ymin)
    widest = x.abs().argmax(1, keepdim=True)
    a0, yw = x.abs().gather(1, widest)[:, 0], y.gather(1, widest)[:, 0]
    p = torch.stack([a0, b0, (m0 - yw) / (2 * b0), 0.5 * (m0 + yw)], 1)
    lam = torch.full((n,), 1e-3, dtype=torch.float64)
    r = sampson_residual(p, x, y)
    cost = (r * r).sum(1)
    running = torch.ones(n, dtype=torch.bool)
    eye = torch.eye(4, dtype=torch.float64)
    for _ in range(FIT_ITERATIONS):
        jac = torch.empty(n, x.shape[1], 4, dtype=torch.float64)
        for j in range(4):
            h = 1e-6 * p[:, j].abs().clamp_min(1e-3)
            step = eye[j] * h[:, None]
            jac[:, :, j] = (sampson_residual(p + step, x, y) - sampson_residual(p - step, x, y)) / (2 * h[:, None])
        A = jac.transpose(1, 2) @ jac
        g = (jac.transpose(1, 2) @ r[..., None])[..., 0]
        pending = running.clone()
        for _ in range(8):
            if not pending.any():
                break
            M = A + lam[:, None, None] * torch.diag_embed(torch.diagonal(A, dim1=1, dim2=2))
            solved = torch.linalg.det(M).abs() > 0
            step = torch.linalg.solve(torch.where(solved[:, None, None], M, eye), -g)
            q = p + step
            ok = pending & solved & (q[:, 0] > 0) & (q[:, 1] > 0)
            rq = sampson_residual(torch.where(ok[:, None], q, p), x, y)
            cq = (rq * rq).sum(1)
            accept = ok & (cq < cost)
            p = torch.where(accept[:, None], q, p)
            r = torch.where(accept[:, None], rq, r)
            cost = torch.where(accept, cq, cost)
            lam = torch.where(pending, torch.where(accept, lam * 0.3, lam * 10), lam)
            pending = pending & ~accept
        running = running & ~pending  # no step lowered the cost: done
        if not running.any():
            break
    return p


def fit_contour_ellipses(alpha: torch.Tensor, ratio: torch.Tensor) -> torch.Tensor:
    """The paper's direct per-vote fit in pure torch: line searches, then eq. 8. ``[N] -> [N, 4]``."""
    return fit_ellipses(*contour_samples(alpha, ratio))


def ellipse_points(p: torch.Tensor, count: int = 512) -> tuple[torch.Tensor, torch.Tensor]:
    """Eq. 3 at ``count`` uniform t for every ellipse ``p [N, 4]``: ``x, y [N, count]``."""
    t = torch.arange(count, dtype=torch.float64) * (2 * math.pi / count)
    a, b, d, y_m = (p[:, i:i + 1].double() for i in range(4))
    return a * torch.sin(t), y_m + b * (torch.cos(t) + d * torch.cos(2 * t))


def _distance_to_polygon(px, py, qx, qy):
    """Distance of points ``[N, m]`` to closed polygons ``[N, n]`` (float64)."""
    ex, ey = torch.roll(qx, -1, 1) - qx, torch.roll(qy, -1, 1) - qy
    t = ((px[:, :, None] - qx[:, None]) * ex[:, None] + (py[:, :, None] - qy[:, None]) * ey[:, None])
    t = (t / (ex * ex + ey * ey + 1e-300)[:, None]).clamp(0, 1)
    dx = px[:, :, None] - (qx[:, None] + t * ex[:, None])
    dy = py[:, :, None] - (qy[:, None] + t * ey[:, None])
    return torch.sqrt(dx * dx + dy * dy).min(2).values


def curve_distance(px: torch.Tensor, py: torch.Tensor, qx: torch.Tensor, qy: torch.Tensor,
                   chunk: int = 64) -> torch.Tensor:
    """Mean distance from closed curve p to closed curve q, weighted by p's arc length: ``[N]``."""
    out = []
    for i in range(0, px.shape[0], chunk):
        sl = slice(i, i + chunk)
        seg = torch.hypot(torch.roll(px[sl], -1, 1) - px[sl], torch.roll(py[sl], -1, 1) - py[sl])
        d = _distance_to_polygon(px[sl], py[sl], qx[sl], qy[sl])
        out.append((d * seg).sum(1) / seg.sum(1))
    return torch.cat(out) if out else px.new_zeros(0)


def fit_error(alpha: torch.Tensor, ratio: torch.Tensor, ellipses: torch.Tensor, contour_points: int = 720) -> torch.Tensor:
    """Mean distance of the ellipses ``[N, 4]`` to the true contours, as a fraction of the major axis 2a
    (the true contour traced by ``contour_points`` line searches): ``[N]``."""
    tx, ty = contour_samples(alpha, ratio, contour_points)
    ex, ey = ellipse_points(ellipses)
    return curve_distance(ex, ey, tx, ty) / (2 * ellipses[:, 0].double())


def deformed_ellipses(alpha: torch.Tensor, ratio: torch.Tensor, method: str = "table") -> torch.Tensor:
    """Eq. 3 ellipses for contours in the normalised frame, from the C++ kernel.

    Args:
        alpha: ``[N]`` radians in [0, π), the angle between the receiver's normal and the plane's −normal.
        ratio: ``[N]`` in (0, 1), target ``e_s / e_max(α)``.
        method: ``"fit"`` (the paper's per-vote fit, §3.3) or ``"table"`` (the vote table, §5.1.2;
            entries outside its range are fitted).

    Returns:
        ``[N, 4]`` float64 ``(a, b, d, y_m)`` in units of the vote point's height.
    """
    if method not in METHODS:
        raise ValueError(f"deformed_ellipses: method must be one of {METHODS}, got {method!r}")
    alpha, ratio = torch.as_tensor(alpha, dtype=torch.float64), torch.as_tensor(ratio, dtype=torch.float64)
    if alpha.shape != ratio.shape or alpha.dim() != 1:
        raise ValueError(f"deformed_ellipses: alpha and ratio must be [N] of one length, got "
                         f"{tuple(alpha.shape)} and {tuple(ratio.shape)}")
    if not bool(((alpha >= 0) & (alpha < math.pi)).all()):
        raise ValueError("deformed_ellipses: alpha must lie in [0, pi) radians")
    if not bool(((ratio > 0) & (ratio < 1)).all()):
        raise ValueError("deformed_ellipses: ratio must lie in (0, 1) (1 is a point, 0 or less no contour)")
    run_on = alpha.device if ops.has_kernel("deformed_ellipses", alpha.device) else torch.device("cpu")
    return torch.ops.torchlight.deformed_ellipses(alpha.to(run_on), ratio.to(run_on), method).to(alpha.device)

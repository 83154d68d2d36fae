"""Reading the vote patterns (paper §4.4, Figs. 4 and 7): is the standard power too small, too large, or fine?

The paper reads the picture: with too small a power the ellipses do not reach the light, and fronts of
non-intersecting ellipses ring a hole; with too large a power they cross everywhere and no clear
cluster emerges. Both readings have a number behind them, measured on one voting pass (the paper's):

- **Reach** (too small). A standard light can give a point at most ``E_reach(s)``, the brightest value
  any point of any plane in front of it can send (the closed-form maximum of docs/how-it-works.md, "The brightest point", clamped to
  the plane's rectangle). A point with ``E_s > E_reach`` has no ellipse at all: it is in the hole. One
  light of the standard power never makes ``q = E_s / E_reach`` exceed 1 (only several lights adding up
  can), so the atlas's reach, the 99.9th percentile of q over the lit points, is about the true power
  over the standard one where lights stand apart, and up to about twice that where they overlap.
- **Power factor** (too large). Each cluster is a light of the standard power; non-negative least
  squares on the target scales each one. Where the ellipses are too large every cluster's light
  over-explains its points and gets a scale well under 1; the atlas's power factor is the median scale
  weighted by the clusters' fitted power (clusters fitted under ``NOISE_SCALE`` left out).
- **Contrast**, for the picture: the cluster's smoothed votes over their mean 0.3–1 m around it on its
  plane (no clear peak: near 1).

Verdicts: ``too small`` when the reach exceeds ``SMALL_REACH``, ``too large`` when the power factor is
under ``LARGE_FACTOR``, ``unclear`` when the pass found no cluster at all, else ``fine``. Per cluster: ``noise`` when the least squares gives it under
``NOISE_SHARE`` of the clusters' fitted power, ``too small`` when most of its brightest points have no ellipse or its scale is over 2,
``too large`` when its scale is under ``LARGE_FACTOR``.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

import torch

from torchlight.contour import brightest_offset_at
from torchlight.forward.direct import irradiance, transfer
from torchlight.inverse.extract import smooth_votes
from torchlight.forward.lights import Lights
from torchlight.inverse.powers import nonnegative_least_squares

SMALL_REACH = 3.0   # reach above this: more light at some point than three standard lights can give it
LARGE_FACTOR = 0.5  # power factor below this: the clusters' lights need under half the standard power
NOISE_SCALE = 0.05  # clusters fitted below this scale take no part in the power factor
NOISE_SHARE = 0.05  # a cluster with less than this share of the clusters' fitted power is reported as noise


@dataclass
class ClusterDiagnosis:
    """One cluster of the voting pass: where, how strong, and what its pattern says."""

    position: list
    plane: int
    votes: float
    scale: float        # fitted power / standard power (non-negative least squares over all clusters)
    unreached: float    # fraction of its brightest points that have no ellipse at all (the hole)
    contrast: float     # peak smoothed votes / their mean 0.3-1 m around it on its plane
    verdict: str        # "fine", "too small", "too large" or "noise"


@dataclass
class Diagnosis:
    """The reading of one voting pass at one standard power (see the module docstring)."""

    power: float
    verdict: str         # "too small", "too large", "fine", or "unclear" (no cluster to read)
    reach: float         # 99.9th percentile of E_s / E_reach over the lit vote points
    unreached: float     # fraction of the lit vote points with no ellipse on any plane
    power_factor: float  # fitted-power-weighted median scale of the clusters over NOISE_SCALE (nan: no clusters)
    clusters: list = field(default_factory=list)
    votes: torch.Tensor | None = field(default=None, repr=False)
    lights: Lights | None = field(default=None, repr=False)

    def as_dict(self) -> dict:
        return {"power": self.power, "verdict": self.verdict, "reach": self.reach, "unreached": self.unreached,
                "power_factor": self.power_factor, "thresholds": {"small_reach": SMALL_REACH, "large_factor": LARGE_FACTOR},
                "clusters": [asdict(c) for c in self.clusters]}

    def summary(self) -> str:
        why = {"too small": f"reach {self.reach:.2f} > {SMALL_REACH:g}: the brightest points need more than a standard "
                            "light can give them from any plane (the ellipses do not reach; a hole ringed by fronts)",
               "too large": f"power factor {self.power_factor:.2f} < {LARGE_FACTOR:g}: every cluster's light "
                            "over-explains its points (ellipses too large, crossing everywhere)",
               "fine": f"reach {self.reach:.2f}, power factor {self.power_factor:.2f}",
               "unclear": f"the voting pass found no cluster (reach {self.reach:.2f}); try a lower --threshold"}[self.verdict]
        return f"standard power {self.power:.4g} W looks {self.verdict}: {why}"


def reach_ratio(scene, position: torch.Tensor, normal: torch.Tensor, own_plane: torch.Tensor, target: torch.Tensor,
                power: float, chunk: int = 2048, allowed: torch.Tensor | None = None) -> torch.Tensor:
    """``q = E_s / E_reach(s)``: ``[S]``, the target over the most a standard light on any other plane
    (in front of the point, within the plane's rectangle, visibility ignored) can give the point.

    Args: ``position, normal [S, 3]``, ``own_plane [S]``, ``target [S]`` W/m², ``power`` W;
    ``allowed [P]`` bool: only these planes hold lights (a mount).
    """
    planes = scene.planes
    origin, u, v, n_c = (t.double() for t in (planes.origin, planes.u, planes.v, planes.normal))
    extent = planes.extent.double()
    out = []
    for a in range(0, position.shape[0], chunk):
        s, n_s = position[a:a + chunk].double(), normal[a:a + chunk].double()
        rel = s[:, None] - origin[None]                                  # [S, P, 3]
        h = (rel * n_c).sum(-1)
        foot_u, foot_v = (rel * u).sum(-1), (rel * v).sum(-1)
        tilt_u, tilt_v = n_s @ u.T, n_s @ v.T                            # in-plane part of n_s
        tilt = torch.sqrt(tilt_u**2 + tilt_v**2)
        cos_a = -(n_s @ n_c.T)
        vq = brightest_offset_at(cos_a, tilt, 1e-12)
        step = h * vq / tilt.clamp_min(1e-12)
        qu = (foot_u + step * tilt_u).clamp(torch.zeros_like(foot_u), extent[None, :, 0].expand_as(foot_u))
        qv = (foot_v + step * tilt_v).clamp(torch.zeros_like(foot_v), extent[None, :, 1].expand_as(foot_v))
        c = origin[None] + qu[..., None] * u[None] + qv[..., None] * v[None]
        e = power * transfer(c - s[:, None], n_s[:, None], n_c[None])
        e = torch.where(h > 1e-6, e, torch.zeros_like(e))
        if allowed is not None:
            e = e * allowed.to(e)
        e[torch.arange(s.shape[0]), own_plane[a:a + chunk]] = 0.0
        out.append(target[a:a + chunk].double() / e.max(1).values.clamp_min(1e-300))
    return torch.cat(out).float() if out else target.new_zeros(0)


def _weighted_median(values: torch.Tensor, weights: torch.Tensor) -> float:
    order = torch.argsort(values)
    cumulative = torch.cumsum(weights[order], 0)
    return float(values[order][torch.searchsorted(cumulative, cumulative[-1] / 2).clamp(max=len(values) - 1)])


def _contrast(scene, smoothed: torch.Tensor, position: torch.Tensor, plane: int) -> float:
    atlas, planes = scene.atlas, scene.planes
    x, y = atlas.plane_texels(planes, plane, position)
    row, col = atlas.offset[plane, 0] + torch.floor(y).long(), atlas.offset[plane, 1] + torch.floor(x).long()
    radius = int(math.ceil(1.0 / atlas.texel))
    r0, c0 = max(int(row) - radius, 0), max(int(col) - radius, 0)
    window = smoothed[r0:int(row) + radius + 1, c0:int(col) + radius + 1]
    own = (atlas.texel_plane[r0:int(row) + radius + 1, c0:int(col) + radius + 1] == plane)
    rr, cc = torch.meshgrid(torch.arange(window.shape[0]) + r0 - row, torch.arange(window.shape[1]) + c0 - col, indexing="ij")
    distance = torch.hypot(rr.float(), cc.float()) * atlas.texel
    ring = own & (distance >= 0.3) & (distance <= 1.0)
    peak = float(window.max()) if own.any() else 0.0
    mean = float(window[ring].mean()) if ring.any() else 0.0
    return peak / mean if mean > 0 else float("inf")


def diagnose(scene, target, power: float, *, density: float = 20.0, seed: int = 0, threshold: float = 0.1,
             contour: str = "exact", progress: bool | None = None) -> Diagnosis:
    """One voting pass at ``power`` (the paper's single pass), read as in the module docstring.

    Args:
        scene, target: as for :func:`torchlight.inverse.locate.locate`; power: the standard power to judge, lm.
        density, seed, threshold, contour: of the voting pass.

    Returns:
        a :class:`Diagnosis` with the first-pass ``votes`` ``[H, W]`` and its clusters as ``lights``.
    """
    from torchlight.inverse.locate import locate  # noqa: PLC0415  (locate is the heavier import)

    result = locate(scene, target, power, passes=1, refine=False, fit_power=False, density=density, seed=seed, mounts=("any",),
                    threshold=threshold, contour=contour, progress=progress)
    points = result.vote_points
    lit = points.irradiance > result.params.unlit_floor * points.irradiance.max()
    pts = points.subset(lit)
    q = reach_ratio(scene, pts.position, pts.normal, pts.plane, pts.irradiance, power)
    reach = float(torch.quantile(q.double(), 0.999)) if len(q) else 0.0
    clusters, factor = [], float("nan")
    lights = result.lights
    if len(lights):
        standard = replace(lights, power=torch.full_like(lights.power, power))
        each = irradiance(pts.position, pts.normal, standard, scene=scene, per_light=True, samples_per_side=1,
                          penumbra_samples_per_side=0)                                        # [S, L]
        scale = nonnegative_least_squares(each.double(), pts.irradiance.double()).float()
        used = scale > NOISE_SCALE
        factor = _weighted_median(scale[used], scale[used]) if used.any() else 0.0
        shown = scale / scale.sum().clamp_min(1e-12) >= NOISE_SHARE
        smoothed = smooth_votes(result.votes, scene.atlas.mask)
        for k in range(len(lights)):
            e = each[:, k]
            brightest = e >= 0.5 * e.max()
            unreached = float((q[brightest] > 1).float().mean()) if brightest.any() else 0.0
            s = float(scale[k])
            # Most of its brightest points without an ellipse is the hole of Fig. 4b; lights that overlap
            # (Fig. 7) look the same, which the paper notes too.
            verdict = ("noise" if not bool(shown[k]) else "too small" if unreached > 0.5 or s > 2.0
                       else "too large" if s < LARGE_FACTOR else "fine")
            clusters.append(ClusterDiagnosis(position=lights.position[k].tolist(), plane=int(lights.plane[k]),
                                             votes=float(lights.votes[k]), scale=s, unreached=unreached,
                                             contrast=_contrast(scene, smoothed, lights.position[k], int(lights.plane[k])),
                                             verdict=verdict))
    if reach > SMALL_REACH:
        verdict = "too small"
    elif not clusters:
        verdict = "unclear"  # no cluster to read: nothing lit enough, or a threshold too high
    else:
        verdict = "too large" if factor < LARGE_FACTOR else "fine"
    return Diagnosis(power=float(power), verdict=verdict, reach=reach, unreached=float((q > 1).float().mean()),
                     power_factor=factor, clusters=clusters, votes=result.votes, lights=lights)

"""Discomfort glare: the Unified Glare Rating of CIE 117 at an observer,

    UGR = 8 · log10( 0.25 / Lb · Σ L² · ω / p² ),

over the luminaires the observer sees in front of them and above the line of sight: L the luminance
of a luminaire's luminous area towards the eye (cd/m²: its intensity towards the eye over the area
seen), ω the solid angle that area subtends (sr), p Guth's position index, and Lb the background
luminance, the indirect illuminance at the eye (on the plane facing the view) over π."""
from __future__ import annotations

import math
import torch

from torchlight.errors import TorchlightError
from torchlight.forward.visibility import segments_visible

EYE_RAYS = 4096  # cosine-weighted rays for the indirect illuminance at an eye


def position_index(alpha: torch.Tensor, beta: torch.Tensor) -> torch.Tensor:
    """Guth's position index p (Luckiesh and Guth's fit, as CIE 117 tabulates it) for a source at
    ``alpha`` degrees from the vertical of the plane through the line of sight and the source and
    ``beta`` degrees from the line of sight."""
    a, b = alpha.double(), beta.double()
    return torch.exp((35.2 - 0.31889 * a - 1.22 * torch.exp(-2 * a / 9)) * 1e-3 * b
                     + (21 + 0.26667 * a - 0.002963 * a * a) * 1e-5 * b * b)


def glare_terms(eye: torch.Tensor, view: torch.Tensor, lights, scene=None) -> torch.Tensor:
    """``[L]`` each light's L² · ω / p² at the observer (0 for a light behind the observer, below the
    line of sight, facing away or hidden): L = I / A_seen, ω = A_seen / d², so the term is
    I² / (A_seen · d² · p²), I the light's intensity towards the eye (cd), A_seen its luminous area seen
    from there (m²)."""
    eye, view = eye.double(), torch.nn.functional.normalize(view.double(), dim=0)
    position = lights.position.double().cpu()
    to_eye = eye[None] - position
    d = to_eye.norm(dim=1).clamp_min(1e-9)
    unit = to_eye / d[:, None]  # from the light to the eye
    axis = lights.normal.double().cpu()
    cos_gamma = (unit * axis).sum(1)
    intensity, area = _intensity_and_area(lights, unit, cos_gamma)
    s = -unit  # from the eye to the light
    up = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
    up = torch.nn.functional.normalize(up - (up @ view) * view, dim=0)
    beta = torch.rad2deg(torch.acos((s @ view).clamp(-1, 1)))
    across = s - (s @ view)[:, None] * view[None]
    alpha = torch.rad2deg(torch.acos((torch.nn.functional.normalize(across, dim=1) @ up).clamp(-1, 1)))
    seen = (s @ view > 0) & (s @ up > 0) & (cos_gamma > 0) & (area > 0)
    if scene is not None and bool(seen.any()):
        open_ = segments_visible(scene.raycaster, eye[None].expand(len(position), 3).float(),
                                 (position + 1e-3 * unit).float())
        seen &= open_.cpu()
    p = position_index(alpha, beta)
    terms = intensity.pow(2) / (area.clamp_min(1e-30) * d.pow(2) * p.pow(2))
    return torch.where(seen, terms, torch.zeros_like(terms))


def _intensity_and_area(lights, unit: torch.Tensor, cos_gamma: torch.Tensor):
    """Each light's intensity towards ``unit`` (cd) and its luminous area seen from there (m²)."""
    if lights.mixed:  # each product's lights by its own photometry and opening
        intensity, area = (torch.zeros(len(lights), dtype=torch.float64) for _ in range(2))
        for index, part in lights.kinds():
            index = index.cpu()
            intensity[index], area[index] = _intensity_and_area(part, unit[index], cos_gamma[index])
        return intensity, area
    power = lights.power.double().cpu()
    if lights.luminaire is None:  # a Lambertian square of edge `size`
        area = lights.size.double().cpu().pow(2)
        return power / math.pi * cos_gamma.clamp_min(0), area * cos_gamma.clamp_min(0)
    from torchlight.forward.luminaire import photometric_frame

    luminaire = lights.luminaire
    o = luminaire.opening
    if o.shape == "point" or o.width * o.length <= 0:
        raise TorchlightError(f"{luminaire.name}: UGR needs the luminaire's luminous area, and the file gives a point "
                              "(no luminous opening)")
    flat = o.width * o.length * (math.pi / 4 if o.shape in ("circle", "ellipse") else 1.0)
    axis, aim, across = photometric_frame(lights.normal.double().cpu(), lights.aims().double().cpu())
    gamma = torch.rad2deg(torch.acos(cos_gamma.clamp(-1, 1)))
    c = torch.rad2deg(torch.atan2((unit * across).sum(1), (unit * aim).sum(1) + 1e-12))
    intensity = luminaire.intensity(c, gamma) * power
    sin_gamma = (1 - cos_gamma.pow(2)).clamp_min(0).sqrt()
    area = flat * cos_gamma.clamp_min(0) + o.height * max(o.width, o.length) * sin_gamma
    return intensity, area


def ugr(terms: torch.Tensor, background: float) -> float:
    """UGR from the lights' terms (:func:`glare_terms`) and the background luminance ``background``
    (cd/m²); NaN where no light is seen (no glare to rate)."""
    total = float(terms.sum())
    if total <= 0:
        return float("nan")
    if background <= 0:
        return float("inf")
    return 8 * math.log10(0.25 / background * total)


def background_luminance(simulation, eye: torch.Tensor, view: torch.Tensor, rays: int = EYE_RAYS, seed: int = 0) -> float:
    """Lb (cd/m²): the indirect illuminance at ``eye`` on the plane facing ``view`` over π, gathered from
    ``simulation``'s radiosity (:class:`torchlight.forward.radiosity.Simulation`) by cosine-weighted rays."""
    from torchlight.forward.hemisphere import FaceTexels, about_normals, landing_texels, stratified_hemisphere

    scene = simulation.scene
    g = torch.Generator().manual_seed(seed)
    normal = torch.nn.functional.normalize(view.double(), dim=0)[None]
    directions = about_normals(stratified_hemisphere(1, rays, g), normal)[0]
    starts = eye.double()[None].expand(rays, 3)
    texel, _ = landing_texels(scene, torch.cat([starts, directions], 1).float(), FaceTexels.of(scene),
                              scene.atlas.size[1])
    radiosity = simulation.radiosity.reshape(-1).double().cpu()
    hit = texel >= 0
    exitance = torch.zeros(rays, dtype=torch.float64)
    exitance[hit] = radiosity[texel[hit]]
    return float(exitance.mean()) / math.pi  # E = mean B over cosine-weighted rays; Lb = E / π

"""The parameters of a locate run (:class:`LocateParams`): one place for their defaults, which the command
line and the studio read too."""
from __future__ import annotations

import math
from dataclasses import dataclass

from torchlight.errors import TorchlightError
from torchlight.forward.lights import DEFAULT_SIZE
from torchlight.forward.luminaire import Luminaire
from torchlight.inverse.mounts import LUMINAIRE_MOUNTS, Mount
from torchlight.ops import CONTOUR_MODES

# A target made by known lights (levels everywhere) that its lights miss by less than this is met up to its
# own noise (a renderer's, an interpolation's): lights added to fit noise would be false positives. A light
# the passes missed leaves 10-15 % (a 50 W wall light beside 200 W ones); what
# LocateParams.complete_exact_above None means for a direct-light target.
EXACT_COMPLETE_ABOVE = 0.10


LAYOUTS = ("free", "array")


@dataclass
class LocateParams:
    """Parameters of a locate run (:func:`torchlight.inverse.locate.locate`), each with its default.

    Attributes:
        power: standard light power Φ, lm (the geometry is the same in W); None: chosen by a power sweep
            (:func:`torchlight.inverse.standard_power.choose_power`).
        density: vote points per m² (paper: 20).
        threshold: peak threshold; below 1 a fraction of the first pass's strongest peak, else votes.
        passes: most voting passes (1 = the paper's single pass).
        contour: ``"exact"`` (iso-line sign change per texel), ``"ellipse"`` (the paper's deformed ellipse
            from the vote table) or ``"ellipse-fit"`` (the ellipse fitted per vote, the paper's §3.3).
        seed: seed of the vote points.
        light_size: edge of the lights' squares in the forward model, m.
        merge_radius: peaks closer than this are one light, m.
        min_separation: lights accepted in the same pass stand at least this far apart, m.
        refine: run the joint least-squares refinement.
        unlit_floor: points with target at most this fraction of the maximum cast no votes.
        residual_floor: a point votes on the residual only where it exceeds this fraction of its target.
        over_tolerance: a light over-explains a point where it gives more than residual + this fraction
            of the target (+1 % of the maximum target).
        over_fraction: a peak is rejected when it over-explains more than this fraction of the points it
            lights (those getting over 5 % of its maximum).
        split_above: a light whose neighbourhood keeps more than this much unexplained target (relative
            to its own light there) is tested as two close lights (the paper's Fig. 7).
        refit_radius: a light re-fitted on its local votes moves to the nearest local peak within this, m.
        max_rejections: a pass stops judging peaks after this many inconsistent ones in a row.
        max_lights: stop after this many lights.
        samples_per_side: quadrature nodes per light edge in the forward model.
        fit_power: fit every light's own power (lights of different power); off, all have ``power``.
        drop_power: with ``fit_power``, a light whose power fits below this fraction of ``power`` is dropped.
        min_significance: after refinement a light is dropped when, around it, the fit's RMS error without
            it is less than this many times the error with it (:func:`significance`): what it adds is not
            clearly above the target's noise (a light adding c to a target of noise σ scores about
            sqrt(1 + (c/σ)²), so 3 keeps lights that add more than about 3σ) and it gives less than
            ``noise_share`` of the target there.
        mounts: mount rules (:mod:`torchlight.inverse.mounts`; None: ceilings, walls from 1.8 m and the
            mid-air planes, and for a ``luminaire`` ceilings and mid-air planes: :attr:`mount_rules`), or a
            :class:`Mount` made already (the studio's planes as its page chose them).
        complete: go on where the voting passes leave the intent's error above what the forward model
            explains: add lights proposed by votes on the shortfall, prune those that buy too little
            (:mod:`torchlight.inverse.complete`; with ``fit_power`` only).
        min_gain: a light is added (kept) only if it lowers the intent's relative error (RMSE) by at least
            this much, absolute: 0.0025 is a quarter of a percentage point, just above the forward model's
            own accuracy (0.2 %).
        fit_points: most painted texels the fit is judged on (a coarser lattice of them beyond).
        complete_exact_above: a target made by known lights is completed only while its lights miss it
            by more than this (relative RMSE): below, what is left is the target's own noise. None: the
            run's own (``EXACT_COMPLETE_ABOVE``; in the interreflection loop, its direct part's noise).
        snap: put the lights on a ceiling module of this many metres (centres of its cells), or None.
        power_cost: the price of light: emitting the flux the painted surfaces ask for costs this much of
            the squared relative error (:func:`torchlight.inverse.powers.power_cost`), so of setups that
            meet the intent alike the one wasting least light wins (at most 0.01 on a target made by known lights).
        refine_on: ``"fit"`` (the painted texels) or ``"vote"``: the points the refinement and the
            error go by (a power sweep's runs refine on the vote points, the chosen one again on the fit
            texels).
        finish: run :func:`finish` (completion, snap, the error at the fit texels); a sweep's runs do not.
        luminaire: the standard light is this manufacturer's luminaire
            (:class:`torchlight.forward.luminaire.Luminaire`, ``power`` its flux), aimed along the normal of
            the plane it is on with its C = 0 along the plane's ``u``; None: a Lambertian square of
            ``light_size``. Exact contours only.
        flux_range: ``(lowest, highest)`` lm of every light in the answer: a product at its output
            (equal: every light at it; a dimmable one between its lowest and full output), or None: each
            light's own flux, free. The votes still go by ``power``; the completion then adds, moves and
            prunes lights within the range, so the count and the places do the work.
        layout: ``"free"`` (lights where the votes and the completion put them; with a ``flux_range``
            the best regular array instead where it meets the intent better, each light's price
            counted) or ``"array"`` (the best regular array on the largest ceiling:
            :mod:`torchlight.inverse.array`).
    """

    power: float | None = None
    density: float = 20.0
    threshold: float = 0.1
    passes: int = 12
    contour: str = "exact"
    seed: int = 0
    light_size: float = DEFAULT_SIZE
    merge_radius: float = 0.3
    min_separation: float = 1.5
    refine: bool = True
    unlit_floor: float = 1e-3
    residual_floor: float = 0.05
    over_tolerance: float = 0.1
    over_fraction: float = 0.1
    split_above: float = 0.3
    refit_radius: float = 1.0
    max_rejections: int = 40
    max_lights: int = 64
    samples_per_side: int = 3
    fit_power: bool = True
    drop_power: float = 0.1
    min_significance: float = 3.0
    noise_share: float = 0.2
    mounts: tuple | Mount | None = None
    complete: bool = True
    min_gain: float = 0.002
    fit_points: int = 8192
    complete_exact_above: float | None = None
    snap: float | None = None
    power_cost: float = 0.03
    refine_on: str = "fit"
    finish: bool = True
    luminaire: Luminaire | None = None
    flux_range: tuple[float, float] | None = None
    layout: str = "free"

    @property
    def mount_rules(self):
        """``mounts``, or where None the default: a luminaire's (:data:`LUMINAIRE_MOUNTS`: its file's
        photometry is that of the product hanging as made, its axis down, which a wall would turn
        sideways), else the standard light's (None: :data:`torchlight.inverse.mounts.DEFAULT_MOUNTS`)."""
        if self.mounts is None and self.luminaire is not None:
            return LUMINAIRE_MOUNTS
        return self.mounts

    def validate(self) -> None:
        if self.power is not None and not (isinstance(self.power, (int, float)) and math.isfinite(self.power)
                                           and self.power > 0):
            raise TorchlightError(f"power must be a positive number of lumens, got {self.power!r}")
        if not (math.isfinite(self.density) and self.density > 0):
            raise TorchlightError(f"density must be positive (vote points per m²), got {self.density!r}")
        if not (math.isfinite(self.threshold) and self.threshold > 0):
            raise TorchlightError(f"threshold must be positive (a fraction < 1 or a vote count), got {self.threshold!r}")
        if not (isinstance(self.passes, int) and self.passes >= 1):
            raise TorchlightError(f"passes must be a positive integer, got {self.passes!r}")
        if self.contour not in CONTOUR_MODES:
            raise TorchlightError(f"contour {self.contour!r} is not available; choose one of {', '.join(CONTOUR_MODES)}")
        if not (math.isfinite(self.light_size) and self.light_size >= 0):
            raise TorchlightError(f"light size must be >= 0 m, got {self.light_size!r}")
        if not (isinstance(self.max_lights, int) and self.max_lights >= 1):
            raise TorchlightError(f"max lights must be a positive integer, got {self.max_lights!r}")
        if not (math.isfinite(self.min_gain) and 0 <= self.min_gain < 1):
            raise TorchlightError(f"min_gain must be in [0, 1) (relative RMSE), got {self.min_gain!r}")
        if self.refine_on not in ("fit", "votes"):
            raise TorchlightError(f"refine_on must be 'fit' or 'votes', got {self.refine_on!r}")
        if self.luminaire is not None and self.contour != "exact":
            raise TorchlightError(f"contour {self.contour!r} is the Lambertian light's ellipse; a luminaire votes with "
                                  "exact contours (contour='exact')")
        if self.flux_range is not None:
            low, high = (float(x) for x in self.flux_range)
            if not (math.isfinite(low) and math.isfinite(high) and 0 < low <= high):
                raise TorchlightError(f"flux_range must be (lowest, highest) lm with 0 < lowest <= highest, got "
                                      f"{self.flux_range!r}")
        if self.layout not in LAYOUTS:
            raise TorchlightError(f"layout {self.layout!r} is not available; choose one of {', '.join(LAYOUTS)}")
        if self.snap is not None and not (math.isfinite(self.snap) and self.snap > 0):
            raise TorchlightError(f"snap must be a positive module size in metres, got {self.snap!r}")

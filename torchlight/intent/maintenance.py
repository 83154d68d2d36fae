"""The maintenance factor: what a lighting design meets is the *maintained* illuminance (EN 12464-1's
Ēm), the light left after the lamps' lumen depreciation and the dirt on luminaires and surfaces, MF
times the light of new luminaires. A run with ``--maintenance MF`` reads the paint and the
requirements as maintained values, works in maintained flux throughout (every light transport is
linear in flux) and hands back each light's initial flux, MF⁻¹ times its maintained flux."""
from __future__ import annotations

import math
from dataclasses import replace

from torchlight.errors import TorchlightError


def check_maintenance(factor: float, what: str = "--maintenance") -> float:
    """``factor`` as a float in (0, 1], or a :class:`TorchlightError` naming ``what``."""
    if not (isinstance(factor, (int, float)) and math.isfinite(factor) and 0 < factor <= 1):
        raise TorchlightError(f"{what} = {factor}; expected a maintenance factor in (0, 1] (e.g. 0.8)")
    return float(factor)


def initial_lights(lights, factor: float):
    """``lights`` (a :class:`torchlight.forward.lights.Lights` in maintained flux, lm) at their initial
    flux: ``power / factor``."""
    return replace(lights, power=lights.power / factor)


def maintained_flux(initial: float | None, factor: float) -> float | None:
    """A luminaire's maintained flux (lm) from its initial ``initial`` (None stays None)."""
    return None if initial is None else initial * factor

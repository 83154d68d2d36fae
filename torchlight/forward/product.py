"""A luminaire as a designer specifies it: one product, placed N times at its output. Its photometry
(a :class:`torchlight.forward.luminaire.Luminaire`) at full output emits its rated flux; a dimmable
product may run anywhere between its lowest and its full output, and draws its input watts (the IES
file's input watts, EULUMDAT's lamp sets' watts) in proportion."""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

from torchlight.errors import TorchlightError


@dataclass(frozen=True)
class Product:
    """One luminaire product.

    Attributes:
        luminaire: its :class:`Luminaire` (photometry and luminous opening).
        rated_flux: lm at full output (the file's, unless stated otherwise).
        dimming: ``(lowest, highest)`` output as fractions of full output, 0 < lowest <= highest <= 1;
            ``(1, 1)``: always at full output.
    """

    luminaire: object
    rated_flux: float
    dimming: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self):
        low, high = self.dimming
        if not (math.isfinite(low) and math.isfinite(high) and 0 < low <= high <= 1):
            raise TorchlightError(f"--dimming {low:g}:{high:g}; expected MIN:MAX fractions of full output with "
                                  "0 < MIN <= MAX <= 1 (e.g. 0.2:1)")
        if not (math.isfinite(self.rated_flux) and self.rated_flux > 0):
            raise TorchlightError(f"{self.name}: a product's flux must be a positive number of lumens, got "
                                  f"{self.rated_flux!r}")

    @property
    def name(self) -> str:
        """The photometric file's name (no folder)."""
        return os.path.basename(self.luminaire.name)

    @property
    def full_watts(self) -> float:
        """Input watts at full output (NaN where the file does not say)."""
        watts = getattr(self.luminaire.photometry, "input_watts", float("nan"))
        return float(watts) if watts and watts > 0 else float("nan")

    def flux_range(self, maintenance: float = 1.0) -> tuple[float, float]:
        """``(lowest, highest)`` maintained lm of one light: the dimming range times the rated flux
        times the maintenance factor (:mod:`torchlight.intent.maintenance`)."""
        low, high = self.dimming
        return low * self.rated_flux * maintenance, high * self.rated_flux * maintenance

    def output(self, initial_flux: float) -> float:
        """A light's output as a fraction of full output, from its initial flux (lm)."""
        return float(initial_flux) / self.rated_flux

    def watts(self, initial_flux: float) -> float:
        """A light's input watts at ``initial_flux`` lm (in proportion to its output; NaN if unknown)."""
        return self.full_watts * self.output(initial_flux)

    def describe(self, initial_flux: float) -> str:
        """``product.ies at 100 % (2,502 lm, 25 W)``."""
        watts = self.watts(initial_flux)
        return (f"{self.name} at {100 * self.output(initial_flux):.0f} % ({initial_flux:.4g} lm"
                + (f", {watts:.3g} W)" if math.isfinite(watts) else ")"))


def dimming_argument(text: str | None) -> tuple[float, float]:
    """``MIN:MAX`` (fractions of full output) as a pair; None: ``(1, 1)``."""
    if text is None:
        return 1.0, 1.0
    try:
        low, high = (float(x) for x in text.split(":"))
    except ValueError:
        raise TorchlightError(f"--dimming {text}; expected MIN:MAX fractions of full output (e.g. 0.2:1)") from None
    if not (math.isfinite(low) and math.isfinite(high) and 0 < low <= high <= 1):
        raise TorchlightError(f"--dimming {text}; expected MIN:MAX fractions of full output with 0 < MIN <= MAX <= 1 "
                              "(e.g. 0.2:1)")
    return low, high

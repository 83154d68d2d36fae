"""The units torchlight speaks.

Its physics is the same whatever the unit of light: a light's power in lumens gives illuminance in lux
and intensity in candela, in watts irradiance in W/m² and intensity in W/sr; the geometry does not
change, only the labels. The CLI, the summaries, the pictures and the studio speak photometric units
(lx, lm, cd), as designers do, unless a paint spec says ``"units": "W/m2"``.
"""
from __future__ import annotations

PHOTOMETRIC = {"illuminance": "lx", "flux": "lm", "intensity": "cd"}
RADIOMETRIC = {"illuminance": "W/m2", "flux": "W", "intensity": "W/sr"}
DEFAULT_UNITS = "lux"


def unit_names(units: str = DEFAULT_UNITS) -> dict:
    """``{"illuminance", "flux", "intensity"}`` labels for a paint spec's ``units`` (``"lux"``/``"lx"``:
    photometric, ``"W/m2"``/``"W/m²"``: radiometric)."""
    return PHOTOMETRIC if units in ("lux", "lx") else RADIOMETRIC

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


# Lengths: torchlight works in metres; a mesh (and the points that go with it) may come in another unit.
LENGTH_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254, "ft": 0.3048}
LENGTH_NAMES = {"mm": "millimetres", "cm": "centimetres", "m": "metres", "in": "inches", "ft": "feet"}
# A building interior's diagonal lies between these, in metres; outside them the unit is probably not metres.
PLAUSIBLE_DIAGONAL = (0.2, 300.0)


def metres_per(unit: str) -> float:
    """Metres in one ``unit`` (``mm cm m in ft``)."""
    from torchlight.errors import TorchlightError

    if unit not in LENGTH_UNITS:
        raise TorchlightError(f"unit {unit!r}: expected one of {', '.join(LENGTH_UNITS)}")
    return LENGTH_UNITS[unit]


def scale_hint(diagonal: float, unit: str = "m") -> str | None:
    """A sentence suggesting another ``--unit`` when a scene whose bounding box has this ``diagonal``
    (in ``unit``) would be implausibly large or small in that unit as a room or building; else None."""
    low, high = PLAUSIBLE_DIAGONAL
    metres = diagonal * LENGTH_UNITS[unit]
    if low <= metres <= high:
        return None
    others = [u for u in LENGTH_UNITS if u != unit and low <= diagonal * LENGTH_UNITS[u] <= high]
    if not others:
        return None
    options = " or ".join(f"--unit {u} ({diagonal * LENGTH_UNITS[u]:.3g} m)" for u in others[:2])
    return (f"the scene is {metres:.4g} m across in {LENGTH_NAMES[unit]}; if its coordinates are in other units, "
            f"give {options}")

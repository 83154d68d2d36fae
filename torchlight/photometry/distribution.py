"""A luminaire's photometry: its luminous intensity I(C, γ) in candela (type C), as manufacturers' IES
and EULUMDAT files give it, with the symmetry of the file expanded to the whole sphere.

Angles follow type C photometry: γ is measured from the luminaire's axis (γ = 0 straight along it, the
nadir of a downlight; 180 the opposite way), C around that axis, from the luminaire's length (C = 0) to its width
(C = 90). Lux and lumens relate to candela as W/m²
and W relate to W/sr: the geometry is the same, only the unit of light differs.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace

import numpy as np

from torchlight.errors import TorchlightError

OPENINGS = ("point", "rectangle", "rectangle with luminous sides", "circle", "ellipse", "vertical cylinder",
            "vertical ellipsoidal cylinder", "sphere", "ellipsoidal spheroid", "horizontal cylinder along the length",
            "horizontal ellipsoidal cylinder along the length", "horizontal cylinder along the width",
            "horizontal ellipsoidal cylinder along the width")


@dataclass
class Opening:
    """The luminous opening (the part of the luminaire that emits), metres: ``shape`` one of
    ``OPENINGS``, ``width`` (along C = 90), ``length`` (along C = 0), ``height`` (along the axis); a
    circle's or sphere's diameter is its width and length."""

    shape: str = "point"
    width: float = 0.0
    length: float = 0.0
    height: float = 0.0

    @property
    def size(self) -> float:
        """Its largest extent, m (0 for a point): the forward model integrates over the opening closer
        than a few of these."""
        return max(self.width, self.length, self.height)


@dataclass
class Tilt:
    """IES ``TILT=INCLUDE`` data: the lamp's output factor at tilt angles (degrees) for a lamp-to-
    luminaire ``geometry`` (1 vertical base-up or base-down, 2 horizontal along C = 90, 3 along C = 0)."""

    geometry: int
    angles: np.ndarray
    factors: np.ndarray


@dataclass
class Photometry:
    """A type C intensity distribution over the whole sphere.

    Attributes:
        c: ``[NC]`` degrees, 0 .. 360 increasing (360 repeats 0).
        gamma: ``[NG]`` degrees, 0 .. 180 increasing.
        candela: ``[NC, NG]`` float64, cd (absolute: multipliers and ballast factors applied).
        lamp_flux: the rated lumens of its lamps (relative photometry), or NaN (absolute photometry).
        symmetry: as the file stored it: ``"rotational"``, ``"quadrant"``, ``"bilateral C0-C180"``,
            ``"bilateral C90-C270"`` or ``"none"``.
        opening: the luminous :class:`Opening`; source: the file; format: e.g. ``"IES LM-63-2002"``.
        keywords: the file's labels (IES ``[TEST]``, ``[MANUFAC]``, ...; EULUMDAT's name fields).
        tilt: IES tilt data, or None.
        input_watts: the luminaire's electrical power, W (NaN if not given).
        warnings: what the file's reader read in an older or looser convention, one line each
            (``FILE:LINE: ...``).
    """

    c: np.ndarray
    gamma: np.ndarray
    candela: np.ndarray
    lamp_flux: float = float("nan")
    symmetry: str = "none"
    opening: Opening = field(default_factory=Opening)
    source: str = ""
    format: str = ""
    keywords: dict = field(default_factory=dict)
    tilt: Tilt | None = None
    input_watts: float = float("nan")
    warnings: list = field(default_factory=list)

    @property
    def flux(self) -> float:
        """The luminaire's luminous flux, lm: I integrated over the sphere (trapezoids in C and in cos γ
        between the grid's angles, I linear in γ on each interval, integrated exactly)."""
        return float(integrate(self.c, self.gamma, self.candela))

    @property
    def peak(self) -> float:
        """The largest intensity, cd."""
        return float(self.candela.max())

    def intensity(self, c, gamma) -> np.ndarray:
        """I at ``c``, ``gamma`` (degrees, broadcast; C taken modulo 360), cd: bilinear in C and γ."""
        c = np.mod(np.asarray(c, dtype=np.float64), 360.0)
        gamma = np.clip(np.asarray(gamma, dtype=np.float64), 0.0, 180.0)
        i = np.clip(np.searchsorted(self.c, c, side="right") - 1, 0, len(self.c) - 2)
        j = np.clip(np.searchsorted(self.gamma, gamma, side="right") - 1, 0, len(self.gamma) - 2)
        tc = (c - self.c[i]) / (self.c[i + 1] - self.c[i])
        tg = (gamma - self.gamma[j]) / (self.gamma[j + 1] - self.gamma[j])
        row = lambda k: self.candela[k, j] * (1 - tg) + self.candela[k, j + 1] * tg  # noqa: E731
        return row(i) * (1 - tc) + row(i + 1) * tc

    def per_lumen(self) -> "Photometry":
        """The same shape scaled to 1 lm of luminaire flux (cd/lm): a standard light of flux Φ has
        Φ times these intensities."""
        flux = self.flux
        if not flux > 0:
            raise TorchlightError(f"{self.source}: the luminaire emits no light (every intensity is 0)")
        return replace(self, candela=self.candela / flux, keywords=dict(self.keywords), warnings=list(self.warnings))


def integrate(c: np.ndarray, gamma: np.ndarray, candela: np.ndarray) -> float:
    """∫∫ I sin γ dγ dC over the sphere (lm) for I ``[NC, NG]`` cd on the angles in degrees, I linear in
    γ between grid angles (integrated exactly) and the trapezoid rule in C."""
    g = np.radians(gamma)
    a, b = g[:-1], g[1:]
    # ∫_a^b (I_a (b - x) + I_b (x - a)) / (b - a) · sin x dx, exactly.
    h = b - a
    wa = (np.cos(a) - (np.sin(b) - np.sin(a)) / h)  # weight of I_a
    wb = ((np.sin(b) - np.sin(a)) / h - np.cos(b))  # weight of I_b
    per_plane = candela[:, :-1] @ wa + candela[:, 1:] @ wb  # [NC]: ∫ I sin γ dγ in each C plane
    dc = np.radians(np.diff(c))
    return float(np.sum(0.5 * (per_plane[:-1] + per_plane[1:]) * dc))


def expand_symmetry(c: np.ndarray, candela: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray, str]:
    """The stored C planes (degrees) and their intensities ``[nC, NG]`` expanded to 0 .. 360 by the
    symmetry their range implies: ``[0]`` rotational, 0 .. 90 quadrant, 0 .. 180 bilateral about the
    C0-C180 plane, 90 .. 270 bilateral about C90-C270, 0 .. (up to) 360 none (360 added as 0 if missing)."""
    c = np.asarray(c, dtype=np.float64)
    first, last = float(c[0]), float(c[-1])
    if len(c) == 1 and first == 0:
        return np.array([0.0, 360.0]), np.repeat(candela, 2, axis=0), "rotational"
    if first == 0 and last == 90:  # I(C) = I(180 - C) = I(C - 180) = I(360 - C)
        full = np.concatenate([c, 180 - c[::-1][1:], 180 + c[1:], 360 - c[::-1][1:]])
        table = np.concatenate([candela, candela[::-1][1:], candela[1:], candela[::-1][1:]])
        return full, table, "quadrant"
    if first == 0 and last == 180:  # I(C) = I(360 - C)
        return np.concatenate([c, 360 - c[::-1][1:]]), np.concatenate([candela, candela[::-1][1:]]), "bilateral C0-C180"
    if first == 90 and last == 270:  # I(C) = I(180 - C): the planes mirrored across C90-C270
        mirrored = np.mod(180.0 - c, 360.0)
        angles = np.concatenate([c, mirrored])
        table = np.concatenate([candela, candela])
        angles, unique = np.unique(np.round(angles, 9), return_index=True)
        return _close_circle(angles, table[unique]) + ("bilateral C90-C270",)
    if first == 0 and 180 < last <= 360:
        if last < 360:  # the full circle, the last plane before 360 wrapping to 0
            return np.append(c, 360.0), np.concatenate([candela, candela[:1]]), "none"
        return c, candela, "none"
    raise TorchlightError(f"{where}: horizontal angles {first:g} .. {last:g}; type C expects 0 (rotationally "
                          "symmetric), 0 .. 90, 0 .. 180, 90 .. 270 or 0 .. 360 degrees")


def _close_circle(c: np.ndarray, table: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Planes at increasing angles within [0, 360) made into 0 .. 360: 0 and 360 interpolated across the
    wrap if 0 is missing."""
    if c[0] > 0:
        gap = c[0] + 360.0 - c[-1]
        t = (360.0 - c[-1]) / gap
        zero = table[-1] * (1 - t) + table[0] * t
        c, table = np.concatenate([[0.0], c]), np.concatenate([zero[None], table])
    return np.append(c, 360.0), np.concatenate([table, table[:1]])


def pad_gamma(gamma: np.ndarray, candela: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertical angles 0 .. 90, 90 .. 180 or 0 .. 180 (degrees) made to cover 0 .. 180: no light where none
    was measured (a step to 0 just outside the measured range)."""
    first, last = float(gamma[0]), float(gamma[-1])
    if not (first in (0.0, 90.0) and last in (90.0, 180.0) and first < last):
        raise TorchlightError(f"{where}: vertical angles {first:g} .. {last:g}; type C expects 0 .. 90, "
                              "90 .. 180 or 0 .. 180 degrees")
    step = 1e-6
    if first > 0:
        gamma = np.concatenate([[0.0, first - step], gamma])
        candela = np.concatenate([np.zeros((len(candela), 2)), candela], 1)
    if last < 180:
        gamma = np.concatenate([gamma, [last + step, 180.0]])
        candela = np.concatenate([candela, np.zeros((len(candela), 2))], 1)
    return gamma, candela


def read_text(path: str) -> tuple[str, str]:
    """``(name, text)`` of a photometric file (latin-1: the files are ASCII, a stray byte is no error)."""
    name = os.fspath(path)
    if not os.path.isfile(name):
        raise TorchlightError(f"{name}: photometric file not found")
    with open(name, "rb") as f:
        return name, f.read().decode("latin-1")


def parse_number(token: str, what: str, where: str, *, integer: bool = False, shown: str | None = None):
    """``token`` as a finite float (a whole number as int with ``integer``); else an error naming
    ``where`` (file:line), ``what`` is read there, and the token as the file has it (``shown``)."""
    shown = token if shown is None else shown
    try:
        value = float(token)
    except ValueError:
        raise TorchlightError(f"{where}: {what}: expected a number, got {shown!r}") from None
    if not math.isfinite(value):
        raise TorchlightError(f"{where}: {what}: expected a finite number, got {shown!r}")
    if integer:
        if value != int(value):
            raise TorchlightError(f"{where}: {what}: expected a whole number, got {shown!r}")
        return int(value)
    return value


def check_increasing(values: np.ndarray, what: str, where: str) -> None:
    if len(values) > 1 and not np.all(np.diff(values) > 0):
        k = int(np.argmax(np.diff(values) <= 0))
        raise TorchlightError(f"{where}: {what} must increase; {values[k]:g} is followed by {values[k + 1]:g}")


def cone_flux(peak: float, exponent: float) -> float:
    """The flux of I = peak · cos^n γ for γ <= 90 (0 beyond), lm: 2π · peak / (n + 1)."""
    return 2 * math.pi * peak / (exponent + 1)

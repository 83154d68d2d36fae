"""EULUMDAT (``.ldt``) photometric files, read strictly: one value per line, in the format's order; every
error names the file and the line.

Lines 1-26 describe the luminaire (symmetry, the C planes and γ angles, the luminaire's and its luminous
area's dimensions in mm, the light output ratio, the lamp sets with their flux), 27 its direct ratios,
28 and 29 the C and γ angles, then the intensities in cd per 1000 lm of lamp flux, one C plane's at a
time, for the planes the symmetry indicator keeps:

    0 none: every plane; 1 about the vertical axis: C0; 2 about C0-C180: C0 .. C180;
    3 about C90-C270: C90 .. C270; 4 about both: C0 .. C90.
"""
from __future__ import annotations


import numpy as np

from torchlight.errors import TorchlightError
from torchlight.photometry.distribution import (Opening, Photometry, check_increasing, expand_symmetry, pad_gamma,
                                                parse_number, read_text)

MAX_LAMP_SETS = 20


class _Lines:
    def __init__(self, text: str, path: str):
        self.lines = text.splitlines()
        self.path = path
        self.at = 0

    def text(self, what: str) -> str:
        if self.at >= len(self.lines):
            raise TorchlightError(f"{self.path}:{len(self.lines)}: the file ends early: expected {what} on line {self.at + 1}")
        self.at += 1
        return self.lines[self.at - 1].strip()

    def number(self, what: str, *, integer: bool = False) -> float:
        token = self.text(what)
        # Some writers use a decimal comma ("0,5"); a value is one number either way.
        value_text = token.replace(",", ".") if token.count(",") == 1 and "." not in token else token
        return parse_number(value_text, what, f"{self.path}:{self.at}", integer=integer, shown=token)

    def numbers(self, count: int, what: str) -> np.ndarray:
        return np.array([self.number(what) for _ in range(count)], dtype=np.float64)


def read_ldt(path: str) -> Photometry:
    """The :class:`Photometry` of a EULUMDAT file; a :class:`TorchlightError` naming the file and the
    line of the first thing wrong."""
    name, text = read_text(path)
    return parse_ldt(text, name)


def parse_ldt(text: str, path: str = "<ldt>") -> Photometry:
    """:func:`read_ldt` on the text of a file (``path`` names it in messages)."""
    r = _Lines(text, path)
    company = r.text("the company identification")
    kind = r.number("the type indicator", integer=True)
    symmetry_line = r.at + 1
    symmetry = r.number("the symmetry indicator", integer=True)
    n_c = r.number("the number of C planes", integer=True)
    r.number("the distance between C planes")
    n_g = r.number("the number of intensities per C plane", integer=True)
    r.number("the distance between intensities")
    keywords = {"company": company, "report": r.text("the measurement report number"),
                "luminaire": r.text("the luminaire name"), "number": r.text("the luminaire number"),
                "file": r.text("the file name"), "date": r.text("the date / user")}
    r.numbers(3, "the luminaire's length, width, height (mm)")
    area_length = r.number("the luminous area's length or diameter (mm)")
    area_width = r.number("the luminous area's width (mm; 0 for a circle)")
    area_heights = r.numbers(4, "the luminous area's height at C0, C90, C180, C270 (mm)")
    r.number("the downward flux fraction (%)")
    lor_line = r.at + 1
    light_output_ratio = r.number("the light output ratio (%)")
    conversion = r.number("the conversion factor for luminous intensities")
    r.number("the tilt during measurement")
    sets_line = r.at + 1
    sets = r.number("the number of standard sets of lamps", integer=True)
    if kind not in (1, 2, 3):
        raise TorchlightError(f"{path}:2: type indicator {kind}; expected 1 (point source, symmetric about the "
                              "vertical axis), 2 (linear) or 3 (point source, other symmetry)")
    if symmetry not in (0, 1, 2, 3, 4):
        raise TorchlightError(f"{path}:{symmetry_line}: symmetry indicator {symmetry}; expected 0 to 4")
    if n_c < 1 or n_g < 2:
        raise TorchlightError(f"{path}:4: {n_c} C planes and {n_g} intensities per plane; expected at least 1 and 2")
    if symmetry in (2, 3) and n_c % 2 or symmetry == 4 and n_c % 4:
        raise TorchlightError(f"{path}:4: {n_c} C planes cannot be halved or quartered as symmetry {symmetry} needs")
    if not 1 <= sets <= MAX_LAMP_SETS:
        raise TorchlightError(f"{path}:{sets_line}: {sets} sets of lamps; expected 1 to {MAX_LAMP_SETS}")
    if not (0 < light_output_ratio <= 100) or not conversion > 0:
        raise TorchlightError(f"{path}:{lor_line}: light output ratio {light_output_ratio:g} %, conversion factor "
                              f"{conversion:g}; expected 0-100 % and a positive factor")
    lamps = [r.number(f"lamp set {k + 1}'s number of lamps") for k in range(sets)]
    r.at += sets  # lamp types
    flux_line = r.at + 1
    lamp_flux = r.numbers(sets, "a lamp set's total luminous flux (lm)")
    r.at += 2 * sets  # colour appearance, colour rendering
    watts = r.numbers(sets, "a lamp set's wattage including the ballast (W)")
    if r.at > len(r.lines):
        raise TorchlightError(f"{path}:{len(r.lines)}: the file ends early, in the lamp sets")
    if np.any(lamp_flux <= 0):
        raise TorchlightError(f"{path}:{flux_line}: a lamp set's flux is {lamp_flux.min():g} lm; expected a positive number")
    del lamps
    r.numbers(10, "the direct ratios")
    c_line = r.at + 1
    c_all = r.numbers(n_c, "the C angles")
    g_line = r.at + 1
    gamma = r.numbers(n_g, "the γ angles")
    check_increasing(c_all, "the C angles", f"{path}:{c_line}")
    check_increasing(gamma, "the γ angles", f"{path}:{g_line}")
    if c_all[0] != 0 or c_all[-1] >= 360:
        raise TorchlightError(f"{path}:{c_line}: C angles {c_all[0]:g} .. {c_all[-1]:g}; expected 0 up to under 360")
    kept = {0: c_all, 1: c_all[:1], 2: c_all[(c_all >= 0) & (c_all <= 180)], 3: c_all[(c_all >= 90) & (c_all <= 270)],
            4: c_all[c_all <= 90]}[symmetry]
    want = {0: n_c, 1: 1, 2: n_c // 2 + 1, 3: n_c // 2 + 1, 4: n_c // 4 + 1}[symmetry]
    if len(kept) != want:
        raise TorchlightError(f"{path}:{c_line}: symmetry {symmetry} keeps {want} C planes, but the C angles give "
                              f"{len(kept)} in its range")
    i_line = r.at + 1
    values = r.numbers(want * n_g, "the luminous intensities (cd/klm)")
    extra = [line for line in r.lines[r.at:] if line.strip()]
    if extra:
        raise TorchlightError(f"{path}:{r.at + 1}: {len(extra)} line(s) after the intensities (first {extra[0].strip()[:30]!r}); "
                              "expected the file to end")
    if np.any(values < 0):
        raise TorchlightError(f"{path}:{i_line}: an intensity is negative ({values.min():g}); expected >= 0")
    # cd per 1000 lm of lamp flux (the light output ratio is in them already) -> cd.
    total_flux = float(lamp_flux.sum())
    table = values.reshape(want, n_g) * conversion * total_flux / 1000.0
    c, table, stored = expand_symmetry(kept, table, f"{path}:{c_line}")
    gamma, table = pad_gamma(gamma, table, f"{path}:{g_line}")
    mm = 1e-3
    height = float(np.max(area_heights)) * mm
    opening = (Opening("point") if area_length == 0 else
               Opening("circle" if height == 0 else "vertical cylinder", area_length * mm, area_length * mm, height)
               if area_width == 0 else
               Opening("rectangle" if height == 0 else "rectangle with luminous sides", area_width * mm, area_length * mm, height))
    return Photometry(c=c, gamma=gamma, candela=table, lamp_flux=total_flux, symmetry=stored, opening=opening,
                      source=path, format="EULUMDAT", keywords=keywords, input_watts=float(watts.sum()))

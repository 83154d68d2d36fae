"""IES LM-63 photometric files (1986, 1991, 1995, 2002, 2019) as manufacturers write them: what cannot
be read is refused with the file, the line and what was expected.

A file is a header line (``IESNA:LM-63-2002``, ``IESNA:LM-63-1995``, ``IES:LM-63-2019``, ``IESNA91``, or
none for 1986), ``[KEYWORD] text`` lines, ``TILT=NONE`` or ``TILT=INCLUDE`` (then the tilt data), and
numbers separated by spaces or commas, wrapped over lines at will:

    lamps, lumens per lamp (-1: absolute photometry), candela multiplier, vertical angles, horizontal
    angles, photometric type (1 = C; B and A are refused), units (1 feet, 2 metres), width, length,
    height of the luminous opening (signs give its shape, LM-63-2002 Table 1);
    ballast factor, ballast-lamp photometric factor (1995 and before; "future use" in 2002, the file
    generation type in 2019), input watts;
    the vertical angles, the horizontal angles, then the candela values, one horizontal angle's at a time.

The candela values times the multiplier and the ballast factor (and, in 1995 and before, the ballast-lamp
photometric factor, as the standard says; Radiance's ies2rad leaves that one out) are the luminaire's
intensities. ``TILT=<file>`` (tilt data in another file) is
refused: torchlight reads only the file it is given.

Real files stray from the standard where their meaning is still clear; these are read, with a warning
each: no header line (LM-63-1986), labels without brackets (``TEST 1234``), no TILT line (the numbers
right after the labels: TILT=NONE), a round opening written ``-D 0 0`` (a disk of diameter D, as
ies2rad reads it) and text after the last candela value. Blank lines anywhere, the header's too, are
skipped. More values than the counts announce are refused: which of them are meant cannot be told.
"""
from __future__ import annotations

import re
import sys

import numpy as np

from torchlight.errors import TorchlightError
from torchlight.photometry.distribution import (Opening, Photometry, Tilt, check_increasing, expand_symmetry, pad_gamma,
                                                parse_number, read_text)

HEADERS = {"IESNA:LM-63-1995": "1995", "IESNA:LM-63-2002": "2002", "IES:LM-63-2019": "2019",
           "IESNA:LM-63-2019": "2019", "IESNA91": "1991"}
FEET = 0.3048  # m
_SPLIT = re.compile(r"[\s,]+")
# LM-63-2002's and 2019's keywords: a line before TILT that starts with one, without its brackets, is that label.
KEYWORDS = ("TEST", "TESTLAB", "TESTDATE", "ISSUEDATE", "NEARFIELD", "MANUFAC", "LUMCAT", "LUMINAIRE", "LAMPCAT",
            "LAMP", "BALLAST", "BALLASTCAT", "MAINTCAT", "DISTRIBUTION", "FLASHAREA", "COLORCONSTANT", "LAMPPOSITION",
            "FILEGENINFO", "SEARCH", "OTHER", "MORE")


class _Numbers:
    """The numbers after the TILT line, with the line each came from."""

    def __init__(self, lines: list[str], first_line: int, path: str):
        self.path = path
        self.end = first_line + len(lines) - 1  # the file's last line (the line before them if none)
        self.items: list[tuple[str, int]] = []
        for k, line in enumerate(lines):
            self.items.extend((token, first_line + k) for token in _SPLIT.split(line.strip()) if token)
        self.at = 0

    def last_line(self) -> int:
        return self.items[-1][1] if self.items else self.end

    def take(self, what: str, *, integer: bool = False, count: int | None = None):
        """The next number (or ``count`` of them) as float (or int); an error naming the line otherwise."""
        n = 1 if count is None else count
        if self.at + n > len(self.items):
            line = self.last_line()
            have = len(self.items) - self.at
            raise TorchlightError(f"{self.path}:{line}: the file ends early: expected {n} value(s) for {what}, "
                                  f"found {have}")
        out = [parse_number(token, what, f"{self.path}:{line}", integer=integer)
               for token, line in self.items[self.at:self.at + n]]
        self.at += n
        return out[0] if count is None else np.array(out, dtype=np.float64)

    def line(self) -> int:
        """The line of the next number (or the last line)."""
        return self.items[self.at][1] if self.at < len(self.items) else self.last_line()


def read_ies(path: str) -> Photometry:
    """The :class:`Photometry` of an IES LM-63 file; a :class:`TorchlightError` naming the file and the
    line of the first thing wrong. What it reads in an older convention prints one
    ``torchlight: warning:`` line each on stderr."""
    name, text = read_text(path)
    photometry = parse_ies(text.lstrip("\ufeff\u00ef\u00bb\u00bf"), name)
    for warning in photometry.warnings:
        print(f"torchlight: warning: {warning}", file=sys.stderr)
    return photometry


def parse_ies(text: str, path: str = "<ies>") -> Photometry:
    """:func:`read_ies` on the text of a file (``path`` names it in messages). What it reads in an older or
    looser convention whose meaning is clear (no header line, labels without brackets, no TILT line, a
    disk written ``-D 0 0``, text after the last value) is read so, one line each in ``warnings``."""
    lines = text.splitlines()
    first = next((k for k, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise TorchlightError(f"{path}: the file is empty; expected an IES LM-63 photometric file")
    warnings: list[str] = []
    version = HEADERS.get(lines[first].strip().upper().replace(" ", ""), None)
    start = first + 1 if version else first
    if version is None:
        version = "1986"
        warnings.append(f"{path}:{first + 1}: no IESNA header line: read as LM-63-1986 (its ballast-lamp "
                        "photometric factor applied)")
    keywords, tilt_line, data_line = _labels(lines, start, version, path, warnings)
    tilt_text = lines[tilt_line].strip() if tilt_line is not None else "TILT=NONE"
    tilt_value = tilt_text.split("=", 1)[1].strip() if "=" in tilt_text else ""
    numbers = _Numbers(lines[data_line:], data_line + 1, path)
    tilt = None
    if tilt_value.upper() == "INCLUDE":
        geometry = numbers.take("the tilt data's lamp-to-luminaire geometry", integer=True)
        if geometry not in (1, 2, 3):
            raise TorchlightError(f"{path}:{numbers.items[numbers.at - 1][1]}: lamp-to-luminaire geometry {geometry}; "
                                  "expected 1, 2 or 3")
        count = numbers.take("the number of tilt angles", integer=True)
        if count < 1:
            raise TorchlightError(f"{path}:{numbers.items[numbers.at - 1][1]}: {count} tilt angles; expected at least 1")
        tilt = Tilt(geometry, numbers.take("the tilt angles", count=count), numbers.take("the tilt factors", count=count))
    elif tilt_value.upper() != "NONE":
        raise TorchlightError(f"{path}:{tilt_line + 1}: {tilt_text!r} names another file for the tilt data; "
                              "torchlight reads only the file it is given: expected TILT=NONE or TILT=INCLUDE")

    line = numbers.line()
    lamps = numbers.take("the number of lamps", integer=True)
    lumens = numbers.take("lumens per lamp")
    multiplier = numbers.take("the candela multiplier")
    n_vertical = numbers.take("the number of vertical angles", integer=True)
    n_horizontal = numbers.take("the number of horizontal angles", integer=True)
    kind_line = numbers.line()
    kind = numbers.take("the photometric type", integer=True)
    units = numbers.take("the units type", integer=True)
    opening_line = numbers.line()
    width, length, height = (numbers.take(f"the luminous opening's {w}") for w in ("width", "length", "height"))
    ballast = numbers.take("the ballast factor")
    second = numbers.take({"2002": "future use", "2019": "the file generation type"}.get(
        version, "the ballast-lamp photometric factor"))
    input_watts = numbers.take("the input watts")
    where = f"{path}:{line}"
    if kind != 1:
        names = {2: "type B (floodlights)", 3: "type A (automotive)"}
        raise TorchlightError(f"{path}:{kind_line}: photometric {names.get(kind, f'type {kind}')}; torchlight reads "
                              "type C photometry (photometric type 1) only")
    if units not in (1, 2):
        raise TorchlightError(f"{path}:{kind_line}: units type {units}; expected 1 (feet) or 2 (metres)")
    if lamps < 1 or n_vertical < 2 or n_horizontal < 1:
        raise TorchlightError(f"{where}: {lamps} lamps, {n_vertical} vertical and {n_horizontal} horizontal angles; "
                              "expected at least 1 lamp, 2 vertical angles and 1 horizontal angle")
    if not (lumens > 0 or lumens == -1):
        raise TorchlightError(f"{where}: lumens per lamp {lumens:g}; expected a positive number, or -1 (absolute photometry)")
    if not multiplier > 0 or not ballast > 0:
        raise TorchlightError(f"{where}: candela multiplier {multiplier:g}, ballast factor {ballast:g}; expected positive numbers")
    factor = multiplier * ballast
    if version in ("1986", "1991", "1995"):
        if not second > 0:
            raise TorchlightError(f"{where}: ballast-lamp photometric factor {second:g}; expected a positive number")
        factor *= second
    scale = FEET if units == 1 else 1.0
    opening = ies_opening(width * scale, length * scale, height * scale, f"{path}:{opening_line}", warnings)
    angles_line = numbers.line()
    gamma = numbers.take("the vertical angles", count=n_vertical)
    c = numbers.take("the horizontal angles", count=n_horizontal)
    candela_line = numbers.line()
    values = numbers.take("the candela values", count=n_vertical * n_horizontal)
    if numbers.at < len(numbers.items):
        token, extra_line = numbers.items[numbers.at]
        if not _is_number(token):  # a note after the data (ies2rad ignores it too)
            warnings.append(f"{path}:{extra_line}: text after the {n_vertical} x {n_horizontal} candela values "
                            f"ignored (first {token[:30]!r})")
        else:  # more values than the counts say: which ones are meant cannot be told
            raise TorchlightError(f"{path}:{extra_line}: {len(numbers.items) - numbers.at} value(s) after the "
                                  f"{n_vertical} x {n_horizontal} candela values (first {token!r}); expected the file "
                                  "to end")
    check_increasing(gamma, "the vertical angles", f"{path}:{angles_line}")
    check_increasing(c, "the horizontal angles", f"{path}:{angles_line}")
    if np.any(values < 0):
        raise TorchlightError(f"{path}:{candela_line}: a candela value is negative ({values.min():g}); expected >= 0")
    table = values.reshape(n_horizontal, n_vertical) * factor
    c, table, symmetry = expand_symmetry(c, table, f"{path}:{angles_line}")
    gamma, table = pad_gamma(gamma, table, f"{path}:{angles_line}")
    return Photometry(c=c, gamma=gamma, candela=table, lamp_flux=float("nan") if lumens == -1 else lamps * lumens,
                      symmetry=symmetry, opening=opening, source=path, format=f"IES LM-63-{version}", keywords=keywords,
                      tilt=tilt, input_watts=input_watts if input_watts > 0 else float("nan"), warnings=warnings)


def _labels(lines: list[str], start: int, version: str, path: str,
            warnings: list[str]) -> tuple[dict[str, str], int | None, int]:
    """``(keywords, tilt_line, data_line)``: the labels on ``lines[start:]`` before the TILT line, that
    line's index (None where there is none and the numbers follow the labels: read as TILT=NONE) and the
    index of the first line after it. ``[KEYWORD] text`` is a label; so is ``KEYWORD text`` (brackets left
    out; in 2002 and 2019, with a warning); other text is kept as ``TEXT`` (free text in 1986-1995)."""
    tilt_line = next((k for k in range(start, len(lines)) if lines[k].strip().upper().startswith("TILT")), None)
    end = tilt_line
    if tilt_line is None:
        end = next((k for k in range(start, len(lines)) if _is_number_line(lines[k])), None)
        if end is None:
            raise TorchlightError(f"{path}: no TILT= line; expected TILT=NONE or TILT=INCLUDE before the photometric data")
        warnings.append(f"{path}:{end + 1}: no TILT= line before the photometric data: read as TILT=NONE")
    keywords: dict[str, str] = {}
    loose: list[int] = []  # lines of a 2002 or 2019 file that are not [KEYWORD] lines
    last_key = None
    for k in range(start, end):
        line = lines[k].strip()
        if not line:
            continue
        match = re.match(r"\[([^\]]+)\]\s*(.*)", line)
        if match:
            key, value = match.group(1).strip().upper(), match.group(2).strip()
        else:
            if version in ("2002", "2019"):
                loose.append(k)
            bare = re.match(r"([A-Za-z]+)\b[\s:=]*(.*)", line)
            key, value = (bare.group(1).upper(), bare.group(2).strip()) if bare and bare.group(1).upper() in KEYWORDS \
                else ("TEXT", line)
        if key == "MORE" and last_key:
            keywords[last_key] += "\n" + value
        else:
            keywords[key] = value if key not in keywords else keywords[key] + "\n" + value
            last_key = key
    if loose:
        warnings.append(f"{path}:{loose[0] + 1}: {len(loose)} line(s) before TILT without [KEYWORD] brackets (first "
                        f"{lines[loose[0]].strip()[:40]!r}): read as labels")
    return keywords, tilt_line, end + 1 if tilt_line is not None else end


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _is_number_line(line: str) -> bool:
    """Whether ``line`` holds numbers only (at least one)."""
    tokens = [t for t in _SPLIT.split(line.strip()) if t]
    return bool(tokens) and all(_is_number(t) for t in tokens)


def ies_opening(width: float, length: float, height: float, where: str, warnings: list[str]) -> Opening:
    """The luminous opening from LM-63-2002's signed width, length and height (metres): 0 is none,
    negative a round dimension (a diameter). A negative width with length and height 0 is the older
    convention's disk (Radiance's ies2rad reads it so), read with a line in ``warnings``."""
    w, l, h = width, length, height
    if w == 0 and l == 0 and h == 0:
        return Opening("point")
    if w < 0 and l == 0 and h == 0:
        warnings.append(f"{where}: luminous opening width {w:g}, length 0 m: read as a disk {-w:g} m across "
                        f"(the older convention; LM-63-2002 writes {w:g} {w:g} 0)")
        return Opening("circle", -w, -w, 0.0)
    if w > 0 and l > 0:
        if h == 0:
            return Opening("rectangle", w, l, 0.0)
        if h > 0:
            return Opening("rectangle with luminous sides", w, l, h)
    if w < 0 and l < 0:
        if h == 0:
            return Opening("circle" if w == l else "ellipse", -w, -l, 0.0)
        if h > 0:
            return Opening("vertical cylinder" if w == l else "vertical ellipsoidal cylinder", -w, -l, h)
        return Opening("sphere" if w == l == h else "ellipsoidal spheroid", -w, -l, -h)
    if w < 0 and l > 0 and h < 0:
        return Opening("horizontal cylinder along the length" if w == h else
                       "horizontal ellipsoidal cylinder along the length", -w, l, -h)
    if w > 0 and l < 0 and h < 0:
        return Opening("horizontal cylinder along the width" if l == h else
                       "horizontal ellipsoidal cylinder along the width", w, -l, -h)
    raise TorchlightError(f"{where}: luminous opening width {w:g}, length {l:g}, height {h:g} m: no shape of "
                          "LM-63-2002 Table 1 has these signs")

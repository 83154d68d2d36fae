"""Writers of IES LM-63 and EULUMDAT files in their variants, from an analytic distribution, for the
parser tests (and later the forward checks against Radiance)."""
import math

import numpy as np


def shape(c, gamma, symmetry: str = "rotational", exponent: float = 4.0, peak: float = 1000.0):
    """An analytic I(C, γ), cd: ``peak`` · cos^n γ below the horizon (0 above), times a C dependence
    with exactly the ``symmetry``: none for rotational, cos 2C (quadrant), cos C (about C0-C180),
    sin C (about C90-C270), cos C + sin 2C / 2 (none)."""
    c, g = np.radians(np.asarray(c, dtype=float)), np.radians(np.asarray(gamma, dtype=float))
    down = np.where(g <= math.pi / 2, np.clip(np.cos(g), 0, None) ** exponent, 0.0)
    around = {"rotational": 1.0, "quadrant": 1 + 0.3 * np.cos(2 * c), "bilateral C0-C180": 1 + 0.3 * np.cos(c),
              "bilateral C90-C270": 1 + 0.3 * np.sin(c), "none": 1 + 0.3 * np.cos(c) + 0.15 * np.sin(2 * c)}[symmetry]
    return peak * down * around


STORED_C = {"rotational": [0.0], "quadrant": np.arange(0, 91, 15.0), "bilateral C0-C180": np.arange(0, 181, 15.0),
            "bilateral C90-C270": np.arange(90, 271, 15.0), "none": np.arange(0, 361, 15.0)}


def ies_text(*, version: str = "2002", separator: str = " ", per_line: int = 10, symmetry: str = "rotational",
             gamma=None, lumens: float = 1000.0, lamps: int = 1, multiplier: float = 1.0, ballast: float = 1.0,
             second: float = 1.0, watts: float = 12.0, units: int = 2, opening=(0.0, 0.0, 0.0), kind: int = 1,
             tilt: str = "NONE", exponent: float = 4.0, peak: float = 1000.0, values=None) -> str:
    """An IES file of the :func:`shape` (its candela values divided by multiplier · ballast · second,
    so that the luminaire's intensities are the shape's)."""
    gamma = np.arange(0, 91, 2.5) if gamma is None else np.asarray(gamma, dtype=float)
    c = np.asarray(STORED_C[symmetry])
    scale = multiplier * ballast * (second if version in ("1986", "1991", "1995") else 1.0)
    table = np.stack([shape(ci, gamma, symmetry, exponent, peak) for ci in c]) / scale
    header = {"1986": [], "1991": ["IESNA91"], "1995": ["IESNA:LM-63-1995"], "2002": ["IESNA:LM-63-2002"],
              "2019": ["IES:LM-63-2019"]}[version]
    lines = header + ["[TEST] made by the torchlight tests", "[MANUFAC] torchlight", f"TILT={tilt}"]
    if tilt == "INCLUDE":
        lines += ["1", "3", "0 45 90", "1.0 0.95 0.9"]
    numbers = [lamps, lumens, multiplier, len(gamma), len(c), kind, units, *opening, ballast, second, watts]
    numbers += list(gamma) + list(c) + (list(table.reshape(-1)) if values is None else list(values))
    text = [f"{x:.10g}" if isinstance(x, float) else str(x) for x in numbers]
    lines += [separator.join(text[k:k + per_line]) for k in range(0, len(text), per_line)]
    return "\n".join(lines) + "\n"


def ldt_text(*, symmetry: int = 1, shape_symmetry: str = "rotational", lamp_flux: float = 2000.0,
             conversion: float = 1.0, exponent: float = 4.0, peak: float = 1000.0, area=(100.0, 0.0, 0.0),
             decimal_comma: bool = False) -> str:
    """A EULUMDAT file of the :func:`shape` (intensities in cd per 1000 lm of ``lamp_flux``), storing
    the C planes its ``symmetry`` indicator keeps."""
    c_all = np.arange(0, 360, 15.0)
    gamma = np.arange(0, 181, 5.0)
    kept = {0: c_all, 1: c_all[:1], 2: c_all[c_all <= 180], 3: c_all[(c_all >= 90) & (c_all <= 270)],
            4: c_all[c_all <= 90]}[symmetry]
    per_klm = np.stack([shape(c, gamma, shape_symmetry, exponent, peak) for c in kept]) * 1000.0 / lamp_flux / conversion
    number = (lambda x: f"{x:.10g}".replace(".", ",")) if decimal_comma else (lambda x: f"{x:.10g}")
    length, width, height = area
    lines = ["torchlight tests", "1" if symmetry == 1 else "3", str(symmetry), str(len(c_all)), "15", str(len(gamma)), "5",
             "report 1", "test downlight", "TL-1", "test.ldt", "2026-12-15", "200", "0", "80",
             number(length), number(width), *[number(height)] * 4, "100", number(80.0), number(conversion), "0",
             "1", "1", "LED", number(lamp_flux), "3000K", "90", number(20.0), *["0.5"] * 10,
             *[number(c) for c in c_all], *[number(g) for g in gamma], *[number(v) for v in per_klm.reshape(-1)]]
    return "\r\n".join(lines) + "\r\n"


def downlight_room(folder, spec: dict, flux: float = 1000.0, watts: float = 10.0):
    """``folder`` with the built-in 6 x 4 x 3 m room (``room.ply``), a downlight of about ``flux`` lm and
    ``watts`` W (``down.ies``, cos² γ: Φ = 2π I0 / 3) and ``spec`` (``floor.json``): what the product,
    array and requirement tests locate on."""
    import json

    from torchlight.examples import scenes

    (folder / "down.ies").write_text(ies_text(lumens=-1, exponent=2.0, peak=flux * 3 / (2 * math.pi), watts=watts))
    scenes.room().mesh.export(folder / "room.ply")
    (folder / "floor.json").write_text(json.dumps(spec))
    return folder

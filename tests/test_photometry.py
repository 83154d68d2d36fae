"""IES LM-63 and EULUMDAT files in every variant, against the analytic distribution they were written
from; malformed files refused with the file and the line."""
import math
import os
import re

import numpy as np
import pytest

from tests.photometry_files import STORED_C, ies_text, ldt_text, shape
from torchlight.errors import TorchlightError
from torchlight.photometry import read_photometry
from torchlight.photometry.distribution import cone_flux, integrate
from torchlight.photometry.ies import parse_ies
from torchlight.photometry.ldt import parse_ldt

# Angles on every expanded grid (15° in C, 2.5° and 5° in γ), in every quadrant: the values must be exact.
C_TEST = np.array([0, 30, 75, 90, 135, 180, 210, 255, 300, 345])
G_TEST = np.array([0, 10, 30, 45, 60, 85, 90])


def assert_shape(photometry, symmetry="rotational", exponent=4.0, peak=1000.0, rel=1e-9):
    c, g = np.meshgrid(C_TEST, G_TEST, indexing="ij")
    assert np.allclose(photometry.intensity(c, g), shape(c, g, symmetry, exponent, peak), rtol=rel, atol=1e-9)
    assert np.all(photometry.intensity(c, g + 91) < 1e-12 * peak)  # none above the horizon (where none was measured)


@pytest.mark.parametrize("version", ["1986", "1991", "1995", "2002", "2019"])
@pytest.mark.parametrize("separator, per_line", [(" ", 10), (",", 7), (", ", 3), ("\t", 1)])
def test_every_version_and_layout_reads_the_same(version, separator, per_line):
    p = parse_ies(ies_text(version=version, separator=separator, per_line=per_line), "lamp.ies")
    assert p.format == f"IES LM-63-{version}" and p.symmetry == "rotational"
    assert_shape(p)
    assert p.lamp_flux == 1000.0 and p.input_watts == 12.0
    assert p.keywords["MANUFAC"] == "torchlight"


@pytest.mark.parametrize("symmetry", list(STORED_C))
def test_symmetries_expand_to_the_whole_sphere(symmetry):
    p = parse_ies(ies_text(symmetry=symmetry), "lamp.ies")
    assert p.symmetry == symmetry and p.c[0] == 0 and p.c[-1] == 360
    assert_shape(p, symmetry)


def test_flux_is_the_closed_form():
    for exponent in (1.0, 4.0, 20.0):  # Lambertian, a wide and a narrow beam
        p = parse_ies(ies_text(exponent=exponent, gamma=np.arange(0, 90.01, 0.5)), "lamp.ies")
        assert p.flux == pytest.approx(cone_flux(1000.0, exponent), rel=2e-4)
    # I linear between grid angles is integrated exactly: a constant over the lower hemisphere is 2π I.
    gamma = np.array([0.0, 30.0, 90.0, 90.000001, 180.0])
    assert integrate(np.array([0.0, 360.0]), gamma, np.array([[5.0, 5, 5, 0, 0]] * 2)) == pytest.approx(2 * math.pi * 5)
    assert parse_ies(ies_text(), "x.ies").per_lumen().flux == pytest.approx(1.0)


def test_multiplier_ballast_and_the_1995_ballast_lamp_factor():
    for version in ("1995", "2002"):
        p = parse_ies(ies_text(version=version, multiplier=2.5, ballast=0.9, second=0.8), "lamp.ies")
        assert_shape(p, rel=1e-8)  # the writer divided by what each version applies
    # 2002's second value is "future use": not applied.
    plain = parse_ies(ies_text(version="2002"), "a.ies")
    odd = parse_ies(ies_text(version="2002", second=0.5).replace("1 1 12", "1 0.5 12"), "b.ies")
    assert np.allclose(plain.candela, odd.candela)


def test_absolute_photometry_tilt_units_and_openings():
    p = parse_ies(ies_text(lumens=-1.0, tilt="INCLUDE", units=1, opening=(-0.5, -0.5, 0.0)), "abs.ies")
    assert math.isnan(p.lamp_flux) and p.flux == pytest.approx(cone_flux(1000.0, 4.0), rel=2e-3)
    assert p.tilt.geometry == 1 and list(p.tilt.angles) == [0, 45, 90] and list(p.tilt.factors) == [1.0, 0.95, 0.9]
    assert p.opening.shape == "circle" and p.opening.width == pytest.approx(0.5 * 0.3048)
    cases = {(0, 0, 0): "point", (0.6, 0.3, 0): "rectangle", (0.6, 0.3, 0.1): "rectangle with luminous sides",
             (-0.2, -0.3, 0): "ellipse", (-0.2, -0.2, 0.4): "vertical cylinder", (-0.2, -0.2, -0.2): "sphere",
             (-0.1, 1.2, -0.1): "horizontal cylinder along the length", (1.2, -0.1, -0.1): "horizontal cylinder along the width"}
    for opening, name in cases.items():
        got = parse_ies(ies_text(opening=opening), "o.ies").opening
        assert got.shape == name and got.size == pytest.approx(max(abs(x) for x in opening))
    with pytest.raises(TorchlightError, match=r"o\.ies:\d+: luminous opening"):
        parse_ies(ies_text(opening=(0.5, -0.5, 0.0)), "o.ies")


def line_of(text: str, needle: str) -> int:
    return next(k + 1 for k, line in enumerate(text.splitlines()) if needle in line)


def test_malformed_ies_files_name_the_file_and_line():
    good = ies_text(per_line=10)
    kind_line = line_of(good, " 1 2 0 0 0")  # ... photometric type 1, units 2, opening 0 0 0
    for kind, says in ((2, "type B"), (3, "type A")):
        with pytest.raises(TorchlightError, match=rf"^bad\.ies:{kind_line}: photometric {says}"):
            parse_ies(ies_text(per_line=10, kind=kind), "bad.ies")
    with pytest.raises(TorchlightError, match=r"^bad\.ies:4: 'TILT=lamp\.tlt' names another file"):
        parse_ies(ies_text(tilt="lamp.tlt"), "bad.ies")
    lines = good.splitlines()
    with pytest.raises(TorchlightError, match=rf"^bad\.ies:{len(lines) - 1}: the file ends early"):
        parse_ies("\n".join(lines[:-1]), "bad.ies")
    with pytest.raises(TorchlightError, match=rf"^bad\.ies:{len(lines) + 1}: 1 value\(s\) after"):
        parse_ies(good + "7\n", "bad.ies")
    broken = lines.copy()
    broken[-3] = broken[-3].replace(broken[-3].split()[2], "12x5")
    with pytest.raises(TorchlightError, match=rf"^bad\.ies:{len(lines) - 2}: the candela values: expected a number, got '12x5'"):
        parse_ies("\n".join(broken), "bad.ies")
    with pytest.raises(TorchlightError, match=r"^bad\.ies:\d+: a candela value is negative"):
        parse_ies(ies_text(values=[-1.0] + [1.0] * 36), "bad.ies")
    with pytest.raises(TorchlightError, match=r"vertical angles must increase"):
        parse_ies(ies_text(gamma=[0, 10, 5, 90]), "bad.ies")
    with pytest.raises(TorchlightError, match=r"no TILT= line"):
        parse_ies("IESNA:LM-63-2002\n[TEST] x\n", "bad.ies")
    # A line without brackets is a label (with a warning): what cannot be read is the missing data after TILT.
    with pytest.raises(TorchlightError, match=r"^bad\.ies:3: the file ends early: expected 1 value\(s\) for the number "
                                              r"of lamps, found 0"):
        parse_ies("IESNA:LM-63-2002\nhello\nTILT=NONE\n", "bad.ies")
    with pytest.raises(TorchlightError, match=r"^bad\.ies:\d+: luminous opening width -0\.1, length 0, height 0\.05 m: "
                                              "no shape"):
        parse_ies(ies_text(opening=(-0.1, 0.0, 0.05)), "bad.ies")  # not a disk: ies2rad refuses it too


def variant(name: str) -> tuple[str, str, str | None]:
    """``(file text, the same luminaire written to LM-63-2002, the warning its reading gives or None)``:
    what real files carry. The reference is a 2002 file with a ``-0.1 -0.1 0`` disk."""
    options = dict(opening=(-0.1, -0.1, 0.0), multiplier=2.0, ballast=0.9, second=0.5)
    good = ies_text(**options)
    if name == "disk written -D 0 0":
        return (ies_text(**{**options, "opening": (-0.1, 0.0, 0.0)}), good,
                r"^v\.ies:5: luminous opening width -0\.1, length 0 m: read as a disk 0\.1 m across \(the older convention")
    if name == "labels without brackets":
        text = good.replace("[TEST] made", "TEST made").replace("[MANUFAC] torchlight", "MANUFAC: torchlight")
        return (text.replace("TILT=", "Photometry by a gonio\nTILT="), good,
                r"^v\.ies:2: 3 line\(s\) before TILT without \[KEYWORD\] brackets \(first 'TEST made by the torchlight "
                r"tests'\): read as labels$")
    if name == "blank lines around the header and TILT":  # a 2002 file: its "future use" 0.5 is not applied
        return "\n \n" + good.replace("TILT=NONE\n", "\n\nTILT=NONE\n\n"), good, None
    if name == "no TILT line":
        return good.replace("TILT=NONE\n", ""), good, r"^v\.ies:4: no TILT= line before the photometric data: read as TILT=NONE$"
    if name == "LM-63-1986 without the IESNA line":  # free text before TILT; its ballast-lamp factor applies
        text = ies_text(**{**options, "version": "1986"}).replace("[TEST] made", "LUMINAIRE CATALOG NUMBER: made")
        return (text, good, r"^v\.ies:1: no IESNA header line: read as LM-63-1986 \(its ballast-lamp photometric factor "
                            r"applied\)$")
    if name == "text after the last value":
        return (good + "\nEnd of photometric data\x1a\n", good,
                rf"^v\.ies:{len(good.splitlines()) + 2}: text after the 37 x 1 candela values ignored \(first 'End'\)$")
    raise KeyError(name)


@pytest.mark.parametrize("name", ["disk written -D 0 0", "labels without brackets", "blank lines around the header and TILT",
                                  "no TILT line", "LM-63-1986 without the IESNA line", "text after the last value"])
def test_files_as_manufacturers_write_them_read_as_the_standard_file(name):
    text, good, warning = variant(name)
    p, reference = parse_ies(text, "v.ies"), parse_ies(good, "good.ies")
    assert np.allclose(p.candela, reference.candela, rtol=1e-9, atol=0) and np.array_equal(p.gamma, reference.gamma)
    assert_shape(p, rel=1e-8)  # the writer divided by the multiplier, ballast (and 1986's ballast-lamp) factors
    assert p.opening == reference.opening and p.opening.shape == "circle" and p.opening.width == pytest.approx(0.1)
    assert p.format == ("IES LM-63-1986" if "1986" in name else "IES LM-63-2002")
    if "1986" not in name:
        assert p.keywords["TEST"] == "made by the torchlight tests" and p.keywords["MANUFAC"] == "torchlight"
    if warning is None:
        assert p.warnings == []
    else:
        assert len(p.warnings) == 1 and re.match(warning, p.warnings[0]), p.warnings


@pytest.mark.parametrize("symmetry, shape_symmetry", [(0, "none"), (1, "rotational"), (2, "bilateral C0-C180"),
                                                      (3, "bilateral C90-C270"), (4, "quadrant")])
def test_eulumdat_symmetries_give_the_distribution(symmetry, shape_symmetry):
    p = parse_ldt(ldt_text(symmetry=symmetry, shape_symmetry=shape_symmetry, conversion=1.25), "lamp.ldt")
    assert p.format == "EULUMDAT" and p.symmetry == shape_symmetry and p.lamp_flux == 2000.0
    assert_shape(p, shape_symmetry, rel=1e-8)
    assert p.opening.shape == "circle" and p.opening.width == pytest.approx(0.1)
    # The same luminaire as an IES file reads the same.
    ies = parse_ies(ies_text(symmetry=shape_symmetry), "lamp.ies")
    c, g = np.meshgrid(np.arange(0, 360, 7.5), np.arange(0, 90, 5.0), indexing="ij")
    assert np.allclose(p.intensity(c, g), ies.intensity(c, g), rtol=1e-9)


def test_eulumdat_variants_and_malformed_files(tmp_path):
    comma = parse_ldt(ldt_text(decimal_comma=True, area=(600.0, 300.0, 20.0)), "comma.ldt")
    assert_shape(comma, rel=1e-8)
    assert comma.opening.shape == "rectangle with luminous sides" and comma.opening.length == pytest.approx(0.6)
    good = ldt_text()
    lines = good.splitlines()
    with pytest.raises(TorchlightError, match=r"^bad\.ldt:3: symmetry indicator 7"):
        parse_ldt("\r\n".join(lines[:2] + ["7"] + lines[3:]), "bad.ldt")
    with pytest.raises(TorchlightError, match=rf"^bad\.ldt:{len(lines) - 2}: the file ends early: expected .* on line {len(lines) - 1}"):
        parse_ldt("\r\n".join(lines[:-2]), "bad.ldt")
    with pytest.raises(TorchlightError, match=rf"^bad\.ldt:{len(lines) + 1}: 1 line\(s\) after the intensities"):
        parse_ldt(good + "5\r\n", "bad.ldt")
    with pytest.raises(TorchlightError, match=r"^bad\.ldt:23: .*light output ratio"):
        parse_ldt("\r\n".join(lines[:22] + ["180"] + lines[23:]), "bad.ldt")
    with pytest.raises(TorchlightError, match=r"^bad\.ldt:\d+: the C angles: expected a number, got 'x'"):
        parse_ldt(good.replace("\r\n15\r\n30\r\n", "\r\n15\r\nx\r\n", 1), "bad.ldt")
    path = tmp_path / "lamp.ldt"
    path.write_text(good)
    assert read_photometry(str(path)).symmetry == "rotational"
    with pytest.raises(TorchlightError, match="expected .ies"):
        read_photometry(str(tmp_path / "lamp.txt"))
    with pytest.raises(TorchlightError, match="not found"):
        read_photometry(str(tmp_path / "missing.ies"))


def ies2rad(path: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Radiance's own reading of an IES file (``ies2rad``): ``(C [nC], γ [nG], I [nC, nG])``, I scaled by
    the multiplier it writes into the scene (Radiance's units: a constant factor from candela)."""
    import re
    import subprocess

    from torchlight.io.radiance import _radiance_env

    folder, name = os.path.split(path)
    stem = os.path.splitext(name)[0]
    subprocess.run(["ies2rad", "-dm", "-t", "default", "-o", stem, name], cwd=folder, env=_radiance_env(),
                   check=True, capture_output=True)
    rad = open(os.path.join(folder, stem + ".rad")).read()
    multiplier = float(re.search(r"brightdata.*\n.*\n0\n1 (\S+)", rad).group(1))
    numbers = open(os.path.join(folder, stem + ".dat")).read().split()
    dims = int(numbers[0])
    axes, at = [], 1
    for _ in range(dims):
        begin, end, count = float(numbers[at]), float(numbers[at + 1]), int(numbers[at + 2])
        at += 3
        if begin == end == 0:  # uneven: the angles follow
            axes.append(np.array(numbers[at:at + count], dtype=float))
            at += count
        else:
            axes.append(np.linspace(begin, end, count))
    values = np.array(numbers[at:], dtype=float) * multiplier
    if dims == 1:
        return np.array([0.0]), axes[0], values.reshape(1, -1)
    return axes[0], axes[1], values.reshape(len(axes[0]), len(axes[1]))


def test_ies_reads_as_radiance_reads_it(tmp_path):
    """Every variant's intensities are proportional to Radiance's ies2rad's by one constant (its unit
    conversion), so versions, layouts, symmetries, multipliers and ballast factors read as Radiance
    reads them; but for the ballast-lamp photometric factor of LM-63-1995 and before, which the
    standard applies and ies2rad does not (torchlight follows the standard)."""
    import shutil

    if shutil.which("ies2rad", path=os.path.join(os.path.dirname(__import__("pyradiance").__file__), "bin")) is None:
        pytest.fail("pyradiance has no ies2rad")
    variants = [dict(), dict(version="1995", multiplier=2.0, ballast=0.8, second=0.9), dict(version="2019", separator=","),
                dict(symmetry="quadrant", per_line=3), dict(symmetry="bilateral C0-C180", multiplier=3.0),
                dict(symmetry="none", ballast=0.7), dict(symmetry="bilateral C90-C270"), dict(version="1986", exponent=20.0),
                dict(tilt="INCLUDE", peak=5000.0)]
    ratios = []
    for k, options in enumerate(variants):
        path = tmp_path / f"lamp{k}.ies"
        path.write_text(ies_text(**options))
        c, gamma, theirs = ies2rad(str(path))
        ours = read_photometry(str(path)).intensity(c[:, None], gamma[None, :])
        lit = theirs > 1e-3 * theirs.max()
        ratio = ours[lit] / theirs[lit]
        if options.get("version", "2002") in ("1986", "1991", "1995"):
            ratio = ratio / options.get("second", 1.0)
        assert ratio.max() / ratio.min() - 1 < 2e-5, options  # the same shape (ies2rad writes 6 digits)
        ratios.append(float(np.median(ratio)))
    assert max(ratios) / min(ratios) - 1 < 2e-5  # and the same scale: multipliers and ballast factors agree

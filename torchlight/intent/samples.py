"""Samples files: irradiance asked at scattered surface points, as a CSV (``x,y,z,nx,ny,nz,E[,E_min,E_max,
weight,region]``, an empty or NaN cell for "not given") or an NPZ (``points``, ``normals``, ``irradiance``
[, ``irradiance_min``, ``irradiance_max``, ``weight``]); reading them checked, writing them, and the unit
their positions are in."""
from __future__ import annotations

import csv
import io
import os
import re
import sys

import numpy as np
import torch

from torchlight.errors import TorchlightError
from torchlight.intent.intent import Intent, check_intent
from torchlight.units import metres_per

SAMPLE_COLUMNS = ("x", "y", "z", "nx", "ny", "nz", "E")
BOUND_COLUMNS = ("E_min", "E_max", "weight")  # optional: a minimum, a maximum, a weight per sample
REGION_COLUMN = "region"  # optional text: the name of the region a sample belongs to (a paint spec's rule)


def _check_values(values: np.ndarray, where: str, field: str, *, unpainted: bool = False) -> np.ndarray:
    """Irradiance values read from ``where``: finite and >= 0; with ``unpainted`` NaN is allowed
    (the point is not painted)."""
    bad = np.isinf(values) if unpainted else ~np.isfinite(values)
    if bad.any():
        expected = "finite irradiance >= 0, or NaN for unpainted" if unpainted else "finite irradiance >= 0"
        raise TorchlightError(f"{where}: {field} has a non-finite value at index {int(np.argmax(bad))} "
                              f"({int(bad.sum())} in all); expected {expected}")
    negative = values < 0  # NaN compares False
    if negative.any():
        k = int(np.argmax(negative))
        raise TorchlightError(f"{where}: {field} is negative at index {k} ({values[k]:g}); expected irradiance >= 0")
    return values


def intent_arrays(level, lower, upper, weight, where: str, names=("E", "E_min", "E_max")) -> dict[str, np.ndarray]:
    """Validated ``level, lower, upper, weight`` arrays (NaN = not given; weight NaN = 1); ``names`` name
    the first three in messages."""
    n = len(level)
    lower = np.full(n, np.nan) if lower is None else np.asarray(lower, dtype=np.float64)
    upper = np.full(n, np.nan) if upper is None else np.asarray(upper, dtype=np.float64)
    weight = np.ones(n) if weight is None else np.where(np.isnan(weight), 1.0, np.asarray(weight, dtype=np.float64))
    for name, values in zip(names, (level, lower, upper)):
        _check_values(values, where, name, unpainted=True)
    intent = check_intent(Intent(*(torch.from_numpy(np.asarray(a, dtype=np.float64)) for a in (level, lower, upper, weight))),
                          where)
    return {"level": intent.level.numpy(), "lower": intent.lower.numpy(), "upper": intent.upper.numpy(),
            "weight": intent.weight.numpy()}


def read_points_csv(path: str, *, require_irradiance: bool = True) -> dict[str, np.ndarray]:
    """Reads a CSV with header ``x,y,z,nx,ny,nz`` and, for a target, ``E`` and/or ``E_min``, ``E_max``
    (optionally ``weight``), in any column order; extra columns are ignored. An empty or ``nan`` cell in
    ``E``, ``E_min``, ``E_max`` means "not given" (a sample with none of them is unpainted), in
    ``weight`` it means 1.

    Returns:
        ``points [N, 3]``, ``normals [N, 3]`` (normalised) and, with a target, ``irradiance [N]``
        (NaN where not given), ``irradiance_min``, ``irradiance_max``, ``weight`` ``[N]``.
    """
    if not os.path.isfile(path):
        raise TorchlightError(f"{path}: samples file not found")
    try:
        with open(path, newline="", encoding="utf-8") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as error:
        raise TorchlightError(f"{path}: could not be read ({error})") from None
    first, _, body = text.partition("\n")
    if not first.strip():
        raise TorchlightError(f"{path}: empty file; expected a header {','.join(SAMPLE_COLUMNS)}")
    header = [h.strip() for h in next(csv.reader([first]))]
    missing = [c for c in SAMPLE_COLUMNS[:6] if c not in header]
    if require_irradiance and not any(c in header for c in ("E", "E_min", "E_max")):
        missing.append("E")
    if missing:
        need = SAMPLE_COLUMNS if require_irradiance else SAMPLE_COLUMNS[:6]
        raise TorchlightError(f"{path}: header lacks column(s) {', '.join(missing)}; expected "
                              f"{','.join(need)} (got {','.join(header)})")
    columns = [c for c in SAMPLE_COLUMNS + BOUND_COLUMNS if c in header]
    optional = set(SAMPLE_COLUMNS[6:] + BOUND_COLUMNS)  # may be empty: not given
    index = [header.index(c) for c in columns]
    data = _parse_columns(body, index, width=len(header))
    if data is None or np.isnan(data[:, :6]).any():  # something to point at: cell by cell, for the message
        data = _parse_cells(path, body, columns, index, optional)
    if len(data) == 0:
        raise TorchlightError(f"{path}: no samples after the header")
    column = {name: data[:, k] for k, name in enumerate(columns)}
    out = {"points": data[:, 0:3], "normals": data[:, 3:6]}
    if require_irradiance:
        nan = np.full(len(data), np.nan)
        out.update(irradiance=column.get("E", nan), irradiance_min=column.get("E_min", nan),
                   irradiance_max=column.get("E_max", nan), weight=column.get("weight", np.ones(len(data))))
        if REGION_COLUMN in header:
            at = header.index(REGION_COLUMN)
            rows = [row for row in csv.reader(body.splitlines()) if row]
            out["region"] = np.array([row[at].strip() if at < len(row) else "" for row in rows], dtype=object)
    return _validate_samples(out, path)


_EMPTY_CELL = re.compile(r"(?<=,)[ \t]*(?=,|\r?$)|^[ \t]*(?=,)", re.MULTILINE)


def _parse_columns(body: str, index: list[int], width: int | None = None) -> np.ndarray | None:
    """``[N, len(index)]`` the columns ``index`` of a CSV body (empty cells read as NaN, blank lines
    skipped): rows of ``width`` plain numbers in one pass (:func:`torchlight.ops.csv_numbers`), else by
    numpy's C parser; None where neither can (a cell not a number, a row too short, quoting)."""
    if not body.strip():
        return np.empty((0, len(index)))
    if '"' in body:
        return None
    if width is not None:
        from torchlight.ops import csv_numbers  # noqa: PLC0415  (the op library, loaded when a grid is read)

        plain = csv_numbers(body, index, width)
        if plain is not None:
            return plain
    if _may_have_empty_cells(body):
        body = _EMPTY_CELL.sub("nan", body)
    try:
        return np.loadtxt(io.StringIO(body), delimiter=",", usecols=index, ndmin=2, dtype=np.float64, comments=None)
    except ValueError:
        return None


def _may_have_empty_cells(body: str) -> bool:
    """False only where no cell of ``body`` is empty (the common file: a number in every cell), told
    without the regular expression, which takes a fifth of a second on a building's grid: with blanks
    and tabs removed, an empty cell leaves two commas together or a comma at a line's start or end."""
    bare = body.translate(_BLANKS)
    return (",," in bare or ",\n" in bare or ",\r" in bare or "\n," in bare or bare.startswith(",")
            or bare.endswith(","))


_BLANKS = str.maketrans("", "", " \t")


def _parse_cells(path: str, body: str, columns: list[str], index: list[int], optional: set) -> np.ndarray:
    """The slow reading of :func:`read_points_csv`, cell by cell, that names the first bad cell."""
    rows = list(csv.reader(body.splitlines()))
    data = np.empty((len(rows), len(columns)))
    for line, row in enumerate(rows, start=2):
        for k, (name, col) in enumerate(zip(columns, index)):
            text = row[col].strip() if col < len(row) else None
            if text == "" and name in optional:
                data[line - 2, k] = np.nan
                continue
            try:
                data[line - 2, k] = float(text)
            except (TypeError, ValueError):
                value = text if text is not None else "<missing>"
                raise TorchlightError(f"{path}: line {line}, column {name} = {value!r}; expected a number") from None
    return data


def _validate_samples(samples: dict[str, np.ndarray], where: str) -> dict[str, np.ndarray]:
    points, normals = samples["points"], samples["normals"]
    if not np.isfinite(points).all():
        raise TorchlightError(f"{where}: sample {int(np.argmax(~np.isfinite(points).all(1)))} has a non-finite position")
    if not np.isfinite(normals).all():
        raise TorchlightError(f"{where}: sample {int(np.argmax(~np.isfinite(normals).all(1)))} has a non-finite normal")
    length = np.linalg.norm(normals, axis=1)
    if (length < 1e-9).any():
        raise TorchlightError(f"{where}: sample {int(np.argmax(length < 1e-9))} has a zero normal; expected a direction")
    samples["normals"] = normals / length[:, None]
    if "irradiance" in samples:
        checked = intent_arrays(samples["irradiance"], samples.get("irradiance_min"), samples.get("irradiance_max"),
                                 samples.get("weight"), where)
        samples.update(irradiance=checked["level"], irradiance_min=checked["lower"], irradiance_max=checked["upper"],
                       weight=checked["weight"])
    return samples


NPZ_ARRAYS = {"points": "[N, 3]", "normals": "[N, 3]", "irradiance": "[N]"}
NPZ_OPTIONAL = ("irradiance_min", "irradiance_max", "weight")  # [N] each, NaN = not given


def read_samples(path: str) -> dict[str, np.ndarray]:
    """Reads a samples file: CSV (``x,y,z,nx,ny,nz,E[,E_min,E_max,weight]``) or NPZ (``points``,
    ``normals``, ``irradiance`` [, ``irradiance_min``, ``irradiance_max``, ``weight``]); NaN or empty =
    not given."""
    if path.lower().endswith(".npz"):
        if not os.path.isfile(path):
            raise TorchlightError(f"{path}: samples file not found")
        try:
            with np.load(path) as npz:
                arrays = {k: np.asarray(npz[k], dtype=np.float64) for k in npz.files}
        except Exception as error:  # numpy raises several kinds for a bad archive
            raise TorchlightError(f"{path}: could not be read as NPZ ({error})") from None
        for key, shape in NPZ_ARRAYS.items():
            if key not in arrays:
                raise TorchlightError(f"{path}: missing array '{key}' {shape}; has {sorted(arrays)}")
        n = len(arrays["points"])
        if arrays["points"].shape != (n, 3) or arrays["normals"].shape != (n, 3) or arrays["irradiance"].shape != (n,):
            raise TorchlightError(f"{path}: expected points [N, 3], normals [N, 3], irradiance [N]; got "
                                  f"{arrays['points'].shape}, {arrays['normals'].shape}, {arrays['irradiance'].shape}")
        for key in NPZ_OPTIONAL:
            if key in arrays and arrays[key].shape != (n,):
                raise TorchlightError(f"{path}: expected {key} [N] with N = {n}; got {arrays[key].shape}")
        if n == 0:
            raise TorchlightError(f"{path}: no samples")
        return _validate_samples({k: arrays[k] for k in (*NPZ_ARRAYS, *NPZ_OPTIONAL) if k in arrays}, path)
    if path.lower().endswith(".csv"):
        return read_points_csv(path)
    raise TorchlightError(f"{path}: unknown samples format; expected .csv or .npz")


def write_samples_csv(path: str, points: np.ndarray, normals: np.ndarray, irradiance: np.ndarray, *,
                      lower: np.ndarray | None = None, upper: np.ndarray | None = None,
                      weight: np.ndarray | None = None, region: list[str] | None = None) -> None:
    """Writes ``x,y,z,nx,ny,nz,E`` rows (the samples format :func:`read_samples` reads), with ``E_min``,
    ``E_max``, ``weight`` columns where given, and ``region`` (a name per row, empty for none: a paint
    spec's rule); NaN is written as an empty cell (not given)."""
    names = list(SAMPLE_COLUMNS)
    columns = [points, normals, np.asarray(irradiance, dtype=np.float64)[:, None]]
    for name, values in (("E_min", lower), ("E_max", upper), ("weight", weight)):
        if values is not None:
            names.append(name)
            columns.append(np.asarray(values, dtype=np.float64)[:, None])
    table = np.concatenate(columns, axis=1)
    quoted = None
    if region is not None:
        names.append(REGION_COLUMN)
        quoted = {name: _csv_cell(name) for name in set(region)}
    with open(path, "w", encoding="utf-8", newline="") as f:
        f.write(",".join(names) + "\n")
        for k, row in enumerate(table):
            f.write(",".join("" if np.isnan(x) else f"{x:.7g}" for x in row)
                    + ("" if quoted is None else "," + quoted[region[k]]) + "\n")


def _csv_cell(text: str) -> str:
    """``text`` as one CSV cell (quoted where it holds a comma, a quote or a line break)."""
    out = io.StringIO()
    csv.writer(out, lineterminator="").writerow([text])
    return out.getvalue()


def points_in_scene_unit(points: np.ndarray, scene, path: str) -> np.ndarray:
    """``[N, 3]`` metres: points of a file that goes with ``scene``'s mesh, written in the mesh's unit
    (``scene.mesh.unit``). Where they lie in the scene only when read as metres (a file torchlight wrote
    in metres, a grid exported separately), they are read so, and a line says it."""
    unit = scene.mesh.unit
    if unit == "m" or len(points) == 0:
        return points
    scaled = points * metres_per(unit)
    lo, hi = scene.bounds
    margin = 0.01 * float(np.linalg.norm(hi - lo))
    inside = lambda p: float((((p >= lo - margin) & (p <= hi + margin)).all(1)).mean())  # noqa: E731
    if inside(scaled) < 0.5 and inside(points) > 0.9:
        print(f"torchlight: note: {path}: the points lie in the scene in metres, not in {unit}: read in metres",
              file=sys.stderr)
        return points
    return scaled

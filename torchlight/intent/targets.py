"""Targets: what the designer wants on the surfaces, looked up anywhere on them as an :class:`Intent`.

Sources: a per-vertex float property of a PLY (``vertex:NAME``, NaN = unpainted, with optional
``NAME_min`` / ``NAME_max`` / ``NAME_weight`` / ``painted`` companions), vertex colours (painted
brightness, converted by the albedo: E = B / ρ; alpha 0 = unpainted), a samples file (CSV
``x,y,z,nx,ny,nz,E[,E_min,E_max,weight]`` with empty or NaN cells for "not given", or NPZ with
``points``, ``normals``, ``irradiance`` [, ``irradiance_min``, ``irradiance_max``, ``weight``]), a
paint spec (:mod:`torchlight.intent.paint`), or a forward simulation of known lights (painted
everywhere, exactly).

Lookups never carry a level into unpainted points: a point is painted only where the samples (or
vertices) nearest to it are, and its values come from painted ones alone.
"""
from __future__ import annotations

import csv
import io
import os
import re
import sys

import numpy as np
import torch

from torchlight._open3d import o3d
from torchlight.errors import TorchlightError
from torchlight.fingerprint import fingerprint
from torchlight.intent.intent import Intent, check_intent
from torchlight.units import metres_per

SAMPLE_COLUMNS = ("x", "y", "z", "nx", "ny", "nz", "E")
BOUND_COLUMNS = ("E_min", "E_max", "weight")  # optional: a minimum, a maximum, a weight per sample
REGION_COLUMN = "region"  # optional text: the name of the region a sample belongs to (a paint spec's rule)
SAMPLE_SMOOTHING = 0.1  # of the neighbours' mean squared distance, added to each one's in the fit's weights
REACH = 2.0  # samples speak for points up to this many of their spacings away (a grid cell's corner: 0.71)


class Target:
    """What is wanted on the scene's surfaces. Subclasses give :meth:`intent_at` (or just :meth:`at`
    for a target painted everywhere with exact levels)."""

    def intent_at(self, points: torch.Tensor, normals: torch.Tensor) -> Intent:
        """The intent at surface points ``[N, 3]`` with unit normals ``[N, 3]``."""
        return Intent.exact(self.at(points, normals))

    def at(self, points: torch.Tensor, normals: torch.Tensor) -> torch.Tensor:
        """Irradiance asked at surface points ``[N, 3]`` with normals ``[N, 3]``: ``[N]`` W/m², each
        point's vote level (:attr:`Intent.vote_level`: 0 where nothing or only darkness is asked)."""
        return self.intent_at(points, normals).vote_level

    def intent_at_texels(self, scene, index: torch.Tensor | None = None) -> Intent:
        """The intent at the covered atlas texels, in the order of ``scene.texel_points()`` (those
        selected by ``index [N]`` if given)."""
        _, centre, normal = scene.texel_points()
        if index is not None:
            centre, normal = centre[index], normal[index]
        return self.intent_at(centre, normal).to(centre.device)

    def texel_intent(self, scene) -> Intent:
        """:meth:`intent_at_texels` at every covered texel, looked up once per scene atlas and kept (a
        scene's atlas is new when its planes change): a run's fit points
        (:func:`torchlight.inverse.sampling.texel_points`) then take theirs from it, and its report and
        :meth:`at_texels` (the interreflection loop's first estimate) read all of them."""
        kept = self.kept_texel_intent(scene)
        if kept is None:
            kept = self.intent_at_texels(scene)
            self._texel_intent = (scene.atlas, kept)
        return kept

    def kept_texel_intent(self, scene) -> Intent | None:
        """What :meth:`texel_intent` kept for ``scene``'s atlas, or None where it was not asked for."""
        kept = self.__dict__.get("_texel_intent")
        return kept[1] if kept is not None and kept[0] is scene.atlas else None

    def at_texels(self, scene) -> torch.Tensor:
        """:meth:`at` at every covered atlas texel centre: ``[H, W]`` (0 outside the mask)."""
        rc, centre, _ = scene.texel_points()
        out = torch.zeros(scene.atlas.size, device=centre.device)
        out[rc[:, 0], rc[:, 1]] = self.texel_intent(scene).vote_level.to(out)
        return out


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


def _intent_arrays(level, lower, upper, weight, where: str, names=("E", "E_min", "E_max")) -> dict[str, np.ndarray]:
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


def _element_intent(count: int, each: str, what: str, where: str, names, values, lower, upper, weight) -> Intent:
    """The intent of ``count`` mesh elements (``each``: vertex, face) from ``[count]`` arrays (lower,
    upper, weight may be None), checked: ``what`` names the source in a wrong shape's message, ``where``
    and ``names`` in the values' (:func:`_intent_arrays`)."""
    fields = {}
    for name, array in (("values", values), ("lower", lower), ("upper", upper), ("weight", weight)):
        if array is None:
            continue
        array = np.asarray(array, dtype=np.float64)
        if array.shape != (count,):
            raise TorchlightError(f"{what}: expected {count} {name} (one per {each}), got shape {array.shape}")
        fields[name] = array
    checked = _intent_arrays(fields["values"], fields.get("lower"), fields.get("upper"), fields.get("weight"), where,
                             names)
    return Intent(*(torch.from_numpy(checked[k]).float() for k in ("level", "lower", "upper", "weight")))


# -- samples files ----------------------------------------------------------------------------------------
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
        checked = _intent_arrays(samples["irradiance"], samples.get("irradiance_min"), samples.get("irradiance_max"),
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


class SampleTarget(Target):
    """Target given at scattered samples, interpolated over the nearest samples whose normals agree (a 6D
    search on position and ``normal_weight``·normal): a weighted least-squares plane in the query's
    tangent plane (moving least squares of degree 1, exact for linear fields, so a coarse grid of samples
    does not turn into flat spots), kept within the neighbours' range; inverse distance weighting where
    the neighbours do not span the plane.

    A query is painted where most of its neighbours (by inverse distance) are; its level and bounds then
    come from the painted neighbours that have them, never from unpainted ones.

    Args:
        points, normals: ``[M, 3]`` samples; irradiance: ``[M]`` level (NaN = none);
        lower, upper, weight: ``[M]`` minimum, maximum (NaN = none), weight (default 1).
    """

    def __init__(self, points, normals, irradiance, *, lower=None, upper=None, weight=None, region=None,
                 neighbours: int = 4, normal_weight: float = 1.0):
        self.points = torch.as_tensor(np.asarray(points), dtype=torch.float32)
        self.normals = torch.as_tensor(np.asarray(normals), dtype=torch.float32)
        nan = torch.full((len(self.points),), float("nan"))
        as_field = lambda x, default: default.clone() if x is None else torch.as_tensor(np.asarray(x), dtype=torch.float32)  # noqa: E731
        self.intent = Intent(as_field(irradiance, nan), as_field(lower, nan), as_field(upper, nan),
                             as_field(weight, torch.ones_like(nan)))
        self.neighbours, self.normal_weight = min(neighbours, len(self.points)), normal_weight
        features = torch.cat([self.points, normal_weight * self.normals], 1).numpy()
        self._index = o3d.core.nns.NearestNeighborSearch(o3d.core.Tensor(np.ascontiguousarray(features)))
        self._index.knn_index()
        self._spacing = None
        # Region names (a paint spec's rules, written by `torchlight paint`): in the order first given.
        names = [] if region is None else list(dict.fromkeys(r for r in region if r))
        self.region_names = names or None
        self._region = torch.tensor([names.index(r) if r else -1 for r in region], dtype=torch.int64) if names else None

    @property
    def irradiance(self) -> torch.Tensor:
        """``[M]`` the samples' levels (NaN where none)."""
        return self.intent.level

    def regions_at(self, points: torch.Tensor, normals: torch.Tensor) -> torch.Tensor | None:
        """``[N]`` int64 the region (of :attr:`region_names`) of the sample nearest each point facing its way,
        -1 for none; None where the samples name no regions."""
        if self._region is None:
            return None
        q = torch.cat([points.detach().float().cpu(), self.normal_weight * normals.detach().float().cpu()], 1)
        idx, _ = self._index.knn_search(o3d.core.Tensor(np.ascontiguousarray(q.numpy())), 1)
        return self._region[torch.from_numpy(idx.numpy().astype(np.int64))[:, 0]]

    def spacing(self) -> torch.Tensor:
        """``[M]`` each sample's typical distance to its nearest samples facing its way (the median of up
        to four), m: the side of the square of surface it stands for. A sample alone gets NaN."""
        if self._spacing is None:
            self._spacing = self._spacing_of_samples()
        return self._spacing

    def _spacing_of_samples(self) -> torch.Tensor:
        features = torch.cat([self.points, self.normal_weight * self.normals], 1).numpy()
        k = min(5, len(self.points))
        idx, d2 = self._index.knn_search(o3d.core.Tensor(np.ascontiguousarray(features)), k)
        idx, d2 = torch.from_numpy(idx.numpy().astype(np.int64)), torch.from_numpy(d2.numpy()).double()
        # Distances in position alone, of the neighbours facing the same way (the first is the sample).
        near = (self.points[idx] - self.points[:, None]).double().norm(dim=-1)
        agree = (self.normals[idx] * self.normals[:, None]).sum(-1) > 0.5
        agree[:, 0] = False
        near = torch.where(agree & (near > 0), near, torch.full_like(near, float("nan")))
        return near.nanmedian(dim=1).values

    @classmethod
    def from_file(cls, path: str, *, scene=None, **kwargs) -> "SampleTarget":
        """The samples of ``path``; with ``scene``, their positions are read in its mesh's unit (see
        :func:`points_in_scene_unit`)."""
        s = read_samples(path)
        if scene is not None:
            s["points"] = points_in_scene_unit(s["points"], scene, path)
        target = cls(s["points"], s["normals"], s["irradiance"], lower=s.get("irradiance_min"),
                     upper=s.get("irradiance_max"), weight=s.get("weight"), region=s.get("region"), **kwargs)
        if not bool(target.intent.painted.any()):
            raise TorchlightError(f"{path}: every sample is unpainted (E, E_min and E_max empty or NaN, or weight 0): "
                                  "nothing to light")
        return target

    def intent_at(self, points, normals):
        from torchlight.scene.planes import tangent_frame

        p, n = points.detach().float().cpu(), normals.detach().float().cpu()
        q = torch.cat([p, self.normal_weight * n], 1)
        idx, d2 = self._index.knn_search(o3d.core.Tensor(np.ascontiguousarray(q.numpy())), self.neighbours)
        idx, d2 = torch.from_numpy(idx.numpy().astype(np.int64)), torch.from_numpy(d2.numpy())
        agree = (self.normals[idx] * n[:, None]).sum(-1) > 0.5
        agree[~agree.any(1), 0] = True  # no neighbour faces the same way: the nearest one speaks
        weight = agree / (d2 + 1e-6)
        painted_near = self.intent.painted[idx]  # [N, K]
        painted = (weight * painted_near).sum(1) > 0.5 * weight.sum(1)
        # Beyond the samples' reach (a grid on the floor and the walls says nothing of the ceiling) a point
        # is not painted: its nearest sample facing its way is farther than REACH of its neighbours' spacing.
        distance = torch.where(agree, (self.points[idx] - p[:, None]).norm(dim=-1), torch.full_like(d2, float("inf")))
        spacing = torch.where(agree, self.spacing()[idx], torch.zeros_like(d2))  # NaN: a lone sample, no limit
        painted &= distance.amin(1) <= REACH * spacing.nan_to_num(float("inf")).amax(1)
        u, v = tangent_frame(n, torch.tensor([0.0, 0.0, 1.0]))
        offset = (self.points[idx] - p[:, None]).double()
        basis = torch.stack([torch.ones_like(offset[..., 0]), (offset * u[:, None].double()).sum(-1),
                             (offset * v[:, None].double()).sum(-1)], -1)  # [N, K, 3]

        nan = torch.full((len(p),), float("nan"))

        def interpolate(field: torch.Tensor) -> torch.Tensor:
            if bool(torch.isnan(field).all()):  # a field no sample gives (a grid of levels has no bounds)
                return nan
            values = field[idx]  # [N, K]
            usable = agree & painted_near & ~torch.isnan(values)
            return _moving_least_squares(values, usable, weight, d2, basis)

        level, lower, upper = (torch.where(painted, interpolate(f), nan) for f in
                               (self.intent.level, self.intent.lower, self.intent.upper))
        w_painted = weight * painted_near
        sample_weight = (w_painted * self.intent.weight[idx]).sum(1) / w_painted.sum(1).clamp_min(1e-30)
        intent = Intent(level, lower, upper, torch.where(painted, sample_weight, torch.zeros_like(sample_weight)))
        return intent.to(points.device)


def _moving_least_squares(values, usable, idw_weight, d2, basis) -> torch.Tensor:
    """Degree-1 moving least squares of ``values [N, K]`` over the ``usable [N, K]`` neighbours (offsets
    ``basis [N, K, 3]`` = 1, x, y in the query's tangent plane), clamped to their range; inverse distance
    (``idw_weight``) where they do not span the plane; NaN where none is usable."""
    values = torch.where(usable, values, torch.zeros_like(values))
    w_idw = idw_weight * usable
    idw = (w_idw * values).sum(1) / w_idw.sum(1).clamp_min(1e-30)
    # Weights for the fit stay finite at a sample (1/d² would make its neighbours count for nothing), yet
    # a sample outweighs its neighbours tenfold at its own place: on a coarse grid over a small room (a
    # Cornell box at 10 cm) equal weights blurred the shadow edges and the light came back 4.5 % dim.
    typical = ((d2 * usable).sum(1) / usable.sum(1).clamp_min(1)).double()
    w = usable / (d2.double() + SAMPLE_SMOOTHING * typical[:, None] + 1e-12)
    normal_matrix = torch.einsum("nk,nki,nkj->nij", w, basis, basis)
    rhs = torch.einsum("nk,nki,nk->ni", w, basis, values.double())
    scale = normal_matrix[:, 0, 0].clamp_min(1e-30)
    # Spanning the plane: the neighbours' weighted spread in both directions is not degenerate.
    spread = torch.linalg.det(normal_matrix[:, 1:, 1:] * scale[:, None, None] - normal_matrix[:, 1:, :1]
                              * normal_matrix[:, :1, 1:]) / scale.pow(4)
    reach = (d2.double() * usable).amax(1).clamp_min(1e-12)
    ok = (usable.sum(1) >= 3) & (spread > 1e-3 * reach.pow(2))
    safe = normal_matrix + 1e-9 * torch.eye(3, dtype=torch.float64) * scale[:, None, None]
    fitted, info = torch.linalg.solve_ex(safe, rhs[..., None])
    fitted = fitted[:, 0, 0]
    ok = ok & (info == 0) & torch.isfinite(fitted)
    low = torch.where(usable, values, torch.full_like(values, float("inf"))).amin(1).double()
    high = torch.where(usable, values, torch.full_like(values, -float("inf"))).amax(1).double()
    fitted = torch.minimum(torch.maximum(fitted.nan_to_num(0.0), low), high)
    value = torch.where(ok, fitted.float(), idw)
    return torch.where(usable.any(1), value, torch.full_like(value, float("nan")))


# -- vertex values ----------------------------------------------------------------------------------------
class VertexTarget(Target):
    """Target given per mesh vertex, interpolated barycentrically at the closest point of the mesh.

    A point is painted where the corner of its face nearest to it (largest barycentric weight) is; its
    values interpolate the face's corners that have them (NaN corners left out).

    Args:
        scene: the :class:`Scene` whose mesh the values belong to.
        values: ``[V]`` level per vertex (NaN = unpainted); lower, upper, weight: ``[V]`` or None.
    """

    def __init__(self, scene, values, *, lower=None, upper=None, weight=None, where: str | None = None,
                 names=("vertex values", "vertex minimums", "vertex maximums")):
        self.scene = scene
        self.intent = _element_intent(len(scene.mesh.vertices), "vertex", "vertex target", where or scene.mesh.source,
                                      names, values, lower, upper, weight)
        self._faces = torch.from_numpy(scene.mesh.faces)

    @property
    def values(self) -> torch.Tensor:
        """``[V]`` the vertices' levels (NaN where none)."""
        return self.intent.level

    @classmethod
    def from_property(cls, scene, name: str) -> "VertexTarget":
        """Per-vertex float property ``name`` of the scene's PLY (NaN = unpainted), with the companions
        ``name_min``, ``name_max``, ``name_weight`` (or ``weight``) and ``painted`` (0 = unpainted) where
        the file has them."""
        props, source = scene.mesh.vertex_properties, scene.mesh.source
        if name not in props:
            have = ", ".join(sorted(k for k in props if k not in ("rgb", "alpha"))) or "none"
            raise TorchlightError(f"{source}: no vertex property {name!r} (vertex properties: {have})")
        weight = props.get(f"{name}_weight", props.get("weight"))
        if "painted" in props:
            weight = np.where(props["painted"] > 0, 1.0 if weight is None else weight, 0.0)
        target = cls(scene, props[name], lower=props.get(f"{name}_min"), upper=props.get(f"{name}_max"), weight=weight,
                     where=source, names=tuple(f"vertex property {n!r}" for n in (name, f"{name}_min", f"{name}_max")))
        if not bool(target.intent.painted.any()):
            raise TorchlightError(f"{source}: vertex property {name!r} paints no vertex (all NaN or unpainted): "
                                  "nothing to light")
        return target

    @classmethod
    def from_colors(cls, scene, *, albedo=0.7, scale: float = 1.0, srgb: bool = True) -> "VertexTarget":
        """Painted brightness from vertex colours: luminance (Rec. 709) × ``scale`` / ``albedo``; a vertex
        whose colour has alpha 0 is unpainted.

        Args:
            albedo: surface reflectance ρ in (0, 1), or ``[F]`` per kept face (a vertex takes the
                area-weighted mean of its faces'); brightness B = ρ·E, so E = B / ρ.
            scale: brightness (radiosity, W/m²) of a white vertex.
            srgb: colours are sRGB-encoded (as in most files) and are linearised first.
        """
        if "rgb" not in scene.mesh.vertex_properties:
            raise TorchlightError(f"{scene.mesh.source}: the mesh has no vertex colours")
        mesh = scene.mesh
        face_albedo = np.broadcast_to(np.asarray(albedo, dtype=np.float64), (len(mesh.faces),))
        area = mesh.face_areas
        total = np.bincount(mesh.faces.reshape(-1), np.repeat(area * face_albedo, 3), minlength=len(mesh.vertices))
        weight = np.bincount(mesh.faces.reshape(-1), np.repeat(area, 3), minlength=len(mesh.vertices))
        vertex_albedo = np.where(weight > 0, total / np.maximum(weight, 1e-300), float(face_albedo.mean()))
        if not ((vertex_albedo > 0) & (vertex_albedo < 1)).all():
            raise TorchlightError(f"{mesh.source}: albedo must be in (0, 1) to turn painted brightness into "
                                  f"irradiance (E = B / albedo), got {float(vertex_albedo.min()):g} at some vertex")
        rgb = mesh.vertex_properties["rgb"]
        if srgb:
            rgb = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
        luminance = rgb @ np.array([0.2126, 0.7152, 0.0722])
        level = scale * luminance / vertex_albedo
        alpha = mesh.vertex_properties.get("alpha")
        if alpha is not None:
            level = np.where(alpha > 0, level, np.nan)
            if np.isnan(level).all():
                raise TorchlightError(f"{mesh.source}: every vertex colour has alpha 0 (unpainted): nothing to light")
        return cls(scene, level, where=mesh.source, names=("vertex colours", "", ""))

    def _interpolate(self, face, uv) -> Intent:
        corners = self._faces[face]  # [N, 3]
        bary = torch.stack([1 - uv[:, 0] - uv[:, 1], uv[:, 0], uv[:, 1]], 1)  # [N, 3]
        nearest = corners.gather(1, bary.argmax(1, keepdim=True))[:, 0]
        painted = self.intent.painted[nearest]

        def interpolate(field):
            values = field[corners]
            usable = ~torch.isnan(values) & self.intent.painted[corners]
            w = bary * usable
            value = (w * values.nan_to_num(0.0)).sum(1) / w.sum(1).clamp_min(1e-30)
            return torch.where(painted & usable.any(1), value, torch.full_like(value, float("nan")))

        weight = torch.where(painted, interpolate(self.intent.weight), torch.zeros(len(face)))
        return Intent(interpolate(self.intent.level), interpolate(self.intent.lower), interpolate(self.intent.upper),
                      weight.nan_to_num(0.0))

    def intent_at(self, points, normals):
        from torchlight.forward.visibility import surface_plane

        face, uv = faces_on_planes(self.scene, points, surface_plane(self.scene, points, normals))
        return self._interpolate(face, uv).to(points.device)

    def intent_at_texels(self, scene, index=None):
        face, uv = texel_faces(scene)
        if index is not None:
            face, uv = face[index.cpu()], uv[index.cpu()]
        return self._interpolate(face, uv).to(scene.device)


class FaceTarget(Target):
    """Target given per mesh face (what the studio paints): each point takes the intent of the face it
    lies on (closest face), a texel that of the face under its centre.

    Args:
        scene: the :class:`Scene` whose mesh faces (``scene.mesh.faces``, ``F`` of them) the values belong to.
        values: ``[F]`` level per face (NaN = unpainted); lower, upper, weight: ``[F]`` or None.
    """

    def __init__(self, scene, values, *, lower=None, upper=None, weight=None, where: str = "face target"):
        self.scene = scene
        self.intent = _element_intent(len(scene.mesh.faces), "face", where, where,
                                      ("face levels", "face minimums", "face maximums"), values, lower, upper, weight)

    def intent_at(self, points, normals):
        from torchlight.forward.visibility import surface_plane

        face, _ = faces_on_planes(self.scene, points, surface_plane(self.scene, points, normals))
        return self.intent.subset(face).to(points.device)

    def intent_at_texels(self, scene, index=None):
        face, _ = texel_faces(scene)
        if index is not None:
            face = face[index.cpu()]
        return self.intent.subset(face).to(scene.device)


def closest_faces(points: torch.Tensor, raycaster, face_ids: torch.Tensor | None = None):
    """The mesh face closest to each of ``points [N, 3]`` (among ``raycaster``'s triangles; ``face_ids``
    maps their indices to the mesh's) and the barycentric (u, v) there: ``[N]`` int64, ``[N, 2]``."""
    q = o3d.core.Tensor(np.ascontiguousarray(points.detach().float().cpu().numpy()))
    hit = raycaster.compute_closest_points(q)
    face = torch.from_numpy(hit["primitive_ids"].numpy().astype(np.int64))
    return (face if face_ids is None else face_ids[face]), torch.from_numpy(hit["primitive_uvs"].numpy())


def faces_on_planes(scene, points: torch.Tensor, plane: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The face of plane ``plane [N]`` closest to each of ``points [N, 3]`` and the barycentric (u, v)
    there: ``[N]`` int64, ``[N, 2]``. A point on an edge where planes meet (a wall standing on the floor)
    is looked up among its own plane's faces, not whichever is nearest."""
    points, plane = points.detach().cpu(), plane.cpu()
    face, uv = closest_faces(points, scene.raycaster)
    for p in torch.unique(plane[scene.face_plane[face] != plane]).tolist():
        redo = (plane == p) & (scene.face_plane[face] != plane)
        ids = torch.nonzero(scene.face_plane == p)[:, 0]
        if len(ids) == 0:  # a mid-air plane: no face of its own (its texels are no surface)
            continue
        own = o3d.t.geometry.RaycastingScene()
        own.add_triangles(o3d.core.Tensor(scene.mesh.vertices.astype(np.float32)),
                          o3d.core.Tensor(scene.mesh.faces[ids.numpy()].astype(np.uint32)))
        face[redo], uv[redo] = closest_faces(points[redo], own, ids)
    return face, uv


def texel_faces(scene) -> tuple[torch.Tensor, torch.Tensor]:
    """The mesh face under each covered texel centre (order of ``scene.texel_points()``) and the
    barycentric (u, v) of the centre on it: ``[N]`` int64, ``[N, 2]``. A centre on an edge where
    another plane meets this one (a wall standing on the floor) is looked up among its own plane's
    faces only. Cached on the scene."""
    cached = getattr(scene, "_texel_faces", None)
    if cached is not None:
        return cached
    rc, centre, _ = scene.texel_points()
    centre = centre.cpu()

    face, uv = faces_on_planes(scene, centre, scene.atlas.texel_plane[rc[:, 0], rc[:, 1]].cpu())
    scene._texel_faces = (face, uv)
    return face, uv


# -- simulated --------------------------------------------------------------------------------------------
class SimulatedTarget(Target):
    """Target made by forward simulation of known lights (direct light, with shadows). The simulation at
    the last few point sets is kept: a round trip asks again at the same points (the runs of a benchmark,
    of a power sweep), and the known lights' light there is the test's input, not work of the inverse."""

    REMEMBERED = 4  # point sets whose simulation is kept

    def __init__(self, scene, lights, *, samples_per_side: int = 3):
        self.scene, self.lights, self.samples_per_side = scene, lights, samples_per_side
        self._known: dict = {}

    def at(self, points, normals):
        from torchlight.forward.direct import irradiance

        key = fingerprint(points, normals)
        if key not in self._known:
            if len(self._known) >= self.REMEMBERED:
                self._known.pop(next(iter(self._known)))
            self._known[key] = irradiance(points, normals, self.lights.to(points.device), scene=self.scene,
                                          samples_per_side=self.samples_per_side)
        return self._known[key].clone()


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


def load_target(spec: str, scene, *, albedo=0.7) -> Target:
    """Target from a command-line spec: ``vertex:NAME`` (PLY property; ``vertex:rgb`` for vertex colours,
    converted by ``albedo``, uniform or ``[F]`` per kept face), a paint spec (``.json``, or
    ``builtin:NAME`` for one of :data:`torchlight.intent.examples.SPECS`) or a samples file path
    (``.csv`` / ``.npz``; positions in the unit of the scene's mesh)."""
    if spec.lower().endswith(".json") or spec.startswith("builtin:"):
        from torchlight.intent.paint import PaintSpec  # noqa: PLC0415  (paint builds on this module)

        if spec.startswith("builtin:"):
            from torchlight.intent.examples import builtin_spec  # noqa: PLC0415

            return PaintSpec(scene, builtin_spec(spec[len("builtin:"):]), where=spec)
        return PaintSpec.from_file(scene, spec)
    if spec.startswith("vertex:"):
        name = spec[len("vertex:"):]
        if not name:
            raise TorchlightError("target 'vertex:' needs a property name, e.g. vertex:irradiance")
        props = scene.mesh.vertex_properties
        if name == "rgb" or (name in ("color", "colors") and name not in props):
            return VertexTarget.from_colors(scene, albedo=albedo)
        return VertexTarget.from_property(scene, name)
    return SampleTarget.from_file(spec, scene=scene)

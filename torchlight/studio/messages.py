"""The binary messages between the studio's page and its server (little-endian throughout), and the
paint spec the page saves: what the page paints is exactly what ``locate`` gets."""
from __future__ import annotations

import json
import struct
from dataclasses import dataclass

import numpy as np

from torchlight.errors import TorchlightError
from torchlight.intent.report import painted_text

PAINT_MAGIC = b"TLPAINT1"
MESH_MAGIC = b"TLMESH01"
MAX_NAMES = 4096  # rule names a paint message may carry


@dataclass
class Paint:
    """A paint message read: ``[F]`` float64 ``level``, ``lower``, ``upper`` (lux, NaN where not given),
    ``region [F]`` int64 (the rule of a loaded paint spec that painted the face, -1 for none) and the
    rules' ``names``."""

    level: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    region: np.ndarray
    names: list


def mesh_message(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """``MESH_MAGIC``, uint32 V, uint32 F, float32 vertices ``[V, 3]`` (m), uint32 faces ``[F, 3]``."""
    v = np.ascontiguousarray(vertices, dtype="<f4")
    f = np.ascontiguousarray(faces, dtype="<u4")
    return MESH_MAGIC + struct.pack("<II", len(v), len(f)) + v.tobytes() + f.tobytes()


def paint_message(level: np.ndarray, lower: np.ndarray | None = None, upper: np.ndarray | None = None,
                  region: np.ndarray | None = None, names: list | None = None) -> bytes:
    """The paint of ``F`` faces as the page sends it: ``PAINT_MAGIC``, uint32 F, then float32 ``level``,
    ``lower`` (minimum) and ``upper`` (maximum), ``[F]`` each, lux, NaN where not given (a face with none
    of them is unpainted); then, where faces keep the names of a loaded spec's rules, int32 ``region [F]``
    (-1: none) and the ``names`` as UTF-8 JSON (a list of strings)."""
    level = np.asarray(level, dtype="<f4")
    nan = np.full(len(level), np.nan, dtype="<f4")
    parts = [level, nan if lower is None else np.asarray(lower, dtype="<f4"), nan if upper is None else np.asarray(upper, dtype="<f4")]
    if region is not None:
        parts += [np.asarray(region, dtype="<i4")]
    body = PAINT_MAGIC + struct.pack("<I", len(level)) + b"".join(p.tobytes() for p in parts)
    return body + (json.dumps(list(names or [])).encode() if region is not None else b"")


def parse_paint(body: bytes, faces: int) -> Paint:
    """The :class:`Paint` of a :func:`paint_message` for a mesh of ``faces`` faces; a
    :class:`TorchlightError` naming what is wrong otherwise."""
    head = len(PAINT_MAGIC) + 4
    if len(body) < head or body[:len(PAINT_MAGIC)] != PAINT_MAGIC:
        raise TorchlightError(f"paint message: expected it to start with {PAINT_MAGIC.decode()} and a face count")
    (count,) = struct.unpack("<I", body[len(PAINT_MAGIC):head])
    if count != faces:
        raise TorchlightError(f"paint message: it paints {count} faces, the scene has {faces}")
    if len(body) != head + 12 * count and len(body) < head + 16 * count + 2:
        raise TorchlightError(f"paint message: expected {head + 12 * count} bytes for {count} faces (or more, with "
                              f"rule names), got {len(body)}")
    arrays = np.frombuffer(body, dtype="<f4", count=3 * count, offset=head).astype(np.float64).reshape(3, count)
    region, names = np.full(count, -1, dtype=np.int64), []
    if len(body) > head + 12 * count:
        region = np.frombuffer(body, dtype="<i4", count=count, offset=head + 12 * count).astype(np.int64)
        names = _names(body[head + 16 * count:])
        if region.min() < -1 or region.max() >= len(names):
            raise TorchlightError(f"paint message: a face's rule is outside -1..{len(names) - 1} (the names it carries)")
    return Paint(arrays[0], arrays[1], arrays[2], region, names)


def _names(text: bytes) -> list:
    try:
        names = json.loads(text.decode())
    except (UnicodeDecodeError, json.JSONDecodeError):
        names = None
    if not isinstance(names, list) or len(names) > MAX_NAMES or not all(isinstance(n, str) for n in names):
        raise TorchlightError(f"paint message: the rule names after the faces' rules: expected a JSON list of at most "
                              f"{MAX_NAMES} strings")
    return names


def paint_to_spec(paint: Paint, face_index: np.ndarray, source: str) -> dict:
    """A paint spec (:mod:`torchlight.intent.paint`) that paints what the page painted: one rule per
    distinct (rule, level, minimum, maximum), selecting its faces by their index in the mesh file
    (``face_index [F]``), so ``torchlight locate MESH --target spec.json`` gets the same intent; a rule
    is named as the loaded spec named it, else by what it paints (as the report names it)."""
    key = np.stack([paint.level, paint.lower, paint.upper], 1)
    painted = ~np.isnan(key).all(1)
    if not painted.any():
        raise TorchlightError("paint message: no face is painted; nothing to save")
    rules = []
    rows = np.concatenate([np.nan_to_num(key[painted], nan=-1.0), paint.region[painted, None].astype(np.float64)], 1)
    unique, inverse = np.unique(rows, axis=0, return_inverse=True)
    faces = np.nonzero(painted)[0]
    for k, row in enumerate(unique):
        l, lo, hi = (None if x < 0 else float(x) for x in row[:3])
        region = int(row[3])
        values = (float("nan") if x < 0 else float(x) for x in row[:3])
        name = paint.names[region] if region >= 0 else painted_text(*values, "lx")  # as the report names it
        rule = {"name": name, "select": {"faces": [int(i) for i in face_index[faces[inverse.reshape(-1) == k]]]}}
        if l is not None:
            rule["level"] = l
        if lo is not None:
            rule["min"] = lo
        if hi is not None:
            rule["max"] = hi
        rules.append(rule)
    return {"units": "lux", "description": f"painted in torchlight studio on {source}", "rules": rules}

"""The binary messages between the studio's page and its server (little-endian throughout), and the
paint spec the page saves: what the page paints is exactly what ``locate`` gets."""
from __future__ import annotations

import struct

import numpy as np

from torchlight.errors import TorchlightError
from torchlight.intent.report import painted_text

PAINT_MAGIC = b"TLPAINT1"
MESH_MAGIC = b"TLMESH01"


def mesh_message(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """``MESH_MAGIC``, uint32 V, uint32 F, float32 vertices ``[V, 3]`` (m), uint32 faces ``[F, 3]``."""
    v = np.ascontiguousarray(vertices, dtype="<f4")
    f = np.ascontiguousarray(faces, dtype="<u4")
    return MESH_MAGIC + struct.pack("<II", len(v), len(f)) + v.tobytes() + f.tobytes()


def paint_message(level: np.ndarray, lower: np.ndarray | None = None, upper: np.ndarray | None = None) -> bytes:
    """The paint of ``F`` faces as the page sends it: ``PAINT_MAGIC``, uint32 F, then float32 ``level``,
    ``lower`` (minimum) and ``upper`` (maximum), ``[F]`` each, lux, NaN where not given (a face with none
    of them is unpainted)."""
    level = np.asarray(level, dtype="<f4")
    nan = np.full(len(level), np.nan, dtype="<f4")
    parts = [level, nan if lower is None else np.asarray(lower, dtype="<f4"), nan if upper is None else np.asarray(upper, dtype="<f4")]
    return PAINT_MAGIC + struct.pack("<I", len(level)) + b"".join(p.tobytes() for p in parts)


def parse_paint(body: bytes, faces: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(level, lower, upper)`` ``[F]`` float64 from a :func:`paint_message` for a mesh of ``faces``
    faces; a :class:`TorchlightError` naming what is wrong otherwise."""
    head = len(PAINT_MAGIC) + 4
    if len(body) < head or body[:len(PAINT_MAGIC)] != PAINT_MAGIC:
        raise TorchlightError(f"paint message: expected it to start with {PAINT_MAGIC.decode()} and a face count")
    (count,) = struct.unpack("<I", body[len(PAINT_MAGIC):head])
    if count != faces:
        raise TorchlightError(f"paint message: it paints {count} faces, the scene has {faces}")
    if len(body) != head + 12 * count:
        raise TorchlightError(f"paint message: expected {head + 12 * count} bytes for {count} faces, got {len(body)}")
    arrays = np.frombuffer(body, dtype="<f4", offset=head).astype(np.float64).reshape(3, count)
    return arrays[0], arrays[1], arrays[2]


def paint_to_spec(level, lower, upper, face_index: np.ndarray, source: str) -> dict:
    """A paint spec (:mod:`torchlight.intent.paint`) that paints what the page painted: one rule per
    distinct (level, minimum, maximum), selecting its faces by their index in the mesh file
    (``face_index [F]``), so ``torchlight locate MESH --target spec.json`` gets the same intent."""
    key = np.stack([level, lower, upper], 1)
    painted = ~np.isnan(key).all(1)
    if not painted.any():
        raise TorchlightError("paint message: no face is painted; nothing to save")
    rules = []
    rows = np.nan_to_num(key[painted], nan=-1.0)
    unique, inverse = np.unique(rows, axis=0, return_inverse=True)
    faces = np.nonzero(painted)[0]
    for k, row in enumerate(unique):
        l, lo, hi = (None if x < 0 else float(x) for x in row)
        name = painted_text(*(float("nan") if x < 0 else float(x) for x in row), "lx")  # as the report names it
        rule = {"name": name, "select": {"faces": [int(i) for i in face_index[faces[inverse.reshape(-1) == k]]]}}
        if l is not None:
            rule["level"] = l
        if lo is not None:
            rule["min"] = lo
        if hi is not None:
            rule["max"] = hi
        rules.append(rule)
    return {"units": "lux", "description": f"painted in torchlight studio on {source}", "rules": rules}

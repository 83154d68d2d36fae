"""The common PLY read without trimesh: triangles, scalar vertex and face properties, 8-bit vertex colours.

Importing trimesh (and the scipy it loads) takes about half a second, a tenth of a whole ``locate`` at the
paper's scale; most PLYs a designer exports are this simple kind. Anything else (polygons, texture
coordinates, face colours, other elements, unusual types) returns None and is read by trimesh as before;
both readers give the same :class:`torchlight.scene.mesh.MeshData` fields (``tests/test_mesh.py``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
          "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
          "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
_COLOURS = ("red", "green", "blue", "alpha")
_TEXTURE = {"texture_u", "texture_v", "u", "v", "s", "t", "texcoord"}
_INDEX_NAMES = ("vertex_indices", "vertex_index")


@dataclass
class PlyTriangles:
    """What :func:`read_simple_ply` found: ``vertices [V, 3]`` float64, ``faces [F, 3]`` int64, the scalar
    ``vertex_properties`` and ``face_properties`` (name -> float64 array; x, y, z left out) and the vertex
    colours ``colours [V, 3|4]`` uint8 (or None)."""

    vertices: np.ndarray
    faces: np.ndarray
    vertex_properties: dict
    face_properties: dict
    colours: np.ndarray | None


def read_simple_ply(path: str) -> PlyTriangles | None:
    """The PLY at ``path`` if it is the simple kind (see the module), else None (also for a malformed
    one: trimesh then reads it, and names what is wrong)."""
    with open(path, "rb") as f:
        data = f.read()
    try:
        return _read(data)
    except (ValueError, IndexError, TypeError, OverflowError):
        return None


def _read(data: bytes) -> PlyTriangles | None:
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        return None
    body_start = data.find(b"\n", end) + 1
    if body_start <= 0:
        return None
    header = _header(data[:end].decode("ascii", errors="replace").splitlines())
    if header is None:
        return None
    fmt, (vertex, face) = header
    if [vertex[0], face[0]] != ["vertex", "face"]:
        return None
    vprops, fprops = vertex[2], face[2]
    vnames = [name for name, _ in vprops]
    if not {"x", "y", "z"} <= set(vnames) or _TEXTURE & set(vnames) or any(t == "list" for _, t in vprops):
        return None
    lists = [(name, t) for name, t in fprops if isinstance(t, tuple)]
    fscalar = [(name, t) for name, t in fprops if not isinstance(t, tuple)]
    if len(lists) != 1 or lists[0][0] not in _INDEX_NAMES or set(_COLOURS) & {n for n, _ in fscalar} \
            or _TEXTURE & {n for n, _ in fprops}:
        return None
    if len(set(vnames)) != len(vnames) or len({n for n, _ in fprops}) != len(fprops):
        return None
    colour_names = [n for n in _COLOURS if n in vnames]
    types = dict(vprops)
    if colour_names and (not {"red", "green", "blue"} <= set(colour_names)
                         or any(types[n] != "u1" for n in colour_names)):
        return None
    V, F = vertex[1], face[1]
    if V < 0 or F < 0:
        return None
    count_type, index_type = lists[0][1]
    if fmt == "ascii":
        parsed = _ascii(data[body_start:], V, F, len(vprops), len(fscalar), lists, fprops)
        if parsed is None:
            return None
        vcols, counts, index, fcols = parsed
        colour_values = {n: vcols[:, k] for k, (n, _) in enumerate(vprops) if n in colour_names}
        if any(((c < 0) | (c > 255) | (c != np.round(c))).any() for c in colour_values.values()):
            return None
        # Each value as its declared type holds it (a float property is float32, as trimesh reads it).
        vertex_data = {name: vcols[:, k].astype(t) for k, (name, t) in enumerate(vprops)}
        face_data = {name: fcols[:, k].astype(t) for k, (name, t) in enumerate(fscalar)}
        colour_values = {n: vertex_data[n] for n in colour_names}
    else:
        order = "<" if fmt == "binary_little_endian" else ">"
        vdtype = np.dtype([(name, order + t) for name, t in vprops])
        fields = []
        for name, t in fprops:
            if isinstance(t, tuple):
                fields += [("__count", order + t[0]), ("__index", order + t[1], (3,))]
            else:
                fields.append((name, order + t))
        fdtype = np.dtype(fields)
        need = body_start + V * vdtype.itemsize + F * fdtype.itemsize
        if len(data) < need:
            return None
        vert = np.frombuffer(data, dtype=vdtype, count=V, offset=body_start)
        faces_raw = np.frombuffer(data, dtype=fdtype, count=F, offset=body_start + V * vdtype.itemsize)
        counts, index = faces_raw["__count"], faces_raw["__index"]
        vertex_data = {name: vert[name] for name in vnames}
        face_data = {name: faces_raw[name] for name, _ in fscalar}
        colour_values = {n: vertex_data[n] for n in colour_names}
    if not (np.asarray(counts) == 3).all():  # polygons: trimesh splits them
        return None
    vertices = np.column_stack([np.asarray(vertex_data[c], dtype=np.float64) for c in "xyz"])
    faces = np.asarray(index, dtype=np.int64).reshape(-1, 3)
    vprops_out = {name: np.asarray(values, dtype=np.float64) for name, values in vertex_data.items()
                  if name not in ("x", "y", "z")}
    fprops_out = {name: np.asarray(values, dtype=np.float64) for name, values in face_data.items()}
    colours = None
    if colour_names:
        colours = np.column_stack([np.asarray(colour_values[n]) for n in colour_names]).astype(np.uint8)
    return PlyTriangles(vertices, faces, vprops_out, fprops_out, colours)


def _header(lines: list[str]):
    """``(format, [(element, count, [(property, type)])])``; a list property's type is ``(count type,
    index type)``. None for anything unexpected."""
    if not lines or lines[0].strip() != "ply":
        return None
    fmt, elements = None, []
    for line in lines[1:]:
        tokens = line.split()
        if not tokens or tokens[0] in ("comment", "obj_info"):
            continue
        if tokens[0] == "format" and len(tokens) == 3:
            fmt = tokens[1]
        elif tokens[0] == "element" and len(tokens) == 3:
            try:
                elements.append((tokens[1], int(tokens[2]), []))
            except ValueError:
                return None
        elif tokens[0] == "property" and elements:
            if len(tokens) == 5 and tokens[1] == "list" and tokens[2] in _TYPES and tokens[3] in _TYPES:
                elements[-1][2].append((tokens[4], (_TYPES[tokens[2]], _TYPES[tokens[3]])))
            elif len(tokens) == 3 and tokens[1] in _TYPES:
                elements[-1][2].append((tokens[2], _TYPES[tokens[1]]))
            else:
                return None
        else:
            return None
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian") or len(elements) != 2:
        return None
    return fmt, elements


def _ascii(body: bytes, V: int, F: int, nv: int, nf: int, lists, fprops):
    """Vertex columns ``[V, nv]``, face vertex counts, indices ``[F, 3]`` and scalar face columns
    ``[F, nf]`` of an ASCII body whose faces are all triangles; None otherwise."""
    try:
        tokens = np.array(body.split(), dtype=np.float64)
    except ValueError:
        return None
    per_face = 4 + nf
    if len(tokens) != V * nv + F * per_face:
        return None
    vcols = tokens[:V * nv].reshape(V, nv)
    rows = tokens[V * nv:].reshape(F, per_face)
    where = next(k for k, (_, t) in enumerate(fprops) if isinstance(t, tuple))  # the list's place in a row
    counts = rows[:, where]
    index = rows[:, where + 1:where + 4]
    fcols = np.delete(rows, np.s_[where:where + 4], axis=1)
    if (index != np.round(index)).any():
        return None
    return vcols, counts, index.astype(np.int64), fcols

"""Reading meshes (OBJ, PLY, STL, OFF, glTF/GLB) with their vertex order kept, and writing PLY results."""
from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field

import numpy as np
import trimesh

from torchlight.errors import TorchlightError

SUPPORTED_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb")


@dataclass
class MeshData:
    """A triangle mesh as read, with degenerate faces removed.

    Attributes:
        vertices: ``[V, 3]`` float64, metres, in the input's vertex order.
        faces: ``[F, 3]`` int64 indices into ``vertices`` (degenerate faces dropped).
        face_index: ``[F]`` int64 index of each kept face in the input's face list.
        input_faces: ``[F_in, 3]`` int64 every face as read, degenerate ones included (for writing results).
        vertex_properties: per-vertex arrays read from the file (PLY properties, ``rgb`` colours in [0, 1]).
        face_properties: per-face float arrays of a PLY, indexed like ``input_faces``.
        source: the file it came from, or ``"<trimesh>"``.
    """

    vertices: np.ndarray
    faces: np.ndarray
    face_index: np.ndarray
    input_faces: np.ndarray
    vertex_properties: dict[str, np.ndarray] = field(default_factory=dict)
    face_properties: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = "<trimesh>"

    @property
    def face_normals(self) -> np.ndarray:
        """``[F, 3]`` unit normals from the winding (counter-clockwise seen from the front)."""
        return _face_normals_and_areas(self.vertices, self.faces)[0]

    @property
    def face_areas(self) -> np.ndarray:
        """``[F]`` face areas in m²."""
        return _face_normals_and_areas(self.vertices, self.faces)[1]


def _face_normals_and_areas(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    corners = vertices[faces]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    twice_area = np.linalg.norm(cross, axis=1)
    normals = cross / np.maximum(twice_area, 1e-300)[:, None]
    return normals, 0.5 * twice_area


def _ply_vertex_properties(mesh: trimesh.Trimesh, count: int) -> dict[str, np.ndarray]:
    raw = (mesh.metadata or {}).get("_ply_raw", {}).get("vertex", {}).get("data")
    props: dict[str, np.ndarray] = {}
    if isinstance(raw, np.ndarray) and raw.dtype.names:  # binary PLY: a structured array
        raw = {name: raw[name] for name in raw.dtype.names}
    if isinstance(raw, dict):  # ASCII PLY: a dict of columns
        for name, values in raw.items():
            values = np.asarray(values)
            if name not in ("x", "y", "z") and values.ndim == 1 and len(values) == count and values.dtype.kind in "fiu":
                props[name] = values.astype(np.float64)
    for name, values in getattr(mesh, "vertex_attributes", {}).items():
        values = np.asarray(values)
        if values.ndim == 1 and len(values) == count and values.dtype.kind in "fiu":
            props.setdefault(name, values.astype(np.float64))
    return props


def _ply_face_properties(mesh: trimesh.Trimesh, count: int) -> dict[str, np.ndarray]:
    raw = (mesh.metadata or {}).get("_ply_raw", {}).get("face", {}).get("data")
    names = raw.dtype.names if isinstance(raw, np.ndarray) and raw.dtype.names else (list(raw) if isinstance(raw, dict) else [])
    props = {}
    for name in names:
        values = np.asarray(raw[name])
        if values.ndim == 1 and len(values) == count and values.dtype.kind in "fiu":
            props[name] = values.astype(np.float64)
    return props


def load_mesh(source, *, min_area: float = 1e-10) -> MeshData:
    """Reads a mesh file or takes a ``trimesh.Trimesh``, validates it and drops degenerate faces.

    Args:
        source: a path (``.obj .ply .stl .off .gltf .glb``) or a ``trimesh.Trimesh``.
        min_area: faces smaller than this (m²) are degenerate; they are dropped with a warning.

    Raises:
        TorchlightError: missing or unreadable file, no triangles, non-finite coordinates, bad indices.
    """
    if isinstance(source, trimesh.Trimesh):
        mesh, name = source, "<trimesh>"
    else:
        name = os.fspath(source)
        if not os.path.isfile(name):
            raise TorchlightError(f"{name}: mesh file not found")
        suffix = os.path.splitext(name)[1].lower()
        if suffix not in SUPPORTED_SUFFIXES:
            raise TorchlightError(f"{name}: unsupported mesh format {suffix!r}; expected one of "
                                  + ", ".join(SUPPORTED_SUFFIXES))
        try:
            mesh = trimesh.load(name, process=False, maintain_order=True, force="mesh")
        except Exception as error:  # trimesh raises many kinds; all mean "not a readable mesh"
            raise TorchlightError(f"{name}: could not be read as a {suffix[1:].upper()} mesh ({error})") from None
        if not isinstance(mesh, trimesh.Trimesh):
            raise TorchlightError(f"{name}: contains no triangle mesh")

    vertices = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0 or len(vertices) == 0:
        raise TorchlightError(f"{name}: the mesh is empty (no triangles)")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        raise TorchlightError(f"{name}: vertex {int(np.argmax(bad))} has a non-finite coordinate "
                              f"({bad.sum()} such vertices); expected finite x, y, z in metres")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise TorchlightError(f"{name}: a face refers to a vertex outside 0..{len(vertices) - 1}")

    _, areas = _face_normals_and_areas(vertices, faces)
    keep = areas > min_area
    if not keep.any():
        raise TorchlightError(f"{name}: every face is degenerate (area <= {min_area} m²)")
    if not keep.all():
        warnings.warn(f"{name}: dropped {int((~keep).sum())} degenerate face(s) (area <= {min_area} m²)", stacklevel=2)

    props = _ply_vertex_properties(mesh, len(vertices))
    colors = getattr(getattr(mesh, "visual", None), "vertex_colors", None)
    if getattr(mesh.visual, "kind", None) == "vertex" and colors is not None and len(colors) == len(vertices):
        props["rgb"] = np.asarray(colors, dtype=np.float64)[:, :3] / 255.0
    return MeshData(vertices=vertices, faces=faces[keep], face_index=np.nonzero(keep)[0].astype(np.int64),
                    input_faces=faces, vertex_properties=props, face_properties=_ply_face_properties(mesh, len(faces)),
                    source=name)


def write_ply(path: str, vertices: np.ndarray, faces: np.ndarray, properties: dict[str, np.ndarray],
              face_properties: dict[str, np.ndarray] | None = None) -> None:
    """Writes a binary little-endian PLY with float32 per-vertex ``properties`` after x, y, z.

    Args:
        vertices: ``[V, 3]`` positions; faces: ``[F, 3]`` indices; properties: name -> ``[V]`` values;
        face_properties: name -> ``[F]`` float values, after each face's vertex list.
    """
    face_properties = face_properties or {}
    names = ["x", "y", "z", *properties]
    columns = [vertices[:, 0], vertices[:, 1], vertices[:, 2], *properties.values()]
    vertex_data = np.empty(len(vertices), dtype=[(n, "<f4") for n in names])
    for n, c in zip(names, columns):
        vertex_data[n] = c
    face_data = np.empty(len(faces), dtype=[("n", "u1"), ("v", "<i4", (3,))] + [(n, "<f4") for n in face_properties])
    face_data["n"] = 3
    face_data["v"] = faces
    for n, c in face_properties.items():
        face_data[n] = c
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(vertices)}"]
    header += [f"property float {n}" for n in names]
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    header += [f"property float {n}" for n in face_properties] + ["end_header"]
    with open(path, "wb") as f:
        f.write(("\n".join(header) + "\n").encode("ascii"))
        f.write(vertex_data.tobytes())
        f.write(face_data.tobytes())

"""Reading meshes (OBJ, PLY, STL, OFF, glTF/GLB) with their vertex order kept and their named parts
(OBJ objects and groups, glTF nodes and meshes), and writing PLY results."""
from __future__ import annotations

import os
import re
import sys
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from torchlight.errors import TorchlightError
from torchlight.scene.ply import read_simple_ply
from torchlight.scene.polygons import triangulate
from torchlight.units import metres_per

if TYPE_CHECKING:
    import trimesh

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
        parts: named parts, name -> ``[F]`` bool over the kept faces: OBJ objects (``o``) and groups
            (``g``), glTF nodes and meshes and the parts torchlight's glTF export names (a face may be in
            several).
        source: the file it came from, or ``"<trimesh>"``.
        unit: the unit the file's coordinates were in (``vertices`` are in metres whatever it was).
    """

    vertices: np.ndarray
    faces: np.ndarray
    face_index: np.ndarray
    input_faces: np.ndarray
    vertex_properties: dict[str, np.ndarray] = field(default_factory=dict)
    face_properties: dict[str, np.ndarray] = field(default_factory=dict)
    parts: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = "<trimesh>"
    unit: str = "m"

    @property
    def face_normals(self) -> np.ndarray:
        """``[F, 3]`` unit normals from the winding (counter-clockwise seen from the front)."""
        return face_normals_and_areas(self.vertices, self.faces)[0]

    @property
    def face_areas(self) -> np.ndarray:
        """``[F]`` face areas in m²."""
        return face_normals_and_areas(self.vertices, self.faces)[1]

    def input_parts(self) -> dict[str, np.ndarray]:
        """The named parts over the faces as read (``input_faces``; a dropped face is in none): name -> ``[F_in]`` bool."""
        out = {}
        for name, kept in self.parts.items():
            out[name] = np.zeros(len(self.input_faces), dtype=bool)
            out[name][self.face_index] = kept
        return out


def face_normals_and_areas(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    corners = vertices[faces]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    twice_area = np.linalg.norm(cross, axis=1)
    normals = cross / np.maximum(twice_area, 1e-300)[:, None]
    return normals, 0.5 * twice_area


def _column(values) -> np.ndarray:
    """A PLY property as a 1-D array (trimesh reads an ASCII PLY's scalar properties as ``[N, 1]``)."""
    values = np.asarray(values)
    return values[:, 0] if values.ndim == 2 and values.shape[1] == 1 else values


def _ply_vertex_properties(mesh: trimesh.Trimesh, count: int) -> dict[str, np.ndarray]:
    raw = (mesh.metadata or {}).get("_ply_raw", {}).get("vertex", {}).get("data")
    props: dict[str, np.ndarray] = {}
    if isinstance(raw, np.ndarray) and raw.dtype.names:  # binary PLY: a structured array
        raw = {name: raw[name] for name in raw.dtype.names}
    if isinstance(raw, dict):  # ASCII PLY: a dict of columns
        for name, values in raw.items():
            values = _column(values)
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
        values = _column(raw[name])
        if values.ndim == 1 and len(values) == count and values.dtype.kind in "fiu":
            props[name] = values.astype(np.float64)
    return props


def load_mesh(source, *, unit: str = "m", min_area: float = 1e-10) -> MeshData:
    """Reads a mesh file or takes a ``trimesh.Trimesh``, validates it and drops degenerate faces.

    Args:
        source: a path (``.obj .ply .stl .off .gltf .glb``), a ``trimesh.Trimesh``, or a
            :class:`MeshData` already read (returned as it is).
        unit: the unit of the coordinates (``mm cm m in ft``); they are scaled to metres.
        min_area: faces smaller than this (m², after scaling) are degenerate; they are dropped with a warning.

    Raises:
        TorchlightError: missing or unreadable file, no triangles, non-finite coordinates, bad indices.
    """
    scale = metres_per(unit)
    if isinstance(source, MeshData):
        return source
    input_parts: dict[str, np.ndarray] = {}
    file_face_properties: dict[str, np.ndarray] = {}  # read from an OBJ's materials or a glTF's
    if _is_trimesh(source):
        mesh, name = source, "<trimesh>"
        # Named parts of a mesh built in code (torchlight.scene.builder.MeshBuilder): name -> [F] bool.
        input_parts = {k: np.asarray(v, dtype=bool) for k, v in (mesh.metadata or {}).get("parts", {}).items()
                       if len(v) == len(mesh.faces)}
    else:
        name = os.fspath(source)
        if not os.path.isfile(name):
            raise TorchlightError(f"{name}: mesh file not found")
        suffix = os.path.splitext(name)[1].lower()
        if suffix not in SUPPORTED_SUFFIXES:
            raise TorchlightError(f"{name}: unsupported mesh format {suffix!r}; expected one of "
                                  + ", ".join(SUPPORTED_SUFFIXES))
        if suffix == ".ply":  # the common kind without importing trimesh (half a second)
            simple = read_simple_ply(name)
            if simple is not None:
                return _mesh_data(name, simple.vertices * scale, simple.faces, simple.vertex_properties,
                                  simple.face_properties, simple.colours, {}, min_area, unit)
        if suffix == ".obj":  # read here, without trimesh either
            vertices, faces, colours, parts, properties = read_obj(name)
            return _mesh_data(name, vertices * scale, faces, {}, properties, colours, parts, min_area, unit)
        import trimesh

        try:
            if suffix in (".gltf", ".glb"):
                mesh, input_parts, file_face_properties = _read_gltf(name)
            else:
                mesh = trimesh.load(name, process=False, maintain_order=True, force="mesh")
        except TorchlightError:
            raise
        except Exception as error:  # trimesh raises many kinds; all mean "not a readable mesh"
            raise TorchlightError(f"{name}: could not be read as a {suffix[1:].upper()} mesh ({error})") from None
        if not isinstance(mesh, trimesh.Trimesh):
            raise TorchlightError(f"{name}: contains no triangle mesh")

    vertices = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3) * scale
    faces = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    colours = getattr(getattr(mesh, "visual", None), "vertex_colors", None)
    if getattr(mesh.visual, "kind", None) != "vertex" or colours is None or len(colours) != len(vertices):
        colours = None
    face_properties = _ply_face_properties(mesh, len(faces)) | file_face_properties
    return _mesh_data(name, vertices, faces, _ply_vertex_properties(mesh, len(vertices)), face_properties, colours,
                      input_parts, min_area, unit)


def _is_trimesh(source) -> bool:
    trimesh = sys.modules.get("trimesh")  # not imported: nothing can be one
    return trimesh is not None and isinstance(source, trimesh.Trimesh)


def mesh_data(name: str, vertices: np.ndarray, faces: np.ndarray, *, parts: dict[str, np.ndarray] | None = None,
              unit: str = "m", min_area: float = 1e-10) -> MeshData:
    """:class:`MeshData` of arrays made in code (``vertices [V, 3]`` in metres, ``faces [F, 3]``, ``parts``
    name -> ``[F]`` bool), checked and its degenerate faces dropped as a file's are; ``name`` names it."""
    return _mesh_data(name, np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64), {}, {}, None,
                      dict(parts or {}), min_area, unit)


def _mesh_data(name, vertices, faces, props, face_props, colours, input_parts, min_area, unit) -> MeshData:
    """Validates a mesh as read (``vertices [V, 3]`` m, ``faces [F, 3]``, vertex colours ``[V, 3|4]``
    0..255 or None) and drops its degenerate faces."""
    if len(faces) == 0 or len(vertices) == 0:
        raise TorchlightError(f"{name}: the mesh is empty (no triangles)")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        raise TorchlightError(f"{name}: vertex {int(np.argmax(bad))} has a non-finite coordinate "
                              f"({bad.sum()} such vertices); expected finite x, y, z")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise TorchlightError(f"{name}: a face refers to a vertex outside 0..{len(vertices) - 1}")

    _, areas = face_normals_and_areas(vertices, faces)
    keep = areas > min_area
    if not keep.any():
        raise TorchlightError(f"{name}: every face is degenerate (area <= {min_area} m²)")
    if not keep.all():
        warnings.warn(f"{name}: dropped {int((~keep).sum())} degenerate face(s) (area <= {min_area} m²)", stacklevel=3)

    if colours is not None:
        colours = np.asarray(colours, dtype=np.float64)
        props["rgb"] = colours[:, :3] / 255.0
        # alpha 0 marks an unpainted vertex (VertexTarget.from_colors); none given is opaque
        props["alpha"] = colours[:, 3] / 255.0 if colours.shape[1] == 4 else np.ones(len(colours))
    return MeshData(vertices=vertices, faces=faces[keep], face_index=np.nonzero(keep)[0].astype(np.int64),
                    input_faces=faces, vertex_properties=props, face_properties=face_props,
                    parts={k: v[keep] for k, v in input_parts.items()}, source=name, unit=unit)


def read_obj(path: str) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """A Wavefront OBJ in file order (vertices as listed, polygons split into triangles in order: a
    convex one into a fan, any other by ear clipping, :mod:`torchlight.scene.polygons`), its parts
    (every object ``o`` and group ``g`` name -> ``[F]`` bool over the triangles) and its face properties:
    ``reflectance`` ``[F]`` from the ``Kd`` of each face's ``usemtl`` material in its ``mtllib`` files
    (the colour's luminance, 0.2126 R + 0.7152 G + 0.0722 B; NaN where a face has none). Vertex colours
    (``v x y z r g b``, in [0, 1]) are kept: ``(vertices [V, 3], faces [F, 3], colours [V, 4] 0..255 or None,
    parts, properties)``."""
    vertices, colours, polygons, names = [], [], [], ("", "")
    libraries, material = [], None
    with open(path, encoding="utf-8", errors="replace") as f:
        text = f.read().replace("\\\n", " ")
    for number, line in enumerate(text.splitlines(), start=1):
        tokens = line.split("#", 1)[0].split()
        if not tokens:
            continue
        key, args = tokens[0], tokens[1:]
        try:
            if key == "v":
                vertices.append([float(x) for x in args[:3]])
                if len(args) >= 6:
                    colours.append([float(x) for x in args[3:6]])
            elif key == "f":
                index = [int(a.split("/")[0]) for a in args]
                polygons.append(([i - 1 if i > 0 else len(vertices) + i for i in index], names, material))
            elif key == "mtllib":
                libraries.append(" ".join(args))
            elif key == "usemtl":
                material = " ".join(args)
            elif key == "o":
                names = (" ".join(args), "")
            elif key == "g":
                names = (names[0], " ".join(args))
        except (ValueError, IndexError):
            raise TorchlightError(f"{path}: line {number} is not a valid OBJ {key!r} line: {line.strip()[:60]!r}") from None
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces, face_names, face_material = [], [], []
    for index, names, material in polygons:
        if min(index, default=0) < 0 or max(index, default=0) >= len(vertices):
            raise TorchlightError(f"{path}: a face refers to a vertex outside 1..{len(vertices)}")
        for a, b, c in triangulate(vertices[index]) if len(index) >= 3 else []:
            faces.append([index[a], index[b], index[c]])
            face_names.append(names)
            face_material.append(material)
    if len(vertices) == 0 or len(faces) == 0:
        raise TorchlightError(f"{path}: the mesh is empty (no triangles)")
    faces = np.asarray(faces, dtype=np.int64)
    rgba = None
    if colours and len(colours) == len(vertices):
        rgba = np.concatenate([np.clip(np.asarray(colours), 0, 1) * 255, np.full((len(vertices), 1), 255)], 1)
        rgba = rgba.round().astype(np.uint8)
    parts: dict[str, np.ndarray] = {}
    for k, (obj, group) in enumerate(face_names):
        for part in (obj, group):
            for name in part.split():  # "g a b" puts the faces in groups a and b
                parts.setdefault(name, np.zeros(len(faces), dtype=bool))[k] = True
    properties = {}
    if any(m is not None for m in face_material):
        diffuse = _mtl_diffuse(path, libraries)
        properties["reflectance"] = np.array([luminance(diffuse[m]) if m in diffuse else np.nan for m in face_material])
    return vertices, faces, rgba, parts, properties


def luminance(rgb) -> float:
    """A linear RGB reflectance's luminance (Rec. 709 weights): what a grey surface of it reflects."""
    r, g, b = (float(x) for x in rgb[:3])
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def _mtl_diffuse(obj_path: str, libraries: list[str]) -> dict[str, tuple]:
    """Every material's ``Kd`` in the OBJ's ``mtllib`` files (beside it), name -> (r, g, b); a file that
    is missing or unreadable is said in one warning."""
    out: dict[str, tuple] = {}
    for library in libraries:
        path = os.path.join(os.path.dirname(obj_path), library)
        try:
            with open(path, encoding="utf-8", errors="replace") as f:
                lines = f.read().splitlines()
        except OSError:
            warnings.warn(f"{obj_path}: its material library {library!r} is not there: the faces that use it get "
                          "default reflectances", stacklevel=3)
            continue
        name = None
        for number, line in enumerate(lines, start=1):
            tokens = line.split("#", 1)[0].split()
            if not tokens:
                continue
            if tokens[0] == "newmtl":
                name = " ".join(tokens[1:])
            elif tokens[0] == "Kd" and name is not None:
                try:
                    rgb = tuple(float(x) for x in tokens[1:4])
                except ValueError:
                    raise TorchlightError(f"{path}: line {number}: Kd = {' '.join(tokens[1:])!r}; expected three numbers "
                                          "in [0, 1]") from None
                if len(rgb) != 3 or not all(0 <= x <= 1 for x in rgb):
                    raise TorchlightError(f"{path}: line {number}: Kd = {' '.join(tokens[1:])!r}; expected three numbers "
                                          "in [0, 1]")
                out[name] = rgb
    return out


def _read_gltf(path: str) -> tuple[trimesh.Trimesh, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """A glTF/GLB scene's meshes placed by their nodes and joined, its parts (each node name and each
    mesh name, with trimesh's de-duplicating ``_N`` suffix also without it -> ``[F]`` bool) and its face
    properties: ``reflectance`` ``[F]``, each mesh's material's ``baseColorFactor`` times the mean of its
    base colour texture (linear), as a luminance (NaN where a mesh has no material)."""
    import trimesh

    scene = trimesh.load(path, force="scene")
    pieces = [m for m in scene.dump() if isinstance(m, trimesh.Trimesh)]
    if not pieces:
        raise TorchlightError(f"{path}: contains no triangle mesh")
    total = sum(len(m.faces) for m in pieces)
    parts: dict[str, np.ndarray] = {}
    start = 0
    for m in pieces:
        names = {str(m.metadata.get("node", "")), str(m.metadata.get("name", ""))}
        names |= {re.sub(r"_\d+$", "", n) for n in names}
        for name in names - {""}:
            parts.setdefault(name, np.zeros(total, dtype=bool))[start:start + len(m.faces)] = True
        for name, faces in _extras_parts(m.metadata.get("parts"), len(m.faces)).items():  # torchlight's own export
            parts.setdefault(name, np.zeros(total, dtype=bool))[start + faces] = True
        start += len(m.faces)
    reflectance = np.concatenate([np.full(len(m.faces), _gltf_reflectance(m)) for m in pieces])
    properties = {"reflectance": reflectance} if np.isfinite(reflectance).any() else {}
    return trimesh.util.concatenate(pieces), parts, properties


def _gltf_reflectance(piece) -> float:
    """A glTF mesh's base colour as a reflectance: its factor (linear) times its texture's mean (sRGB
    decoded), the luminance of that; NaN without a material."""
    material = getattr(getattr(piece, "visual", None), "material", None)
    if material is None:
        return float("nan")
    factor = getattr(material, "baseColorFactor", None)
    colour = np.ones(3) if factor is None else np.asarray(factor, dtype=np.float64)[:3]
    if factor is not None and np.asarray(factor).dtype == np.uint8:
        colour = colour / 255.0
    texture = getattr(material, "baseColorTexture", None)
    if texture is not None:
        srgb = np.asarray(texture.convert("RGB"), dtype=np.float64).reshape(-1, 3) / 255.0
        linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
        colour = colour * linear.mean(0)
    elif factor is None:
        return float("nan")
    return luminance(np.clip(colour, 0.0, 1.0))


def _extras_parts(parts, count: int) -> dict[str, np.ndarray]:
    """A glTF mesh's ``extras.parts`` (name -> face indices, as torchlight writes them) where well formed."""
    if not isinstance(parts, dict):
        return {}
    return {str(name): np.asarray(faces, dtype=np.int64) for name, faces in parts.items()
            if isinstance(faces, list) and all(isinstance(f, int) and 0 <= f < count for f in faces)}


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

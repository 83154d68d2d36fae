"""glTF 2.0 of a lit scene, for Blender and other viewers: binary (``.glb``, :func:`glb_bytes`) or JSON
with its buffer embedded as a data URI (``.gltf``, :func:`gltf_text`); the same document either way.

The mesh carries the achieved illuminance per vertex twice: exactly, in lux, as the float attribute
``_ILLUMINANCE`` (an application attribute, as glTF names them), and as the linear grey ``COLOR_0``
(illuminance over the scale's ``reference`` lux, clipped at 1). The lights are ``KHR_lights_punctual``
spot lights on nodes aimed along their normal (a node's light shines along its local -Z), with
``intensity`` their peak luminous intensity in candela, as the extension defines it: a Lambertian square
of flux Φ has Φ/π, a luminaire its file's peak times its flux; the cone is the half-space in front.
Blender's importer turns candela into its watts as W = cd · 4π / 683 (its "spec" convention); the
distribution inside the cone is the viewer's (glTF has no photometric web). The mesh's named parts
travel in its ``extras`` (``{"parts": {name: [face, ...]}}``), which :func:`torchlight.scene.mesh.load_mesh`
reads back.
"""
from __future__ import annotations

import base64
import json
import math
import struct

import numpy as np

GLB_MAGIC, JSON_CHUNK, BIN_CHUNK = 0x46546C67, 0x4E4F534A, 0x004E4942
FLOAT, UINT32 = 5126, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963


def peak_candela(lights) -> np.ndarray:
    """``[L]`` each light's largest intensity, cd (lm lights; W/sr for W): Φ/π for a Lambertian square,
    Φ times the luminaire's per-lumen peak for a luminaire."""
    power = lights.power.detach().double().cpu().numpy()
    if lights.mixed:
        peak = np.array([float(lights.luminaire_of(k).table.max()) for k in range(len(lights))])
        return power * peak
    if lights.luminaire is not None:
        return power * float(lights.luminaire.table.max())
    return power / math.pi


def _rotation_to(direction: np.ndarray) -> list[float]:
    """The unit quaternion (x, y, z, w) turning -Z onto ``direction``."""
    a = np.array([0.0, 0.0, -1.0])
    b = direction / np.linalg.norm(direction)
    dot = float(a @ b)
    if dot < -1 + 1e-9:  # opposite: half a turn about x
        return [1.0, 0.0, 0.0, 0.0]
    axis = np.cross(a, b)
    q = np.array([*axis, 1.0 + dot])
    return (q / np.linalg.norm(q)).tolist()


def gltf_document(vertices: np.ndarray, faces: np.ndarray, illuminance: np.ndarray, lights, *,
                  reference: float | None = None, name: str = "torchlight",
                  parts: dict | None = None) -> tuple[dict, bytes]:
    """``(document, buffer)``: the glTF JSON of a mesh (``vertices [V, 3]`` m, ``faces [F, 3]``), its
    ``illuminance [V]`` (lx) and ``lights``, and the bytes of its one buffer (no ``uri`` yet);
    ``reference``: the lux that ``COLOR_0`` shows white (default: the 99th percentile); ``parts``: name ->
    ``[F]`` bool, the mesh's named parts."""
    vertices = np.ascontiguousarray(vertices, dtype="<f4")
    faces = np.ascontiguousarray(faces, dtype="<u4")
    e = np.asarray(illuminance, dtype=np.float64)
    reference = float(np.percentile(e, 99)) if reference is None else float(reference)
    grey = np.clip(e / max(reference, 1e-30), 0.0, 1.0)
    colour = np.ascontiguousarray(np.repeat(grey[:, None], 3, 1), dtype="<f4")
    blobs, views, accessors = [], [], []

    def add(array: np.ndarray, kind: str, component: int, target: int, bounds: bool = False) -> int:
        offset = sum(len(b) for b in blobs)
        data = array.tobytes()
        blobs.append(data + b"\0" * (-len(data) % 4))  # every view starts 4-byte aligned
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data), "target": target})
        accessor = {"bufferView": len(views) - 1, "componentType": component, "count": int(array.shape[0]), "type": kind}
        if bounds:
            accessor["min"] = array.min(0).astype(float).tolist()
            accessor["max"] = array.max(0).astype(float).tolist()
        accessors.append(accessor)
        return len(accessors) - 1

    position = add(vertices, "VEC3", FLOAT, ARRAY_BUFFER, bounds=True)
    color = add(colour, "VEC3", FLOAT, ARRAY_BUFFER)
    lux = add(np.ascontiguousarray(e, dtype="<f4"), "SCALAR", FLOAT, ARRAY_BUFFER)
    indices = add(faces.reshape(-1), "SCALAR", UINT32, ELEMENT_ARRAY_BUFFER)
    candela = peak_candela(lights)
    punctual = [{"type": "spot", "name": f"light {k}", "color": [1.0, 1.0, 1.0], "intensity": float(candela[k]),
                 "spot": {"innerConeAngle": 0.0, "outerConeAngle": math.pi / 2 - 1e-4}} for k in range(len(lights))]
    nodes = [{"name": name, "mesh": 0}]
    for k in range(len(lights)):
        nodes.append({"name": f"light {k}", "translation": lights.position[k].double().tolist(),
                      "rotation": _rotation_to(lights.normal[k].double().numpy()),
                      "extensions": {"KHR_lights_punctual": {"light": k}}})
    document = {
        "asset": {"version": "2.0", "generator": "torchlight"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": punctual}},
        "scene": 0, "scenes": [{"nodes": list(range(len(nodes)))}], "nodes": nodes,
        "meshes": [{"name": name, "primitives": [{"attributes": {"POSITION": position, "COLOR_0": color,
                                                                 "_ILLUMINANCE": lux},
                                                  "indices": indices, "mode": 4}],
                    "extras": {"parts": {k: np.nonzero(v)[0].tolist() for k, v in (parts or {}).items()}}}],
        "accessors": accessors, "bufferViews": views,
        "buffers": [{"byteLength": sum(len(b) for b in blobs)}],
        "extras": {"illuminance_unit": "lx", "color_reference_lux": reference,
                   "light_intensity": "peak candela; Blender: W = cd * 4 * pi / 683"},
    }
    return document, b"".join(blobs)


def glb_bytes(vertices: np.ndarray, faces: np.ndarray, illuminance: np.ndarray, lights, **options) -> bytes:
    """The ``.glb`` of :func:`gltf_document` (its ``options``): a JSON chunk, then the buffer's BIN chunk."""
    document, binary = gltf_document(vertices, faces, illuminance, lights, **options)
    text = json.dumps(document, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    return (struct.pack("<III", GLB_MAGIC, 2, total) + struct.pack("<II", len(text), JSON_CHUNK) + text
            + struct.pack("<II", len(binary), BIN_CHUNK) + binary)


def gltf_text(vertices: np.ndarray, faces: np.ndarray, illuminance: np.ndarray, lights, **options) -> str:
    """The ``.gltf`` of :func:`gltf_document` (its ``options``): JSON, the buffer embedded as a base64
    data URI, so that the one file is the whole scene."""
    document, binary = gltf_document(vertices, faces, illuminance, lights, **options)
    document["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(binary).decode("ascii")
    return json.dumps(document, indent=1)

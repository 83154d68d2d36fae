"""The surfaces' reflectances: what the mesh's file gives (an OBJ's ``.mtl`` ``Kd``, a glTF's base
colour, a PLY's ``reflectance`` face property; :mod:`torchlight.scene.mesh`), a default per class of
surface where it gives none (ceiling 0.7, walls 0.5, floor 0.2, furniture 0.5, as lighting
designers assume them), and the user's overrides (``--reflectance CLASS=R``)."""
from __future__ import annotations

import numpy as np

from torchlight.errors import TorchlightError

DEFAULTS = {"ceiling": 0.7, "walls": 0.5, "floor": 0.2, "furniture": 0.5}
CLASSES = tuple(DEFAULTS)
NEAR = 0.05  # m: a floor face this close to the lowest point, a wall reaching this close to floor and top
CEILING_FROM = 1.8  # m above the floor: a face looking down this high is a ceiling (a soffit too)


def surface_classes(scene) -> np.ndarray:
    """``[F]`` int64 each kept face's class, an index into :data:`CLASSES`: a floor faces up at the
    lowest height, a ceiling faces down from 1.8 m up, a wall stands upright on a plane that reaches
    from the floor to the top of the scene; the rest is furniture."""
    mesh, up = scene.mesh, np.asarray(scene.up, dtype=np.float64)
    along = mesh.face_normals @ up
    heights = mesh.vertices[mesh.faces] @ up - scene.floor_height  # [F, 3]
    top = float((mesh.vertices @ up).max()) - scene.floor_height
    # A wall's plane spans floor to top: its faces' heights, taken per plane.
    plane = scene.face_plane.cpu().numpy()
    low = np.full(scene.num_planes, np.inf)
    high = np.full(scene.num_planes, -np.inf)
    np.minimum.at(low, plane, heights.min(1))
    np.maximum.at(high, plane, heights.max(1))
    out = np.full(len(mesh.faces), CLASSES.index("furniture"), dtype=np.int64)
    upright = np.abs(along) < 0.17
    reaching = (low[plane] <= NEAR) & (high[plane] >= top - NEAR)
    out[upright & reaching] = CLASSES.index("walls")
    out[(along > 0.9) & (heights.max(1) <= NEAR)] = CLASSES.index("floor")
    out[(along < -0.9) & (heights.min(1) >= CEILING_FROM)] = CLASSES.index("ceiling")
    return out


def reflectance_overrides(texts: list[str] | None) -> dict[str, float]:
    """``--reflectance CLASS=R`` (repeatable; CLASS one of :data:`CLASSES` or ``part:NAME``), checked."""
    out = {}
    for text in texts or []:
        name, sep, value = text.partition("=")
        if not sep or not (name in CLASSES or (name.startswith("part:") and len(name) > 5)):
            raise TorchlightError(f"--reflectance {text!r}: expected CLASS=R with CLASS one of {', '.join(CLASSES)} or "
                                  "part:NAME (e.g. ceiling=0.8)")
        try:
            rho = float(value)
        except ValueError:
            rho = float("nan")
        if not 0 <= rho < 1:
            raise TorchlightError(f"--reflectance {text!r}: expected a reflectance in [0, 1)")
        out[name] = rho
    return out


def has_reflectances(scene) -> bool:
    """Whether the mesh's file gives reflectances (some face's)."""
    values = scene.mesh.face_properties.get("reflectance")
    return values is not None and bool(np.isfinite(values).any())


def scene_reflectance(scene, overrides: dict[str, float] | None = None) -> tuple[np.ndarray, list[str]]:
    """``([F] reflectance of every kept face, lines saying where they came from)``: the file's, the
    class defaults where it gives none, the ``overrides`` (classes, then parts) over both."""
    overrides = overrides or {}
    mesh = scene.mesh
    values = mesh.face_properties.get("reflectance")
    given = np.full(len(mesh.faces), np.nan) if values is None else np.asarray(values, dtype=np.float64)[mesh.face_index]
    bad = np.isfinite(given) & ((given < 0) | (given >= 1))
    if bad.any():
        raise TorchlightError(f"{mesh.source}: a face's reflectance is {float(given[bad][0]):g}; expected one in [0, 1)")
    classes = surface_classes(scene)
    out = given.copy()
    missing = ~np.isfinite(out)
    lines = []
    if (~missing).any():
        lines.append(f"reflectances: {int((~missing).sum())} of {len(out)} faces from {mesh.source}'s materials")
    if missing.any():
        used = [f"{name} {DEFAULTS[name]:g}" for k, name in enumerate(CLASSES) if (missing & (classes == k)).any()]
        lines.append(("reflectances: " if not lines else "  ") + f"defaults where the file gives none: {', '.join(used)}")
        out[missing] = np.array([DEFAULTS[name] for name in CLASSES])[classes[missing]]
    for name, rho in overrides.items():
        faces = classes == CLASSES.index(name) if name in CLASSES else scene.part_faces(name[len("part:"):])
        if not faces.any():
            raise TorchlightError(f"--reflectance {name}={rho:g}: the scene has no {name} faces")
        out[faces] = rho
        lines.append(f"  {name} {rho:g} (--reflectance)")
    return out, lines

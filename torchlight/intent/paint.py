"""Paint specs: a JSON file that paints levels, minimums, maximums or ranges onto named parts, planes or
selections of a scene (``torchlight paint``, ``torchlight locate --target paint.json``).

Example::

    {"units": "lux",
     "rules": [
       {"name": "floor", "select": {"facing": "up", "height": [0, 0.05]}, "level": 300},
       {"name": "desks", "select": {"part": "desk"}, "level": 500},
       {"name": "walls", "select": {"facing": "walls"}, "min": 75},
       {"name": "ceiling", "select": {"facing": "down"}, "range": [30, 200]},
       {"name": "under the desks", "select": {"box": [[1, 1, 0], [2.6, 1.8, 0.1]]}, "unpainted": true}
     ]}

A rule selects surface points by everything in its ``select`` (all must hold):

- ``"all": true``;
- ``"part": NAME`` or a list of names: OBJ objects and groups, glTF nodes and meshes, or
  ``PROPERTY=VALUE`` for a PLY face property;
- ``"plane": N`` or a list: plane indices as labelled in ``votes.png``;
- ``"box": [[x0, y0, z0], [x1, y1, z1]]`` (or ``{"min": [...], "max": [...]}``), metres;
- ``"height": [H0, H1]``: metres above the floor (the scene's lowest point);
- ``"facing": "up" | "down" | "walls"``: the surface normal within 30° of up, of down, or of horizontal;
- ``"faces": [i, ...]``: faces of the mesh file by their index in it (what the studio saves).

and paints them with one of ``"level": E`` (optionally with ``"min"`` / ``"max"`` too), ``"min": E``
(at least), ``"max": E`` (at most), ``"range": [E0, E1]``, or ``"unpainted": true`` (erases earlier
paint). ``"weight"`` (default 1) says how much the rule's points count, ``"name"`` labels it in the
report. Later rules win where they overlap. Levels are irradiance: lux with lumens, W/m² with watts.

Requirements as the standard writes them (:mod:`torchlight.intent.requirements`): ``"mean_min": E``
(the region's mean at least E, EN 12464-1's Ēm) and ``"uniformity": U0`` (Emin / Ē over the region at
least U0), beside or instead of a level; without one the fit aims at ``mean_min`` with ``U0 ·
mean_min`` as the minimum. The report's compliance table judges them.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

import numpy as np
import torch

from torchlight.errors import TorchlightError
from torchlight.intent.intent import Intent
from torchlight.intent.requirements import Requirement, observers_of
from torchlight.intent.target import Target
from torchlight.scene.lookup import faces_on_planes, surface_plane, texel_faces

FACING_COS = math.cos(math.radians(30))  # "up" / "down": the normal within 30° of the axis
FACING_SIN = math.sin(math.radians(30))  # "walls": within 30° of horizontal
SELECTORS = ("all", "part", "plane", "box", "height", "facing", "faces")
PAINTS = ("level", "min", "max", "range", "mean_min", "unpainted")
RULE_KEYS = set(SELECTORS) | set(PAINTS) | {"select", "weight", "name", "uniformity"}


@dataclass
class PaintRule:
    """One rule of a spec: what it selects and what it paints there (NaN = not given)."""

    name: str
    select: dict
    level: float
    lower: float
    upper: float
    weight: float
    unpainted: bool
    mean_min: float = float("nan")  # a requirement: the region's mean at least this (EN 12464-1's Em)
    uniformity: float = float("nan")  # a requirement: Emin / Emean over the region at least this (U0)
    paints_own: bool = True  # a level or bound of its own (False: only what its requirement implies)

    @property
    def requirement(self) -> Requirement | None:
        """What the rule requires of its region as the standard writes it, or None."""
        if math.isnan(self.mean_min) and math.isnan(self.uniformity):
            return None
        return Requirement(self.name, self.mean_min, self.uniformity)


class PaintSpec(Target):
    """A paint spec applied to a scene: a :class:`Target` whose intent is its rules' paint.

    Args:
        scene: the :class:`Scene` the spec paints.
        spec: the parsed JSON (a dict with ``rules``); where: the file, for messages.

    Raises:
        TorchlightError: a malformed rule, an unknown part or plane, a selection that paints nothing,
            min > max, a negative level, or a spec that leaves everything unpainted.
    """

    def __init__(self, scene, spec, where: str = "paint spec"):
        self.scene, self.where = scene, where
        self.units = _units(spec, where)
        self.rules = [_parse_rule(rule, k, where) for k, rule in enumerate(_rules(spec, where))]
        self.observers = observers_of(spec, where)  # where glare (UGR) is rated
        for k, rule in enumerate(self.rules):
            _check_selection(scene, rule.select, f"{where}: rules[{k}] ({rule.name})")
        # Every rule must select some surface, and something must stay painted.
        rc, centre, normal = scene.texel_points()
        face, _ = texel_faces(scene)
        plane = scene.atlas.texel_plane[rc[:, 0], rc[:, 1]]
        surface = ~scene.planes.midair[plane]
        winner = torch.full((len(rc),), -1, dtype=torch.int64)
        for k, rule in enumerate(self.rules):
            chosen = self._selects(rule, centre.cpu(), normal.cpu(), face, plane.cpu()) & surface.cpu()
            if not bool(chosen.any()):
                raise TorchlightError(f"{where}: rules[{k}] ({rule.name}) selects no surface of the scene: it paints nothing")
            winner[chosen] = k
        painted = torch.tensor([not r.unpainted for r in self.rules] + [False])[winner]  # -1 -> the last: False
        if not bool(painted.any()):
            raise TorchlightError(f"{where}: the spec leaves every surface unpainted: nothing to light")

    @property
    def requirements(self) -> list[Requirement]:
        """The rules' requirements (``mean_min``, ``uniformity``), in the spec's order."""
        return [rule.requirement for rule in self.rules if rule.requirement is not None]

    @classmethod
    def from_file(cls, scene, path: str) -> "PaintSpec":
        if not os.path.isfile(path):
            raise TorchlightError(f"{path}: paint spec not found")
        try:
            with open(path, encoding="utf-8") as f:
                spec = json.load(f)
        except (OSError, UnicodeDecodeError) as error:
            raise TorchlightError(f"{path}: could not be read ({error})") from None
        except json.JSONDecodeError as error:
            raise TorchlightError(f"{path}: not valid JSON ({error})") from None
        return cls(scene, spec, where=path)

    # -- where rules apply -----------------------------------------------------------------------------
    def _selects(self, rule: PaintRule, position, normal, face, plane) -> torch.Tensor:
        """``[N]`` bool: the rule selects these points (position, normal ``[N, 3]``, face, plane ``[N]``)."""
        scene, sel = self.scene, rule.select
        out = torch.ones(len(position), dtype=torch.bool)
        up = torch.as_tensor(scene.up, dtype=position.dtype)
        if "part" in sel:
            names = sel["part"] if isinstance(sel["part"], list) else [sel["part"]]
            faces = np.zeros(len(scene.mesh.faces), dtype=bool)
            for name in names:
                faces |= scene.part_faces(name)
            out &= torch.from_numpy(faces)[face]
        if "faces" in sel:
            out &= torch.from_numpy(np.isin(scene.mesh.face_index, sel["faces"]))[face]
        if "plane" in sel:
            planes = sel["plane"] if isinstance(sel["plane"], list) else [sel["plane"]]
            out &= torch.isin(plane, torch.tensor(planes, dtype=plane.dtype))
        if "box" in sel:
            lo, hi = (torch.tensor(c, dtype=position.dtype) for c in sel["box"])
            out &= ((position >= lo - 1e-6) & (position <= hi + 1e-6)).all(1)
        if "height" in sel:
            h0, h1 = sel["height"]
            height = position @ up - scene.floor_height
            out &= (height >= h0 - 1e-6) & (height <= h1 + 1e-6)
        if "facing" in sel:
            along = normal @ up
            out &= {"up": along >= FACING_COS, "down": along <= -FACING_COS, "walls": along.abs() <= FACING_SIN}[sel["facing"]]
        return out

    def _paint(self, position, normal, face, plane) -> tuple[Intent, torch.Tensor]:
        """The intent at the points and the rule that painted each (``[N]`` int64, -1 for none)."""
        n = len(position)
        nan = torch.full((n,), float("nan"))
        level, lower, upper, weight = nan.clone(), nan.clone(), nan.clone(), torch.zeros(n)
        winner = torch.full((n,), -1, dtype=torch.int64)
        for k, rule in enumerate(self.rules):
            chosen = self._selects(rule, position, normal, face, plane)
            level[chosen], lower[chosen], upper[chosen] = rule.level, rule.lower, rule.upper
            weight[chosen] = 0.0 if rule.unpainted else rule.weight
            winner[chosen] = -1 if rule.unpainted else k
        return Intent(level, lower, upper, weight), winner

    def intent_at(self, points, normals):
        p = points.detach().float().cpu()
        # The face of the surface the point is on by its normal (on an edge: not the adjacent wall's).
        face, _ = faces_on_planes(self.scene, p, surface_plane(self.scene, p, normals.detach().float().cpu()))
        intent, _ = self._paint(p, normals.detach().float().cpu(), face, self.scene.face_plane[face])
        return intent.to(points.device)

    def regions_at(self, points, normals) -> torch.Tensor:
        """``[N]`` int64 the rule that paints each surface point (as :meth:`intent_at` judges it), -1 where
        none does."""
        p = points.detach().float().cpu()
        face, _ = faces_on_planes(self.scene, p, surface_plane(self.scene, p, normals.detach().float().cpu()))
        return self._paint(p, normals.detach().float().cpu(), face, self.scene.face_plane[face])[1]

    def intent_at_faces(self) -> Intent:
        """The intent per mesh face (``[F]``, the order of ``scene.mesh.faces``), judged at each face's
        centroid: what the studio paints."""
        return self._faces()[0]

    def rules_at_faces(self) -> torch.Tensor:
        """``[F]`` int64 the rule that paints each mesh face (judged at its centroid), -1 where none does."""
        return self._faces()[1]

    def _faces(self) -> tuple[Intent, torch.Tensor]:
        mesh = self.scene.mesh
        centroid = torch.from_numpy(mesh.vertices[mesh.faces].mean(1)).float()
        normal = torch.from_numpy(mesh.face_normals).float()
        return self._paint(centroid, normal, torch.arange(len(mesh.faces)), self.scene.face_plane.cpu())

    def _texels(self, index=None):
        rc, centre, normal = self.scene.texel_points()
        face, _ = texel_faces(self.scene)
        plane = self.scene.atlas.texel_plane[rc[:, 0], rc[:, 1]].cpu()
        centre, normal = centre.cpu(), normal.cpu()
        if index is not None:
            index = index.cpu()
            centre, normal, face, plane = centre[index], normal[index], face[index], plane[index]
        return self._paint(centre, normal, face, plane)

    def intent_at_texels(self, scene, index=None):
        if scene is not self.scene:
            raise TorchlightError("PaintSpec.intent_at_texels: give the scene the spec was made for")
        return self._texels(index)[0].to(scene.device)

    def regions_at_texels(self, index=None) -> torch.Tensor:
        """``[N]`` int64 the rule that paints each covered texel (order of ``scene.texel_points()``),
        -1 where none does."""
        return self._texels(index)[1]

    @property
    def region_names(self) -> list[str]:
        return [rule.name for rule in self.rules]


# -- parsing ------------------------------------------------------------------------------------------------
def _units(spec, where: str) -> str:
    if not isinstance(spec, dict):
        raise TorchlightError(f"{where}: expected a JSON object with a list \"rules\"")
    units = spec.get("units", "lux")
    if units not in ("lux", "lx", "W/m2", "W/m²"):
        raise TorchlightError(f"{where}: units {units!r}; expected \"lux\" (with lumens) or \"W/m2\" (with watts)")
    return units


def _rules(spec, where: str) -> list:
    rules = spec.get("rules")
    unknown = sorted(set(spec) - {"rules", "units", "description", "observers", "ugr_max"})
    if unknown:
        raise TorchlightError(f"{where}: unknown key(s) {', '.join(map(repr, unknown))}; expected \"rules\", \"units\", "
                              "\"description\", \"observers\", \"ugr_max\"")
    if not isinstance(rules, list) or not rules:
        raise TorchlightError(f"{where}: \"rules\" must be a non-empty list of rules")
    return rules


def _number(value, what: str, *, minimum: float | None = 0.0) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise TorchlightError(f"{what} = {value!r}; expected a finite number")
    if minimum is not None and value < minimum:
        raise TorchlightError(f"{what} = {value!r}; expected a number >= {minimum:g}")
    return float(value)


def _parse_rule(rule, k: int, where: str) -> PaintRule:
    at = f"{where}: rules[{k}]"
    if not isinstance(rule, dict):
        raise TorchlightError(f"{at} is {type(rule).__name__}; expected an object")
    unknown = sorted(set(rule) - RULE_KEYS)
    if unknown:
        raise TorchlightError(f"{at}: unknown key(s) {', '.join(map(repr, unknown))}; expected \"select\", one of "
                              f"{', '.join(PAINTS)}, \"uniformity\", \"weight\", \"name\"")
    name = rule.get("name", f"rule {k}")
    if not isinstance(name, str):
        raise TorchlightError(f"{at}.name = {name!r}; expected a string")
    at = f"{where}: rules[{k}] ({name})"
    select = rule.get("select")
    if select == "all":
        select = {"all": True}
    if not isinstance(select, dict) or not select:
        raise TorchlightError(f"{at}.select must be an object with one or more of {', '.join(SELECTORS)} (or \"all\")")
    bad = sorted(set(select) - set(SELECTORS))
    if bad:
        raise TorchlightError(f"{at}.select: unknown selector(s) {', '.join(map(repr, bad))}; expected {', '.join(SELECTORS)}")
    select = _parse_select(select, at)
    given = [key for key in PAINTS if key in rule]
    if not given:
        raise TorchlightError(f"{at}: paints nothing; give one of \"level\", \"min\", \"max\", \"range\", \"mean_min\" or "
                              "\"unpainted\"")
    nan = float("nan")
    level = lower = upper = nan
    unpainted = False
    if "unpainted" in rule:
        if rule["unpainted"] is not True or len(given) > 1:
            raise TorchlightError(f"{at}: \"unpainted\": true erases paint and takes no level or bounds")
        unpainted = True
    if "range" in rule:
        r = rule["range"]
        if not (isinstance(r, list) and len(r) == 2) or "min" in rule or "max" in rule:
            raise TorchlightError(f"{at}.range = {r!r}; expected [min, max] (and no separate min or max)")
        lower, upper = _number(r[0], f"{at}.range[0]"), _number(r[1], f"{at}.range[1]")
    if "level" in rule:
        level = _number(rule["level"], f"{at}.level")
    if "min" in rule:
        lower = _number(rule["min"], f"{at}.min")
    if "max" in rule:
        upper = _number(rule["max"], f"{at}.max")
    mean_min = uniformity = nan
    if "mean_min" in rule:
        mean_min = _number(rule["mean_min"], f"{at}.mean_min")
    if "uniformity" in rule:
        uniformity = _number(rule["uniformity"], f"{at}.uniformity")
        if uniformity > 1:
            raise TorchlightError(f"{at}.uniformity = {uniformity:g}; expected Emin / Emean in [0, 1]")
    if unpainted and not (math.isnan(mean_min) and math.isnan(uniformity)):
        raise TorchlightError(f"{at}: \"unpainted\": true erases paint and takes no requirement")
    # A mean required and no level: the fit aims at it, and at the uniformity's share of it everywhere.
    paints_own = not (math.isnan(level) and math.isnan(lower) and math.isnan(upper))
    if not math.isnan(mean_min) and not paints_own:
        level = mean_min
        if not math.isnan(uniformity):
            lower = uniformity * mean_min
    if lower > upper:  # NaN compares False
        raise TorchlightError(f"{at}: the minimum {lower:g} is above the maximum {upper:g}")
    if not math.isnan(level) and (level < lower or level > upper):  # NaN bounds compare False
        raise TorchlightError(f"{at}: the level {level:g} lies outside its own bounds [{lower:g}, {upper:g}]")
    weight = _number(rule.get("weight", 1.0), f"{at}.weight")
    if not unpainted and weight == 0:
        raise TorchlightError(f"{at}.weight = 0 paints nothing; use \"unpainted\": true to erase")
    return PaintRule(name=name, select=select, level=level, lower=lower, upper=upper, weight=weight, unpainted=unpainted,
                     mean_min=mean_min, uniformity=uniformity, paints_own=paints_own)


def _parse_select(select: dict, at: str) -> dict:
    out = {}
    if "all" in select:
        if select["all"] is not True:
            raise TorchlightError(f"{at}.select.all = {select['all']!r}; expected true")
        out["all"] = True
    if "part" in select:
        names = select["part"] if isinstance(select["part"], list) else [select["part"]]
        if not names or not all(isinstance(n, str) and n for n in names):
            raise TorchlightError(f"{at}.select.part = {select['part']!r}; expected a part name or a list of names")
        out["part"] = names
    if "plane" in select:
        planes = select["plane"] if isinstance(select["plane"], list) else [select["plane"]]
        if not planes or not all(isinstance(p, int) and not isinstance(p, bool) for p in planes):
            raise TorchlightError(f"{at}.select.plane = {select['plane']!r}; expected a plane index or a list of them")
        out["plane"] = planes
    if "box" in select:
        box = select["box"]
        if isinstance(box, dict):
            box = [box.get("min"), box.get("max")]
        ok = isinstance(box, list) and len(box) == 2 and all(isinstance(c, list) and len(c) == 3 for c in box)
        if not ok:
            raise TorchlightError(f"{at}.select.box = {select['box']!r}; expected [[x0, y0, z0], [x1, y1, z1]] in metres")
        lo = [_number(x, f"{at}.select.box", minimum=None) for x in box[0]]
        hi = [_number(x, f"{at}.select.box", minimum=None) for x in box[1]]
        if any(a > b for a, b in zip(lo, hi)):
            raise TorchlightError(f"{at}.select.box: its min corner {lo} is above its max corner {hi}")
        out["box"] = [lo, hi]
    if "height" in select:
        band = select["height"]
        if not (isinstance(band, list) and len(band) == 2):
            raise TorchlightError(f"{at}.select.height = {band!r}; expected [from, to] in metres above the floor")
        h0, h1 = (_number(x, f"{at}.select.height", minimum=None) for x in band)
        if h0 > h1:
            raise TorchlightError(f"{at}.select.height = {band!r}: from is above to")
        out["height"] = [h0, h1]
    if "faces" in select:
        faces = select["faces"]
        if not (isinstance(faces, list) and faces and all(isinstance(i, int) and not isinstance(i, bool) and i >= 0
                                                          for i in faces)):
            raise TorchlightError(f"{at}.select.faces: expected a non-empty list of face indices (integers >= 0)")
        out["faces"] = faces
    if "facing" in select:
        if select["facing"] not in ("up", "down", "walls"):
            raise TorchlightError(f"{at}.select.facing = {select['facing']!r}; expected \"up\", \"down\" or \"walls\"")
        out["facing"] = select["facing"]
    return out


def _check_selection(scene, select: dict, at: str) -> None:
    """Names a part the mesh lacks or a plane it does not have, before anything is evaluated."""
    for name in select.get("part", []):
        try:
            scene.part_faces(name)
        except TorchlightError as error:
            raise TorchlightError(f"{at}.select.part: {error}") from None
    faces = select.get("faces", [])
    if faces and max(faces) >= len(scene.mesh.input_faces):
        raise TorchlightError(f"{at}.select.faces: face {max(faces)} is past the mesh's {len(scene.mesh.input_faces)} faces")
    for plane in select.get("plane", []):
        if not 0 <= plane < scene.num_mesh_planes:
            raise TorchlightError(f"{at}.select.plane {plane}: the scene has planes 0..{scene.num_mesh_planes - 1}")

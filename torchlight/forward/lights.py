"""Standard lights and their ``lights.json`` file."""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, fields, replace

import numpy as np
import torch

from torchlight.errors import TorchlightError

DEFAULT_SIZE = 0.2  # m, edge of the square emitter used by forward simulation


@dataclass
class Lights:
    """``L`` standard lights: small Lambertian squares of total power ``power`` facing ``normal``, or,
    with a ``luminaire``, that manufacturer's luminaire (its photometry) aimed along ``normal``.

    Attributes:
        position: ``[L, 3]`` centre, metres.
        normal: ``[L, 3]`` unit emission normal (the normal of the plane the light sits on; a
            luminaire's axis, γ = 0).
        power: ``[L]`` total emitted power Φ, lm (or W): a luminaire's flux, dimmed or boosted (in
            lights.json it may be left out: the luminaire's file's own flux, its candela as given).
        size: ``[L]`` edge of the square emitter, metres (0 = point form; a luminaire has its own opening).
        votes: ``[L]`` vote mass of the peak that found the light, or None.
        plane: ``[L]`` int64 plane the light was found on (-1 unknown), or None.
        midair: ``[L]`` bool, found on a mid-air plane, or None.
        aim: ``[L, 3]`` a luminaire's C = 0 direction, or None (then the plane's first in-plane axis,
            :func:`torchlight.scene.planes.tangent_frame`: +x for a downlight).
        luminaire: the :class:`torchlight.forward.luminaire.Luminaire` all of them are, or None
            (Lambertian squares); a set that mixes products (a catalogue's design) holds a tuple of
            them, and ``kind`` says which each light is.
        kind: ``[L]`` int64 index into ``luminaire`` where it is a tuple, else None.
    """

    position: torch.Tensor
    normal: torch.Tensor
    power: torch.Tensor
    size: torch.Tensor
    votes: torch.Tensor | None = None
    plane: torch.Tensor | None = None
    midair: torch.Tensor | None = None
    aim: torch.Tensor | None = None
    luminaire: object | None = None  # a Luminaire (or a tuple of them, with kind): not indexed with the lights
    kind: torch.Tensor | None = None

    def __post_init__(self):
        count = self.position.shape[0]
        if self.position.shape != (count, 3) or self.normal.shape != (count, 3):
            raise TorchlightError(f"lights: position and normal must be [L, 3], got {tuple(self.position.shape)} "
                                  f"and {tuple(self.normal.shape)}")
        for name in ("power", "size", "votes", "plane", "midair"):
            value = getattr(self, name)
            if value is not None and value.shape != (count,):
                raise TorchlightError(f"lights: {name} must have shape [{count}], got {tuple(value.shape)}")
        if self.aim is not None and self.aim.shape != (count, 3):
            raise TorchlightError(f"lights: aim must be [{count}, 3], got {tuple(self.aim.shape)}")
        if isinstance(self.luminaire, tuple) != (self.kind is not None):
            raise TorchlightError("lights: a tuple of luminaires needs a kind per light, and a kind a tuple")
        if self.kind is not None and (self.kind.shape != (count,) or (count and not (
                0 <= int(self.kind.min()) and int(self.kind.max()) < len(self.luminaire)))):
            raise TorchlightError(f"lights: kind must be [{count}] indices into the {len(self.luminaire)} luminaires")

    def __len__(self) -> int:
        return self.position.shape[0]

    @classmethod
    def create(cls, position, normal, power, size=DEFAULT_SIZE, *, dtype=torch.float32, **extra) -> "Lights":
        """Lights from array-likes; ``power`` and ``size`` may be scalars. Normals are normalized."""
        as_tensor = lambda x: torch.as_tensor(np.asarray(x) if not torch.is_tensor(x) else x, dtype=dtype)  # noqa: E731
        position = as_tensor(position).reshape(-1, 3)
        normal = as_tensor(normal).reshape(-1, 3).expand_as(position)
        normal = normal / normal.norm(dim=-1, keepdim=True)
        count = position.shape[0]
        power = as_tensor(power).reshape(-1).expand(count).clone()
        size = as_tensor(size).reshape(-1).expand(count).clone()
        return cls(position, normal.contiguous(), power, size, **extra)

    @classmethod
    def mixture(cls, parts: list["Lights"]) -> "Lights":
        """One set of ``parts`` (each one luminaire, or Lambertian squares for all), in order: a set that
        mixes products where their luminaires differ (``kind`` says which each light is)."""
        parts = [part for part in parts if len(part)] or parts[:1]
        kinds = []
        for part in parts:
            if part.mixed or (part.luminaire is None) != (parts[0].luminaire is None):
                raise TorchlightError("lights: a mixture is of sets of one luminaire each")
            if not any(part.luminaire is k for k in kinds):
                kinds.append(part.luminaire)
        joined = {f: torch.cat([getattr(p, f) for p in parts]) for f in ("position", "normal", "power", "size")}
        for name in ("votes", "plane", "midair"):
            if all(getattr(p, name) is not None for p in parts):
                joined[name] = torch.cat([getattr(p, name) for p in parts])
        if parts[0].luminaire is None:
            return cls(**joined)
        joined["aim"] = torch.cat([p.aims() for p in parts])
        if len(kinds) == 1:
            return cls(**joined, luminaire=kinds[0])
        kind = torch.cat([torch.full((len(p),), next(j for j, k in enumerate(kinds) if k is p.luminaire),
                                     dtype=torch.int64) for p in parts])
        return cls(**joined, luminaire=tuple(kinds), kind=kind)

    @property
    def mixed(self) -> bool:
        """Whether the lights are of several luminaires (``luminaire`` a tuple)."""
        return isinstance(self.luminaire, tuple)

    def luminaire_of(self, k: int):
        """Light ``k``'s luminaire (None for a Lambertian square)."""
        return self.luminaire[int(self.kind[k])] if self.mixed else self.luminaire

    def kinds(self) -> list[tuple[torch.Tensor, "Lights"]]:
        """``[(index [M], lights)]``: the lights of each luminaire as a set of that one luminaire, and
        where they are in this set (one entry for a set of one kind)."""
        if not self.mixed:
            return [(torch.arange(len(self), device=self.position.device), self)]
        out = []
        for j, luminaire in enumerate(self.luminaire):
            index = (self.kind == j).nonzero()[:, 0]
            if len(index):
                part = replace(self.subset(index), luminaire=luminaire, kind=None)
                out.append((index.to(self.position.device), part))
        return out

    def _tensors(self):
        return [f.name for f in fields(self) if f.name != "luminaire" and getattr(self, f.name) is not None]

    def to(self, device) -> "Lights":
        return replace(self, **{name: getattr(self, name).to(device) for name in self._tensors()})

    def subset(self, keep: torch.Tensor) -> "Lights":
        """The lights selected by ``keep`` (``[L]`` bool or indices)."""
        return replace(self, **{name: getattr(self, name)[keep] for name in self._tensors()})

    def aims(self) -> torch.Tensor:
        """``[L, 3]`` each luminaire's C = 0 direction: ``aim``, else the first in-plane axis of its normal."""
        if self.aim is not None:
            return self.aim
        from torchlight.scene.planes import tangent_frame

        return tangent_frame(self.normal, torch.tensor([0.0, 0.0, 1.0], dtype=self.normal.dtype))[0]

    def with_size(self, size: float) -> "Lights":
        return replace(self, size=torch.full_like(self.power, float(size)))

    # -- lights.json ------------------------------------------------------------------------------------
    def to_json(self, path: str, extra: list[dict] | None = None) -> None:
        """Writes ``{"lights": [{"position", "normal", "power", "size", ...optional}]}``; ``extra [L]``:
        more fields of each light (its product, output and watts)."""
        entries = []
        for k in range(len(self)):
            entry = {"position": [round(float(x), 6) for x in self.position[k]],
                     "normal": [round(float(x), 6) for x in self.normal[k]],
                     "power": float(self.power[k]), "size": float(self.size[k])}
            if self.votes is not None:
                entry["votes"] = float(self.votes[k])
            if self.plane is not None:
                entry["plane"] = int(self.plane[k])
            if self.midair is not None:
                entry["midair"] = bool(self.midair[k])
            if self.luminaire is not None:
                entry["luminaire"] = os.path.abspath(self.luminaire_of(k).name)
                entry["aim"] = [round(float(x), 6) for x in self.aims()[k]]
            if extra is not None:
                entry.update(extra[k])
            entries.append(entry)
        tmp = f"{path}.tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump({"lights": entries}, f, indent=2)
            f.write("\n")
        os.replace(tmp, path)

    @classmethod
    def from_json(cls, path: str, default_size: float = DEFAULT_SIZE, *, luminaire=None) -> "Lights":
        """Reads and validates a ``lights.json``; ``size`` defaults to ``default_size`` where absent.
        ``luminaire`` (a :class:`torchlight.forward.luminaire.Luminaire`): every light is that one,
        whatever file the entries name."""
        try:
            with open(path, encoding="utf-8") as f:
                data = json.load(f)
        except FileNotFoundError:
            raise TorchlightError(f"{path}: lights file not found") from None
        except (OSError, UnicodeDecodeError) as error:
            raise TorchlightError(f"{path}: could not be read ({error})") from None
        except json.JSONDecodeError as error:
            raise TorchlightError(f"{path}: not valid JSON ({error})") from None
        return cls.from_dict(data, path, default_size, read_files=True, luminaire=luminaire)

    @classmethod
    def from_dict(cls, data, path: str, default_size: float = DEFAULT_SIZE, *, read_files: bool = False,
                  luminaire=None) -> "Lights":
        """Validates parsed ``lights.json`` content (``path`` names it in messages). A ``luminaire`` file
        (relative to ``path``'s folder) is read only with ``read_files``: content from elsewhere (the
        studio's messages) may not make torchlight open files. ``luminaire`` given: every light is that
        one (the entries' files are not read). A luminaire's light without ``power`` emits its file's
        candela as given (``power`` = the file's flux)."""
        if not isinstance(data, dict) or not isinstance(data.get("lights"), list):
            raise TorchlightError(f'{path}: expected an object {{"lights": [...]}} with a list of lights')

        def number(k, entry, key, *, positive=False, minimum=None, default=None):
            value = entry.get(key, default)
            if value is None:
                raise TorchlightError(f"{path}: lights[{k}].{key} is missing; expected a number")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or (positive and value <= 0) or (minimum is not None and value < minimum):
                want = "a positive number" if positive else f"a number >= {minimum}" if minimum is not None else "a number"
                raise TorchlightError(f"{path}: lights[{k}].{key} = {value!r}; expected {want}")
            return float(value)

        def vector(k, entry, key):
            value = entry.get(key)
            if value is None:
                raise TorchlightError(f"{path}: lights[{k}].{key} is missing; expected [x, y, z]")
            if not (isinstance(value, list) and len(value) == 3 and all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in value)):
                raise TorchlightError(f"{path}: lights[{k}].{key} = {value!r}; expected a list of 3 finite numbers")
            return value

        pos, nrm, pwr, siz, votes, plane, midair, aim, files = [], [], [], [], [], [], [], [], []
        for k, entry in enumerate(data["lights"]):
            if not isinstance(entry, dict):
                raise TorchlightError(f"{path}: lights[{k}] is {type(entry).__name__}; expected an object")
            pos.append(vector(k, entry, "position"))
            n = vector(k, entry, "normal")
            if math.hypot(*n) < 1e-9:
                raise TorchlightError(f"{path}: lights[{k}].normal is zero; expected a direction")
            nrm.append(n)
            # A luminaire's light may leave its power out (NaN until the luminaire is known).
            pwr.append(number(k, entry, "power", positive=True) if entry.get("power") is not None else math.nan)
            siz.append(number(k, entry, "size", minimum=0.0, default=default_size))
            if "votes" in entry:
                votes.append(number(k, entry, "votes", minimum=0.0))
            if "plane" in entry:
                if not isinstance(entry["plane"], int) or isinstance(entry["plane"], bool):
                    raise TorchlightError(f"{path}: lights[{k}].plane = {entry['plane']!r}; expected an integer")
                plane.append(entry["plane"])
            if "midair" in entry:
                if not isinstance(entry["midair"], bool):
                    raise TorchlightError(f"{path}: lights[{k}].midair = {entry['midair']!r}; expected true or false")
                midair.append(entry["midair"])
            if "luminaire" in entry:
                if not read_files:
                    raise TorchlightError(f"{path}: lights[{k}].luminaire: a file name is not accepted here (no file is "
                                          "read for a message)")
                if not isinstance(entry["luminaire"], str) or not entry["luminaire"]:
                    raise TorchlightError(f"{path}: lights[{k}].luminaire = {entry['luminaire']!r}; expected the path "
                                          "of an .ies or .ldt file")
                files.append(entry["luminaire"])
            aim.append(vector(k, entry, "aim") if "aim" in entry else None)
        count = len(pos)

        def optional(values, dtype, name):
            if not values:
                return None
            if len(values) != count:
                raise TorchlightError(f"{path}: '{name}' is given for some lights but not all")
            return torch.tensor(values, dtype=dtype)

        kind = None
        if files and luminaire is None:
            if len(files) != count:
                raise TorchlightError(f"{path}: 'luminaire' is given for some lights but not all (a luminaire for "
                                      "every light, or none)")
            from torchlight.forward.luminaire import Luminaire

            folder = os.path.dirname(os.path.abspath(path))
            names = list(dict.fromkeys(files))  # each file read once, in the order they come
            read = tuple(Luminaire.from_file(os.path.join(folder, name)) for name in names)
            luminaire = read[0] if len(read) == 1 else read  # several: a catalogue's mixed design
            if len(read) > 1:
                kind = torch.tensor([names.index(f) for f in files], dtype=torch.int64)
        missing = [k for k, p in enumerate(pwr) if math.isnan(p)]
        if missing and luminaire is None:
            raise TorchlightError(f"{path}: lights[{missing[0]}].power is missing; expected a number (the light's flux, "
                                  "lm; only a luminaire's light may leave it out, to emit its file's candela)")
        flux_of = lambda k: (luminaire[int(kind[k])] if kind is not None else luminaire).flux  # noqa: E731
        pwr = [flux_of(k) if math.isnan(p) else p for k, p in enumerate(pwr)]
        lights = cls.create(torch.tensor(pos, dtype=torch.float32).reshape(-1, 3),
                            torch.tensor(nrm, dtype=torch.float32).reshape(-1, 3),
                            torch.tensor(pwr, dtype=torch.float32), torch.tensor(siz, dtype=torch.float32),
                            votes=optional(votes, torch.float32, "votes"), plane=optional(plane, torch.int64, "plane"),
                            midair=optional(midair, torch.bool, "midair"), luminaire=luminaire, kind=kind)
        if any(a is not None for a in aim):  # an aim where given, the plane's first axis elsewhere
            default = lights.aims()
            given = torch.stack([torch.tensor(a, dtype=torch.float32) if a is not None else default[k]
                                 for k, a in enumerate(aim)])
            lights = replace(lights, aim=given)
        return lights

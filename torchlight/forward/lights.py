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
    """``L`` standard lights: small Lambertian squares of total power ``power`` facing ``normal``.

    Attributes:
        position: ``[L, 3]`` centre, metres.
        normal: ``[L, 3]`` unit emission normal (the normal of the plane the light sits on).
        power: ``[L]`` total emitted power Φ, W (or lm).
        size: ``[L]`` edge of the square emitter, metres (0 = point form).
        votes: ``[L]`` vote mass of the peak that found the light, or None.
        plane: ``[L]`` int64 plane the light was found on (-1 unknown), or None.
        midair: ``[L]`` bool, found on a mid-air plane, or None.
    """

    position: torch.Tensor
    normal: torch.Tensor
    power: torch.Tensor
    size: torch.Tensor
    votes: torch.Tensor | None = None
    plane: torch.Tensor | None = None
    midair: torch.Tensor | None = None

    def __post_init__(self):
        count = self.position.shape[0]
        if self.position.shape != (count, 3) or self.normal.shape != (count, 3):
            raise TorchlightError(f"lights: position and normal must be [L, 3], got {tuple(self.position.shape)} "
                                  f"and {tuple(self.normal.shape)}")
        for name in ("power", "size", "votes", "plane", "midair"):
            value = getattr(self, name)
            if value is not None and value.shape != (count,):
                raise TorchlightError(f"lights: {name} must have shape [{count}], got {tuple(value.shape)}")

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

    def to(self, device) -> "Lights":
        return replace(self, **{f.name: getattr(self, f.name).to(device) for f in fields(self)
                                if getattr(self, f.name) is not None})

    def subset(self, keep: torch.Tensor) -> "Lights":
        """The lights selected by ``keep`` (``[L]`` bool or indices)."""
        return replace(self, **{f.name: getattr(self, f.name)[keep] for f in fields(self)
                                if getattr(self, f.name) is not None})

    def with_size(self, size: float) -> "Lights":
        return replace(self, size=torch.full_like(self.power, float(size)))

    # -- lights.json ------------------------------------------------------------------------------------
    def to_json(self, path: str) -> None:
        """Writes ``{"lights": [{"position", "normal", "power", "size", ...optional}]}``."""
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
            entries.append(entry)
        tmp = f"{path}.tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump({"lights": entries}, f, indent=2)
            f.write("\n")
        os.replace(tmp, path)

    @classmethod
    def from_json(cls, path: str, default_size: float = DEFAULT_SIZE) -> "Lights":
        """Reads and validates a ``lights.json``; ``size`` defaults to ``default_size`` where absent."""
        try:
            with open(path, encoding="utf-8") as f:
                data = json.load(f)
        except FileNotFoundError:
            raise TorchlightError(f"{path}: lights file not found") from None
        except (OSError, UnicodeDecodeError) as error:
            raise TorchlightError(f"{path}: could not be read ({error})") from None
        except json.JSONDecodeError as error:
            raise TorchlightError(f"{path}: not valid JSON ({error})") from None
        return cls.from_dict(data, path, default_size)

    @classmethod
    def from_dict(cls, data, path: str, default_size: float = DEFAULT_SIZE) -> "Lights":
        """Validates parsed ``lights.json`` content (``path`` names it in messages)."""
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

        pos, nrm, pwr, siz, votes, plane, midair = [], [], [], [], [], [], []
        for k, entry in enumerate(data["lights"]):
            if not isinstance(entry, dict):
                raise TorchlightError(f"{path}: lights[{k}] is {type(entry).__name__}; expected an object")
            pos.append(vector(k, entry, "position"))
            n = vector(k, entry, "normal")
            if math.hypot(*n) < 1e-9:
                raise TorchlightError(f"{path}: lights[{k}].normal is zero; expected a direction")
            nrm.append(n)
            pwr.append(number(k, entry, "power", positive=True))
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
        count = len(pos)

        def optional(values, dtype, name):
            if not values:
                return None
            if len(values) != count:
                raise TorchlightError(f"{path}: '{name}' is given for some lights but not all")
            return torch.tensor(values, dtype=dtype)

        return cls.create(torch.tensor(pos, dtype=torch.float32).reshape(-1, 3),
                          torch.tensor(nrm, dtype=torch.float32).reshape(-1, 3),
                          torch.tensor(pwr, dtype=torch.float32), torch.tensor(siz, dtype=torch.float32),
                          votes=optional(votes, torch.float32, "votes"), plane=optional(plane, torch.int64, "plane"),
                          midair=optional(midair, torch.bool, "midair"))

"""The lights of a locate run while it works: where they are, how bright, and what each gives the points
it is judged on."""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from torchlight.forward.lights import Lights


@dataclass
class LightSet:
    """``L`` standard lights being placed, and their light at ``S`` points.

    Attributes:
        position: ``[L, 3]`` metres.
        plane: ``[L]`` int64 plane each stands on (it faces the plane's normal).
        scale: ``[L]`` its power over the standard power.
        strength: ``[L]`` votes of the peak that found it.
        contribution: ``[S, L]`` irradiance each gives the points at the standard power, W/m².
    """

    position: torch.Tensor
    plane: torch.Tensor
    scale: torch.Tensor
    strength: torch.Tensor
    contribution: torch.Tensor

    @classmethod
    def empty(cls, points: int, device) -> "LightSet":
        return cls(torch.zeros(0, 3, device=device), torch.zeros(0, dtype=torch.int64, device=device),
                   torch.zeros(0, device=device), torch.zeros(0, device=device), torch.zeros(points, 0, device=device))

    def __len__(self) -> int:
        return self.position.shape[0]

    def add(self, position: torch.Tensor, plane: torch.Tensor, strength: torch.Tensor, column: torch.Tensor,
            scale: float = 1.0) -> None:
        """Appends one light: ``position [3]``, ``plane`` and ``strength`` (0-d), ``column [S]`` its
        light at the standard power, ``scale`` its power over the standard."""
        self.position = torch.cat([self.position, position.reshape(1, 3)])
        self.plane = torch.cat([self.plane, plane.reshape(1)])
        self.strength = torch.cat([self.strength, strength.reshape(1).to(self.strength)])
        self.scale = torch.cat([self.scale, self.scale.new_tensor([scale])])
        self.contribution = torch.cat([self.contribution, column[:, None].to(self.contribution)], 1)

    def keep(self, mask: torch.Tensor) -> None:
        """Keeps the lights where ``mask [L]`` is True."""
        self.position, self.plane, self.strength = self.position[mask], self.plane[mask], self.strength[mask]
        self.scale, self.contribution = self.scale[mask], self.contribution[:, mask]

    def light_of(self, k: int) -> torch.Tensor:
        """``[S]`` what light k gives the points at its own power."""
        return self.scale[k] * self.contribution[:, k]

    def model(self) -> torch.Tensor:
        """``[S]`` all lights together."""
        return self.contribution @ self.scale

    def lights(self, scene, power: float, size: float, luminaire=None) -> Lights:
        """The set as :class:`Lights` of ``scale · power`` lm, squares of edge ``size`` m (or ``luminaire``s)."""
        return standard_lights(scene, self.position, self.plane, power * self.scale, size, votes=self.strength,
                               luminaire=luminaire)


def standard_lights(scene, position: torch.Tensor, plane: torch.Tensor, power, size: float,
                    votes: torch.Tensor | None = None, luminaire=None) -> Lights:
    """Standard lights at ``position [L, 3]`` on ``plane [L]``, facing the planes' normals: ``power`` lm
    (a number or ``[L]``), squares of edge ``size`` m, ``votes [L]`` (default 0). With a ``luminaire``
    (:class:`torchlight.forward.luminaire.Luminaire`) they are that luminaire, aimed as the vote op
    draws it: its axis the plane's normal, C = 0 along the plane's ``u``."""
    count = position.shape[0]
    power = torch.as_tensor(power, dtype=position.dtype, device=position.device).expand(count).clone()
    votes = torch.zeros(count, device=position.device) if votes is None else votes
    aim = None if luminaire is None else scene.planes.u[plane].to(position)
    return Lights(position=position, normal=scene.planes.normal[plane], power=power,
                  size=torch.full((count,), float(size), device=position.device), votes=votes, plane=plane,
                  midair=scene.planes.midair[plane], aim=aim, luminaire=luminaire)


def peak_intensity(luminaire=None) -> float:
    """The standard light's largest intensity per lumen, cd/lm: ``luminaire``'s, else a Lambertian
    square's 1/π."""
    return 1.0 / math.pi if luminaire is None else luminaire.peak

"""A target made by known lights: their direct light (with shadows) wherever it is asked for."""
from __future__ import annotations

from torchlight.fingerprint import fingerprint
from torchlight.forward.direct import irradiance
from torchlight.intent.target import Target


class SimulatedTarget(Target):
    """Target made by forward simulation of known lights (direct light, with shadows). The simulation at
    the last few point sets is kept: a round trip asks again at the same points (the runs of a benchmark,
    of a power sweep), and the known lights' light there is the test's input, not work of the inverse."""

    REMEMBERED = 4  # point sets whose simulation is kept

    def __init__(self, scene, lights, *, samples_per_side: int = 3):
        self.scene, self.lights, self.samples_per_side = scene, lights, samples_per_side
        self._known: dict = {}

    def at(self, points, normals):
        key = fingerprint(points, normals)
        if key not in self._known:
            if len(self._known) >= self.REMEMBERED:
                self._known.pop(next(iter(self._known)))
            self._known[key] = irradiance(points, normals, self.lights.to(points.device), scene=self.scene,
                                          samples_per_side=self.samples_per_side)
        return self._known[key].clone()

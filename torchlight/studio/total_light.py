"""The finished room's light in the studio, fast enough to follow every edit: each light's direct light
plus its interreflected light, all bounces, at the surfaces' reflectances (the mesh's, the class
defaults where it gives none: what ``torchlight locate`` reads a target as).

Interreflections are linear in the light (:class:`torchlight.forward.transport.Transport`): a light's
direct irradiance on the patches, times the patches' operator ``(1 - Gρ)⁻¹ Gρ`` (factored once), is the
indirect irradiance of every patch; the page's points read that patch map through one sparse matrix.
So an edit costs the changed lights' direct light on a few thousand patches and one triangular solve
each, kept per light as the direct columns are; the operator, the gather rays and the read are made once,
on the first request.
"""
from __future__ import annotations

import torch

from torchlight.studio.columns import ColumnCache

CACHED_LIGHTS = 96  # per-light patch columns kept (float64 [Q]: an office's is 20 kB)


class TotalLight:
    """The interreflected light at a workspace's points (``points``, ``normals`` ``[M, 3]``) of any lights.

    Attributes:
        transport: the scene's :class:`Transport` at its reflectances.
        read: ``[M, Q]`` sparse float64: the points' read of a patch map.
    """

    def __init__(self, scene, points: torch.Tensor, normals: torch.Tensor):
        from torchlight.forward.radiosity import make_gather
        from torchlight.forward.transport import Transport
        from torchlight.scene.reflectance import scene_reflectance

        self.scene = scene
        albedo, _ = scene_reflectance(scene)
        self.transport = Transport.of(scene, make_gather(scene, albedo))
        self.read = self.transport.reader(scene, points, normals)
        self.transport.factor()  # now, not at the first edit
        self._columns = ColumnCache(CACHED_LIGHTS)

    def indirect(self, lights, keys: list) -> torch.Tensor:
        """``[M]`` float64 the interreflected irradiance at the points of ``lights`` at their powers
        (``keys``: each light's cache key, as the workspace's direct columns use)."""
        first = {key: k for k, key in reversed(list(enumerate(keys)))}  # a light by its key

        def compute(missing):
            new = self._patch_indirect(_unit(lights, [first[key] for key in missing]))
            return [new[:, j] for j in range(len(missing))]

        columns = self._columns.get(keys, compute)
        patches = torch.zeros(self.read.shape[1], dtype=torch.float64)
        for power, column in zip(lights.power.tolist(), columns):
            patches += power * column
        return self.read @ patches

    def _patch_indirect(self, unit) -> torch.Tensor:
        """``[Q, L]`` every patch's indirect irradiance, all bounces, per lm of each of ``unit``."""
        return self.transport.indirect_of_direct(self.transport.patch_direct(self.scene, unit))


def _unit(lights, index: list):
    """The lights at ``index`` at 1 lm each."""
    from dataclasses import replace

    chosen = lights.subset(torch.tensor(index, dtype=torch.int64))
    return replace(chosen, power=torch.ones_like(chosen.power))

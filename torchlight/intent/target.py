"""The target: what is wanted on the scene's surfaces, looked up anywhere on them as an :class:`Intent`
(the kinds: :mod:`torchlight.intent.targets`, paint specs :mod:`torchlight.intent.paint`, a simulation
of known lights :mod:`torchlight.forward.simulated`, :class:`torchlight.forward.radiosity.Simulation`)."""
from __future__ import annotations

import torch

from torchlight.intent.intent import Intent


class Target:
    """What is wanted on the scene's surfaces. Subclasses give :meth:`intent_at` (or just :meth:`at`
    for a target painted everywhere with exact levels)."""

    def intent_at(self, points: torch.Tensor, normals: torch.Tensor) -> Intent:
        """The intent at surface points ``[N, 3]`` with unit normals ``[N, 3]``."""
        return Intent.exact(self.at(points, normals))

    def at(self, points: torch.Tensor, normals: torch.Tensor) -> torch.Tensor:
        """Irradiance asked at surface points ``[N, 3]`` with normals ``[N, 3]``: ``[N]`` W/m², each
        point's vote level (:attr:`Intent.vote_level`: 0 where nothing or only darkness is asked)."""
        return self.intent_at(points, normals).vote_level

    def intent_at_texels(self, scene, index: torch.Tensor | None = None) -> Intent:
        """The intent at the covered atlas texels, in the order of ``scene.texel_points()`` (those
        selected by ``index [N]`` if given)."""
        _, centre, normal = scene.texel_points()
        if index is not None:
            centre, normal = centre[index], normal[index]
        return self.intent_at(centre, normal).to(centre.device)

    def texel_intent(self, scene) -> Intent:
        """:meth:`intent_at_texels` at every covered texel, looked up once per scene atlas and kept (a
        scene's atlas is new when its planes change): a run's fit points
        (:func:`torchlight.inverse.sampling.texel_points`) then take theirs from it, and its report and
        :meth:`at_texels` (the interreflection loop's first estimate) read all of them."""
        kept = self.kept_texel_intent(scene)
        if kept is None:
            kept = self.intent_at_texels(scene)
            self._texel_intent = (scene.atlas, kept)
        return kept

    def kept_texel_intent(self, scene) -> Intent | None:
        """What :meth:`texel_intent` kept for ``scene``'s atlas, or None where it was not asked for."""
        kept = self.__dict__.get("_texel_intent")
        return kept[1] if kept is not None and kept[0] is scene.atlas else None

    def at_texels(self, scene) -> torch.Tensor:
        """:meth:`at` at every covered atlas texel centre: ``[H, W]`` (0 outside the mask)."""
        rc, centre, _ = scene.texel_points()
        out = torch.zeros(scene.atlas.size, device=centre.device)
        out[rc[:, 0], rc[:, 1]] = self.texel_intent(scene).vote_level.to(out)
        return out

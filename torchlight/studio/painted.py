"""What the studio's page painted, as the target ``locate`` and the report get: levels and bounds per
mesh face, and the names of the paint spec's rules where a loaded spec painted the faces."""
from __future__ import annotations

import torch

from torchlight.intent.report import regions_of
from torchlight.intent.targets import FaceTarget
from torchlight.scene.lookup import texel_faces
from torchlight.studio.messages import Paint


class PaintedFaces(FaceTarget):
    """A :class:`FaceTarget` whose report regions keep a loaded spec's rule names: a face painted by a
    rule is in that rule's region; the faces painted on the page are grouped by what is painted on them
    and named by it (as the report names any other target's).

    Args:
        scene: the scene whose mesh faces (``F``) the paint covers; paint: the page's :class:`Paint`.
    """

    def __init__(self, scene, paint: Paint, where: str = "paint message"):
        super().__init__(scene, paint.level, lower=paint.lower, upper=paint.upper, where=where)
        painted = self.intent.painted
        region = torch.as_tensor(paint.region, dtype=torch.int64).clone()
        named = painted & (region >= 0)
        # The rest: grouped by what is painted, after the spec's names.
        rest, rest_names = regions_of(self.intent.subset(~named))
        region[~named] = torch.where(rest >= 0, rest + len(paint.names), torch.full_like(rest, -1))
        self.face_region = region  # [F] int64: the region of each face, -1 unpainted
        self._names = list(paint.names) + rest_names

    def regions_at_texels(self, index: torch.Tensor | None = None) -> torch.Tensor:
        """``[N]`` int64 the region of each covered texel (order of ``scene.texel_points()``), -1 where none."""
        face, _ = texel_faces(self.scene)
        if index is not None:
            face = face[index.cpu()]
        return self.face_region[face]

    @property
    def region_names(self) -> list[str]:
        return self._names

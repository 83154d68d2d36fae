"""What a locate run works on: the painted vote points, the painted points its fit is judged on, and
the mount (:class:`Problem`, made by :func:`prepare`; shared by the runs of a power sweep and of the
interreflection loop)."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

from torchlight.errors import TorchlightError
from torchlight.intent.requirements import PointRequirements
from torchlight.intent.targets import SampleTarget
from torchlight.inverse.mounts import Mount, make_mount
from torchlight.inverse.params import LocateParams
from torchlight.inverse.sampling import (VotePoints, sample_fit_points, samples_dense_enough, texel_points,
                                         vote_points, vote_points_at_samples)
from torchlight.progress import checkpoint


@dataclass
class Problem:
    """What one locate run works on: the painted points and the mount (shared by the runs of a power
    sweep and of the interreflection loop).

    Attributes:
        votes: painted vote points; fit: painted texels the fit is judged on; mount: the :class:`Mount`.
        exact: every vote point painted with a level and nothing else (a target made by known lights,
            which a setup can meet to the forward model's accuracy), not a painted intent.
        timings: seconds of sampling and the target lookup.
    """

    votes: VotePoints
    fit: VotePoints
    mount: Mount
    exact: bool = True
    timings: dict = field(default_factory=dict)
    requirements: object = None  # points -> PointRequirements there: a spec's requirements, or None

    def requirements_at(self, points: VotePoints) -> PointRequirements | None:
        """The target's requirements judged at ``points`` (their regions looked up), or None."""
        return None if self.requirements is None else self.requirements(points)

    def on(self, which: str) -> VotePoints:
        """The points ``"votes"`` or ``"fit"``."""
        return self.votes if which == "votes" else self.fit


def prepare(scene, target, *, density: float = LocateParams.density, seed: int = LocateParams.seed, mounts=None,
            fit_points: int = LocateParams.fit_points, vote_points_: VotePoints | None = None) -> Problem:
    """The painted vote points, the painted fit texels and the mount of a run.

    Raises:
        TorchlightError: nothing is painted, or the mount holds no surface.
    """
    checkpoint("sampling")
    timings = {}
    points = vote_points_ if vote_points_ is not None else sample_vote_points(scene, target, density, seed, timings)
    timings.setdefault("sampling", 0.0)
    timings.setdefault("target lookup", 0.0)
    t = time.perf_counter()
    exact = points.intent.is_exact
    if exact and vote_points_ is None and at_samples(scene, target, density):
        # Votes at a grid's painted samples say nothing of where it does not reach: exact only where it
        # paints every texel, as votes over every surface would have told.
        exact = bool(target.texel_intent(scene).painted.all())
    fit = fit_points_of(scene, target, fit_points)
    timings["target lookup"] += time.perf_counter() - t
    votes = points.painted()
    if len(votes) == 0 or len(fit) == 0:
        raise TorchlightError("the target paints nothing: every point is unpainted (give levels or bounds somewhere)")
    t = time.perf_counter()
    mount = mounts if isinstance(mounts, Mount) else make_mount(scene, mounts)
    timings["mount"] = time.perf_counter() - t
    return Problem(votes=votes, fit=fit, mount=mount, exact=exact, timings=timings,
                   requirements=requirements_of(target))


def requirements_of(target):
    """``points -> PointRequirements`` for a target with requirements (a paint spec's ``mean_min`` and
    ``uniformity``), else None."""
    requirements = getattr(target, "requirements", None)
    if not requirements or not hasattr(target, "regions_at"):
        return None
    names = [rule.name for rule in target.rules]
    return lambda points: PointRequirements.of(requirements, names, target.regions_at(points.position, points.normal))


def fit_points_of(scene, target, max_points: int) -> VotePoints:
    """The painted points a run's fit is judged on: a samples target's own samples (a calculation grid is
    judged where it was computed), else the painted texels."""
    if isinstance(target, SampleTarget):
        return sample_fit_points(scene, target, max_points=max_points)
    return texel_points(scene, target, max_points=max_points, painted_only=True)


def at_samples(scene, target, density: float) -> bool:
    """Whether a run votes at the target's own samples: a calculation grid at least ``density`` per m²."""
    return isinstance(target, SampleTarget) and samples_dense_enough(scene, target, density)


def sample_vote_points(scene, target, density: float, seed: int, timings: dict | None = None) -> VotePoints:
    """Poisson-disc vote points (``density`` per m²) carrying the intent: a calculation grid's own samples
    where it is that dense (:func:`torchlight.inverse.sampling.vote_points_at_samples`, painted ones),
    else points over every surface with the intent looked up at each (all of them, unpainted ones too:
    :func:`torchlight.inverse.sampling.vote_points`); stage seconds into ``timings``."""
    if at_samples(scene, target, density):
        timings = {} if timings is None else timings
        t = time.perf_counter()
        points = vote_points_at_samples(scene, target, density=density, seed=seed)
        timings["sampling"] = time.perf_counter() - t
        return points
    return vote_points(scene, target, density=density, seed=seed, timings=timings)

"""Found lights matched one-to-one to the true ones (the Hungarian method on their distances): the one
definition of recall, precision and the matched lights' errors that the tests and the benchmark scripts
use (scipy is a test dependency)."""
import numpy as np
import torch
from scipy.optimize import linear_sum_assignment


def pairs(a: torch.Tensor, b: torch.Tensor) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pairing of positions ``a [N, 3]`` with ``b [M, 3]``, one to one, of least total distance: the
    indices into ``a``, into ``b`` and the pairs' distances (m), ``min(N, M)`` each."""
    d = torch.cdist(a.double(), b.double()).numpy()
    rows, cols = linear_sum_assignment(d)
    return rows, cols, d[rows, cols]


def match(truth, found, radius: float = 0.15):
    """Lights ``found`` paired with ``truth`` (:func:`pairs`), a pair within ``radius`` m a hit: recall,
    precision, and the hits' distances (m)."""
    _, _, distance = pairs(truth.position, found.position)
    hits = distance <= radius
    return hits.sum() / len(truth), hits.sum() / max(1, len(found)), distance[hits]


def power_errors(truth, found, radius: float = 0.15) -> np.ndarray:
    """The relative power errors ``|found / true - 1|`` of the hits of :func:`match`."""
    rows, cols, distance = pairs(truth.position, found.position)
    hits = distance <= radius
    return np.abs(found.power[cols[hits]].numpy() / truth.power[rows[hits]].numpy() - 1)

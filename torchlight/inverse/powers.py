"""Light powers: fitting each light's own power, and choosing the standard power when none is given.

Irradiance is linear in power, so once lights are placed their powers are a small non-negative least
squares problem: the target ``t [S]`` against the columns ``C [S, L]`` of each light's irradiance at the
standard power, ``min ||C α - t||, α >= 0``; light k then has power ``α_k Φ``.
"""
from __future__ import annotations

import numpy as np
import torch


def nonnegative_least_squares(columns: torch.Tensor, target: torch.Tensor, upper: float | None = None) -> torch.Tensor:
    """``α [L] >= 0`` minimising ``||columns @ α - target||`` (``columns [S, L]``, ``target [S]``), and with
    ``upper`` at most that: those the fit puts above it are held there and the rest fitted again.

    Lawson–Hanson active set on the normal equations (L is small: the lights), float64.
    """
    C = columns.double().cpu().numpy()
    t = target.double().cpu().numpy()
    x = np.zeros(C.shape[1])
    held = np.zeros(C.shape[1], dtype=bool)
    while True:
        free = ~held
        x[free] = _lawson_hanson(C[:, free], t - C[:, held] @ x[held])
        over = free & (x > upper) if upper is not None else np.zeros_like(held)
        if not over.any():
            break
        held |= over
        x[held] = upper
    return torch.as_tensor(x, dtype=columns.dtype, device=columns.device)


def _lawson_hanson(C: np.ndarray, t: np.ndarray) -> np.ndarray:
    gram, rhs = C.T @ C, C.T @ t
    count = len(rhs)
    x = np.zeros(count)
    passive = np.zeros(count, dtype=bool)
    tolerance = 1e-12 * max(1.0, float(np.abs(rhs).max(initial=0.0)))
    for _ in range(3 * count + 1):
        gradient = rhs - gram @ x  # -(d/dα) of half the squared error
        free = ~passive & (gradient > tolerance)
        if not free.any():
            break
        passive[np.argmax(np.where(free, gradient, -np.inf))] = True
        while True:  # solve on the passive set; step back to the boundary while a component goes <= 0
            z = np.zeros(count)
            idx = np.flatnonzero(passive)
            z[idx] = np.linalg.lstsq(gram[np.ix_(idx, idx)], rhs[idx], rcond=None)[0]
            if (z[idx] > 0).all():
                x = z
                break
            bad = idx[z[idx] <= 0]
            step = np.min(x[bad] / np.maximum(x[bad] - z[bad], 1e-300))
            x = x + step * (z - x)
            passive &= x > tolerance
    return x

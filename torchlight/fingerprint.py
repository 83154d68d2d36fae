"""Telling tensors apart by their contents, for the few results kept between calls (a simulation of
known lights at the same points, the light of the same lights at the same points)."""
from __future__ import annotations

import hashlib

import torch


def fingerprint(*tensors: torch.Tensor | None) -> str:
    """A key that tells sets of tensors apart by their contents: shape, dtype and a hash of the bytes
    (None counts as itself)."""
    digest = hashlib.blake2b(digest_size=16)
    for t in tensors:
        if t is None:
            digest.update(b"none")
            continue
        digest.update(str((tuple(t.shape), t.dtype)).encode())
        digest.update(t.detach().cpu().contiguous().numpy().tobytes())
    return digest.hexdigest()

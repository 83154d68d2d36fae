"""Rows that repeat: ``np.unique(rows, axis=0, return_inverse=True)``, faster.

NumPy sorts rows as structured records, one field comparison at a time: on a building's mesh (a few
hundred thousand corners or edges) that was about a third of a second of every scene build. Here each
column is ranked on its own (a plain 1-D sort) and the ranks are combined into one integer per row in
the same lexicographic order (renumbered densely before they would overflow), so one more 1-D sort
gives the same answer, index for index.
"""
from __future__ import annotations

import numpy as np


def unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of ``rows [N, C]`` in lexicographic order ``[U, C]`` and each row's index among
    them ``[N]``: what ``np.unique(rows, axis=0, return_inverse=True)`` returns."""
    rows = np.asarray(rows)
    if rows.ndim != 2 or len(rows) == 0 or rows.dtype.kind not in "iuf" \
            or (rows.dtype.kind == "f" and bool(np.isnan(rows).any())):  # NaN rows: as NumPy orders them
        unique, inverse = np.unique(rows, axis=0, return_inverse=True)
        return unique, inverse.reshape(-1)
    key = np.zeros(len(rows), dtype=np.int64)
    span = 1  # key < span
    for column in rows.T:
        values, rank = np.unique(column, return_inverse=True)
        if span * len(values) >= 1 << 62:  # would overflow: number the rows' keys so far densely (same order)
            distinct, key = np.unique(key, return_inverse=True)
            key, span = key.reshape(-1), len(distinct)
        key = key * len(values) + rank.reshape(-1)
        span *= len(values)
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    return rows[first], inverse.reshape(-1)

"""Per-column reductions of narrow (N, k) arrays (points, pixel coordinates), column by column.

NumPy 1.26 reduces along axis 0 of an (N, 2) or (N, 3) array 6-10 times slower than it reduces
each column on its own (its inner loop runs over the k columns, once per row), and perception
takes such minima, maxima and means of every part and plane. The minima and maxima are exactly
those of ``a.min(axis=0)``; the means are pairwise sums, as ``np.mean`` of a column (within a few
ulp of ``a.mean(axis=0)``, which sums row after row).
"""

from __future__ import annotations

import numpy as np


def col_min(a: np.ndarray) -> np.ndarray:
    """``a.min(axis=0)`` of an (N >= 1, k) array, as a (k,) array."""
    return np.array([a[:, j].min() for j in range(a.shape[1])], dtype=a.dtype)


def col_max(a: np.ndarray) -> np.ndarray:
    """``a.max(axis=0)`` of an (N >= 1, k) array, as a (k,) array."""
    return np.array([a[:, j].max() for j in range(a.shape[1])], dtype=a.dtype)


def col_mean(a: np.ndarray) -> np.ndarray:
    """The mean (k,) float64 of each column of an (N >= 1, k) array."""
    return np.array([a[:, j].mean() for j in range(a.shape[1])], dtype=np.float64)


def row_norms(a: np.ndarray) -> np.ndarray:
    """The Euclidean norm (N,) of each row of an (N, k) array, as ``np.linalg.norm(a, axis=1)``
    (the squares summed in column order), from whole columns."""
    total = a[:, 0] * a[:, 0]
    for j in range(1, a.shape[1]):
        total += a[:, j] * a[:, j]
    return np.sqrt(total)

"""Point clouds: float arrays of shape (N, 3) in the ``map`` frame (metres, z up)."""

from __future__ import annotations

import numpy as np

from base_placement.core.errors import InvalidInputError


def as_cloud(points: np.ndarray, *, name: str = "cloud") -> np.ndarray:
    """Validate an (N, 3) array and return it as float64 (no copy if already float64)."""
    arr = np.asarray(points)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InvalidInputError(f"{name} must be an N x 3 array of points, got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.number):
        raise InvalidInputError(f"{name} must hold numbers, got dtype {arr.dtype}")
    return arr.astype(np.float64, copy=False)


def drop_non_finite(points: np.ndarray, *, name: str = "cloud") -> tuple[np.ndarray, int]:
    """Remove rows holding NaN or inf. Returns ``(finite_points, number_dropped)``."""
    arr = as_cloud(points, name=name)
    finite = np.isfinite(arr).all(axis=1)
    dropped = int(arr.shape[0] - finite.sum())
    return (arr if dropped == 0 else arr[finite]), dropped


def count_non_finite_rows(points: np.ndarray) -> int:
    """Number of rows of an (N, 3) float array holding NaN or inf.

    Fast path: one sum over the whole array; only if that is not finite (a NaN/inf, or an
    overflow of huge finite values) are the rows checked one by one.
    """
    if points.size == 0:
        return 0
    with np.errstate(over="ignore", invalid="ignore"):
        if np.isfinite(points.sum()):
            return 0
    return int(points.shape[0] - np.isfinite(points).all(axis=1).sum())


def transform_points(points: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Apply a 4x4 rigid transform to (N, 3) points: ``R p + t``."""
    T = np.asarray(T, dtype=np.float64)
    return points @ T[:3, :3].T + T[:3, 3]

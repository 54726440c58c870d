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


def remove_sparse_points(points: np.ndarray, *, radius: float = 0.02, min_neighbours: int = 6,
                         centre: np.ndarray | None = None, keep_within: float | None = None
                         ) -> tuple[np.ndarray, int]:
    """Drop isolated points: flying pixels and stray returns, before planning on a sensor cloud.

    Depth sensors put *flying pixels* at depth discontinuities, depths between the foreground and
    the background scattered along the viewing rays, which land where a robot would stand beside
    a table. They are sparse in 3D, while real surfaces, however noisy, are dense. A point is kept
    when at least ``min_neighbours`` other points share the 3 x 3 x 3 block of ``radius``-sized
    voxels around its own voxel. That block contains the ball of ``radius`` around the point, so
    every point that radius outlier removal (e.g. Open3D's) would keep is kept; one hash pass and
    27 sorted lookups, about 20x faster than a KD-tree radius search on a head-camera frame.

    With ``centre`` (x, y[, z]) and ``keep_within`` (metres), only points within that horizontal
    distance of the centre are kept and filtered (e.g. the planner's neighbourhood of an object,
    :func:`base_placement.core.regions.influence_radius`). Returns ``(kept points (M, 3), number
    removed as sparse)``; non-finite rows are dropped and not counted. Map frame, metres.
    """
    if not (np.isfinite(radius) and radius > 0):
        raise InvalidInputError(f"radius must be a positive distance in metres, got {radius!r}")
    if isinstance(min_neighbours, bool) or int(min_neighbours) != min_neighbours or min_neighbours < 0:
        raise InvalidInputError(f"min_neighbours must be a non-negative integer, got {min_neighbours!r}")
    pts, _ = drop_non_finite(points)
    if centre is not None and keep_within is not None:
        c = np.asarray(centre, dtype=np.float64).reshape(-1)[:2]
        d = pts[:, :2] - c
        pts = pts[d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= keep_within * keep_within]
    if len(pts) == 0 or min_neighbours == 0:
        return pts, 0
    keys = np.floor(pts / radius).astype(np.int64)
    keys -= keys.min(axis=0) - 1                      # >= 1: every neighbour key stays >= 0
    dims = keys.max(axis=0) + 2
    if float(dims[0]) * float(dims[1]) * float(dims[2]) >= 2.0**62:
        raise InvalidInputError(f"cloud spans too many {radius} m voxels to filter; crop it first")
    linear = (keys[:, 0] * dims[1] + keys[:, 1]) * dims[2] + keys[:, 2]
    voxels, inverse, counts = np.unique(linear, return_inverse=True, return_counts=True)
    block = np.zeros(len(voxels), dtype=np.int64)
    for dx in (-1, 0, 1):  # 27 neighbour offsets, each vectorised over all voxels
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                neighbour = voxels + (dx * dims[1] + dy) * dims[2] + dz
                j = np.minimum(np.searchsorted(voxels, neighbour), len(voxels) - 1)
                block += np.where(voxels[j] == neighbour, counts[j], 0)
    keep = block[inverse] - 1 >= min_neighbours
    return pts[keep], int(len(pts) - keep.sum())

"""Cloud points against oriented boxes: the points of a dense cloud binned into cubes
(:func:`voxel_centroids`) and the points in any of each stand point's boxes
(:func:`points_in_boxes`, boxes as :class:`~base_placement.core.swept.SweptBoxes`). Map frame,
metres."""

from __future__ import annotations

import numpy as np

from base_placement.core.swept import SweptBoxes

#: :func:`voxel_centroids` counts points in a dense array of cubes (one linear index per point,
#: no sort) while the points' bounding box holds at most this many cubes ...
MAX_DENSE_CUBES = 1 << 21
#: ... and at most this many cubes per point (beyond, sorting the few points' keys is cheaper).
DENSE_CUBES_PER_POINT = 8


def voxel_centroids(points: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Bin ``points`` (N, 3) into cubes of ``size`` metres: each occupied cube's centroid (M, 3)
    and how many points it holds (M,). A dense cloud shrinks by the points per cube."""
    pts = np.asarray(points, float).reshape(-1, 3)
    if len(pts) == 0:
        return pts, np.zeros(0, dtype=np.int64)
    low = [pts[:, c].min() for c in range(3)]  # column by column: ~20x faster than along axis 0
    cols = [((pts[:, c] - low[c]) * (1.0 / size)).astype(np.int64) for c in range(3)]
    spans = [int(c.max()) + 1 for c in cols]
    key = (cols[0] * spans[1] + cols[1]) * spans[2] + cols[2]
    cubes = spans[0] * spans[1] * spans[2]
    if cubes > min(MAX_DENSE_CUBES, DENSE_CUBES_PER_POINT * len(pts)):  # sparse: sort the keys
        _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
        centroids = np.stack([np.bincount(inverse, weights=pts[:, c]) for c in range(3)], axis=1)
        return centroids / counts[:, None], counts
    # cubes in ascending key order (as np.unique orders them); each sum adds in the points' order
    counts = np.bincount(key, minlength=cubes)
    occupied = np.flatnonzero(counts > 0)
    centroids = np.stack([np.bincount(key, weights=pts[:, c], minlength=cubes)[occupied]
                          for c in range(3)], axis=1)
    counts = counts[occupied]
    return centroids / counts[:, None], counts


def points_in_boxes(points: np.ndarray, boxes: SweptBoxes, weights: np.ndarray | None = None) -> np.ndarray:
    """Per stand point, how many of ``points`` (N, 3) lie in any of its boxes: (T,) int.

    ``boxes`` has shape (T, B, ...); each point is counted once per stand point however many of
    its boxes hold it, ``weights`` (N,) times (e.g. the point counts of :func:`voxel_centroids`).
    Vectorised over points and boxes (memory T x B x 3 x N booleans, so callers hand in the
    points of one direction's lane at a time).
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    if len(pts) == 0 or boxes.centre.size == 0:
        return np.zeros(boxes.centre.shape[0], dtype=np.int64)
    t, b = boxes.centre.shape[:2]
    axes = boxes.axes.reshape(t * b * 3, 3)
    offset = np.einsum("tbkc,tbc->tbk", boxes.axes, boxes.centre).reshape(-1, 1)
    local = axes @ pts.T                                                # (T B 3, N), one GEMM
    local -= offset
    np.abs(local, out=local)
    within = (local <= boxes.half.reshape(-1, 1)).reshape(t, b, 3, len(pts))
    inside = np.logical_or.reduce(within[:, :, 0] & within[:, :, 1] & within[:, :, 2], axis=1)  # (T, N)
    if weights is None:
        return np.count_nonzero(inside, axis=-1)
    return np.where(inside, np.asarray(weights, np.int64), 0).sum(axis=1)

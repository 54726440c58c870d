"""Merging the parts of one object: pieces that detection's image connectivity split apart (a
top face cut off from its front at a grazing view, a handle or a cap beyond a depth jump, a face
split by a hole) are joined again when they lie on top of one another in the top view or touch
in 3D. Distinct objects stand apart on the table, so neither rule joins two of them.

Parts are given as integer labels (N,) over candidate points; each function returns new labels.
Map frame, metres.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

OVERLAP_SHARE = 0.3
GAP_PX = 3.0
STACKED_SHARE = 0.3

def merge_overlapping(labels: np.ndarray, xy: np.ndarray, h: np.ndarray, cell: float = 0.01) -> np.ndarray:
    """Merge components that overlap in the top view (map xy (N, 2), heights ``h`` (N,) above
    the plane): their footprints share at least ``OVERLAP_SHARE`` of the smaller one's
    ``cell``-sized grid cells (a top face cut off from its side wall at a grazing view, a cap or
    a lid beyond a depth jump: two solid objects cannot stand in the same place), or their height
    ranges do not overlap and they share at least ``STACKED_SHARE`` of the upper one's cells (one
    lies on top of the other). Side-by-side objects share at most the cells along where they
    touch, and stay apart."""
    n = int(labels.max()) + 1 if len(labels) else 0
    if n < 2:
        return labels
    lo = ndimage.minimum(h, labels, np.arange(n))
    hi = ndimage.maximum(h, labels, np.arange(n))
    key = np.floor(xy / cell).astype(np.int64)
    key = (key[:, 0] << 32) + (key[:, 1] & 0xFFFFFFFF)
    pairs = np.unique(np.stack([key, labels], axis=1), axis=0)
    cells = np.bincount(pairs[:, 1], minlength=n)
    same = pairs[1:, 0] == pairs[:-1, 0]
    a, b = pairs[:-1, 1][same], pairs[1:, 1][same]
    if len(a) == 0:
        return labels
    shared = np.unique(np.stack([a, b], axis=1), axis=0, return_counts=True)
    (a, b), count = shared[0].T, shared[1]
    upper = np.where(lo[a] >= lo[b], a, b)
    stacked = (((np.minimum(hi[a], hi[b]) <= np.maximum(lo[a], lo[b]) + 0.005)
                & (count >= STACKED_SHARE * cells[upper]))
               | (count >= OVERLAP_SHARE * np.minimum(cells[a], cells[b])))
    graph = coo_matrix((np.ones(int(stacked.sum())), (a[stacked], b[stacked])), shape=(n, n))
    return connected_components(graph, directed=False)[1][labels]


def merge_touching(labels: np.ndarray, points: np.ndarray, core: np.ndarray, gap: float,
                   eye: np.ndarray, focal: float) -> np.ndarray:
    """Merge components whose core points come within ``max(gap, GAP_PX pixels)`` (m, a pixel's
    footprint at the farther part's range from the camera at ``eye`` (3,), focal length
    ``focal`` px) of each other in 3D: the pieces of one object that a depth jump, a grazing
    face or a hole split in the image (a handle, a cap beyond its edge pixels). Distinct objects
    stand further apart; grown edge pixels, which may be flying pixels, do not count."""
    n = int(labels.max()) + 1 if len(labels) else 0
    if n < 2:
        return labels
    labels_core = labels[core]
    order = np.argsort(labels_core, kind="stable")
    parts = np.split(points[core][order], np.cumsum(np.bincount(labels_core, minlength=n))[:-1])
    empty = np.array([len(p) == 0 for p in parts])
    far = np.full(3, np.inf)
    lo = np.array([p.min(axis=0) if len(p) else far for p in parts])
    hi = np.array([p.max(axis=0) if len(p) else -far for p in parts])
    trees = [cKDTree(p) if len(p) else None for p in parts]
    reach = np.array([max(gap, GAP_PX * float(np.median(np.linalg.norm(p - eye, axis=1))) / focal)
                      if len(p) else gap for p in parts])
    a_idx, b_idx = [], []
    for a in range(n):  # a loop over components (a few dozen at most), not over points
        for b in range(a + 1, n):
            g = max(reach[a], reach[b])
            if empty[a] or empty[b] or np.any(lo[a] - hi[b] > g) or np.any(lo[b] - hi[a] > g):
                continue
            small, big = (a, b) if len(parts[a]) <= len(parts[b]) else (b, a)
            d, _ = trees[big].query(parts[small], distance_upper_bound=g)
            if np.isfinite(d).any():
                a_idx.append(a)
                b_idx.append(b)
    if not a_idx:
        return labels
    graph = coo_matrix((np.ones(len(a_idx)), (a_idx, b_idx)), shape=(n, n))
    return connected_components(graph, directed=False)[1][labels]

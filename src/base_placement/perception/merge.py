"""Merging the parts of one object: pieces that detection's image connectivity split apart (a
top face cut off from its front at a grazing view, a handle or a cap beyond a depth jump, a face
split by a hole) are joined again when they lie on top of one another in the top view or touch
in 3D. Distinct objects stand apart on the table, so neither rule joins two of them.

Parts are given as integer labels (N,) over candidate points; each function returns new labels.
Map frame, metres.
"""

from __future__ import annotations

import numpy as np
from base_placement.perception.columns import col_max, col_min, row_norms
from base_placement.perception.components import graph_components

OVERLAP_SHARE = 0.5
GAP_PX = 3.0
STACKED_SHARE = 0.3
#: A held part (a handle, a spout: its lowest points stand clear of the plane, nothing nearer
#: hides its foot) joins a standing part it comes within HOLD_M + HOLD_PX pixels of: the room a
#: handle leaves for the fingers, and the pixels a sensor loses at the two depth edges between.
HOLD_M = 0.035
HOLD_PX = 4.0
#: ... and whose foot stands at least this much (m) higher than the holder's.
FOOT_STEP = 0.01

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
    lo = np.full(n, np.inf)
    hi = np.full(n, -np.inf)
    np.minimum.at(lo, labels, h)
    np.maximum.at(hi, labels, h)
    ij = np.floor(xy / cell).astype(np.int64)
    ij -= col_min(ij)
    key = ij[:, 0] * (int(ij[:, 1].max()) + 1) + ij[:, 1]
    pairs = np.unique(key * n + labels)  # one entry per (cell, part), sorted by cell
    cell_of, part = np.divmod(pairs, n)
    cells = np.bincount(part, minlength=n)
    same = cell_of[1:] == cell_of[:-1]
    a, b = part[:-1][same], part[1:][same]
    if len(a) == 0:
        return labels
    shared, count = np.unique(a * n + b, return_counts=True)
    a, b = np.divmod(shared, n)
    upper = np.where(lo[a] >= lo[b], a, b)
    stacked = (((np.minimum(hi[a], hi[b]) <= np.maximum(lo[a], lo[b]) + 0.005)
                & (count >= STACKED_SHARE * cells[upper]))
               | (count >= OVERLAP_SHARE * np.minimum(cells[a], cells[b])))
    return graph_components(n, a[stacked], b[stacked])[labels]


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
    pts = points[core]
    if len(pts) == 0:
        return labels
    eye = np.asarray(eye, dtype=np.float64)
    count = np.bincount(labels_core, minlength=n)
    rng = np.bincount(labels_core, row_norms(pts - eye), minlength=n) / np.maximum(count, 1)
    reach = np.maximum(gap, GAP_PX * rng / focal)
    # each part's core points, a slice of them sorted by part (not a pass over all per pair)
    order = np.argsort(labels_core, kind="stable")
    by_part = pts[order]
    bounds = np.r_[0, np.cumsum(count)]
    # candidate pairs: parts whose boxes, grown by the pair's reach, overlap (a few hundred
    # parts at most: all pairs at once); only those are compared point by point
    has = np.flatnonzero(count > 0)
    lo = np.minimum.reduceat(by_part, bounds[has], axis=0)
    hi = np.maximum.reduceat(by_part, bounds[has], axis=0)
    a, b = np.triu_indices(len(has), k=1)
    g = np.maximum(reach[has[a]], reach[has[b]])[:, None]
    near = np.all((lo[a] - g <= hi[b]) & (lo[b] - g <= hi[a]), axis=1)
    pairs = np.stack([has[a[near]], has[b[near]]], axis=1)
    close = [_within(by_part[bounds[pa]:bounds[pa + 1]], by_part[bounds[pb]:bounds[pb + 1]],
                     max(reach[pa], reach[pb]))
             for pa, pb in pairs]  # a loop over candidate pairs of parts, vectorised over points
    pairs = pairs[np.array(close, dtype=bool)]
    if len(pairs) == 0:
        return labels
    return graph_components(n, pairs[:, 0], pairs[:, 1])[labels]


def merge_held(labels: np.ndarray, points: np.ndarray, core: np.ndarray, foot: np.ndarray,
               min_foot: float, eye: np.ndarray, focal: float) -> np.ndarray:
    """Join every *held* part to the part that holds it. ``foot`` (n,) per label is the height
    (m) above the plane of the part's lowest points, NaN where its foot may be hidden (see
    :func:`~.detect._feet`). A part whose foot stands ``min_foot`` or more above the plane does
    not stand on it: something holds it up (a handle, a spout). It joins the largest part with
    more core points, whose foot is at least ``FOOT_STEP`` lower, whose core points come within
    ``HOLD_M + HOLD_PX pixels`` (a pixel's footprint at the held part's range from the camera at
    ``eye`` (3,), ``focal`` px) of its own in 3D: a handle's grip stands a finger's room off its
    body's wall, and the bars that join them are seen edge-on or lost with the pixels at the depth
    edges between. Parts that both stand on the plane are never joined by this rule: two objects
    standing close stay two."""
    n = int(labels.max()) + 1 if len(labels) else 0
    foot = np.asarray(foot, dtype=np.float64)
    held = np.flatnonzero(np.nan_to_num(foot, nan=-np.inf) >= min_foot)
    if n < 2 or len(held) == 0:
        return labels
    labels_core = labels[core]
    pts = points[core]
    count = np.bincount(labels_core, minlength=n)
    order = np.argsort(labels_core, kind="stable")
    by_part = pts[order]
    bounds = np.r_[0, np.cumsum(count)]
    eye = np.asarray(eye, dtype=np.float64)
    rng = np.bincount(labels_core, row_norms(pts - eye), minlength=n) / np.maximum(count, 1)
    low = np.nan_to_num(foot, nan=0.0)  # a part whose foot may be hidden can hold
    by_size = np.argsort(-count, kind="stable")
    a, b = [], []
    for i in held:  # a loop over held parts (a few), then over the parts that may hold them
        gap = HOLD_M + HOLD_PX * rng[i] / focal
        mine = by_part[bounds[i]:bounds[i + 1]]
        for j in by_size:
            if count[j] <= count[i]:
                break
            if low[j] <= foot[i] - FOOT_STEP and _within(mine, by_part[bounds[j]:bounds[j + 1]], gap):
                a.append(i)
                b.append(j)
                break
    if not a:
        return labels
    return graph_components(n, np.array(a), np.array(b))[labels]


def _within(p: np.ndarray, q: np.ndarray, gap: float) -> bool:
    """Whether some point of ``p`` (N, 3) lies within ``gap`` of some point of ``q`` (M, 3): only
    the points inside the other's box grown by ``gap`` are compared, pairwise in chunks."""
    lo, hi = col_min(q) - gap, col_max(q) + gap
    p = p[_inside(p, lo, hi)]
    if len(p) == 0:
        return False
    lo, hi = col_min(p) - gap, col_max(p) + gap
    q = q[_inside(q, lo, hi)]
    if len(q) == 0:
        return False
    g2 = gap * gap
    step = max(1, 1_000_000 // len(q))
    for start in range(0, len(p), step):  # chunks bound the memory to ~24 MB
        d = p[start:start + step, None, :] - q[None, :, :]
        if (np.einsum("ijk,ijk->ij", d, d) <= g2).any():
            return True
    return False


def _inside(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Whether each point of ``p`` (N, 3) lies in the box ``lo``..``hi`` (3,), bounds included."""
    inside = (p[:, 0] >= lo[0]) & (p[:, 0] <= hi[0])
    for j in (1, 2):
        inside &= (p[:, j] >= lo[j]) & (p[:, j] <= hi[j])
    return inside

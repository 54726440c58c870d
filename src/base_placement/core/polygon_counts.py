"""Counting points in a polygon turned to many poses, exactly, with a grid of point cells.

The points (``map``, metres) are binned once into square cells. At each pose (``xy``, ``yaw``) a
cell whose centre lies deeper inside the turned polygon than the cell's half-diagonal (plus
:data:`~base_placement.core.footprint.ON_EDGE`) holds only points inside it, so its count is
added whole; a cell whose centre lies that far outside holds none; only the points of the cells
across the outline are taken into the pose's frame and tested one by one. The result is the
per-point test's (:func:`~base_placement.core.footprint._in_polygon`, inside or within
``ON_EDGE`` of the outline), with work in proportion to the outline's length rather than its area.
"""

from __future__ import annotations

import math

import numpy as np

#: Cells (pose, cell) classified at once (bounds memory).
_PAIR_CHUNK = 1 << 18

#: The grid never has more cells than this (a wide cloud gets larger cells).
_MAX_CELLS = 1 << 22


def polygon_counts(points: np.ndarray, xy: np.ndarray, yaw: np.ndarray, outline: np.ndarray,
                   cell: float, inside_test) -> np.ndarray:
    """How many of ``points`` (M, 2), finite, lie in ``outline`` (K, 2, ``base_link``) at each
    pose (``xy`` (N, 2), ``yaw`` (N,), finite)? ``inside_test(x, y, outline)`` is the per-point
    test (bool array) used across the outline; ``cell`` the cells' side (m). Shape (N,), int64."""
    lo = points.min(axis=0)
    span = points.max(axis=0) - lo
    cell = max(float(cell), float(np.sqrt((span[0] + cell) * (span[1] + cell) / _MAX_CELLS)))
    ij = ((points - lo) * (1.0 / cell)).astype(np.int64)  # >= 0, so truncation is the floor
    shape = ij.max(axis=0) + 1
    key = ij[:, 0] * shape[1] + ij[:, 1]
    n_cells = int(shape[0] * shape[1])
    count = np.bincount(key, minlength=n_cells)  # per cell; its points are order[first:first + count]
    first = np.cumsum(count) - count
    small = np.uint16 if n_cells <= 1 << 16 else np.uint32  # radix-sorted
    order = np.argsort(key.astype(small), kind="stable")

    half_diag = cell * math.sqrt(0.5)
    centre = (outline.min(axis=0) + outline.max(axis=0)) / 2.0
    radius = float(np.hypot(*(outline - centre).T).max()) + half_diag + cell
    c, s = np.cos(yaw), np.sin(yaw)
    middle = xy + np.column_stack([c * centre[0] - s * centre[1], s * centre[0] + c * centre[1]])
    # the occupied cells near each pose: those in the square of cells about its middle
    reach = int(math.ceil(radius / cell))
    rows = np.floor((middle - lo) / cell).astype(np.int64)
    d = np.arange(-reach, reach + 1)
    di, dj = (a.ravel() for a in np.meshgrid(d, d, indexing="ij"))
    near = np.hypot(di, dj) * cell <= radius + cell  # a cell reaching into the disc of radius
    di, dj = di[near], dj[near]
    counts = np.zeros(len(xy), dtype=np.int64)
    step = max(1, _PAIR_CHUNK // len(di))
    edges = np.stack([outline, np.roll(outline, -1, axis=0)], axis=1)
    for start in range(0, len(xy), step):
        poses = np.arange(start, min(start + step, len(xy)))
        ci = rows[poses, 0:1] + di
        cj = rows[poses, 1:2] + dj
        ok = (ci >= 0) & (ci < shape[0]) & (cj >= 0) & (cj < shape[1])
        keys = np.where(ok, ci * shape[1] + cj, 0)
        ok &= count[keys] > 0
        pose_idx, slot = np.nonzero(ok)
        pose = poses[pose_idx]
        cells = keys[pose_idx, slot]
        gx = lo[0] + (ci[pose_idx, slot] + 0.5) * cell - xy[pose, 0]
        gy = lo[1] + (cj[pose_idx, slot] + 0.5) * cell - xy[pose, 1]
        cp, sp = c[pose], s[pose]
        lx, ly = cp * gx + sp * gy, cp * gy - sp * gx
        depth = _distance_to_outline(lx, ly, edges)
        sure = depth > half_diag * (1.0 + 1e-9) + 2e-9  # wholly on one side (ON_EDGE, rounding)
        inside = inside_test(lx[sure], ly[sure], outline)
        whole = np.flatnonzero(sure)[inside]
        counts += np.bincount(pose[whole], weights=count[cells[whole]], minlength=len(xy)).astype(np.int64)
        across = np.flatnonzero(~sure)
        if len(across):
            n = count[cells[across]]
            pair_pose = np.repeat(pose[across], n)
            starts = np.repeat(first[cells[across]] - np.cumsum(n) + n, n)
            point = order[starts + np.arange(int(n.sum()))]
            dx, dy = points[point, 0] - xy[pair_pose, 0], points[point, 1] - xy[pair_pose, 1]
            cq, sq = c[pair_pose], s[pair_pose]
            hit = inside_test(cq * dx + sq * dy, cq * dy - sq * dx, outline)
            counts += np.bincount(pair_pose[hit], minlength=len(xy))
    return counts


def _distance_to_outline(x: np.ndarray, y: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Distance (m) from each point (x, y) to the nearest edge (segment) of ``edges`` (K, 2, 2)."""
    best = np.full(x.shape, np.inf)
    for (ax, ay), (bx, by) in edges:
        ex, ey = bx - ax, by - ay
        t = np.clip(((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
        dx, dy = x - (ax + t * ex), y - (ay + t * ey)
        np.minimum(best, dx * dx + dy * dy, out=best)
    return np.sqrt(best)

"""Scenes for the core tests: occupancy grids free but for the given rectangles, and point lattices."""

from __future__ import annotations

import numpy as np

from base_placement.core.grid import OccupancyGrid


def blocked_grid(half: float, blocked=(), resolution: float = 0.05) -> OccupancyGrid:
    """A square map ``2 half`` metres wide centred on the origin, every cell free but those of the
    ``blocked`` rectangles (``((x0, y0), (x1, y1))`` corners, map frame, metres), which are 100."""
    n = int(round(2.0 * half / resolution))
    data = np.zeros((n, n), np.int8)
    grid = OccupancyGrid(data, resolution, (-half, -half))
    for (x0, y0), (x1, y1) in blocked:
        (r0, c0), (r1, c1) = grid.world_to_cell(np.array([[x0, y0], [x1, y1]]))
        data[r0:r1 + 1, c0:c1 + 1] = 100
    return OccupancyGrid(data, resolution, (-half, -half))


def lattice(x, y, z, step=0.01) -> np.ndarray:
    """Points (N, 3) every ``step`` metres over the box of the ``(lo, hi)`` ranges ``x``, ``y``,
    ``z`` (a range with ``hi <= lo`` is the one value ``lo``)."""
    axes = [np.arange(lo, hi + 1e-9, step) if hi > lo else np.array([lo]) for lo, hi in (x, y, z)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)

"""Travel distances from the robot along the navigation's grid: one Dijkstra pass for all goals.

The navigation plans 8-connected routes over the occupancy grid inflated by the robot's radius
(:meth:`~base_placement.core.grid.OccupancyGrid.free_cells`). :func:`distance_field` runs one
single-source Dijkstra (SciPy's ``csgraph``) from the robot's cell over the free cells, steps
costing their length (one cell or sqrt(2) cells), so the length of the shortest grid path to
*every* cell is known after one pass, not one search per candidate. A start in an inflated cell
(the robot parked beside a table) is moved to its nearest free cell, as the navigation does.

Frames: ``map``, metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D

#: The 8 neighbour steps (drow, dcol); half of them, each edge is added both ways.
_STEPS = ((0, 1), (1, 0), (1, 1), (1, -1))
#: How far back along the path (m) the arrival heading at a goal is measured.
ARRIVAL_LOOKBACK = 0.25
#: Goals in a blocked cell at most this many cells from a free one are reached through it.
SNAP_CELLS = 2.0


@dataclass(frozen=True, eq=False)
class DistanceField:
    """Grid-path lengths (m) from one start to every cell of ``grid``: ``lengths`` (H, W), inf
    where unreachable, and ``predecessors`` (H W,) flat cell indices of each cell's previous step
    (-9999 for the start and unreachable cells). ``start`` is the start position (map, m)."""

    grid: OccupancyGrid
    free: np.ndarray
    lengths: np.ndarray
    predecessors: np.ndarray
    start: np.ndarray

    def _cells(self, xy: np.ndarray) -> np.ndarray:
        """Flat indices of the cells holding ``xy`` (N, 2); -1 outside the grid."""
        rc = self.grid.world_to_cell(np.asarray(xy, float).reshape(-1, 2))
        h, w = self.lengths.shape
        inside = (rc[:, 0] >= 0) & (rc[:, 0] < h) & (rc[:, 1] >= 0) & (rc[:, 1] < w)
        return np.where(inside, rc[:, 0] * w + rc[:, 1], -1)

    def path_length(self, xy: np.ndarray) -> np.ndarray:
        """Length (m) of the shortest grid path from the start to each goal (N, 2); inf if none."""
        cells = self._cells(xy)
        out = np.full(len(cells), np.inf)
        ok = cells >= 0
        out[ok] = self.lengths.reshape(-1)[cells[ok]]
        return out

    def arrival_heading(self, xy: np.ndarray) -> np.ndarray:
        """Heading (rad, map) with which the path arrives at each goal (N, 2): the direction from
        the path's cell ``ARRIVAL_LOOKBACK`` metres back to the goal; from the start itself when
        the path is shorter, NaN where there is no path."""
        cells = self._cells(xy)
        h, w = self.lengths.shape
        steps = max(1, int(round(ARRIVAL_LOOKBACK / self.grid.resolution)))
        back = cells.copy()
        reachable = (cells >= 0) & np.isfinite(self.path_length(xy))
        for _ in range(steps):  # a few steps along the predecessor chain, vectorised over goals
            prev = np.where(back >= 0, self.predecessors[np.maximum(back, 0)], -9999)
            back = np.where(prev >= 0, prev, back)
        centres = self.grid.cell_to_world(np.stack([back // w, back % w], axis=-1))
        goal = np.asarray(xy, float).reshape(-1, 2)
        at_start = back == cells
        centres = np.where(at_start[:, None], self.start[None, :], centres)
        heading = np.arctan2(goal[:, 1] - centres[:, 1], goal[:, 0] - centres[:, 0])
        return np.where(reachable, heading, np.nan)


def distance_field(grid: OccupancyGrid, start_xy: np.ndarray, robot_radius: float,
                   unknown_is_free: bool = False) -> DistanceField:
    """Shortest 8-connected path lengths (m) from ``start_xy`` over the grid inflated by
    ``robot_radius``, to every cell, in one Dijkstra pass."""
    from scipy import ndimage  # here, not at the top: commands that never rank by travel skip it
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    free = grid.free_cells(robot_radius, unknown_is_free)
    h, w = free.shape
    start = np.asarray(start_xy, float).reshape(2)
    rc = grid.world_to_cell(start[None, :])[0]
    r0, c0 = int(np.clip(rc[0], 0, h - 1)), int(np.clip(rc[1], 0, w - 1))
    if not free.any():
        return DistanceField(grid, free, np.full((h, w), np.inf), np.full(h * w, -9999), start)
    if not free[r0, c0]:
        _, (rows, cols) = ndimage.distance_transform_edt(~free, return_indices=True)
        r0, c0 = int(rows[r0, c0]), int(cols[r0, c0])
    idx = np.arange(h * w).reshape(h, w)
    src, dst, cost = [], [], []
    for dr, dc in _STEPS:  # cell (r, c) <-> (r + dr, c + dc), dr >= 0
        rows_a, rows_b = slice(0, h - dr), slice(dr, h)
        cols_a, cols_b = slice(max(0, -dc), w - max(0, dc)), slice(max(0, dc), w - max(0, -dc))
        both = free[rows_a, cols_a] & free[rows_b, cols_b]
        ia, ib = idx[rows_a, cols_a][both], idx[rows_b, cols_b][both]
        step = grid.resolution * (math.sqrt(2.0) if dr and dc else 1.0)
        src += [ia, ib]
        dst += [ib, ia]
        cost += [np.full(len(ia), step)] * 2
    graph = coo_matrix((np.concatenate(cost), (np.concatenate(src), np.concatenate(dst))),
                       shape=(h * w, h * w)).tocsr()
    lengths, pred = dijkstra(graph, directed=True, indices=r0 * w + c0, return_predecessors=True)
    lengths = lengths.reshape(h, w)
    lengths[~free] = np.inf
    # A goal whose disc is free may sit in a cell the inflation just misses (cell centres vs
    # points): within SNAP_CELLS of a free cell it takes that cell's length plus the offset.
    gap, (rows, cols) = ndimage.distance_transform_edt(~free, return_indices=True)
    snap = ~free & (gap <= SNAP_CELLS)
    lengths[snap] = lengths[rows[snap], cols[snap]] + gap[snap] * grid.resolution
    pred = pred.copy()
    pred[idx[snap]] = idx[rows[snap], cols[snap]]
    return DistanceField(grid, free, lengths, pred, start)


def turn_at_goal(field: DistanceField, goals: list[Pose2D]) -> np.ndarray:
    """Absolute turn (rad) from the arrival heading to each goal's yaw (0 where no path)."""
    xy = np.array([[g.x, g.y] for g in goals], float).reshape(-1, 2)
    yaw = np.array([g.yaw for g in goals], float)
    arrive = field.arrival_heading(xy)
    turn = np.abs((yaw - arrive + math.pi) % (2.0 * math.pi) - math.pi)
    return np.where(np.isfinite(turn), turn, 0.0)

"""Occupancy grids with nav_msgs/OccupancyGrid semantics.

``data`` is an int8 array of shape (height, width), row-major from cell (0, 0) whose lower-left
corner sits at ``origin`` (metres, ``map`` frame, yaw 0). Row index grows with y, column index
with x. Values: -1 unknown, 0 (free) .. 100 (occupied). A cell is *blocked* when its value is at
least ``occupied_threshold`` (default 50), or when it is unknown and ``unknown_is_free`` is False.

A disc of radius r centred at (x, y) is *free* when it lies wholly inside the map and no blocked
cell's centre lies within r of (x, y). The same rule answers single queries, many queries at once
(:meth:`OccupancyGrid.discs_free`) and a whole-grid inflation (:meth:`OccupancyGrid.free_cells`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

from base_placement.core.errors import MapError

UNKNOWN = -1
FREE = 0
OCCUPIED = 100


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """A 2D occupancy grid in the ``map`` frame.

    Attributes:
        data: int8 array (height, width), values -1 or 0..100, row 0 at the bottom (lowest y).
        resolution: cell edge length in metres.
        origin: (x, y) of the lower-left corner of cell (0, 0), metres.
        occupied_threshold: values >= this count as obstacles.
    """

    data: np.ndarray
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)
    occupied_threshold: int = 50
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        data = np.asarray(self.data)
        if data.ndim != 2 or data.size == 0:
            raise MapError(f"occupancy data must be a non-empty 2D array, got shape {data.shape}")
        if not np.issubdtype(data.dtype, np.integer):
            raise MapError(f"occupancy data must be integers (-1, 0..100), got dtype {data.dtype}")
        if data.min() < -1 or data.max() > 100:
            raise MapError("occupancy values must be -1 (unknown) or 0..100")
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise MapError(f"resolution must be a positive number of metres, got {self.resolution!r}")
        if len(self.origin) != 2 or not np.all(np.isfinite(self.origin)):
            raise MapError(f"origin must be a finite (x, y), got {self.origin!r}")
        data = data.astype(np.int8, copy=True)
        data.setflags(write=False)
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "resolution", float(self.resolution))
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))

    # -- geometry ---------------------------------------------------------------------------
    @property
    def height(self) -> int:
        """Number of rows (cells along y)."""
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        """Number of columns (cells along x)."""
        return int(self.data.shape[1])

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of the mapped area, metres."""
        x0, y0 = self.origin
        return (x0, x0 + self.width * self.resolution, y0, y0 + self.height * self.resolution)

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """True for each point (..., 2) that lies inside the map's extent."""
        xy = np.asarray(xy, dtype=float)
        x_min, x_max, y_min, y_max = self.extent
        x, y = xy[..., 0], xy[..., 1]
        return (x >= x_min) & (x < x_max) & (y >= y_min) & (y < y_max)

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """Map-frame points (..., 2) to integer cells (..., 2) as ``(row, col)``; may fall outside."""
        xy = np.asarray(xy, dtype=float)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return np.stack([row, col], axis=-1)

    def cell_to_world(self, cells: np.ndarray) -> np.ndarray:
        """Cells (..., 2) as ``(row, col)`` to the map-frame coordinates (..., 2) of their centres."""
        cells = np.asarray(cells)
        x = self.origin[0] + (cells[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (cells[..., 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    # -- occupancy --------------------------------------------------------------------------
    def blocked(self, unknown_is_free: bool = False) -> np.ndarray:
        """Boolean (height, width): True where a cell is an obstacle (or unknown, unless free)."""
        key = ("blocked", bool(unknown_is_free))
        if key not in self._cache:
            mask = self.data >= self.occupied_threshold
            if not unknown_is_free:
                mask = mask | (self.data == UNKNOWN)
            mask.setflags(write=False)
            self._cache[key] = mask
        return self._cache[key]

    def _blocked_tree(self, unknown_is_free: bool) -> cKDTree | None:
        key = ("tree", bool(unknown_is_free))
        if key not in self._cache:
            from scipy.spatial import cKDTree  # imported on first use (issue 18: a quick CLI)

            rows, cols = np.nonzero(self.blocked(unknown_is_free))
            centres = self.cell_to_world(np.stack([rows, cols], axis=1))
            self._cache[key] = cKDTree(centres) if len(centres) else None
        return self._cache[key]

    def clearance(self, xy: np.ndarray, unknown_is_free: bool = False) -> np.ndarray:
        """Distance (metres) from each point (N, 2) to the nearest blocked cell centre (inf if none)."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        tree = self._blocked_tree(unknown_is_free)
        if tree is None:
            return np.full(len(xy), np.inf)
        dist, _ = tree.query(xy)
        return dist

    def discs_free(
        self, xy: np.ndarray, radius: float, unknown_is_free: bool = False
    ) -> np.ndarray:
        """For each centre (N, 2), is the disc of ``radius`` metres there free? Shape (N,), bool.

        A disc is free when it lies wholly inside the map and no blocked cell's centre is within
        ``radius`` of its centre. Only the cells of the square of ``2k + 1`` cells around the
        centre's cell, ``k = ceil(radius / resolution) + 1``, can hold such a centre, so those are
        looked up directly in the grid (vectorised over queries and cells, in chunks), with the
        same distance to the cell centres as :meth:`clearance` takes.
        """
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        x_min, x_max, y_min, y_max = self.extent
        inside = (
            (xy[:, 0] - radius >= x_min) & (xy[:, 0] + radius <= x_max)
            & (xy[:, 1] - radius >= y_min) & (xy[:, 1] + radius <= y_max)
        )
        if not inside.any():
            return inside
        free = inside.copy()
        free[inside] = ~self._blocked_within(xy[inside], radius, unknown_is_free)
        return free

    #: Query-cell pairs looked up at once by :meth:`discs_free` (bounds its memory: ~20 MB).
    _CHUNK = 1 << 18

    def _blocked_within(self, xy: np.ndarray, radius: float, unknown_is_free: bool) -> np.ndarray:
        """For each point (N, 2) inside the map, does a blocked cell's centre lie within ``radius``?"""
        blocked = self.blocked(unknown_is_free)
        k = int(np.ceil(radius / self.resolution)) + 1
        span = np.arange(-k, k + 1)
        d_row, d_col = (a.ravel() for a in np.meshgrid(span, span, indexing="ij"))
        cells = self.world_to_cell(xy)
        hit = np.zeros(len(xy), dtype=bool)
        step = max(1, self._CHUNK // len(d_row))
        for s in range(0, len(xy), step):
            rows = cells[s:s + step, 0:1] + d_row
            cols = cells[s:s + step, 1:2] + d_col
            ok = (rows >= 0) & (rows < self.height) & (cols >= 0) & (cols < self.width)
            rows, cols = np.where(ok, rows, 0), np.where(ok, cols, 0)
            near = ok & blocked[rows, cols]
            centres = self.cell_to_world(np.stack([rows, cols], axis=-1))
            d = centres - xy[s:s + step, None, :]
            dist = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1])
            hit[s:s + step] = (near & (dist <= radius)).any(axis=1)
        return hit

    def free_cells(self, radius: float, unknown_is_free: bool = False) -> np.ndarray:
        """Boolean (height, width): True where a disc of ``radius`` at the cell centre is free.

        This is the grid inflated by ``radius`` (what a navigation planner searches), computed with
        one Euclidean distance transform; it agrees with :meth:`discs_free` at cell centres.
        """
        from scipy import ndimage

        blocked = self.blocked(unknown_is_free)
        if blocked.any():
            dist = ndimage.distance_transform_edt(~blocked) * self.resolution
        else:
            dist = np.full(blocked.shape, np.inf)
        rows, cols = np.indices(blocked.shape)
        centres = self.cell_to_world(np.stack([rows, cols], axis=-1))
        x_min, x_max, y_min, y_max = self.extent
        inside = (
            (centres[..., 0] - radius >= x_min) & (centres[..., 0] + radius <= x_max)
            & (centres[..., 1] - radius >= y_min) & (centres[..., 1] + radius <= y_max)
        )
        return inside & (dist > radius)

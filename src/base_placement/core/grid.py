"""Occupancy grids with nav_msgs/OccupancyGrid semantics.

``data`` is an int8 array of shape (height, width), row-major from cell (0, 0) whose lower-left
corner sits at ``origin`` (metres, ``map`` frame). The grid is turned by ``origin_yaw`` (rad)
about that corner, as map_server and Nav2 place a map whose origin has a yaw: the column index
grows along the grid's x axis ``(cos yaw, sin yaw)``, the row index along its y axis ``(-sin yaw,
cos yaw)`` (yaw 0: with ``map``'s x and y). Values: -1 unknown, 0 (free) .. 100 (occupied). A cell is *blocked* when its value is at
least ``occupied_threshold`` (default 50), or when it is unknown and ``unknown_is_free`` is False.

A disc of radius r centred at (x, y) is *free* when it lies wholly inside the map and no blocked
cell's centre lies within r of (x, y). The same rule answers single queries, many queries at once
(:meth:`OccupancyGrid.discs_free`) and a whole-grid inflation (:meth:`OccupancyGrid.free_cells`).
"""

from __future__ import annotations

import math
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
        origin_yaw: the grid's turn (rad) about ``origin`` (the origin pose's yaw).
    """

    data: np.ndarray
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)
    occupied_threshold: int = 50
    origin_yaw: float = 0.0
    _cache: dict = field(default_factory=dict, repr=False, compare=False, init=False)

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
        if not np.isfinite(self.origin_yaw):
            raise MapError(f"origin yaw must be a finite angle in radians, got {self.origin_yaw!r}")
        yaw = float(np.arctan2(np.sin(self.origin_yaw), np.cos(self.origin_yaw)))
        object.__setattr__(self, "origin_yaw", 0.0 if yaw == 0.0 else yaw)

    def memo(self, key: tuple, make):
        """``make()``, computed once per grid and ``key`` and kept for the grid's life (the data
        are read-only, so what is derived from them stays valid): the planner's rasters and
        route labels of one map, as a navigation keeps its costmap between requests."""
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    @property
    def turned(self) -> bool:
        """True when the grid is turned (its origin has a yaw)."""
        return self.origin_yaw != 0.0

    def with_threshold(self, occupied_threshold: int) -> OccupancyGrid:
        """The same grid with another ``occupied_threshold`` (a costmap's inscribed cost)."""
        return OccupancyGrid(self.data, self.resolution, self.origin, int(occupied_threshold),
                             origin_yaw=self.origin_yaw)

    def to_grid_frame(self, xy: np.ndarray) -> np.ndarray:
        """Map-frame points (..., 2) in the grid's own frame (metres from ``origin`` along its
        turned x and y axes)."""
        xy = np.asarray(xy, dtype=float)
        dx, dy = xy[..., 0] - self.origin[0], xy[..., 1] - self.origin[1]
        if not self.turned:
            return np.stack([dx, dy], axis=-1)
        c, s = np.cos(self.origin_yaw), np.sin(self.origin_yaw)
        return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1)

    def from_grid_frame(self, uv: np.ndarray) -> np.ndarray:
        """Grid-frame points (..., 2) (see :meth:`to_grid_frame`) in ``map``."""
        uv = np.asarray(uv, dtype=float)
        c, s = np.cos(self.origin_yaw), np.sin(self.origin_yaw)
        return np.stack([self.origin[0] + c * uv[..., 0] - s * uv[..., 1],
                         self.origin[1] + s * uv[..., 0] + c * uv[..., 1]], axis=-1)

    def corners(self) -> np.ndarray:
        """The mapped area's four corners (4, 2) in ``map``, counter-clockwise from ``origin``."""
        w, h = self.width * self.resolution, self.height * self.resolution
        return self.from_grid_frame(np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]]))

    def _discs_inside(self, xy: np.ndarray, radius: float) -> np.ndarray:
        """For each centre (N, 2), does the disc of ``radius`` lie wholly inside the mapped area?"""
        if not self.turned:
            x_min, x_max, y_min, y_max = self.extent
            return ((xy[..., 0] - radius >= x_min) & (xy[..., 0] + radius <= x_max)
                    & (xy[..., 1] - radius >= y_min) & (xy[..., 1] + radius <= y_max))
        uv = self.to_grid_frame(xy)
        w, h = self.width * self.resolution, self.height * self.resolution
        return ((uv[..., 0] - radius >= 0.0) & (uv[..., 0] + radius <= w)
                & (uv[..., 1] - radius >= 0.0) & (uv[..., 1] + radius <= h))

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
        """``(x_min, x_max, y_min, y_max)`` of the mapped area, metres (of a turned grid: the
        bounding box of its corners)."""
        if self.turned:
            c = self.corners()
            return (float(c[:, 0].min()), float(c[:, 0].max()), float(c[:, 1].min()), float(c[:, 1].max()))
        x0, y0 = self.origin
        return (x0, x0 + self.width * self.resolution, y0, y0 + self.height * self.resolution)

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """True for each point (..., 2) that lies inside the mapped area."""
        xy = np.asarray(xy, dtype=float)
        if self.turned:
            uv = self.to_grid_frame(xy)
            u, v = uv[..., 0], uv[..., 1]
            return ((u >= 0.0) & (u < self.width * self.resolution) & (v >= 0.0)
                    & (v < self.height * self.resolution))
        x_min, x_max, y_min, y_max = self.extent
        x, y = xy[..., 0], xy[..., 1]
        return (x >= x_min) & (x < x_max) & (y >= y_min) & (y < y_max)

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """Map-frame points (..., 2) to integer cells (..., 2) as ``(row, col)``; may fall outside."""
        xy = np.asarray(xy, dtype=float)
        if self.turned:
            uv = self.to_grid_frame(xy)
            col = np.floor(uv[..., 0] / self.resolution).astype(np.int64)
            row = np.floor(uv[..., 1] / self.resolution).astype(np.int64)
            return np.stack([row, col], axis=-1)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return np.stack([row, col], axis=-1)

    def cell_to_world(self, cells: np.ndarray) -> np.ndarray:
        """Cells (..., 2) as ``(row, col)`` to the map-frame coordinates (..., 2) of their centres."""
        cells = np.asarray(cells)
        if self.turned:
            return self.from_grid_frame(np.stack([(cells[..., 1] + 0.5) * self.resolution,
                                                  (cells[..., 0] + 0.5) * self.resolution], axis=-1))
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
        inside = self._discs_inside(xy, radius)
        if not inside.any():
            return inside
        free = inside.copy()
        free[inside] = ~self._blocked_within(xy[inside], radius, unknown_is_free)
        return free

    #: Query-cell pairs looked up at once by :meth:`discs_free` (bounds its memory: ~20 MB).
    _CHUNK = 1 << 18

    def _blocked_within(self, xy: np.ndarray, radius: float, unknown_is_free: bool) -> np.ndarray:
        """For each point (N, 2) inside the map, does a blocked cell's centre lie within ``radius``?"""
        k = int(np.ceil(radius / self.resolution)) + 1
        cells = self.world_to_cell(xy)
        hit = np.zeros(len(xy), dtype=bool)
        # a window of 2k + 1 cells without a blocked cell holds no blocked centre: only the
        # others are measured (the window's count from the map's summed-area table)
        some = np.flatnonzero(self._window_counts(cells, k, unknown_is_free) > 0)
        if len(some):
            hit[some] = self._measured_within(xy[some], cells[some], radius, k, unknown_is_free)
        return hit

    def _measured_within(self, xy: np.ndarray, cells: np.ndarray, radius: float, k: int,
                         unknown_is_free: bool) -> np.ndarray:
        """:meth:`_blocked_within` of points (N, 2) in ``cells`` (N, 2), every cell of their
        windows measured: the window's cells whose centre lies within ``radius`` plus half the
        cell's diagonal of the point's cell centre (every centre within ``radius`` of a point
        in that cell does)."""
        blocked = self.blocked(unknown_is_free)
        hit = np.zeros(len(xy), dtype=bool)
        span = np.arange(-k, k + 1)
        d_row, d_col = (a.ravel() for a in np.meshgrid(span, span, indexing="ij"))
        reach = radius / self.resolution + math.sqrt(0.5) + 1e-6  # in cells
        close = d_row * d_row + d_col * d_col <= reach * reach
        d_row, d_col = d_row[close], d_col[close]
        step = max(1, self._CHUNK // len(d_row))
        for s in range(0, len(xy), step):
            rows = cells[s:s + step, 0:1] + d_row
            cols = cells[s:s + step, 1:2] + d_col
            ok = (rows >= 0) & (rows < self.height) & (cols >= 0) & (cols < self.width)
            rows, cols = np.where(ok, rows, 0), np.where(ok, cols, 0)
            query, cell = np.nonzero(ok & blocked[rows, cols])  # only the blocked cells are measured
            centres = self.cell_to_world(np.stack([rows[query, cell], cols[query, cell]], axis=-1))
            d = centres - xy[s + query]
            dist = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
            hit[s + query[dist <= radius]] = True
        return hit

    def _window_counts(self, cells: np.ndarray, k: int, unknown_is_free: bool) -> np.ndarray:
        """Blocked cells in the window of ``2k + 1`` cells about each cell (N, 2) ``(row, col)``
        (clipped to the grid), from the blocked mask's summed-area table (kept with the grid)."""
        table = self.memo(("blocked_sums", bool(unknown_is_free)), lambda: np.pad(
            self.blocked(unknown_is_free).cumsum(axis=0, dtype=np.int32).cumsum(axis=1, dtype=np.int32), ((1, 0), (1, 0))))
        r0 = np.clip(cells[:, 0] - k, 0, self.height)
        r1 = np.clip(cells[:, 0] + k + 1, 0, self.height)
        c0 = np.clip(cells[:, 1] - k, 0, self.width)
        c1 = np.clip(cells[:, 1] + k + 1, 0, self.width)
        return table[r1, c1] - table[r0, c1] - table[r1, c0] + table[r0, c0]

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
        return self._discs_inside(centres, radius) & (dist > radius)

"""The planner's map checks of stand points, and the navigation's routes to them, for each kind
of map and base.

* an occupancy map and a round base: the disc of ``navigation_radius`` free
  (:meth:`~base_placement.core.grid.OccupancyGrid.discs_free`);
* an occupancy map and a polygon base: the padded polygon turned to the stand point's heading
  free (:func:`~base_placement.core.footprint_checks.footprints_free`);
* a navigation costmap (``map_kind="costmap"``, e.g. Nav2's global costmap, already inflated by
  the navigation's own footprint): the stand point's cell known and cheaper than inscribed
  (:func:`costmap_free`).

Routes (:func:`route_field`) run over the map inflated by ``navigation_radius``, or over the
costmap's known cells below the inscribed cost. Whether a route exists at all
(:func:`routes_from`) needs no path lengths: the navigation's 8-connected grid reaches exactly
the free cells of the start's connected region (and the blocked cells it snaps to them), so the
map's regions are labelled once per map (kept with the grid, :meth:`OccupancyGrid.memo`) and each
plan looks its tries' labels up. Frames: ``map``, metres, radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from base_placement.core.footprint_checks import footprints_free
from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import COSTMAP_INSCRIBED, PlannerParams
from base_placement.core.travel import SNAP_CELLS, DistanceField, distance_field


def stand_points_free(xs: np.ndarray, ys: np.ndarray, yaw: np.ndarray | None, grid: OccupancyGrid,
                      params: PlannerParams) -> np.ndarray:
    """The map check of every try (``xs``, ``ys``: (directions, tries), map, m) for the map's
    kind and the base's footprint (see the module); ``yaw`` (rad, map) is each try's heading,
    needed by a polygon base on an occupancy map."""
    xy = np.stack([xs.ravel(), ys.ravel()], axis=1)
    if params.map_kind == "costmap":
        return costmap_free(grid, xy).reshape(xs.shape)
    if params.footprint is None:
        return grid.discs_free(xy, params.navigation_radius, params.unknown_is_free).reshape(xs.shape)
    return footprints_free(grid, xy, yaw.ravel(), params).reshape(xs.shape)


def costmap_free(grid: OccupancyGrid, xy: np.ndarray) -> np.ndarray:
    """A navigation costmap's check of stand points ``xy`` (N, 2): inside the map, in a known
    cell whose cost is below :data:`~base_placement.core.params.COSTMAP_INSCRIBED` (the costmap
    is already inflated by the navigation's own footprint). (N,) bool."""
    cells = grid.world_to_cell(xy)
    inside = grid.contains(xy)
    rows = np.where(inside, cells[:, 0], 0)
    cols = np.where(inside, cells[:, 1], 0)
    cost = grid.data[rows, cols]
    return inside & (cost >= 0) & (cost < COSTMAP_INSCRIBED)


def route_field(grid: OccupancyGrid, start_xy: np.ndarray, params: PlannerParams) -> DistanceField:
    """The navigation's distance field from ``start_xy``: over the map inflated by
    ``navigation_radius``, or over a costmap's known cells below the inscribed cost."""
    if params.map_kind == "costmap":
        return distance_field(grid.with_threshold(COSTMAP_INSCRIBED), start_xy, 0.0, False)
    return distance_field(grid, start_xy, params.navigation_radius, params.unknown_is_free)


@dataclass(frozen=True, eq=False)
class RouteRegions:
    """The connected regions of the navigation's grid (8-connected free cells): ``free``
    (H, W) bool, and ``region`` (H, W) int32, each cell's region label (free cells: their own;
    a blocked cell within :data:`~base_placement.core.travel.SNAP_CELLS` of a free one: that
    nearest free cell's, as :func:`~base_placement.core.travel.distance_field` snaps it; 0: no
    route ever ends there); ``nearest`` (H, W, 2) the nearest free cell of every cell (None if
    every cell is free or none is)."""

    grid: OccupancyGrid
    free: np.ndarray
    region: np.ndarray
    nearest: np.ndarray | None

    def start_region(self, start_xy: np.ndarray) -> int:
        """The region a route from ``start_xy`` (map, m) runs in: its cell's (clipped to the map),
        or that of its nearest free cell when it stands in an inflated one; 0 if none is free."""
        h, w = self.free.shape
        rc = self.grid.world_to_cell(np.asarray(start_xy, float).reshape(1, 2))[0]
        r0, c0 = int(np.clip(rc[0], 0, h - 1)), int(np.clip(rc[1], 0, w - 1))
        if not self.free[r0, c0]:
            if self.nearest is None:
                return 0
            r0, c0 = (int(v) for v in self.nearest[r0, c0])
        return int(self.region[r0, c0])

    def reachable(self, start_xy: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Whether a route from ``start_xy`` reaches each goal ``xy`` (N, 2), map frame: the goal's
        cell inside the map and in the start's region. (N,) bool; the same as a finite
        :meth:`~base_placement.core.travel.DistanceField.path_length`."""
        label = self.start_region(start_xy)
        rc = self.grid.world_to_cell(np.asarray(xy, float).reshape(-1, 2))
        h, w = self.region.shape
        inside = (rc[:, 0] >= 0) & (rc[:, 0] < h) & (rc[:, 1] >= 0) & (rc[:, 1] < w)
        out = np.zeros(len(rc), dtype=bool)
        if label > 0:
            out[inside] = self.region[rc[inside, 0], rc[inside, 1]] == label
        return out


def route_regions(grid: OccupancyGrid, params: PlannerParams) -> RouteRegions:
    """The navigation grid's regions (:class:`RouteRegions`) for ``params``' map kind, inflation
    and unknown cells, computed once per map and kept with it."""
    if params.map_kind == "costmap":
        key = ("route_regions", "costmap")
        return grid.memo(key, lambda: _regions(grid, grid.with_threshold(COSTMAP_INSCRIBED), 0.0, False))
    key = ("route_regions", float(params.navigation_radius), bool(params.unknown_is_free))
    return grid.memo(key, lambda: _regions(grid, grid, params.navigation_radius, params.unknown_is_free))


def _regions(grid: OccupancyGrid, navigated: OccupancyGrid, radius: float, unknown_is_free: bool) -> RouteRegions:
    """Label the 8-connected free cells of ``navigated`` inflated by ``radius`` (see
    :class:`RouteRegions`; ``grid`` places the cells)."""
    from scipy import ndimage

    free = navigated.free_cells(radius, unknown_is_free)
    labels, _ = ndimage.label(free, structure=np.ones((3, 3), bool))
    region = labels.astype(np.int32)
    nearest = None
    if free.any() and not free.all():
        gap, (rows, cols) = ndimage.distance_transform_edt(~free, return_indices=True)
        snap = ~free & (gap <= SNAP_CELLS)
        region[snap] = labels[rows[snap], cols[snap]]
        nearest = np.stack([rows, cols], axis=-1).astype(np.int32)
    for a in (free, region) + (() if nearest is None else (nearest,)):
        a.setflags(write=False)
    return RouteRegions(grid, free, region, nearest)


@dataclass(frozen=True, eq=False)
class Routes:
    """Where the navigation can go from ``start_xy`` (map, m) over ``regions``."""

    regions: RouteRegions
    start_xy: np.ndarray

    def reachable(self, xy: np.ndarray) -> np.ndarray:
        """Whether a route reaches each goal ``xy`` (N, 2), map frame: (N,) bool."""
        return self.regions.reachable(self.start_xy, xy)


def routes_from(grid: OccupancyGrid, start_xy: np.ndarray, params: PlannerParams) -> Routes:
    """The navigation's routes from ``start_xy`` (the grid's regions, labelled once per map)."""
    return Routes(route_regions(grid, params), np.asarray(start_xy, float).reshape(2))

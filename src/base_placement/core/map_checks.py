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
costmap's known cells below the inscribed cost. Frames: ``map``, metres, radians.
"""

from __future__ import annotations

import numpy as np

from base_placement.core.footprint_checks import footprints_free
from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import COSTMAP_INSCRIBED, PlannerParams
from base_placement.core.travel import DistanceField, distance_field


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

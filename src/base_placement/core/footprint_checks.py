"""The planner's checks of a polygon base at its stand points: the turned footprint against the
occupancy grid (the map check) and against the cloud (the body check).

A round base needs neither a heading nor this module: its disc is the same whichever way it
faces (:meth:`~base_placement.core.grid.OccupancyGrid.discs_free` and the planner's own disc
counts). A box base, such as Stretch's, covers other cells at other headings, so each try's
footprint is turned to the heading the stand point will have: the arm's reach direction
(``arm_direction`` in ``base_link``) towards the object. Frames: stand points and points in
``map`` (metres), headings in radians about ``map``'s z, footprints in ``base_link``.
"""

from __future__ import annotations

import numpy as np

from base_placement.core.footprint import Footprint, points_in_footprints, polygons_free
from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams


def facing_yaw(object_position: np.ndarray, xs: np.ndarray, ys: np.ndarray,
               arm_direction: float) -> np.ndarray:
    """Base yaw (rad, map) at stand points ``(xs, ys)`` (any shape) that points the arm's reach
    direction (``arm_direction``, rad in ``base_link``) at the object: the paper's "facing the
    object", for an arm that reaches forward (0) or sideways (``-pi/2``)."""
    pos = np.asarray(object_position, float)
    return np.arctan2(pos[1] - ys, pos[0] - xs) - arm_direction


def footprints_free(grid: OccupancyGrid, xy: np.ndarray, yaw: np.ndarray,
                    params: PlannerParams) -> np.ndarray:
    """Map check of a polygon base at stand points ``xy`` (N, 2) with headings ``yaw`` (N,):
    the footprint padded by ``footprint_padding`` (as Nav2 pads it) free in ``grid``. (N,) bool."""
    return polygons_free(grid, xy, yaw, params.base_footprint, params.unknown_is_free)


def footprint_points(points: np.ndarray, xs: np.ndarray, ys: np.ndarray, yaw: np.ndarray,
                     params: PlannerParams) -> np.ndarray:
    """Body check of a polygon base: how many cloud points (``points`` (N, 3), map) between
    ``floor_clearance`` (exclusive) and ``robot_height`` lie in the unpadded footprint at each
    stand point ``(xs, ys)`` turned to ``yaw`` (same shape). Returns counts of that shape."""
    z = points[:, 2]
    body = points[(z > params.floor_clearance) & (z <= params.robot_height), :2]
    xy = np.stack([np.ravel(xs), np.ravel(ys)], axis=1)
    shape = Footprint(polygon=params.footprint)
    counts = points_in_footprints(body, xy, np.ravel(yaw), shape)
    return np.asarray(counts, dtype=np.int64).reshape(np.shape(xs))

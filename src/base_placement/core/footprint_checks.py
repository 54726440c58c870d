"""The planner's checks of a polygon base at its stand points: the turned footprint against the
occupancy grid (the map check) and the turned body, tier by tier in height, against the cloud
(the body check).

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


def body_tiers(params: PlannerParams) -> tuple[tuple[float, float, Footprint], ...]:
    """The body's tiers as ``((low, high, outline), ...)``: cloud points with ``low < z <=
    high`` (m, map) count in ``outline`` (unpadded, ``base_link``). The footprint from
    ``floor_clearance`` up to the first of ``params.upper_body`` (or ``robot_height``), then
    each upper tier up to the next (the last up to ``robot_height``)."""
    upper = params.upper_body or ()
    lows = (params.floor_clearance,) + tuple(bottom for bottom, _ in upper)
    highs = lows[1:] + (params.robot_height,)
    polygons = (params.footprint,) + tuple(polygon for _, polygon in upper)
    return tuple((low, high, Footprint(polygon=polygon)) for low, high, polygon in zip(lows, highs, polygons))


def footprint_points(points: np.ndarray, xs: np.ndarray, ys: np.ndarray, yaw: np.ndarray,
                     params: PlannerParams, around: np.ndarray) -> np.ndarray:
    """Body check of a polygon base: how many cloud points (``points`` (N, 3), map) lie in the
    body at each stand point ``(xs, ys)`` turned to ``yaw`` (same shape), a point counting when
    it lies in the unpadded outline of the tier at its height (:func:`body_tiers`: the base's
    footprint from ``floor_clearance`` to ``robot_height`` unless the robot has an upper body).
    Returns counts of that shape.

    Per tier only the points in its height band and in the ring about ``around`` (the object's
    xy) that holds every try's circumscribed disc of the tier are looked at (a frame's points
    shrink ~3x; a table top above a low base meets only the small upper tiers)."""
    xy = np.stack([np.ravel(xs), np.ravel(ys)], axis=1)
    rho = np.hypot(xy[:, 0] - around[0], xy[:, 1] - around[1])
    z = points[:, 2]
    dx, dy = points[:, 0] - around[0], points[:, 1] - around[1]
    r2 = dx * dx + dy * dy
    counts = np.zeros(len(xy), dtype=np.int64)
    for low, high, shape in body_tiers(params):
        reach = shape.circumscribed_radius(padded=False)
        outer = (float(rho.max()) + reach) ** 2 + 1e-9 if len(rho) else 0.0
        inner = max(float(rho.min()) - reach, 0.0) ** 2 - 1e-9 if len(rho) else 0.0
        keep = (z > low) & (z <= high) & (r2 <= outer) & (r2 >= inner)
        counts += points_in_footprints(points[keep, :2], xy, np.ravel(yaw), shape)
    return counts.reshape(np.shape(xs))

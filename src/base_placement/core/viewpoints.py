"""Viewpoints: where the robot can stand to see a place on a table better than it does now.

A viewpoint is a base pose at one of a few horizontal distances from the place to see (nearer
than a first look from across the room: an active-stereo camera's depth error grows with the
square of the range), facing it, with

* the base free in the map, checked as the planner checks stand points (the round base's disc,
  the polygon turned to the heading, or a costmap's cost:
  :func:`~base_placement.core.map_checks.stand_points_free`), with room to turn on the spot
  there (on an occupancy map, the padded polygon's circumscribed disc free: the robot must turn
  to leave a viewpoint it drove into),
* a route to it from where the robot stands (:func:`~base_placement.core.map_checks.route_field`),
* a clear line of sight in the cloud seen so far: no point within ``sight_radius`` of the
  segment from the camera (above the base, at ``eye_height``) to the place, but for the points
  within ``target_clearance`` of the place (the object's own surface and what it stands on).

They are ranked by route length (the shortest drive first), then by the distance's place in
``distances`` (the first preferred). Frames: map, metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from base_placement.core import validate
from base_placement.core.errors import InvalidParameterError
from base_placement.core.grid import OccupancyGrid
from base_placement.core.map_checks import route_field, stand_points_free
from base_placement.core.params import PlannerParams
from base_placement.core.pose import Pose2D


@dataclass(frozen=True)
class ViewpointParams:
    """Where viewpoints are tried (metres, radians).

    ``distances``: horizontal distances from the place to see, in order of preference;
    ``bearing_step``: the bearings about the place are this far apart;
    ``sight_radius``: a cloud point this near the line of sight blocks it;
    ``target_clearance``: points this near the place never block (it and its support);
    ``max_views``: at most this many viewpoints are returned (the drives that may be tried).
    """

    distances: tuple[float, ...] = (0.9, 1.1)
    bearing_step: float = math.radians(10.0)
    sight_radius: float = 0.03
    target_clearance: float = 0.08
    max_views: int = 3

    def __post_init__(self) -> None:
        if not self.distances:
            raise InvalidParameterError("viewpoint distances must not be empty")
        for d in self.distances:
            validate.positive(d, "viewpoint distance", maximum=100.0)
        validate.positive(self.bearing_step, "bearing_step", maximum=math.pi)
        validate.positive(self.sight_radius, "sight_radius")
        validate.real(self.target_clearance, "target_clearance", minimum=0.0)
        if self.max_views < 1:
            raise InvalidParameterError(f"max_views must be at least 1, got {self.max_views}")


@dataclass(frozen=True)
class Viewpoint:
    """A base pose to look from (map), its horizontal ``distance`` (m) from the place and the
    ``route`` length (m) from where the robot stood."""

    pose: Pose2D
    distance: float
    route: float


def plan_viewpoints(place: np.ndarray, grid: OccupancyGrid, params: PlannerParams, start: Pose2D,
                    cloud: np.ndarray, eye_height: float,
                    view: ViewpointParams | None = None) -> list[Viewpoint]:
    """Viewpoints from which to see ``place`` (3,), best first (see the module); empty if none.

    ``params`` are the planner's (the base's footprint and map kind), ``start`` the robot's pose,
    ``cloud`` (N, 3) what it has seen (map frame), ``eye_height`` the camera's height (m)."""
    view = view or ViewpointParams()
    p = np.asarray(place, dtype=float).reshape(3)
    if not np.all(np.isfinite(p)):
        raise InvalidParameterError(f"the place to see must be 3 finite numbers, got {place!r}")
    n_bear = max(1, int(round(2.0 * math.pi / view.bearing_step)))
    bearing = np.arange(n_bear) * (2.0 * math.pi / n_bear)
    dist = np.asarray(view.distances, dtype=float)
    xs = p[0] + dist[:, None] * np.cos(bearing)[None, :]
    ys = p[1] + dist[:, None] * np.sin(bearing)[None, :]
    yaw = np.broadcast_to(np.arctan2(-np.sin(bearing), -np.cos(bearing))[None, :], xs.shape)  # facing it
    free = stand_points_free(xs, ys, np.ascontiguousarray(yaw), grid, params)
    if params.map_kind != "costmap" and params.footprint is not None:
        turn = params.base_footprint.circumscribed_radius(padded=True)
        free &= grid.discs_free(np.stack([xs.ravel(), ys.ravel()], axis=1), turn,
                                params.unknown_is_free).reshape(xs.shape)
    if not free.any():
        return []
    rows, cols = np.nonzero(free)
    xy = np.stack([xs[rows, cols], ys[rows, cols]], axis=1)
    route = route_field(grid, np.array([start.x, start.y]), params).path_length(xy)
    ok = np.isfinite(route)
    rows, cols, xy, route = rows[ok], cols[ok], xy[ok], route[ok]
    if len(xy) == 0:
        return []
    clear = sight_clear(np.asarray(cloud, dtype=float).reshape(-1, 3), xy, eye_height, p, view)
    rows, cols, xy, route = rows[clear], cols[clear], xy[clear], route[clear]
    order = np.lexsort((rows, route))
    return [Viewpoint(Pose2D(float(xy[i, 0]), float(xy[i, 1]), float(yaw[rows[i], cols[i]])),
                      float(dist[rows[i]]), float(route[i])) for i in order[: view.max_views]]


def sight_clear(cloud: np.ndarray, eyes_xy: np.ndarray, eye_height: float, place: np.ndarray,
                view: ViewpointParams) -> np.ndarray:
    """Whether the segment from each eye (``eyes_xy`` (M, 2) at ``eye_height``) to ``place``
    (3,) passes no cloud point nearer than ``sight_radius``, ignoring the points within
    ``target_clearance`` of the place. (M,) bool. Map frame, metres."""
    eyes = np.column_stack([eyes_xy, np.full(len(eyes_xy), float(eye_height))])
    if len(cloud) == 0 or len(eyes) == 0:
        return np.ones(len(eyes), dtype=bool)
    reach = float(np.max(np.hypot(eyes_xy[:, 0] - place[0], eyes_xy[:, 1] - place[1]))) + view.sight_radius
    rel = cloud - place
    near = (rel[:, 0] ** 2 + rel[:, 1] ** 2 <= reach * reach) & (np.sum(rel * rel, axis=1)
                                                                  > view.target_clearance ** 2)
    z_lo = min(float(place[2]), float(eye_height)) - view.sight_radius
    near &= (cloud[:, 2] >= z_lo) & (cloud[:, 2] <= max(float(place[2]), float(eye_height)) + view.sight_radius)
    pts = rel[near]
    if len(pts) == 0:
        return np.ones(len(eyes), dtype=bool)
    clear = np.ones(len(eyes), dtype=bool)
    for i, eye in enumerate(eyes - place):  # a few dozen eyes; each a pass over the nearby points
        length2 = float(eye @ eye)
        s = np.clip(pts @ eye / length2, 0.0, 1.0)
        off = pts - s[:, None] * eye[None, :]
        clear[i] = not np.any(np.einsum("ij,ij->i", off, off) < view.sight_radius ** 2)
    return clear

"""Algorithm 1 of the paper: collision-free stand points around an object.

Directions are evenly spaced by ``angle_step`` around the object's floor projection; along each,
tries at ``d_min + k r_r`` (while below ``d_max``) are checked against the occupancy grid (a disc
of the navigation's radius, r_r plus ``footprint_padding``, must be free: the disc the robot's
navigation keeps free, so that no stand point is offered that it refuses), the robot-body box
and the arm corridor (each may hold at most ``k_obs`` cloud points; see
:mod:`base_placement.core.regions`). The first try that passes all
three checks becomes a candidate facing the object. The plan keeps every try for figures and
debugging; each try lists *all* checks it failed, not just the first.

For a base that is not round (``footprint``, a polygon) each try is turned to the heading the
stand point will have, the arm's reach direction (``arm_direction``) towards the object, and the
map and body checks take the turned polygon (:mod:`base_placement.core.footprint_checks`); on a
navigation costmap (``map_kind="costmap"``) the map check is the costmap's own
(:mod:`base_placement.core.map_checks`). A round base on an occupancy map is checked as above.

``strategy="reach"`` in :class:`~base_placement.core.params.PlannerParams` selects the second
code path, beyond the paper (:mod:`base_placement.core.reach_strategy`, its own checks in
:mod:`base_placement.core.reach_planner`): distances from the
robot's reachability model, the arm's swept volume instead of the corridor (reasons ``map``,
``body``, ``reach``, ``arm``), several candidates per direction, and, given where the robot
stands, a route to each try as part of the map check. The paper's path is unchanged.

The plan's records (:class:`PlacementPlan` and its tries) are defined in
:mod:`base_placement.core.placement` and handed on from here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from base_placement.core.carving import DepthView
from base_placement.core.cloud import as_cloud, count_non_finite_rows
from base_placement.core.errors import InvalidInputError, InvalidParameterError, MapError
from base_placement.core.footprint_checks import facing_yaw, footprint_points
from base_placement.core.grid import OccupancyGrid
from base_placement.core.map_checks import routes_from, stand_points_free
from base_placement.core.params import MAX_LENGTH, PlannerParams
from base_placement.core.placement import REACH_REASONS, REASONS, DirectionResult, PlacementPlan, PlacementTry
from base_placement.core.polar import BearingSectors, relative_columns, try_places
from base_placement.core.pose import Pose2D
from base_placement.core.reach_strategy import plan_reach
from base_placement.core.reachability import ReachabilityMap, shipped_map
from base_placement.core.regions import arm_z_band, own_radius, points_reach

__all__ = ["REACH_REASONS", "REASONS", "DirectionResult", "PlacementPlan", "PlacementTry", "check_arm_direction",
           "plan_placements", "validate_object"]


def check_arm_direction(model: ReachabilityMap, params: PlannerParams) -> None:
    """Refuse a reachability model computed for an arm that reaches in another direction than
    ``params.arm_direction`` (its stand points would face the object with the wrong side)."""
    direction = float(getattr(model.arm, "direction", 0.0))
    if abs(math.remainder(direction - params.arm_direction, 2.0 * math.pi)) > 1e-6:
        raise InvalidParameterError(
            f"the reachability model of {model.robot!r} is for an arm reaching at "
            f"{math.degrees(direction):.1f} deg in the base frame, but arm_direction is "
            f"{math.degrees(params.arm_direction):.1f} deg: use the robot's own model (or profile)")


def validate_object(object_position, object_size) -> tuple[np.ndarray, tuple[float, float]]:
    """Check the object's centre (3,) and (width, height); return them as floats."""
    pos = np.asarray(object_position, dtype=float).reshape(-1)
    if pos.shape != (3,) or not np.all(np.isfinite(pos)):
        raise InvalidInputError(f"object_position must be a finite (x, y, z), got {object_position!r}")
    size = np.asarray(object_size, dtype=float).reshape(-1)
    if size.shape != (2,) or not np.all(np.isfinite(size)) or np.any(size <= 0) or np.any(
            size > MAX_LENGTH):
        raise InvalidInputError(
            f"object_size must be a positive (width, height) in metres (at most {MAX_LENGTH:g}), "
            f"got {object_size!r}"
        )
    return pos, (float(size[0]), float(size[1]))


def plan_placements(
    *,
    object_position: np.ndarray,
    object_size: tuple[float, float],
    cloud: np.ndarray,
    grid: OccupancyGrid,
    params: PlannerParams | None = None,
    object_points: np.ndarray | None = None,
    reach_map: ReachabilityMap | None = None,
    start: Pose2D | None = None,
    views: Sequence[DepthView] = (),
    checks: Sequence[str] = REASONS,
) -> PlacementPlan:
    """Run Algorithm 1 and return every direction's tries and the accepted candidates.

    Args:
        object_position: centre (x, y, z) of the target object in ``map``, metres.
        object_size: (width, height) of the object, metres.
        cloud: (N, 3) points in ``map`` (NaN/inf rows are dropped and counted).
        grid: the occupancy grid in ``map``; the object must lie inside it.
        params: planner parameters (HSR-like defaults if omitted).
        object_points: (M, 3) points, map frame, that perception assigned to the target (they
            are usually also in ``cloud``). Their horizontal reach widens the region whose points
            count as the object's own; without them the footprint's circumcircle is used.
        reach_map: the robot's reachability model for ``strategy="reach"`` (default: the
            shipped model of the simulated HSR); unused by the paper's strategy.
        start: where the robot stands (map frame). With it the ``reach`` strategy's map check
            also asks for a route: a try the navigation cannot reach from ``start`` over the map
            inflated by ``navigation_radius`` fails ``map`` (a free pocket behind a gap narrower
            than the padded base; a start outside the map asks for none). Unused by the paper's
            strategy (Algorithm 1 as published).
        views: the looks (:class:`~base_placement.core.carving.DepthView`) the cloud was made
            from, if the caller has them. With them the ``reach`` strategy's stowed hand also
            keeps off the parts of the supporting surface the looks did not see (its bays,
            within the convex hull of what they saw: a piece of the table top hidden behind
            clutter); without them it keeps off the surface seen. Unused by the paper's strategy.
        checks: the checks (of :data:`REASONS`: ``map``, ``body``, ``arm``) a stand point must
            pass, for ablations (default: all; :meth:`PlacementPlan.with_checks`). The
            ``reach`` strategy's reach check always applies, and its reach and arm checks run
            only on the tries that pass the map and body checks among these.
    """
    params = params or PlannerParams()
    pos, (width, height) = validate_object(object_position, object_size)
    points = as_cloud(cloud)
    dropped = count_non_finite_rows(points)
    if len(points) == dropped:
        raise InvalidInputError(
            f"cloud is empty ({dropped} non-finite rows dropped); the planner needs the scene's points"
        )
    if not grid.contains(pos[:2]):
        x_min, x_max, y_min, y_max = grid.extent
        raise MapError(
            f"object at ({pos[0]:.3f}, {pos[1]:.3f}) is outside the map "
            f"(x {x_min:.2f}..{x_max:.2f}, y {y_min:.2f}..{y_max:.2f})"
        )

    if object_points is not None:
        object_points = as_cloud(object_points, name="object_points")
    own_r = own_radius(width, params.own_margin, points_reach(object_points, pos))
    if params.strategy == "reach":
        model = reach_map or shipped_map()  # the model of the robot the defaults are
        check_arm_direction(model, params)
        routes = None if start is None or not grid.contains(start.xy) else routes_from(grid, start.xy, params)
        required = _valid_checks(checks)
        plan = plan_reach(pos, width, height, points, dropped, own_r, grid, params, model, routes,
                           _valid_views(views), required)
        return plan if required == REASONS else plan.with_checks(required)

    angles = np.array(params.direction_angles())
    dists = np.array(params.try_distances())
    cos_a, sin_a, xs, ys = try_places(pos, angles, dists)
    yaw = None if params.footprint is None else facing_yaw(pos, xs, ys, params.arm_direction)
    map_ok = stand_points_free(xs, ys, yaw, grid, params)
    body_counts, arm_counts = _count_region_points(points, pos, width, height, own_r, cos_a, sin_a,
                                                   dists, params)
    if yaw is not None:  # the turned polygon, not the paper's body box
        body_counts = footprint_points(points, xs, ys, yaw, params, pos[:2])

    required = _valid_checks(checks)
    directions = []
    for i, angle in enumerate(angles):
        tries = []
        for k, d in enumerate(dists):
            reasons = tuple(
                name for name, failed in zip(
                    REASONS,
                    (not map_ok[i, k], body_counts[i, k] > params.k_obs, arm_counts[i, k] > params.k_obs),
                ) if failed
            )
            tries.append(PlacementTry(float(xs[i, k]), float(ys[i, k]), float(d), reasons,
                                      int(body_counts[i, k]), int(arm_counts[i, k]),
                                      None if yaw is None else float(yaw[i, k])))
            if not reasons:
                break
        directions.append(DirectionResult(float(angle), tuple(tries)))
    plan = PlacementPlan((float(pos[0]), float(pos[1]), float(pos[2])), (width, height), params,
                         tuple(directions), int(len(points) - dropped), dropped, own_r)
    return plan if required == REASONS else plan.with_checks(required)


def _valid_checks(checks: Sequence[str]) -> tuple[str, ...]:
    """``checks`` as a tuple in :data:`REASONS`' order (unknown names refused, naming them)."""
    if isinstance(checks, str):
        checks = (checks,)
    wanted = set(checks)
    unknown = sorted(wanted - set(REASONS))
    if unknown:
        raise InvalidInputError(f"unknown check(s) {', '.join(unknown)} (known: {', '.join(REASONS)})")
    return tuple(c for c in REASONS if c in wanted)


def _valid_views(views) -> tuple[DepthView, ...]:
    """``views`` as a tuple of :class:`~base_placement.core.carving.DepthView` (refused with a
    message naming what it got otherwise)."""
    views = tuple(views or ())
    for view in views:
        if not isinstance(view, DepthView):
            raise InvalidInputError(f"views must be DepthView looks (depth, intrinsics, T_map_camera), got "
                                    f"{type(view).__name__}")
    return views


def _count_region_points(
    points: np.ndarray, pos: np.ndarray, width: float, height: float, own_r: float,
    cos_a: np.ndarray, sin_a: np.ndarray, dists: np.ndarray, params: PlannerParams,
    columns: tuple[np.ndarray, ...] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Points in each try's body box and arm corridor, shape (directions, tries) each
    (``columns``: :func:`~base_placement.core.polar.relative_columns` of the points, if the caller has them already).

    One pass over the cloud keeps only points that can fall in some region (height bands and an
    annulus around the object; NaN/inf rows fail every comparison and drop out here). Then, per
    direction, the lateral coordinate picks the points in that direction's lane and only those
    get an along-ray coordinate, compared against every try's interval.
    Comparisons use exactly the expressions of :mod:`base_placement.core.regions`.
    """
    r = params.robot_radius
    n_dir, n_try = len(cos_a), len(dists)
    z, dx, dy, rho2 = columns if columns is not None else relative_columns(points, pos)
    slack = 1.0 + 1e-9  # radius bounds only prune; the exact tests come later
    d_far = dists[-1]
    body_outer2 = ((d_far + r) ** 2 + r * r) * slack + 1e-12
    body_inner2 = max(dists[0] - r, 0.0) ** 2 / slack
    body_keep = (z > params.floor_clearance) & (z <= params.robot_height) & (rho2 <= body_outer2)
    if body_inner2 > 0.0:
        body_keep &= rho2 >= body_inner2
    z_low, z_high = arm_z_band(pos[2], height, params)
    arm_keep = (z >= z_low) & (z <= z_high) & (rho2 > own_r ** 2) & (
        rho2 <= (d_far * d_far + width * width / 4.0) * slack + 1e-12)

    body = np.zeros((n_dir, n_try), dtype=np.int64)
    arm = np.zeros((n_dir, n_try), dtype=np.int64)
    b_idx, a_idx = np.flatnonzero(body_keep), np.flatnonzero(arm_keep)
    sectors = BearingSectors(dx[b_idx], dy[b_idx], r, dists[0] - r)
    ax, ay = dx[a_idx], dy[a_idx]
    for i in range(n_dir):
        c, sn = cos_a[i], sin_a[i]
        bx, by = sectors.around(float(np.arctan2(sn, c)))
        # t = -dx sin + dy cos, written as dy cos - dx sin: the same IEEE result.
        lane = np.flatnonzero(np.abs(by * c - bx * sn) <= r)
        s = bx[lane] * c + by[lane] * sn
        for k, d in enumerate(dists):
            body[i, k] = np.count_nonzero(np.abs(s - d) <= r)
        lane = np.flatnonzero(np.abs(ay * c - ax * sn) <= width / 2.0)
        s = ax[lane] * c + ay[lane] * sn
        s = s[s >= 0.0]
        for k, d in enumerate(dists):
            arm[i, k] = np.count_nonzero(s <= d)
    return body, arm

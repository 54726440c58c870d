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
code path, beyond the paper (:mod:`base_placement.core.reach_planner`): distances from the
robot's reachability model, the arm's swept volume instead of the corridor (reasons ``map``,
``body``, ``reach``, ``arm``), several candidates per direction, and, given where the robot
stands, a route to each try as part of the map check. The paper's path is unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from base_placement.core.approach import straight_in
from base_placement.core.carving import DepthView
from base_placement.core.cloud import as_cloud, count_non_finite_rows
from base_placement.core.errors import InvalidInputError, InvalidParameterError, MapError
from base_placement.core.footprint_checks import facing_yaw, footprint_points
from base_placement.core.grid import OccupancyGrid
from base_placement.core.map_checks import Routes, routes_from, stand_points_free
from base_placement.core.params import MAX_LENGTH, MAX_TRIES, PlannerParams
from base_placement.core.pose import Pose2D
from base_placement.core.reach_planner import reach_checks, reach_distances, stand_yaw, window_distances
from base_placement.core.planar_arm import ArmGeometry
from base_placement.core.reachability import ReachabilityMap, shipped_map
from base_placement.core.regions import arm_z_band, own_radius, points_reach

REASONS = ("map", "body", "arm")
#: The ``reach`` strategy's checks, in the order a try lists them.
REACH_REASONS = ("map", "body", "reach", "arm")
#: The reasons of each combination of failed ``reach`` checks, indexed by its bits (bit j: REACH_REASONS[j]).
_REASON_SETS = tuple(tuple(name for j, name in enumerate(REACH_REASONS) if bits >> j & 1)
                     for bits in range(1 << len(REACH_REASONS)))


@dataclass(frozen=True)
class PlacementTry:
    """One stand point tried along a direction (map frame, metres).

    ``reasons`` lists the failed checks (``"map"``, ``"body"``, ``"arm"``, and ``"reach"`` for
    the ``reach`` strategy); empty if accepted. ``body_points``/``arm_points`` count the cloud
    points found in the body box / arm corridor (``reach``: the arm's swept volume). The
    ``reach`` strategy also fills ``yaw`` (the stand point's heading, rad, map), ``margin``
    (signed reach margin, m), ``grasp`` (``"top"``/``"side"``, None if none is feasible) and
    the grasp's ``pitch`` (rad) and arm ``branch``, and ``gap`` (m): how far ahead of the base
    centre the supporting surface begins in the arm's lane (the reachability model's gap). A
    try the map or body check refused was not checked further: its ``margin``, ``gap`` and
    ``grasp`` are None and its reasons do not say ``reach`` or ``arm``.
    """

    x: float
    y: float
    distance: float
    reasons: tuple[str, ...]
    body_points: int
    arm_points: int
    yaw: float | None = None
    margin: float | None = None
    grasp: str | None = None
    pitch: float | None = None
    branch: int | None = None
    gap: float | None = None

    @property
    def accepted(self) -> bool:
        return not self.reasons


@dataclass(frozen=True)
class DirectionResult:
    """The tries made along one radial direction (``angle`` in radians, map frame).

    ``kept`` (``reach`` strategy) indexes the tries that became candidates, best margin first;
    None means the paper's rule (the last try, if accepted). ``edge`` (``reach``) is the measured
    near edge of the supporting surface, metres from the object along the direction.
    """

    angle: float
    tries: tuple[PlacementTry, ...]
    kept: tuple[int, ...] | None = None
    edge: float | None = None

    @property
    def accepted(self) -> PlacementTry | None:
        """The (best) try that became a candidate, if any (paper: always the last one tried)."""
        if self.kept is not None:
            return self.tries[self.kept[0]] if self.kept else None
        return self.tries[-1] if self.tries and self.tries[-1].accepted else None

    @property
    def kept_tries(self) -> list[PlacementTry]:
        """Every try that became a candidate (paper: at most one)."""
        if self.kept is not None:
            return [self.tries[k] for k in self.kept]
        return [self.tries[-1]] if self.accepted is not None else []


@dataclass(frozen=True)
class PlacementPlan:
    """Result of :func:`plan_placements`.

    Attributes:
        object_position: (x, y, z) of the object's centre, map frame.
        object_size: (width, height) of the object, metres.
        params: the planner parameters used (with the derived ``angle_step``).
        directions: every direction with every try, in angle order.
        cloud_points: finite cloud points used; ``dropped_points``: NaN/inf rows removed.
        own_radius: horizontal radius (m) around the object within which cloud points were taken
            as its own and left out of the arm corridors (:func:`~base_placement.core.regions.own_radius`).
        arm: the reach model's arm (``reach`` strategy).
        checks: the checks (of :data:`REASONS`) a stand point had to pass. The ``reach``
            strategy runs its reach and arm checks only on the tries whose map and body checks
            (those of them in ``checks``) passed: the other tries have no margin, gap or grasp.
    """

    object_position: tuple[float, float, float]
    object_size: tuple[float, float]
    params: PlannerParams
    directions: tuple[DirectionResult, ...]
    cloud_points: int
    dropped_points: int
    own_radius: float = 0.0
    arm: ArmGeometry | None = None
    checks: tuple[str, ...] = REASONS

    @property
    def candidates(self) -> list[Pose2D]:
        """Accepted stand points: one per direction that has one, facing the object (paper), or
        up to ``reach_keep`` per direction, arm plane through the object (``reach``)."""
        ox, oy = self.object_position[:2]
        return [
            Pose2D(t.x, t.y, math.atan2(oy - t.y, ox - t.x) - self.params.arm_direction if t.yaw is None else t.yaw)
            for _, t in self.candidate_directions
        ]

    def with_checks(self, checks: frozenset[str] | set[str] | tuple[str, ...]) -> PlacementPlan:
        """The plan Algorithm 1 would have made with only ``checks`` (a subset of :data:`REASONS`),
        for ablations such as "no RGB-D checks" (``{"map"}``) or "no map check"
        (``{"body", "arm"}``).

        Exact, not approximate: every try lists all the checks it failed, and with fewer checks a
        direction's first acceptable try comes at or before the one taken with all of them, so
        each direction is cut at its first try that passes ``checks``; reasons outside ``checks``
        are dropped.
        """
        checks = frozenset(checks)
        unknown = sorted(checks - set(REASONS))
        if unknown:
            raise InvalidInputError(f"unknown check(s) {', '.join(unknown)} (known: {', '.join(REASONS)})")
        if self.params.strategy == "reach":
            return replace(self._reach_with_checks(checks | {"reach"}),
                           checks=tuple(c for c in REASONS if c in checks))
        directions = []
        for d in self.directions:
            tries = []
            for t in d.tries:
                kept = tuple(r for r in t.reasons if r in checks)
                tries.append(replace(t, reasons=kept))
                if not kept:
                    break
            directions.append(DirectionResult(d.angle, tuple(tries)))
        return replace(self, directions=tuple(directions))

    def _reach_with_checks(self, checks: frozenset[str]) -> PlacementPlan:
        """:meth:`with_checks` of a ``reach`` plan: each try keeps its reasons in ``checks`` and
        the candidates are chosen again by margin. Exact when the plan's own map and body checks
        are all in ``checks`` (every try they let through was evaluated); otherwise refused:
        plan with ``checks`` instead (:func:`plan_placements`)."""
        skipped = sorted({"map", "body"} & set(self.checks) - checks)
        if skipped and any(t.margin is None for d in self.directions for t in d.tries):
            raise InvalidInputError(
                f"this reach plan checked reach and arm only where {' and '.join(skipped)} passed; "
                f"plan with checks={tuple(sorted(checks - {'reach'}))} instead")
        directions = []
        for d in self.directions:
            tries = tuple(replace(t, reasons=tuple(r for r in t.reasons if r in checks)) for t in d.tries)
            ok = [k for k, t in enumerate(tries) if t.accepted]
            kept = tuple(sorted(ok, key=lambda k: (-tries[k].margin, k))[:self.params.reach_keep])
            directions.append(replace(d, tries=tries, kept=kept))
        return replace(self, directions=tuple(directions))

    @property
    def candidate_directions(self) -> list[tuple[DirectionResult, PlacementTry]]:
        """``(direction, accepted try)`` pairs, in the same order as :attr:`candidates`."""
        return [(d, t) for d in self.directions for t in d.kept_tries]

    @property
    def candidate_margins(self) -> dict[Pose2D, float]:
        """Reach margin (m) of each candidate (``reach`` strategy; empty for the paper's)."""
        return {c: t.margin for c, (_, t) in zip(self.candidates, self.candidate_directions)
                if t.margin is not None}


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
        plan = _plan_reach(pos, width, height, points, dropped, own_r, grid, params, model, routes,
                           _valid_views(views), required)
        return plan if required == REASONS else plan.with_checks(required)

    angles = np.array(params.direction_angles())
    dists = np.array(params.try_distances())
    cos_a, sin_a, xs, ys = _try_places(pos, angles, dists)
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


def _try_places(pos: np.ndarray, angles: np.ndarray, dists: np.ndarray) -> tuple[np.ndarray, ...]:
    """Every try's place: ``(cos, sin, x, y)`` with ``cos``/``sin`` (directions,) and ``x``/``y``
    (directions, tries); map frame, metres.

    ``math.cos``/``sin`` (libm), not NumPy's SIMD versions, so results match the reference to the bit.
    """
    cos_a = np.array([math.cos(a) for a in angles])
    sin_a = np.array([math.sin(a) for a in angles])
    xs = pos[0] + dists[None, :] * cos_a[:, None]
    ys = pos[1] + dists[None, :] * sin_a[:, None]
    return cos_a, sin_a, xs, ys


def _plan_reach(pos: np.ndarray, width: float, height: float, points: np.ndarray, dropped: int,
                own_r: float, grid: OccupancyGrid, params: PlannerParams,
                model: ReachabilityMap, routes: Routes | None = None,
                views: tuple[DepthView, ...] = (), required: tuple[str, ...] = REASONS) -> PlacementPlan:
    """The ``reach`` strategy: every try at the model's distances is checked (map, with a route
    in ``routes`` if given; body; where those of ``required`` passed, reach and swept arm); the
    accepted ones with the largest margins
    become candidates. With none (or none whose margin reaches ``reach_sure_margin``: then the
    plan whose best candidate has the larger margin is kept), once more with directions
    ``reach_refine_step`` apart (if finer than ``angle_step``), and with none again, along those directions at every distance of
    the model's own axis over the band (:func:`~base_placement.core.reach_planner.window_distances`:
    a feasible window narrower than ``reach_step`` is not stepped over). The first two passes
    take the cloud's points near the object (:func:`near_cloud`), gathered once."""
    dists = reach_distances(model, pos[2] - height / 2.0, height, params.reach_step)
    near = near_cloud(points, pos, near_radius(model, dists, params), params.floor_clearance)
    plan = _plan_reach_along(params.direction_angles(), pos, width, height, points, dropped, own_r,
                             grid, params, model, routes, near, dists, views, required)
    fine = params.reach_refine_step
    if (plan.candidates and _best_margin(plan) >= params.reach_sure_margin) or fine <= 0.0 or fine >= params.angle_step:
        return plan
    refined = _plan_reach_along(params.direction_angles(fine), pos, width, height, points, dropped, own_r,
                                grid, params, model, routes, near, dists, views, required)
    if not plan.candidates or _best_margin(refined) > _best_margin(plan) + 1e-6:
        plan = refined
    window = window_distances(model, pos[2] - height / 2.0, height)
    if plan.candidates or len(window) <= len(dists):  # the model's own distances: no window stepped over
        return plan
    near = near_cloud(points, pos, near_radius(model, window, params), params.floor_clearance)
    return _plan_reach_along(params.direction_angles(fine), pos, width, height, points, dropped, own_r,
                             grid, params, model, routes, near, window, views, required)


def _best_margin(plan: PlacementPlan) -> float:
    """The largest reach margin (m) of the plan's candidates (-inf with none)."""
    return max(plan.candidate_margins.values(), default=-math.inf)


def near_radius(model: ReachabilityMap, dists: np.ndarray, params: PlannerParams) -> float:
    """Horizontal distance (m) from the object beyond which no point can count in a ``reach``
    try at ``dists`` (m): the swept volume's reach (the farthest try plus the hand's half width
    and the arm's sideways offset, as :func:`~base_placement.core.reach_planner.reach_checks`
    takes it) or the farthest round footprint's far edge, whichever is larger."""
    arm = model.arm
    d_far = float(dists[-1])
    return max(d_far + arm.hand_half_width + abs(arm.offset_y), d_far + params.robot_radius)


def near_cloud(points: np.ndarray, pos: np.ndarray, radius: float, floor: float
               ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """The points (N, 3), map frame, above ``floor`` (m) and within ``radius`` (m, horizontally,
    widened by a relative 1e-9 for rounding) of ``pos``, in the cloud's order, and their
    :func:`relative_columns`: every point a ``reach`` try's checks can count, found in one pass
    over the cloud (NaN rows fail the test and drop out), in blocks of :data:`NEAR_BLOCK` points
    whose temporaries stay in the cache."""
    r2 = radius * radius * (1.0 + 1e-9) + 1e-12
    parts = []
    for start in range(0, len(points), NEAR_BLOCK):
        block = points[start:start + NEAR_BLOCK]
        dx = block[:, 0] - pos[0]
        dy = block[:, 1] - pos[1]
        dx *= dx
        dy *= dy
        dx += dy
        parts.append(np.flatnonzero((dx <= r2) & (block[:, 2] > floor)) + start)
    near = np.take(points, np.concatenate(parts) if parts else np.zeros(0, np.intp), axis=0)
    return near, relative_columns(near, pos)


#: Points per block of :func:`near_cloud`'s pass.
NEAR_BLOCK = 1 << 16


def _plan_reach_along(angles: np.ndarray, pos: np.ndarray, width: float, height: float,
                      points: np.ndarray, dropped: int, own_r: float, grid: OccupancyGrid,
                      params: PlannerParams, model: ReachabilityMap,
                      routes: Routes | None = None,
                      near: tuple[np.ndarray, tuple[np.ndarray, ...]] | None = None,
                      dists: np.ndarray | None = None, views: tuple[DepthView, ...] = (),
                      required: tuple[str, ...] = REASONS) -> PlacementPlan:
    """The ``reach`` strategy along the directions ``angles`` (radians, map frame); a try with
    no route in ``routes`` (the navigation's, from the robot) fails ``map``. ``near``: the
    :func:`near_cloud` of ``points`` for these tries, if the caller has it (None: the whole
    cloud is checked, the same plan more slowly); ``dists``: the model's try distances (m), if
    the caller has them; ``views``: the looks the cloud came from; ``required``: the checks a
    stand point must pass (:func:`plan_placements`)."""
    angles = np.asarray(angles, dtype=np.float64)
    if dists is None:
        dists = reach_distances(model, pos[2] - height / 2.0, height, params.reach_step)
    if len(angles) * len(dists) > MAX_TRIES:  # the paper's tries are bounded in PlannerParams
        raise InvalidParameterError(
            f"{len(angles)} directions (angle_step {params.angle_step:g} rad) x {len(dists)} reach "
            f"tries (reach_step {params.reach_step:g} m) = {len(angles) * len(dists):,} tries; at most "
            f"{MAX_TRIES:,} are planned: raise angle_step or reach_step")
    cos_a, sin_a, xs, ys = _try_places(pos, angles, dists)
    near_points, columns = near if near is not None else (points, relative_columns(points, pos))
    yaw = stand_yaw(model, pos, xs, ys)
    map_ok = stand_points_free(xs, ys, yaw, grid, params)
    if routes is not None:
        routed = routes.reachable(np.stack([xs.ravel(), ys.ravel()], axis=1))
        map_ok = map_ok & routed.reshape(xs.shape)
    if params.footprint is None:
        body_counts = _count_body_discs(near_points, pos, cos_a, sin_a, dists, params, columns)
    else:
        body_counts = footprint_points(points, xs, ys, yaw, params, pos[:2])
    body_ok = body_counts <= params.k_obs
    # the reach and arm checks only where the required map and body checks passed
    todo = (map_ok if "map" in required else True) & (body_ok if "body" in required else True)
    checks = reach_checks(near_points, pos, height, own_r, params, model, cos_a, sin_a, dists, columns, views,
                          np.broadcast_to(todo, xs.shape))
    checked = ~np.isnan(checks.margin)
    feasible = checks.margin > 0
    failed = np.stack([~map_ok, ~body_ok, checked & ~feasible,
                       feasible & checks.arm_blocked(params.k_obs)], axis=-1)
    if params.drive == "differential" and params.footprint is not None and params.map_kind != "costmap":
        failed[..., 0] |= ~_parkable(xs, ys, yaw, ~failed.any(axis=-1) & checked, grid, params)
    code = (failed * (1 << np.arange(len(REACH_REASONS)))).sum(axis=-1).tolist()  # failed checks' bits
    margin = np.where(checked, np.where(np.isfinite(checks.margin), checks.margin, -1.0), np.nan).tolist()
    grasp = np.where(checks.top, "top", "side").tolist()
    columns_of = [a.tolist() for a in (xs, ys, body_counts, checks.arm_points, checks.yaw, checks.pitch,
                                       checks.branch, checks.gap, feasible, checked)]
    dist_list = dists.tolist()
    directions = []
    for i, angle in enumerate(angles.tolist()):
        x, y, body, arm_pts, yaw_i, pitch, branch, gap, ok_reach, seen = (c[i] for c in columns_of)
        tries = [PlacementTry(x[k], y[k], d, _REASON_SETS[code[i][k]], body[k], arm_pts[k], yaw_i[k],
                              margin[i][k] if seen[k] else None,
                              grasp[i][k] if ok_reach[k] else None, pitch[k] if ok_reach[k] else None,
                              branch[k] if ok_reach[k] else None, gap[k] if seen[k] else None)
                 for k, d in enumerate(dist_list)]
        ok = [k for k, c in enumerate(code[i]) if c == 0]
        kept = tuple(sorted(ok, key=lambda k: (-tries[k].margin, k))[:params.reach_keep])
        directions.append(DirectionResult(angle, tuple(tries), kept, float(checks.edge[i])))
    return PlacementPlan((float(pos[0]), float(pos[1]), float(pos[2])), (width, height), params,
                         tuple(directions), int(len(points) - dropped), dropped, own_r, model.arm,
                         required)


def _parkable(xs: np.ndarray, ys: np.ndarray, yaw: np.ndarray, todo: np.ndarray, grid: OccupancyGrid,
              params: PlannerParams) -> np.ndarray:
    """Where a differential base can park straight in (:func:`~base_placement.core.approach.straight_in`),
    asked only of the tries ``todo`` (every other check passed); True elsewhere. (directions, tries)."""
    ok = np.ones(xs.shape, dtype=bool)
    if todo.any():
        xy = np.stack([xs[todo], ys[todo]], axis=1)
        ok[todo] = straight_in(grid, xy, yaw[todo], params.base_footprint, params.unknown_is_free).found
    return ok


def _count_region_points(
    points: np.ndarray, pos: np.ndarray, width: float, height: float, own_r: float,
    cos_a: np.ndarray, sin_a: np.ndarray, dists: np.ndarray, params: PlannerParams,
    columns: tuple[np.ndarray, ...] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Points in each try's body box and arm corridor, shape (directions, tries) each
    (``columns``: :func:`relative_columns` of the points, if the caller has them already).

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
    sectors = _BearingSectors(dx[b_idx], dy[b_idx], r, dists[0] - r)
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


def _count_body_discs(points: np.ndarray, pos: np.ndarray, cos_a: np.ndarray, sin_a: np.ndarray,
                      dists: np.ndarray, params: PlannerParams,
                      columns: tuple[np.ndarray, ...]) -> np.ndarray:
    """The ``reach`` strategy's body check: points (directions, tries) in the robot's round
    footprint, the disc of ``robot_radius`` at each try, between ``floor_clearance`` and
    ``robot_height`` (the paper's body box is the square around it, which at a table's corner or
    beside its edge holds the table where the round base does not reach; what sticks out of the
    disc, the stowed hand, is in the swept volume). Per direction only the points in its lane
    count: a point at lateral offset ``t`` lies in the disc of a try at ``d`` when ``|s - d|`` is
    at most its half-chord ``sqrt(r^2 - t^2)``, so placing each chord's two ends among the
    (few, ascending) try distances and counting the places up counts them (no sort of points)."""
    r = params.robot_radius
    z, dx, dy, rho2 = columns
    d_far = dists[-1]
    keep = (z > params.floor_clearance) & (z <= params.robot_height) & (rho2 <= (d_far + r) ** 2 + 1e-9)
    if dists[0] > r:
        keep &= rho2 >= (dists[0] - r) ** 2 - 1e-9
    idx = np.flatnonzero(keep)
    # a disc of radius r centred d >= dists[0] from the object lies within asin(r / d) of its
    # direction's bearing, seen from the object: the window of the nearest disc holds them all
    sectors = _BearingSectors(dx[idx], dy[idx], r, dists[0])
    body = np.zeros((len(cos_a), len(dists)), dtype=np.int64)
    for i in range(len(cos_a)):  # a loop over directions; points and tries are vectorised
        c, sn = cos_a[i], sin_a[i]
        bx, by = sectors.around(float(np.arctan2(sn, c)))
        t = by * c - bx * sn
        lane = np.flatnonzero(np.abs(t) <= r)  # np.take, not boolean indexing: ~2x faster
        s = np.take(bx, lane) * c + np.take(by, lane) * sn
        t = np.take(t, lane)
        half = np.sqrt(np.maximum(r * r - t * t, 0.0))
        # in the disc: s - half <= d <= s + half (and s + half < d implies s - half < d)
        body[i] = _at_most(s - half, dists) - _below(s + half, dists)
    return body


def _at_most(values: np.ndarray, dists: np.ndarray) -> np.ndarray:
    """How many ``values`` are ``<= d`` for each of the ascending ``dists``: each value is placed
    among the few distances (no sort of the values) and the places are counted up."""
    first = np.searchsorted(dists, values, "left")  # values <= dists[k] exactly for k >= first
    return np.cumsum(np.bincount(first, minlength=len(dists) + 1))[:len(dists)]


def _below(values: np.ndarray, dists: np.ndarray) -> np.ndarray:
    """How many ``values`` are ``< d`` for each of the ascending ``dists`` (see :func:`_at_most`)."""
    first = np.searchsorted(dists, values, "right")  # values < dists[k] exactly for k >= first
    return np.cumsum(np.bincount(first, minlength=len(dists) + 1))[:len(dists)]


def relative_columns(points: np.ndarray, pos: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(z, dx, dy, rho2)`` of the points (N, 3) relative to ``pos``: heights (contiguous, so
    comparisons on them run ~3x faster), horizontal offsets and their squared length (m, m^2)."""
    z = points[:, 2].copy()
    dx = points[:, 0] - pos[0]
    dy = points[:, 1] - pos[1]
    return z, dx, dy, dx * dx + dy * dy


class _BearingSectors:
    """Points bucketed by bearing around the object, to hand each direction only the points
    that can lie in its body lane.

    A point in a body box of direction phi has ``|t| <= r`` and ``s >= s_min > 0``, so its bearing
    is within ``asin(r / s_min)`` of phi. Points are sorted into bearing buckets once (an integer
    counting sort); :meth:`around` returns the buckets covering that window plus one bucket of
    slack on each side, a superset that the exact lane test then filters. With ``s_min <= r`` the
    window is the whole circle.
    """

    BUCKETS = 64

    def __init__(self, dx: np.ndarray, dy: np.ndarray, r: float, s_min: float) -> None:
        self.half = math.asin(r / s_min) if s_min > r else math.pi
        self.scale = self.BUCKETS / (2.0 * math.pi)
        key = np.minimum(((np.arctan2(dy, dx) + math.pi) * self.scale).astype(np.int16),
                         self.BUCKETS - 1)
        order = np.argsort(key, kind="stable")
        self.dx, self.dy = dx[order], dy[order]
        self.bounds = np.searchsorted(key[order], np.arange(self.BUCKETS + 1))

    def around(self, bearing: float) -> tuple[np.ndarray, np.ndarray]:
        """``(dx, dy)`` of the points whose bearing may lie within the window around ``bearing``."""
        if self.half >= math.pi / 2:
            return self.dx, self.dy
        lo = math.floor((bearing - self.half + math.pi) * self.scale) - 1
        hi = math.floor((bearing + self.half + math.pi) * self.scale) + 1
        n = self.BUCKETS
        if lo >= 0 and hi < n:
            a, b = self.bounds[lo], self.bounds[hi + 1]
            return self.dx[a:b], self.dy[a:b]
        # the window wraps around +-pi: two slices
        lo, hi = lo % n, hi % n
        first = slice(self.bounds[lo], self.bounds[n])
        second = slice(self.bounds[0], self.bounds[hi + 1])
        return (np.concatenate([self.dx[first], self.dx[second]]),
                np.concatenate([self.dy[first], self.dy[second]]))

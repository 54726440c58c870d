"""The ``reach`` strategy's plan (:func:`plan_reach`): along every direction, every try at the
reachability model's distances gets the map check (with a route, given where the robot
stands) and the body check (the round base's disc, :func:`count_body_discs`, or the turned
polygon); where those passed, the reach and swept-arm checks of
:mod:`base_placement.core.reach_planner`; the accepted tries with the largest margins become
candidates. Finer directions and the model's own distances are tried only when the first pass
finds nothing sure. The points a try can count are gathered once per plan
(:func:`near_cloud`). Map frame, metres, radians."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from base_placement.core.approach import straight_in
from base_placement.core.carving import DepthView
from base_placement.core.errors import InvalidParameterError
from base_placement.core.footprint_checks import footprint_points
from base_placement.core.grid import OccupancyGrid
from base_placement.core.map_checks import Routes, stand_points_free
from base_placement.core.params import MAX_TRIES, PlannerParams
from base_placement.core.placement import REACH_REASONS, REASONS, DirectionResult, PlacementPlan, PlacementTry
from base_placement.core.polar import BearingSectors, relative_columns, try_places
from base_placement.core.reach_planner import reach_checks, reach_distances, stand_yaw, window_distances
from base_placement.core.reachability import ReachabilityMap

#: The reasons of each combination of failed ``reach`` checks, indexed by its bits (bit j: REACH_REASONS[j]).
_REASON_SETS = tuple(tuple(name for j, name in enumerate(REACH_REASONS) if bits >> j & 1)
                     for bits in range(1 << len(REACH_REASONS)))


def plan_reach(pos: np.ndarray, width: float, height: float, points: np.ndarray, dropped: int,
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
    a feasible window narrower than ``reach_step`` is not stepped over), and with none still, at
    those distances along the directions ``reach_fine_step`` apart between the refined ones (a
    pocket between two chairs, a corner's window for the stowed hand, narrower than the refined
    directions' spacing; the plan then holds both passes' directions). Every pass takes the
    cloud's points near the object (:func:`near_cloud`) and the round base's chords
    (:class:`BodyChords`), gathered once for all of them: a pass's checks count only the points
    within its own tries' reach, so the extra points of a wider pass change no count."""
    support = pos[2] - height / 2.0
    dists = reach_distances(model, support, height, params.reach_step)
    window = window_distances(model, support, height)
    widest = window if len(window) > len(dists) else dists  # the last pass's, if it comes to it
    lo, hi = min(float(dists[0]), float(widest[0])), max(float(dists[-1]), float(widest[-1]))
    near = near_cloud(points, pos, near_radius(model, np.array([lo, hi]), params), params.floor_clearance)
    chords = BodyChords(near[1], params, lo, hi) if params.footprint is None else None
    plan = plan_reach_along(params.direction_angles(), pos, width, height, points, dropped, own_r,
                            grid, params, model, routes, near, dists, views, required, chords)
    fine = params.reach_refine_step
    if (plan.candidates and _best_margin(plan) >= params.reach_sure_margin) or fine <= 0.0 or fine >= params.angle_step:
        return plan
    refined = plan_reach_along(params.direction_angles(fine), pos, width, height, points, dropped, own_r,
                               grid, params, model, routes, near, dists, views, required, chords)
    if not plan.candidates or _best_margin(refined) > _best_margin(plan) + 1e-6:
        plan = refined
    if plan.candidates:
        return plan
    if len(window) > len(dists):  # the model's own distances: no window stepped over
        plan = plan_reach_along(params.direction_angles(fine), pos, width, height, points, dropped, own_r,
                                grid, params, model, routes, near, window, views, required, chords)
    finest = params.reach_fine_step
    if plan.candidates or finest <= 0.0 or finest >= fine:
        return plan
    between = _between(params.direction_angles(finest), params.direction_angles(fine))
    if len(between) * len(widest) > MAX_TRIES:
        return plan
    return _merged(plan, plan_reach_along(between, pos, width, height, points, dropped, own_r, grid, params, model,
                                          routes, near, widest, views, required, chords))


def _between(angles: np.ndarray, taken: np.ndarray) -> np.ndarray:
    """The ``angles`` (rad) that are not (to a micro-radian) among ``taken``."""
    taken = np.asarray(taken, dtype=np.float64)
    gap = np.abs(np.angle(np.exp(1j * (np.asarray(angles)[:, None] - taken[None, :]))))
    return np.asarray(angles)[(gap > 1e-6).all(axis=1)]


def _merged(plan: PlacementPlan, more: PlacementPlan) -> PlacementPlan:
    """``plan``'s directions and ``more``'s, in angle order (the fine pass's plan also keeps the
    refined directions' tries: every direction the plan looked along is in it)."""
    directions = sorted((*plan.directions, *more.directions), key=lambda d: d.angle)
    return replace(more, directions=tuple(directions))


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
    :func:`~base_placement.core.polar.relative_columns`: every point a ``reach`` try's checks can count, found in one pass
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


def plan_reach_along(angles: np.ndarray, pos: np.ndarray, width: float, height: float,
                      points: np.ndarray, dropped: int, own_r: float, grid: OccupancyGrid,
                      params: PlannerParams, model: ReachabilityMap,
                      routes: Routes | None = None,
                      near: tuple[np.ndarray, tuple[np.ndarray, ...]] | None = None,
                      dists: np.ndarray | None = None, views: tuple[DepthView, ...] = (),
                      required: tuple[str, ...] = REASONS, chords: BodyChords | None = None) -> PlacementPlan:
    """The ``reach`` strategy along the directions ``angles`` (radians, map frame); a try with
    no route in ``routes`` (the navigation's, from the robot) fails ``map``. ``near``: the
    :func:`near_cloud` of ``points`` for these tries, if the caller has it (None: the whole
    cloud is checked, the same plan more slowly); ``dists``: the model's try distances (m), if
    the caller has them; ``views``: the looks the cloud came from; ``required``: the checks a
    stand point must pass (:func:`~base_placement.core.planner.plan_placements`); ``chords``: the
    round base's :class:`BodyChords` for ``near``'s points, if the caller keeps them between
    passes (None: made here)."""
    angles = np.asarray(angles, dtype=np.float64)
    if dists is None:
        dists = reach_distances(model, pos[2] - height / 2.0, height, params.reach_step)
    if len(angles) * len(dists) > MAX_TRIES:  # the paper's tries are bounded in PlannerParams
        raise InvalidParameterError(
            f"{len(angles)} directions (angle_step {params.angle_step:g} rad) x {len(dists)} reach "
            f"tries (reach_step {params.reach_step:g} m) = {len(angles) * len(dists):,} tries; at most "
            f"{MAX_TRIES:,} are planned: raise angle_step or reach_step")
    cos_a, sin_a, xs, ys = try_places(pos, angles, dists)
    near_points, columns = near if near is not None else (points, relative_columns(points, pos))
    yaw = stand_yaw(model, pos, xs, ys)
    map_ok = stand_points_free(xs, ys, yaw, grid, params)
    if routes is not None:
        routed = routes.reachable(np.stack([xs.ravel(), ys.ravel()], axis=1))
        map_ok = map_ok & routed.reshape(xs.shape)
    if params.footprint is None:
        chords = chords if chords is not None else BodyChords(columns, params, float(dists[0]), float(dists[-1]))
        body_counts = chords.body_counts(cos_a, sin_a, dists)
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


def count_body_discs(points: np.ndarray, pos: np.ndarray, cos_a: np.ndarray, sin_a: np.ndarray,
                     dists: np.ndarray, params: PlannerParams,
                     columns: tuple[np.ndarray, ...]) -> np.ndarray:
    """The ``reach`` strategy's body check: points (directions, tries) in the robot's round
    footprint, the disc of ``robot_radius`` at each try, between ``floor_clearance`` and
    ``robot_height`` (the paper's body box is the square around it, which at a table's corner or
    beside its edge holds the table where the round base does not reach; what sticks out of the
    disc, the stowed hand, is in the swept volume). ``columns``: :func:`relative_columns` of
    ``points``; see :class:`BodyChords`."""
    return BodyChords(columns, params, float(dists[0]), float(dists[-1])).body_counts(cos_a, sin_a, dists)


class BodyChords:
    """The round base's body check (:func:`count_body_discs`) for the passes of one plan, whose
    tries lie between ``d_lo`` and ``d_hi`` (m) from the object, on the points of ``columns``
    (:func:`relative_columns`).

    Per direction only the points in its lane count: a point at lateral offset ``t`` lies in the
    disc of a try at ``d`` when ``|s - d|`` is at most its half-chord ``sqrt(r^2 - t^2)``, so
    placing each chord's two ends among the (few, ascending) try distances and counting the
    places up counts them (no sort of points). A direction's chord ends are found once and kept
    for the passes that come back to it (the window pass takes the refined pass's directions);
    the points are those of the widest pass, which a narrower pass's discs count the same."""

    def __init__(self, columns: tuple[np.ndarray, ...], params: PlannerParams, d_lo: float, d_hi: float) -> None:
        self._columns, self._params, self._range = columns, params, (d_lo, d_hi)
        self._r = params.robot_radius
        self._sectors: BearingSectors | None = None  # made when first asked for (_bearing_sectors)
        self._ends: dict[tuple[float, float], tuple[np.ndarray, np.ndarray]] = {}

    def body_counts(self, cos_a: np.ndarray, sin_a: np.ndarray, dists: np.ndarray) -> np.ndarray:
        """Points in each disc (directions, tries): the directions' unit vectors ``cos_a``,
        ``sin_a`` (map), the tries ``dists`` (m, ascending, within the chords' range)."""
        body = np.zeros((len(cos_a), len(dists)), dtype=np.int64)
        for i, (c, sn) in enumerate(zip(cos_a.tolist(), sin_a.tolist())):  # points and tries vectorised
            near_end, far_end = self._chord_ends(c, sn)
            # in the disc: s - half <= d <= s + half (and s + half < d implies s - half < d)
            body[i] = _at_most(near_end, dists) - _below(far_end, dists)
        return body

    def _bearing_sectors(self) -> BearingSectors:
        """The points that can lie in some disc (between the floor clearance and the body's
        height, in the annulus of the chords' range) by bearing, made once."""
        if self._sectors is None:
            r, params, (d_lo, d_hi) = self._r, self._params, self._range
            z, dx, dy, rho2 = self._columns
            keep = (z > params.floor_clearance) & (z <= params.robot_height) & (rho2 <= (d_hi + r) ** 2 + 1e-9)
            if d_lo > r:
                keep &= rho2 >= (d_lo - r) ** 2 - 1e-9
            idx = np.flatnonzero(keep)
            # a disc of radius r centred d >= d_lo from the object lies within asin(r / d) of its
            # direction's bearing, seen from the object: the window of the nearest disc holds them all
            self._sectors = BearingSectors(dx[idx], dy[idx], r, d_lo)
        return self._sectors

    def _chord_ends(self, c: float, sn: float) -> tuple[np.ndarray, np.ndarray]:
        """``(s - half, s + half)`` of the points in the lane of the direction ``(c, sn)``."""
        ends = self._ends.get((c, sn))
        if ends is None:
            r = self._r
            bx, by = self._bearing_sectors().around(math.atan2(sn, c))
            t = by * c - bx * sn
            lane = np.flatnonzero(np.abs(t) <= r)  # np.take, not boolean indexing: ~2x faster
            s = np.take(bx, lane) * c + np.take(by, lane) * sn
            t = np.take(t, lane)
            half = np.sqrt(np.maximum(r * r - t * t, 0.0))
            ends = self._ends[(c, sn)] = (s - half, s + half)
        return ends


def _at_most(values: np.ndarray, dists: np.ndarray) -> np.ndarray:
    """How many ``values`` are ``<= d`` for each of the ascending ``dists``: each value is placed
    among the few distances (no sort of the values) and the places are counted up."""
    first = np.searchsorted(dists, values, "left")  # values <= dists[k] exactly for k >= first
    return np.cumsum(np.bincount(first, minlength=len(dists) + 1))[:len(dists)]


def _below(values: np.ndarray, dists: np.ndarray) -> np.ndarray:
    """How many ``values`` are ``< d`` for each of the ascending ``dists`` (see :func:`_at_most`)."""
    first = np.searchsorted(dists, values, "right")  # values < dists[k] exactly for k >= first
    return np.cumsum(np.bincount(first, minlength=len(dists) + 1))[:len(dists)]

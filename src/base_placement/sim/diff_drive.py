"""Navigation for a differential-drive base with a polygon footprint (Stretch's), through physics.

A differential drive cannot move sideways, and a base whose origin is off its middle (Stretch's
is at its front, between the drive wheels) sweeps its circumscribed disc when it turns in place.
So the base turns only where that disc is free, and parks straight:

1. **Approach point** (:func:`approach_point`): from the goal, march along the goal's heading,
   backwards and forwards, while the padded footprint at the goal's heading stays free in the
   map (the straight drive into the goal sweeps those footprints), to the first pose whose
   circumscribed disc is free (where the base may turn). Beside a table the base stands
   side-on, so this runs along the table's edge to beyond its end.
2. **Route** to the approach point for the disc of the circumscribed radius
   (:func:`~base_placement.sim.navigation.plan_path`, with the overhead cost), so the base may
   turn anywhere on it.
3. **Drive** (:func:`drive_polyline`): turn in place towards each waypoint, drive straight to
   it correcting the heading as it goes, and at the approach point turn to the goal's heading
   and drive the last stretch straight, forwards or backwards, into the goal; a final turn
   takes out what is left of the heading error. The world's base velocity actuators are
   commanded with velocities along the heading only (a unicycle).

Reasons and results are :class:`~base_placement.sim.navigation.NavResult`'s; ``blocked`` when the
base stops moving while commanded (a chair the map does not show). Frames: ``map`` (== MuJoCo
world), metres, radians, seconds of simulated time.
"""

from __future__ import annotations

import math
import time

import numpy as np

from base_placement.core.approach import straight_in
from base_placement.core.footprint import Footprint, polygons_free
from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D, wrap_angle
from base_placement.sim.navigation import DriveLimits, NavResult, Path, goal_free, plan_path

#: Heading error (rad) beyond which the base turns in place before it drives on.
TURN_FIRST = math.radians(8.0)
#: A straight drive ends this close (m) to its target, along the heading.
ARRIVE_ALONG = 0.01


def footprint_free(grid: OccupancyGrid, pose: Pose2D, footprint: Footprint, unknown_is_free: bool = False,
                   overhead: OccupancyGrid | None = None,
                   overhead_footprint: tuple[float, float, float] | None = None) -> bool:
    """Is the padded ``footprint`` at ``pose`` free in ``grid`` (and, with ``overhead``, the
    ``overhead_footprint`` disc (x, y, r in the base frame) clear of overhead obstacles)?"""
    free = bool(polygons_free(grid, pose.xy[None, :], np.array([pose.yaw]), footprint, unknown_is_free)[0])
    return free and goal_free(grid, pose, 1e-6, True, overhead, overhead_footprint)


def approach_point(grid: OccupancyGrid, goal: Pose2D, footprint: Footprint, unknown_is_free: bool = False,
                   overhead: OccupancyGrid | None = None,
                   overhead_footprint: tuple[float, float, float] | None = None) -> tuple[Pose2D, bool] | None:
    """The nearest pose on the goal's heading line, behind or ahead of it, that the base can
    turn at and drive straight into the goal from
    (:func:`~base_placement.core.approach.straight_in`), the circle the ``overhead_footprint``
    disc sweeps there clear of ``overhead`` obstacles: ``(pose, reverse)`` (``reverse``: the pose
    lies ahead, the base backs into the goal), or None."""
    turn_ok = None
    if overhead is not None and overhead_footprint is not None:
        fx, fy, fr = overhead_footprint
        turn_ok = lambda xy: overhead.discs_free(xy, math.hypot(fx, fy) + fr, unknown_is_free=True)  # noqa: E731
    found = straight_in(grid, goal.xy[None, :], np.array([goal.yaw]), footprint, unknown_is_free, turn_ok)
    if not found.found[0]:
        return None
    run, reverse = float(found.run[0]), bool(found.reverse[0])
    heading = np.array([math.cos(goal.yaw), math.sin(goal.yaw)])
    at = goal.xy + (run if reverse else -run) * heading
    return Pose2D(float(at[0]), float(at[1]), goal.yaw), reverse


def navigate_differential(world, grid: OccupancyGrid, goal: Pose2D, footprint: Footprint, *,
                          overhead: OccupancyGrid | None = None,
                          overhead_footprint: tuple[float, float, float] | None = None,
                          limits: DriveLimits | None = None, timeout_s: float | None = None,
                          unknown_is_free: bool = False) -> NavResult:
    """Plan and drive the differential base to ``goal`` (see the module); fails with
    ``goal_not_free`` or ``no_path`` without moving."""
    start = world.base_pose()
    wall0 = time.perf_counter()
    if not footprint_free(grid, goal, footprint, unknown_is_free, overhead, overhead_footprint):
        return NavResult(False, "goal_not_free", start, 0.0, 0.0,
                         detail=f"the footprint at goal ({goal.x:.2f}, {goal.y:.2f}) is not free")
    approach = approach_point(grid, goal, footprint, unknown_is_free, overhead, overhead_footprint)
    if approach is None:
        return NavResult(False, "no_path", start, 0.0, 0.0, wall_s=time.perf_counter() - wall0,
                         detail=f"no straight approach to ({goal.x:.2f}, {goal.y:.2f}) from a place to turn")
    turn_at, reverse = approach
    route = plan_path(grid, start, Pose2D(turn_at.x, turn_at.y, goal.yaw), footprint.circumscribed_radius(),
                      overhead=overhead, unknown_is_free=unknown_is_free)
    if route is None:
        return NavResult(False, "no_path", start, 0.0, 0.0, wall_s=time.perf_counter() - wall0,
                         detail=f"no route from ({start.x:.2f}, {start.y:.2f}) to the approach point "
                                f"({turn_at.x:.2f}, {turn_at.y:.2f})")
    waypoints = np.vstack([route.waypoints, goal.xy])
    path = Path.through(waypoints, goal)
    return drive_polyline(world, path, goal, reverse_last=reverse, limits=limits, timeout_s=timeout_s)


def drive_polyline(world, path: Path, goal: Pose2D, *, reverse_last: bool = False,
                   limits: DriveLimits | None = None, timeout_s: float | None = None) -> NavResult:
    """Drive the unicycle base along ``path``'s waypoints (turn, then straight, per segment;
    the last one backwards if ``reverse_last``) and turn to ``goal``'s heading."""
    lim = limits or DriveLimits()
    wall0, t0 = time.perf_counter(), world.time
    timeout_s = timeout_s if timeout_s is not None else 2.0 * path.length_m / lim.max_speed + 20.0
    state = _Drive(world, lim, t0 + timeout_s)
    wp = np.asarray(path.waypoints, float)
    for i in range(1, len(wp)):
        if np.linalg.norm(wp[i] - world.base_pose().xy) < lim.position_tolerance:
            continue
        backwards = reverse_last and i == len(wp) - 1
        if not state.segment(wp[i], backwards):
            break
    else:
        state.turn_to(goal.yaw)
    world.set_base_velocity(0.0, 0.0, 0.0)
    world.step(state.n_sub)
    end = world.base_pose()
    state.track.append((world.time, end.x, end.y, end.yaw))
    arrived = state.reason is None and (np.linalg.norm(end.xy - goal.xy) <= 2 * lim.position_tolerance
                                        and abs(wrap_angle(goal.yaw - end.yaw)) <= 2 * lim.yaw_tolerance)
    reason = state.reason or (None if arrived else "timeout")
    detail = state.detail or ("" if arrived else f"ended at ({end.x:.2f}, {end.y:.2f}, {end.yaw:.2f})")
    return NavResult(reason is None, reason, end, path.length_m, world.time - t0, path,
                     time.perf_counter() - wall0, detail, np.array(state.track))


class _Drive:
    """The unicycle controller's state through one navigation: speed limits, the stall watch,
    the track."""

    def __init__(self, world, lim: DriveLimits, deadline: float) -> None:
        self.world, self.lim, self.deadline = world, lim, deadline
        self.n_sub = max(1, int(round(lim.control_dt / world.timestep)))
        self.dt = self.n_sub * world.timestep
        self.window = max(2, int(round(lim.stall_window_s / self.dt)))
        self.history: list[tuple[np.ndarray, float]] = []
        self.track: list[tuple[float, float, float, float]] = []
        self.v = self.w = 0.0
        self.reason: str | None = None
        self.detail = ""

    def _command(self, v: float, w: float) -> bool:
        """One control step towards speed ``v`` (m/s, along the heading) and turn rate ``w``;
        False when the time is up or the base has stalled."""
        lim, world = self.lim, self.world
        self.v += float(np.clip(v - self.v, -lim.max_accel * self.dt, lim.max_accel * self.dt))
        self.w += float(np.clip(w - self.w, -lim.max_yaw_accel * self.dt, lim.max_yaw_accel * self.dt))
        pose = world.base_pose()
        self.track.append((world.time, pose.x, pose.y, pose.yaw))
        world.set_base_velocity(self.v * math.cos(pose.yaw), self.v * math.sin(pose.yaw), self.w)
        world.step(self.n_sub)
        self.history.append((pose.xy, pose.yaw))
        if world.time > self.deadline:
            self.reason, self.detail = "timeout", "not at the goal in time"
            return False
        if len(self.history) > self.window:
            self.history.pop(0)
            moved = float(np.linalg.norm(self.history[-1][0] - self.history[0][0]))
            turned = abs(wrap_angle(self.history[-1][1] - self.history[0][1]))
            if abs(v) + abs(w) > 0.08 and moved < lim.stall_distance and turned < 0.05:
                touching = sorted({world.geom_name(g) for _, g, _ in world.robot_contacts()})
                self.reason = "blocked"
                self.detail = (f"base stalled at ({pose.x:.2f}, {pose.y:.2f})"
                               + (f" against {', '.join(touching)}" if touching else ""))
                return False
        return True

    def turn_to(self, yaw: float) -> bool:
        """Turn in place to ``yaw`` (rad, map)."""
        lim = self.lim
        while True:
            err = wrap_angle(yaw - self.world.base_pose().yaw)
            if abs(err) <= lim.yaw_tolerance and abs(self.w) < 0.05:
                return True
            rate = min(lim.max_yaw_rate, math.sqrt(2.0 * 0.8 * lim.max_yaw_accel * abs(err)), 3.0 * abs(err))
            if not self._command(0.0, math.copysign(rate, err)):
                return False

    def segment(self, target: np.ndarray, backwards: bool) -> bool:
        """Turn to face ``target`` (or away from it, ``backwards``), then drive straight to it."""
        lim = self.lim
        sign = -1.0 if backwards else 1.0

        def bearing(pose: Pose2D) -> float:
            d = target - pose.xy
            return math.atan2(d[1], d[0]) + (math.pi if backwards else 0.0)

        if abs(wrap_angle(bearing(self.world.base_pose()) - self.world.base_pose().yaw)) > TURN_FIRST:
            if not self.turn_to(bearing(self.world.base_pose())):
                return False
        while True:
            pose = self.world.base_pose()
            offset = target - pose.xy
            along = float(offset @ np.array([math.cos(pose.yaw), math.sin(pose.yaw)])) * sign
            if along <= ARRIVE_ALONG:
                return True
            err = wrap_angle(bearing(pose) - pose.yaw) if float(np.linalg.norm(offset)) > 0.05 else 0.0
            speed = min(lim.max_speed, math.sqrt(2.0 * 0.8 * lim.max_accel * along), 2.5 * along)
            if not self._command(sign * speed, float(np.clip(2.5 * err, -lim.max_yaw_rate, lim.max_yaw_rate))):
                return False

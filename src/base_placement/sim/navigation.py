"""Grid path planning for the round base and a path-following controller driven through physics.

Planning (:func:`plan_path`): the occupancy grid is inflated by the robot radius
(:meth:`OccupancyGrid.free_cells`), a minimum-cost 8-connected route is found with
scikit-image's :func:`skimage.graph.route_through_array` (geometric costs) over a cost map that
adds a clearance penalty near obstacles (so paths keep off walls and legs) and, optionally, a
penalty under overhead obstacles (a table top the 2D laser map does not show), and the route is
shortcut to a few waypoints wherever the straight segment crosses no dearer cell than the part
of the route it replaces.

Driving (:func:`drive`): a pure-pursuit controller in the world frame (the base is
omnidirectional) commands the velocity actuators ``base_x_vel``, ``base_y_vel``,
``base_yaw_vel`` with speed, yaw-rate and acceleration limits, slowing down on a
constant-deceleration profile to the goal, and turns toward the goal heading while moving. It
reports success once within the position and heading tolerances, ``blocked`` when the base stops
making progress while commanded to move (e.g. a chair that the map does not show), ``timeout``
when the time budget runs out.

Frames: ``map`` (== MuJoCo world), metres, radians, seconds of simulated time.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from skimage.graph import route_through_array

from base_placement.core.errors import InvalidParameterError
from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D, wrap_angle

NAV_REASONS = (None, "goal_not_free", "no_path", "blocked", "timeout")


@dataclass(frozen=True)
class Path:
    """A planned base path: ``waypoints`` (N, 2) in ``map`` from the start position to the goal
    position (N >= 2), the goal pose (heading to end with) and the polyline length in metres."""

    waypoints: np.ndarray
    goal: Pose2D
    length_m: float

    @classmethod
    def through(cls, waypoints: np.ndarray, goal: Pose2D) -> Path:
        """A path along ``waypoints`` (N, 2) ending at ``goal`` (its last waypoint is replaced by the goal)."""
        pts = np.array(waypoints, dtype=float).reshape(-1, 2)
        if len(pts) == 1:
            pts = np.vstack([pts, goal.xy])
        pts[-1] = goal.xy
        pts.setflags(write=False)
        return cls(pts, goal, float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()))


@dataclass(frozen=True)
class NavResult:
    """Outcome of one navigation: ``reason`` is None on success, else one of ``goal_not_free``,
    ``no_path``, ``blocked``, ``timeout``; ``final_pose`` is read from the physics;
    ``path_length_m`` the planned path's length (0 without a path); ``duration_s`` simulated
    seconds spent driving; ``wall_s`` real seconds; ``detail`` a human-readable note; ``track``
    (N, 4) rows of (simulated time, x, y, yaw) of the base at each control step while it drove
    (None when it did not drive), for recordings."""

    success: bool
    reason: str | None
    final_pose: Pose2D
    path_length_m: float
    duration_s: float
    path: Path | None = None
    wall_s: float = 0.0
    detail: str = ""
    track: np.ndarray | None = None

    def as_dict(self) -> dict:
        return {"success": self.success, "reason": self.reason, "final_pose": self.final_pose.as_dict(),
                "path_length_m": self.path_length_m, "duration_s": self.duration_s,
                "wall_s": self.wall_s, "detail": self.detail}


# -- planning -----------------------------------------------------------------------------------
def goal_free(grid: OccupancyGrid, goal: Pose2D, robot_radius: float, unknown_is_free: bool = False,
              overhead: OccupancyGrid | None = None,
              overhead_footprint: tuple[float, float, float] | None = None) -> bool:
    """Is the robot's footprint at ``goal`` free?

    The base disc of ``robot_radius`` at the goal position must be free in ``grid`` (the laser
    map). With ``overhead`` and ``overhead_footprint = (x, y, r)`` (a disc in the base frame, e.g.
    the torso), that disc at the goal pose must also be clear of overhead obstacles (so a goal
    under the table top is rejected while one with only the low base reaching under it is not).
    """
    if not bool(grid.discs_free(goal.xy[None, :], robot_radius, unknown_is_free)[0]):
        return False
    if overhead is None or overhead_footprint is None:
        return True
    fx, fy, fr = overhead_footprint
    c, s = math.cos(goal.yaw), math.sin(goal.yaw)
    centre = np.array([[goal.x + c * fx - s * fy, goal.y + s * fx + c * fy]])
    return bool(overhead.discs_free(centre, fr, unknown_is_free=True)[0])


def _cost_map(grid: OccupancyGrid, free: np.ndarray, robot_radius: float, margin: float,
              weight: float, unknown_is_free: bool, overhead: OccupancyGrid | None,
              overhead_weight: float) -> np.ndarray:
    """Per-cell traversal cost per metre: 1, plus up to ``weight`` within ``margin`` of the
    inflated obstacles, plus ``overhead_weight`` where an overhead obstacle is within
    ``robot_radius``; inf where the disc is not free."""
    blocked = grid.blocked(unknown_is_free)
    clearance = (ndimage.distance_transform_edt(~blocked) * grid.resolution if blocked.any()
                 else np.full(blocked.shape, np.inf))
    near = np.clip((robot_radius + margin - clearance) / max(margin, 1e-9), 0.0, 1.0)
    cost = 1.0 + weight * near ** 2
    if overhead is not None:
        if overhead.data.shape != grid.data.shape or not np.allclose(overhead.origin, grid.origin) \
                or not math.isclose(overhead.resolution, grid.resolution):
            raise InvalidParameterError("the overhead grid must have the same shape, origin and "
                                        "resolution as the occupancy grid")
        under = ~overhead.free_cells(robot_radius, unknown_is_free=True)
        cost = cost + overhead_weight * under
    return np.where(free, cost, np.inf)


def _nearest_free(free: np.ndarray, cell: np.ndarray, max_cells: float) -> np.ndarray | None:
    """The free cell nearest to ``cell`` (row, col) within ``max_cells``, or None."""
    dist, (rows, cols) = ndimage.distance_transform_edt(~free, return_indices=True)
    r, c = int(cell[0]), int(cell[1])
    if dist[r, c] > max_cells:
        return None
    return np.array([rows[r, c], cols[r, c]])


def _segment_cost_ok(grid: OccupancyGrid, cost: np.ndarray, a: np.ndarray, b: np.ndarray,
                     max_cost: float) -> bool:
    """Does the straight segment a -> b stay inside the map on cells costing at most ``max_cost``?"""
    n = max(2, int(math.ceil(np.linalg.norm(b - a) / (0.25 * grid.resolution))) + 1)
    pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    cells = grid.world_to_cell(pts)
    inside = ((cells[:, 0] >= 0) & (cells[:, 0] < grid.height) & (cells[:, 1] >= 0)
              & (cells[:, 1] < grid.width))
    return bool(inside.all() and (cost[cells[:, 0], cells[:, 1]] <= max_cost + 1e-9).all())


def _shortcut(grid: OccupancyGrid, cost: np.ndarray, pts: np.ndarray, route_cost: np.ndarray) -> np.ndarray:
    """Greedy line-of-sight shortcutting of a dense route (M, 2) to waypoints (N, 2): a segment
    may replace part of the route when it crosses no cell dearer than the worst cell it replaces
    (so it stays free, and no closer to obstacles or further under overhead ones)."""
    keep = [0]
    i = 0
    while i < len(pts) - 1:
        j = i + 1
        while j + 1 < len(pts) and _segment_cost_ok(grid, cost, pts[i], pts[j + 1],
                                                   float(route_cost[i:j + 2].max())):
            j += 1
        keep.append(j)
        i = j
    return pts[keep]


def plan_path(grid: OccupancyGrid, start: Pose2D, goal: Pose2D, robot_radius: float, *,
              overhead: OccupancyGrid | None = None, clearance_margin: float = 0.15,
              clearance_weight: float = 4.0, overhead_weight: float = 30.0,
              unknown_is_free: bool = False) -> Path | None:
    """A collision-free path for a disc of ``robot_radius`` (m) from ``start`` to ``goal``, or None.

    None when the goal is not free (see :func:`goal_free`) or no route exists. A start that is
    not free (the robot already touching the inflated zone) is moved to the nearest free cell
    within one robot radius. Cells closer than ``robot_radius + clearance_margin`` to an obstacle
    cost up to ``1 + clearance_weight`` per metre, so routes keep some distance when they can;
    cells within ``robot_radius`` of an ``overhead`` obstacle (see
    :func:`base_placement.sim.mapping.overhead_grid`) cost ``overhead_weight`` more, so the base
    only goes under a table top where the goal itself is.
    """
    if not (math.isfinite(robot_radius) and robot_radius > 0):
        raise InvalidParameterError(f"robot_radius must be a positive distance in metres, got {robot_radius!r}")
    if not goal_free(grid, goal, robot_radius, unknown_is_free) or not grid.contains(start.xy):
        return None
    free = grid.free_cells(robot_radius, unknown_is_free)
    cost = _cost_map(grid, free, robot_radius, clearance_margin, clearance_weight, unknown_is_free,
                     overhead, overhead_weight)
    cells_at = []
    for xy, slack in ((start.xy, robot_radius / grid.resolution), (goal.xy, 1.5)):
        cell = grid.world_to_cell(xy)
        if not free[cell[0], cell[1]]:  # e.g. the robot already inside the inflated zone
            cell = _nearest_free(free, cell, slack)
            if cell is None:
                return None
        cells_at.append(tuple(int(v) for v in cell))
    try:
        route, _ = route_through_array(cost, cells_at[0], cells_at[1], fully_connected=True, geometric=True)
    except ValueError:
        return None
    cells = np.asarray(route)
    pts = grid.cell_to_world(cells)
    pts[0], pts[-1] = start.xy, goal.xy
    if len(pts) == 1:
        pts = np.vstack([start.xy, goal.xy])
        cells = np.vstack([cells, cells])
    route_cost = cost[cells[:, 0], cells[:, 1]]
    return Path.through(_shortcut(grid, cost, pts, route_cost), goal)


# -- driving ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DriveLimits:
    """Controller limits and tolerances (m, rad, s).

    Arrival: within ``position_tolerance`` and ``yaw_tolerance`` of the goal while moving slower
    than ``settle_speed`` (the final approach is proportional, 2.5 / s, so the base usually stops
    about ``settle_speed / 2.5`` from the goal). Stall: less than ``stall_distance`` of motion
    within ``stall_window_s`` while commanded to move.
    """

    max_speed: float = 0.5
    max_yaw_rate: float = 1.0
    max_accel: float = 1.0
    max_yaw_accel: float = 2.0
    lookahead: float = 0.35
    position_tolerance: float = 0.03
    yaw_tolerance: float = math.radians(3.0)
    control_dt: float = 0.02
    stall_window_s: float = 1.0
    stall_distance: float = 0.02
    settle_speed: float = 0.02

    def __post_init__(self) -> None:
        for name in ("max_speed", "max_yaw_rate", "max_accel", "max_yaw_accel", "lookahead",
                     "position_tolerance", "yaw_tolerance", "control_dt", "stall_window_s",
                     "stall_distance", "settle_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"DriveLimits.{name} must be positive, got {value!r}")


def _project(waypoints: np.ndarray, cum: np.ndarray, p: np.ndarray, s_min: float) -> float:
    """Arc length of the closest point to ``p`` on the polyline, not behind ``s_min``."""
    a, b = waypoints[:-1], waypoints[1:]
    ab = b - a
    seg_len2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / seg_len2, 0.0, 1.0)
    closest = a + t[:, None] * ab
    s = cum[:-1] + t * np.sqrt(seg_len2)
    d = np.linalg.norm(closest - p, axis=1) + np.where(s < s_min - 1e-6, 1e3, 0.0)
    return float(max(s[int(np.argmin(d))], s_min))


def _point_at(waypoints: np.ndarray, cum: np.ndarray, s: float) -> np.ndarray:
    """The point at arc length ``s`` (clamped) along the polyline."""
    s = float(np.clip(s, 0.0, cum[-1]))
    i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(waypoints) - 2))
    seg = cum[i + 1] - cum[i]
    t = 0.0 if seg <= 1e-12 else (s - cum[i]) / seg
    return waypoints[i] + t * (waypoints[i + 1] - waypoints[i])


def drive(world, path: Path, goal: Pose2D | None = None, *, limits: DriveLimits | None = None,
          timeout_s: float | None = None) -> NavResult:
    """Drive the simulated base along ``path`` to ``goal`` (default ``path.goal``) through physics.

    Returns a :class:`NavResult`: success within the tolerances, ``blocked`` when the base moved
    less than ``stall_distance`` (and turned < 0.05 rad) over ``stall_window_s`` while commanded
    to move, or ``timeout`` after ``timeout_s`` simulated seconds (default: 2 x the path at full
    speed + 10 s). The base is commanded to stop before returning.
    """
    lim = limits or DriveLimits()
    goal = goal or path.goal
    wall0, t0 = time.perf_counter(), world.time
    timeout_s = timeout_s if timeout_s is not None else 2.0 * path.length_m / lim.max_speed + 10.0
    wp = np.asarray(path.waypoints, dtype=float)
    wp = np.vstack([wp[:-1], goal.xy]) if len(wp) >= 2 else np.vstack([world.base_pose().xy, goal.xy])
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(wp, axis=0), axis=1))])
    n_sub = max(1, int(round(lim.control_dt / world.timestep)))
    dt = n_sub * world.timestep
    window = max(2, int(round(lim.stall_window_s / dt)))
    v_cmd, w_cmd, s_prog = np.zeros(2), 0.0, 0.0
    history: list[tuple[np.ndarray, float, float]] = []
    track: list[tuple[float, float, float, float]] = []
    reason, detail = "timeout", f"not at the goal after {timeout_s:.1f} s"
    while world.time - t0 < timeout_s:
        pose = world.base_pose()
        p = pose.xy
        track.append((world.time, pose.x, pose.y, pose.yaw))
        dist = float(np.linalg.norm(goal.xy - p))
        yaw_err = wrap_angle(goal.yaw - pose.yaw)
        speed = float(np.linalg.norm(world.base_velocity()[:2]))
        if dist <= lim.position_tolerance and abs(yaw_err) <= lim.yaw_tolerance and speed < lim.settle_speed:
            reason, detail = None, ""
            break
        s_prog = _project(wp, cum, p, s_prog)
        remaining = (cum[-1] - s_prog) + float(np.linalg.norm(_point_at(wp, cum, s_prog) - p))
        target = goal.xy if cum[-1] - s_prog <= lim.lookahead else _point_at(wp, cum, s_prog + lim.lookahead)
        to_target = target - p
        n = float(np.linalg.norm(to_target))
        v_mag = min(lim.max_speed, math.sqrt(2.0 * 0.8 * lim.max_accel * remaining), 2.5 * dist)
        v_des = to_target / n * v_mag if n > 1e-9 else np.zeros(2)
        w_des = float(np.clip(min(lim.max_yaw_rate, math.sqrt(2.0 * 0.8 * lim.max_yaw_accel * abs(yaw_err)),
                                  3.0 * abs(yaw_err)) * np.sign(yaw_err), -lim.max_yaw_rate, lim.max_yaw_rate))
        dv = v_des - v_cmd
        dv_n = float(np.linalg.norm(dv))
        if dv_n > lim.max_accel * dt:
            dv *= lim.max_accel * dt / dv_n
        v_cmd = v_cmd + dv
        w_cmd += float(np.clip(w_des - w_cmd, -lim.max_yaw_accel * dt, lim.max_yaw_accel * dt))
        world.set_base_velocity(float(v_cmd[0]), float(v_cmd[1]), w_cmd)
        world.step(n_sub)
        history.append((p, pose.yaw, float(np.linalg.norm(v_cmd)) + abs(w_cmd)))
        if len(history) > window:
            history.pop(0)
            moved = float(np.linalg.norm(history[-1][0] - history[0][0]))
            turned = abs(wrap_angle(history[-1][1] - history[0][1]))
            commanded = min(h[2] for h in history)
            if commanded > 0.08 and moved < lim.stall_distance and turned < 0.05:
                touching = sorted({world.geom_name(g) for _, g, _ in world.robot_contacts()})
                reason = "blocked"
                detail = (f"base stalled at ({p[0]:.2f}, {p[1]:.2f})"
                          + (f" against {', '.join(touching)}" if touching else ""))
                break
    world.set_base_velocity(0.0, 0.0, 0.0)
    world.step(n_sub)
    end = world.base_pose()
    track.append((world.time, end.x, end.y, end.yaw))
    return NavResult(reason is None, reason, end, path.length_m, world.time - t0,
                     path, time.perf_counter() - wall0, detail, np.array(track))


def navigate(world, grid: OccupancyGrid, goal: Pose2D, robot_radius: float, *,
             overhead: OccupancyGrid | None = None,
             overhead_footprint: tuple[float, float, float] | None = None,
             limits: DriveLimits | None = None, timeout_s: float | None = None,
             **plan_kwargs) -> NavResult:
    """Plan on ``grid`` from the base's current pose to ``goal`` and drive there (see :func:`drive`).

    Fails with ``goal_not_free`` when the goal footprint is not free (see :func:`goal_free`)
    and ``no_path`` when no route exists, without moving the robot. ``overhead`` (optional) is
    both a path cost and, with ``overhead_footprint``, part of the goal check.
    """
    start = world.base_pose()
    if not goal_free(grid, goal, robot_radius, plan_kwargs.get("unknown_is_free", False),
                     overhead, overhead_footprint):
        return NavResult(False, "goal_not_free", start, 0.0, 0.0,
                         detail=f"goal ({goal.x:.2f}, {goal.y:.2f}) is within {robot_radius:.2f} m of an obstacle")
    wall0 = time.perf_counter()
    path = plan_path(grid, start, goal, robot_radius, overhead=overhead, **plan_kwargs)
    if path is None:
        return NavResult(False, "no_path", start, 0.0, 0.0, wall_s=time.perf_counter() - wall0,
                         detail=f"no route from ({start.x:.2f}, {start.y:.2f}) to ({goal.x:.2f}, {goal.y:.2f})")
    return drive(world, path, goal, limits=limits, timeout_s=timeout_s)

"""The stand-point oracle: did a feasible stand point exist where the planner found none?

For a trial that ended ``no_candidates`` or ``unreachable``, the oracle searches base poses
densely around the object in the *true* scene (it is an oracle: it knows where everything is):
positions every ``step`` metres (5 cm) over the arm's whole reach (``reach`` = the distances
from the object's centre), headings every ``yaw_step`` (10 degrees). A pose is **feasible**
when the base there touches nothing (the robot stowed at that pose, the static collision check
against every world geom but the objects, with the pickup's clearance) and the pickup's own
static grasp check (:func:`~base_placement.sim.pickup.static_grasp`: the turn in place, at most
``max_turn_rad``, then a clear grasp from the turned pose) finds a grasp of the object at its
true position and size. It is also **navigable** when the robot's navigation accepts it as a
goal (the base disc free in the laser map, the torso clear of overhead obstacles:
:func:`~base_placement.sim.navigation.goal_free`, as :class:`~base_placement.sim.robot.SimRobot`
checks every goal) and a route leads there from where the robot starts (the grid inflated by
the navigation's radius, :func:`~base_placement.core.travel.distance_field`).

Headings only matter through the turn limit and the base check (the grasp is planned from the
turned pose), so each position's grasp check runs once, for the first heading whose base is
clear, and only at headings within the turn limit of facing the object. Positions are searched
nearest the middle of the reach first.

A navigable pose is also **robust** when it stays feasible under the trial's localisation error
(``noise`` = std in m and rad, as the simulated navigation draws it on every goal): the robot
parks where it believes the goal is, one std off in x or y (either way) or in heading, and the
pose is feasible from each of those six (:data:`ROBUST_OFFSETS`). A pose feasible only within
less than that is a coin toss for the robot, not a stand point the planner should have offered.
The search stops at the first robust, navigable pose (with no noise: the first navigable one);
without one it reports the first navigable pose, or else the first feasible one, and then why
the navigation would not take it (:data:`UNNAVIGABLE`): no route leads there for the
navigation's disc (``no_route``: a gap between chairs narrower than the padded base), or the
navigation refuses it as a goal (``goal_refused``: its disc not free in the laser map, or the
torso under something).
Frames: map, metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from base_placement.core.pose import Pose2D, wrap_angle
from base_placement.core.travel import distance_field
from base_placement.sim import hsr
from base_placement.sim.kinematics import StaticChecker, arm_plane_yaw
from base_placement.sim.navigation import goal_free
from base_placement.sim.pickup import PickupParams, static_grasp

#: Failure reasons after which the experiment asks the oracle.
ASKED_AFTER = ("no_candidates", "unreachable")
#: The parking errors a robust pose must survive, in units of the localisation noise's std:
#: (x, y, yaw) offsets in the map frame.
ROBUST_OFFSETS = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))
#: Why a feasible pose is not navigable (:attr:`OracleResult.unnavigable`).
UNNAVIGABLE = ("no_route", "goal_refused")


@dataclass(frozen=True)
class OracleResult:
    """What the search found: whether a feasible pose exists, whether one is also navigable and
    whether a navigable one is also robust (feasible under the localisation error: see the
    module), the best such pose (map frame; None if none), how many positions and poses it
    checked, and how many poses had a clear base; for a feasible pose that is not navigable,
    why not (``unnavigable``, one of :data:`UNNAVIGABLE`; None otherwise)."""

    feasible: bool
    navigable: bool
    pose: Pose2D | None
    positions: int
    poses: int
    clear_bases: int
    robust: bool = False
    unnavigable: str | None = None

    def as_dict(self) -> dict:
        return {"feasible": self.feasible, "navigable": self.navigable, "robust": self.robust,
                "unnavigable": self.unnavigable,
                "pose": None if self.pose is None else {k: round(v, 4) for k, v in self.pose.as_dict().items()},
                "positions": self.positions, "poses": self.poses, "clear_bases": self.clear_bases}

    @classmethod
    def of_search(cls, found: Found | None, positions: int, poses: int, clear_bases: int) -> OracleResult:
        """The result of a search that ended with ``found`` (:func:`found_better`'s; None: no
        feasible pose) after checking that many positions, poses and clear bases."""
        if found is None:
            return cls(False, False, None, positions, poses, clear_bases)
        return cls(True, found.navigable, found.pose, positions, poses, clear_bases, found.robust,
                   None if found.navigable else found.unnavigable)


@dataclass(frozen=True)
class Found:
    """A feasible pose the search found: whether it is navigable and robust, and (if it is not
    navigable) why not (:data:`UNNAVIGABLE`)."""

    pose: Pose2D
    navigable: bool
    robust: bool
    unnavigable: str | None = None


def offset_poses(pose: Pose2D, noise: tuple[float, float]) -> list[Pose2D]:
    """Where the robot may park when it drives to ``pose`` with localisation error ``noise``
    (std, m and rad): one std off along each of :data:`ROBUST_OFFSETS` (none without noise)."""
    metres, radians = (float(v) for v in noise)
    out = []
    for dx, dy, dyaw in ROBUST_OFFSETS:
        if ((dx or dy) and metres <= 0.0) or (dyaw and radians <= 0.0):
            continue
        out.append(Pose2D(pose.x + dx * metres, pose.y + dy * metres, pose.yaw + dyaw * radians))
    return out


def found_better(found: Found | None, pose: Pose2D, navigable: bool, robust: bool,
                 unnavigable: str | None = None) -> Found:
    """The pose to report: the first feasible one, replaced by the first navigable one, replaced
    by the first robust, navigable one (``unnavigable``: why ``pose`` is not navigable)."""
    if found is None or (navigable, robust) > (found.navigable, found.robust):
        return Found(pose, navigable, robust, None if navigable else unnavigable)
    return found


def search_positions(object_xy: np.ndarray, reach: tuple[float, float], step: float) -> np.ndarray:
    """Grid positions (N, 2) every ``step`` m whose distance from ``object_xy`` lies in ``reach``,
    nearest the middle of the reach first."""
    lo, hi = reach
    n = int(math.ceil(hi / step))
    offsets = np.arange(-n, n + 1) * step
    xy = np.stack(np.meshgrid(offsets, offsets, indexing="ij"), axis=-1).reshape(-1, 2)
    d = np.hypot(xy[:, 0], xy[:, 1])
    keep = (d >= lo) & (d <= hi)
    xy, d = xy[keep], d[keep]
    order = np.lexsort((np.arctan2(xy[:, 1], xy[:, 0]), np.abs(d - (lo + hi) / 2.0)))
    return np.asarray(object_xy, float)[:2] + xy[order]


def find_stand_point(robot, object_position: np.ndarray, object_size, *,
                     reach: tuple[float, float] = (0.35, 0.85), step: float = 0.05,
                     yaw_step: float = math.radians(10.0), params: PickupParams | None = None,
                     noise: tuple[float, float] = (0.0, 0.0)) -> OracleResult:
    """Search base poses around ``object_position`` (3,) (map, its true centre) for ``robot``
    (a :class:`~base_placement.sim.robot.SimRobot` on a scratch world, standing where the trial's
    robot started: its base is moved) and the object of ``object_size`` (w, d, h) m, robust
    against the localisation error ``noise`` (std, m and rad); see the module."""
    params = params or PickupParams()
    world = robot.world
    model, data = world.model, world.data
    index = hsr.robot_index(model)
    names = [model.geom(i).name for i in range(model.ngeom)]
    objects = np.array([n.startswith("object_") for n in names], dtype=bool)
    checker = StaticChecker(model, data, index, params.clearance_m)
    arm = data.qpos[index.arm_qpos].copy()
    finger = float(data.qpos[index.finger_qpos[0]])
    target = np.asarray(object_position, float)
    headings = np.arange(0.0, 2.0 * math.pi, yaw_step)
    routes = distance_field(robot.grid, np.array(world.base_pose().xy), robot.robot_radius)

    def feasible_at(pose: Pose2D) -> bool:
        """The base clear at ``pose`` and a clear grasp from it (the pickup's turn included)."""
        if not checker.check(pose.yaw, arm, finger, objects, base_xy=np.array(pose.xy)).clear:
            return False
        hsr.set_base_pose(model, data, pose)
        return static_grasp(world, target, object_size=object_size, params=params)[0] is not None

    positions = poses = clear = 0
    found: Found | None = None
    for xy in search_positions(target[:2], reach, step):  # a loop over poses, each a MuJoCo check
        positions += 1
        facing = arm_plane_yaw(xy, target[:2], world.spec)
        near = [float(h) for h in headings if abs(wrap_angle(h - facing)) <= params.max_turn_rad]
        base_ok = []
        for yaw in near:
            poses += 1
            if checker.check(yaw, arm, finger, objects, base_xy=xy).clear:
                base_ok.append(yaw)
        clear += len(base_ok)
        if not base_ok:
            continue
        hsr.set_base_pose(model, data, Pose2D(float(xy[0]), float(xy[1]), base_ok[0]))
        plan, _ = static_grasp(world, target, object_size=object_size, params=params)
        if plan is None:
            continue
        routed = bool(np.isfinite(routes.path_length(xy[None, :]))[0])
        navigable = [y for y in base_ok if routed and goal_free(
            robot.grid, Pose2D(float(xy[0]), float(xy[1]), y), robot.robot_radius, False,
            robot.overhead, robot.overhead_footprint)]
        pose = Pose2D(float(xy[0]), float(xy[1]), (navigable or base_ok)[0])
        robust = bool(navigable) and all(feasible_at(p) for p in offset_poses(pose, noise))
        why = None if navigable else "goal_refused" if routed else "no_route"
        found = found_better(found, pose, bool(navigable), robust, why)
        if robust:
            break
    return OracleResult.of_search(found, positions, poses, clear)

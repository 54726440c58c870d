"""Stretch 3's stand-point oracle: did a feasible stand point exist where the planner found none?

The HSR-like robot's oracle (:mod:`base_placement.sim.oracle`) for Stretch's sideways arm and
differential base, in the *true* scene: base positions every ``step`` metres (5 cm) over the
arm's reach (distances from the object's centre), nearest the middle of the reach first, each
at the one heading that puts the gripper's plane through the object (the pickup turns there
itself, :func:`~base_placement.robots.stretch3.pickup.plane_yaw`). A pose is **feasible** when
the stowed robot there touches nothing (the pickup's static check on the world's geoms, with its
clearance) and the pickup's own static grasp check (:func:`~base_placement.robots.stretch3.reach_model.cell_grasp`
on the world's geoms, top grasps first, then side) clears a grasp of the object at its true
position and size. It is also **navigable** when the simulated drive would take it as a goal:
the padded footprint free in the laser map with the mast clear of overhead obstacles, a
straight-in approach from a place to turn (:func:`~base_placement.sim.diff_drive.approach_point`)
and a route there from where the robot starts, for the disc the base sweeps as it turns. A
navigable pose is also **robust** when it is feasible from each of the places the robot may park
at under the trial's localisation error (:func:`~base_placement.sim.oracle.offset_poses`: one std
off in x, y or heading; the base there clear, then a grasp from the heading the pickup turns to).
The search stops at the first robust, navigable pose (with no noise: the first navigable one);
without one it reports the first navigable pose, or else the first feasible one and why the drive
would not take it (:data:`~base_placement.sim.oracle.UNNAVIGABLE`). Frames: map,
metres, radians.
"""

from __future__ import annotations

import math

import numpy as np

from base_placement.core.pose import Pose2D
from base_placement.core.travel import distance_field
from base_placement.robots import load_robot
from base_placement.robots.stretch3 import model as stretch
from base_placement.robots.stretch3 import reach_model as reach
from base_placement.robots.stretch3 import sim_model as sim
from base_placement.robots.stretch3.pickup import WorldCheckRobot, _context, plane_yaw, telescoping_arm
from base_placement.sim.diff_drive import approach_point, footprint_free
from base_placement.sim.oracle import Found, OracleResult, found_better, offset_poses, search_positions
from base_placement.sim.pickup.contract import PickupAbort, PickupParams, validated_size

#: Distances (m) from the object's centre searched: the arm's offset to beyond its longest reach.
REACH = (0.30, 0.95)


def find_stand_point(robot, object_position: np.ndarray, object_size, *, reach_m: tuple[float, float] = REACH,
                     step: float = 0.05, params: PickupParams | None = None,
                     noise: tuple[float, float] = (0.0, 0.0)) -> OracleResult:
    """Search base poses around ``object_position`` (3,) (map, its true centre) for ``robot`` (a
    :class:`~base_placement.sim.robot.SimRobot` on a scratch world with Stretch 3, standing where
    the trial's robot started) and the object of ``object_size`` (w, d, h) m, robust against the
    localisation error ``noise`` (std, m and rad); see the module."""
    params = params or PickupParams()
    world = robot.world
    ctx = _context(world, params, 0, None)
    target = np.asarray(object_position, float).reshape(3)
    size = validated_size(object_size)
    support, height = float(target[2] - size[2] / 2.0), float(size[2])
    arm = telescoping_arm()
    footprint = load_robot("stretch3").planner_params().base_footprint
    checker = WorldCheckRobot(ctx, Pose2D(0.0, 0.0, 0.0), reach.CLEARANCE)
    q = ctx.data.qpos
    stowed = (float(q[ctx.qadr(stretch.LIFT)]), float(sum(q[ctx.qadr(j)] for j in stretch.ARM_SEGMENTS)),
              float(q[ctx.qadr(stretch.WRIST_YAW)]), float(q[ctx.qadr(stretch.WRIST_PITCH)]),
              float(q[ctx.qadr(stretch.FINGERS[0])]))
    start = world.base_pose()
    routes = distance_field(robot.grid, np.array(start.xy), footprint.circumscribed_radius())

    def parked_feasible(parked: Pose2D) -> bool:
        """Parked at ``parked``: the stowed robot clear there, and clear again at the heading the
        pickup turns to, with a grasp from it."""
        try:
            turned = Pose2D(parked.x, parked.y, plane_yaw(np.array(parked.xy), target, arm.offset_y))
        except PickupAbort:
            return False
        for pose in (parked, turned):
            _place(checker, ctx, pose)
            if not checker.clear(stowed):
                return False
        return _grasps(checker, arm, target, support, height, turned)

    positions = poses = clear = 0
    found: Found | None = None
    for xy in search_positions(target[:2], reach_m, step):  # a loop over poses, each a MuJoCo check
        positions += 1
        try:
            yaw = plane_yaw(xy, target, arm.offset_y)
        except PickupAbort:
            continue
        pose = Pose2D(float(xy[0]), float(xy[1]), yaw)
        poses += 1
        _place(checker, ctx, pose)
        if not checker.clear(stowed):
            continue
        clear += 1
        if not _grasps(checker, arm, target, support, height, pose):
            continue
        why = _unnavigable(robot, pose, footprint, routes)
        robust = why is None and all(parked_feasible(p) for p in offset_poses(pose, noise))
        found = found_better(found, pose, why is None, robust, why)
        if robust:
            break
    return OracleResult.of_search(found, positions, poses, clear)


def _grasps(checker: WorldCheckRobot, arm, target: np.ndarray, support: float, height: float,
            pose: Pose2D) -> bool:
    """A clear grasp of either kind (top first) from ``pose``, where the check's base stands."""
    dist = math.hypot(target[0] - pose.x, target[1] - pose.y)
    return any(reach.cell_grasp(checker, arm, support, height, dist, kind)[0] for kind in ("top", "side"))


def _place(checker: WorldCheckRobot, ctx, pose: Pose2D) -> None:
    """Move the check's scratch base to ``pose``."""
    checker.base = pose
    for joint, value in zip(sim.BASE_JOINTS, (pose.x, pose.y, pose.yaw)):
        checker.data.qpos[ctx.qadr(joint)] = value


def _unnavigable(robot, pose: Pose2D, footprint, routes) -> str | None:
    """Why the simulated drive would not take ``pose`` as a goal and reach it from the start
    (``goal_refused``: the footprint not free there, or no straight approach into it;
    ``no_route``: no route to that approach), or None if it would."""
    if not footprint_free(robot.grid, pose, footprint, False, robot.overhead, robot.overhead_footprint):
        return "goal_refused"
    approach = approach_point(robot.grid, pose, footprint, False, robot.overhead, robot.overhead_footprint)
    if approach is None:
        return "goal_refused"
    return None if np.isfinite(routes.path_length(approach[0].xy[None, :]))[0] else "no_route"

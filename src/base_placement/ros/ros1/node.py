"""``base-placement ros1 node``: the planner as a ROS 1 node (rospy).

Subscribes
  ``map`` (``~map_topic``, default ``/map``; nav_msgs/OccupancyGrid, latched) and
  ``points`` (``~cloud_topic``, default ``/points``; sensor_msgs/PointCloud2, any frame).
Offers
  ``~plan_stand_points`` (base_placement_msgs/PlanStandPoints): Algorithm 1 on the latest map and
  cloud, the cloud brought into the map frame with tf2 at its ``header.stamp``;
  ``~pick_object`` (action base_placement_msgs/PickObject): Algorithm 2 for real, through
  :func:`base_placement.core.executor.pick_with_fallback` over :class:`Ros1Robot`: each stand point
  goes to ``move_base`` (move_base_msgs/MoveBaseAction, ``~move_base_action``), the rest are
  re-ranked from tf ``map -> base_link`` (``~base_frame``) after a failure, and the pickup runs
  the ``~pickup_action`` (base_placement_msgs/Pickup, implemented by the robot integrator);
  feedback after every step, preemption at any time (the running goal is cancelled).
Publishes
  ``~markers`` (visualization_msgs/MarkerArray, latched) for every plan.
Parameters
  one private parameter per :class:`~base_placement.core.params.PlannerParams` field
  (``~robot_radius``, ``~d_min``, ...), or ``~config`` (a YAML file of them; single parameters
  override it); ``~tf_timeout`` (s, 0.5), ``~navigation_timeout`` (s, 120),
  ``~pickup_timeout`` (s, 120), ``~server_timeout`` (s, 5: how long to wait for the action
  servers), ``~retry_pickup_reasons`` (list of pickup reasons that move on to the next stand
  point, default none: the paper's algorithm).

A missing or stale transform, no map or cloud yet, or bad request values fail that request with
a warning on the log and the reason in the response; the node keeps running.
"""

from __future__ import annotations

import importlib
import math
import threading
import time
from dataclasses import dataclass, fields

import numpy as np

from base_placement.core.cloud import transform_points
from base_placement.core.errors import BasePlacementError, InvalidInputError
from base_placement.core.executor import Attempt, pick_with_fallback
from base_placement.core.params import PlannerParams
from base_placement.core.planner import PlacementPlan, plan_placements
from base_placement.core.pose import Pose2D
from base_placement.core.ranking import candidate_costs, travel_and_reach_cost
from base_placement.io.config import params_with_overrides
from base_placement.ros.convert import (
    cloud_from_msg,
    frame_id,
    grid_from_msg,
    header_stamp_ns,
    matrix_to_pose2d,
    pose2d_to_pose,
    transform_to_matrix,
)
from base_placement.ros.ros1.markers import plan_markers
from base_placement.ros.ros1.msgs import load_messages


class RequestFailed(BasePlacementError):
    """A planning request cannot be served (no map or cloud yet, no transform, ...)."""


class Preempted(Exception):
    """The pick action was preempted (or ROS is shutting down)."""


class RospyFactory:
    """Builds rospy messages for :mod:`base_placement.ros.convert`."""

    def __init__(self) -> None:
        import rospy

        self._rospy = rospy

    def new(self, msgtype: str, **values):
        pkg, name = msgtype.split("/")[0], msgtype.split("/")[-1]
        return getattr(importlib.import_module(f"{pkg}.msg"), name)(**values)

    def time(self, stamp_ns: int):
        return self._rospy.Time(*divmod(int(stamp_ns), 1_000_000_000))

    def duration(self, seconds: float):
        return self._rospy.Duration.from_sec(seconds)

    def header(self, frame_id: str, stamp_ns: int):
        return self.new("std_msgs/Header", seq=0, stamp=self.time(stamp_ns), frame_id=frame_id)

    def uint8s(self, data: np.ndarray):
        return np.ascontiguousarray(data, dtype=np.uint8).tobytes()

    def int8s(self, data: np.ndarray):
        return np.asarray(data, dtype=np.int8).tolist()


@dataclass(frozen=True)
class NodeSettings:
    """The node's own parameters (topics, frames, action names, timeouts in seconds)."""

    map_topic: str = "/map"
    cloud_topic: str = "/points"
    base_frame: str = "base_link"
    move_base_action: str = "move_base"
    pickup_action: str = "pickup"
    tf_timeout: float = 0.5
    navigation_timeout: float = 120.0
    pickup_timeout: float = 120.0
    server_timeout: float = 5.0
    retry_pickup_reasons: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ("tf_timeout", "navigation_timeout", "pickup_timeout", "server_timeout"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value >= 0):
                raise InvalidInputError(f"~{name} must be a non-negative number of seconds, got {value!r}")
        object.__setattr__(self, "retry_pickup_reasons", tuple(str(r) for r in self.retry_pickup_reasons))


def read_parameters(rospy) -> tuple[PlannerParams, NodeSettings]:
    """Planner parameters and node settings from the node's private parameters."""
    overrides = {f.name: rospy.get_param("~" + f.name) for f in fields(PlannerParams)
                 if rospy.has_param("~" + f.name)}
    config = rospy.get_param("~config", None)
    params = params_with_overrides(config or None, overrides)
    settings = NodeSettings(**{f.name: rospy.get_param("~" + f.name) for f in fields(NodeSettings)
                               if rospy.has_param("~" + f.name)})
    return params, settings


@dataclass(frozen=True)
class PickupOutcome:
    """What the pickup action returned; truthy on success (what the executor expects)."""

    success: bool
    reason: str | None

    def __bool__(self) -> bool:
        return self.success


class PlannerNode:
    """Subscriptions, the planning service, the pick action and the markers."""

    def __init__(self, params: PlannerParams, settings: NodeSettings) -> None:
        import actionlib
        import rospy
        import tf2_ros
        from move_base_msgs.msg import MoveBaseAction
        from nav_msgs.msg import OccupancyGrid
        from sensor_msgs.msg import PointCloud2
        from visualization_msgs.msg import MarkerArray

        self.rospy, self.tf2_ros = rospy, tf2_ros
        self.msg, self.srv = load_messages()
        self.params, self.settings = params, settings
        self.factory = RospyFactory()
        self._lock = threading.Lock()
        self._grid = None
        self._map_frame = "map"
        self._cloud_msg = None
        self.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(60.0))
        self._tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.markers = rospy.Publisher("~markers", MarkerArray, queue_size=1, latch=True)
        rospy.Subscriber(settings.map_topic, OccupancyGrid, self._on_map, queue_size=1)
        rospy.Subscriber(settings.cloud_topic, PointCloud2, self._on_cloud, queue_size=1,
                         buff_size=2**26)
        self.move_base = actionlib.SimpleActionClient(settings.move_base_action, MoveBaseAction)
        self.pickup = actionlib.SimpleActionClient(settings.pickup_action, self.msg.PickupAction)
        self.service = rospy.Service("~plan_stand_points", self.srv.PlanStandPoints, self._on_plan)
        self.server = actionlib.SimpleActionServer("~pick_object", self.msg.PickObjectAction,
                                                   execute_cb=self._on_pick, auto_start=False)
        self.server.start()

    # -- inputs -------------------------------------------------------------------------------
    def _on_map(self, msg) -> None:
        try:
            grid = grid_from_msg(msg)
            frame = frame_id(msg, "OccupancyGrid") or "map"
        except BasePlacementError as exc:
            self.rospy.logwarn("ignoring the map on %s: %s", self.settings.map_topic, exc)
            return
        with self._lock:
            self._grid, self._map_frame = grid, frame

    def _on_cloud(self, msg) -> None:
        with self._lock:
            self._cloud_msg = msg  # converted when a request comes (at its stamp's transform)

    def lookup(self, target: str, source: str, stamp_ns: int | None) -> np.ndarray:
        """``T_target_source`` (4x4) from tf2 at ``stamp_ns`` (None or 0: the latest)."""
        if target == source:
            return np.eye(4)
        rospy = self.rospy
        stamp = rospy.Time(0) if not stamp_ns else rospy.Time(*divmod(stamp_ns, 1_000_000_000))
        try:
            t = self.tf_buffer.lookup_transform(target, source, stamp,
                                                rospy.Duration.from_sec(self.settings.tf_timeout))
        except self.tf2_ros.TransformException as exc:
            when = "latest" if not stamp_ns else f"{stamp_ns / 1e9:.3f} s"
            raise RequestFailed(f"no transform {source} -> {target} at {when}: "
                                f"{str(exc).splitlines()[0]}") from None
        return transform_to_matrix(t.transform)

    def robot_pose(self) -> Pose2D | None:
        """The base's pose in the map frame (tf, latest), or None when tf does not know it."""
        try:
            return matrix_to_pose2d(self.lookup(self._map_frame, self.settings.base_frame, None))
        except RequestFailed:
            return None

    def plan(self, obj, width: float, height: float) -> tuple[PlacementPlan, str]:
        """Algorithm 1 for a ``geometry_msgs/PointStamped`` object on the latest map and cloud."""
        with self._lock:
            grid, map_frame, cloud_msg = self._grid, self._map_frame, self._cloud_msg
        if grid is None:
            raise RequestFailed(f"no map received on {self.settings.map_topic} yet")
        if cloud_msg is None:
            raise RequestFailed(f"no point cloud received on {self.settings.cloud_topic} yet")
        cloud_frame = frame_id(cloud_msg, "PointCloud2") or map_frame
        T_cloud = self.lookup(map_frame, cloud_frame, header_stamp_ns(cloud_msg, "PointCloud2"))
        points = transform_points(cloud_from_msg(cloud_msg), T_cloud)
        obj_frame = frame_id(obj, "object") or map_frame
        T_obj = self.lookup(map_frame, obj_frame, header_stamp_ns(obj, "object"))
        p = obj.point
        position = T_obj @ np.array([p.x, p.y, p.z, 1.0])
        plan = plan_placements(object_position=position[:3], object_size=(width, height),
                               cloud=points, grid=grid, params=self.params)
        self.markers.publish(plan_markers(plan, self.factory, frame=map_frame,
                                          stamp_ns=self.rospy.Time.now().to_nsec()))
        return plan, map_frame

    # -- service --------------------------------------------------------------------------------
    def _on_plan(self, req):
        resp = self.srv.PlanStandPointsResponse()
        try:
            plan, frame = self.plan(req.object, req.width, req.height)
        except BasePlacementError as exc:
            self.rospy.logwarn("plan_stand_points failed: %s", exc)
            resp.success, resp.message = False, str(exc)
            return resp
        candidates = plan.candidates
        distances = [t.distance for _, t in plan.candidate_directions]
        pose = self.robot_pose()
        order = list(range(len(candidates)))
        if pose is not None:
            costs = candidate_costs(candidates, np.array(plan.object_position), pose)
            order.sort(key=costs.__getitem__)
            resp.costs = [float(costs[i]) for i in order]
        resp.candidates.header = self.factory.header(frame, self.rospy.Time.now().to_nsec())
        resp.candidates.poses = [pose2d_to_pose(candidates[i], self.factory) for i in order]
        resp.distances = [float(distances[i]) for i in order]
        resp.rejected = [
            self.msg.PlacementTry(position=self.factory.new("geometry_msgs/Point", x=t.x, y=t.y, z=0.0),
                                  direction=d.angle, distance=t.distance, reasons=list(t.reasons),
                                  body_points=t.body_points, arm_points=t.arm_points)
            for d in plan.directions for t in d.tries if not t.accepted]
        resp.success = True
        resp.message = (f"{len(candidates)} stand point(s), {len(resp.rejected)} rejected tries"
                        + ("" if pose is not None else "; robot pose unknown, not ranked"))
        return resp

    # -- action ---------------------------------------------------------------------------------
    def _on_pick(self, goal) -> None:
        result = self.msg.PickObjectResult()
        try:
            plan, frame = self.plan(goal.object, goal.width, goal.height)
        except BasePlacementError as exc:
            self.rospy.logwarn("pick_object: planning failed: %s", exc)
            result.failure_reason = "planning_failed"
            self.server.set_aborted(result, str(exc))
            return
        robot = Ros1Robot(self, frame, np.array(plan.object_position), goal.width, goal.height,
                          len(plan.candidates))
        try:
            for client, name in ((self.move_base, self.settings.move_base_action),
                                 (self.pickup, self.settings.pickup_action)):
                if plan.candidates and not client.wait_for_server(
                        self.rospy.Duration.from_sec(self.settings.server_timeout)):
                    raise ServerUnavailable(f"action server {name!r} is not available")
            outcome = pick_with_fallback(
                plan.candidates, np.array(plan.object_position), robot,
                retry_pickup_reasons=frozenset(self.settings.retry_pickup_reasons),
                on_attempt=robot.report)
        except Preempted:
            result.failure_reason, result.attempts = "preempted", robot.attempts
            self.server.set_preempted(result, "preempted")
            return
        except BasePlacementError as exc:
            self.rospy.logwarn("pick_object failed: %s", exc)
            result.failure_reason = ("no_robot_pose" if isinstance(exc, RobotPoseUnknown)
                                     else "server_unavailable")
            result.attempts = robot.attempts
            self.server.set_aborted(result, str(exc))
            return
        result.success = outcome.success
        result.failure_reason = outcome.failure_reason or ""
        result.attempts = len(outcome.attempts)
        picked = [a for a in outcome.attempts if a.navigated]
        if picked:
            result.stand_point = robot.pose_stamped(picked[-1].goal)
        (self.server.set_succeeded if outcome.success else self.server.set_aborted)(
            result, result.failure_reason or "picked")


class ServerUnavailable(RequestFailed):
    """The move_base or pickup action server does not answer."""


class RobotPoseUnknown(RequestFailed):
    """tf has no ``map -> base_link`` transform, so candidates cannot be ranked."""


class Ros1Robot:
    """The executor's robot protocol over ROS: tf for the pose, move_base, our pickup action.

    Every wait polls for preemption of the pick action (and ROS shutdown) and then cancels the
    running goal and raises :class:`Preempted`.
    """

    def __init__(self, node: PlannerNode, frame: str, object_position: np.ndarray, width: float,
                 height: float, total: int) -> None:
        self.node, self.frame, self.width, self.height = node, frame, width, height
        self.total, self.attempts = total, 0
        self._last_pose: Pose2D | None = None
        self._object = np.asarray(object_position, dtype=float)
        self._goal, self._cost = Pose2D(0.0, 0.0), float("nan")  # the current navigation goal

    def pose_stamped(self, pose: Pose2D):
        f = self.node.factory
        return f.new("geometry_msgs/PoseStamped", header=f.header(self.frame, self.node.rospy.Time.now().to_nsec()),
                     pose=pose2d_to_pose(pose, f))

    def current_pose(self) -> Pose2D:
        pose = self.node.robot_pose()
        if pose is None:
            raise RobotPoseUnknown(f"no transform {self.node.settings.base_frame} -> {self.frame}: "
                                   "the robot's pose is unknown")
        self._last_pose = pose
        return pose

    def _feedback(self, goal: Pose2D, cost: float, state: str) -> None:
        fb = self.node.msg.PickObjectFeedback(attempt=self.attempts, remaining=self.total - self.attempts,
                                              goal=self.pose_stamped(goal), cost=float(cost), state=state)
        self.node.server.publish_feedback(fb)

    def _wait(self, client, timeout: float):
        deadline = time.monotonic() + timeout
        rospy = self.node.rospy
        while not client.wait_for_result(rospy.Duration.from_sec(0.05)):
            if self.node.server.is_preempt_requested() or rospy.is_shutdown():
                client.cancel_goal()
                raise Preempted()
            if time.monotonic() > deadline:
                client.cancel_goal()
                return None
        return client.get_state()

    def navigate(self, goal: Pose2D) -> bool:
        from actionlib_msgs.msg import GoalStatus
        from move_base_msgs.msg import MoveBaseGoal

        self.attempts += 1
        cost = (travel_and_reach_cost(goal, self._object, self._last_pose)
                if self._last_pose is not None else float("nan"))
        self._goal, self._cost = goal, cost
        self._feedback(goal, cost, "navigating")
        self.node.move_base.send_goal(MoveBaseGoal(target_pose=self.pose_stamped(goal)))
        return self._wait(self.node.move_base, self.node.settings.navigation_timeout) == GoalStatus.SUCCEEDED

    def pickup(self, object_position: np.ndarray) -> PickupOutcome:
        from actionlib_msgs.msg import GoalStatus

        f = self.node.factory
        x, y, z = (float(v) for v in object_position)
        goal = self.node.msg.PickupGoal(
            object=f.new("geometry_msgs/PointStamped", header=f.header(self.frame, 0),
                         point=f.new("geometry_msgs/Point", x=x, y=y, z=z)),
            width=self.width, height=self.height)
        self._feedback(self._goal, self._cost, "picking")
        self.node.pickup.send_goal(goal)
        state = self._wait(self.node.pickup, self.node.settings.pickup_timeout)
        result = self.node.pickup.get_result()
        if state != GoalStatus.SUCCEEDED or result is None:
            reason = (result.reason if result is not None and result.reason else
                      "pickup_timeout" if state is None else "pickup_failed")
            return PickupOutcome(False, reason)
        return PickupOutcome(bool(result.success), None if result.success else (result.reason or "pickup_failed"))

    def report(self, attempt: Attempt) -> None:
        """Feedback after a failed attempt (the executor's ``on_attempt``). A successful pickup is
        reported by the action's result alone: actionlib drops feedback that arrives after it."""
        if not attempt.navigated:
            self._feedback(attempt.goal, attempt.cost, "navigation_failed")
        elif not attempt.pickup_result:
            self._feedback(attempt.goal, attempt.cost, "pickup_failed")


def run(argv: list[str] | None = None) -> None:
    """Start the node (``ROS_MASTER_URI`` names the master; remappings in ``argv``) and spin."""
    try:
        import rosgraph
        import rospy
    except ImportError as exc:
        raise RequestFailed(
            f"the ROS 1 node needs rospy ({exc}); on Debian: make setup (installs python3-rospy "
            "and makes .venv with --system-site-packages)") from None
    if not rosgraph.is_master_online():
        raise RequestFailed(f"no ROS master at {rosgraph.get_master_uri()} (set ROS_MASTER_URI)")
    rospy.init_node("base_placement", argv=argv)
    params, settings = read_parameters(rospy)
    node = PlannerNode(params, settings)
    rospy.loginfo("base_placement ready: map %s, cloud %s, service %s, action %s",
                  settings.map_topic, settings.cloud_topic, node.service.resolved_name,
                  rospy.resolve_name("~pick_object"))
    rospy.spin()

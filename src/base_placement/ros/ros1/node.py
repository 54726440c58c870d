"""``base-placement ros1 node``: the planner as a ROS 1 node (rospy).

Subscribes
  ``map`` (``~map_topic``, default ``/map``; nav_msgs/OccupancyGrid, latched) and
  ``points`` (``~cloud_topic``, default ``/points``; sensor_msgs/PointCloud2, any frame).
Offers
  ``~plan_stand_points`` (base_placement_msgs/PlanStandPoints): Algorithm 1 on the latest map and
  cloud, the cloud brought into the map frame with tf2 at its ``header.stamp``;
  ``~pick_object`` (action base_placement_msgs/PickObject): Algorithm 2 for real, through
  :func:`base_placement.ros.node_core.pick.pick_object` over actionlib clients: each stand point
  goes to ``move_base`` (move_base_msgs/MoveBaseAction, ``~move_base_action``), the rest are
  re-ranked from tf ``map -> base_link`` (``~base_frame``) after a failure, and the pickup runs
  the ``~pickup_action`` (base_placement_msgs/Pickup, implemented by the robot integrator) on
  the object as found again in the first cloud after the arrival (``~open_loop: true``: as
  requested, the paper's pipeline); with no stand point for an object seen from afar, a second
  look from a viewpoint nearer it first (feedback ``searching``; ``~second_look``); feedback
  after every step, preemption at any time (the running goal is cancelled).
Publishes
  ``~markers`` (visualization_msgs/MarkerArray, latched) for every plan.
Parameters
  the table of :mod:`base_placement.ros.node_core.parameters`, as private parameters: one per
  :class:`~base_placement.core.params.PlannerParams` field (``~robot_radius``, ``~d_min``, ...),
  or ``~config`` (a YAML file of them; single parameters override it), and one per node setting
  (``~tf_timeout``, ``~navigation_timeout``, ``~retry_pickup_reasons``, ...; the navigation
  action is ``~move_base_action`` here, default ``move_base``).

This module is an adapter: the request handling, Algorithm 2 and the markers are
:mod:`base_placement.ros.node_core`'s, shared with the ROS 2 node.

A missing or stale transform, no map or cloud yet, or bad request values fail that request with
a warning on the log and the reason in the response; the node keeps running.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, fields

import numpy as np

from base_placement.core.errors import BasePlacementError, InvalidInputError
from base_placement.core.params import PlannerParams
from base_placement.core.pose import Pose2D
from base_placement.io.config import params_with_overrides
from base_placement.ros.convert import pose2d_to_pose, transform_to_matrix
from base_placement.ros.node_core import parameters
from base_placement.ros.node_core.blas import one_blas_thread
from base_placement.ros.node_core.markers import plan_markers
from base_placement.ros.node_core.pick import PickFeedback, pick_object, result_fields
from base_placement.ros.node_core.planning import Planner, PlanReply, RequestFailed
from base_placement.ros.ros1.msgs import load_messages

__all__ = ["NodeSettings", "PlannerNode", "RequestFailed", "RospyFactory", "read_parameters", "run"]

#: ROS 1 names of the shared settings that differ from the table's.
PARAM_NAMES = {"navigation_action": "move_base_action"}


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
class NodeSettings(parameters.NodeSettings):
    """The shared node settings, with ROS 1's navigation server (move_base) as the default."""

    navigation_action: str = parameters.setting("navigation action server (move_base_msgs/MoveBase)",
                                                "move_base")


def read_parameters(rospy) -> tuple[PlannerParams, NodeSettings]:
    """Planner parameters and node settings from the node's private parameters."""
    given = {}
    for spec in parameters.settings_specs(NodeSettings):
        name = "~" + PARAM_NAMES.get(spec.name, spec.name)
        if rospy.has_param(name):
            given[spec.name] = rospy.get_param(name)
    try:
        settings = NodeSettings(**given)
        profile = parameters.robot_profile({"robot": settings.robot})
    except InvalidInputError as exc:
        raise InvalidInputError(f"~{exc}") from None
    overrides = {f.name: rospy.get_param("~" + f.name) for f in fields(PlannerParams)
                 if f.name not in parameters.PROFILE_PLANNER_PARAMS and rospy.has_param("~" + f.name)}
    if "footprint" in overrides:  # Nav2's string form, as the ROS 2 node takes it
        overrides["footprint"] = parameters.footprint_value(overrides["footprint"], profile)
    overrides.update(parameters.nav2_planner_values(settings.nav2_params_file))  # wins over the rest
    config = rospy.get_param("~config", None)
    params = params_with_overrides(config or None, overrides, base=profile.planner_values())
    return params, settings


class PlannerNode:
    """Subscriptions, the planning service, the pick action and the markers (rospy, actionlib)."""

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
        self.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(60.0))
        self._tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.markers = rospy.Publisher("~markers", MarkerArray, queue_size=1, latch=True)
        self.planner = Planner(params, self.lookup, base_frame=settings.base_frame,
                               map_topic=settings.map_topic, cloud_topic=settings.cloud_topic,
                               input_timeout=settings.input_timeout, on_plan=self._publish_markers,
                               reach_map=parameters.reach_model(settings, params),
                               lookup_now=self.lookup_now, arrival_timeout=settings.tf_timeout)
        rospy.Subscriber(settings.map_topic, OccupancyGrid, self._on_map, queue_size=1)
        rospy.Subscriber(settings.cloud_topic, PointCloud2, self.planner.set_cloud, queue_size=1,
                         buff_size=2**26)
        self.move_base = actionlib.SimpleActionClient(settings.navigation_action, MoveBaseAction)
        self.pickup = actionlib.SimpleActionClient(settings.pickup_action, self.msg.PickupAction)
        self.service = rospy.Service("~plan_stand_points", self.srv.PlanStandPoints, self._on_plan)
        self.server = actionlib.SimpleActionServer("~pick_object", self.msg.PickObjectAction,
                                                   execute_cb=self._on_pick, auto_start=False)
        self.server.start()

    # -- inputs -------------------------------------------------------------------------------
    def _on_map(self, msg) -> None:
        try:
            self.planner.set_map(msg)
        except BasePlacementError as exc:
            self.rospy.logwarn("ignoring the map on %s: %s", self.settings.map_topic, exc)

    def lookup(self, target: str, source: str, stamp_ns: int | None, timeout: float | None = None) -> np.ndarray:
        """``T_target_source`` (4x4) from tf2 at ``stamp_ns`` (None or 0: the latest), waiting up
        to ``timeout`` s (None: ``tf_timeout``)."""
        if target == source:
            return np.eye(4)
        rospy = self.rospy
        stamp = rospy.Time(0) if not stamp_ns else rospy.Time(*divmod(stamp_ns, 1_000_000_000))
        wait = self.settings.tf_timeout if timeout is None else timeout
        try:
            t = self.tf_buffer.lookup_transform(target, source, stamp, rospy.Duration.from_sec(wait))
        except self.tf2_ros.TransformException as exc:
            when = "latest" if not stamp_ns else f"{stamp_ns / 1e9:.3f} s"
            raise RequestFailed(f"no transform {source} -> {target} at {when}: "
                                f"{str(exc).splitlines()[0]}") from None
        return transform_to_matrix(t.transform)

    def lookup_now(self, target: str, source: str, stamp_ns: int | None) -> np.ndarray:
        """:meth:`lookup` without waiting (tf2 never extrapolates): for the cloud's conversion on
        arrival."""
        return self.lookup(target, source, stamp_ns, timeout=0.0)

    def _publish_markers(self, plan, frame: str) -> None:
        stamp_ns = self.rospy.Time.now().to_nsec()
        self.markers.publish(plan_markers(plan, self.factory, frame=frame, stamp_ns=stamp_ns))
        if self.settings.record:
            self._record(plan, frame, stamp_ns)

    def _record(self, plan, frame: str, stamp_ns: int) -> None:
        """The plan as a Foxglove recording (``record``; one that cannot be written is logged)."""
        from base_placement.ros.node_core.recording import record_plan

        try:
            record_plan(self.settings.record, self.planner, plan, frame, stamp_ns)
        except (OSError, BasePlacementError) as exc:
            self.rospy.logwarn("could not write a recording into %s: %s", self.settings.record, exc)

    def pose_stamped(self, pose: Pose2D, frame: str):
        f = self.factory
        return f.new("geometry_msgs/PoseStamped", header=f.header(frame, self.rospy.Time.now().to_nsec()),
                     pose=pose2d_to_pose(pose, f))

    # -- service --------------------------------------------------------------------------------
    def _on_plan(self, req):
        reply = self.planner.request(req.object, req.width, req.height)
        if not reply.success:
            self.rospy.logwarn("plan_stand_points failed: %s", reply.message)
        return self._response(reply)

    def _response(self, reply: PlanReply):
        f = self.factory
        resp = self.srv.PlanStandPointsResponse()
        resp.success, resp.message = reply.success, reply.message
        if not reply.success:
            return resp
        resp.costs = list(reply.costs)
        resp.candidates.header = f.header(reply.frame, self.rospy.Time.now().to_nsec())
        resp.candidates.poses = [pose2d_to_pose(c, f) for c in reply.candidates]
        resp.distances = list(reply.distances)
        resp.rejected = [
            self.msg.PlacementTry(position=f.new("geometry_msgs/Point", x=t.x, y=t.y, z=0.0),
                                  direction=t.direction, distance=t.distance, reasons=list(t.reasons),
                                  body_points=t.body_points, arm_points=t.arm_points)
            for t in reply.rejected]
        return resp

    # -- action ---------------------------------------------------------------------------------
    def _on_pick(self, goal) -> None:
        reply = pick_object(self.planner, ActionlibClients(self), self.settings, goal.object,
                            goal.width, goal.height)
        result = self.msg.PickObjectResult(**result_fields(reply, self.pose_stamped))
        if reply.status == "succeeded":
            self.server.set_succeeded(result, reply.message)
        elif reply.status == "preempted":
            self.server.set_preempted(result, reply.message)
        else:
            self.rospy.logwarn("pick_object failed: %s", reply.message)
            self.server.set_aborted(result, reply.message)


class ActionlibGoal:
    """A goal of a ``SimpleActionClient`` (:class:`~base_placement.ros.node_core.pick.GoalHandle`)."""

    def __init__(self, node: PlannerNode, client) -> None:
        self.node, self.client = node, client

    def wait(self, timeout: float) -> bool:
        return self.client.wait_for_result(self.node.rospy.Duration.from_sec(timeout))

    def succeeded(self) -> bool:
        from actionlib_msgs.msg import GoalStatus

        return self.client.get_state() == GoalStatus.SUCCEEDED

    def result(self):
        return self.client.get_result()

    def cancel(self) -> None:
        self.client.cancel_goal()


class ActionlibClients:
    """move_base, our pickup action and the pick action's feedback for one pick
    (:class:`~base_placement.ros.node_core.pick.PickClients`)."""

    def __init__(self, node: PlannerNode) -> None:
        self.node = node

    def wait_for_servers(self, timeout: float) -> str | None:
        node = self.node
        for client, name in ((node.move_base, node.settings.navigation_action),
                             (node.pickup, node.settings.pickup_action)):
            if not client.wait_for_server(node.rospy.Duration.from_sec(timeout)):
                return name
        return None

    def navigate(self, goal: Pose2D, frame: str) -> ActionlibGoal:
        from move_base_msgs.msg import MoveBaseGoal

        self.node.move_base.send_goal(MoveBaseGoal(target_pose=self.node.pose_stamped(goal, frame)))
        return ActionlibGoal(self.node, self.node.move_base)

    def pickup(self, position: np.ndarray, frame: str, width: float, height: float) -> ActionlibGoal:
        f = self.node.factory
        x, y, z = (float(v) for v in position)
        goal = self.node.msg.PickupGoal(
            object=f.new("geometry_msgs/PointStamped", header=f.header(frame, 0),
                         point=f.new("geometry_msgs/Point", x=x, y=y, z=z)),
            width=width, height=height)
        self.node.pickup.send_goal(goal)
        return ActionlibGoal(self.node, self.node.pickup)

    def feedback(self, fb: PickFeedback) -> None:
        node = self.node
        node.server.publish_feedback(node.msg.PickObjectFeedback(
            attempt=fb.attempt, remaining=fb.remaining, goal=node.pose_stamped(fb.goal, node.planner.map_frame),
            cost=fb.cost, state=fb.state))

    def cancel_requested(self) -> bool:
        return self.node.server.is_preempt_requested() or self.node.rospy.is_shutdown()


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
    one_blas_thread()  # (node_core.blas: OpenBLAS's spinning threads would take a core)
    params, settings = read_parameters(rospy)
    node = PlannerNode(params, settings)
    rospy.loginfo("base_placement ready: map %s, cloud %s, service %s, action %s",
                  settings.map_topic, settings.cloud_topic, node.service.resolved_name,
                  rospy.resolve_name("~pick_object"))
    rospy.spin()

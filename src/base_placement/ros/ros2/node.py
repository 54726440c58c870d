"""``base-placement ros2 node``: the planner as a ROS 2 (Jazzy) node over Nav2 (rclpy).

Node name ``base_placement``; the usual ``--ros-args`` (``-p d_max:=0.8``, ``--params-file
params.yaml``, ``-r __ns:=/robot``, remappings).

Subscribes
  ``/map`` (``map_topic``; nav_msgs/OccupancyGrid, transient-local QoS: latched, as map_server
  publishes it), ``/points`` (``cloud_topic``; sensor_msgs/PointCloud2, any frame; sensor-data QoS,
  reliable when every publisher offers reliable: ``cloud_reliability``, :mod:`.qos`), ``/tf``
  and ``/tf_static`` (tf2_msgs/TFMessage) into the NumPy tf buffer of :mod:`base_placement.ros.tf`
  (interpolation, tolerance and "no transform" errors as there).
Offers
  ``~/plan_stand_points`` (base_placement_msgs/srv/PlanStandPoints): Algorithm 1 on the latest map
  and cloud, the cloud brought into the map frame at its ``header.stamp``;
  ``~/pick_object`` (base_placement_msgs/action/PickObject): Algorithm 2 — each stand point goes to
  Nav2's ``navigate_to_pose`` (nav2_msgs/action/NavigateToPose, ``navigation_action``), the rest
  are re-ranked from tf ``map -> base_link`` (``base_frame``) after a failed or aborted goal, then
  the ``pickup`` action (base_placement_msgs/action/Pickup, the robot integrator's) runs; with no
  stand point for an object seen from afar, a second look from a viewpoint nearer it first
  (feedback ``searching``; ``second_look``);
  feedback per step; cancelling the pick cancels the running Nav2 goal. One pick at a time: a
  second goal is rejected while one runs.
Publishes
  ``~/markers`` (visualization_msgs/MarkerArray, transient-local: latched) for the newest plan,
  after its reply has gone (:mod:`base_placement.ros.node_core.after_reply`); while nobody
  subscribes they are not drawn, and the newest plan's are drawn when a subscriber matches.
Parameters
  the table of :mod:`base_placement.ros.node_core.parameters`, each declared with a descriptor
  (description, range); checked at configure (a bad value: one line, and the transition fails;
  at an ``autostart``, exit 2) and on every set once configured (a bad set is refused with the
  reason and the node keeps its old values). Topic and action names are read-only (they are
  wired at configure), and so are ``autostart`` and ``nav2_params_file`` (the global costmap's
  footprint and padding replace the robot profile's; ``nav2_planner_values`` of the table).
Lifecycle
  a managed node (:class:`rclpy.lifecycle.LifecycleNode`: ``~/change_state``, ``~/get_state``,
  ...). *configure* checks the parameters, subscribes and opens the service and the action;
  requests are answered only while *active* (otherwise: "node is inactive (lifecycle state:
  inactive)", a pick goal is rejected); *deactivate* cancels a running pick (aborted,
  ``failure_reason: preempted``; its Nav2 goal is cancelled); *cleanup* and *shutdown* release
  everything configure made. ``autostart`` (default true) configures and activates at start-up;
  false waits for a lifecycle manager (``nav2_lifecycle_manager``).

The node logic is :mod:`base_placement.ros.node_core`'s (shared with the ROS 1 node: what a
request keeps between requests, :mod:`~base_placement.ros.node_core.planning`; BLAS on one
thread, :mod:`~base_placement.ros.node_core.blas`); this module is the rclpy adapter. It needs
the ROS 2 overlay (:mod:`base_placement.ros.ros2.overlay`).
"""

from __future__ import annotations

import array
import importlib
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from base_placement.core.errors import BasePlacementError, InvalidParameterError
from base_placement.core.pose import Pose2D
from base_placement.ros.convert import pose2d_to_pose
from base_placement.ros.node_core import parameters
from base_placement.ros.node_core.after_reply import AfterReply
from base_placement.ros.node_core.blas import one_blas_thread
from base_placement.ros.node_core.markers import plan_markers
from base_placement.ros.node_core.parameters import MAX_SECONDS, ParamSpec, setting
from base_placement.ros.node_core.pick import PickReply, pick_object, result_fields
from base_placement.ros.node_core.planning import Planner, PlanReply, RequestFailed
from base_placement.ros.ros2 import qos
from base_placement.ros.ros2.clients import RclpyClients
from base_placement.ros.tf import TransformBuffer, TransformLookupError

NODE_NAME = "base_placement"
#: Settings wired at start-up: read-only parameters.
READ_ONLY = frozenset({"robot", "map_topic", "cloud_topic", "cloud_reliability", "navigation_action", "pickup_action",
                       "autostart", "nav2_params_file"})
#: How often (s) a transform lookup retries while it waits for tf.
TF_POLL_S = 0.02


@dataclass(frozen=True)
class Ros2Settings(parameters.NodeSettings):
    """The shared node settings, plus the NumPy tf buffer's two."""

    tf_tolerance: float = setting("how far (s) beyond its samples a transform is held (tf2 holds none)",
                                  0.5, minimum=0.0, maximum=MAX_SECONDS)
    tf_cache: float = setting("how much (s) of each moving transform's history is kept, back from "
                              "its newest sample (tf2's cache: 10 s)", 10.0, minimum=0.0, maximum=MAX_SECONDS)
    cloud_reliability: str = setting(
        "QoS reliability of the cloud subscription: auto takes reliable when every publisher offers "
        "it (large clouds arrive far more often) and best effort otherwise (it matches any publisher)",
        "auto", choices=qos.CHOICES)
    autostart: bool = setting("configure and activate at start-up (false: wait in the unconfigured "
                              "lifecycle state for a lifecycle manager, e.g. nav2_lifecycle_manager)", True)


class RclpyFactory:
    """Builds rclpy messages for :mod:`base_placement.ros.convert` and the markers."""

    def __init__(self) -> None:
        self._classes: dict[str, type] = {}

    def new(self, msgtype: str, **values):
        cls = self._classes.get(msgtype)
        if cls is None:
            pkg, name = msgtype.split("/")[0], msgtype.split("/")[-1]
            cls = self._classes[msgtype] = getattr(importlib.import_module(f"{pkg}.msg"), name)
        return cls(**values)

    def time(self, stamp_ns: int):
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        return self.new("builtin_interfaces/Time", sec=sec, nanosec=nanosec)

    def duration(self, seconds: float):
        sec, nanosec = divmod(int(round(seconds * 1e9)), 1_000_000_000)
        return self.new("builtin_interfaces/Duration", sec=sec, nanosec=nanosec)

    def header(self, frame_id: str, stamp_ns: int):
        return self.new("std_msgs/Header", stamp=self.time(stamp_ns), frame_id=frame_id)

    def uint8s(self, data: np.ndarray):
        return array.array("B", np.ascontiguousarray(data, dtype=np.uint8).tobytes())

    def int8s(self, data: np.ndarray):
        return array.array("b", np.ascontiguousarray(data, dtype=np.int8).tobytes())


def _descriptor(spec: ParamSpec):
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType

    ptype = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
             float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
             list: ParameterType.PARAMETER_STRING_ARRAY}[spec.kind]
    d = ParameterDescriptor(name=spec.name, type=ptype, description=spec.description,
                            additional_constraints=spec.constraints, read_only=spec.name in READ_ONLY)
    if spec.kind is float and spec.minimum is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.minimum),
                                                     to_value=float(spec.maximum), step=0.0)]
    elif spec.kind is int and spec.minimum is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.minimum), to_value=int(spec.maximum), step=1)]
    return d


def _initial(spec: ParamSpec):
    """The value a parameter is declared with (ROS 2 has no "unset" double: 0 means derived)."""
    from rclpy.parameter import Parameter

    if spec.kind is list:
        return Parameter.Type.STRING_ARRAY  # an empty list has no type in rclpy: declared unset
    if spec.optional:
        return 0.0
    return spec.default


#: The lifecycle state (``lifecycle_msgs`` label) requests are served in; refused in any other.
ACTIVE = "active"
#: How long (s) deactivating waits for a running pick to end after cancelling it.
DEACTIVATE_WAIT_S = 10.0


def _managed(planner_node: PlannerNode):
    """A :class:`rclpy.lifecycle.ManagedEntity` whose transitions are ``planner_node``'s."""
    from rclpy.lifecycle import ManagedEntity

    class Managed(ManagedEntity):
        def on_configure(self, state):
            return planner_node.on_configure(state)

        def on_activate(self, state):
            return planner_node.on_activate(state)

        def on_deactivate(self, state):
            return planner_node.on_deactivate(state)

        def on_cleanup(self, state):
            return planner_node.on_cleanup(state)

        def on_shutdown(self, state):
            return planner_node.on_shutdown(state)

        def on_error(self, state):
            return planner_node.on_error(state)

    return Managed()


class PlannerNode:
    """The planner as a managed (lifecycle) rclpy node: parameters declared at construction;
    *configure* checks them and subscribes; *activate* serves; *deactivate* cancels a running
    pick and refuses requests; *cleanup* and *shutdown* release everything."""

    def __init__(self, node) -> None:
        import rclpy

        from base_placement_msgs.action import PickObject, Pickup
        from base_placement_msgs.srv import PlanStandPoints
        from nav2_msgs.action import NavigateToPose

        self.rclpy, self.node = rclpy, node
        self.PickObject, self.Pickup, self.NavigateToPose = PickObject, Pickup, NavigateToPose
        self.PlanStandPoints = PlanStandPoints
        self.factory = RclpyFactory()
        self.state = "unconfigured"
        self.planner: Planner | None = None
        self.tf: TransformBuffer | None = None
        self._after: AfterReply | None = None  # draws the plans' markers after their replies
        self._unseen = None  # the newest plan's markers, not drawn: nobody subscribed yet
        self._entities: list[tuple[str, Any]] = []  # what configure created: (kind, entity)
        self._busy = threading.Lock()
        self._wiring = threading.RLock()  # the cloud's re-subscription against cleanup
        self._preempt = threading.Event()  # set while deactivating: a running pick ends preempted
        self._failure: BaseException | None = None  # why the last configure failed
        self._quiet = False  # autostart: a failed configure is the exit's one line, not a log line
        spec = next(s for s in parameters.settings_specs(Ros2Settings) if s.name == "autostart")
        node.declare_parameter(spec.name, spec.default, _descriptor(spec))
        self.autostart = bool(node.get_parameter(spec.name).value)
        self._declare_error: BasePlacementError | None = None
        try:
            self.specs = parameters.all_specs(Ros2Settings, self._declare_robot())
            self._declare_parameters()
        except BasePlacementError as exc:
            if self.autostart:
                raise
            self._declare_error = exc  # configure fails with it
        node.add_on_set_parameters_callback(self._on_set_parameters)
        node.add_managed_entity(_managed(self))

    def start(self) -> None:
        """``autostart``: configure and activate now; a failed configure raises its error."""
        from rclpy.lifecycle import TransitionCallbackReturn

        self._quiet = True
        try:
            if self.node.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                raise self._failure or RequestFailed("configure failed")
        finally:
            self._quiet = False
        self.node.trigger_activate()

    def refusal(self) -> str | None:
        """Why a request is refused now (None when active)."""
        if self.state == ACTIVE:
            return None
        return f"node is inactive (lifecycle state: {self.state})"

    # -- lifecycle ------------------------------------------------------------------------------
    def on_configure(self, _state):
        from rclpy.lifecycle import TransitionCallbackReturn

        self._failure, self.state = None, "configuring"
        try:
            self._configure()
        except Exception as exc:  # a bad parameter or file: one line, the node stays unconfigured
            self._release()
            self._failure, self.state = exc, "unconfigured"
            if not self._quiet:
                text = str(exc) if isinstance(exc, BasePlacementError) else f"{type(exc).__name__}: {exc}"
                self.node.get_logger().error(f"configure failed: {text}")
            return TransitionCallbackReturn.FAILURE
        self.state = "inactive"
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, _state):
        from rclpy.lifecycle import TransitionCallbackReturn

        self._preempt.clear()
        self.state = ACTIVE
        name = self.node.get_fully_qualified_name()
        self.node.get_logger().info(
            f"active: map {self.settings.map_topic}, cloud {self.settings.cloud_topic}, "
            f"service {name}/plan_stand_points, action {name}/pick_object")
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, _state):
        from rclpy.lifecycle import TransitionCallbackReturn

        self.state = "deactivating"
        self._stop_serving()
        self.state = "inactive"
        self.node.get_logger().info("inactive: requests are refused until activated again")
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, _state):
        from rclpy.lifecycle import TransitionCallbackReturn

        self._release()
        self.state = "unconfigured"
        self.node.get_logger().info("unconfigured: subscriptions, service and action released")
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, _state):
        from rclpy.lifecycle import TransitionCallbackReturn

        self.state = "shuttingdown"
        self._stop_serving()
        self._release()
        self.state = "finalized"
        self.node.get_logger().info("finalized: everything released")
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, _state):
        from rclpy.lifecycle import TransitionCallbackReturn

        self.state = "errorprocessing"
        self._stop_serving()
        self._release()
        self.state = "unconfigured"
        return TransitionCallbackReturn.SUCCESS

    def _stop_serving(self) -> None:
        """Refuse new requests; a running pick is cancelled (its Nav2 goal too) and waited for."""
        self._preempt.set()
        if self._busy.acquire(timeout=DEACTIVATE_WAIT_S):
            self._busy.release()
        else:
            self.node.get_logger().warning(f"the running pick did not end within {DEACTIVATE_WAIT_S:g} s")

    def _configure(self) -> None:
        """Check the parameters, then subscribe and open the service and the action."""
        from nav_msgs.msg import OccupancyGrid
        from rclpy.action import ActionClient, ActionServer, CancelResponse, GoalResponse
        from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
        from rclpy.event_handler import PublisherEventCallbacks

        from base_placement.ros.ros2.executor import InlineCallbackGroup
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from tf2_msgs.msg import TFMessage
        from visualization_msgs.msg import MarkerArray

        if self._declare_error is not None:
            raise self._declare_error
        node = self.node
        self.params, self.settings = parameters.configure(self._raw_values(), Ros2Settings)
        reach_map = parameters.reach_model(self.settings, self.params)
        s = self.settings
        if s.nav2_params_file:
            p = self.params
            shape = (f"polygon {parameters.footprint_text(p.footprint)}" if p.footprint is not None
                     else f"radius {p.robot_radius:g} m")
            node.get_logger().info(f"footprint from {s.nav2_params_file}: {shape}, footprint_padding "
                                   f"{p.footprint_padding:g} m (instead of the robot profile's)")
        self.tf = TransformBuffer(tolerance_s=s.tf_tolerance, max_age_s=s.tf_cache)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                             reliability=ReliabilityPolicy.RELIABLE)
        tf_static = QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                               reliability=ReliabilityPolicy.RELIABLE)
        # the inputs run in the executor's spinning thread (ros2.executor), the map (converted
        # on arrival) and the requests in its pool
        inputs, maps, calls = InlineCallbackGroup(), MutuallyExclusiveCallbackGroup(), ReentrantCallbackGroup()
        keep = self._entities.append
        self.markers = node.create_publisher(MarkerArray, "~/markers", latched, callback_group=inputs,
                                             event_callbacks=PublisherEventCallbacks(matched=self._on_matched))
        keep(("publisher", self.markers))
        self._unseen = None
        self._after = AfterReply(self._after_replies, name="base_placement-markers", on_error=lambda exc:
                                 self.node.get_logger().warning(f"could not publish the markers: {exc}"))
        self.planner = Planner(self.params, self.lookup, base_frame=s.base_frame, map_topic=s.map_topic,
                               cloud_topic=s.cloud_topic, input_timeout=s.input_timeout,
                               on_plan=self._publish_markers, reach_map=reach_map,
                               lookup_now=self.lookup_now, arrival_timeout=s.tf_timeout)
        keep(("subscription", node.create_subscription(OccupancyGrid, s.map_topic, self._on_map, latched,
                                                       callback_group=maps)))
        self._cloud_sub, self._cloud_reliability, self._inputs = None, None, inputs
        self._subscribe_cloud()
        if s.cloud_reliability == "auto":  # publishers come and go: look again every second
            keep(("timer", node.create_timer(1.0, self._subscribe_cloud, callback_group=inputs)))
        keep(("subscription", node.create_subscription(TFMessage, "/tf", self._on_tf, QoSProfile(depth=100),
                                                       callback_group=inputs)))
        keep(("subscription", node.create_subscription(TFMessage, "/tf_static", self._on_tf_static, tf_static,
                                                       callback_group=inputs)))
        keep(("timer", node.create_timer(1.0, self._compact_tf, callback_group=inputs)))
        self.navigation = ActionClient(node, self.NavigateToPose, s.navigation_action, callback_group=calls)
        self.pickup = ActionClient(node, self.Pickup, s.pickup_action, callback_group=calls)
        keep(("action", self.navigation))
        keep(("action", self.pickup))
        keep(("service", node.create_service(self.PlanStandPoints, "~/plan_stand_points", self._on_plan,
                                             callback_group=calls)))
        keep(("action", ActionServer(node, self.PickObject, "~/pick_object", execute_callback=self._on_pick,
                                     callback_group=calls, goal_callback=self._on_goal,
                                     cancel_callback=lambda _: CancelResponse.ACCEPT)))
        self._goal_response = GoalResponse

    def _release(self) -> None:
        """Destroy what configure created (subscriptions, timers, service, action server and
        clients, publisher) and drop the map, cloud and tf."""
        node = self.node
        if self._after is not None:  # what is queued is drawn before the publisher goes
            self._after.close()
            self._after = None
        self._unseen = None
        with self._wiring:
            for kind, entity in reversed(self._entities):
                if kind == "action":
                    entity.destroy()
                else:
                    getattr(node, f"destroy_{kind}")(entity)
            self._entities.clear()
            if getattr(self, "_cloud_sub", None) is not None:
                node.destroy_subscription(self._cloud_sub)
            self._cloud_sub = None
            if self.planner is not None:
                self.planner.close()
            self.planner, self.tf = None, None

    def _on_goal(self, _goal):
        refused = self.refusal()
        if refused is not None:
            self.node.get_logger().warning(f"pick_object refused: {refused}")
            return self._goal_response.REJECT
        return self._goal_response.REJECT if self._busy.locked() else self._goal_response.ACCEPT

    # -- parameters ---------------------------------------------------------------------------
    def _raw_values(self) -> dict[str, Any]:
        """The declared parameters' values (an unset string list is left out: its default)."""
        from rclpy.exceptions import ParameterUninitializedException

        values = {}
        for spec in self.specs:
            try:
                value = self.node.get_parameter(spec.name).value
            except ParameterUninitializedException:
                continue
            if value is not None:
                values[spec.name] = list(value) if spec.kind is list else value
        return values

    def _declare_robot(self):
        """Declare the read-only ``robot`` parameter first and load its profile: the profile's
        values are the other planner parameters' defaults."""
        spec = next(s for s in parameters.settings_specs(Ros2Settings) if s.name == "robot")
        self.node.declare_parameter(spec.name, spec.default, _descriptor(spec))
        return parameters.robot_profile({"robot": self.node.get_parameter(spec.name).value})

    def _declare_parameters(self):
        from rclpy.exceptions import ParameterException

        for spec in self.specs:
            if self.node.has_parameter(spec.name):  # robot, declared first
                continue
            try:
                self.node.declare_parameter(spec.name, _initial(spec), _descriptor(spec))
            except ParameterException as exc:
                raise InvalidParameterError(f"parameter {spec.name}: {str(exc).split(': ' + spec.name)[0]}") from None

    def _on_set_parameters(self, changed):
        from rcl_interfaces.msg import SetParametersResult

        values = self._raw_values()
        values.update({p.name: list(p.value) if isinstance(p.value, (list, tuple)) else p.value
                       for p in changed})
        if self._declare_error is not None or self.planner is None:  # unconfigured: configure checks them
            return SetParametersResult(successful=True)
        try:
            params, settings = parameters.configure(values, Ros2Settings)
        except BasePlacementError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        try:
            reach_map = parameters.reach_model(settings, params)
        except BasePlacementError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.params, self.settings = params, settings
        self.planner.params, self.planner.base_frame = params, settings.base_frame
        self.planner.reach_map = reach_map
        self.planner.input_timeout = settings.input_timeout
        self.planner.arrival_timeout = settings.tf_timeout
        self.tf.tolerance_ns = int(round(settings.tf_tolerance * 1e9))  # the buffer is thread-safe
        self.tf.max_age_ns = int(round(settings.tf_cache * 1e9))
        return SetParametersResult(successful=True)

    # -- inputs -------------------------------------------------------------------------------
    def now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def _on_map(self, msg) -> None:
        planner = self.planner
        if planner is None:  # a message that was on its way at cleanup
            return
        try:
            planner.set_map(msg)
        except BasePlacementError as exc:
            self.node.get_logger().warning(f"ignoring the map on {self.settings.map_topic}: {exc}")

    def _add_tf(self, msg, static: bool) -> None:
        buffer = self.tf
        if buffer is None:
            return
        try:
            buffer.add_message(msg, static=static)
        except BasePlacementError as exc:
            self.node.get_logger().warning(f"ignoring a bad transform: {exc}")

    def _subscribe_cloud(self) -> None:
        """(Re-)subscribe to the cloud with the reliability :func:`qos.cloud_reliability` picks
        for the current publishers (sensor-data QoS otherwise: keep last 5, volatile)."""
        with self._wiring:
            self._resubscribe_cloud()

    def _resubscribe_cloud(self) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
        from sensor_msgs.msg import PointCloud2

        planner = self.planner
        if planner is None:
            return
        topic = self.node.resolve_topic_name(self.settings.cloud_topic)
        offered = ["reliable" if info.qos_profile.reliability == ReliabilityPolicy.RELIABLE else "best_effort"
                   for info in self.node.get_publishers_info_by_topic(topic)]
        want = qos.cloud_reliability(self.settings.cloud_reliability, offered)
        if want == self._cloud_reliability:
            return
        if self._cloud_sub is not None:
            self.node.destroy_subscription(self._cloud_sub)
        profile = QoSProfile(history=qos_profile_sensor_data.history, depth=qos_profile_sensor_data.depth,
                             durability=qos_profile_sensor_data.durability,
                             reliability=ReliabilityPolicy.RELIABLE if want == "reliable"
                             else ReliabilityPolicy.BEST_EFFORT)
        self._cloud_sub = self.node.create_subscription(PointCloud2, topic, planner.set_cloud, profile,
                                                        callback_group=self._inputs)
        if self._cloud_reliability is not None or offered:
            self.node.get_logger().info(f"subscribed to {topic} with {want} QoS (its publishers offer "
                                        f"{', '.join(offered) or 'nothing yet'})")
        self._cloud_reliability = want

    def _compact_tf(self) -> None:
        if self.tf is not None:
            self.tf.compact()  # keeps the buffer at tf_cache seconds even when nobody asks

    def _on_tf(self, msg) -> None:
        self._add_tf(msg, False)

    def _on_tf_static(self, msg) -> None:
        self._add_tf(msg, True)

    def lookup(self, target: str, source: str, stamp_ns: int | None) -> np.ndarray:
        """``T_target_source`` (4x4) at ``stamp_ns`` (None or 0: now), waiting up to
        ``tf_timeout`` for tf to know it."""
        if target.lstrip("/") == source.lstrip("/"):
            return np.eye(4)
        stamp = int(stamp_ns) if stamp_ns else self.now_ns()
        deadline = time.monotonic() + self.settings.tf_timeout
        while True:
            try:
                return self.tf.lookup(target, source, stamp)
            except TransformLookupError as exc:
                if time.monotonic() >= deadline:
                    when = "latest" if not stamp_ns else f"{stamp_ns / 1e9:.3f} s"
                    raise RequestFailed(f"no transform {source} -> {target} at {when}: {exc}") from None
            time.sleep(TF_POLL_S)

    def lookup_now(self, target: str, source: str, stamp_ns: int | None) -> np.ndarray:
        """``T_target_source`` (4x4) at ``stamp_ns`` if tf knows every moving transform on both
        sides of it (no tolerance: the values :meth:`lookup` gives there); raises at once
        otherwise. For the cloud's conversion on arrival."""
        if target.lstrip("/") == source.lstrip("/"):
            return np.eye(4)
        buffer = self.tf
        if buffer is None or not stamp_ns:
            raise RequestFailed("no transform yet")
        return buffer.lookup(target, source, int(stamp_ns), tolerance_s=0.0)

    def _publish_markers(self, plan, frame: str) -> None:
        """Record the plan (``record``: before the reply, one file per request) and hand it to
        the after-reply worker, which draws its markers."""
        stamp_ns = self.now_ns()
        if self.settings.record:  # the plan as a Foxglove recording (node_core.recording)
            from base_placement.ros.node_core.recording import record_plan

            try:
                record_plan(self.settings.record, self.planner, plan, frame, stamp_ns)
            except (OSError, BasePlacementError) as exc:
                self.node.get_logger().warning(f"could not write a recording into {self.settings.record}: {exc}")
        after = self._after
        if after is not None:
            after.submit((plan, frame, stamp_ns))

    def _after_replies(self, items: list) -> None:
        """(Worker thread) draw the newest plan's markers when someone subscribes to them, else
        keep it for the first subscriber."""
        plan, frame, stamp_ns = items[-1]
        if self.markers.get_subscription_count() == 0:
            self._unseen = items[-1]
            if self.markers.get_subscription_count() == 0:  # (one that matched meanwhile saw none)
                return
        self._unseen = None
        self.markers.publish(plan_markers(plan, self.factory, frame=frame, stamp_ns=stamp_ns))

    def _on_matched(self, info) -> None:
        """A subscriber came to ``~/markers``: draw the newest plan if it was not drawn."""
        unseen, after = self._unseen, self._after
        if unseen is not None and after is not None and info.current_count_change > 0:
            after.submit(unseen)

    def pose_stamped(self, pose: Pose2D, frame: str):
        f = self.factory
        return f.new("geometry_msgs/PoseStamped", header=f.header(frame, self.now_ns()),
                     pose=pose2d_to_pose(pose, f))

    # -- service --------------------------------------------------------------------------------
    def _on_plan(self, request, response):
        refused = self.refusal()
        planner = self.planner
        if refused is not None or planner is None:
            response.success, response.message = False, refused or "node is not configured"
            return response
        reply = planner.request(request.object, request.width, request.height)
        if not reply.success:
            self.node.get_logger().warning(f"plan_stand_points failed: {reply.message}")
        return self._fill_response(reply, response)

    def _fill_response(self, reply: PlanReply, resp):
        f = self.factory
        resp.success, resp.message = reply.success, reply.message
        if not reply.success:
            return resp
        from base_placement_msgs.msg import PlacementTry

        resp.costs = list(reply.costs)
        resp.candidates.header = f.header(reply.frame, self.now_ns())
        resp.candidates.poses = [pose2d_to_pose(c, f) for c in reply.candidates]
        resp.distances = list(reply.distances)
        resp.rejected = [
            PlacementTry(position=f.new("geometry_msgs/Point", x=t.x, y=t.y, z=0.0),
                         direction=float(t.direction), distance=float(t.distance), reasons=list(t.reasons),
                         body_points=int(t.body_points), arm_points=int(t.arm_points))
            for t in reply.rejected]
        return resp

    # -- action ---------------------------------------------------------------------------------
    def _on_pick(self, goal_handle):
        with self._busy:  # held until the result is set: deactivating waits for it
            goal = goal_handle.request
            planner, settings = self.planner, self.settings
            if self.refusal() is not None or planner is None:  # deactivated since it was accepted
                reply = PickReply("preempted", False, "preempted", 0, "preempted")
            else:
                reply = pick_object(planner, RclpyClients(self, goal_handle), settings, goal.object,
                                    goal.width, goal.height)
            result = self.PickObject.Result(**result_fields(reply, self.pose_stamped))
            if reply.status == "succeeded":
                goal_handle.succeed()
            elif reply.status == "preempted" and goal_handle.is_cancel_requested:
                goal_handle.canceled()
            elif reply.status == "preempted":  # the node is deactivating: aborted, as Nav2's servers do
                self.node.get_logger().warning("pick_object preempted: the node is leaving the active state")
                goal_handle.abort()
            else:
                self.node.get_logger().warning(f"pick_object failed: {reply.message}")
                goal_handle.abort()
            return result


def run(argv: list[str]) -> None:
    """Start the node (``argv``: the program name, then ``--ros-args ...``) and spin until shutdown.

    Must run in the ROS 2 overlay (:func:`base_placement.ros.ros2.overlay.exec_in_overlay`)."""
    try:
        import rclpy
        from rclpy.executors import ExternalShutdownException
        from rclpy.lifecycle import LifecycleNode

        from base_placement.ros.ros2.executor import NodeExecutor
    except ImportError as exc:
        raise RequestFailed(f"the ROS 2 node needs rclpy ({exc}): run `make setup`") from None
    one_blas_thread()  # (node_core.blas: OpenBLAS's spinning threads would take a core)
    rclpy.init(args=argv)
    try:
        extra = rclpy.utilities.remove_ros_args(argv)[1:]
        if extra:
            raise InvalidParameterError(f"unexpected argument(s) {' '.join(extra)}: ROS arguments go "
                                        "after --ros-args (-p name:=value, --params-file FILE, -r __ns:=/ns)")
        node = LifecycleNode(NODE_NAME)
        try:
            planner_node = PlannerNode(node)
            if planner_node.autostart:
                planner_node.start()
            else:
                node.get_logger().info("unconfigured: waiting for a lifecycle manager (autostart is false)")
        except BaseException:
            node.destroy_node()
            raise
        executor = NodeExecutor(num_threads=4)  # (ros2.executor: the inputs in its spinning thread)
        executor.add_node(node)
        try:
            executor.spin()
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
    finally:
        rclpy.try_shutdown()



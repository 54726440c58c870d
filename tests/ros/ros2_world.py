"""The test's side of the ROS 2 graph, as a process of its own (rclpy in the ROS 2 overlay).

Run by ``tests/ros/test_ros2_node.py`` (``python ros2_world.py EXPORT_DIR NAMESPACE``). Its rclpy
node publishes the map (from the `sim export` map_server YAML, transient-local), the exported
cloud in the head camera's optical frame (reliable QoS, as camera drivers publish by default) and tf (``/tf_static``: map -> camera
and map -> base_link, always the full set, as tf2_ros' static broadcaster does), and runs a
stand-in Nav2 ``navigate_to_pose`` server (it aborts the first goal when told to, leaving the
robot elsewhere) and a stand-in ``pickup`` server. It talks to the planner node as any ROS 2
client does (service, action, parameter services, the latched markers).

It is a separate process because ROS 2's ``geometry_msgs``, ``std_msgs``, ... share their names
with the ROS 1 modules the pytest process has imported for the ROS 1 node's tests. The pytest
side sends one JSON command a line on stdin and reads one JSON reply a line from stdout
(``{"ok": ...}`` or ``{"error": "..."}``); the checks are made there, against the library.
"""

from __future__ import annotations

import json
import sys
import threading
import time
import traceback
from pathlib import Path

import numpy as np
import rclpy
from action_msgs.msg import GoalStatus
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.action import ActionClient, ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import PointCloud2
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from base_placement.core.pose import Pose2D
from base_placement.io.cloudfile import load_cloud
from base_placement.io.mapfile import load_map
from base_placement.ros.convert import (
    cloud_to_msg,
    grid_to_msg,
    matrix_to_pose2d,
    matrix_to_transform,
    pose2d_to_matrix,
    pose_to_matrix,
)
from base_placement.ros.ros2.node import RclpyFactory
from base_placement_msgs.action import PickObject, Pickup
from base_placement_msgs.srv import PlanStandPoints
from nav2_msgs.action import NavigateToPose

CAMERA = "head_rgbd_sensor_rgb_frame"
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)


def wait_future(future, timeout: float, what: str):
    """The future's result, waiting up to ``timeout`` s (an upper bound for a loaded machine)."""
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    if not done.wait(timeout):
        raise TimeoutError(f"no answer to {what} in {timeout:g} s")
    return future.result()


class World:
    def __init__(self, export: Path, namespace: str) -> None:
        import json as _json

        self.node = rclpy.create_node("base_placement_test_world", namespace=namespace)
        self.f = RclpyFactory()
        self.ns = namespace.rstrip("/")
        cam = _json.loads((export / "camera.json").read_text())
        self.T_map_camera = np.array(cam["T_map_camera"])
        self.cloud = load_cloud(export / "cloud.ply")
        grid = load_map(export / "map.yaml")
        group = ReentrantCallbackGroup()
        self.static_pub = self.node.create_publisher(
            TFMessage, "/tf_static", QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                                                reliability=ReliabilityPolicy.RELIABLE))
        self.tf_pub = self.node.create_publisher(TFMessage, "/tf", QoSProfile(depth=100))
        self._static: dict[str, object] = {}
        self.set_static("map", CAMERA, self.T_map_camera)
        self.map_pub = self.node.create_publisher(OccupancyGrid, "/map", LATCHED)
        self.map_pub.publish(grid_to_msg(grid, self.f, frame="map", stamp_ns=self.now()))
        # reliable, as realsense-ros and most camera drivers publish by default (a best-effort
        # subscriber rarely gets a whole 3 MB cloud over Fast DDS's default transports)
        self.cloud_pub = self.node.create_publisher(PointCloud2, "/points", QoSProfile(depth=5))
        self.stream_cloud()
        self.node.create_timer(0.2, self._publish_cloud)  # 5 Hz, as a camera does
        self.nav_goals: list[list[float]] = []
        self.nav_cancelled = 0
        self.fail_next_goal = False
        self.nav_delay = 0.0
        self.stuck_at: Pose2D | None = None
        self.clean_on_arrival = False
        self.pickups: list[list[float]] = []
        self.markers: list = []
        self._markers_before = 0
        self._markers_topic, self._group = f"{self.ns}/base_placement/markers", group
        self._markers_sub = self.node.create_subscription(MarkerArray, self._markers_topic, self.markers.append,
                                                          LATCHED, callback_group=group)
        self.nav_server = ActionServer(self.node, NavigateToPose, "navigate_to_pose", self._navigate,
                                       cancel_callback=lambda _: CancelResponse.ACCEPT, callback_group=group)
        self.pickup_server = ActionServer(self.node, Pickup, "pickup", self._pickup, callback_group=group)
        node_name = f"{self.ns}/base_placement"
        self.plan_client = self.node.create_client(PlanStandPoints, f"{node_name}/plan_stand_points",
                                                   callback_group=group)
        self.pick_client = ActionClient(self.node, PickObject, f"{node_name}/pick_object", callback_group=group)
        self.set_client = self.node.create_client(SetParameters, f"{node_name}/set_parameters",
                                                  callback_group=group)
        self.get_client = self.node.create_client(GetParameters, f"{node_name}/get_parameters",
                                                  callback_group=group)

    def now(self) -> int:
        return self.node.get_clock().now().nanoseconds

    # -- inputs -------------------------------------------------------------------------------
    def set_static(self, parent: str, child: str, T) -> None:
        self._static[child] = self.f.new("geometry_msgs/TransformStamped", header=self.f.header(parent, self.now()),
                                         child_frame_id=child, transform=matrix_to_transform(np.asarray(T), self.f))
        self.static_pub.publish(TFMessage(transforms=list(self._static.values())))

    def set_base(self, x: float, y: float, yaw: float) -> None:
        self.set_static("map", "base_link", pose2d_to_matrix(Pose2D(x, y, yaw)))

    def stream_cloud(self, frame: str = CAMERA, count: int | None = None, extra=None) -> None:
        """From now on the camera streams the first ``count`` points (all: None) in ``frame``, and
        the ``extra`` points (map frame) too."""
        T_cam_map = np.linalg.inv(self.T_map_camera)
        points = self.cloud if count is None else self.cloud[:count]
        if extra is not None:
            points = np.vstack([points, extra])
        local = points @ T_cam_map[:3, :3].T + T_cam_map[:3, 3]
        self._cloud_msg = cloud_to_msg(local, self.f, frame=frame, stamp_ns=self.now(), float64=True)

    def _publish_cloud(self) -> None:
        msg = self._cloud_msg
        msg.header.stamp = self.f.time(self.now())  # a camera's frames differ only in their stamp here
        self.cloud_pub.publish(msg)

    # -- stand-in servers ----------------------------------------------------------------------
    def _navigate(self, goal_handle):
        pose = matrix_to_pose2d(pose_to_matrix(goal_handle.request.pose.pose))
        self.nav_goals.append([pose.x, pose.y, pose.yaw])
        deadline = time.monotonic() + self.nav_delay
        while time.monotonic() < deadline:
            if goal_handle.is_cancel_requested:
                self.nav_cancelled += 1
                goal_handle.canceled()
                return NavigateToPose.Result()
            time.sleep(0.02)
        if self.fail_next_goal:
            self.fail_next_goal = False
            if self.stuck_at is not None:  # the robot gave up somewhere else
                self.set_base(self.stuck_at.x, self.stuck_at.y, self.stuck_at.yaw)
                time.sleep(1.0)  # let the node's tf subscription see it before the result (a loaded machine)
            goal_handle.abort()
            # Jazzy's bt_navigator passes on the failing server's code: 208 is the planner's NO_VALID_PATH
            return NavigateToPose.Result(error_code=208, error_msg="stand-in: first goal fails")
        self.set_base(pose.x, pose.y, pose.yaw)  # the robot is there now
        if self.clean_on_arrival:  # seen nearer, the specks are gone
            self.clean_on_arrival = False
            self.stream_cloud()
        time.sleep(0.1)
        goal_handle.succeed()
        return NavigateToPose.Result()

    def _pickup(self, goal_handle):
        p = goal_handle.request.object.point
        self.pickups.append([p.x, p.y, p.z])
        goal_handle.succeed()
        return Pickup.Result(success=True, reason="")

    # -- commands ------------------------------------------------------------------------------
    def configure_nav(self, fail_next_goal=False, nav_delay=0.0, stuck_at=None):
        """How the stand-in Nav2 treats the next goals; clears the goals and pickups seen."""
        self.fail_next_goal, self.nav_delay = fail_next_goal, nav_delay
        self.stuck_at = Pose2D(*stuck_at) if stuck_at else None
        self.nav_goals.clear()
        self.pickups.clear()
        self.nav_cancelled = 0
        return True

    def set_object(self, position, size):
        """The object the requests name (map frame, m) and its width and height (m)."""
        self.object, self.size = tuple(position), tuple(size)
        return True

    def wait_ready(self, timeout: float = 30.0):
        deadline = time.monotonic() + timeout
        while not self.plan_client.wait_for_service(timeout_sec=0.2):
            if time.monotonic() > deadline:
                raise TimeoutError("the node's plan_stand_points service did not appear")
        if not self.pick_client.wait_for_server(timeout_sec=max(0.1, deadline - time.monotonic())):
            raise TimeoutError("the node's pick_object action did not appear")
        return True

    def point(self, frame: str):
        x, y, z = self.object
        if frame != "map":  # the same point, expressed in the camera frame
            x, y, z = (np.linalg.inv(self.T_map_camera) @ np.array([x, y, z, 1.0]))[:3]
        return self.f.new("geometry_msgs/PointStamped", header=self.f.header(frame, 0),
                          point=self.f.new("geometry_msgs/Point", x=float(x), y=float(y), z=float(z)))

    def plan(self, frame="map", width=None, height=None):
        self._markers_before = len(self.markers)
        req = PlanStandPoints.Request(object=self.point(frame), width=float(self.size[0] if width is None else width),
                                      height=float(self.size[1] if height is None else height))
        resp = wait_future(self.plan_client.call_async(req), 60, "plan_stand_points")
        poses = [matrix_to_pose2d(pose_to_matrix(p)) for p in resp.candidates.poses]
        return {"success": resp.success, "message": resp.message, "frame": resp.candidates.header.frame_id,
                "poses": [[p.x, p.y, p.yaw] for p in poses], "costs": list(resp.costs),
                "distances": list(resp.distances),
                "rejected": [[list(r.reasons), r.body_points, r.arm_points, r.position.x, r.position.y]
                             for r in resp.rejected]}

    def latest_markers(self, timeout: float = 10.0):
        """The markers the node published for the last plan request."""
        deadline = time.monotonic() + timeout
        while len(self.markers) <= self._markers_before and time.monotonic() < deadline:
            time.sleep(0.02)
        if len(self.markers) <= self._markers_before:
            raise TimeoutError("no markers for the last plan")
        array = self.markers[-1]
        by_ns: dict[str, int] = {}
        for m in array.markers[1:]:
            by_ns[m.ns] = by_ns.get(m.ns, 0) + 1
        return {"by_ns": by_ns, "first_action": array.markers[0].action, "frame": array.markers[0].header.frame_id}

    def late_markers(self, width: float, timeout: float = 20.0):
        """Unsubscribe from the markers, plan for an object ``width`` wide while nobody
        subscribes, then subscribe again: the markers the new subscription gets (the object
        marker's width and the counts by namespace)."""
        self.node.destroy_subscription(self._markers_sub)
        deadline = time.monotonic() + timeout
        while self.node.count_subscribers(self._markers_topic) and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)  # the node's side of the graph learns it too
        resp = self.plan(width=width)
        if not resp["success"]:
            raise RuntimeError(resp["message"])
        time.sleep(0.5)  # (the node would have drawn by now, had anybody listened)
        got: list = []

        def arrived(array):
            got.append(array)
            self.markers.append(array)

        self._markers_sub = self.node.create_subscription(MarkerArray, self._markers_topic, arrived, LATCHED,
                                                          callback_group=self._group)
        def width_of(array):
            return next(m.scale.x for m in array.markers if m.ns == "object")

        # the latched markers of the plan before come first; the newest plan's follow
        while not (got and abs(width_of(got[-1]) - width) < 1e-9) and time.monotonic() < deadline:
            time.sleep(0.02)
        if not got:
            raise TimeoutError("a late subscriber got no markers")
        by_ns: dict[str, int] = {}
        for m in got[-1].markers[1:]:
            by_ns[m.ns] = by_ns.get(m.ns, 0) + 1
        obj = next(m for m in got[-1].markers if m.ns == "object")
        return {"object_width": obj.scale.x, "by_ns": by_ns, "rejected": len(resp["rejected"]),
                "poses": len(resp["poses"])}

    def pick(self, cancel_after_first_goal=False, timeout=90.0, feedback_count=4):
        feedback = []
        goal = PickObject.Goal(object=self.point("map"), width=float(self.size[0]), height=float(self.size[1]))
        handle = wait_future(self.pick_client.send_goal_async(
            goal, feedback_callback=lambda fb: feedback.append([fb.feedback.attempt, fb.feedback.state])), 30, "the pick goal")
        if not handle.accepted:
            return {"accepted": False}
        second_accepted = None
        if cancel_after_first_goal:
            deadline = time.monotonic() + 30
            while not self.nav_goals and time.monotonic() < deadline:
                time.sleep(0.02)
            second = wait_future(self.pick_client.send_goal_async(goal), 30, "a second pick goal")  # while the first runs
            second_accepted = second.accepted
            wait_future(handle.cancel_goal_async(), 30, "the pick's cancel")
        result = wait_future(handle.get_result_async(), timeout, "the pick's result")
        deadline = time.monotonic() + 15  # the Nav2 goal's cancel travels on its own connection
        while cancel_after_first_goal and not self.nav_cancelled and time.monotonic() < deadline:
            time.sleep(0.02)
        deadline = time.monotonic() + 10  # feedback may trail the result on another connection
        while time.monotonic() < deadline and feedback and not cancel_after_first_goal and \
                len(feedback) < feedback_count and result.status == GoalStatus.STATUS_SUCCEEDED:
            time.sleep(0.02)
        r = result.result
        return {"accepted": True, "status": {GoalStatus.STATUS_SUCCEEDED: "succeeded",
                                             GoalStatus.STATUS_ABORTED: "aborted",
                                             GoalStatus.STATUS_CANCELED: "canceled"}.get(result.status, str(result.status)),
                "success": r.success, "failure_reason": r.failure_reason, "attempts": r.attempts,
                "stand_point": [r.stand_point.pose.position.x, r.stand_point.pose.position.y],
                "second_look": r.second_look, "viewpoints_driven": r.viewpoints_driven,
                "feedback": feedback, "nav_goals": self.nav_goals, "pickups": self.pickups,
                "nav_cancelled": self.nav_cancelled, "second_accepted": second_accepted}

    def set_parameter(self, name, value):
        if isinstance(value, bool):
            pv = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
        elif isinstance(value, int):
            pv = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
        elif isinstance(value, float):
            pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
        else:
            pv = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=str(value))
        assert self.set_client.wait_for_service(timeout_sec=30)
        resp = wait_future(self.set_client.call_async(
            SetParameters.Request(parameters=[ParameterMsg(name=name, value=pv)])), 30, "set_parameters")
        return {"successful": resp.results[0].successful, "reason": resp.results[0].reason}

    def get_parameter(self, name):
        assert self.get_client.wait_for_service(timeout_sec=30)
        resp = wait_future(self.get_client.call_async(GetParameters.Request(names=[name])), 30, "get_parameters")
        v = resp.values[0]
        return {ParameterType.PARAMETER_DOUBLE: v.double_value, ParameterType.PARAMETER_INTEGER: v.integer_value,
                ParameterType.PARAMETER_BOOL: v.bool_value, ParameterType.PARAMETER_STRING: v.string_value
                }.get(v.type)

    def cloud_subscriptions(self):
        """The reliability of every subscription to ``/points`` (the node's), as the graph has it."""
        return ["reliable" if i.qos_profile.reliability == ReliabilityPolicy.RELIABLE else "best_effort"
                for i in self.node.get_subscriptions_info_by_topic("/points")]

    # -- lifecycle (tests/ros/test_ros2_lifecycle.py) -------------------------------------------
    def _lifecycle_clients(self, node: str):
        """ChangeState and GetState clients of ``node`` (a name in our namespace)."""
        from lifecycle_msgs.srv import ChangeState, GetState

        clients = getattr(self, "_lifecycle", None)
        if clients is None:
            clients = self._lifecycle = {}
        if node not in clients:
            group = ReentrantCallbackGroup()
            clients[node] = (self.node.create_client(ChangeState, f"{self.ns}/{node}/change_state", callback_group=group),
                             self.node.create_client(GetState, f"{self.ns}/{node}/get_state", callback_group=group))
        return clients[node]

    def lifecycle(self, transition, node="base_placement", timeout=60.0):
        """Ask ``node`` for a transition by its label (configure, activate, deactivate, cleanup,
        shutdown), as nav2_lifecycle_manager does; whether it succeeded."""
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        change, _ = self._lifecycle_clients(node)
        if not change.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"{node}/change_state did not appear in {timeout:g} s")
        resp = wait_future(change.call_async(ChangeState.Request(transition=Transition(label=transition))),
                           timeout, f"{node}/change_state {transition}")
        return resp.success

    def lifecycle_state(self, node="base_placement", timeout=60.0):
        """The label of ``node``'s lifecycle state (unconfigured, inactive, active, finalized)."""
        from lifecycle_msgs.srv import GetState

        _, get = self._lifecycle_clients(node)
        if not get.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"{node}/get_state did not appear in {timeout:g} s")
        return wait_future(get.call_async(GetState.Request()), timeout, f"{node}/get_state").current_state.label

    def plan_with(self, node, timeout=60.0, **args):
        """:meth:`plan` through another node's ``plan_stand_points`` (a name in our namespace)."""
        clients = getattr(self, "_plan_clients", None)
        if clients is None:
            clients = self._plan_clients = {}
        if node not in clients:
            clients[node] = self.node.create_client(PlanStandPoints, f"{self.ns}/{node}/plan_stand_points")
        if not clients[node].wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"{node}/plan_stand_points did not appear in {timeout:g} s")
        saved, self.plan_client = self.plan_client, clients[node]
        try:
            return self.plan(**args)
        finally:
            self.plan_client = saved

    def pick_then(self, transition, timeout=60.0):
        """Send a pick, wait for its first Nav2 goal, then ask the node for ``transition``
        (while the goal runs: ``configure_nav(nav_delay=...)``); the pick's outcome."""
        goal = PickObject.Goal(object=self.point("map"), width=float(self.size[0]), height=float(self.size[1]))
        if not self.pick_client.wait_for_server(timeout_sec=30):
            raise TimeoutError("the node's pick_object action did not appear")
        handle = wait_future(self.pick_client.send_goal_async(goal), 30, "the pick goal")
        if not handle.accepted:
            return {"accepted": False}
        deadline = time.monotonic() + 30
        while not self.nav_goals and time.monotonic() < deadline:
            time.sleep(0.02)
        if not self.nav_goals:
            raise TimeoutError("the pick sent no Nav2 goal in 30 s")
        transitioned = self.lifecycle(transition, timeout=timeout)
        result = wait_future(handle.get_result_async(), timeout, "the pick's result")
        deadline = time.monotonic() + 15  # the Nav2 goal's cancel travels on its own connection
        while not self.nav_cancelled and time.monotonic() < deadline:
            time.sleep(0.02)
        return {"accepted": True, "transitioned": transitioned,
                "status": {GoalStatus.STATUS_SUCCEEDED: "succeeded", GoalStatus.STATUS_ABORTED: "aborted",
                           GoalStatus.STATUS_CANCELED: "canceled"}.get(result.status, str(result.status)),
                "success": result.result.success, "failure_reason": result.result.failure_reason,
                "nav_goals": len(self.nav_goals), "nav_cancelled": self.nav_cancelled}

    def pick_accepted(self):
        """Whether the node accepts a pick goal now (the goal is cancelled again if it does)."""
        goal = PickObject.Goal(object=self.point("map"), width=float(self.size[0]), height=float(self.size[1]))
        if not self.pick_client.wait_for_server(timeout_sec=30):
            raise TimeoutError("the node's pick_object action did not appear")
        handle = wait_future(self.pick_client.send_goal_async(goal), 30, "the pick goal")
        if handle.accepted:
            wait_future(handle.cancel_goal_async(), 30, "the pick's cancel")
        return handle.accepted

    def wait_gone(self, timeout=30.0):
        """Wait until the node's plan_stand_points service has left the graph (after cleanup)."""
        deadline = time.monotonic() + timeout
        while self.plan_client.service_is_ready():
            if time.monotonic() > deadline:
                raise TimeoutError(f"plan_stand_points was still there {timeout:g} s after cleanup")
            time.sleep(0.05)
        return True

    def specks_until_arrival(self, n=5000, seed=0):
        """Depth specks of a far look around the object (just above its support, below the line
        of sight from 1 m away) in the streamed cloud until the next goal reached."""
        rng = np.random.default_rng(seed)
        a, r = rng.uniform(0, 2 * np.pi, n), rng.uniform(0.06, 0.3, n)
        x, y, z = self.object
        bottom = z - self.size[1] / 2
        specks = np.column_stack([x + r * np.cos(a), y + r * np.sin(a),
                                  bottom + 0.03 + rng.uniform(0, 1, n) * (0.04 + 0.15 * r)])
        self.stream_cloud(extra=specks)
        self.clean_on_arrival = True
        return True

    def late_frame_cloud(self, extra, delay: float):
        """From now on stream the cloud with the ``extra`` points (map frame) in a frame tf learns
        of (``map -> late_camera``, the camera's pose) only ``delay`` s later."""
        self.stream_cloud("late_camera", extra=np.asarray(extra, dtype=float))
        threading.Timer(delay, self.set_static, ["map", "late_camera", self.T_map_camera]).start()
        return True

    def stale_cloud(self):
        T = self.f.new("geometry_msgs/TransformStamped", header=self.f.header("map", self.now() - 30 * 10**9),
                       child_frame_id="drifting_camera",
                       transform=matrix_to_transform(self.T_map_camera, self.f))
        self.tf_pub.publish(TFMessage(transforms=[T]))  # one old sample: the cloud's stamp is far after it
        time.sleep(0.1)
        self.stream_cloud("drifting_camera", count=100)
        return True


def main() -> int:
    export, namespace = Path(sys.argv[1]), sys.argv[2]
    rclpy.init()
    world = World(export, namespace)
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(world.node)
    threading.Thread(target=executor.spin, daemon=True).start()
    commands = {
        "wait_ready": world.wait_ready, "plan": world.plan, "markers": world.latest_markers,
        "pick": world.pick, "set_parameter": world.set_parameter, "get_parameter": world.get_parameter,
        "stale_cloud": world.stale_cloud, "late_frame_cloud": world.late_frame_cloud, "cloud_subscriptions": world.cloud_subscriptions, "stream_camera_cloud": lambda: world.stream_cloud() or True,
        "specks_until_arrival": world.specks_until_arrival,
        "set_base": lambda x, y, yaw: world.set_base(x, y, yaw) or True,
        "configure_nav": world.configure_nav, "set_object": world.set_object,
        "lifecycle": world.lifecycle, "lifecycle_state": world.lifecycle_state, "plan_with": world.plan_with,
        "pick_then": world.pick_then, "pick_accepted": world.pick_accepted,
        "wait_gone": world.wait_gone, "late_markers": world.late_markers,
    }
    print(json.dumps({"ok": "started"}), flush=True)
    for line in sys.stdin:
        cmd = json.loads(line)
        try:
            reply = {"ok": commands[cmd["cmd"]](**cmd.get("args", {}))}
        except Exception as exc:  # reported to the test, which fails with it
            reply = {"error": f"{type(exc).__name__}: {exc}", "trace": traceback.format_exc()}
        print(json.dumps(reply), flush=True)
    executor.shutdown(timeout_sec=1)
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The ROS 1 node against a real rosmaster (Debian's, on loopback, on a free non-default port).

The test process is a ROS node itself: it publishes the map (from the `sim export` map_server
YAML, latched), the cloud (the exported cloud in the head camera's optical frame) and tf, runs a
stand-in move_base that fails the first goal it gets and a stand-in pickup server, and calls the
planner node, which runs as `base-placement ros1 node` in a subprocess.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from tests.ros import requires

requires("rospy", "rosgraph", "actionlib", "tf2_ros", "move_base_msgs.msg", "visualization_msgs.msg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from base_placement.core.params import PlannerParams  # noqa: E402
from base_placement.core.planner import plan_placements  # noqa: E402
from base_placement.core.pose import Pose2D  # noqa: E402
from base_placement.core.ranking import candidate_costs  # noqa: E402
from base_placement.ros.ros2.processes import stop  # noqa: E402
from base_placement.ros.convert import (  # noqa: E402
    cloud_to_msg,
    grid_to_msg,
    matrix_to_pose2d,
    matrix_to_transform,
    pose2d_to_matrix,
    pose_to_matrix,
)

# rospy and actionlib (Debian's) still call threading's notifyAll()
pytestmark = pytest.mark.filterwarnings("ignore:notifyAll:DeprecationWarning")

SRC = Path(__file__).resolve().parents[2] / "src"
CAMERA = "head_rgbd_sensor_rgb_frame"
NODE_ARGS = ["_distance_step:=0.11", "_k_obs:=10", "_tf_timeout:=0.3", "_server_timeout:=5.0"]
PARAMS = PlannerParams(distance_step=0.11, k_obs=10)
START = Pose2D(1.6, -1.9, 2.0)
STUCK = Pose2D(-1.5, -1.6, 0.0)  # where the stand-in move_base leaves the robot after the failure


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


class World:
    """The test's side of the ROS graph: map, cloud, tf, stand-in move_base and pickup."""

    def __init__(self, exported, msg):
        import actionlib
        import rospy
        import tf2_ros
        from move_base_msgs.msg import MoveBaseAction
        from nav_msgs.msg import OccupancyGrid
        from sensor_msgs.msg import PointCloud2

        from base_placement.ros.ros1.node import RospyFactory

        self.rospy, self.msg, self.exported = rospy, msg, exported
        self.f = RospyFactory()
        self.static = tf2_ros.StaticTransformBroadcaster()
        self.dynamic = tf2_ros.TransformBroadcaster()
        self._static: dict[str, object] = {}
        self.set_static("map", CAMERA, exported.T_map_camera)
        self.set_static("map", "base_link", pose2d_to_matrix(START))
        self.map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        self.map_pub.publish(grid_to_msg(exported.grid, self.f, frame="map",
                                         stamp_ns=rospy.Time.now().to_nsec()))
        self.cloud_pub = rospy.Publisher("/points", PointCloud2, queue_size=1, latch=True)
        self.publish_camera_cloud()
        self.nav_goals: list[Pose2D] = []
        self.fail_next_goal = True
        self.nav_delay = 0.0
        self.stuck_at: Pose2D | None = None
        self.pickups: list[np.ndarray] = []
        self.move_base = actionlib.SimpleActionServer("move_base", MoveBaseAction, self._navigate, False)
        self.move_base.start()
        self.pickup = actionlib.SimpleActionServer("pickup", msg.PickupAction, self._pickup, False)
        self.pickup.start()

    def set_static(self, parent, child, T):
        now = self.rospy.Time.now().to_nsec()
        self._static[child] = self.f.new("geometry_msgs/TransformStamped", header=self.f.header(parent, now),
                                         child_frame_id=child, transform=matrix_to_transform(T, self.f))
        self.static.sendTransform(list(self._static.values()))  # latched: always the full set

    def publish_camera_cloud(self):
        T_cam_map = np.linalg.inv(self.exported.T_map_camera)
        local = self.exported.cloud @ T_cam_map[:3, :3].T + T_cam_map[:3, 3]
        self.cloud_pub.publish(cloud_to_msg(local, self.f, frame=CAMERA,
                                            stamp_ns=self.rospy.Time.now().to_nsec(), float64=True))

    def _navigate(self, goal):
        pose = matrix_to_pose2d(pose_to_matrix(goal.target_pose.pose))
        self.nav_goals.append(pose)
        deadline = time.monotonic() + self.nav_delay
        while time.monotonic() < deadline:
            if self.move_base.is_preempt_requested():
                self.move_base.set_preempted()
                return
            time.sleep(0.02)
        if self.fail_next_goal:
            self.fail_next_goal = False
            if self.stuck_at is not None:  # the robot gave up somewhere else
                self.set_static("map", "base_link", pose2d_to_matrix(self.stuck_at))
                time.sleep(0.3)  # let the node's tf listener see it before the result
            self.move_base.set_aborted(text="stand-in: first goal fails")
            return
        self.set_static("map", "base_link", pose2d_to_matrix(pose))  # the robot is there now
        self.move_base.set_succeeded()

    def _pickup(self, goal):
        p = goal.object.point
        self.pickups.append(np.array([p.x, p.y, p.z]))
        self.pickup.set_succeeded(self.msg.PickupResult(success=True, reason=""))


@pytest.fixture(scope="module")
def ros(exported, tmp_path_factory):
    """A rosmaster, the test's ROS node with its World, and the planner node as a subprocess."""
    import rosgraph

    tmp = tmp_path_factory.mktemp("ros")
    port = free_port()
    env = {**os.environ, "ROS_MASTER_URI": f"http://localhost:{port}", "ROS_HOSTNAME": "localhost",
           "ROS_HOME": str(tmp), "ROS_LOG_DIR": str(tmp / "log"),
           "BASE_PLACEMENT_ROS_MSGS": str(tmp / "msgs"),
           "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])}
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    master = subprocess.Popen(["rosmaster", "--core", "-p", str(port)], env=env, start_new_session=True,
                              stdout=subprocess.DEVNULL, stderr=(tmp / "rosmaster.err").open("w"))
    node = None
    try:
        wait_until(lambda: rosgraph.is_master_online(), 15, "rosmaster")
        from base_placement.ros.ros1.msgs import load_messages

        msg, srv = load_messages()  # generated once here; the node imports the same cache
        import rospy

        rospy.init_node("base_placement_test", anonymous=True, disable_signals=True)
        world = World(exported, msg)
        log = (tmp / "node.log").open("w")
        node = subprocess.Popen([sys.executable, "-m", "base_placement.cli.main", "ros1", "node", *NODE_ARGS,
                                 f"_record:={tmp / 'recordings'}"],
                                env=env, start_new_session=True, stdout=log, stderr=subprocess.STDOUT)
        try:
            rospy.wait_for_service("/base_placement/plan_stand_points", timeout=60)
        except rospy.ROSException:
            raise AssertionError(f"node did not start: {(tmp / 'node.log').read_text()[-2000:]}") from None
        yield world, msg, srv
    finally:
        if node is not None:
            stop(node, 5.0)
        try:
            import rospy

            rospy.signal_shutdown("tests done")
        except ImportError:
            pass
        stop(master, 5.0)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def request(ros, frame="map", width=None, height=None):
    import rospy

    world, msg, srv = ros
    e = world.exported
    x, y, z = e.object_position
    if frame != "map":  # the same point, expressed in the camera frame
        x, y, z = (np.linalg.inv(e.T_map_camera) @ np.array([x, y, z, 1.0]))[:3]
    obj = world.f.new("geometry_msgs/PointStamped", header=world.f.header(frame, 0),
                      point=world.f.new("geometry_msgs/Point", x=float(x), y=float(y), z=float(z)))
    call = rospy.ServiceProxy("/base_placement/plan_stand_points", srv.PlanStandPoints)
    return call(object=obj, width=e.object_size[0] if width is None else width,
                height=e.object_size[1] if height is None else height)


def library_plan(exported):
    plan = plan_placements(object_position=np.array(exported.object_position),
                           object_size=exported.object_size, cloud=exported.cloud,
                           grid=exported.grid, params=PARAMS)
    costs = candidate_costs(plan.candidates, np.array(plan.object_position), START)
    order = np.argsort(costs, kind="stable")
    return plan, [plan.candidates[i] for i in order], [costs[i] for i in order]


@pytest.mark.parametrize("frame", ["map", CAMERA])
def test_service_candidates_equal_the_library(ros, frame):
    resp = request(ros, frame)
    assert resp.success, resp.message
    plan, ranked, costs = library_plan(ros[0].exported)
    assert len(ranked) >= 2 and resp.candidates.header.frame_id == "map"
    got = [matrix_to_pose2d(pose_to_matrix(p)) for p in resp.candidates.poses]
    assert np.allclose([(p.x, p.y) for p in got], [(c.x, c.y) for c in ranked], atol=1e-6)
    yaw_error = np.angle(np.exp(1j * (np.array([p.yaw for p in got]) - [c.yaw for c in ranked])))
    assert np.abs(yaw_error).max() < 1e-6
    assert list(resp.costs) == pytest.approx(costs, abs=1e-6)
    rejected = [t for d in plan.directions for t in d.tries if not t.accepted]
    assert [(tuple(r.reasons), r.body_points, r.arm_points) for r in resp.rejected] == [
        (t.reasons, t.body_points, t.arm_points) for t in rejected]
    assert np.allclose([(r.position.x, r.position.y) for r in resp.rejected],
                       [(t.x, t.y) for t in rejected], atol=1e-6)


def test_markers_show_accepted_and_rejected(ros):
    import rospy
    from visualization_msgs.msg import MarkerArray

    resp = request(ros)
    arrays = []
    sub = rospy.Subscriber("/base_placement/markers", MarkerArray, arrays.append)
    try:
        wait_until(lambda: arrays, 10, "markers")
    finally:
        sub.unregister()
    by_ns: dict[str, int] = {}
    for m in arrays[-1].markers[1:]:
        by_ns[m.ns] = by_ns.get(m.ns, 0) + 1
    n = len(resp.candidates.poses)
    assert by_ns == {"object": 1, "stand_points": n, "body": n, "arm": n, "rejected": len(resp.rejected)}
    assert arrays[-1].markers[0].action == 3  # DELETEALL first


def test_every_plan_is_recorded_for_foxglove(ros):
    """The ``record`` parameter: each request leaves one MCAP file with the map, the tries, the
    ranking and the robot's pose, on ROS time (issue 18)."""
    pytest.importorskip("mcap_protobuf")
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    folder = Path(os.environ["ROS_HOME"]) / "recordings"
    before = set(folder.glob("plan_*.mcap")) if folder.is_dir() else set()
    resp = request(ros)
    assert resp.success, resp.message
    (path,) = set(folder.glob("plan_*.mcap")) - before
    topics = {}
    with open(path, "rb") as f:
        for schema, channel, message, decoded in make_reader(
                f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            topics.setdefault(channel.topic, []).append((schema.name, decoded))
    assert {"/map", "/tf", "/plan/tries", "/plan/regions", "/plan/ranking", "/log"} <= set(topics)
    tries = {e.id: e for e in topics["/plan/tries"][0][1].entities}
    assert len(tries["accepted"].cubes) == len(resp.candidates.poses)
    assert len(tries["rejected"].cubes) == len(resp.rejected)
    ranked = [(a.pose.position.x, a.pose.position.y) for a in topics["/plan/ranking"][0][1].entities[0].arrows]
    assert np.allclose(ranked, [(p.position.x, p.position.y) for p in resp.candidates.poses], atol=1e-6)


def test_bad_request_fails_cleanly(ros):
    resp = request(ros, width=-0.1)
    assert not resp.success and "object_size" in resp.message
    resp = request(ros, frame="nowhere")
    assert not resp.success and "no transform nowhere -> map" in resp.message


def test_action_falls_back_after_a_navigation_failure_and_picks(ros):
    import actionlib
    from actionlib_msgs.msg import GoalStatus

    world, msg, _ = ros
    world.fail_next_goal, world.nav_goals[:], world.pickups[:] = True, [], []
    world.stuck_at = STUCK
    world.set_static("map", "base_link", pose2d_to_matrix(START))
    client = actionlib.SimpleActionClient("/base_placement/pick_object", msg.PickObjectAction)
    assert client.wait_for_server(world.rospy.Duration(10))
    feedback = []
    x, y, z = world.exported.object_position
    goal = msg.PickObjectGoal(object=world.f.new("geometry_msgs/PointStamped", header=world.f.header("map", 0),
                                                 point=world.f.new("geometry_msgs/Point", x=x, y=y, z=z)),
                              width=world.exported.object_size[0], height=world.exported.object_size[1])
    client.send_goal(goal, feedback_cb=feedback.append)
    assert client.wait_for_result(world.rospy.Duration(60))
    result = client.get_result()
    assert client.get_state() == GoalStatus.SUCCEEDED and result.success, result.failure_reason
    assert result.attempts == 2 and len(world.nav_goals) == 2 and len(world.pickups) == 1
    assert (result.second_look, result.viewpoints_driven) == ("", 0)  # stand points at once: none needed
    world.stuck_at = None
    plan, ranked, _ = library_plan(world.exported)
    first, second = world.nav_goals
    assert (first.x, first.y) == pytest.approx((ranked[0].x, ranked[0].y), abs=1e-6)  # cheapest from START
    # the rest are re-ranked from where the robot got stuck (tf map -> base_link), not from START
    rest = ranked[1:]
    from_stuck = rest[int(np.argmin(candidate_costs(rest, np.array(plan.object_position), STUCK)))]
    assert (from_stuck.x, from_stuck.y) != pytest.approx((ranked[1].x, ranked[1].y))  # premise
    assert (second.x, second.y) == pytest.approx((from_stuck.x, from_stuck.y), abs=1e-6)
    assert np.allclose(world.pickups[0], world.exported.object_position)
    assert (result.stand_point.pose.position.x, result.stand_point.pose.position.y) == pytest.approx(
        (second.x, second.y), abs=1e-6)
    states = [(fb.attempt, fb.state) for fb in feedback]
    assert states == [(1, "navigating"), (1, "navigation_failed"), (2, "navigating"), (2, "picking")]


def test_action_preemption_cancels_navigation(ros):
    import actionlib
    from actionlib_msgs.msg import GoalStatus

    world, msg, _ = ros
    world.fail_next_goal, world.nav_delay, world.nav_goals[:] = False, 10.0, []
    try:
        client = actionlib.SimpleActionClient("/base_placement/pick_object", msg.PickObjectAction)
        assert client.wait_for_server(world.rospy.Duration(10))
        x, y, z = world.exported.object_position
        obj = world.f.new("geometry_msgs/PointStamped", header=world.f.header("map", 0),
                          point=world.f.new("geometry_msgs/Point", x=x, y=y, z=z))
        client.send_goal(msg.PickObjectGoal(object=obj, width=0.05, height=0.1))
        wait_until(lambda: world.nav_goals, 20, "the first navigation goal")
        client.cancel_goal()
        assert client.wait_for_result(world.rospy.Duration(10))
        assert client.get_state() == GoalStatus.PREEMPTED
        assert client.get_result().failure_reason == "preempted"
        wait_until(lambda: not world.move_base.is_active(), 5, "move_base goal cancelled")
    finally:
        world.nav_delay = 0.0


def test_stale_cloud_transform_is_a_failed_request_not_a_crash(ros):
    world = ros[0]
    T = world.f.new("geometry_msgs/TransformStamped",
                    header=world.f.header("map", world.rospy.Time.now().to_nsec() - 30 * 10**9),
                    child_frame_id="drifting_camera",
                    transform=matrix_to_transform(world.exported.T_map_camera, world.f))
    world.dynamic.sendTransform(T)  # one old sample: the cloud's stamp is far after it
    world.cloud_pub.publish(cloud_to_msg(world.exported.cloud[:100], world.f, frame="drifting_camera",
                                         stamp_ns=world.rospy.Time.now().to_nsec()))
    resp = wait_until(lambda: (r := request(ros)) and not r.success and r, 10, "the stale cloud")
    assert "no transform drifting_camera -> map" in resp.message
    world.publish_camera_cloud()
    assert wait_until(lambda: request(ros).success, 10, "the good cloud again")


def test_invalid_private_parameter_exits_2_with_one_line(ros):
    proc = subprocess.run([sys.executable, "-m", "base_placement.cli.main", "ros1", "node",
                           "__name:=bad_params", "_d_min:=0.9", "_d_max:=0.8"],
                          env=os.environ, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and "d_min (0.9) must be smaller than d_max (0.8)" in lines[0]


def test_a_bad_robot_profile_exits_2_with_one_line(ros, tmp_path):
    profile = tmp_path / "robot.yaml"
    profile.write_text("name: x\n")
    proc = subprocess.run([sys.executable, "-m", "base_placement.cli.main", "ros1", "node",
                           "__name:=bad_robot", f"_robot:={profile}"],
                          env=os.environ, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and "missing field" in lines[0] and str(profile) in lines[0]


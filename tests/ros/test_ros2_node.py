"""The ROS 2 node against a real DDS graph (Fast DDS on loopback, a domain id of its own per run).

The planner node runs as `base-placement ros2 node` in a subprocess (it restarts itself in the
ROS 2 overlay), started with a --params-file, a -p and a namespace remapping. The test's side of
the graph is `ros2_world.py`, a process with its own rclpy node (see there for why it is a
process): it publishes the map, the cloud in the head camera's optical frame and tf, runs a
stand-in Nav2 navigate_to_pose server that aborts the first goal and leaves the robot elsewhere,
and a stand-in pickup server. The checks are those of the ROS 1 node's tests.
"""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from base_placement.core.params import PlannerParams
from base_placement.core.planner import plan_placements
from base_placement.core.pose import Pose2D
from base_placement.core.ranking import candidate_costs
from base_placement.ros.ros2.processes import own_domain, stop
from base_placement.ros.ros2.overlay import Ros2Unavailable, check_installed, ros2_environment

try:
    OVERLAY = check_installed()
except Ros2Unavailable as exc:
    if os.environ.get("CI"):
        pytest.fail(str(exc), pytrace=False)
    pytest.skip(str(exc), allow_module_level=True)

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "src"
WORLD = Path(__file__).with_name("ros2_world.py")
CAMERA = "head_rgbd_sensor_rgb_frame"
NAMESPACE = "/robot"
PARAMS = PlannerParams(distance_step=0.11, k_obs=10)
START = Pose2D(1.6, -1.9, 2.0)
STUCK = Pose2D(-1.5, -1.6, 0.0)  # where the stand-in Nav2 leaves the robot after the failure


def dds_env(tmp: Path, domain: int) -> dict[str, str]:
    """The environment without the overlay: loopback discovery in our own domain, our sources."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "AMENT_PREFIX_PATH", "LD_LIBRARY_PATH")}
    env.update({"ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
                "ROS_LOG_DIR": str(tmp / "log"), "ROS_HOME": str(tmp),
                "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])})
    return env


class WorldProcess:
    """The ros2_world.py process: one JSON command a line, one JSON reply a line."""

    def __init__(self, args: list[str], env: dict[str, str], log: Path) -> None:
        self.log = log
        self.proc = subprocess.Popen([sys.executable, str(WORLD), *args], env=env, text=True,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=log.open("w"), start_new_session=True)
        self.lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        self._reply(60)

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.put(line)
        self.lines.put("")

    def _reply(self, timeout: float):
        try:
            line = self.lines.get(timeout=timeout)
        except queue.Empty:
            raise AssertionError(f"the test world did not answer in {timeout} s") from None
        if not line:
            raise AssertionError(f"the test world exited: {self.log.read_text()[-2000:]}")
        reply = json.loads(line)
        if "error" in reply:
            raise AssertionError(f"test world: {reply['error']}\n{reply.get('trace', '')}")
        return reply["ok"]

    def __call__(self, cmd: str, timeout: float = 240, **args):  # an upper bound: the world's own waits end first
        self.proc.stdin.write(json.dumps({"cmd": cmd, "args": args}) + "\n")
        self.proc.stdin.flush()
        return self._reply(timeout)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                stop(self.proc, 5.0)


@pytest.fixture(scope="module")
def ros2(exported, tmp_path_factory):
    """The planner node (subprocess) and the test world (subprocess) in a DDS domain of their own."""
    tmp = tmp_path_factory.mktemp("ros2")
    with own_domain() as domain:
        yield from _graph(exported, tmp, dds_env(tmp, domain))


def _graph(exported, tmp: Path, env: dict[str, str]):
    """Start the node and the world with ``env``, yield ``(world, exported)``, stop both."""
    params = tmp / "params.yaml"
    params.write_text("/**:\n  ros__parameters:\n    distance_step: 0.11\n    k_obs: 10\n")
    node_log = tmp / "node.log"
    node = subprocess.Popen(
        [sys.executable, "-m", "base_placement.cli.main", "ros2", "node", "--ros-args",
         "--params-file", str(params), "-p", "tf_timeout:=0.3", "-p", f"record:={tmp / 'recordings'}",
         "-r", f"__ns:={NAMESPACE}"],
        env=env, start_new_session=True, stdout=node_log.open("w"), stderr=subprocess.STDOUT)
    world = None
    try:
        world = WorldProcess([str(exported.path), NAMESPACE], ros2_environment(OVERLAY, env), tmp / "world.log")
        world("set_object", position=list(exported.object_position), size=list(exported.object_size))
        world("set_base", x=START.x, y=START.y, yaw=START.yaw)
        try:
            world("wait_ready", timeout=90)
        except AssertionError as exc:
            raise AssertionError(f"{exc}; node log: {node_log.read_text()[-2000:]}") from None
        # the first plan waits for the map, the cloud and tf to have come (on a loaded machine
        # discovery and a 3 MB cloud take seconds); every test after it starts from a working graph
        first = plan_until(world, lambda r: r["success"], timeout=60)
        assert first["success"], f"{first['message']}; node log: {node_log.read_text()[-2000:]}"
        yield world, exported
    finally:
        if world is not None:
            world.close()
        stop(node, 5.0)


def library_plan(exported, start: Pose2D = START):
    plan = plan_placements(object_position=np.array(exported.object_position),
                           object_size=exported.object_size, cloud=exported.cloud,
                           grid=exported.grid, params=PARAMS)
    costs = candidate_costs(plan.candidates, np.array(plan.object_position), start)
    order = np.argsort(costs, kind="stable")
    return plan, [plan.candidates[i] for i in order], [costs[i] for i in order]


def plan_until(world, predicate, timeout: float = 30.0, **args):
    """Plan until ``predicate(reply)`` holds (tf and clouds take a moment to arrive)."""
    deadline = time.monotonic() + timeout
    while True:
        reply = world("plan", **args)
        if predicate(reply) or time.monotonic() > deadline:
            return reply
        time.sleep(0.1)


@pytest.mark.parametrize("frame", ["map", CAMERA])
def test_service_candidates_equal_the_library(ros2, frame):
    world, exported = ros2
    resp = plan_until(world, lambda r: r["success"] and r["costs"], frame=frame)
    assert resp["success"], resp["message"]
    plan, ranked, costs = library_plan(exported)
    assert len(ranked) >= 2 and resp["frame"] == "map"
    got = np.array(resp["poses"])
    assert np.allclose(got[:, :2], [(c.x, c.y) for c in ranked], atol=1e-6)
    yaw_error = np.angle(np.exp(1j * (got[:, 2] - [c.yaw for c in ranked])))
    assert np.abs(yaw_error).max() < 1e-6
    assert resp["costs"] == pytest.approx(costs, abs=1e-6)
    rejected = [t for d in plan.directions for t in d.tries if not t.accepted]
    assert [(tuple(r[0]), r[1], r[2]) for r in resp["rejected"]] == [
        (t.reasons, t.body_points, t.arm_points) for t in rejected]
    assert np.allclose([r[3:5] for r in resp["rejected"]], [(t.x, t.y) for t in rejected], atol=1e-6)


def test_markers_show_accepted_and_rejected(ros2):
    world, _ = ros2
    resp = world("plan")
    markers = world("markers")
    n = len(resp["poses"])
    assert markers["by_ns"] == {"object": 1, "stand_points": n, "body": n, "arm": n,
                                "rejected": len(resp["rejected"])}
    assert markers["first_action"] == 3 and markers["frame"] == "map"  # DELETEALL first


def test_a_late_subscriber_gets_the_newest_plans_markers(ros2):
    """The markers are drawn after the reply, only while someone subscribes; one who comes later
    gets the newest plan's (drawn when it matched, or latched)."""
    world, exported = ros2
    late = world("late_markers", width=0.07)
    assert late["object_width"] == pytest.approx(0.07)
    n = late["poses"]
    assert late["by_ns"] == {"object": 1, "stand_points": n, "body": n, "arm": n, "rejected": late["rejected"]}
    assert world("plan")["success"] and world("markers")["by_ns"]["object"] == 1  # drawn again


def test_every_plan_is_recorded_for_foxglove(ros2):
    """The ``record`` parameter (issue 18): one MCAP file per request, the tries and ranking in it."""
    pytest.importorskip("mcap_protobuf")
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    world, _ = ros2
    folder = world.log.parent / "recordings"
    before = set(folder.glob("plan_*.mcap")) if folder.is_dir() else set()
    resp = world("plan")
    assert resp["success"], resp["message"]
    (path,) = set(folder.glob("plan_*.mcap")) - before
    with open(path, "rb") as f:
        topics = {ch.topic: d for _, ch, _, d in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()}
    assert {"/map", "/plan/tries", "/plan/ranking"} <= set(topics)
    tries = {e.id: e for e in topics["/plan/tries"].entities}
    assert len(tries["accepted"].cubes) == len(resp["poses"])
    assert len(tries["rejected"].cubes) == len(resp["rejected"])


def test_bad_request_fails_cleanly(ros2):
    world, _ = ros2
    resp = world("plan", width=-0.1)
    assert not resp["success"] and "object_size" in resp["message"]
    resp = world("plan", frame="nowhere")
    assert not resp["success"] and "no transform nowhere -> map" in resp["message"]
    assert world("plan")["success"]  # the node goes on


def test_action_falls_back_after_a_navigation_failure_and_picks(ros2):
    world, exported = ros2
    world("set_base", x=START.x, y=START.y, yaw=START.yaw)
    plan_until(world, lambda r: r["costs"] and r["costs"][0] == pytest.approx(library_plan(exported)[2][0]))
    world("configure_nav", fail_next_goal=True, stuck_at=[STUCK.x, STUCK.y, STUCK.yaw])
    result = world("pick")
    assert result["accepted"] and result["status"] == "succeeded" and result["success"], result
    assert result["attempts"] == 2 and len(result["nav_goals"]) == 2 and len(result["pickups"]) == 1
    assert (result["second_look"], result["viewpoints_driven"]) == ("", 0)  # stand points at once: none needed
    plan, ranked, _ = library_plan(exported)
    first, second = result["nav_goals"]
    assert first[:2] == pytest.approx((ranked[0].x, ranked[0].y), abs=1e-6)  # cheapest from START
    # the rest are re-ranked from where the robot got stuck (tf map -> base_link), not from START
    rest = ranked[1:]
    from_stuck = rest[int(np.argmin(candidate_costs(rest, np.array(plan.object_position), STUCK)))]
    assert (from_stuck.x, from_stuck.y) != pytest.approx((ranked[1].x, ranked[1].y))  # premise
    assert second[:2] == pytest.approx((from_stuck.x, from_stuck.y), abs=1e-6)
    # the node looked again from the stand point (the world keeps publishing its cloud): the
    # object found there (the top face of a cloud seen from afar: about 1 cm off)
    assert np.linalg.norm(np.subtract(result["pickups"][0], exported.object_position)) < 0.02
    assert result["stand_point"] == pytest.approx(second[:2], abs=1e-6)
    assert [tuple(f) for f in result["feedback"]] == [
        (1, "navigating"), (1, "navigation_failed"), (2, "navigating"), (2, "picking")]


def test_cancel_cancels_the_running_nav2_goal_and_a_second_pick_is_refused(ros2):
    world, _ = ros2
    world("set_base", x=START.x, y=START.y, yaw=START.yaw)
    world("configure_nav", nav_delay=60.0)  # the cancel ends it
    try:
        result = world("pick", cancel_after_first_goal=True)
    finally:
        world("configure_nav")
    assert result["status"] == "canceled" and result["failure_reason"] == "preempted", result
    assert len(result["nav_goals"]) == 1 and result["nav_cancelled"] == 1
    assert result["second_accepted"] is False  # one pick at a time


def test_no_stand_point_seen_from_afar_is_looked_at_again_from_a_viewpoint_and_picked(ros2):
    """Specks in the far look leave no stand point; the node drives to a viewpoint (feedback
    searching), the camera's cloud there is clean, and the node plans again and picks."""
    world, exported = ros2
    world("set_base", x=START.x, y=START.y, yaw=START.yaw)
    world("configure_nav")
    assert world("set_parameter", name="second_look_closer_than", value=1.0)["successful"]  # seen from 1.17 m
    try:
        world("specks_until_arrival")
        assert plan_until(world, lambda r: r["success"] and not r["poses"])["poses"] == []  # the premise
        result = world("pick", feedback_count=3)  # searching, navigating, picking
    finally:
        world("stream_camera_cloud")
        world("set_parameter", name="second_look_closer_than", value=1.3)
    assert result["status"] == "succeeded" and result["second_look"] == "new_look", result
    assert result["viewpoints_driven"] == 1 and len(result["nav_goals"]) == 2 and len(result["pickups"]) == 1
    viewpoint = result["nav_goals"][0]
    assert np.hypot(*np.subtract(viewpoint[:2], exported.object_position[:2])) == pytest.approx(0.9, abs=0.21)
    assert [tuple(f) for f in result["feedback"]] == [(1, "searching"), (1, "navigating"), (1, "picking")]


def test_stale_cloud_transform_is_a_failed_request_not_a_crash(ros2):
    world, _ = ros2
    world("stale_cloud")
    # until the old tf sample has come too (on a loaded machine the cloud may come first)
    resp = plan_until(world, lambda r: not r["success"] and "away from the requested" in r["message"])
    assert not resp["success"] and "no transform drifting_camera -> map" in resp["message"], resp["message"]
    assert "away from the requested" in resp["message"]  # the tf buffer's tolerance, as for bags
    world("stream_camera_cloud")
    assert plan_until(world, lambda r: r["success"])["success"]


def test_a_streamed_cloud_in_a_frame_tf_learns_later_is_planned_on_at_its_transform(ros2):
    world, exported = ros2
    _, ranked, _ = library_plan(exported)
    rng = np.random.default_rng(0)  # a chair-sized block of points where the best stand point was
    block = np.column_stack([ranked[0].x + rng.uniform(-0.2, 0.2, 400), ranked[0].y + rng.uniform(-0.2, 0.2, 400),
                             rng.uniform(0.3, 0.6, 400)])
    cloud = np.vstack([exported.cloud, block])
    plan = plan_placements(object_position=np.array(exported.object_position), object_size=exported.object_size,
                           cloud=cloud, grid=exported.grid, params=PARAMS)
    costs = candidate_costs(plan.candidates, np.array(plan.object_position), START)
    expected = [(plan.candidates[i].x, plan.candidates[i].y) for i in np.argsort(costs, kind="stable")]
    assert expected and (ranked[0].x, ranked[0].y) not in expected
    # the clouds come before tf can give their transform (longer than the node's tf_timeout):
    # requests fail until it can, then plan on the streamed cloud at its stamp's transform
    world("late_frame_cloud", extra=block.tolist(), delay=1.0)

    def on_new_cloud(r):
        return r["success"] and len(r["poses"]) == len(expected) and np.allclose(
            np.array(r["poses"])[:, :2], expected, atol=1e-6)

    try:
        resp = plan_until(world, on_new_cloud, timeout=60)
        assert on_new_cloud(resp), resp["message"]
        assert on_new_cloud(world("plan"))  # and the next frames, converted on arrival, alike
    finally:
        world("stream_camera_cloud")
        assert plan_until(world, lambda r: r["success"] and len(r["poses"]) == len(ranked))["success"]


def test_parameter_set_is_checked_and_a_bad_one_refused(ros2):
    world, _ = ros2
    refused = world("set_parameter", name="d_min", value=0.9)  # d_max is 0.75
    assert not refused["successful"] and "d_min (0.9) must be smaller than d_max (0.75)" in refused["reason"]
    assert world("get_parameter", name="d_min") == 0.5
    refused = world("set_parameter", name="robot_radius", value=-1.0)  # outside the descriptor's range
    assert not refused["successful"] and world("get_parameter", name="robot_radius") == pytest.approx(0.22)
    assert not world("set_parameter", name="map_topic", value="/other")["successful"]  # read-only
    assert world("get_parameter", name="distance_step") == pytest.approx(0.11)  # from --params-file
    assert world("set_parameter", name="k_obs", value=12)["successful"]
    assert world("get_parameter", name="k_obs") == 12
    assert world("set_parameter", name="k_obs", value=10)["successful"]
    assert not world("set_parameter", name="cloud_reliability", value="reliable")["successful"]  # read-only
    resp = plan_until(world, lambda r: r["success"])
    assert resp["success"], resp["message"]


def test_the_cloud_is_subscribed_with_the_reliability_its_publisher_offers(ros2):
    """``cloud_reliability`` auto: the world's camera publishes reliable, so the node subscribes
    reliable (a best-effort subscriber would lose most 3 MB clouds: ros2/qos.py)."""
    world, _ = ros2
    assert world("cloud_subscriptions") == ["reliable"]


def test_invalid_parameter_exits_2_with_one_line(tmp_path):
    with own_domain() as domain:  # started in the overlay already (the fixture's node restarts itself)
        _invalid_parameters(ros2_environment(OVERLAY, dds_env(tmp_path, domain)))


#: Bad start-up arguments and what the one error line names.
BAD_ARGUMENTS = [
    (["--ros-args", "-p", "d_min:=0.9", "-p", "d_max:=0.8"], "d_min (0.9) must be smaller than d_max (0.8)"),
    (["--ros-args", "-p", "k_obs:=-3"], "parameter k_obs: "),  # outside the descriptor's range
    (["--ros-args", "-p", "cloud_reliability:=fast"],
     "cloud_reliability must be one of auto, best_effort, reliable, got 'fast'"),
    (["extra"], "unexpected argument(s) extra: ROS arguments go after --ros-args"),
    (["--ros-args", "-p", "robot:=r2d2"], "unknown robot 'r2d2'"),
    (["--ros-args", "-p", "robot:=stretch3", "-p", 'footprint:="[[0.1, 0.2], [0.3, 0.4]]"'],
     "at least three points"),  # Nav2's string form, quoted as in a params file
]


def _invalid_parameters(env: dict[str, str]) -> None:
    procs = [(subprocess.Popen([sys.executable, "-m", "base_placement.cli.main", "ros2", "node", *args],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True), needle)
             for args, needle in BAD_ARGUMENTS]  # at once: each start-up takes seconds
    for proc, needle in procs:
        _, err = proc.communicate(timeout=60)
        lines = [line for line in err.splitlines() if line.startswith("error:")]
        assert proc.returncode == 2 and len(lines) == 1 and needle in lines[0], (proc.args, err)

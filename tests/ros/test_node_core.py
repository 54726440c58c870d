"""The node logic both ROS nodes share, without any ROS: parameters, planning replies, Algorithm 2
over fake action clients (the nodes themselves are tested against real ROS graphs)."""

from __future__ import annotations

import ast
import math
import threading
import time
from dataclasses import dataclass, fields
from pathlib import Path
from types import SimpleNamespace as NS

import numpy as np
import pytest

from base_placement.core.errors import BasePlacementError
from base_placement.core.params import PlannerParams
from base_placement.core.planner import plan_placements
from base_placement.core.pose import Pose2D
from base_placement.core.ranking import candidate_costs
from base_placement.ros.convert import pose2d_to_matrix
from base_placement.ros.node_core import parameters
from base_placement.ros.node_core.parameters import NodeSettings, configure, setting
from base_placement.ros.node_core.pick import ActionRobot, PickFeedback, pick_object
from base_placement.ros.node_core.planning import Planner, RequestFailed, plan_reply
from base_placement.synthetic import dining_scene, scene_cloud, scene_grid

NODE_CORE = Path(__file__).resolve().parents[2] / "src" / "base_placement" / "ros" / "node_core"
ROS_MODULES = ("rospy", "rclpy", "actionlib", "tf2_ros", "rosgraph", "genpy")


def test_node_core_imports_no_ros_client_library():
    offenders = []
    for path in sorted(NODE_CORE.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            offenders += [f"{path.name}: {n}" for n in names if n.split(".")[0] in ROS_MODULES
                          or n.startswith(("base_placement.ros.ros1", "base_placement.ros.ros2"))]
    assert offenders == []


# -- parameters -------------------------------------------------------------------------------
def test_the_table_covers_every_planner_field_and_setting_with_a_description():
    specs = {s.name: s for s in parameters.all_specs()}
    planner = {f.name for f in fields(PlannerParams)} - set(parameters.PROFILE_PLANNER_PARAMS)
    assert planner | {f.name for f in fields(NodeSettings)} == set(specs)
    for spec in specs.values():
        assert spec.description, spec.name
        if spec.kind in (int, float):
            assert spec.minimum is not None and spec.maximum is not None, spec.name
            if spec.default is not None:
                assert spec.minimum <= spec.default <= spec.maximum, spec.name
    assert specs["strategy"].choices == ("paper", "reach")
    assert specs["angle_step"].optional and "derived" in specs["angle_step"].constraints


def test_defaults_are_the_planner_defaults_and_zero_means_derived():
    params, settings = configure({})
    assert params == PlannerParams() and settings == NodeSettings()
    params, _ = configure({"angle_step": 0.0, "distance_step": 0.0, "d_min": 0.55})
    assert params == PlannerParams(d_min=0.55)  # both derived from the new d_min / r_r
    params, _ = configure({"distance_step": 0.11, "k_obs": 3, "strategy": "reach"})
    assert (params.distance_step, params.k_obs, params.strategy) == (0.11, 3, "reach")


@pytest.mark.parametrize("values, needle", [
    ({"d_min": 0.9, "d_max": 0.8}, "d_min (0.9) must be smaller than d_max (0.8)"),
    ({"k_obs": -1}, "k_obs"),
    ({"strategy": "fastest"}, "strategy must be one of paper, reach"),
    ({"unknown_is_free": 2}, "unknown_is_free must be true or false"),
    ({"tf_timeout": -1.0}, "tf_timeout must be a number from 0 to 86400 (s)"),
    ({"navigation_timeout": math.inf}, "navigation_timeout"),
    ({"retry_pickup_reasons": "unreachable"}, "retry_pickup_reasons must be a list of strings"),
    ({"dmax": 0.8}, "unknown parameter(s) dmax"),
])
def test_bad_values_name_the_parameter(values, needle):
    with pytest.raises(BasePlacementError) as info:
        configure(values)
    assert needle in str(info.value)


def test_a_new_setting_is_one_field():
    @dataclass(frozen=True)
    class WithOpenLoop(NodeSettings):
        open_loop: bool = setting("re-observe the object from the stand point before the pickup", False)

    spec = {s.name: s for s in parameters.all_specs(WithOpenLoop)}["open_loop"]
    assert spec.kind is bool and spec.default is False and "re-observe" in spec.description
    _, settings = configure({"open_loop": True}, WithOpenLoop)
    assert settings.open_loop is True
    with pytest.raises(BasePlacementError, match="open_loop"):
        configure({"open_loop": "maybe"}, WithOpenLoop)


# -- planning -----------------------------------------------------------------------------------
class Factory:
    """Plain objects with the fields convert.py reads and writes (ROS 2 layout)."""

    def new(self, msgtype, **values):
        return NS(**values)

    def time(self, stamp_ns):
        return NS(sec=int(stamp_ns) // 10**9, nanosec=int(stamp_ns) % 10**9)

    def duration(self, seconds):
        return self.time(int(seconds * 1e9))

    def header(self, frame_id, stamp_ns):
        return NS(frame_id=frame_id, stamp=self.time(stamp_ns))

    def uint8s(self, data):
        return np.ascontiguousarray(data, dtype=np.uint8).tobytes()

    def int8s(self, data):
        return np.asarray(data, dtype=np.int8)


@pytest.fixture(scope="module")
def scene():
    from base_placement.ros.convert import cloud_to_msg, grid_to_msg

    s = dining_scene(seed=3, width=160, height=120)
    f = Factory()
    grid, cloud = scene_grid(s), scene_cloud(s)
    return NS(scene=s, grid=grid, cloud=cloud, grid_msg=grid_to_msg(grid, f), cloud_msg=cloud_to_msg(cloud, f),
              obj=NS(header=f.header("map", 0), point=NS(**dict(zip("xyz", s.object_position)))), f=f)


class TfStub:
    """``lookup`` over fixed map -> frame transforms; ``base`` is the robot's pose (or None)."""

    def __init__(self, base: Pose2D | None):
        self.base = base

    def __call__(self, target, source, stamp_ns):
        if source == "base_link" and self.base is not None:
            return pose2d_to_matrix(self.base)
        if source == target or source == "map":
            return np.eye(4)
        raise RequestFailed(f"no transform {source} -> {target}")


def make_planner(scene, base=Pose2D(1.6, -1.9, 2.0), on_plan=None):
    planner = Planner(PlannerParams(strategy="paper"), TfStub(base), on_plan=on_plan)
    planner.set_map(scene.grid_msg)
    planner.set_cloud(scene.cloud_msg)
    return planner


def test_a_request_equals_the_library_ranked_from_the_robot(scene):
    seen = []
    planner = make_planner(scene, on_plan=lambda plan, frame: seen.append(frame))
    reply = planner.request(scene.obj, *scene.scene.object_size)
    plan = plan_placements(object_position=np.array(scene.scene.object_position),
                           object_size=scene.scene.object_size, cloud=scene.cloud, grid=scene.grid,
                           params=PlannerParams(strategy="paper"))
    costs = candidate_costs(plan.candidates, np.array(plan.object_position), Pose2D(1.6, -1.9, 2.0))
    assert reply.success and seen == ["map"] and len(reply.candidates) == len(plan.candidates) >= 2
    assert list(reply.costs) == pytest.approx(sorted(costs))
    assert len(reply.rejected) == sum(not t.accepted for d in plan.directions for t in d.tries)
    unranked = plan_reply(plan, "map", None)
    assert unranked.costs == () and "not ranked" in unranked.message


def test_requests_fail_with_the_reason(scene):
    planner = Planner(PlannerParams(), TfStub(None))
    assert "no map received on /map" in planner.request(scene.obj, 0.05, 0.1).message
    planner.set_map(scene.grid_msg)
    assert "no point cloud received on /points" in planner.request(scene.obj, 0.05, 0.1).message
    planner.set_cloud(scene.cloud_msg)
    assert "object_size" in planner.request(scene.obj, -0.05, 0.1).message
    elsewhere = NS(header=scene.f.header("nowhere", 0), point=scene.obj.point)
    assert planner.request(elsewhere, 0.05, 0.1).message == "no transform nowhere -> map"
    assert planner.robot_pose() is None


def test_a_request_right_after_start_up_waits_for_the_first_cloud(scene):
    planner = Planner(PlannerParams(), TfStub(None), input_timeout=10.0)
    planner.set_map(scene.grid_msg)
    threading.Timer(0.2, planner.set_cloud, [scene.cloud_msg]).start()
    start = time.monotonic()
    assert planner.request(scene.obj, *scene.scene.object_size).success
    assert time.monotonic() - start < 5.0  # woken by the cloud, not by the timeout


# -- Algorithm 2 over action clients --------------------------------------------------------------
class Goal:
    """A finished (or never-finishing) goal."""

    def __init__(self, ok: bool | None, result=None):
        self.ok, self._result, self.cancelled = ok, result, False

    def wait(self, timeout):
        return self.ok is not None

    def succeeded(self):
        return bool(self.ok)

    def result(self):
        return self._result

    def cancel(self):
        self.cancelled = True


class Clients:
    """Navigation fails for the goals in ``fail`` (moving the robot to ``stuck``), succeeds otherwise."""

    def __init__(self, tf: TfStub, fail=0, stuck=None, hang=False, missing=None, pickup=(True, "")):
        self.tf, self.fail, self.stuck, self.hang, self.missing = tf, fail, stuck, hang, missing
        self.pickup_result = NS(success=pickup[0], reason=pickup[1])
        self.goals, self.pickups, self.feedbacks, self.handles = [], [], [], []
        self.cancel = False

    def wait_for_servers(self, timeout):
        return self.missing

    def navigate(self, goal, frame):
        self.goals.append(goal)
        if self.hang:
            self.cancel = True  # the user cancels while the goal runs
            handle = Goal(None)
        elif len(self.goals) <= self.fail:
            if self.stuck is not None:
                self.tf.base = self.stuck
            handle = Goal(False)
        else:
            self.tf.base = goal
            handle = Goal(True)
        self.handles.append(handle)
        return handle

    def pickup(self, position, frame, width, height):
        self.pickups.append(np.asarray(position))
        return Goal(True, self.pickup_result)

    def feedback(self, fb: PickFeedback):
        self.feedbacks.append((fb.attempt, fb.state))

    def cancel_requested(self):
        return self.cancel


def test_pick_falls_back_and_re_ranks_from_where_the_robot_stopped(scene):
    stuck = Pose2D(-1.5, -1.6, 0.0)
    planner = make_planner(scene)
    clients = Clients(planner.lookup, fail=1, stuck=stuck)
    reply = pick_object(planner, clients, NodeSettings(), scene.obj, *scene.scene.object_size)
    assert (reply.status, reply.success, reply.attempts) == ("succeeded", True, 2)
    ranked = make_planner(scene).request(scene.obj, *scene.scene.object_size).candidates  # from the start
    first, second = clients.goals
    obj = np.array(scene.scene.object_position)
    rest = ranked[1:]
    from_stuck = rest[int(np.argmin(candidate_costs(rest, obj, stuck)))]
    assert first == ranked[0] and from_stuck != ranked[1]  # the premise: stuck elsewhere changes the order
    assert second == from_stuck and reply.stand_point == second
    assert clients.feedbacks == [(1, "navigating"), (1, "navigation_failed"), (2, "navigating"), (2, "picking")]
    assert np.allclose(clients.pickups[0], obj)


@pytest.mark.parametrize("make, status, reason", [
    (lambda tf: Clients(tf, hang=True), "preempted", "preempted"),
    (lambda tf: Clients(tf, missing="navigate_to_pose"), "aborted", "server_unavailable"),
    (lambda tf: Clients(tf, pickup=(False, "grasp_failed")), "aborted", "grasp_failed"),
    (lambda tf: Clients(tf, fail=100), "aborted", "navigation_failed"),
])
def test_pick_outcomes(scene, make, status, reason):
    planner = make_planner(scene)
    clients = make(planner.lookup)
    reply = pick_object(planner, clients, NodeSettings(), scene.obj, *scene.scene.object_size)
    assert (reply.status, reply.failure_reason) == (status, reason)
    if status == "preempted":
        assert clients.handles[-1].cancelled  # the running navigation goal was cancelled


def test_pick_without_a_robot_pose_or_a_plan(scene):
    planner = make_planner(scene, base=None)
    reply = pick_object(planner, Clients(planner.lookup), NodeSettings(), scene.obj, *scene.scene.object_size)
    assert (reply.status, reply.failure_reason) == ("aborted", "no_robot_pose")
    reply = pick_object(planner, Clients(planner.lookup), NodeSettings(), scene.obj, -1.0, 0.1)
    assert (reply.status, reply.failure_reason) == ("aborted", "planning_failed")


def test_a_pickup_that_times_out_is_cancelled_and_named(scene):
    planner = make_planner(scene)

    class SlowPickup(Clients):
        def pickup(self, position, frame, width, height):
            self.handles.append(Goal(None))
            return self.handles[-1]

    clients = SlowPickup(planner.lookup)
    robot = ActionRobot(planner, clients, NodeSettings(pickup_timeout=0.0), "map",
                        np.array(scene.scene.object_position), 0.05, 0.1, 1)
    outcome = robot.pickup(np.array(scene.scene.object_position))
    assert not outcome and outcome.reason == "pickup_timeout" and clients.handles[-1].cancelled


# -- the look from the stand point ------------------------------------------------------------------
class LookingClients(Clients):
    """Shortly after every arrival the camera publishes ``cloud`` (a PointCloud2) to the planner,
    from its own thread as a driver does."""

    def __init__(self, tf, planner, cloud):
        super().__init__(tf)
        self.planner, self.cloud = planner, cloud

    def navigate(self, goal, frame):
        import threading

        handle = super().navigate(goal, frame)
        if handle.ok and self.cloud is not None:
            threading.Timer(0.05, self.planner.set_cloud, [self.cloud]).start()
        return handle


def _moved_cloud(scene, shift):
    """The scene's cloud with the object's points moved by ``shift`` (m, map frame) or removed."""
    from base_placement.ros.convert import cloud_to_msg

    cloud = scene.cloud.copy()
    obj = np.array(scene.scene.object_position)
    mine = (np.hypot(*(cloud[:, :2] - obj[:2]).T) < 0.06) & (cloud[:, 2] > obj[2] - scene.scene.object_size[1] / 2 + 0.01)
    assert mine.sum() > 20  # the premise: the object is in the cloud
    cloud = cloud[~mine] if shift is None else np.vstack([cloud[~mine], cloud[mine] + shift])
    return cloud_to_msg(cloud, scene.f)


def test_the_pickup_gets_the_position_looked_at_from_the_stand_point(scene):
    planner = make_planner(scene)
    shift = np.array([0.03, -0.02, 0.0])
    clients = LookingClients(planner.lookup, planner, _moved_cloud(scene, shift))
    reply = pick_object(planner, clients, NodeSettings(), scene.obj, *scene.scene.object_size)
    obj = np.array(scene.scene.object_position)
    assert reply.success and np.linalg.norm(clients.pickups[0][:2] - (obj + shift)[:2]) < 0.01
    # the paper's open loop: the requested position, whatever the camera sees
    planner = make_planner(scene)
    clients = LookingClients(planner.lookup, planner, _moved_cloud(scene, shift))
    reply = pick_object(planner, clients, NodeSettings(open_loop=True), scene.obj, *scene.scene.object_size)
    assert reply.success and np.allclose(clients.pickups[0], obj)


def test_an_object_gone_from_the_stand_points_view_is_lost_and_the_next_is_tried(scene):
    planner = make_planner(scene)
    clients = LookingClients(planner.lookup, planner, _moved_cloud(scene, None))
    reply = pick_object(planner, clients, NodeSettings(), scene.obj, *scene.scene.object_size)
    assert (reply.status, reply.failure_reason) == ("aborted", "object_lost")
    assert clients.pickups == [] and reply.attempts == len(clients.goals) >= 2


def test_without_a_new_cloud_the_pickup_gets_the_requested_position(scene):
    planner = make_planner(scene)
    clients = LookingClients(planner.lookup, planner, None)
    reply = pick_object(planner, clients, NodeSettings(look_timeout=0.05), scene.obj, *scene.scene.object_size)
    assert reply.success and np.allclose(clients.pickups[0], np.array(scene.scene.object_position))


def test_the_robot_parameter_sets_the_planner_defaults_and_the_reach_model():
    import math

    from base_placement.robots import load_robot
    from base_placement.ros.node_core.parameters import all_specs, configure, reach_model

    params, settings = configure({"robot": "stretch3"})
    assert params.arm_direction == -math.pi / 2 and len(params.footprint) == 4
    assert reach_model(settings, params).robot == "stretch3"
    specs = {s.name: s for s in all_specs(profile=load_robot("stretch3"))}
    assert specs["footprint"].kind is str and specs["footprint"].default.startswith("[[0.07, 0.171]")
    assert specs["robot_height"].default == 1.41
    # the declared defaults, read back as a node would, give the same parameters
    again, _ = configure({"robot": "stretch3", **{n: s.default for n, s in specs.items()
                                                  if s.planner and not s.optional}})
    assert again == params
    circle, _ = configure({"robot": "stretch3", "footprint": "[]", "robot_radius": 0.3})
    assert circle.footprint is None and circle.robot_radius == 0.3
    with pytest.raises(BasePlacementError, match="robot"):
        configure({"robot": "no_such_robot"})

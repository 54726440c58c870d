"""The ROS 2 node as a managed (lifecycle) node, against a real DDS graph (Fast DDS on loopback,
a domain id of its own per run).

Two planner nodes run in the namespace ``/robot``: ``base_placement``, started as a Nav2 bringup
starts it (``autostart: false`` and ``nav2_params_file`` in one parameters file that also holds
the global costmap's polygon footprint), and ``base_placement_footprint``, started as before
(autostart) with the same polygon and padding as its ``footprint`` and ``footprint_padding``
parameters. The test world (``ros2_world.py``) drives the first one's lifecycle with
``lifecycle_msgs`` ChangeState/GetState calls, as ``nav2_lifecycle_manager`` does, and serves the
stand-in Nav2 and pickup actions. Each test first brings the node to the state it starts from
(:func:`bring_to`), so any of them runs alone; the shutdown test is last (finalized is final).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.ros.test_ros2_node import (
    NAMESPACE,
    OVERLAY,
    START,
    WorldProcess,
    dds_env,
    library_plan,
    own_domain,
    plan_until,
    stop,
)
from base_placement.ros.ros2.overlay import ros2_environment

FOOTPRINT = "[[0.25, 0.2], [0.25, -0.2], [-0.25, -0.2], [-0.25, 0.2]]"
PADDING = 0.02
OTHER = "base_placement_footprint"  # the node given the footprint as parameters
INACTIVE = "node is inactive (lifecycle state: inactive)"
#: The transition that leads from each primary state towards each other one.
TOWARDS = {("unconfigured", "inactive"): "configure", ("unconfigured", "active"): "configure",
           ("inactive", "active"): "activate", ("inactive", "unconfigured"): "cleanup",
           ("active", "inactive"): "deactivate", ("active", "unconfigured"): "deactivate"}


def start_node(args: list[str], env: dict[str, str], log: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "base_placement.cli.main", "ros2", "node", "--ros-args", *args],
                            env=env, start_new_session=True, stdout=log.open("w"), stderr=subprocess.STDOUT)


@pytest.fixture(scope="module")
def graph(exported, tmp_path_factory):
    """``(world, exported, node_log)``: both planner nodes and the test world in a domain of their own."""
    tmp = tmp_path_factory.mktemp("ros2_lifecycle")
    with own_domain() as domain:
        env = dds_env(tmp, domain)
        bringup = tmp / "nav2_params.yaml"  # a Nav2 bringup's parameters file, this node's part in it
        bringup.write_text(
            "/**:\n  ros__parameters:\n    distance_step: 0.11\n    k_obs: 10\n"
            f"{NAMESPACE}/base_placement:\n  ros__parameters:\n    autostart: false\n"
            f"    nav2_params_file: {bringup}\n    tf_timeout: 0.3\n"
            "global_costmap:\n  global_costmap:\n    ros__parameters:\n"
            f"      footprint: \"{FOOTPRINT}\"\n      footprint_padding: {PADDING}\n")
        plain = tmp / "footprint_params.yaml"
        plain.write_text("/**:\n  ros__parameters:\n    distance_step: 0.11\n    k_obs: 10\n    tf_timeout: 0.3\n"
                         f"    footprint: \"{FOOTPRINT}\"\n    footprint_padding: {PADDING}\n")
        node_log, other_log = tmp / "node.log", tmp / "other.log"
        nodes = [start_node(["--params-file", str(bringup), "-r", f"__ns:={NAMESPACE}"], env, node_log),
                 start_node(["--params-file", str(plain), "-r", f"__ns:={NAMESPACE}", "-r", f"__node:={OTHER}"],
                            env, other_log)]
        world = None
        try:
            world = WorldProcess([str(exported.path), NAMESPACE], ros2_environment(OVERLAY, env), tmp / "world.log")
            world("set_object", position=list(exported.object_position), size=list(exported.object_size))
            world("set_base", x=START.x, y=START.y, yaw=START.yaw)
            try:
                assert world("lifecycle_state", timeout=90) == "unconfigured"  # waits for the node to come up
                first = plan_with_until(world, OTHER, lambda r: r["success"] and r["costs"], timeout=90)
            except AssertionError as exc:
                raise AssertionError(f"{exc}; node log: {node_log.read_text()[-2000:]}; "
                                     f"other node's log: {other_log.read_text()[-2000:]}") from None
            assert first["success"], f"{first['message']}; other node's log: {other_log.read_text()[-2000:]}"
            yield world, exported, node_log
        finally:
            if world is not None:
                world.close()
            for node in nodes:
                stop(node, 5.0)


def plan_with_until(world, node: str, predicate, timeout: float = 30.0, **args):
    """Plan through ``node`` until ``predicate(reply)`` holds (inputs take a moment to arrive)."""
    deadline = time.monotonic() + timeout
    while True:
        reply = world("plan_with", node=node, **args)
        if predicate(reply) or time.monotonic() > deadline:
            return reply
        time.sleep(0.1)


def bring_to(world, target: str) -> None:
    """Drive the lifecycle node to ``target`` (unconfigured, inactive or active), as a lifecycle
    manager does; with inputs and services ready when it ends active."""
    for _ in range(4):
        state = world("lifecycle_state")
        if state == target:
            break
        assert state != "finalized", "the node was shut down by an earlier test"
        transition = TOWARDS[(state, target)]
        assert world("lifecycle", transition=transition), f"{transition} from {state} failed"
        if transition == "cleanup":
            world("wait_gone")  # its service left the graph: the next configure opens a new one
    assert world("lifecycle_state") == target
    if target == "active":
        world("wait_ready")
        assert plan_until(world, lambda r: r["success"], timeout=60)["success"]


def wait_for_log(log: Path, needle: str, timeout: float = 10.0) -> str:
    """The node log's line holding ``needle`` (the log is written as the node runs)."""
    deadline = time.monotonic() + timeout
    while True:
        lines = [line for line in log.read_text().splitlines() if needle in line]
        if lines or time.monotonic() > deadline:
            assert lines, f"no {needle!r} in the node log: {log.read_text()[-2000:]}"
            return lines[-1]
        time.sleep(0.1)


def test_a_bad_value_fails_configure_and_the_node_stays_unconfigured(graph):
    world, _, log = graph
    bring_to(world, "unconfigured")
    try:
        # unconfigured, a set is taken as it is (descriptor ranges aside): configure checks the whole set
        assert world("set_parameter", name="d_min", value=0.9)["successful"]  # d_max is 0.75
        assert world("lifecycle", transition="configure") is False
        assert world("lifecycle_state") == "unconfigured"
        line = wait_for_log(log, "configure failed")
        assert "d_min (0.9) must be smaller than d_max (0.75)" in line
    finally:
        assert world("set_parameter", name="d_min", value=0.5)["successful"]
    assert world("lifecycle", transition="configure") and world("lifecycle_state") == "inactive"


def test_inactive_refuses_and_active_answers(graph):
    world, _, log = graph
    bring_to(world, "inactive")
    world("wait_ready")  # configure opened the service and the action
    resp = world("plan")
    assert not resp["success"] and resp["message"] == INACTIVE, resp
    assert world("pick_accepted") is False
    assert world("lifecycle", transition="activate") and world("lifecycle_state") == "active"
    resp = plan_until(world, lambda r: r["success"], timeout=60)
    assert resp["success"], resp["message"]
    # configure logged where the footprint came from
    line = wait_for_log(log, "footprint from ")
    assert "nav2_params.yaml: polygon [[0.25, 0.2], [0.25, -0.2], [-0.25, -0.2], [-0.25, 0.2]]" in line
    assert f"footprint_padding {PADDING:g} m" in line


def test_nav2_params_file_footprint_plans_as_the_footprint_parameter(graph):
    world, exported, _ = graph
    bring_to(world, "active")
    world("set_base", x=START.x, y=START.y, yaw=START.yaw)
    from_file = plan_until(world, lambda r: r["success"] and r["costs"], timeout=60)
    from_parameter = plan_with_until(world, OTHER, lambda r: r["success"] and r["costs"], timeout=60)
    assert from_file["success"] and from_parameter["success"], (from_file["message"], from_parameter["message"])
    assert len(from_file["poses"]) >= 1
    assert np.allclose(from_file["poses"], from_parameter["poses"], atol=1e-9)
    assert from_file["costs"] == pytest.approx(from_parameter["costs"], abs=1e-9)
    assert from_file["rejected"] == from_parameter["rejected"]
    _, disc, _ = library_plan(exported)  # premise: the robot profile's disc plans otherwise
    assert len(disc) != len(from_file["poses"]) or not np.allclose(
        [(c.x, c.y) for c in disc], np.array(from_file["poses"])[:, :2], atol=1e-6)


def test_deactivate_cancels_a_running_pick_and_its_nav2_goal(graph):
    world, _, log = graph
    bring_to(world, "active")
    world("set_base", x=START.x, y=START.y, yaw=START.yaw)
    world("configure_nav", nav_delay=60.0)  # the navigation goal runs until the deactivate cancels it
    try:
        result = world("pick_then", transition="deactivate")
    finally:
        world("configure_nav")
    assert result["accepted"] and result["transitioned"], result
    # ended by the node, not by its client: aborted (as Nav2's own servers end goals on deactivate)
    assert result["status"] == "aborted" and result["failure_reason"] == "preempted", result
    assert not result["success"] and result["nav_goals"] == 1 and result["nav_cancelled"] == 1, result
    assert world("lifecycle_state") == "inactive"
    resp = world("plan")
    assert not resp["success"] and resp["message"] == INACTIVE, resp
    assert world("pick_accepted") is False
    wait_for_log(log, "pick_object refused: " + INACTIVE)


def test_cleanup_releases_and_configure_starts_over_then_shutdown(graph):
    world, _, _ = graph
    bring_to(world, "active")
    assert world("lifecycle", transition="deactivate") and world("lifecycle", transition="cleanup")
    assert world("lifecycle_state") == "unconfigured"
    world("wait_gone")  # cleanup closed the service (and the action, subscriptions, timers)
    assert not world("lifecycle", transition="activate")  # not from unconfigured
    bring_to(world, "active")  # subscribed again: the latched map and tf_static come again
    assert world("lifecycle", transition="shutdown")  # from active: active_shutdown
    assert world("lifecycle_state") == "finalized"
    world("wait_gone")
    assert not world("lifecycle", transition="configure")


def test_bad_nav2_params_file_at_autostart_exits_2_with_one_line(tmp_path):
    no_costmap = tmp_path / "nav2_params.yaml"
    no_costmap.write_text("bt_navigator:\n  ros__parameters:\n    use_sim_time: false\n")
    cases = [(str(no_costmap), "no global_costmap.global_costmap.ros__parameters"),
             (str(tmp_path / "missing.yaml"), "missing.yaml")]
    with own_domain() as domain:
        env = ros2_environment(OVERLAY, dds_env(tmp_path, domain))
        procs = [(subprocess.Popen([sys.executable, "-m", "base_placement.cli.main", "ros2", "node", "--ros-args",
                                    "-p", f"nav2_params_file:={path}"], env=env, stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, text=True), needle) for path, needle in cases]
        for proc, needle in procs:
            _, err = proc.communicate(timeout=60)
            lines = [line for line in err.splitlines() if line.startswith("error:")]
            assert proc.returncode == 2 and len(lines) == 1 and needle in lines[0], (proc.args, err)

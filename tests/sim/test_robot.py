"""SimRobot: the executor's protocol (current_pose / navigate / pickup / capture) on the MuJoCo
world, its trace, the seeded localisation model, and reproducibility."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.core.pose import Pose2D
from base_placement.sim.mapping import occupancy_grid
from base_placement.sim.robot import SimRobot
from base_placement.sim.scene import BASELINE_GOAL, Chair, default_scene
from base_placement.sim.world import build_world


def test_navigate_reports_success_and_failures_with_reasons() -> None:
    world = build_world(default_scene(), seed=0)
    robot = SimRobot(world)
    assert robot.current_pose() == world.base_pose()
    assert robot.navigate(BASELINE_GOAL)
    assert robot.last_nav.success and robot.current_pose().distance_to(BASELINE_GOAL) <= 0.03
    assert not robot.navigate(Pose2D(0.325, -0.825, 0.0))  # a table leg
    assert robot.last_nav.reason == "goal_not_free"
    assert not robot.navigate(Pose2D(0.0, 0.0, 0.0))  # under the table top (torso would hit it)
    assert robot.last_nav.reason == "goal_not_free"
    assert [e.kind for e in robot.trace] == ["navigate"] * 3
    assert robot.trace[0].request["goal"] == BASELINE_GOAL.as_dict()


def test_chair_missing_from_the_map_blocks_navigation() -> None:
    scene = default_scene()
    world = build_world(default_scene(chairs=(Chair((0.0, -1.9), 0.0),)), robot_start=Pose2D(-1.5, -1.9, 0.0))
    robot = SimRobot(world, grid=occupancy_grid(scene), overhead=False)
    assert not robot.navigate(Pose2D(1.5, -1.9, 0.0))
    assert robot.last_nav.reason == "blocked"


def test_pickup_from_the_baseline_goal_lifts_the_object() -> None:
    world = build_world(default_scene(cell=(1, 0)), seed=0)
    robot = SimRobot(world, seed=0)
    assert robot.navigate(BASELINE_GOAL)
    rest = world.object_position()
    result = robot.pickup(rest)
    assert result and result is robot.last_pickup
    assert world.object_position()[2] > rest[2] + 0.05
    assert robot.trace[-1].kind == "pickup"
    with pytest.raises(InvalidParameterError, match="object_position"):
        robot.pickup(np.array([0.0, 1.0]))


def test_localisation_error_is_seeded_and_hidden_from_the_robot() -> None:
    finals = []
    for seed in (3, 3, 4):
        world = build_world(default_scene(), seed=0)
        robot = SimRobot(world, seed=seed, localization_noise=(0.03, 0.03))
        assert robot.navigate(BASELINE_GOAL)
        believed, true = robot.current_pose(), world.base_pose()
        assert believed.distance_to(BASELINE_GOAL) <= 0.03  # it believes it arrived
        finals.append(true)
    assert finals[0] == finals[1] and finals[0] != finals[2]
    err = finals[0].distance_to(BASELINE_GOAL)
    assert 0.0 < err < 0.15


def test_capture_and_look_at_in_the_believed_frame() -> None:
    world = build_world(default_scene(), seed=0)
    exact = SimRobot(world)
    frame = exact.capture()
    assert frame.rgb.shape == (480, 640, 3)
    world_noisy = build_world(default_scene(), seed=0)
    noisy = SimRobot(world_noisy, seed=5, localization_noise=(0.05, 0.05))
    assert noisy.navigate(BASELINE_GOAL)
    noisy.look_at(np.array([0.0, -0.4, 0.74]))
    cap = noisy.capture()
    B = noisy.believed_to_true()
    assert not np.allclose(B, np.eye(4))
    # The believed camera pose is the true one moved by the inverse localisation error.
    assert np.allclose(B @ cap.T_map_camera, world_noisy_camera(world_noisy), atol=1e-9)
    with pytest.raises(InvalidParameterError, match="localization_noise"):
        SimRobot(world, localization_noise=(-1.0, 0.0))


def world_noisy_camera(world) -> np.ndarray:
    from base_placement.sim.camera import _sync, camera_pose

    _sync(world)
    return camera_pose(world)


def test_whole_episode_is_reproducible() -> None:
    def episode() -> tuple:
        world = build_world(default_scene(cell=(1, 0), clutter=2, seed=9), seed=9)
        robot = SimRobot(world, seed=9, localization_noise=(0.01, 0.01))
        ok = robot.navigate(BASELINE_GOAL)
        res = robot.pickup(world.object_position())
        return ok, bool(res), world.data.qpos.copy(), robot.current_pose()

    a, b = episode(), episode()
    assert a[0] == b[0] and a[1] == b[1] and a[3] == b[3]
    assert np.array_equal(a[2], b[2])
    assert math.isfinite(a[3].yaw)


def test_the_navigation_refuses_exactly_the_goals_the_planners_map_check_refuses() -> None:
    """One disc for both: the robot's navigation radius is the planner's ``navigation_radius``
    (the base radius plus the footprint padding), so a stand point the planner's map check
    accepts is a goal the navigation accepts, and the other way round."""
    from base_placement.core.params import PlannerParams
    from base_placement.sim.navigation import goal_free

    params = PlannerParams()
    world = build_world(default_scene(chairs=4), seed=1)
    robot = SimRobot(world, overhead=False)
    assert world.spec.base_radius == pytest.approx(params.robot_radius)
    assert robot.robot_radius == pytest.approx(params.navigation_radius)
    xy = np.random.default_rng(0).uniform(-1.5, 1.5, size=(400, 2))
    planner_ok = robot.grid.discs_free(xy, params.navigation_radius, params.unknown_is_free)
    nav_ok = np.array([goal_free(robot.grid, Pose2D(x, y, 0.0), robot.robot_radius) for x, y in xy])
    assert planner_ok.any() and not planner_ok.all()
    assert np.array_equal(planner_ok, nav_ok)
    # the bare base disc accepts goals the navigation refuses: the mismatch this rules out
    assert (robot.grid.discs_free(xy, params.robot_radius) & ~nav_ok).any()

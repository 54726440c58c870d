"""Grid planning and driving the base through physics: success within tolerance, the failure
reasons (goal not free, no path, blocked by something the map does not show, timeout), speed
and determinism."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D
from base_placement.sim.mapping import occupancy_grid, overhead_grid
from base_placement.sim.navigation import (
    DriveLimits,
    Path,
    drive,
    goal_free,
    navigate,
    plan_path,
)
from base_placement.sim.scene import Chair, Scene, default_scene
from base_placement.sim.world import build_world

RADIUS = 0.25
START = Pose2D(0.6, -2.0, math.pi / 2)


@pytest.fixture(scope="module")
def scene() -> Scene:
    return default_scene()


@pytest.fixture(scope="module")
def grid(scene: Scene) -> OccupancyGrid:
    return occupancy_grid(scene)


@pytest.fixture(scope="module")
def overhead(scene: Scene) -> OccupancyGrid:
    return overhead_grid(scene)


def _path_clearance(grid: OccupancyGrid, path: Path) -> float:
    pts = np.concatenate([np.linspace(a, b, 50) for a, b in zip(path.waypoints[:-1], path.waypoints[1:])])
    return float(grid.clearance(pts).min())


def test_plan_goes_around_the_table_and_keeps_clear(grid: OccupancyGrid, overhead: OccupancyGrid) -> None:
    goal = Pose2D(0.0, 1.4, -math.pi / 2)  # the far short edge
    path = plan_path(grid, START, goal, RADIUS, overhead=overhead)
    assert path is not None
    assert np.allclose(path.waypoints[0], START.xy) and np.allclose(path.waypoints[-1], goal.xy)
    assert 2 <= len(path.waypoints) <= 8  # shortcut to a few waypoints
    assert _path_clearance(grid, path) > RADIUS
    # It does not drive under the table top on the way (overhead is a cost).
    pts = np.concatenate([np.linspace(a, b, 50) for a, b in zip(path.waypoints[:-1], path.waypoints[1:])])
    under = (np.abs(pts[:, 0]) < 0.4) & (np.abs(pts[:, 1]) < 0.9)
    assert not under.any()
    assert 3.4 < path.length_m < 5.0
    # Across the table: without the overhead layer the laser map lets it pass under the top.
    west, east = Pose2D(-1.0, 0.0, 0.0), Pose2D(1.0, 0.0, 0.0)
    direct = plan_path(grid, west, east, RADIUS)
    around = plan_path(grid, west, east, RADIUS, overhead=overhead)
    assert direct.length_m == pytest.approx(2.0, abs=0.01)
    assert around.length_m > 3.0


def test_drive_arrives_within_tolerance(scene: Scene, grid: OccupancyGrid, overhead: OccupancyGrid) -> None:
    world = build_world(scene, robot_start=START)
    goal = Pose2D(-1.2, -0.2, 0.0)
    result = navigate(world, grid, goal, RADIUS, overhead=overhead)
    assert result.success and result.reason is None, result.detail
    pose = world.base_pose()
    assert pose.distance_to(goal) <= 0.03
    assert abs(math.remainder(pose.yaw - goal.yaw, 2 * math.pi)) <= math.radians(3)
    assert result.final_pose == pose
    assert result.path_length_m > 2.0
    # Speed limit respected: at most 0.5 m/s on average, and the robot really drove.
    assert result.duration_s >= result.path_length_m / 0.5
    assert world.robot_contacts() == []


@pytest.mark.parametrize("goal", [Pose2D(0.325, -0.825, 0.0),   # on a table leg
                                  Pose2D(2.55, 0.0, 0.0),       # in a wall
                                  Pose2D(2.4, 1.0, 0.0),        # disc overlaps the wall
                                  Pose2D(9.0, 9.0, 0.0)])       # off the map
def test_goal_not_free(scene: Scene, grid: OccupancyGrid, goal: Pose2D) -> None:
    world = build_world(scene, robot_start=START, settle_s=0.0)
    assert not goal_free(grid, goal, RADIUS)
    assert plan_path(grid, START, goal, RADIUS) is None
    result = navigate(world, grid, goal, RADIUS)
    assert not result.success and result.reason == "goal_not_free"
    assert world.base_pose().distance_to(START) < 1e-6  # did not move


def test_goal_under_the_table_top_is_rejected_with_the_overhead_layer(grid, overhead) -> None:
    under = Pose2D(0.0, 0.0, 0.0)
    assert goal_free(grid, under, RADIUS)  # the laser map alone sees free floor between the legs
    torso = (-0.05, 0.0, 0.095)
    assert not goal_free(grid, under, RADIUS, overhead=overhead, overhead_footprint=torso)
    # Facing the table with only the low base under its edge is fine.
    edge = Pose2D(0.56, 0.0, math.pi)
    assert goal_free(grid, edge, RADIUS, overhead=overhead, overhead_footprint=torso)


def test_enclosed_goal_has_no_path(scene: Scene, grid: OccupancyGrid) -> None:
    data = grid.data.copy()
    r0, c0 = grid.world_to_cell(np.array([-2.2, 1.2]))
    r1, c1 = grid.world_to_cell(np.array([-1.0, 2.4]))
    data[r0:r1 + 1, [c0, c1]] = 100
    data[[r0, r1], c0:c1 + 1] = 100
    walled = OccupancyGrid(data, grid.resolution, grid.origin)
    goal = Pose2D(-1.6, 1.8, 0.0)
    assert goal_free(walled, goal, RADIUS)
    assert plan_path(walled, START, goal, RADIUS) is None
    world = build_world(scene, robot_start=START, settle_s=0.0)
    result = navigate(world, walled, goal, RADIUS)
    assert result.reason == "no_path" and not result.success
    assert world.base_pose().distance_to(START) < 1e-6


def test_obstacle_missing_from_the_map_blocks_the_base(scene: Scene, grid: OccupancyGrid) -> None:
    chair = Chair((0.0, -1.9), yaw=0.0)
    world = build_world(Scene(table=scene.table, target=scene.target, chairs=(chair,)),
                        robot_start=Pose2D(-1.5, -1.9, 0.0))
    goal = Pose2D(1.5, -1.9, 0.0)
    result = navigate(world, grid, goal, RADIUS)  # the map has no chair
    assert not result.success and result.reason == "blocked", result
    assert "chair_0" in result.detail
    assert world.base_pose().x < -0.3  # stopped in front of the chair
    assert result.duration_s < 10.0  # simulated seconds: it gave up instead of pushing on
    assert np.abs(world.base_velocity()).max() < 0.05  # commanded to stop


def test_timeout_when_the_budget_is_too_short(scene: Scene, grid: OccupancyGrid) -> None:
    world = build_world(scene, robot_start=START, settle_s=0.0)
    result = navigate(world, grid, Pose2D(-1.5, -2.0, 0.0), RADIUS, timeout_s=1.0)
    assert result.reason == "timeout" and not result.success
    assert result.duration_s == pytest.approx(1.0, abs=0.05)


def test_same_inputs_same_trajectory(scene: Scene, grid: OccupancyGrid) -> None:
    goal = Pose2D(1.3, 0.5, math.pi)
    runs = []
    for _ in range(2):
        world = build_world(scene, robot_start=START)
        result = navigate(world, grid, goal, RADIUS)
        runs.append((result, world.data.qpos.copy()))
    assert runs[0][0].success and runs[0][0].final_pose == runs[1][0].final_pose
    assert np.array_equal(runs[0][1], runs[1][1])
    assert runs[0][0].duration_s == runs[1][0].duration_s


def test_drive_validates_and_follows_a_given_path(scene: Scene) -> None:
    world = build_world(scene, robot_start=START, settle_s=0.0)
    goal = Pose2D(1.2, -1.2, math.pi / 2)
    path = Path.through(np.array([START.xy, [1.2, -2.0], goal.xy]), goal)
    result = drive(world, path, limits=DriveLimits(max_speed=0.4))
    assert result.success and world.base_pose().distance_to(goal) <= 0.03
    assert result.duration_s >= path.length_m / 0.4
    with pytest.raises(InvalidParameterError, match="max_speed"):
        DriveLimits(max_speed=0.0)
    with pytest.raises(InvalidParameterError, match="robot_radius"):
        plan_path(occupancy_grid(scene), START, goal, -1.0)

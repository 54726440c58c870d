"""The differential-drive navigation of a polygon base: the approach point on the goal's
heading line, and Stretch 3 driven through physics to a side-on stand point at the table."""

import math

import numpy as np
import pytest

from base_placement.core.footprint import Footprint, polygons_free
from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D
from base_placement.sim.diff_drive import approach_point

BOX = Footprint(polygon=((0.048, 0.171), (0.048, -0.170), (-0.276, -0.170), (-0.276, 0.171)), padding=0.02)


def corridor():
    """6 x 6 m at 0.05 m: a 2 m block (a table's footprint) with a free lane beside it."""
    data = np.zeros((120, 120), np.int8)
    data[50:70, 40:80] = 100  # x -1.0..1.0, y -0.5..0.5
    return OccupancyGrid(data, 0.05, (-3.0, -3.0))


def test_the_approach_point_lies_on_the_heading_line_where_the_base_may_turn():
    grid = corridor()
    goal = Pose2D(0.0, 0.8, 0.0)  # beside the block's long side, heading along it
    point, reverse = approach_point(grid, goal, BOX)
    assert point.yaw == goal.yaw and point.y == pytest.approx(goal.y)
    assert grid.discs_free(point.xy[None, :], BOX.circumscribed_radius())[0]
    assert not grid.discs_free(goal.xy[None, :], BOX.circumscribed_radius())[0]  # it cannot turn at the goal
    assert abs(point.x - goal.x) < 1.5 and not reverse  # behind the goal: it drives in forwards


def test_a_blocked_line_is_no_approach():
    data = np.zeros((60, 60), np.int8)
    data[:, 20] = data[:, 32] = 100  # a lane 0.55 m wide: the box drives along it, cannot turn ...
    data[0, :] = data[-1, :] = 100   # ... and it is closed at both ends
    grid = OccupancyGrid(data, 0.05, (0.0, 0.0))
    goal = Pose2D(1.325, 1.5, math.pi / 2)
    assert polygons_free(grid, goal.xy[None, :], np.array([goal.yaw]), BOX)[0]
    assert approach_point(grid, goal, BOX) is None


def test_stretch_drives_side_on_to_the_table_without_sliding():
    pytest.importorskip("stretch_urdf")
    from base_placement.robots import load_robot
    from base_placement.sim.robot import SimRobot
    from base_placement.sim.world import build_world

    params = load_robot("stretch3").planner_params()
    world = build_world(robot="stretch3", robot_start=Pose2D(0.3, -2.0, 1.8))
    robot = SimRobot(world, seed=0, robot_radius=params.navigation_radius, footprint=params.base_footprint)
    goal = Pose2D(0.66, 0.1, -math.pi / 2)  # right side (the arm's) to the table's long edge
    assert robot.navigate(goal), robot.last_nav.detail
    end = world.base_pose()
    assert np.linalg.norm(end.xy - goal.xy) < 0.06 and abs(math.remainder(end.yaw - goal.yaw, 2 * math.pi)) < 0.1
    track = robot.last_nav.track
    v = np.diff(track[:, 1:3], axis=0) / np.diff(track[:, 0])[:, None]
    lateral = -np.sin(track[:-1, 3]) * v[:, 0] + np.cos(track[:-1, 3]) * v[:, 1]
    assert np.abs(lateral).max() < 0.01  # a differential drive: no sideways motion
    assert not robot.navigate(Pose2D(0.3, 0.1, -math.pi / 2))  # the box would stand in the table
    assert robot.last_nav.reason == "goal_not_free"

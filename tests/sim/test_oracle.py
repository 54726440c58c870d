"""The stand-point oracle: a dense search of base poses in the true scene, each checked with the
base's collision check and the pickup's own static grasp check."""

from __future__ import annotations

import math
import os
from dataclasses import replace

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from base_placement.core.pose import Pose2D
from base_placement.sim.oracle import find_stand_point, search_positions
from base_placement.sim.robot import SimRobot
from base_placement.sim.scene import default_scene
from base_placement.sim.world import build_world


def test_search_positions_cover_the_reach_every_step_middle_first():
    xy = search_positions(np.array([1.0, -2.0]), (0.35, 0.85), 0.05)
    d = np.hypot(xy[:, 0] - 1.0, xy[:, 1] + 2.0)
    assert d.min() >= 0.35 and d.max() <= 0.85 + 1e-9
    assert np.all(np.diff(np.abs(d - 0.6)) >= -1e-12)  # nearest the middle of the reach first
    # every 5 cm: each position's neighbours on the grid are 5 cm away
    steps = np.round((xy - xy[0]) / 0.05, 6)
    assert np.allclose(steps, np.round(steps))
    assert len(np.unique(np.round(xy, 6), axis=0)) == len(xy)


def _robot(scene, start=None):
    world = build_world(scene, seed=0, robot_start=start)
    return world, SimRobot(world, seed=0)


def test_a_stand_point_exists_by_the_paper_tables_edge():
    scene = default_scene(cell=(1, 0))
    world, robot = _robot(scene)
    found = find_stand_point(robot, world.object_position(scene.target.name), scene.target.size)
    assert found.feasible and found.navigable and found.pose is not None
    d = math.hypot(found.pose.x - world.object_position()[0], found.pose.y - world.object_position()[1])
    assert 0.45 <= d <= 0.75
    assert found.clear_bases >= 1 and found.positions >= 1


def test_no_stand_point_for_an_object_out_of_reach_in_the_middle_of_a_wide_table():
    scene = default_scene(cell=(1, 1))
    wide = replace(scene.table, width=2.4, length=2.4)
    scene = replace(scene, table=wide, target=replace(scene.target, position=(0.0, 0.0, wide.height + 0.05)))
    world, robot = _robot(scene, Pose2D(0.0, -2.0, math.pi / 2))
    # a coarse search keeps the test short: every base pose within reach is under the top
    found = find_stand_point(robot, world.object_position(scene.target.name), scene.target.size,
                             reach=(0.5, 0.8), step=0.15)
    assert not found.feasible and not found.navigable and found.pose is None
    assert found.positions > 20 and found.clear_bases == 0


def test_a_robust_stand_point_survives_the_localisation_error_and_a_huge_error_leaves_none():
    from base_placement.sim.oracle import offset_poses

    scene = default_scene(cell=(1, 0))
    world, robot = _robot(scene)
    target, size = world.object_position(scene.target.name), scene.target.size
    found = find_stand_point(robot, target, size, noise=(0.02, 0.02))
    assert found.navigable and found.robust and found.as_dict()["robust"] is True
    # 30 cm off in x or y puts the base under the table or out of reach from every pose
    huge = find_stand_point(robot, target, size, reach=(0.5, 0.8), step=0.1, noise=(0.3, 0.0))
    assert huge.feasible and huge.navigable and not huge.robust and huge.pose is not None
    assert huge.positions > found.positions  # it searched on for a robust pose
    # without noise every navigable pose is robust: nothing to survive
    assert find_stand_point(robot, target, size).robust


def test_offset_poses_are_one_std_off_in_x_y_and_heading():
    from base_placement.sim.oracle import offset_poses

    pose = Pose2D(1.0, 2.0, 0.5)
    got = offset_poses(pose, (0.02, 0.05))
    assert len(got) == 6 and {(round(p.x - 1.0, 6), round(p.y - 2.0, 6), round(p.yaw - 0.5, 6)) for p in got} == {
        (0.02, 0, 0), (-0.02, 0, 0), (0, 0.02, 0), (0, -0.02, 0), (0, 0, 0.05), (0, 0, -0.05)}
    assert offset_poses(pose, (0.0, 0.0)) == [] and len(offset_poses(pose, (0.0, 0.1))) == 2


def test_a_pose_between_chairs_too_narrow_for_the_navigation_says_it_has_no_route():
    # the clutter scenario's chairs at the table's long side, 0.48 m apart between their legs:
    # the base (0.44 m) fits between them, the navigation's padded disc (0.50 m) does not pass
    from base_placement.campaign.scenarios import build_scene

    scene = build_scene("clutter", "2,3", 558721333)
    assert {c.position for c in scene.chairs} >= {(0.62, 0.45), (0.62, -0.45)}
    world, robot = _robot(scene)
    found = find_stand_point(robot, world.object_position(scene.target.name), scene.target.size)
    assert found.feasible and not found.navigable and found.pose is not None
    assert found.unnavigable == "no_route" and found.as_dict()["unnavigable"] == "no_route"
    assert 0.55 < found.pose.x < 0.8 and abs(found.pose.y) < 0.2  # between the two chairs
    # a navigable result says nothing of the kind
    paper = default_scene(cell=(1, 0))
    world, robot = _robot(paper)
    assert find_stand_point(robot, world.object_position(paper.target.name), paper.target.size).unnavigable is None

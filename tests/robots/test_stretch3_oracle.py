"""Stretch 3's stand-point oracle: a feasible, navigable pose by the paper's table, from which the
pickup in physics does pick the object; none for an object out of reach on a wide table."""

from __future__ import annotations

import math
import os
from dataclasses import replace

os.environ.setdefault("MUJOCO_GL", "egl")

from base_placement.core.pose import Pose2D
from base_placement.robots.stretch3.oracle import find_stand_point
from base_placement.sim.robot import SimRobot
from base_placement.sim.robot_models import sim_robot
from base_placement.sim.scene import default_scene
from base_placement.sim.world import build_world


def test_the_oracles_pose_is_one_the_pickup_picks_from():
    scene = default_scene(cell=(1, 0))
    world = build_world(scene, seed=0, robot="stretch3")
    size = tuple(float(v) for v in scene.target.size)
    obj = world.object_position(scene.target.name)
    found = find_stand_point(SimRobot(world, seed=0), obj, size)
    assert found.feasible and found.navigable and found.clear_bases >= 1
    d = math.hypot(found.pose.x - obj[0], found.pose.y - obj[1])
    assert 0.30 <= d <= 0.95
    model = sim_robot("stretch3")
    model.reset_robot(world.model, world.data, found.pose)
    world.settle(0.3)
    result = model.pickup(world, world.object_position(scene.target.name), object_size=size)
    assert result.success, result.detail


def test_no_stand_point_for_an_object_in_the_middle_of_a_wide_table():
    scene = default_scene(cell=(1, 1))
    wide = replace(scene.table, width=2.4, length=2.4)
    scene = replace(scene, table=wide, target=replace(scene.target, position=(0.0, 0.0, wide.height + 0.05)))
    world = build_world(scene, seed=0, robot="stretch3", robot_start=Pose2D(0.0, -2.0, math.pi / 2))
    found = find_stand_point(SimRobot(world, seed=0), world.object_position(scene.target.name), scene.target.size,
                             step=0.15)
    assert not found.feasible and found.pose is None and found.positions > 10


def test_a_robust_pose_by_the_paper_table_and_none_under_a_huge_localisation_error():
    scene = default_scene(cell=(1, 0))
    world = build_world(scene, seed=0, robot="stretch3")
    size = tuple(float(v) for v in scene.target.size)
    obj = world.object_position(scene.target.name)
    found = find_stand_point(SimRobot(world, seed=0), obj, size, noise=(0.02, 0.02))
    assert found.navigable and found.robust
    huge = find_stand_point(SimRobot(world, seed=0), obj, size, step=0.1, noise=(0.4, 0.0))
    assert huge.navigable and not huge.robust and huge.pose is not None

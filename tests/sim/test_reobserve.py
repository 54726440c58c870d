"""The look from the stand point on the simulated robot: with a known localisation error and
perfect depth it re-measures the object where it truly is in the robot's believed frame; without
an error it changes nothing; a target taken away before the look is ``object_lost`` and
Algorithm 2 moves on."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from base_placement.core.executor import pick_with_fallback
from base_placement.core.pose import Pose2D
from base_placement.pipeline import Target
from base_placement.reobserve import OBJECT_LOST, StandPointLook
from base_placement.sim.robot import SimRobot
from base_placement.sim.scene import BASELINE_GOAL, default_scene
from base_placement.sim.world import build_world

#: Stand points in front of cell (1, 0) at the short edge (the baseline's side of the table).
NEAR = Pose2D(BASELINE_GOAL.x, BASELINE_GOAL.y, BASELINE_GOAL.yaw)
ALSO = Pose2D(BASELINE_GOAL.x + 0.15, BASELINE_GOAL.y, BASELINE_GOAL.yaw)


def _robot(noise: tuple[float, float], seed: int = 5):
    scene = default_scene(cell=(1, 0))
    world = build_world(scene, seed=0)
    robot = SimRobot(world, seed=seed, localization_noise=noise)
    truth = Target(world.object_position(scene.target.name), tuple(float(v) for v in scene.target.size))
    return world, robot, truth


def _take_away(world, name: str = "target") -> None:
    """Put the object on the floor in a far corner of the room (off the table, out of view)."""
    import mujoco

    model, body = world.model, world.object_body_ids[name]
    adr = model.jnt_qposadr[model.body_jntadr[body]]
    room = world.scene.room
    world.data.qpos[adr:adr + 3] = (room.half_x - 0.3, room.half_y - 0.3, 0.1)
    world.data.qvel[model.jnt_dofadr[model.body_jntadr[body]]:][:6] = 0.0
    mujoco.mj_forward(model, world.data)


def _look(robot, truth) -> StandPointLook:
    return StandPointLook(robot, robot, truth, Target.from_detection)


def _in_believed_frame(robot: SimRobot, p: np.ndarray) -> np.ndarray:
    return (np.linalg.inv(robot.believed_to_true()) @ np.append(p, 1.0))[:3]


def test_look_measures_the_object_where_it_is_relative_to_the_robot() -> None:
    world, robot, truth = _robot((0.03, 0.03))
    assert robot.navigate(NEAR)
    expected = truth.position  # measured before the drive, when belief was truth
    where = _in_believed_frame(robot, world.object_position())
    assert np.hypot(*(where - expected)[:2]) > 0.02  # the error is there to correct
    sighting = _look(robot, truth)(expected)
    assert sighting.reason is None and sighting.record.found_by == "detection"
    assert np.linalg.norm(sighting.position - where) < 0.005
    assert sighting.record.correction_m == pytest.approx(np.hypot(*(sighting.position - expected)[:2]))


def test_without_localisation_error_the_look_changes_nothing() -> None:
    world, robot, truth = _robot((0.0, 0.0))
    assert robot.navigate(NEAR)
    sighting = _look(robot, truth)(truth.position)
    assert sighting.reason is None
    assert np.linalg.norm(sighting.position - truth.position) < 0.005
    assert sighting.record.correction_m < 0.005 and abs(sighting.record.correction_rad) < 0.01


def test_target_taken_away_before_the_look_is_lost_and_the_executor_moves_on() -> None:
    world, robot, truth = _robot((0.0, 0.0))
    _take_away(world)
    look = _look(robot, truth)
    outcome = pick_with_fallback([NEAR, ALSO], truth.position, robot, look=look)
    assert not outcome.success and outcome.failure_reason == OBJECT_LOST
    assert [a.navigated for a in outcome.attempts] == [True, True]  # it went on to the next
    assert all(a.pickup_result is None and a.sighting.reason == OBJECT_LOST for a in outcome.attempts)
    assert [r.captures for r in look.records] == [2, 2]  # one more capture, re-aimed, each time
    assert not any(e.kind == "pickup" for e in robot.trace)

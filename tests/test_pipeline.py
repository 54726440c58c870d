"""The backend-independent pipeline over fakes: a camera that returns a ray-cast frame and a robot
that records what it is asked."""

from dataclasses import dataclass

import numpy as np
import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D
from base_placement.pipeline import NOT_DETECTED, Target, nearest_to, run_pipeline
from tests.perception.scenes import Frame, OBox, camera_at, render, room, sensor

TOP = 0.74
OBJECT = OBox((0.1, -0.2, TOP + 0.05), (0.05, 0.05, 0.10))


class FakeCamera:
    def __init__(self, shapes):
        cam = camera_at((0.3, -2.0, 1.1), (0.0, 0.0, TOP))
        depth = sensor(render(shapes, cam), np.random.default_rng(0))
        self.frame = Frame(np.zeros((*depth.shape, 3), np.uint8), depth, cam.intrinsics, cam.T_map_camera)

    def capture(self):
        return self.frame


class FakeRobot:
    def __init__(self):
        self.pose, self.pickups, self.yaws = Pose2D(0.3, -2.0, 1.57), [], []

    def current_pose(self):
        return self.pose

    def navigate(self, goal):
        self.pose = goal
        return True

    def pickup(self, object_position, object_size=None, object_yaw=None):
        self.pickups.append((np.asarray(object_position), object_size))
        self.yaws.append(object_yaw)
        return True


def _grid():
    return OccupancyGrid(np.zeros((120, 100), np.int8), 0.05, (-2.5, -3.0))


def test_detected_target_is_planned_and_picked_with_its_size():
    robot = FakeRobot()
    result = run_pipeline(FakeCamera(room() + [OBJECT]), robot, _grid(),
                          select=nearest_to(OBJECT.centre, 0.1), closed_loop=False)
    assert result.perception == "detect" and result.target.source == "detect"
    assert np.hypot(*(result.target.position[:2] - np.array(OBJECT.centre[:2]))) < 0.02
    assert result.outcome.success and result.plan.candidates and result.looks == ()
    position, size = robot.pickups[0]
    assert np.allclose(position, result.target.position)
    assert size == pytest.approx(result.target.pickup_options()["object_size"])
    assert size[2] == pytest.approx(0.10, abs=0.015)
    footprint = result.target.detection.footprint  # the pickup is told the real footprint
    if footprint.kind == "rectangle":
        assert robot.yaws[0] == pytest.approx(footprint.yaw) and size[:2] == pytest.approx(
            (footprint.length, footprint.width))
    assert result.target.size[1] == pytest.approx(result.target.detection.depth)


def test_closed_loop_picks_what_the_look_from_the_stand_point_measured():
    robot = FakeRobot()  # no look_at, no grasp_check: the look checks the planner's reach band
    result = run_pipeline(FakeCamera(room() + [OBJECT]), robot, _grid(),
                          select=nearest_to(OBJECT.centre, 0.1))
    assert result.closed_loop and result.outcome.success and len(result.looks) == 1
    look = result.looks[0]
    assert look.verdict == "ok" and look.found_by == "detection"
    assert look.expected == pytest.approx(tuple(result.target.position))
    position, size = robot.pickups[0]
    assert tuple(position) == pytest.approx(look.remeasured) and size[2] == pytest.approx(look.size[2])
    assert np.hypot(*(position[:2] - np.array(OBJECT.centre[:2]))) < 0.02


class CheckingRobot(FakeRobot):
    """A robot with a grasp check that refuses the first stand point it is asked about, and a
    pickup that finds no clear grasp from the second."""

    def __init__(self):
        super().__init__()
        self.checks = []

    def grasp_check(self, position, size):
        self.checks.append(self.pose)
        return "too far" if len(self.checks) == 1 else None

    def pickup(self, object_position, object_size=None, object_yaw=None):
        super().pickup(object_position, object_size, object_yaw)
        return Result(len(self.pickups) > 1, None if len(self.pickups) > 1 else "unreachable")


@dataclass
class Result:
    ok: bool
    reason: str | None

    def __bool__(self):
        return self.ok


def test_closed_loop_moves_on_from_a_stand_point_no_longer_good():
    robot = CheckingRobot()
    goals = [Pose2D(OBJECT.centre[0], OBJECT.centre[1] - d, np.pi / 2) for d in (0.55, 0.6, 0.65)]
    result = run_pipeline(FakeCamera(room() + [OBJECT]), robot, _grid(),
                          select=nearest_to(OBJECT.centre, 0.1), goals=lambda plan: goals)
    # the first refused by the grasp check, the second by the pickup itself (no arm motion),
    # the third picked: three looks, two pickups
    assert result.outcome.success and len(result.outcome.attempts) == 3
    first, second, third = result.outcome.attempts
    assert first.sighting.reason == "unreachable" and "too far" in first.sighting.detail
    assert first.pickup_result is None and second.pickup_result.reason == "unreachable"
    assert [look.verdict for look in result.looks] == ["unreachable", "ok", "ok"]
    assert len(robot.pickups) == 2
    # the paper's open loop stops after the pickup's refusal
    robot = CheckingRobot()
    result = run_pipeline(FakeCamera(room() + [OBJECT]), robot, _grid(), closed_loop=False,
                          select=nearest_to(OBJECT.centre, 0.1), goals=lambda plan: goals)
    assert result.outcome.failure_reason == "unreachable" and len(result.outcome.attempts) == 1


def test_no_object_near_the_cell_is_a_failed_pick_not_a_crash():
    robot = FakeRobot()
    result = run_pipeline(FakeCamera(room() + [OBJECT]), robot, _grid(),
                          select=nearest_to((-0.3, 0.5, TOP), 0.1))
    assert not result.outcome.success and result.outcome.failure_reason == NOT_DETECTED
    assert result.plan is None and "selected" in result.perception_error and robot.pickups == []


def test_on_planned_sees_the_plan_before_the_robot_moves_and_a_miss_without_one():
    robot, seen = FakeRobot(), []
    result = run_pipeline(FakeCamera(room() + [OBJECT]), robot, _grid(), select=nearest_to(OBJECT.centre, 0.1),
                          closed_loop=False, on_planned=lambda p: seen.append((p, list(robot.pickups))))
    (planned, pickups_then), = seen
    assert pickups_then == [] and robot.pickups  # called before the pickup, which then ran
    assert planned.plan is result.plan and planned.target is result.target and planned.frame is result.frame
    assert planned.detections is result.detections and planned.cloud is result.cloud
    seen.clear()
    result = run_pipeline(FakeCamera(room() + [OBJECT]), FakeRobot(), _grid(),
                          select=nearest_to((-0.3, 0.5, TOP), 0.1), on_planned=seen.append)
    (planned,) = seen
    assert planned.plan is None and planned.target is None and planned.detections is result.detections


def test_frame_without_plane_is_a_failed_pick():
    floor_only = [OBox((0.0, 0.0, -0.05), (10.0, 10.0, 0.1))]
    result = run_pipeline(FakeCamera(floor_only), FakeRobot(), _grid(), select=nearest_to((0, 0, 0)))
    assert result.outcome.failure_reason == NOT_DETECTED and "no supporting plane" in result.perception_error


def test_truth_mode_and_goals_hook():
    truth = Target(np.array(OBJECT.centre), (0.05, 0.05, 0.10))
    goal = Pose2D(0.1, -0.9, 1.57)
    robot = FakeRobot()
    result = run_pipeline(FakeCamera(room() + [OBJECT]), robot, _grid(), perception="truth", truth=truth,
                          goals=lambda plan: [goal], closed_loop=False)
    assert result.detections is None and result.outcome.attempts[0].goal == goal
    assert robot.pickups[0][1] == (0.05, 0.05, 0.10)
    # closed loop: the look from the stand point measures through the camera, truth or not
    robot = FakeRobot()
    result = run_pipeline(FakeCamera(room() + [OBJECT]), robot, _grid(), perception="truth", truth=truth,
                          goals=lambda plan: [goal])
    assert robot.pickups[0][1] == pytest.approx(result.looks[0].size)


def test_bad_modes():
    with pytest.raises(InvalidParameterError, match="perception"):
        run_pipeline(FakeCamera(room()), FakeRobot(), _grid(), perception="oracle")
    with pytest.raises(InvalidParameterError, match="selector"):
        run_pipeline(FakeCamera(room()), FakeRobot(), _grid())


def test_the_planner_is_told_the_looks_the_cloud_came_from(monkeypatch):
    # the free-space evidence of the stowed hand's check: every plan gets the frames' depth views
    import base_placement.pipeline as pipeline

    seen = []
    plan = pipeline.plan_placements

    def spy(**kw):
        seen.append(kw["views"])
        return plan(**kw)

    monkeypatch.setattr(pipeline, "plan_placements", spy)
    camera = FakeCamera(room() + [OBJECT])
    result = run_pipeline(camera, FakeRobot(), _grid(), select=nearest_to(OBJECT.centre, 0.1), closed_loop=False)
    assert result.outcome.success and len(seen) == 1 and len(seen[0]) == 1
    view = seen[0][0]
    assert view.depth is camera.frame.depth and np.array_equal(view.T_map_camera, camera.frame.T_map_camera)
    assert view.intrinsics == camera.frame.intrinsics

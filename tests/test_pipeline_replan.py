"""The re-plan around a re-measured target, over fakes: the far look places the target a few
centimetres farther from the robot than it is (as a far depth camera may), so every stand point
planned for that estimate is too near the object the stand point's look then measures; the
pipeline plans again around the re-measured target and picks from a stand point of the new plan."""

import numpy as np
import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams
from base_placement.core.pose import Pose2D
from base_placement.pipeline import nearest_to, run_pipeline
from tests.perception.scenes import Frame, OBox, camera_at, render, room, sensor
from tests.test_pipeline_second_look import DrivingRobot

TOP = 0.74
EYE = 1.1
#: Where the object is, and where the look from the start (2 m away) puts it: 6 cm farther.
OBJECT = OBox((0.1, -0.55, TOP + 0.05), (0.05, 0.05, 0.10))
SEEN_FROM_AFAR = OBox((0.1, -0.49, TOP + 0.05), (0.05, 0.05, 0.10))
#: The pickup cannot grasp nearer than this (m) from the base centre; the plan's tries start at 0.60 m.
NEAREST = 0.57
PARAMS = PlannerParams(strategy="paper", d_min=0.60, d_max=0.70)


class BiasedCamera:
    """Renders the room from above the robot, at the point its head was aimed at, with the object
    where a far look puts it when the robot stands farther than ``far`` from it."""

    def __init__(self, robot, far=1.3):
        self.robot, self.far, self.frames = robot, far, []

    def capture(self):
        p = self.robot.current_pose()
        far = np.hypot(p.x - OBJECT.centre[0], p.y - OBJECT.centre[1]) > self.far
        cam = camera_at((p.x, p.y, EYE), self.robot.aim, 400, 300)
        depth = sensor(render(room() + [SEEN_FROM_AFAR if far else OBJECT], cam),
                       np.random.default_rng(len(self.frames)))
        frame = Frame(np.zeros((*depth.shape, 3), np.uint8), depth, cam.intrinsics, cam.T_map_camera)
        self.frames.append(frame)
        return frame


class ShortArmRobot(DrivingRobot):
    """Drives where it is told; its grasp check refuses a stand point nearer than :data:`NEAREST`
    to the object as re-measured."""

    def __init__(self):
        super().__init__(Pose2D(0.3, -2.0, 1.57))
        self.aim = np.array(OBJECT.centre)

    def grasp_check(self, position, size):
        d = float(np.hypot(position[0] - self.pose.x, position[1] - self.pose.y))
        return None if d >= NEAREST else f"{d:.3f} m away, the arm folds no nearer than {NEAREST} m"


def _corridor():
    """A map free only in a corridor in front of the table's near edge (the stand points lie
    on the near side of the object, across from the robot's start)."""
    data = np.full((120, 100), 100, np.int8)
    grid = OccupancyGrid(data, 0.05, (-2.5, -3.0))
    lo = grid.world_to_cell(np.array([[-0.15, -2.6]]))[0]
    hi = grid.world_to_cell(np.array([[0.35, -0.75]]))[0]
    data[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1] = 0
    return OccupancyGrid(data, 0.05, (-2.5, -3.0))


def _run(replans):
    robot = ShortArmRobot()
    result = run_pipeline(BiasedCamera(robot), robot, _corridor(), select=nearest_to(SEEN_FROM_AFAR.centre, 0.1),
                          params=PARAMS, replans=replans)
    return robot, result


def test_every_stand_point_refused_for_the_remeasured_target_plans_again_around_it():
    robot, result = _run(replans=1)
    assert result.outcome.success and result.replans == 1
    # the plan it picked from is the second, made around the object as measured from near
    assert np.hypot(*(np.array(result.plan.object_position[:2]) - OBJECT.centre[:2])) < 0.02
    refused = [a for a in result.outcome.attempts if a.sighting.reason is not None]
    assert refused and all(a.sighting.reason == "unreachable" for a in refused)
    assert result.outcome.attempts[-1].sighting.reason is None
    last = robot.drives[-1]
    assert np.hypot(last.x - OBJECT.centre[0], last.y - OBJECT.centre[1]) >= NEAREST
    assert len(robot.pickups) == 1


def test_without_replans_the_run_ends_unreachable_with_every_stand_point_refused():
    robot, result = _run(replans=0)
    assert result.outcome.failure_reason == "unreachable" and result.replans == 0
    assert robot.pickups == []
    assert all(a.sighting.reason == "unreachable" for a in result.outcome.attempts)


@pytest.mark.parametrize("bad", [-1, 1.5, True, "1"])
def test_replans_must_be_a_whole_number(bad):
    with pytest.raises(InvalidParameterError, match="replans"):
        _run(replans=bad)

"""The second look over fakes: a camera rendered from wherever the robot stands (the perception
tests' ray caster), a robot that drives where it is told. A target hidden from the start pose is
found from a viewpoint; a target for which the far look's specks leave no stand point is planned
again on the two looks fused, the specks carved away."""


import numpy as np
import pytest

from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D
from base_placement.pipeline import NOT_DETECTED, nearest_to, run_pipeline
from base_placement.second_look import SecondLookParams
from tests.perception.scenes import Frame, OBox, camera_at, render, room, sensor

TOP = 0.74
EYE = 1.1
OBJECT = OBox((0.1, -0.2, TOP + 0.05), (0.05, 0.05, 0.10))
#: In front of the object as seen from the start (0.3, -2.0): it hides the object.
BLOCKER = OBox((0.15, -0.45, TOP + 0.175), (0.25, 0.08, 0.35))


class PoseCamera:
    """Renders the scene from above the robot's pose at the point its head was aimed at;
    ``far_only`` shapes are seen only from farther than ``far`` metres from the object (specks a
    distant look makes up)."""

    def __init__(self, robot, shapes, far_only=(), far=1.3):
        self.robot, self.shapes, self.far_only, self.far = robot, list(shapes), list(far_only), far
        self.frames = []

    def capture(self):
        p = self.robot.current_pose()
        eye = (p.x, p.y, EYE)
        shapes = self.shapes
        if np.hypot(p.x - OBJECT.centre[0], p.y - OBJECT.centre[1]) > self.far:
            shapes = shapes + self.far_only
        cam = camera_at(eye, self.robot.aim, 400, 300)
        depth = sensor(render(shapes, cam), np.random.default_rng(len(self.frames)))
        frame = Frame(np.zeros((*depth.shape, 3), np.uint8), depth, cam.intrinsics, cam.T_map_camera)
        self.frames.append(frame)
        return frame


class DrivingRobot:
    def __init__(self, start=Pose2D(0.3, -2.0, 1.57)):
        self.pose, self.aim, self.drives, self.pickups = start, np.array(OBJECT.centre), [], []

    def current_pose(self):
        return self.pose

    def navigate(self, goal):
        self.drives.append(goal)
        self.pose = goal
        return True

    def look_at(self, point):
        self.aim = np.asarray(point, float)

    def pickup(self, object_position, object_size=None, object_yaw=None):
        self.pickups.append(np.asarray(object_position))
        return True


def _grid():
    """The room's map with the table's top occupied (5 cm cells)."""
    data = np.zeros((120, 100), np.int8)
    grid = OccupancyGrid(data, 0.05, (-2.5, -3.0))
    cells = grid.world_to_cell(np.array([[-0.4, -0.7], [0.4, 0.7]]))
    data[cells[0, 0]:cells[1, 0] + 1, cells[0, 1]:cells[1, 1] + 1] = 100
    return OccupancyGrid(data, 0.05, (-2.5, -3.0))


def test_a_target_hidden_from_the_start_is_found_from_a_viewpoint_and_picked():
    robot = DrivingRobot()
    camera = PoseCamera(robot, room() + [OBJECT, BLOCKER])
    result = run_pipeline(camera, robot, _grid(), select=nearest_to(OBJECT.centre, 0.1), closed_loop=False)
    (view,) = result.views
    assert view.why == "hidden" and view.found and view.driven >= 1
    assert view.range_before > 1.5 and view.range_after == pytest.approx(0.9, abs=0.25)
    assert result.outcome.success and result.frame is camera.frames[1]
    assert np.hypot(*(result.target.position[:2] - np.array(OBJECT.centre[:2]))) < 0.02
    # the viewpoint looks past the blocker: the segment to the object clears it
    first = robot.drives[0]
    assert not _segment_hits_box((first.x, first.y, EYE), OBJECT.centre, BLOCKER)
    # without the second look the same scene is a miss
    robot = DrivingRobot()
    result = run_pipeline(PoseCamera(robot, room() + [OBJECT, BLOCKER]), robot, _grid(),
                          select=nearest_to(OBJECT.centre, 0.1), closed_loop=False, second_look=None)
    assert result.outcome.failure_reason == NOT_DETECTED and result.views == () and robot.drives == []


def test_a_hidden_target_not_found_again_is_still_not_detected():
    robot = DrivingRobot()
    result = run_pipeline(PoseCamera(robot, room() + [OBJECT]), robot, _grid(),
                          select=nearest_to((-0.3, 0.5, TOP), 0.1))
    (view,) = result.views
    assert result.outcome.failure_reason == NOT_DETECTED and not view.found
    assert robot.pickups == [] and "selected" in result.perception_error


def _specks():
    """Three rings of small boxes about the object, 8 cm tall, 5 cm apart: what depth noise makes
    of a table seen from afar, dense enough that no arm gets through."""
    cx, cy, _ = OBJECT.centre
    ring = []
    for r in (0.10, 0.16, 0.22):
        n = int(2 * np.pi * r / 0.05)
        for k in range(n):
            a = 2 * np.pi * k / n
            ring.append(OBox((cx + r * np.cos(a), cy + r * np.sin(a), TOP + 0.04), (0.04, 0.04, 0.08)))
    return ring


def test_no_stand_point_from_afar_looks_closer_and_plans_on_the_fused_looks():
    # (the specks hide the object's foot from afar too: without the partly-seen look, which
    # would go and look first, the closer look is the one that finds the plan)
    robot = DrivingRobot()
    camera = PoseCamera(robot, room() + [OBJECT], far_only=_specks())
    result = run_pipeline(camera, robot, _grid(), select=nearest_to(OBJECT.centre, 0.1), closed_loop=False,
                          second_look=SecondLookParams(partly=0.0))
    (view,) = result.views
    assert view.why == "closer" and view.found and view.candidates and view.range_before > 1.3
    assert result.outcome.success and len(camera.frames) == 2
    # the specks the near look sees through are gone from the planner's cloud
    cx, cy, _ = OBJECT.centre
    ring = np.hypot(result.cloud[:, 0] - cx, result.cloud[:, 1] - cy)
    above = (result.cloud[:, 2] > TOP + 0.04) & (ring > 0.07) & (ring < 0.2)
    assert above.sum() < 20
    # without it, no stand point
    robot = DrivingRobot()
    result = run_pipeline(PoseCamera(robot, room() + [OBJECT], far_only=_specks()), robot, _grid(),
                          select=nearest_to(OBJECT.centre, 0.1), closed_loop=False,
                          second_look=SecondLookParams(closer=False, partly=0.0))
    assert result.outcome.failure_reason == "no_candidates" and result.views == ()


def test_a_target_seen_from_near_enough_gets_no_closer_look():
    # (the fine directions, 2.5 degrees apart, find a way between the specks this look leaves:
    # without them the plan has no stand point, the case this test is about)
    from base_placement.core.params import PlannerParams

    robot = DrivingRobot(Pose2D(0.1, -1.1, 1.57))
    result = run_pipeline(PoseCamera(robot, room() + [OBJECT], far_only=_specks(), far=0.5), robot, _grid(),
                          select=nearest_to(OBJECT.centre, 0.1), closed_loop=False,
                          params=PlannerParams(reach_fine_step=0.0), second_look=SecondLookParams(partly=0.0))
    assert result.outcome.failure_reason == "no_candidates" and result.views == ()


def _segment_hits_box(a, b, box: OBox, samples: int = 200) -> bool:
    t = np.linspace(0.0, 1.0, samples)[:, None]
    p = np.asarray(a) + t * (np.asarray(b) - np.asarray(a))
    lo = np.asarray(box.centre) - np.asarray(box.size) / 2
    hi = np.asarray(box.centre) + np.asarray(box.size) / 2
    return bool(np.any(np.all((p >= lo) & (p <= hi), axis=1)))


class MislocalisedCamera(PoseCamera):
    """A :class:`PoseCamera` whose robot, once it has driven, places its looks by a pose
    estimate off by ``error`` (4x4, map): the depth is seen from where it truly stands."""

    def __init__(self, robot, shapes, error):
        super().__init__(robot, shapes)
        self.error = error

    def capture(self):
        frame = super().capture()
        if self.robot.drives:
            frame = Frame(frame.rgb, frame.depth, frame.intrinsics, self.error @ frame.T_map_camera)
            self.frames[-1] = frame
        return frame


def test_a_second_look_is_registered_onto_the_first_before_the_target_is_found_there(monkeypatch):
    # after the drive to the viewpoint the robot's estimate is 4 cm and 1.5 degrees off: the
    # target found in that look would be off by as much; registered onto the first look (the
    # room, the table), it is found where it is
    import math

    import base_placement.pipeline as pipeline
    from base_placement.registration import Registration

    c, s = math.cos(math.radians(1.5)), math.sin(math.radians(1.5))
    error = np.array([[c, -s, 0, 0.04], [s, c, 0, -0.02], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def found(register):
        if not register:
            monkeypatch.setattr(pipeline, "register_look", lambda *a, **k: Registration(
                np.eye(4), 0.0, np.zeros(2), 0.0, 0.0, False, "off"))
        robot = DrivingRobot()
        camera = MislocalisedCamera(robot, room() + [OBJECT, BLOCKER], error)
        result = run_pipeline(camera, robot, _grid(), select=nearest_to(OBJECT.centre, 0.15), closed_loop=False)
        (view,) = result.views
        assert view.why == "hidden" and view.found
        return result, view

    result, view = found(register=True)
    assert view.registration["accepted"] and view.registration["yaw_rad"] == pytest.approx(-math.radians(1.5), abs=0.005)
    assert np.hypot(*(result.target.position[:2] - np.array(OBJECT.centre[:2]))) < 0.015
    unregistered, view = found(register=False)
    assert not view.registration["accepted"]
    assert np.hypot(*(unregistered.target.position[:2] - np.array(OBJECT.centre[:2]))) > 0.03


def test_a_closer_looks_record_keeps_its_registration():
    robot = DrivingRobot()
    camera = PoseCamera(robot, room() + [OBJECT], far_only=_specks())
    result = run_pipeline(camera, robot, _grid(), select=nearest_to(OBJECT.centre, 0.1), closed_loop=False,
                          second_look=SecondLookParams(partly=0.0))
    (view,) = result.views
    assert view.why == "closer" and view.candidates and view.registration is not None
    assert view.as_dict()["registration"] == view.registration and "accepted" in view.registration


def test_the_stand_points_look_is_registered_before_planning_again():
    # the look from a stand point measures the target in the robot's own estimate there (4 cm and
    # 1.5 degrees off); planning again happens in the map, so that look is registered onto what
    # the first look saw and the target found again where it is
    import math

    from base_placement.core.camera import depth_to_points
    from base_placement.observation import Target
    from base_placement.pipeline import _in_the_map
    from base_placement.reobserve import find_again

    shapes = room() + [OBJECT]
    first = camera_at((0.3, -2.0, EYE), OBJECT.centre, 400, 300)
    reference = depth_to_points(sensor(render(shapes, first), np.random.default_rng(0)), first.intrinsics,
                                first.T_map_camera)[0]
    near = camera_at((0.5, -1.6, EYE), OBJECT.centre, 400, 300)
    depth = sensor(render(shapes, near), np.random.default_rng(1))
    c, s = math.cos(math.radians(1.5)), math.sin(math.radians(1.5))
    error = np.array([[c, -s, 0, 0.04], [s, c, 0, -0.02], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    believed = Frame(np.zeros((*depth.shape, 3), np.uint8), depth, near.intrinsics, error @ near.T_map_camera)
    found, _ = find_again(believed, np.array(OBJECT.centre), (0.05, 0.05, 0.10), 0.15)
    measured = Target.from_detection(found)
    assert np.hypot(*(measured.position[:2] - np.array(OBJECT.centre[:2]))) > 0.03  # off by the error
    frame, target = _in_the_map(believed, measured, reference, None)
    assert frame is not believed and np.hypot(*(target.position[:2] - np.array(OBJECT.centre[:2]))) < 0.015


#: In front of the object as seen from the start, lower than it: it hides most of the object (its top is seen).
LOW_BLOCKER = OBox((0.1, -0.4, TOP + 0.045), (0.22, 0.06, 0.09))


def test_a_target_partly_hidden_from_the_start_is_measured_again_from_a_viewpoint():
    from base_placement.core.occlusion import box_occlusion

    robot = DrivingRobot()
    shapes = room() + [OBJECT, LOW_BLOCKER]
    first = PoseCamera(robot, shapes).capture()
    hidden = box_occlusion(first.depth, first.intrinsics, first.T_map_camera, OBJECT.centre, OBJECT.size)
    assert SecondLookParams().partly < hidden.hidden_share < 0.9  # the lower part hidden, the top seen
    camera = PoseCamera(robot, shapes)
    result = run_pipeline(camera, robot, _grid(), select=nearest_to(OBJECT.centre, 0.1), closed_loop=False)
    views = [v for v in result.views if v.why == "partly_seen"]
    assert len(views) == 1 and views[0].found and views[0].driven >= 1
    before, after = views[0].hidden_share
    assert before > SecondLookParams().partly and after < before
    first_drive = robot.drives[0]  # the viewpoint came first, then the stand point
    assert (first_drive.x, first_drive.y) == pytest.approx((views[0].pose["x"], views[0].pose["y"]), abs=1e-4)
    # the target the plan went on with: its height whole, its centre within 2 cm of the truth
    assert result.target.size[2] == pytest.approx(OBJECT.size[2], abs=0.02)
    assert np.hypot(*(result.target.position[:2] - np.asarray(OBJECT.centre[:2]))) < 0.02
    assert result.outcome.success


def test_a_target_seen_whole_gets_no_partly_seen_look_and_the_look_can_be_turned_off():
    robot = DrivingRobot()
    camera = PoseCamera(robot, room() + [OBJECT])
    result = run_pipeline(camera, robot, _grid(), select=nearest_to(OBJECT.centre, 0.1), closed_loop=False)
    assert not [v for v in result.views if v.why == "partly_seen"] and result.outcome.success
    robot = DrivingRobot()
    camera = PoseCamera(robot, room() + [OBJECT, LOW_BLOCKER])
    result = run_pipeline(camera, robot, _grid(), select=nearest_to(OBJECT.centre, 0.1), closed_loop=False,
                          second_look=SecondLookParams(partly=0.0))
    assert not [v for v in result.views if v.why == "partly_seen"]


@pytest.mark.parametrize("field, value", [("partly", 1.5), ("partly", -0.1), ("partly_grow", -0.01)])
def test_impossible_partly_seen_parameters_are_refused(field, value):
    from base_placement.core.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match=field):
        SecondLookParams(**{field: value})

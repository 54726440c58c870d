import math
from dataclasses import replace

import numpy as np
import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.core.footprint import Footprint
from base_placement.core.params import PlannerParams
from base_placement.core.reachability import shipped_map
from base_placement.core.robot import ArmMount, RobotProfile

BOX = ((0.048, 0.171), (0.048, -0.170), (-0.276, -0.170), (-0.276, 0.171))


def profile(**changes):
    values = dict(name="box", footprint=Footprint(polygon=BOX, padding=0.02), drive="differential",
                  body_height=1.4, arm=ArmMount(-math.pi / 2, (-0.021, -0.3)), reach_model="reach.npz",
                  head_camera_frame="camera", d_min=0.45, d_max=0.9)
    values.update(changes)
    return RobotProfile(**values)


def test_arm_offset_is_the_gripper_plane_left_of_the_reach_direction():
    assert ArmMount(0.0, (0.141, 0.078)).offset == pytest.approx(0.078)
    # reaching along -y, "left" is +x: the plane x = -0.021 lies 0.021 m to the right
    assert ArmMount(-math.pi / 2, (-0.021, -0.3)).offset == pytest.approx(-0.021)
    assert ArmMount(math.pi / 2, (0.05, 0.2)).offset == pytest.approx(-0.05)


def test_polygon_profile_gives_the_planner_its_footprint_and_arm():
    p = profile().planner_params()
    assert p.footprint == BOX
    assert p.arm_direction == -math.pi / 2
    assert p.robot_radius == pytest.approx(0.1705)  # half the box's longer side (0.341 m)
    assert p.navigation_radius == pytest.approx(0.048 + 0.02)  # Nav2's inscribed radius, padded
    assert p.robot_height == 1.4 and (p.d_min, p.d_max) == (0.45, 0.9)
    assert profile().planner_params(d_max=1.0, strategy="paper").d_max == 1.0


def test_round_profile_is_the_planner_default_exactly():
    hsr = profile(name="hsr", footprint=Footprint(radius=0.22, padding=0.03), arm=ArmMount(0.0, (0.141, 0.078)),
                  body_height=1.35, d_min=0.5, d_max=0.75, drive="holonomic")
    assert hsr.planner_params() == PlannerParams()
    assert profile().planner_params().drive == "differential"  # a differential base parks straight


@pytest.mark.parametrize("changes, words", [
    ({"drive": "tracked"}, "drive must be one of"),
    ({"body_height": -1.0}, "body_height"),
    ({"d_min": 1.0, "d_max": 0.5}, "d_min"),
    ({"name": ""}, "robot name"),
])
def test_bad_profiles_are_one_line_errors(changes, words):
    with pytest.raises(InvalidParameterError, match=words) as info:
        profile(**changes)
    assert "\n" not in str(info.value)


def test_a_reach_model_for_another_robot_or_arm_is_refused():
    model = shipped_map("hsr")
    with pytest.raises(InvalidParameterError, match="computed for robot 'hsr', not 'box'"):
        profile().check_reach_model(model)
    with pytest.raises(InvalidParameterError, match="reaching at 0.0 deg"):
        profile(name="hsr").check_reach_model(model)
    hsr = profile(name="hsr", arm=ArmMount(0.0, (0.1, 0.2)))
    with pytest.raises(InvalidParameterError, match="arm plane"):
        hsr.check_reach_model(model)
    profile(name="hsr", arm=ArmMount(0.0, (0.1, 0.078))).check_reach_model(model)


def test_as_dict_names_robot_and_footprint():
    doc = profile().as_dict()
    assert doc["name"] == "box" and doc["footprint"]["polygon"] == [list(p) for p in BOX]
    assert doc["arm"]["offset"] == pytest.approx(-0.021)


def test_planner_refuses_a_reach_model_for_another_arm_direction():
    from base_placement import OccupancyGrid, plan_placements

    grid = OccupancyGrid(np.zeros((60, 60), np.int8), 0.05, (-1.5, -1.5))
    params = replace(PlannerParams(), arm_direction=-math.pi / 2)
    with pytest.raises(InvalidParameterError, match="arm_direction"):
        plan_placements(object_position=(0, 0, 0.8), object_size=(0.05, 0.1), cloud=np.array([[1.0, 1.0, 0.5]]),
                        grid=grid, params=params)


def test_the_shipped_hsr_profile_is_the_planner_default():
    from base_placement.robots import load_robot

    assert load_robot("hsr").planner_params() == PlannerParams()

import math

import pytest

from base_placement import PlannerParams
from base_placement.core.errors import InvalidParameterError


def test_defaults_are_hsr_like_and_angle_step_follows_the_paper():
    p = PlannerParams()
    assert p.robot_radius == 0.22 and p.robot_height == 1.35
    assert p.angle_step == pytest.approx(2 * math.asin(p.robot_radius / (2 * p.d_min)))
    assert p.d_min < p.d_max


def test_tries_and_directions():
    p = PlannerParams(robot_radius=0.2, d_min=0.5, d_max=1.0, angle_step=math.pi / 2)
    assert p.try_distances() == pytest.approx([0.5, 0.7, 0.9])
    assert p.direction_angles() == pytest.approx([0, math.pi / 2, math.pi, 3 * math.pi / 2])
    assert PlannerParams(robot_radius=0.2, d_min=0.5, d_max=0.7, distance_step=0.05).try_distances() == \
        pytest.approx([0.5, 0.55, 0.6, 0.65])
    # d_max itself is never tried (strictly below)
    assert PlannerParams(robot_radius=0.25, d_min=0.5, d_max=1.0).try_distances() == pytest.approx([0.5, 0.75])


@pytest.mark.parametrize("kwargs, message", [
    ({"d_min": 0.8, "d_max": 0.8}, "d_min .* must be smaller than d_max"),
    ({"robot_radius": 0.0}, "robot_radius must be positive"),
    ({"robot_height": -1.0}, "robot_height must be positive"),
    ({"k_obs": -1}, "k_obs must be an integer >= 0"),
    ({"k_obs": 2.5}, "k_obs must be an integer >= 0"),
    ({"angle_step": 0.0}, "angle_step must be in"),
    ({"d_min": math.nan}, "d_min must be finite"),
    ({"floor_clearance": -0.1}, "floor_clearance must be >= 0"),
    ({"robot_radius": "big"}, "robot_radius must be a number"),
    ({"robot_radius": 1.2, "d_min": 0.5, "d_max": 2.0}, "cannot derive angle_step"),
    ({"distance_step": 0.0}, "distance_step must be positive"),
])
def test_bad_values_name_the_parameter(kwargs, message):
    with pytest.raises(InvalidParameterError, match=message):
        PlannerParams(**kwargs)


def test_from_dict_rejects_unknown_keys():
    with pytest.raises(InvalidParameterError, match="unknown parameter.*radius"):
        PlannerParams.from_dict({"radius": 0.3})
    assert PlannerParams.from_dict({"k_obs": 3}).k_obs == 3

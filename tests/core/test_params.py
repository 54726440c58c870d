import math

import pytest

from base_placement import PlannerParams
from base_placement.core.errors import InvalidParameterError


def test_defaults_are_hsr_like_and_angle_step_follows_the_paper():
    p = PlannerParams()
    assert p.robot_radius == 0.22 and p.robot_height == 1.35
    assert p.angle_step == pytest.approx(2 * math.asin(p.robot_radius / (2 * p.d_min)))
    assert p.d_min < p.d_max


def test_navigation_radius_is_the_padded_footprint():
    p = PlannerParams()
    assert p.footprint_padding == pytest.approx(0.03)
    assert p.navigation_radius == pytest.approx(p.robot_radius + p.footprint_padding)
    assert PlannerParams(robot_radius=0.3, footprint_padding=0.0).navigation_radius == 0.3
    # the padding is the navigation's, not the paper's r_r: the paper's steps do not change
    assert PlannerParams(footprint_padding=0.1).try_distances() == pytest.approx(p.try_distances())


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
    ({"footprint_padding": -0.01}, "footprint_padding must be >= 0"),
    ({"footprint_padding": math.inf}, "footprint_padding must be finite"),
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


def _loop_distances(p):
    out, k = [], 0
    while (d := p.d_min + k * p.distance_step) < p.d_max:
        out.append(d)
        k += 1
    return out


@pytest.mark.parametrize("kwargs", [{}, {"d_min": 0.45, "d_max": 1.3, "distance_step": 0.07},
                                    {"d_min": 0.2, "d_max": 0.5, "distance_step": 0.1},
                                    {"d_min": 1 / 3, "d_max": 2 / 3, "distance_step": 1 / 30}])
def test_closed_form_tries_equal_the_loop_bit_for_bit(kwargs):
    p = PlannerParams(**kwargs)
    assert p.try_distances().tolist() == _loop_distances(p)
    assert p.direction_angles().tolist() == [i * p.angle_step for i in range(len(p.direction_angles()))]


@pytest.mark.parametrize("kwargs, message", [
    ({"angle_step": 1e-6}, r"gives 6,283,185 directions; at most 3600"),
    ({"angle_step": 2.2250738585072014e-308}, "directions; at most 3600"),
    ({"robot_radius": 1e-5, "d_min": 0.5}, r"\(derived: 2 asin\(robot_radius / 2 d_min\)\)"),
    ({"distance_step": 1e-7}, r"2,500,000 tries per direction; at most 1000"),
    ({"d_min": 999.9999999999998, "d_max": 1000, "distance_step": 1e-15, "angle_step": 1.0},
     "would not advance"),  # d_min + k step == d_min for the first k
    ({"angle_step": 0.002, "distance_step": 0.01}, r"tries; at most 50,000"),
    ({"d_min": 1e300, "d_max": 2e300}, "d_min must be at most 1000"),
])
def test_work_is_bounded(kwargs, message):
    with pytest.raises(InvalidParameterError, match=message):
        PlannerParams(**kwargs)


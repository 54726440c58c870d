import math

import numpy as np
import pytest

from base_placement import PlannerParams
from base_placement.core.regions import (
    arm_rectangle,
    arm_z_band,
    body_rectangle,
    own_radius,
)


def test_rectangles_along_a_direction():
    p = PlannerParams(robot_radius=0.2)
    body = body_rectangle(np.array([1.0, 2.0]), math.pi / 2, 0.6, p)
    assert np.allclose(np.sort(body[:, 0]), [0.8, 0.8, 1.2, 1.2])
    assert np.allclose(np.sort(body[:, 1]), [2.4, 2.4, 2.8, 2.8])
    arm = arm_rectangle(np.array([0.0, 0.0]), 0.0, 0.6, 0.1)
    assert np.allclose(arm, [[0, -0.05], [0.6, -0.05], [0.6, 0.05], [0, 0.05]])


def test_arm_band_and_own_radius():
    p = PlannerParams(surface_clearance=0.02)
    assert arm_z_band(0.8, 0.1, p) == pytest.approx((0.77, 0.85))
    assert own_radius(0.1) == pytest.approx(0.0707, abs=1e-4)

"""Stretch 3's profile holds its body: the base's footprint below the upper body, the lift's
column (carriage, arm, wrist, mast, head) in the upper tier, measured on the URDF model."""

import numpy as np
import pytest

pytest.importorskip("stretch_urdf")
pytest.importorskip("mujoco")

from base_placement.core.footprint import Footprint, points_in_footprints  # noqa: E402
from base_placement.robots import load_robot  # noqa: E402
from base_placement.robots.stretch3 import body  # noqa: E402
from base_placement.robots.stretch3 import reach_model  # noqa: E402


@pytest.fixture(scope="module")
def robot():
    return reach_model.CheckRobot()


def inside(points_xy: np.ndarray, polygon) -> np.ndarray:
    """Which points (M, 2) lie in the polygon (base_link)."""
    shape = Footprint(polygon=polygon)
    return np.array([points_in_footprints(p[None], np.zeros((1, 2)), np.zeros(1), shape)[0] == 1
                     for p in points_xy])


def test_the_upper_tier_holds_the_lift_column_and_everything_stowed_above_its_bottom(robot):
    (bottom, polygon), = load_robot("stretch3").upper_body
    points = body.upper_points(bottom, robot)
    assert len(points) > 1000
    missed = points[~inside(points, polygon)]
    assert len(missed) == 0, missed[:5]


def test_the_base_fits_below_the_upper_body_and_the_tier_frees_the_corner_behind_the_arm(robot):
    (bottom, polygon), = load_robot("stretch3").upper_body
    parts = body.stowed_points(robot)
    assert parts["base_link"][:, 2].max() < bottom  # the base is all in the lower tier
    # the lifted parts' stowed tops (the carriage's) lie below the bottom too: the footprint holds them
    lifted = {robot.model.body(b).name for b in reach_model.subtree(robot.model, body.LIFTED)}
    assert max(parts[n][:, 2].max() for n in lifted if n in parts) < bottom
    # the base's rear corner on the arm's side (base_link x < -0.16, y < -0.02) is no upper body
    corner = np.array([[-0.2, -0.1], [-0.26, -0.18], [-0.17, -0.03]])
    assert not inside(corner, polygon).any()

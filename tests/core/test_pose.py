import math

import numpy as np
import pytest

from base_placement import Pose2D
from base_placement.core.errors import InvalidInputError
from base_placement.core.pose import wrap_angle


def test_pose_fields_are_floats_and_frozen():
    p = Pose2D(1, 2, 0.5)
    assert (p.x, p.y, p.yaw) == (1.0, 2.0, 0.5)
    assert isinstance(p.x, float)
    with pytest.raises(Exception):
        p.x = 3.0  # type: ignore[misc]


def test_distance_and_bearing():
    p = Pose2D(1.0, 1.0, 0.0)
    assert p.distance_to(Pose2D(4.0, 5.0)) == pytest.approx(5.0)
    assert p.distance_to(np.array([1.0, 3.0, 9.0])) == pytest.approx(2.0)
    assert p.bearing_to((1.0, 2.0)) == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_pose_is_rejected(bad):
    with pytest.raises(InvalidInputError, match="Pose2D.y"):
        Pose2D(0.0, bad, 0.0)


@pytest.mark.parametrize("angle, wrapped", [(0.0, 0.0), (3 * math.pi, -math.pi), (-3 * math.pi / 2, math.pi / 2)])
def test_wrap_angle(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped)

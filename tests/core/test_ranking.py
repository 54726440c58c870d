import numpy as np
import pytest

from base_placement import Pose2D, rank_candidates, travel_and_reach_cost

OBJ = np.array([0.0, 0.0, 0.8])


def test_paper_cost_is_travel_plus_reach_horizontal():
    c = Pose2D(0.6, 0.0, np.pi)
    robot = Pose2D(0.6, -2.0, 0.0)
    assert travel_and_reach_cost(c, OBJ, robot) == pytest.approx(2.0 + 0.6)


def test_rank_ascending_and_stable():
    a, b, c = Pose2D(0.5, 0, 0), Pose2D(-0.5, 0, 0), Pose2D(0, 0.5, 0)
    robot = Pose2D(2.0, 0.0, 0.0)
    assert rank_candidates([b, c, a], OBJ, robot) == [a, c, b]
    twin = Pose2D(0.0, -0.5, 0)  # same cost as c from a robot on the x axis
    assert rank_candidates([twin, c], OBJ, robot) == [twin, c]
    assert rank_candidates([], OBJ, robot) == []


def test_cost_is_pluggable():
    a, b = Pose2D(0.5, 0, 0), Pose2D(-0.7, 0, 0)
    robot = Pose2D(2.0, 0.0, 0.0)

    def reach_only(cand, obj, _robot):
        return -abs(cand.x - obj[0])  # prefer the farthest, to prove the cost is used

    assert rank_candidates([a, b], OBJ, robot, cost=reach_only) == [b, a]

"""Viewpoints: free, reachable, in sight of the place, the shortest drive first."""

import math

import numpy as np
import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.core.params import PlannerParams
from base_placement.core.pose import Pose2D
from base_placement.core.viewpoints import ViewpointParams, plan_viewpoints, sight_clear
from tests.core.grids import blocked_grid

PLACE = np.array([0.0, 0.0, 0.8])


def _grid(blocked=()):
    return blocked_grid(2.5, blocked)


def test_the_nearest_drive_comes_first_and_faces_the_place():
    views = plan_viewpoints(PLACE, _grid(), PlannerParams(), Pose2D(2.0, 0.0, 0.0), np.empty((0, 3)), 1.1)
    best = views[0]
    assert best.pose.x == pytest.approx(1.1) and best.pose.y == pytest.approx(0.0, abs=1e-9)
    assert abs(math.remainder(best.pose.yaw - math.pi, 2 * math.pi)) < 1e-9  # facing the place
    assert best.route == pytest.approx(0.9, abs=0.1) and best.distance == pytest.approx(1.1)
    assert len(views) == ViewpointParams().max_views
    assert [v.route for v in views] == sorted(v.route for v in views)


def test_a_wall_of_points_in_front_of_the_place_sends_the_robot_round_it():
    wall = np.array([[0.4, y, z] for y in np.arange(-0.3, 0.31, 0.01) for z in np.arange(0.6, 1.3, 0.02)])
    views = plan_viewpoints(PLACE, _grid(), PlannerParams(), Pose2D(2.0, 0.0, 0.0), wall, 1.1)
    assert views
    for v in views:  # none looks through the wall (it spans bearings within ~35 degrees of the start's)
        assert abs(math.atan2(v.pose.y, v.pose.x)) > math.radians(15)
    eyes = np.array([[1.1, 0.0], [0.0, 1.1]])
    assert sight_clear(wall, eyes, 1.1, PLACE, ViewpointParams()).tolist() == [False, True]


def test_occupied_cells_and_cells_without_room_to_turn_are_no_viewpoints():
    # the place's whole east side blocked: the robot must go round to the west
    grid = _grid([((0.5, -2.4), (2.4, 2.4))])
    views = plan_viewpoints(PLACE, grid, PlannerParams(), Pose2D(-2.0, 0.0, 0.0), np.empty((0, 3)), 1.1)
    assert views and all(v.pose.x < 0.5 - 0.25 for v in views)
    # a polygon base needs its circumscribed disc free to turn and leave
    params = PlannerParams(footprint=((0.3, 0.1), (0.3, -0.1), (-0.3, -0.1), (-0.3, 0.1)),
                           footprint_padding=0.0, robot_radius=0.1)
    corridor = _grid([((-2.4, 0.2), (2.4, 2.4)), ((-2.4, -2.4), (2.4, -0.2))])  # 40 cm wide, along x
    assert plan_viewpoints(PLACE, corridor, params, Pose2D(-2.0, 0.0, 0.0), np.empty((0, 3)), 1.1) == []


def test_nothing_reachable_gives_no_viewpoint():
    walled = _grid([((-2.0, -2.0), (-1.6, 2.0)), ((-2.0, 1.6), (2.0, 2.0)),
                    ((1.6, -2.0), (2.0, 2.0)), ((-2.0, -2.0), (2.0, -1.6))])
    assert plan_viewpoints(PLACE, walled, PlannerParams(), Pose2D(-2.3, -2.3, 0.0), np.empty((0, 3)), 1.1) == []


def test_bad_parameters_are_named():
    with pytest.raises(InvalidParameterError, match="distances"):
        ViewpointParams(distances=())
    with pytest.raises(InvalidParameterError, match="bearing_step"):
        ViewpointParams(bearing_step=0.0)
    with pytest.raises(InvalidParameterError, match="max_views"):
        ViewpointParams(max_views=0)
    with pytest.raises(InvalidParameterError, match="place"):
        plan_viewpoints(np.array([np.nan, 0, 0]), _grid(), PlannerParams(), Pose2D(0, 0, 0), np.empty((0, 3)), 1.0)

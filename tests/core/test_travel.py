"""Path lengths from one Dijkstra pass equal a reference search per goal; arrival and turn."""

import math

import numpy as np
import pytest
from skimage.graph import route_through_array

from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D
from base_placement.core.ranking import PathLengthCost, ReachAwareCost, travel_and_reach_cost
from base_placement.core.travel import distance_field, turn_at_goal


def _random_grid(seed: int, shape=(14, 17), resolution=0.1) -> OccupancyGrid:
    rng = np.random.default_rng(seed)
    data = np.where(rng.random(shape) < 0.25, 100, 0).astype(np.int8)
    return OccupancyGrid(data, resolution, (-0.3, 0.2))


@pytest.mark.parametrize("seed", range(6))
def test_one_pass_equals_a_reference_search_per_goal(seed):
    grid = _random_grid(seed)
    radius = 0.04  # below half a cell: inflation keeps exactly the free cells
    free = grid.free_cells(radius)
    rows, cols = np.nonzero(free)
    start = (rows[0], cols[0])
    field = distance_field(grid, grid.cell_to_world(np.array(start)), radius)
    cost = np.where(free, 1.0, np.inf)
    rng = np.random.default_rng(seed)
    for k in rng.choice(len(rows), size=min(25, len(rows)), replace=False):
        goal = (rows[k], cols[k])
        got = field.path_length(grid.cell_to_world(np.array(goal))[None, :])[0]
        try:
            _, ref = route_through_array(cost, start, goal, fully_connected=True, geometric=True)
        except ValueError:  # no route
            ref = math.inf
        if math.isinf(ref):
            assert math.isinf(got)
        else:
            assert got == pytest.approx(ref * grid.resolution, abs=1e-9)


def test_walls_make_the_path_longer_than_the_straight_line_and_arrival_follows_the_path():
    data = np.zeros((20, 20), np.int8)
    data[0:15, 10] = 100  # a wall with a gap at the top
    grid = OccupancyGrid(data, 0.1)
    field = distance_field(grid, np.array([0.55, 0.55]), 0.04)
    goal = np.array([[1.45, 0.55]])
    length = field.path_length(goal)[0]
    assert length > 2 * (1.5 - 0.55)  # around the wall's end, not through it
    # the path comes down the far side of the wall: it arrives heading roughly -y
    heading = field.arrival_heading(goal)[0]
    assert abs(math.sin(heading) + 1.0) < 0.3
    turn = turn_at_goal(field, [Pose2D(1.45, 0.55, math.pi / 2)])[0]
    assert turn == pytest.approx(math.pi, abs=0.8)


def test_start_in_an_inflated_cell_moves_to_the_nearest_free_cell():
    data = np.zeros((10, 10), np.int8)
    data[5, 5] = 100
    grid = OccupancyGrid(data, 0.1)
    field = distance_field(grid, np.array([0.52, 0.62]), 0.15)  # inside the inflation
    assert np.isfinite(field.path_length(np.array([[0.15, 0.15]]))[0])


def test_path_length_cost_and_reach_aware_cost():
    grid = OccupancyGrid(np.zeros((30, 30), np.int8), 0.1)
    robot = Pose2D(0.5, 0.5, 0.0)
    cost = PathLengthCost(grid, 0.04)
    near, far = Pose2D(1.0, 0.5, 0.0), Pose2D(2.5, 0.5, 0.0)
    obj = np.array([1.5, 1.5, 0.8])
    assert cost(near, obj, robot) == pytest.approx(0.5, abs=0.11)
    assert cost(near, obj, robot) < cost(far, obj, robot)
    # a turn at the goal costs TURN_WEIGHT per radian
    turned = Pose2D(1.0, 0.5, math.pi)
    assert cost(turned, obj, robot) - cost(near, obj, robot) == pytest.approx(cost.turn_weight * math.pi, abs=0.1)
    # with equal travel, the larger reach margin wins; margins above the target do not count
    a, b = Pose2D(1.0, 1.0, 0.0), Pose2D(2.0, 2.0, 0.0)
    reach = ReachAwareCost({a: 0.01, b: 0.08}, travel=lambda c, o, r: 1.0)
    assert reach(b, obj, robot) < reach(a, obj, robot)
    assert reach(b, obj, robot) == 1.0
    assert ReachAwareCost({}).travel is travel_and_reach_cost

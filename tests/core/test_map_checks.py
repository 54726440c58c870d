"""The planner's map checks for each kind of map: a navigation costmap's cells below inscribed."""

import math

import numpy as np

from base_placement import OccupancyGrid, PlannerParams, Pose2D, plan_placements
from base_placement.core.map_checks import costmap_free, route_field, routes_from


def costmap():
    """4 x 4 m at 0.05 m: lethal walls, a lethal table footprint inflated as Nav2 does (99 within
    0.25 m of it, a decaying cost beyond), a strip of unknown cells."""
    n = 80
    data = np.zeros((n, n), np.int8)
    rows, cols = np.indices(data.shape)
    centre = (np.stack([cols, rows], axis=-1) + 0.5) * 0.05 - 2.0
    table = (np.abs(centre[..., 0]) <= 0.4) & (np.abs(centre[..., 1]) <= 0.2)
    dist = np.hypot(np.maximum(np.abs(centre[..., 0]) - 0.4, 0), np.maximum(np.abs(centre[..., 1]) - 0.2, 0))
    data[:] = np.clip(98 * np.exp(-3.0 * (dist - 0.25)), 0, 98).astype(np.int8)
    data[dist <= 0.25] = 99
    data[table] = 100
    data[:, :3] = data[:, -3:] = data[:3, :] = data[-3:, :] = 100
    data[60:64, 10:70] = -1
    return OccupancyGrid(data, 0.05, (-2.0, -2.0))


def test_costmap_cells_below_inscribed_and_known_only():
    grid = costmap()
    xy = np.array([[0.0, 0.0], [0.0, 0.44], [0.0, 0.47], [0.0, 1.1], [1.0, -1.0], [5.0, 0.0]])
    # the table (lethal), its inscribed ring (99), just beyond it, unknown, free, outside the map
    assert costmap_free(grid, xy).tolist() == [False, False, True, False, True, False]


def test_costmap_kind_plans_on_the_costmap_and_routes_around_its_inscribed_cells():
    grid = costmap()
    obj = np.array([0.0, 0.0, 0.79])
    top = np.column_stack([np.random.default_rng(0).uniform([-0.4, -0.2], [0.4, 0.2], (500, 2)), np.full(500, 0.74)])
    params = PlannerParams(map_kind="costmap", strategy="reach")
    plan = plan_placements(object_position=obj, object_size=(0.05, 0.1), cloud=top, grid=grid, params=params,
                           start=Pose2D(1.5, -1.5, 0.0))
    assert plan.candidates
    for cand in plan.candidates:
        assert costmap_free(grid, np.array([[cand.x, cand.y]]))[0]
    for d in plan.directions:
        for t in d.tries:
            free = costmap_free(grid, np.array([[t.x, t.y]]))[0]
            assert ("map" in t.reasons) >= (not free)
    field = route_field(grid, np.array([1.5, -1.5]), params)
    assert math.isfinite(field.path_length(np.array([[0.0, -0.5]]))[0])  # beside the table
    assert not math.isfinite(field.path_length(np.array([[0.0, 0.0]]))[0])  # on it


def _rooms(seed: int, turned: float = 0.0) -> OccupancyGrid:
    """A 3 x 3 m map of random walls and blobs, some unknown cells: several closed pockets."""
    rng = np.random.default_rng(seed)
    data = np.where(rng.random((60, 60)) < 0.04, 100, 0).astype(np.int8)
    data[rng.integers(0, 60, 3), :] = 100
    data[:, rng.integers(0, 60, 3)] = 100
    data[rng.integers(0, 60, 40), rng.integers(0, 60, 40)] = -1
    return OccupancyGrid(data, 0.05, (-1.5, -1.5), origin_yaw=turned)


def test_routes_reach_exactly_the_goals_the_navigations_distance_field_reaches():
    # the labelled regions against one Dijkstra pass per start: starts in free cells, in inflated
    # cells beside a wall (moved to the nearest free cell), goals in free, snapped and far cells
    for seed, turned, kind, unknown_free in ((0, 0.0, "occupancy", False), (1, 0.7, "occupancy", True),
                                              (2, 0.0, "costmap", False), (3, -2.0, "occupancy", False)):
        grid = _rooms(seed, turned)
        params = PlannerParams(map_kind=kind, unknown_is_free=unknown_free, footprint_padding=0.0, robot_radius=0.12)
        rng = np.random.default_rng(seed)
        centre = grid.corners().mean(axis=0)
        goals = centre + rng.uniform(-1.7, 1.7, (400, 2))
        reached = 0
        for start in centre + rng.uniform(-1.4, 1.4, (6, 2)):
            want = np.isfinite(route_field(grid, start, params).path_length(goals))
            got = routes_from(grid, start, params).reachable(goals)
            assert got.tolist() == want.tolist()
            reached += int(want.sum())
        assert 0 < reached < 6 * len(goals)  # both kinds of goal were looked at


def test_routes_keep_one_labelling_per_map_and_settings():
    grid = _rooms(4)
    params = PlannerParams()
    first = routes_from(grid, np.zeros(2), params).regions
    assert routes_from(grid, np.array([0.5, 0.5]), params).regions is first
    other = routes_from(grid, np.zeros(2), PlannerParams(footprint_padding=0.1)).regions
    assert other is not first and not np.array_equal(other.free, first.free)

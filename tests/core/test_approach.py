"""Straight-in approaches against a march written out pose by pose."""

import math

import numpy as np
import pytest

from base_placement.core.approach import APPROACH_MAX, APPROACH_STEP, straight_in
from base_placement.core.footprint import Footprint, polygons_free
from base_placement.core.planner import plan_placements
from tests.core.grids import blocked_grid

BOX = Footprint(polygon=((0.07, 0.17), (0.07, -0.19), (-0.28, -0.19), (-0.28, 0.17)), padding=0.03)


def _grid(blocked):
    return blocked_grid(2.0, blocked)


def _march(grid, x, y, yaw):
    """The nearest place to turn, pose by pose: (run, reverse) or None."""
    best = None
    for sign in (-1.0, 1.0):
        for k in range(int(round(APPROACH_MAX / APPROACH_STEP)) + 1):
            run = k * APPROACH_STEP
            p = np.array([[x + sign * run * math.cos(yaw), y + sign * run * math.sin(yaw)]])
            if not polygons_free(grid, p, np.array([yaw]), BOX)[0]:
                break
            if grid.discs_free(p, BOX.circumscribed_radius())[0]:
                if best is None or run < best[0]:
                    best = (run, sign > 0)
                break
    return best


def test_straight_in_agrees_with_the_march_in_a_narrow_bay():
    # a bay 60 cm wide, open to the east: the base turns only outside it
    grid = _grid([((-2.0, 0.3), (1.0, 2.0)), ((-2.0, -2.0), (1.0, -0.3)), ((-2.0, -0.3), (-1.0, 0.3))])
    rng = np.random.default_rng(3)
    xy = np.column_stack([rng.uniform(-1.0, 1.5, 60), rng.uniform(-0.15, 0.15, 60)])
    yaw = rng.choice([0.0, math.pi, math.pi / 2, 0.3], 60)
    got = straight_in(grid, xy, yaw, BOX)
    for i in range(len(xy)):
        want = _march(grid, xy[i, 0], xy[i, 1], yaw[i])
        assert got.found[i] == (want is not None)
        if want is not None:
            assert got.run[i] == pytest.approx(want[0]) and got.reverse[i] == want[1]
    # facing along the bay parks (turn outside it); square to it does not
    along = straight_in(grid, np.array([[0.0, 0.0]]), np.array([0.0]), BOX)
    across = straight_in(grid, np.array([[0.0, 0.0]]), np.array([math.pi / 2]), BOX)
    assert along.found[0] and not across.found[0]


def test_a_differential_plan_offers_only_stand_points_it_can_park_at():
    from base_placement.synthetic import dining_scene, scene_cloud, scene_grid
    from base_placement.robots import load_reach_model, load_robot

    profile = load_robot("stretch3")
    scene = dining_scene(seed=1)
    grid, cloud = scene_grid(scene), scene_cloud(scene)
    params = profile.planner_params()
    assert params.drive == "differential"
    plan = plan_placements(object_position=scene.object_position, object_size=scene.object_size, cloud=cloud,
                           grid=grid, params=params, reach_map=load_reach_model(profile))
    assert plan.candidates
    xy = np.array([[c.x, c.y] for c in plan.candidates])
    assert straight_in(grid, xy, np.array([c.yaw for c in plan.candidates]), params.base_footprint).found.all()

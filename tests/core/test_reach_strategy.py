"""The ``reach`` strategy's plan against straightforward references on small inputs: the disc
check's trimmed windows, the near cloud, the round base's body discs, and the tries built from
whole arrays."""

import math

import numpy as np
import pytest

from base_placement import OccupancyGrid
from base_placement.benchmark.reference import reference_disc_free
from base_placement.core import planner, reach_strategy
from base_placement.core.polar import relative_columns
from base_placement.core.params import PlannerParams
from base_placement.core.reachability import shipped_map
from base_placement.synthetic import dining_scene, scene_cloud, scene_grid


@pytest.mark.parametrize("yaw", [0.0, 0.3])
def test_discs_free_on_the_rims_of_blocked_cells_matches_the_reference(yaw):
    # discs whose edge passes within 1e-9 m of a blocked cell's centre, the query anywhere in
    # its cell (corners too): the trimmed window must still hold that centre
    rng = np.random.default_rng(3)
    data = np.zeros((40, 40), np.int8)
    data[rng.integers(5, 35, 25), rng.integers(5, 35, 25)] = 100
    grid = OccupancyGrid(data, 0.05, (-1.0, -1.0), origin_yaw=yaw)
    rows, cols = np.nonzero(data)
    centres = grid.cell_to_world(np.stack([rows, cols], axis=1))
    for radius in (0.12, 0.27, 0.05):
        theta = rng.uniform(0.0, 2.0 * math.pi, (len(centres), 8))
        for shrink in (1.0 - 1e-9, 1.0 + 1e-9):
            ring = radius * shrink * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
            xy = (centres[:, None, :] + ring).reshape(-1, 2)
            got = grid.discs_free(xy, radius)
            d = centres[None, :, :] - xy[:, None, :]  # every blocked centre measured
            near = (np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]) <= radius).any(axis=1)
            assert np.array_equal(got, grid._discs_inside(xy, radius) & ~near)
            if yaw == 0.0:
                assert got.tolist() == [reference_disc_free(grid, x, y, radius, False) for x, y in xy]
            if shrink < 1.0:
                assert not got.any()  # each disc holds its own blocked centre


def _records(plan):
    return [(d.angle, d.kept, d.edge, d.tries) for d in plan.directions]


@pytest.mark.parametrize("seed", [0, 4])
def test_the_near_cloud_gives_the_plan_of_the_whole_cloud(seed):
    # points everywhere around the object (on, inside and just past the near radius, every
    # height): the reach plan from the near cloud equals the one that checks the whole cloud
    scene = dining_scene(seed=seed, width=160, height=120)
    grid = scene_grid(scene)
    params = PlannerParams(strategy="reach")
    model = shipped_map("hsr")
    pos = np.asarray(scene.object_position, float)
    width, height = scene.object_size
    dists = reach_strategy.reach_distances(model, pos[2] - height / 2.0, height, params.reach_step)
    radius = reach_strategy.near_radius(model, dists, params)
    rng = np.random.default_rng(seed)
    bearing = rng.uniform(0.0, 2.0 * math.pi, 6000)
    rho = np.concatenate([rng.uniform(0.0, radius + 0.3, 4000), radius + rng.uniform(-1e-6, 1e-6, 2000)])
    extra = np.column_stack([pos[0] + rho * np.cos(bearing), pos[1] + rho * np.sin(bearing),
                             rng.uniform(0.0, 2.0, 6000)])
    cloud = np.vstack([scene_cloud(scene), extra, [[np.nan, 0.0, 1.0]]])
    plan = planner.plan_placements(object_position=pos, object_size=(width, height), cloud=cloud,
                                   grid=grid, params=params, reach_map=model)
    angles = [d.angle for d in plan.directions]  # (the refined ones when the first pass found none)
    tried = np.array([t.distance for t in plan.directions[0].tries])  # (the model's own when those found none)
    whole = reach_strategy.plan_reach_along(angles, pos, width, height, cloud[:-1], 1,
                                      plan.own_radius, grid, params, model, dists=tried)
    assert _records(plan) == _records(whole)
    assert any(t.body_points for d in plan.directions for t in d.tries)


def test_near_cloud_keeps_exactly_the_points_above_the_floor_within_the_radius():
    rng = np.random.default_rng(1)
    pos = np.array([0.3, -0.2, 0.8])
    cloud = np.column_stack([rng.uniform(-1.5, 2.0, 5000), rng.uniform(-2.0, 1.5, 5000),
                             rng.uniform(-0.1, 2.0, 5000)])
    near, (z, dx, dy, rho2) = reach_strategy.near_cloud(cloud, pos, 0.9, 0.05)
    d = np.hypot(cloud[:, 0] - pos[0], cloud[:, 1] - pos[1])
    expected = cloud[(d <= 0.9) & (cloud[:, 2] > 0.05)]
    assert np.array_equal(near, expected)
    for got, want in zip((z, dx, dy, rho2), relative_columns(expected, pos)):
        assert np.array_equal(got, want)
    assert z.flags.c_contiguous


def test_body_discs_find_the_points_on_the_nearest_discs_tangents_at_any_bearing():
    # the point where a tangent from the object touches the nearest disc (the widest bearing
    # any disc point has from its direction), just inside it, for directions turned by any angle
    rng = np.random.default_rng(5)
    params = PlannerParams(strategy="reach")
    r = params.robot_radius
    pos = np.array([0.2, 0.1, 0.79])
    dists = 0.46 + 0.02 * np.arange(14)
    reach = math.asin(r / dists[0]) * (1.0 - 1e-9)
    foot = math.sqrt(dists[0] ** 2 - r * r)
    for turn in rng.uniform(0.0, 2.0 * math.pi, 12):
        angles = np.mod(np.array(params.direction_angles()) + turn, 2.0 * math.pi)
        cos_a, sin_a = np.cos(angles), np.sin(angles)
        side = np.concatenate([angles - reach, angles + reach])
        cloud = np.column_stack([pos[0] + foot * np.cos(side), pos[1] + foot * np.sin(side), np.full(len(side), 0.7)])
        got = reach_strategy.count_body_discs(cloud, pos, cos_a, sin_a, dists, params, relative_columns(cloud, pos))
        z, dx, dy, _ = relative_columns(cloud, pos)
        for i in range(len(angles)):
            t = dy * cos_a[i] - dx * sin_a[i]
            s = dx * cos_a[i] + dy * sin_a[i]
            half = np.sqrt(np.maximum(r * r - t * t, 0.0))
            inside = (np.abs(t) <= r) & (s - half <= dists[:, None]) & (dists[:, None] <= s + half)
            assert got[i].tolist() == inside.sum(axis=1).tolist()
        assert got[:, 0].min() >= 2  # each direction's own two tangent points


def test_body_chords_kept_between_passes_count_as_fresh_ones():
    """One plan's BodyChords, made for its widest distances and asked again for the same and
    for other directions and distances (the refined and the window passes), counts exactly what
    a body check made for each pass alone counts."""
    rng = np.random.default_rng(11)
    params = PlannerParams(strategy="reach")
    pos = np.array([0.1, -0.2, 0.79])
    ring = rng.uniform(0.0, 2.0 * math.pi, 4000)
    rho = rng.uniform(0.1, 1.1, 4000)
    cloud = np.column_stack([pos[0] + rho * np.cos(ring), pos[1] + rho * np.sin(ring), rng.uniform(0.0, 1.6, 4000)])
    columns = relative_columns(cloud, pos)
    coarse, fine = 0.46 + 0.02 * np.arange(14), np.round(np.arange(0.46, 0.7451, 0.01), 3)
    chords = reach_strategy.BodyChords(columns, params, 0.46, float(fine[-1]))
    for step, dists in ((2 * math.pi / 14, coarse), (math.radians(10), coarse), (math.radians(10), fine)):
        angles = np.array(params.direction_angles(step))
        cos_a = np.array([math.cos(a) for a in angles])
        sin_a = np.array([math.sin(a) for a in angles])
        fresh = reach_strategy.count_body_discs(cloud, pos, cos_a, sin_a, dists, params, columns)
        assert np.array_equal(chords.body_counts(cos_a, sin_a, dists), fresh) and fresh.sum() > 0

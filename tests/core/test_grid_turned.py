"""Turned maps (an origin with a yaw, as map_server and Nav2 place them): the grid's geometry
against a hand-turned map, and the planner on a turned scene against the same scene unturned."""

import math

import numpy as np
import pytest

from base_placement import OccupancyGrid, PlannerParams, plan_placements
from base_placement.core.footprint import Footprint, polygons_free


def test_hand_turned_grid_places_its_cells_by_the_origin_pose():
    # 2 rows x 3 columns, 1 m cells, turned by +90 degrees about (10, 20): columns run along +y
    g = OccupancyGrid(np.array([[0, 100, 0], [0, 0, -1]], np.int8), 1.0, (10.0, 20.0), origin_yaw=math.pi / 2)
    assert g.cell_to_world(np.array([0, 0])).tolist() == pytest.approx([9.5, 20.5])
    assert g.cell_to_world(np.array([0, 1])).tolist() == pytest.approx([9.5, 21.5])  # the blocked cell
    assert g.cell_to_world(np.array([1, 2])).tolist() == pytest.approx([8.5, 22.5])
    assert g.world_to_cell(np.array([[9.9, 21.2], [8.1, 22.9]])).tolist() == [[0, 1], [1, 2]]
    assert g.contains(np.array([[9.5, 20.5], [10.5, 20.5], [8.01, 22.99], [7.9, 21.0]])).tolist() == [
        True, False, True, False]
    assert g.extent == pytest.approx((8.0, 10.0, 20.0, 23.0))
    assert g.free_cells(0.4).tolist() == [[True, False, True], [True, True, False]]
    # 3 x 3 cells, the middle one blocked at (8.5, 21.5): discs are measured in the turned frame
    g = OccupancyGrid(np.array([[0, 0, 0], [0, 100, 0], [0, 0, 0]], np.int8), 1.0, (10.0, 20.0),
                      origin_yaw=math.pi / 2)
    assert g.cell_to_world(np.array([1, 1])).tolist() == pytest.approx([8.5, 21.5])
    assert g.discs_free(np.array([[8.5, 21.0]]), np.float64(0.4)).tolist() == [True]
    assert g.discs_free(np.array([[8.5, 21.0]]), 0.6).tolist() == [False]  # reaches the blocked centre
    assert g.discs_free(np.array([[8.5, 20.5]]), 0.45).tolist() == [True]
    assert g.discs_free(np.array([[8.5, 20.5]]), 0.55).tolist() == [False]  # leaves the map
    assert g.with_threshold(100).blocked().tolist() == [[False] * 3, [False, True, False], [False] * 3]
    assert g.with_threshold(100).origin_yaw == g.origin_yaw


def room(seed: int = 0):
    """A 6 x 6 m room with walls, a table (in the map) and its top in the cloud, an object on it."""
    rng = np.random.default_rng(seed)
    data = np.zeros((120, 120), np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    data[55:66, 50:75] = 100  # the table's footprint, 0.55 x 1.25 m
    origin = np.array([-3.0, -3.0])
    xs, ys = np.meshgrid(np.arange(-0.5, 0.75, 0.02), np.arange(-0.25, 0.3, 0.02))
    top = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, 0.74)])
    clutter = rng.uniform([-0.4, -0.2, 0.74], [0.6, 0.25, 0.9], size=(60, 3))
    chair = rng.uniform([0.9, 0.7, 0.05], [1.3, 1.1, 0.9], size=(200, 3))
    for r, q in ((chair[:, :2] - origin) / 0.05).astype(int)[:, ::-1]:
        data[r, q] = 100
    return data, origin, np.vstack([top, clutter, chair]), np.array([0.05, 0.05, 0.79])


def turn(points: np.ndarray, theta: float, pivot: np.ndarray) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    p = np.array(points, float)
    d = p[..., :2] - pivot
    p[..., 0], p[..., 1] = pivot[0] + c * d[..., 0] - s * d[..., 1], pivot[1] + s * d[..., 0] + c * d[..., 1]
    return p


@pytest.mark.parametrize("k", [1, 3, -2])
@pytest.mark.parametrize("footprint", [None, ((0.048, 0.171), (0.048, -0.170), (-0.276, -0.170), (-0.276, 0.171))])
def test_the_planner_on_a_turned_scene_gives_the_same_stand_points_turned(k, footprint):
    step = math.pi / 6
    theta, pivot = k * step, np.array([0.7, -1.3])
    data, origin, cloud, obj = room()
    params = PlannerParams(strategy="paper", angle_step=step, footprint=footprint, d_min=0.5, d_max=0.9,
                           arm_direction=0.0 if footprint is None else -math.pi / 2)
    flat = plan_placements(object_position=obj, object_size=(0.05, 0.1), cloud=cloud,
                           grid=OccupancyGrid(data, 0.05, tuple(origin)), params=params)
    turned_grid = OccupancyGrid(data, 0.05, tuple(turn(origin, theta, pivot)), origin_yaw=theta)
    turned = plan_placements(object_position=turn(obj, theta, pivot), object_size=(0.05, 0.1),
                             cloud=turn(cloud, theta, pivot), grid=turned_grid, params=params)
    assert flat.candidates and len(turned.candidates) == len(flat.candidates)
    expected = {(round(p[0], 6), round(p[1], 6), round(math.cos(c.yaw + theta), 6), round(math.sin(c.yaw + theta), 6))
                for c in flat.candidates for p in [turn(np.array([c.x, c.y]), theta, pivot)]}
    got = {(round(c.x, 6), round(c.y, 6), round(math.cos(c.yaw), 6), round(math.sin(c.yaw), 6))
           for c in turned.candidates}
    assert got == expected
    tries = sorted(len(d.tries) for d in flat.directions), sorted(len(d.tries) for d in turned.directions)
    assert tries[0] == tries[1]


def test_polygon_check_on_a_turned_map_equals_the_unturned_one():
    rng = np.random.default_rng(3)
    data = (rng.random((60, 80)) < 0.03).astype(np.int8) * 100
    flat = OccupancyGrid(data, 0.05, (0.0, 0.0))
    theta, pivot = 0.7, np.array([1.0, 1.0])
    turned = OccupancyGrid(data, 0.05, tuple(turn(np.zeros(2), theta, pivot)), origin_yaw=theta)
    fp = Footprint(polygon=((0.048, 0.171), (0.048, -0.170), (-0.276, -0.170), (-0.276, 0.171)), padding=0.02)
    xy = rng.uniform([0.0, 0.0], [4.0, 3.0], size=(400, 2))
    yaw = rng.uniform(-math.pi, math.pi, 400)
    a = polygons_free(flat, xy, yaw, fp)
    b = polygons_free(turned, turn(xy, theta, pivot), yaw + theta, fp)
    assert a.any() and (~a).any() and np.array_equal(a, b)

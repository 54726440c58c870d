"""Points in turned polygons counted with point cells agree with the per-point test on every pair."""

import math

import numpy as np
import pytest

from base_placement.core.footprint import ON_EDGE, Footprint, _in_polygon, points_in_footprints
from base_placement.core.polygon_counts import polygon_counts

L_SHAPE = ((0.07, 0.171), (0.07, -0.195), (-0.152, -0.195), (-0.152, -0.01), (-0.268, -0.01), (-0.268, 0.171))
TRIANGLE = ((0.3, 0.0), (-0.1, 0.2), (-0.1, -0.2))
NOTCHED = ((0.2, 0.2), (0.0, 0.05), (-0.2, 0.2), (-0.2, -0.2), (0.2, -0.2))


def brute_force(points, xy, yaw, polygon):
    """Every (pose, point) pair taken into the pose's frame and tested."""
    outline = np.array(polygon)
    out = []
    for (x, y), a in zip(xy, yaw):
        dx, dy = points[:, 0] - x, points[:, 1] - y
        c, s = math.cos(a), math.sin(a)
        out.append(int(_in_polygon(c * dx + s * dy, c * dy - s * dx, outline).sum()))
    return np.array(out)


def turned(polygon, x, y, a):
    """A polygon's vertices and edge midpoints turned to the pose (x, y, a), map frame."""
    v = np.array(polygon)
    v = np.vstack([v, (v + np.roll(v, -1, axis=0)) / 2.0])
    c, s = math.cos(a), math.sin(a)
    return np.column_stack([x + c * v[:, 0] - s * v[:, 1], y + s * v[:, 0] + c * v[:, 1]])


@pytest.mark.parametrize("polygon", [L_SHAPE, TRIANGLE, NOTCHED])
@pytest.mark.parametrize("seed", range(3))
def test_cell_counts_are_the_per_point_counts(polygon, seed):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-0.5, 0.5, size=(40, 2))
    yaw = rng.uniform(-math.pi, math.pi, 40)
    dense = rng.uniform(-0.9, 0.9, size=(6000, 2))
    lattice = np.stack(np.meshgrid(np.arange(-0.8, 0.8, 0.02), np.arange(-0.8, 0.8, 0.02)), -1).reshape(-1, 2)
    on_outline = np.vstack([turned(polygon, x, y, a) for (x, y), a in zip(xy[:10], yaw[:10])])
    near = on_outline + rng.choice([-1.0, 1.0], size=on_outline.shape) * 0.5 * ON_EDGE
    points = np.vstack([dense, lattice, on_outline, near, dense[:50]])  # repeats too
    expected = brute_force(points, xy, yaw, polygon)
    got = polygon_counts(points, xy, yaw, np.array(polygon), 0.02, _in_polygon)
    assert np.array_equal(got, expected)
    assert np.array_equal(points_in_footprints(points, xy, yaw, Footprint(polygon=polygon)), expected)
    assert expected[:10].min() >= len(polygon)  # the outline's own points count


def test_far_poses_count_nothing_and_a_cloud_in_one_cell_counts_whole():
    points = np.full((30, 2), 0.001)
    xy = np.array([[0.0, 0.0], [5.0, 5.0], [-0.3, 0.0]])
    got = polygon_counts(points, xy, np.zeros(3), np.array(TRIANGLE), 0.02, _in_polygon)
    assert got.tolist() == [30, 0, 0]

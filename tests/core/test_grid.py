import numpy as np
import pytest

from base_placement import OccupancyGrid
from base_placement.benchmark.reference import reference_disc_free
from base_placement.core.errors import MapError


def make_grid():
    data = np.zeros((40, 60), np.int8)  # 2 m x 3 m at 5 cm
    data[10, 20] = 100
    data[30:, :5] = -1
    return OccupancyGrid(data, 0.05, (-1.0, -0.5))


def test_world_cell_round_trip():
    g = make_grid()
    cells = np.array([[0, 0], [10, 20], [39, 59]])
    centres = g.cell_to_world(cells)
    assert np.allclose(centres[0], [-1.0 + 0.025, -0.5 + 0.025])
    assert np.array_equal(g.world_to_cell(centres), cells)
    # row grows with y, column with x (nav_msgs row-major from the origin)
    assert np.array_equal(g.world_to_cell([[-1.0 + 0.07, -0.5 + 0.51]]), [[10, 1]])


def test_contains_and_extent():
    g = make_grid()
    assert g.extent == pytest.approx((-1.0, 2.0, -0.5, 1.5))
    assert g.contains([[0.0, 0.0], [2.0, 0.0], [-1.0, -0.5]]).tolist() == [True, False, True]


def test_disc_free_rules():
    g = make_grid()
    obstacle = g.cell_to_world(np.array([10, 20]))
    r = 0.2
    assert not g.discs_free([obstacle + [0.19, 0.0]], r)[0]      # centre within r
    assert g.discs_free([obstacle + [0.21, 0.0]], r)[0]
    assert not g.discs_free([[-0.9, 0.5]], r)[0]                   # leaves the map (x_min = -1)
    unknown_centre = g.cell_to_world(np.array([32, 2]))
    assert not g.discs_free([unknown_centre + [0.3, 0]], 0.25)[0]  # unknown counts as occupied
    assert g.discs_free([unknown_centre + [0.3, 0]], 0.25, unknown_is_free=True)[0]


def test_discs_free_matches_reference_and_free_cells(rng):
    data = rng.choice(np.array([0, 0, 0, 0, 0, 0, 100, -1], np.int8), size=(30, 25))
    g = OccupancyGrid(data, 0.1, (0.3, -1.2))
    x_min, x_max, y_min, y_max = g.extent
    pts = np.column_stack([rng.uniform(x_min - 0.2, x_max + 0.2, 300),
                           rng.uniform(y_min - 0.2, y_max + 0.2, 300)])
    for unknown_is_free in (False, True):
        fast = g.discs_free(pts, 0.17, unknown_is_free)
        slow = [reference_disc_free(g, x, y, 0.17, unknown_is_free) for x, y in pts]
        assert fast.tolist() == slow
        rows, cols = np.indices(data.shape)
        centres = g.cell_to_world(np.stack([rows, cols], -1)).reshape(-1, 2)
        assert np.array_equal(g.free_cells(0.17, unknown_is_free).ravel(),
                              g.discs_free(centres, 0.17, unknown_is_free))


def test_occupied_threshold():
    data = np.full((10, 10), 49, np.int8)
    data[5, 5] = 50
    g = OccupancyGrid(data, 0.1)
    assert g.blocked().sum() == 1


@pytest.mark.parametrize("data, res, msg", [
    (np.zeros((0, 3), np.int8), 0.05, "non-empty 2D"),
    (np.zeros((3, 3), float), 0.05, "integers"),
    (np.full((3, 3), 101, np.int16), 0.05, "-1 .unknown. or 0..100"),
    (np.zeros((3, 3), np.int8), 0.0, "resolution"),
])
def test_bad_grids(data, res, msg):
    with pytest.raises(MapError, match=msg):
        OccupancyGrid(data, res)


def test_discs_free_on_a_window_agrees_with_the_whole_map(rng):
    data = np.where(rng.random((300, 300)) < 0.05, 100, 0).astype(np.int8)
    data[rng.random((300, 300)) < 0.02] = -1
    grid = OccupancyGrid(data, 0.05, (-7.5, -7.5))
    xy = rng.uniform(-1.0, 1.0, size=(500, 2))  # a small part of the map: the windowed path
    for r, unknown in ((0.22, False), (0.05, True), (0.6, False)):
        x_min, x_max, y_min, y_max = grid.extent
        inside = ((xy[:, 0] - r >= x_min) & (xy[:, 0] + r <= x_max)
                  & (xy[:, 1] - r >= y_min) & (xy[:, 1] + r <= y_max))
        expected = inside & (grid.clearance(xy, unknown) > r)
        assert np.array_equal(grid.discs_free(xy, r, unknown), expected)


def test_discs_free_on_a_sparse_map_skips_empty_windows_and_agrees_with_the_clearance(rng):
    # a few obstacles: most discs' windows hold no blocked cell (counted, not measured)
    data = np.zeros((120, 100), np.int8)
    data[rng.integers(0, 120, 12), rng.integers(0, 100, 12)] = 100
    data[rng.integers(0, 120, 6), rng.integers(0, 100, 6)] = -1
    for yaw in (0.0, 0.4):
        grid = OccupancyGrid(data, 0.05, (-2.5, -3.0), origin_yaw=yaw)
        xy = grid.corners().mean(axis=0) + rng.uniform(-3.5, 3.5, size=(3000, 2))
        for r, unknown in ((0.25, False), (0.05, True), (0.6, False)):
            expected = grid._discs_inside(xy, r) & (grid.clearance(xy, unknown) > r)
            got = grid.discs_free(xy, r, unknown)
            assert np.array_equal(got, expected)
            assert 0 < got.sum() < grid.contains(xy).sum()  # blocked discs and free ones

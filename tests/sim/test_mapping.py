"""Laser-style occupancy grids: legs and walls occupied, the area under the table top free,
chairs' legs present only when there are chairs, unknown beyond the walls, the overhead layer,
and a map_server round trip."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D
from base_placement.sim.mapping import occupancy_grid, overhead_grid
from base_placement.sim.scene import CHAIR_SLOTS, Table, default_scene
from base_placement.sim.world import build_world


def _value(grid: OccupancyGrid, x: float, y: float) -> int:
    r, c = grid.world_to_cell(np.array([x, y]))
    return int(grid.data[r, c])


@pytest.fixture(scope="module")
def grid() -> OccupancyGrid:
    return occupancy_grid(default_scene(clutter=3, seed=1))


def test_grid_covers_the_room_with_nav_msgs_values(grid: OccupancyGrid) -> None:
    assert grid.resolution == pytest.approx(0.05)
    x0, x1, y0, y1 = grid.extent
    assert x0 <= -2.6 and x1 >= 2.6 and y0 <= -3.1 and y1 >= 3.1
    assert set(np.unique(grid.data)) == {-1, 0, 100}
    assert _value(grid, -2.68, 0.0) == -1 and _value(grid, 0.0, 3.18) == -1  # beyond the walls


def test_walls_and_table_legs_are_occupied(grid: OccupancyGrid) -> None:
    for x, y in [(2.55, 0.0), (-2.55, 1.0), (0.3, 3.05), (-1.0, -3.05)]:
        assert _value(grid, x, y) == 100, (x, y)
    for x, y in Table().leg_centres():
        assert _value(grid, x, y) == 100
    # Just inside the walls is free.
    assert _value(grid, 2.45, 0.0) == 0 and _value(grid, 0.0, -2.95) == 0


def test_under_the_table_top_is_free_and_objects_on_it_are_not_mapped(grid: OccupancyGrid) -> None:
    x0, x1, y0, y1 = Table().bounds
    r0, c0 = grid.world_to_cell(np.array([x0 + 0.12, y0 + 0.12]))
    r1, c1 = grid.world_to_cell(np.array([x1 - 0.12, y1 - 0.12]))
    assert (grid.data[r0:r1 + 1, c0:c1 + 1] == 0).all()
    # Only 4 legs inside the table's footprint: 4 small blobs of at most a few cells each.
    ra, ca = grid.world_to_cell(np.array([x0, y0]))
    rb, cb = grid.world_to_cell(np.array([x1, y1]))
    assert 4 <= (grid.data[ra:rb + 1, ca:cb + 1] == 100).sum() <= 16


def test_chair_legs_appear_only_with_chairs(grid: OccupancyGrid) -> None:
    with_chair = occupancy_grid(default_scene(chairs=("east_south",)))
    added = (with_chair.data == 100) & (grid.data != 100)
    rows, cols = np.nonzero(added)
    xy = with_chair.cell_to_world(np.stack([rows, cols], axis=1))
    cx, cy, _ = CHAIR_SLOTS["east_south"]
    assert len(xy) >= 4
    assert np.all(np.abs(xy - [cx, cy]) <= 0.25)  # every new cell is under that chair
    # Four separate leg blobs; the seat (0.41-0.45 m, above the laser) is not mapped.
    assert _value(with_chair, cx, cy) == 0
    from scipy import ndimage

    _, n = ndimage.label(added, structure=np.ones((3, 3)))
    assert n == 4


def test_world_grid_ignores_the_robot_and_matches_the_scene() -> None:
    scene = default_scene()
    world = build_world(scene, robot_start=Pose2D(1.5, -1.5, 0.0))
    a, b = occupancy_grid(world), occupancy_grid(scene)
    assert np.array_equal(a.data, b.data)
    assert _value(a, 1.5, -1.5) == 0


def test_overhead_layer_holds_the_table_top_and_chair_seats() -> None:
    scene = default_scene(chairs=("east_south",))
    over = overhead_grid(scene)
    assert _value(over, 0.0, 0.0) == 100 and _value(over, 0.35, 0.85) == 100
    assert _value(over, *CHAIR_SLOTS["east_south"][:2]) == 100
    assert _value(over, 0.0, -1.5) == 0
    like = occupancy_grid(scene, resolution=0.1)
    same = overhead_grid(scene, like=like)
    assert same.data.shape == like.data.shape and same.origin == like.origin


def test_resolution_and_laser_height_are_validated() -> None:
    fine = occupancy_grid(default_scene(), resolution=0.025)
    assert fine.resolution == pytest.approx(0.025)
    assert _value(fine, 0.325, 0.825) == 100 and _value(fine, 0.38, 0.825) == 0
    high = occupancy_grid(default_scene(), laser_height=0.725)  # cuts the table top slab
    assert _value(high, 0.0, 0.0) == 100
    with pytest.raises(InvalidParameterError, match="resolution"):
        occupancy_grid(default_scene(), resolution=0.0)
    with pytest.raises(InvalidParameterError, match="laser_height"):
        occupancy_grid(default_scene(), laser_height=-1.0)
    with pytest.raises(InvalidParameterError, match="World or a Scene"):
        occupancy_grid("kitchen")


def test_map_file_round_trip(grid: OccupancyGrid, tmp_path) -> None:
    mapfile = pytest.importorskip("base_placement.io.mapfile")
    mapfile.save_map(grid, tmp_path / "room.yaml")
    back = mapfile.load_map(tmp_path / "room.yaml")
    assert back.resolution == pytest.approx(grid.resolution)
    assert back.origin == pytest.approx(grid.origin)
    assert np.array_equal(back.data, grid.data)

"""Fixtures of the fuzz suite (settings and checks are in :mod:`tests.fuzz.checks`)."""

from __future__ import annotations

import numpy as np
import pytest

from base_placement.core.grid import OccupancyGrid
from base_placement.io.cloudfile import save_cloud
from base_placement.io.mapfile import save_map

@pytest.fixture(scope="session")
def tiny_scene(tmp_path_factory):
    """A 2 m x 2 m map with a table block and a 400-point cloud: plans in milliseconds."""
    root = tmp_path_factory.mktemp("tiny_scene")
    data = np.zeros((40, 40), dtype=np.int8)
    data[17:23, 12:28] = 100
    save_map(OccupancyGrid(data, 0.05, (-1.0, -1.0)), root / "map.yaml")
    rng = np.random.default_rng(0)
    table = np.column_stack([rng.uniform(-0.4, 0.4, 300), rng.uniform(-0.15, 0.15, 300),
                             np.full(300, 0.74)])
    floor = np.column_stack([rng.uniform(-1, 1, 100), rng.uniform(-1, 1, 100), np.zeros(100)])
    save_cloud(np.vstack([table, floor]), root / "cloud.ply")
    return root

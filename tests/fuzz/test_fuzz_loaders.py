"""Fuzz the loaders: every input gives a valid result or a typed one-line error, nothing else."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import MAX_DIRECTIONS, MAX_TRIES, PlannerParams
from base_placement.io.cloudfile import load_cloud
from base_placement.io.config import params_with_overrides
from base_placement.io.mapfile import load_map
from tests.fuzz.checks import fuzz, refused_or_valid
from tests.fuzz.strategies import (
    config_bytes,
    image_bytes,
    map_yaml,
    npy_bytes,
    param_values,
    pcd_bytes,
    ply_bytes,
)


@fuzz(80)
@given(image=image_bytes(), data=st.data(), suffix=st.sampled_from([".pgm", ".png"]))
def test_map_files(image, data, suffix):
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / f"map{suffix}").write_bytes(image)
        (root / "sub").mkdir()
        (root / "map.yaml").write_bytes(data.draw(map_yaml(f"map{suffix}")))
        grid = refused_or_valid(load_map, root / "map.yaml")
    if grid is not None:
        assert isinstance(grid, OccupancyGrid) and grid.data.size > 0
        assert math.isfinite(grid.resolution) and grid.resolution > 0


@fuzz(80)
@given(body=st.one_of(ply_bytes(), pcd_bytes(), npy_bytes()))
def test_cloud_files(body):
    suffix = ".ply" if body.startswith(b"ply") else ".pcd" if b"FIELDS" in body[:200] else ".npy"
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"cloud{suffix}"
        path.write_bytes(body)
        cloud = refused_or_valid(load_cloud, path)
    if cloud is not None:
        assert cloud.ndim == 2 and cloud.shape[1] == 3 and cloud.dtype == np.float64


@fuzz(40)
@given(body=st.one_of(ply_bytes(), pcd_bytes()), suffix=st.sampled_from([".ply", ".pcd"]))
def test_cloud_files_under_the_wrong_extension(body, suffix):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"cloud{suffix}"
        path.write_bytes(body)
        refused_or_valid(load_cloud, path)


@fuzz(60)
@given(body=config_bytes(), flags=param_values())
def test_config_files_and_overrides(body, flags):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "params.yaml"
        path.write_bytes(body)
        params = refused_or_valid(params_with_overrides, path, flags)
    if params is not None:
        _check_bounded(params)


@fuzz(80)
@given(values=param_values())
def test_planner_params(values):
    params = refused_or_valid(PlannerParams.from_dict, values)
    if params is not None:
        _check_bounded(params)


def _check_bounded(params: PlannerParams) -> None:
    dists, angles = params.try_distances(), params.direction_angles()
    assert 1 <= len(angles) <= MAX_DIRECTIONS and 1 <= len(dists)
    assert len(angles) * len(dists) <= MAX_TRIES
    assert np.all(np.diff(dists) > 0) and np.all(dists < params.d_max)

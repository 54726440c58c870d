"""The structured-light sensor model: range-dependent axial noise, quantisation, dropouts,
projector shadows on the correct side, flying pixels at edges, grazing-angle losses, seeding."""

from __future__ import annotations

import math

import numpy as np
import pytest

from base_placement.core.camera import CameraIntrinsics
from base_placement.core.errors import InvalidParameterError
from base_placement.depth_noise import (
    DepthNoise,
    incidence_angles,
    projector_shadow,
)

CAM = CameraIntrinsics.from_fovy(320, 240, math.radians(45.0))
NO_JITTER = DepthNoise(lateral_px=0.0, dropout=0.0)


def wall(z: float) -> np.ndarray:
    return np.full((CAM.height, CAM.width), z, dtype=np.float32)


@pytest.mark.parametrize("z", [0.8, 1.5, 2.5, 3.5])
def test_axial_noise_follows_the_range_model(z):
    noisy = NO_JITTER.apply(wall(z), CAM, np.random.default_rng(1))
    inner = noisy[5:-5, 5:-5]
    err = inner[inner > 0] - z
    expected = NO_JITTER.axial_sigma(z)
    assert np.std(err) == pytest.approx(expected, rel=0.15)
    assert abs(np.mean(err)) < 0.2 * expected + 0.0005


def test_noise_grows_with_range_as_nguyen_et_al():
    model = DepthNoise()
    assert model.axial_sigma(0.4) == pytest.approx(0.0012)
    assert model.axial_sigma(2.4) == pytest.approx(0.0012 + 0.0019 * 4.0)
    assert model.axial_sigma(1.0, math.radians(80)) > model.axial_sigma(1.0, 0.0)


def test_output_is_millimetre_quantised_float32_with_zero_for_no_return():
    noisy = DepthNoise().apply(wall(1.234), CAM, np.random.default_rng(0))
    assert noisy.dtype == np.float32
    mm = noisy.astype(np.float64) * 1000.0
    assert np.allclose(mm, np.rint(mm), atol=1e-3)
    assert (noisy == 0).any() and (noisy > 0).mean() > 0.9


def test_random_dropouts_match_the_rate():
    model = DepthNoise(dropout=0.05)
    noisy = model.apply(wall(1.5), CAM, np.random.default_rng(3))
    lost = 1.0 - (noisy[2:-2, 2:-2] > 0).mean()
    assert lost == pytest.approx(0.05, abs=0.01)


def test_seeded_and_reproducible():
    a = DepthNoise().apply(wall(2.0), CAM, np.random.default_rng(7))
    b = DepthNoise().apply(wall(2.0), CAM, np.random.default_rng(7))
    c = DepthNoise().apply(wall(2.0), CAM, np.random.default_rng(8))
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def box_in_front_of_wall(z_box=1.0, z_wall=3.0, u0=140, u1=180):
    depth = wall(z_wall)
    depth[80:160, u0:u1] = z_box
    return depth


def test_projector_shadow_falls_left_of_a_foreground_object_with_the_expected_width():
    depth = box_in_front_of_wall()
    fb = CAM.fx * 0.075
    shadow = projector_shadow(depth.astype(float), depth > 0, fb)
    expected = fb * (1 / 1.0 - 1 / 3.0)
    row = shadow[120]
    left = row[:140].sum()
    assert left == pytest.approx(expected, abs=1.5)
    assert row[140:].sum() == 0            # nothing on the right, nothing on the box itself
    assert not shadow[20].any()             # rows without the box are lit


def test_edges_become_holes_or_flying_pixels_between_the_surfaces():
    depth = box_in_front_of_wall()
    model = DepthNoise(lateral_px=0.0, dropout=0.0, baseline_m=0.0, edge_drop=0.5)
    noisy = model.apply(depth, CAM, np.random.default_rng(0)).astype(float)
    edge = noisy[85:155, [179, 180]]      # right edge of the box: no shadow there
    valid = edge[edge > 0]
    assert (edge == 0).mean() == pytest.approx(0.5, abs=0.15)
    between = (valid > 1.05) & (valid < 2.95)
    assert between.mean() > 0.8            # survivors are mixed depths, not either surface


def test_grazing_surfaces_lose_their_returns():
    # a floor seen from 0.3 m above at long range: incidence angles near 90 degrees
    v, u = np.indices((CAM.height, CAM.width), dtype=np.float64)
    ray_y = (v - CAM.cy) / CAM.fy
    with np.errstate(divide="ignore"):
        z = np.where(ray_y > 0.01, 0.3 / ray_y, 0.0)
    z = np.where(z < 20.0, z, 0.0)
    valid = z > 0
    theta = incidence_angles(z, valid, CAM)
    noisy = DepthNoise(dropout=0.0, max_range_m=30.0).apply(z.astype(np.float32), CAM,
                                                         np.random.default_rng(0))
    steep = valid & (theta > math.radians(88))
    shallow = valid & (theta < math.radians(75))
    assert steep.sum() > 100 and shallow.sum() > 100
    assert (noisy[steep] > 0).mean() < 0.25
    assert (noisy[shallow] > 0).mean() > 0.9


def test_working_range_cuts_near_and_far_returns():
    noisy = DepthNoise().apply(wall(0.2), CAM, np.random.default_rng(0))
    assert not noisy.any()
    assert not DepthNoise().apply(wall(6.0), CAM, np.random.default_rng(0)).any()


def test_dark_surfaces_lose_returns_when_rgb_is_given():
    rgb = np.full((CAM.height, CAM.width, 3), 200, np.uint8)
    rgb[:, : CAM.width // 2] = 5
    model = DepthNoise(dropout=0.0, lateral_px=0.0, dark_drop=0.6)
    noisy = model.apply(wall(1.5), CAM, np.random.default_rng(0), rgb=rgb)
    assert (noisy[:, 10:150] == 0).mean() == pytest.approx(0.6, abs=0.05)
    assert (noisy[:, 170:310] == 0).mean() < 0.01


def test_bad_inputs_are_named():
    with pytest.raises(InvalidParameterError, match="camera is 320 x 240"):
        DepthNoise().apply(np.ones((10, 10)), CAM, np.random.default_rng(0))
    with pytest.raises(InvalidParameterError, match="dropout"):
        DepthNoise(dropout=1.5)
    with pytest.raises(InvalidParameterError, match="--depth-noise"):
        DepthNoise.profile("kinect9000")
    assert DepthNoise.profile("none") is None
    assert DepthNoise.profile("structured-light") == DepthNoise()


def test_nan_and_inf_in_the_input_read_as_no_return():
    depth = wall(1.5)
    depth[10:20, 10:20] = np.nan
    depth[30:40, 30:40] = np.inf
    noisy = DepthNoise(lateral_px=0.0).apply(depth, CAM, np.random.default_rng(0))
    assert np.isfinite(noisy).all()
    assert not noisy[12:18, 12:18].any() and not noisy[32:38, 32:38].any()


def test_parameters_that_are_not_numbers_are_named():
    with pytest.raises(InvalidParameterError, match="DepthNoise.lateral_px"):
        DepthNoise(lateral_px="wide")
    with pytest.raises(InvalidParameterError, match="DepthNoise.dropout"):
        DepthNoise(dropout=float("nan"))

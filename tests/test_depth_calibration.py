"""Calibrating the depth model against frames: on a table rendered through the model itself, the
measurement gives back the model's sigma (so that on real frames it measures the sensor)."""

from __future__ import annotations

import numpy as np
import pytest

from base_placement.depth_calibration import measure_frames
from base_placement.depth_noise import DepthNoise
from base_placement.io.camerafile import save_camera
from base_placement.io.images import save_depth_mm
from tests.perception.scenes import camera_at, render, room

TOP = 0.74


def test_the_model_measures_itself(tmp_path):
    camera = camera_at((0.0, -0.9, 1.45), (0.0, 0.0, TOP))
    exact = render(room(table_size=(1.6, 2.4)), camera)
    noisy = DepthNoise(lateral_px=0.0).apply(exact, camera.intrinsics, np.random.default_rng(0))
    save_depth_mm(noisy, tmp_path / "depth.png")
    save_camera(camera, tmp_path / "camera.json")
    bins = [b for b in measure_frames([tmp_path]) if b.pixels >= 5000]
    assert bins
    for b in bins:
        assert b.measured == pytest.approx(b.model, rel=0.3), b
        assert b.plane == pytest.approx(b.model * np.cos(np.radians(np.mean(b.angle_deg))), rel=0.4), b


def test_the_measured_profile_has_the_measured_structure(tmp_path):
    """``structured-light-measured``: pixel noise about 0.7 of the default sigma, the whole
    residual about twice it (a slow correlated error), as measured on the Kinect frames."""
    camera = camera_at((0.0, -0.9, 1.45), (0.0, 0.0, TOP))
    exact = render(room(table_size=(1.6, 2.4)), camera)
    model = DepthNoise.profile("structured-light-measured")
    assert model.bend_ratio > 0 and model.sigma_base_m < DepthNoise().sigma_base_m
    noisy = model.apply(exact, camera.intrinsics, np.random.default_rng(1))
    save_depth_mm(noisy, tmp_path / "depth.png")
    save_camera(camera, tmp_path / "camera.json")
    bins = [b for b in measure_frames([tmp_path]) if b.pixels >= 5000]
    assert bins
    for b in bins:  # b.model is the default model's sigma
        assert b.measured / b.model == pytest.approx(0.7, abs=0.2), b
        along_ray = b.plane / np.cos(np.radians(np.mean(b.angle_deg)))
        assert along_ray / b.model == pytest.approx(2.0, abs=0.7), b

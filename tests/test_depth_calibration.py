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

"""The active-stereo (RealSense D435 class) sensor model: sigma_z = z^2 subpixel / (f b), spatially
correlated, occlusion shadows left of nearer surfaces, Min-Z, 1 mm steps, seeding, selection by
name; and, when the shared real frames exist, its calibration against the RealSense recordings."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

from base_placement.core.camera import CameraIntrinsics
from base_placement.core.errors import InvalidParameterError
from base_placement.depth_calibration import (
    LAGS_PX,
    EdgeSamples,
    edge_hole_samples,
    measure_stereo_frames,
    stereo_plane_variogram,
)
from base_placement.depth_noise import DEPTH_NOISE_PROFILES, DepthNoise
from base_placement.depth_noise_stereo import ActiveStereoNoise

SHARED = Path(os.environ.get("BASE_PLACEMENT_RGBD", "/work/shared/data/rgbd"))
W848 = CameraIntrinsics(848, 480, 420.0, 420.0, 423.5, 239.5)
W640 = CameraIntrinsics(640, 480, 613.0, 613.0, 319.5, 239.5)   # a colour-aligned D435 frame
PLAIN = ActiveStereoNoise(dropout=0.0)


def wall(cam: CameraIntrinsics, z: float) -> np.ndarray:
    return np.full((cam.height, cam.width), z, dtype=np.float32)


def test_selected_by_name_like_the_structured_light_model():
    assert "active-stereo" in DEPTH_NOISE_PROFILES
    assert DepthNoise.profile("active-stereo") == ActiveStereoNoise()
    assert DepthNoise.profile("structured-light") == DepthNoise()   # the others unchanged
    from base_placement import depth_noise

    assert depth_noise.ActiveStereoNoise is ActiveStereoNoise


def test_sigma_is_the_published_formula():
    m = ActiveStereoNoise(subpixel_px=0.08)
    f = 424.0 / math.tan(math.radians(43.5))
    assert m.focal_px(848) == pytest.approx(f)
    assert m.axial_sigma(1.0, 848) == pytest.approx(0.08 / (f * 0.05))
    assert m.axial_sigma(2.0, 848) == pytest.approx(4.0 * m.axial_sigma(1.0, 848))      # quadratic
    assert m.axial_sigma(1.0, 424) == pytest.approx(2.0 * m.axial_sigma(1.0, 848))      # half the pixels


@pytest.mark.parametrize("z", [1.0, 2.0])
def test_noise_on_a_plane_matches_the_formula(z):
    errs = []
    for seed in range(4):
        noisy = PLAIN.apply(wall(W848, z), W848, np.random.default_rng(seed))
        errs.append(noisy[noisy > 0] - z)
    err = np.concatenate(errs)
    expected = PLAIN.axial_sigma(z, 848)
    # the correlated fields make one frame's mean wander: pooled over frames, the std is sigma
    assert np.sqrt(np.mean(err**2)) == pytest.approx(math.sqrt(expected**2 + 1e-6 / 12), rel=0.15)


def test_noise_grows_with_the_square_of_the_range():
    rms = []
    for z in (0.8, 1.6, 3.2):
        noisy = PLAIN.apply(wall(W848, z), W848, np.random.default_rng(3))
        rms.append(np.sqrt(np.mean((noisy[noisy > 0] - z) ** 2)))
    assert rms[1] / rms[0] == pytest.approx(4.0, rel=0.25)
    assert rms[2] / rms[1] == pytest.approx(4.0, rel=0.25)


def test_the_error_is_spatially_correlated():
    noisy = PLAIN.apply(wall(W848, 2.0), W848, np.random.default_rng(5)).astype(np.float64) - 2.0
    a, b = noisy[:, :-1].ravel(), noisy[:, 1:].ravel()
    assert np.corrcoef(a, b)[0, 1] > 0.9                       # neighbours share their error
    far = np.corrcoef(noisy[:, :-200].ravel(), noisy[:, 200:].ravel())[0, 1]
    assert abs(far) < 0.2                                       # 200 px apart they do not


def box_in_front_of_wall(cam, z_box=0.6, z_wall=0.9, u0=200, u1=420):
    depth = wall(cam, z_wall)
    depth[100:380, u0:u1] = z_box
    return depth


@pytest.mark.parametrize("z_box, z_wall", [(0.6, 0.9), (0.8, 1.6), (1.0, 3.0)])
def test_occlusion_shadow_left_of_the_nearer_surface_with_the_expected_width(z_box, z_wall):
    model = ActiveStereoNoise(dropout=0.0, edge_drop=0.0)
    noisy = model.apply(box_in_front_of_wall(W640, z_box, z_wall), W640, np.random.default_rng(0))
    expected = W640.fx * 0.05 * model.shadow_scale * (1 / z_box - 1 / z_wall)
    rows = noisy[110:370]
    left = (rows[:, 150:200] == 0).sum(axis=1)
    assert np.median(left) == pytest.approx(expected, abs=1.5)
    assert (rows[:, 420:470] == 0).sum(axis=1).max() == 0      # nothing right of the box
    assert (rows[:, 205:415] == 0).mean() < 0.01               # nor on it
    assert not (noisy[20:80] == 0).any()                       # rows without the box are whole


def test_edge_statistics_match_the_real_realsense_frames():
    """The side and width of the holes at edges, measured as on the real frames
    (``edge_hole_samples``): left edges all holed, ``shadow_scale`` x the 50 mm shadow wide;
    right edges mostly whole (UnseenObjectClustering: 99 % / 1.30 x; 24 % holed)."""
    parts = []
    for i, (zb, zw) in enumerate([(0.6, 0.9), (0.7, 1.2), (0.8, 1.0), (0.5, 0.8), (1.0, 1.5)]):
        noisy = ActiveStereoNoise().apply(box_in_front_of_wall(W640, zb, zw), W640, np.random.default_rng(i))
        parts.append(edge_hole_samples(noisy[110:370], W640.fx))
    s = EdgeSamples(*(np.concatenate([getattr(p, k) for p in parts])
                      for k in ("left_gap", "left_expected", "right_gap", "right_expected"))).summary()
    assert s["left_holed"] > 0.95
    assert s["left_ratio"] == pytest.approx(1.30, rel=0.15)
    assert 0.1 < s["right_holed"] < 0.45 and s["right_gap"] < 2.0


def test_min_range_scales_with_the_image_width():
    m = ActiveStereoNoise()
    assert m.min_range(848) == pytest.approx(0.28)
    assert m.min_range(424) == pytest.approx(0.14)
    assert not m.apply(wall(W848, 0.25), W848, np.random.default_rng(0)).any()
    assert (m.apply(wall(W848, 0.32), W848, np.random.default_rng(0)) > 0).mean() > 0.95
    assert not m.apply(wall(W848, 12.0), W848, np.random.default_rng(0)).any()


def test_output_is_millimetre_quantised_float32_with_zero_for_no_return():
    noisy = ActiveStereoNoise().apply(wall(W640, 1.234), W640, np.random.default_rng(0))
    assert noisy.dtype == np.float32
    mm = noisy.astype(np.float64) * 1000.0
    assert np.allclose(mm, np.rint(mm), atol=1e-3)
    assert (noisy == 0).any() and (noisy > 0).mean() > 0.98


def test_seeded_and_reproducible():
    depth = box_in_front_of_wall(W640)
    a = ActiveStereoNoise().apply(depth, W640, np.random.default_rng(7))
    b = ActiveStereoNoise().apply(depth, W640, np.random.default_rng(7))
    c = ActiveStereoNoise().apply(depth, W640, np.random.default_rng(8))
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_dark_and_saturated_surfaces_lose_returns_when_rgb_is_given():
    rgb = np.full((W640.height, W640.width, 3), 128, np.uint8)
    rgb[:, :200] = 5
    rgb[:, 440:] = 255
    m = ActiveStereoNoise(dropout=0.0)
    noisy = m.apply(wall(W640, 1.5), W640, np.random.default_rng(0), rgb=rgb)
    assert (noisy[:, 10:190] == 0).mean() == pytest.approx(m.dark_drop, abs=0.05)
    assert (noisy[:, 450:630] == 0).mean() == pytest.approx(m.bright_drop, abs=0.05)
    assert (noisy[:, 210:430] == 0).mean() < 0.01


def test_bad_inputs_are_named():
    with pytest.raises(InvalidParameterError, match="camera is 640 x 480"):
        ActiveStereoNoise().apply(np.ones((10, 10)), W640, np.random.default_rng(0))
    with pytest.raises(InvalidParameterError, match="ActiveStereoNoise.subpixel_px"):
        ActiveStereoNoise(subpixel_px=-1.0)
    with pytest.raises(InvalidParameterError, match="white_share"):
        ActiveStereoNoise(white_share=0.6, fine_share=0.6)


def test_plugs_into_the_simulated_camera_capture():
    pytest.importorskip("mujoco")
    from base_placement.sim import camera as sim_camera
    from base_placement.sim.scene import default_scene
    from base_placement.sim.world import build_world

    world = build_world(default_scene(cell=(1, 2), object_kind="box", seed=0), seed=0)
    cap = sim_camera.capture(world, raycast=True, width=160, height=120,
                             noise=DepthNoise.profile("active-stereo"), rng=np.random.default_rng(0))
    assert isinstance(cap.noise, ActiveStereoNoise) and cap.depth_clean is not None
    seen = (cap.depth > 0) & (cap.depth_clean > 0)
    assert seen.mean() > 0.3
    sigma = cap.noise.axial_sigma(cap.depth_clean[seen], 160)   # a 160 px image: f = 84 px
    assert np.median(np.abs(cap.depth[seen] - cap.depth_clean[seen]) / sigma) < 2.0


# -- the real RealSense frames (skipped when the shared data are absent) -------------------------
UOC = "NVlabs/UnseenObjectClustering"
SIXDOF = "NVlabs/6dof-graspnet"
#: What the module docstring records (``measure_stereo_frames``, sqrt(gamma) / z^2, mm per m^2).
UOC_SCALED_MM = (1.18, 1.81, 2.71, 4.34, 6.02, 7.38)


@pytest.fixture(scope="module")
def realsense():
    folders = sorted(p.parent for p in SHARED.glob("*/camera.json")
                     if p.parent.name.startswith(("uoc-", "6dof-")))
    if not folders:
        pytest.skip(f"no shared RealSense frames in {SHARED}")
    return measure_stereo_frames(folders)


def _by_range(bins):
    out: dict[float, list] = {}
    for b in bins:
        out.setdefault(round(b.range_m / 0.2) * 0.2, []).append(np.asarray(b.root_gamma))
    return {k: np.median(v, axis=0) for k, v in out.items()}


def test_the_recorded_realsense_statistics_are_reproduced(realsense):
    """The measurement on the shared frames gives what the docstring records (to 5 %), per source."""
    if UOC not in realsense:
        pytest.skip("UnseenObjectClustering frames absent")
    assert np.asarray(realsense[UOC]["scaled"]) * 1e3 == pytest.approx(UOC_SCALED_MM, rel=0.05)
    edge = realsense[UOC]["edge"]
    assert edge["left_holed"] > 0.97 and edge["left_ratio"] == pytest.approx(1.30, abs=0.05)
    assert edge["right_holed"] == pytest.approx(0.24, abs=0.05)
    if SIXDOF in realsense:   # the other source: the same side and about the same width
        e6 = realsense[SIXDOF]["edge"]
        assert e6["left_holed"] > 0.97 and e6["left_ratio"] == pytest.approx(1.30, rel=0.25)
        assert e6["right_holed"] < e6["left_holed"] - 0.3


def test_the_model_reproduces_the_realsense_noise_bin_by_bin(realsense):
    """A table rendered through the model at the real frames' ranges, measured the same way:
    ``sqrt(gamma)`` at each lag within 25 % of the UnseenObjectClustering frames (median over
    the matched 0.2 m range bins); the per-frame spread of the real frames is about 1.7 x."""
    from tests.perception.scenes import camera_at, render, room

    if UOC not in realsense:
        pytest.skip("UnseenObjectClustering frames absent")
    real = _by_range(realsense[UOC]["bins"])
    model = DepthNoise.profile("active-stereo")
    ratios = []
    for eye, target in (((0.0, -0.5, 1.34), (0.0, 0.1, 0.74)), ((0.0, -0.3, 1.19), (0.0, 0.2, 0.74))):
        camera = camera_at(eye, target)
        exact = render(room(table_size=(1.6, 2.4)), camera)
        bins = []
        for seed in range(3):
            bins += stereo_plane_variogram(model.apply(exact, camera.intrinsics, np.random.default_rng(seed)), camera)
        ratios += [real[k] / v for k, v in _by_range(bins).items() if k in real]
    assert len(ratios) >= 4
    per_lag = np.median(np.stack(ratios), axis=0)
    assert per_lag.shape == (len(LAGS_PX),)
    assert per_lag == pytest.approx(np.ones(len(LAGS_PX)), abs=0.25), per_lag

"""Phantom rejection (:mod:`base_placement.perception.phantoms`): a patch of the table bent up by
the sensor, a sliver of bad depth, a speck of flying pixels are not objects; real small things
are."""

from __future__ import annotations

import numpy as np
import pytest

from base_placement.perception import detect_objects
from base_placement.perception.phantoms import flying_pixels, is_sliver
from tests.perception.scenes import Bump, Cyl, OBox, camera_at, render, room, sensor

TOP = 0.74
CAN = Cyl((0.0, 0.1, ), 0.033, TOP, TOP + 0.12)


def test_a_flat_bump_in_the_surface_is_not_an_object():
    """The table bent up 3 cm over a 20 cm wide patch (a Kinect's depth bends so at the image
    corners): above the 2 cm floor, yet it rises over many times its height; no object."""
    camera = camera_at((0.0, -1.0, 1.35), (0.0, 0.0, TOP))
    bump = Bump((0.25, 0.15), 0.03, 0.07, TOP)
    depth = sensor(render(room() + [bump, CAN], camera), np.random.default_rng(0))
    det = detect_objects(None, depth, camera)
    assert len(det.objects) == 1
    assert np.hypot(*(det.objects[0].position[:2] - CAN.xy)) < 0.02
    assert det.rejected.get("flat", 0) >= 1


def test_a_low_real_box_beside_the_bump_is_kept():
    camera = camera_at((0.0, -1.0, 1.35), (0.0, 0.0, TOP))
    brick = OBox((-0.2, 0.05, TOP + 0.0175), (0.08, 0.05, 0.035), 0.3)
    depth = sensor(render(room() + [Bump((0.25, 0.15), 0.03, 0.07, TOP), brick], camera),
                   np.random.default_rng(1))
    det = detect_objects(None, depth, camera)
    assert len(det.objects) == 1
    assert det.objects[0].height == pytest.approx(0.035, abs=0.008)


def test_a_sliver_of_bad_depth_is_not_an_object():
    """A curtain two pixels wide and 40 tall, 8 cm nearer than the table behind it (bad stereo
    depth at an edge): dropped; the can beside it is still found."""
    camera = camera_at((0.0, -1.0, 1.35), (0.0, 0.0, TOP))
    depth = render(room() + [CAN], camera)
    rows = slice(300, 340)
    depth[rows, 150:152] = depth[rows, 150:152] - 0.08
    det = detect_objects(None, sensor(depth, np.random.default_rng(2), flying=0.0), camera)
    assert len(det.objects) == 1
    assert det.rejected.get("sliver", 0) + det.rejected.get("small", 0) + det.rejected.get("flying", 0) >= 1


def test_sliver_rule():
    rows, cols = np.mgrid[0:40, 0:2]
    assert is_sliver(rows.ravel(), cols.ravel())
    rows, cols = np.mgrid[0:40, 0:6]
    assert not is_sliver(rows.ravel(), cols.ravel())
    diagonal = np.arange(30)
    assert is_sliver(np.r_[diagonal, diagonal], np.r_[diagonal, diagonal + 1])


def test_flying_pixels_between_two_surfaces_but_not_a_grazing_slope():
    depth = np.full((20, 20), 1.0)
    depth[:, 10:] = 1.5
    depth[:, 10] = 1.25                                     # a column mixed from both sides
    slope = np.tile(1.0 + 0.03 * np.arange(20)[:, None], (1, 20))  # 3 cm per row, evenly
    assert flying_pixels(depth)[:, 10].all() and flying_pixels(depth).sum() == 20
    assert not flying_pixels(slope).any()


def _curtain_beside(depth: np.ndarray, background: np.ndarray, thing: np.ndarray, extra_rows: int) -> np.ndarray:
    """``depth`` with a curtain of mismatched pixels beside the right silhouette of ``thing`` (H, W
    bool) and ``extra_rows`` above its top: a 3-pixel hole, then 4 pixels whose depth ramps evenly
    from 20 % to 35 % of the way from the thing to the background behind (stereo's and
    structured light's mismatches at a depth edge lie along the lines of sight between them)."""
    out = depth.copy()
    rows = np.flatnonzero(thing.any(axis=1))
    for r in range(rows.min() - extra_rows, rows.max() - 10):
        src = r if thing[r].any() else rows.min() + 2
        e = np.flatnonzero(thing[src]).max()
        zc, zb = depth[src, e], background[r, e + 8]
        out[r, e + 1:e + 4] = 0.0
        for k in range(4):
            out[r, e + 4 + k] = zc + (zb - zc) * (0.2 + 0.2 * k / 4)
    return out


def test_a_curtain_of_mismatched_pixels_beside_a_can_is_not_an_object(monkeypatch):
    """Thin, taller than the can, and even enough in depth to pass the flying test: seen
    edge-on, so dropped; with the edge-on rule switched off it comes out as 1-2 cm wide,
    10-12 cm tall slivers (so the test tests the rule)."""
    from base_placement.perception import phantoms

    camera = camera_at((0.0, -1.0, 1.35), (0.0, 0.0, TOP))
    background = render(room(), camera)
    depth = render(room() + [CAN], camera)
    curtain = _curtain_beside(depth, background, np.abs(depth - background) > 0.01, 20)
    det = detect_objects(None, sensor(curtain, np.random.default_rng(3), flying=0.0), camera)
    assert len(det.objects) == 1 and det.rejected.get("edgeon", 0) >= 1
    assert np.hypot(*(det.objects[0].position[:2] - CAN.xy)) < 0.02
    monkeypatch.setattr(phantoms, "EDGE_ON_SHARE", 1.1)
    det = detect_objects(None, sensor(curtain, np.random.default_rng(3), flying=0.0), camera)
    assert len(det.objects) >= 2 and all(o.width < 0.03 for o in det.objects[1:] if o.height > 0.09)


def test_edge_on_share_of_a_facing_plane_and_of_a_ramp_along_the_rays():
    from base_placement.core.camera import CameraIntrinsics
    from base_placement.perception.phantoms import edge_on_share

    k = CameraIntrinsics(64, 48, 600.0, 600.0, 31.5, 23.5)  # a pixel is 2.5 mm wide at 1.5 m
    rows, cols = np.mgrid[10:30, 20:30]
    facing = np.full((48, 64), 1.5)
    assert edge_on_share(facing, rows.ravel(), cols.ravel(), k) == 0.0
    ramp = 1.5 + 0.05 * np.arange(64)[None, :] * np.ones((48, 1))  # 5 cm deeper every pixel: 87 degrees
    assert edge_on_share(ramp, rows.ravel(), cols.ravel(), k) == 1.0
    slope = 1.5 + 0.002 * np.arange(64)[None, :] * np.ones((48, 1))  # 2 mm per 2.5 mm: 39 degrees
    assert edge_on_share(slope, rows.ravel(), cols.ravel(), k) == 0.0

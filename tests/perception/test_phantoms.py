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

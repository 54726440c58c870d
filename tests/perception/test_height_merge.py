"""Height is the top of the object, caps and handles included, and the parts of one object (a
cap, a handle, a lid beyond a depth jump) are one object."""

from __future__ import annotations

import numpy as np
import pytest

from base_placement.perception import detect_objects
from base_placement.perception.measure import object_height
from tests.perception.scenes import Cyl, OBox, camera_at, render, room, sensor

TOP = 0.74


@pytest.mark.parametrize("eye", [(0.0, -0.9, 1.35), (0.7, -0.6, 1.25)], ids=["front", "oblique"])
def test_a_bottle_with_a_narrow_cap(eye):
    """A 20 cm bottle with a 2.4 cm wide, 5 cm tall cap: the cap covers a third of the bottle's
    image columns or less, and the height is its top, 25 cm; cap and bottle are one object."""
    bottle = [Cyl((0.0, 0.0), 0.035, TOP, TOP + 0.20), Cyl((0.0, 0.0), 0.012, TOP + 0.20, TOP + 0.25)]
    camera = camera_at(eye, (0.0, 0.0, TOP + 0.1))
    det = detect_objects(None, sensor(render(room() + bottle, camera), np.random.default_rng(0)), camera)
    assert len(det.objects) == 1
    o = det.objects[0]
    assert o.height == pytest.approx(0.25, abs=0.01)
    assert np.hypot(*o.position[:2]) < 0.015
    assert o.width == pytest.approx(0.07, abs=0.015)


def test_a_mug_with_its_handle_is_one_object():
    """A handle sticking out sideways: one object, centred on the mug's body (the footprint is
    the body's circle), as wide as body and handle across the line of sight."""
    body = Cyl((0.0, 0.0), 0.04, TOP, TOP + 0.09)
    handle = OBox((0.055, 0.0, TOP + 0.045), (0.03, 0.012, 0.06))
    camera = camera_at((0.0, -0.9, 1.3), (0.0, 0.0, TOP))
    det = detect_objects(None, sensor(render(room() + [body, handle], camera), np.random.default_rng(1)), camera)
    assert len(det.objects) == 1
    o = det.objects[0]
    assert o.footprint.kind == "circle"
    assert np.hypot(*o.position[:2]) < 0.015
    assert o.width == pytest.approx(0.11, abs=0.015)
    assert o.height == pytest.approx(0.09, abs=0.008)


def test_height_is_a_high_quantile_not_the_median_column():
    rng = np.random.default_rng(2)
    body = rng.uniform(0.0, 0.20, 5000)               # side wall and top
    top = 0.20 + rng.normal(0, 0.002, 2000)
    cap = 0.25 + rng.normal(0, 0.002, 300)            # 4 % of the points
    assert object_height(np.r_[body, top, cap]) == pytest.approx(0.25, abs=0.006)
    assert object_height(np.r_[body, top]) == pytest.approx(0.20, abs=0.004)
    # noisier depth widens the band so that the top face's own spread does not lift the height
    noisy = 0.20 + rng.normal(0, 0.008, 3000)
    assert object_height(np.r_[body, noisy], noise=0.008) == pytest.approx(0.20, abs=0.008)

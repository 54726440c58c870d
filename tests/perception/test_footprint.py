"""Oriented footprints: the footprint fit on its own, and a rotated box seen from above (the width
across the line of sight is the footprint's, not the widest image row's)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from base_placement.perception import detect_objects
from base_placement.perception.footprint import Footprint, fit_footprint
from tests.perception.scenes import Cyl, OBox, camera_at, render, room, sensor

TOP = 0.74


def _yaw_error(a: float, b: float) -> float:
    """Smallest difference (rad) between two undirected axis angles."""
    d = (a - b) % math.pi
    return min(d, math.pi - d)


def test_rectangle_from_its_points():
    rng = np.random.default_rng(0)
    yaw = math.radians(35.0)
    u = np.array([math.cos(yaw), math.sin(yaw)])
    v = np.array([-u[1], u[0]])
    local = rng.uniform([-0.12, -0.05], [0.12, 0.05], size=(3000, 2))
    xy = np.array([0.4, -0.2]) + local[:, :1] * u + local[:, 1:] * v + rng.normal(0, 0.002, (3000, 2))
    fp = fit_footprint(xy, pixel=0.0)
    assert fp.kind == "rectangle"
    assert fp.length == pytest.approx(0.24, abs=0.006) and fp.width == pytest.approx(0.10, abs=0.006)
    assert _yaw_error(fp.yaw, yaw) < math.radians(2.0)
    assert np.allclose(fp.centre, [0.4, -0.2], atol=0.003)
    assert fp.seen > 0.9


def test_circle_from_its_points_and_a_handle_does_not_move_it():
    rng = np.random.default_rng(1)
    r = np.sqrt(rng.uniform(0, 1, 2500)) * 0.04
    a = rng.uniform(0, 2 * math.pi, 2500)
    disc = np.column_stack([r * np.cos(a), r * np.sin(a)])
    handle = rng.uniform([0.04, -0.008], [0.07, 0.008], size=(250, 2))
    fp = fit_footprint(np.vstack([disc, handle]) + [1.0, 0.5], pixel=0.0)
    assert fp.kind == "circle"
    assert fp.length == pytest.approx(0.08, abs=0.006)
    assert np.allclose(fp.centre, [1.0, 0.5], atol=0.004)


def test_footprint_extents_follow_its_yaw():
    fp = Footprint("rectangle", np.zeros(2), 0.2, 0.1, math.radians(30.0), 1.0, 0.0)
    los = np.array([1.0, 0.0])
    assert fp.extent_along(los) == pytest.approx(0.2 * math.cos(math.radians(30)) + 0.1 * math.sin(math.radians(30)))
    assert fp.extent_across(los) == pytest.approx(0.2 * math.sin(math.radians(30)) + 0.1 * math.cos(math.radians(30)))
    disc = Footprint("circle", np.zeros(2), 0.08, 0.08, 0.0, 1.0, 0.0)
    assert disc.extent_across(los) == disc.extent_along(los) == 0.08
    assert set(fp.as_dict()) == {"kind", "centre", "length", "width", "yaw", "seen", "residual"}


@pytest.mark.parametrize("seed", [0, 1])
def test_box_at_35_degrees_seen_from_40_degrees_down(seed):
    """A box whose long side stands 35 degrees to the line of sight, seen from 40 degrees above:
    no image row spans its whole silhouette, yet its footprint, its width across the line of
    sight and its centre come out right."""
    los_yaw = math.radians(90.0)                      # the camera looks along +y
    box = OBox((0.0, 0.0, TOP + 0.05), (0.24, 0.12, 0.10), los_yaw + math.radians(35.0))
    eye = (0.0, -0.8, TOP + 0.10 + 0.8 * math.tan(math.radians(40.0)))
    camera = camera_at(eye, (0.0, 0.0, TOP + 0.05))
    depth = sensor(render(room() + [box], camera), np.random.default_rng(seed))
    det = detect_objects(None, depth, camera)
    assert len(det.objects) == 1
    o = det.objects[0]
    fp = o.footprint
    assert fp.kind == "rectangle"
    assert fp.length == pytest.approx(0.24, abs=0.015) and fp.width == pytest.approx(0.12, abs=0.015)
    assert _yaw_error(fp.yaw, box.yaw) < math.radians(4.0)
    los = np.array([0.0, 1.0])
    assert o.width == pytest.approx(box.extent_across(los), abs=0.015)       # 23.6 cm
    assert o.depth == pytest.approx(box.extent_across(np.array([1.0, 0.0])), abs=0.02)  # along: 26.5 cm
    assert np.hypot(*o.position[:2]) < 0.015
    assert o.height == pytest.approx(0.10, abs=0.01)


def test_round_things_are_circles_and_boxes_rectangles():
    shapes = [Cyl((-0.15, 0.0), 0.04, TOP, TOP + 0.12), OBox((0.15, 0.0, TOP + 0.05), (0.14, 0.07, 0.10), 0.4)]
    camera = camera_at((0.0, -0.9, 1.4), (0.0, 0.0, TOP))
    det = detect_objects(None, sensor(render(room() + shapes, camera), np.random.default_rng(3)), camera)
    kinds = sorted((o.position[0], o.footprint.kind) for o in det.objects)
    assert [k for _, k in kinds] == ["circle", "rectangle"]
    cyl = min(det.objects, key=lambda o: o.position[0])
    assert cyl.footprint.length == pytest.approx(0.08, abs=0.01)


def test_a_handful_of_scattered_points_still_has_a_footprint():
    # six points in six different sectors about their middle: no sector holds the three points an
    # outline is chosen from, so the outline is every point (a part this small once raised)
    a = np.linspace(0.0, 2.0 * math.pi, 6, endpoint=False)
    xy = np.column_stack([0.3 + 0.02 * np.cos(a), -0.1 + 0.02 * np.sin(a)])
    fp = fit_footprint(xy, 0.002)
    assert np.allclose(fp.centre, (0.3, -0.1), atol=0.005) and 0.02 <= fp.length <= 0.05

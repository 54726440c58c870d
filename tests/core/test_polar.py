"""Polar geometry about the object: the tries' places and the bearing sectors, whose windows
must hold every point of a direction's lane, across the +-pi seam too."""

import math

import numpy as np
import pytest

from base_placement.core.polar import BearingSectors, relative_columns, try_places


def test_try_places_lie_along_each_direction_at_each_distance():
    pos = np.array([1.0, -2.0, 0.8])
    angles = np.array([0.0, 1.0, math.pi, -2.5])
    dists = np.array([0.5, 0.6, 0.75])
    cos_a, sin_a, xs, ys = try_places(pos, angles, dists)
    assert xs.shape == ys.shape == (4, 3)
    assert cos_a.tolist() == [math.cos(a) for a in angles]  # libm, to the bit
    assert np.allclose(np.hypot(xs - pos[0], ys - pos[1]), dists[None, :])
    assert np.allclose(np.arctan2(ys - pos[1], xs - pos[0]), np.arctan2(sin_a, cos_a)[:, None])


@pytest.mark.parametrize("bearing", [0.0, 0.4, math.pi - 0.05, -math.pi + 0.02, -1.7])
def test_sectors_hold_every_point_within_the_window_of_a_bearing(bearing):
    rng = np.random.default_rng(2)
    rho = rng.uniform(0.3, 1.0, 5000)
    theta = rng.uniform(-math.pi, math.pi, 5000)
    dx, dy = rho * np.cos(theta), rho * np.sin(theta)
    r, s_min = 0.22, 0.46
    sectors = BearingSectors(dx, dy, r, s_min)
    got_x, got_y = sectors.around(bearing)
    got = set(zip(got_x.tolist(), got_y.tolist()))
    half = math.asin(r / s_min)
    within = np.abs(np.remainder(theta - bearing + math.pi, 2 * math.pi) - math.pi) <= half
    assert within.any() and set(zip(dx[within].tolist(), dy[within].tolist())) <= got
    assert len(got) < 0.5 * len(dx)  # a window, not the whole circle


def test_sectors_give_every_point_when_the_window_is_the_whole_circle():
    dx, dy = np.array([1.0, -1.0, 0.0]), np.array([0.0, 0.0, -1.0])
    got_x, _ = BearingSectors(dx, dy, 0.3, 0.2).around(0.0)
    assert sorted(got_x.tolist()) == sorted(dx.tolist())


def test_relative_columns_are_offsets_from_the_object():
    pts = np.array([[1.0, 2.0, 0.5], [0.0, 0.0, 1.5]])
    z, dx, dy, rho2 = relative_columns(pts, np.array([1.0, 1.0, 0.0]))
    assert z.flags.c_contiguous and z.tolist() == [0.5, 1.5]
    assert dx.tolist() == [0.0, -1.0] and dy.tolist() == [1.0, -1.0] and rho2.tolist() == [1.0, 2.0]

"""Carving: an old point the new camera sees past goes; one it cannot see, or sees behind, stays."""

import numpy as np

from base_placement.core.camera import CameraIntrinsics, look_at
from base_placement.core.carving import fuse_looks, seen_through

K = CameraIntrinsics.from_fovy(64, 48, np.radians(45.0))
T = look_at(np.array([0.0, 0.0, 1.0]), np.array([2.0, 0.0, 1.0]))  # looking along +x


def _wall(at: float) -> np.ndarray:
    depth = np.full((48, 64), at, dtype=np.float32)  # a wall `at` m ahead (optical axis = +x)
    depth[:, :4] = 0.0  # no return on the left edge
    return depth


def test_points_before_the_measured_surface_go_and_the_rest_stay():
    depth = _wall(2.0)
    pts = np.array([[1.0, 0.0, 1.0],    # in front of the wall: seen through
                    [1.98, 0.0, 1.0],   # within the margin: stays
                    [3.0, 0.0, 1.0],    # behind the wall: hidden, stays
                    [-1.0, 0.0, 1.0],   # behind the camera: stays
                    [1.0, 5.0, 1.0]])   # outside the image: stays
    assert seen_through(pts, depth, K, T).tolist() == [True, False, False, False, False]
    # a pixel without depth says nothing
    left = np.array([[1.0, 0.52, 1.0]])  # +y is image left for a camera looking along +x
    assert not seen_through(left, depth, K, T)[0]
    depth_nan = depth.copy()
    depth_nan[:] = np.nan
    assert not seen_through(pts[:1], depth_nan, K, T).any()


def test_fuse_keeps_the_new_look_and_counts_what_went():
    old = np.array([[1.0, 0.0, 1.0], [3.0, 0.0, 1.0]])
    new = np.array([[2.0, 0.0, 1.0]])
    fused, gone = fuse_looks(old, new, _wall(2.0), K, T)
    assert gone == 1 and fused.tolist() == [[3.0, 0.0, 1.0], [2.0, 0.0, 1.0]]


def test_seen_past_asks_every_look():
    from base_placement.core.carving import DepthView, seen_past

    near, far = DepthView(_wall(1.5), K, T), DepthView(_wall(4.0), K, T)
    pts = np.array([[1.0, 0.0, 1.0], [2.5, 0.0, 1.0], [5.0, 0.0, 1.0]])
    assert seen_past(pts, [near]).tolist() == [True, False, False]
    assert seen_past(pts, [near, far]).tolist() == [True, True, False]
    assert not seen_past(pts, []).any()  # no look: nothing known free


def test_a_depth_view_refuses_an_image_its_intrinsics_do_not_describe():
    import pytest

    from base_placement.core.carving import DepthView
    from base_placement.core.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="intrinsics say"):
        DepthView(np.zeros((10, 10)), K, T)
    with pytest.raises(InvalidInputError, match="4x4"):
        DepthView(_wall(2.0), K, np.eye(3))

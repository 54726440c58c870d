import math

import numpy as np
import pytest

from base_placement import CameraIntrinsics, depth_to_points
from base_placement.core.camera import look_at, pixel_rays
from base_placement.core.errors import InvalidInputError


def test_from_fovy():
    k = CameraIntrinsics.from_fovy(640, 480, math.radians(45))
    assert k.fy == pytest.approx(240 / math.tan(math.radians(22.5)))
    assert (k.cx, k.cy) == (319.5, 239.5)


def test_look_at_axes_are_optical():
    T = look_at((0, -2, 1), (0, 0, 1))
    assert np.allclose(T[:3, 2], [0, 1, 0])   # z forward
    assert np.allclose(T[:3, 0], [1, 0, 0])   # x right
    assert np.allclose(T[:3, 1], [0, 0, -1])  # y down
    assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3))


def test_depth_round_trip_through_known_points():
    k = CameraIntrinsics.from_fovy(8, 6, math.radians(60))
    T = look_at((1.0, 2.0, 1.5), (1.0, 4.0, 1.5))
    depth = np.full((6, 8), 2.0)
    depth[0, 0], depth[1, 1], depth[2, 2] = 0.0, np.nan, np.inf
    pts, dropped = depth_to_points(depth, k, T)
    assert dropped == 3 and pts.shape == (45, 3)
    # every valid pixel at depth 2 lies on the plane y = 4 (2 m in front of the camera)
    assert np.allclose(pts[:, 1], 4.0)
    dirs, axis = pixel_rays(k, T)
    assert np.allclose(np.linalg.norm(dirs, axis=1), 1.0)
    # range * axis component = depth: the ray through pixel (v=5, u=7) hits that same point
    p = T[:3, 3] + dirs[5 * 8 + 7] * (2.0 / axis[5 * 8 + 7])
    assert np.allclose(p, pts[-1])


def test_depth_shape_mismatch():
    k = CameraIntrinsics.from_fovy(8, 6, 1.0)
    with pytest.raises(InvalidInputError, match="intrinsics"):
        depth_to_points(np.ones((8, 6)), k, np.eye(4))

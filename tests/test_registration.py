"""A later look registered onto the first: the drive's localisation error measured and undone."""

import math
from dataclasses import replace

import numpy as np
import pytest

from base_placement.core.camera import depth_to_points, look_at
from base_placement.registration import register_look, registered_frame
from base_placement.synthetic import TABLE_HEIGHT, dining_scene, raycast_depth

TARGET = np.array([0.2, -0.2, TABLE_HEIGHT + 0.05])


def _planar(yaw, dx, dy):
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = dx, dy
    return T


def _looks(error):
    """The dining scene from the head camera (the reference) and from a viewpoint nearer the
    table, the latter placed in the map by a pose estimate off by ``error`` (4x4)."""
    first = dining_scene(seed=2, width=320, height=240)
    second = replace(first, T_map_camera=look_at((0.9, -1.3, 1.05), (0.1, -0.2, TABLE_HEIGHT)))
    reference, _ = depth_to_points(raycast_depth(first), first.intrinsics, first.T_map_camera)
    believed = error @ second.T_map_camera
    points, _ = depth_to_points(raycast_depth(second), second.intrinsics, believed)
    return reference, points, second, believed


def test_the_drives_error_is_measured_and_undone():
    error = _planar(math.radians(1.5), 0.04, -0.03)            # the estimate is off by this
    reference, points, second, believed = _looks(error)
    reg = register_look(reference, points, TARGET)
    assert reg.accepted, reg.why
    assert reg.fitness > 0.5 and reg.rmse < 0.02  # 2 cm cubes matched
    # the correction undoes the error where it matters, at the place both looked at
    p = np.append(TARGET, 1.0)
    assert np.linalg.norm((reg.T @ error @ p)[:3] - TARGET) < 0.01
    assert reg.yaw == pytest.approx(-math.radians(1.5), abs=math.radians(0.3))

    class Frame:  # a frame of any kind: its camera pose is corrected
        rgb, depth, intrinsics, T_map_camera = None, raycast_depth(second), second.intrinsics, believed

    fixed = registered_frame(Frame(), reg)
    assert np.linalg.norm(fixed.T_map_camera[:3, 3] - second.T_map_camera[:3, 3]) < 0.02


def test_a_look_without_error_is_left_where_it_is():
    reference, points, _, _ = _looks(np.eye(4))
    reg = register_look(reference, points, TARGET)
    assert abs(reg.yaw) < math.radians(0.5) and np.hypot(*reg.shift) < 0.015  # the fit's own spread
    assert not reg.accepted and "left as it was" in reg.why and np.array_equal(reg.T, np.eye(4))


def test_a_registration_is_refused_without_points_or_beyond_a_drives_error():
    reference, points, _, _ = _looks(np.eye(4))
    thin = register_look(reference[:50], points, TARGET)
    assert not thin.accepted and "too few points" in thin.why and np.array_equal(thin.T, np.eye(4))
    capped = register_look(reference, points, TARGET, max_shift=0.0, max_turn=0.0)
    assert not capped.accepted and "beyond a drive's error" in capped.why

    class Frame:
        rgb, depth, intrinsics, T_map_camera = None, None, None, np.eye(4)

    frame = Frame()
    assert registered_frame(frame, capped) is frame  # a refused registration changes nothing

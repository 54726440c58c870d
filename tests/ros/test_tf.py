"""The bag tf buffer: chains, static edges, interpolation and its limits."""

import math

import numpy as np
import pytest

from base_placement.ros.convert import pose2d_to_matrix
from base_placement.core.pose import Pose2D
from base_placement.ros.tf import TransformBuffer, TransformLookupError

S = 1_000_000_000


def buffer():
    tf = TransformBuffer(tolerance_s=0.25)
    tf.add("map", "odom", 0, pose2d_to_matrix(Pose2D(1.0, 0.0, 0.0)), static=True)
    tf.add("odom", "base_link", 4 * S, pose2d_to_matrix(Pose2D(0.0, 0.0, 0.0)))
    tf.add("odom", "base_link", 6 * S, pose2d_to_matrix(Pose2D(2.0, 0.0, math.pi / 2)))
    T_base_cam = np.eye(4)
    T_base_cam[:3, 3] = (0.1, 0.0, 1.2)
    tf.add("/base_link", "/head_camera", 0, T_base_cam, static=True)
    return tf


def test_chain_interpolates_translation_and_rotation_between_samples():
    T = buffer().lookup("map", "head_camera", 5 * S)
    # base at odom (1, 0), yaw pi/4 halfway; camera 0.1 m ahead of it, 1.2 m up
    expected = pose2d_to_matrix(Pose2D(2.0, 0.0, math.pi / 4))
    expected[:3, 3] += (0.1 * math.cos(math.pi / 4), 0.1 * math.sin(math.pi / 4), 1.2)
    assert np.allclose(T, expected)


def test_inverse_and_sibling_lookups():
    tf = buffer()
    T = tf.lookup("head_camera", "map", 4 * S)
    assert np.allclose(T @ tf.lookup("map", "head_camera", 4 * S), np.eye(4))
    assert np.allclose(tf.lookup("odom", "odom", 0), np.eye(4))


def test_outside_the_samples_uses_the_nearest_within_tolerance_only():
    tf = buffer()
    assert np.allclose(tf.lookup("odom", "base_link", int(6.2 * S)),
                       tf.lookup("odom", "base_link", 6 * S))
    with pytest.raises(TransformLookupError, match="tolerance"):
        tf.lookup("odom", "base_link", 7 * S)


def test_unconnected_frames_name_the_known_ones():
    with pytest.raises(TransformLookupError, match="no transform from 'laser' to 'map'.*base_link"):
        buffer().lookup("map", "laser", 5 * S)

import numpy as np

from base_placement.gesture import poses
from base_placement.gesture.hand_model import (
    HandShape,
    camera_rotation,
    hand_points,
    project,
)


def test_open_hand_geometry():
    rng = np.random.default_rng(0)
    pose = poses.scan(50, rng)
    pts = hand_points(HandShape.mean(50), pose)
    assert pts.shape == (50, 21, 3)
    np.testing.assert_allclose(pts[:, 0], 0.0)
    # Extended fingers: tips farther from the wrist than their knuckles, pointing along +y.
    for tip, mcp in ((8, 5), (12, 9), (16, 13), (20, 17)):
        assert np.all(np.linalg.norm(pts[:, tip], axis=1) > np.linalg.norm(pts[:, mcp], axis=1) + 0.05)
    # Bone lengths are preserved by the kinematics.
    np.testing.assert_allclose(np.linalg.norm(pts[:, 6] - pts[:, 5], axis=1), HandShape.mean().bones[0, 1, 0])


def test_fist_tips_near_palm():
    rng = np.random.default_rng(1)
    pts = hand_points(HandShape.sample(50, rng), poses.stop(50, rng))
    palm = np.linalg.norm(pts[:, 9], axis=1)
    for tip in (8, 12, 16, 20):
        assert np.all(np.linalg.norm(pts[:, tip], axis=1) < 0.95 * palm + 0.01)
        assert np.all(pts[:, tip, 2] > 0.0)  # curled towards the palm side


def test_rotation_is_proper_and_palm_faces_camera():
    R = camera_rotation(np.array([0.3]), np.array([2.0]), np.array([-0.4]))
    np.testing.assert_allclose(R[0] @ R[0].T, np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(R[0]), 1.0)
    R0 = camera_rotation(np.zeros(1), np.zeros(1), np.zeros(1))[0]
    assert R0 @ np.array([0, 0, 1.0]) @ np.array([0, 0, 1.0]) < 0  # palm normal towards the camera
    assert (R0 @ np.array([0, 1.0, 0]))[1] < 0  # fingers up in the image


def test_projection_pinhole():
    p = np.array([[[0.1, -0.2, 2.0]]])
    uv = project(p, np.array([500.0]), np.array([[320.0, 240.0]]))
    np.testing.assert_allclose(uv[0, 0], [345.0, 190.0])

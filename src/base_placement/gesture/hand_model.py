"""A parametric 3D hand that renders MediaPipe-style landmark sets (the synthetic training data).

Hand frame (metres, right-handed): origin at the wrist (landmark 0), +y from the wrist towards the
middle finger's knuckle, +x towards the thumb side (radial), +z out of the palm (for a right hand;
a left hand is the mirror image x -> -x). Fingers flex towards +z; the thumb flexes across the palm
(towards -x and +z).

Landmark order is MediaPipe's: 0 wrist; 1-4 thumb CMC, MCP, IP, tip; 5-8 index MCP, PIP, DIP, tip;
9-12 middle; 13-16 ring; 17-20 pinky.

Everything is vectorised over a batch of hands: a :class:`HandShape` (bone lengths and knuckle
positions, sampled per hand) and a :class:`HandPose` (joint angles in radians) give points
(N, 21, 3) in the hand frame; :func:`camera_rotation` / :func:`project` put them in front of a
pinhole camera (optical frame: x right, y down, z forward) and return pixels (u right, v down).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_LANDMARKS = 21
#: Landmark indices of each finger's chain, thumb first (CMC/MCP, ..., tip).
FINGERS = ((1, 2, 3, 4), (5, 6, 7, 8), (9, 10, 11, 12), (13, 14, 15, 16), (17, 18, 19, 20))

# Mean adult proportions (metres): knuckles (x, y, z) of thumb CMC, index, middle, ring, pinky MCP,
# and (proximal, middle, distal) bone lengths; thumb: metacarpal, proximal, distal.
_KNUCKLES = np.array([[0.026, 0.036, 0.008], [0.024, 0.090, 0.0], [0.002, 0.094, 0.0],
                      [-0.018, 0.088, 0.002], [-0.035, 0.078, 0.004]])
_BONES = np.array([[0.042, 0.034, 0.026], [0.043, 0.025, 0.022], [0.047, 0.029, 0.023],
                   [0.044, 0.027, 0.022], [0.034, 0.020, 0.020]])


@dataclass(frozen=True)
class HandShape:
    """Per-hand anatomy: ``knuckles`` (N, 5, 3) = thumb CMC and the four MCPs in the hand frame,
    ``bones`` (N, 5, 3) bone lengths (m) of each finger's three segments, thumb first."""

    knuckles: np.ndarray
    bones: np.ndarray

    @staticmethod
    def sample(n: int, rng: np.random.Generator) -> HandShape:
        """Random adult and adolescent hands: overall size 0.8-1.2, per-bone proportions +-12 %,
        knuckle positions +-4 mm, a palm arch of up to 1 cm towards the palm side."""
        size = rng.uniform(0.8, 1.2, (n, 1, 1))
        width = rng.uniform(0.88, 1.12, (n, 1, 1))  # palm width relative to its length
        knuckles = np.broadcast_to(_KNUCKLES, (n, 5, 3)).copy()
        knuckles[..., 0] *= width[..., 0]
        knuckles = knuckles + rng.normal(0.0, 0.002, (n, 5, 3)).clip(-0.004, 0.004)
        arch = rng.uniform(0.0, 0.010, (n, 1))
        knuckles[:, 1:, 2] += arch * np.array([0.3, 0.0, 0.4, 1.0])  # ring and pinky cup forward
        bones = _BONES * rng.uniform(0.88, 1.12, (n, 5, 3))
        return HandShape(knuckles * size, bones * size)

    @staticmethod
    def mean(n: int = 1) -> HandShape:
        """``n`` copies of the average hand."""
        return HandShape(np.broadcast_to(_KNUCKLES, (n, 5, 3)).copy(),
                         np.broadcast_to(_BONES, (n, 5, 3)).copy())


@dataclass(frozen=True)
class HandPose:
    """Joint angles (radians) of N hands.

    ``spread`` (N, 4): MCP abduction of index..pinky in the palm plane, positive towards the thumb.
    ``flex`` (N, 4, 3): MCP, PIP, DIP flexion of index..pinky (towards the palm; negative MCP =
    hyperextension). Thumb: ``thumb_yaw`` (N,) radial abduction of the metacarpal in the palm plane
    from the +y axis, ``thumb_lift`` (N,) palmar abduction out of the plane towards +z,
    ``thumb_flex`` (N, 2) MCP and IP flexion across the palm.
    """

    spread: np.ndarray
    flex: np.ndarray
    thumb_yaw: np.ndarray
    thumb_lift: np.ndarray
    thumb_flex: np.ndarray

    def __len__(self) -> int:
        return int(self.flex.shape[0])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def hand_points(shape: HandShape, pose: HandPose) -> np.ndarray:
    """The 21 landmarks (N, 21, 3) of posed hands in the hand frame (metres)."""
    n = len(pose)
    out = np.zeros((n, N_LANDMARKS, 3))
    z = np.array([0.0, 0.0, 1.0])
    # Index..pinky: planar chains in the plane spanned by the spread direction d and the palm normal.
    d = np.stack([np.sin(pose.spread), np.cos(pose.spread), np.zeros_like(pose.spread)], axis=-1)
    theta = np.cumsum(pose.flex, axis=-1)  # (N, 4, 3) absolute bone angles from d towards +z
    seg = np.cos(theta)[..., None] * d[:, :, None, :] + np.sin(theta)[..., None] * z
    seg = seg * shape.bones[:, 1:, :, None]
    chain = shape.knuckles[:, 1:, None, :] + np.concatenate(
        [np.zeros((n, 4, 1, 3)), np.cumsum(seg, axis=2)], axis=2)  # (N, 4, 4, 3)
    out[:, 5:] = chain.reshape(n, 16, 3)
    # Thumb: metacarpal direction from yaw and lift, then MCP/IP flexion across the palm.
    u0 = np.stack([np.sin(pose.thumb_yaw), np.cos(pose.thumb_yaw), np.zeros(n)], axis=-1)
    u = np.cos(pose.thumb_lift)[:, None] * u0 + np.sin(pose.thumb_lift)[:, None] * z
    across = _unit(np.array([-0.75, 0.0, 0.66]))
    w = across - np.sum(across * u, axis=-1, keepdims=True) * u
    w = _unit(w)
    phi = np.concatenate([np.zeros((n, 1)), np.cumsum(pose.thumb_flex, axis=-1)], axis=-1)  # (N, 3)
    tseg = np.cos(phi)[..., None] * u[:, None, :] + np.sin(phi)[..., None] * w[:, None, :]
    tseg = tseg * shape.bones[:, 0, :, None]
    out[:, 1] = shape.knuckles[:, 0]
    out[:, 2:5] = shape.knuckles[:, 0, None, :] + np.cumsum(tseg, axis=1)
    return out


def rotation_x(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, i = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([i, o, o], -1), np.stack([o, c, -s], -1), np.stack([o, s, c], -1)], -2)


def rotation_y(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, i = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, o, s], -1), np.stack([o, i, o], -1), np.stack([-s, o, c], -1)], -2)


def rotation_z(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, i = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, -s, o], -1), np.stack([s, c, o], -1), np.stack([o, o, i], -1)], -2)


#: Hand frame -> camera optical frame for an upright right hand with its palm facing the camera:
#: fingers up (-y in the image), palm normal towards the camera (-z), thumb to the image right.
PALM_TO_CAMERA = np.diag([1.0, -1.0, -1.0])


def camera_rotation(roll: np.ndarray, yaw: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) hand frame -> optical frame.

    Starting from :data:`PALM_TO_CAMERA`: ``pitch`` tips the fingers towards (+) or away from the
    camera about the hand's x axis, ``yaw`` turns the hand about its own long axis (pi shows the
    back of the hand), ``roll`` spins it in the image plane (about the optical axis).
    """
    return rotation_z(roll) @ PALM_TO_CAMERA @ rotation_y(yaw) @ rotation_x(-pitch)


def project(points_cam: np.ndarray, focal: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Pinhole projection of optical-frame points (N, K, 3) -> pixels (N, K, 2), u right, v down.

    ``focal`` (N,) pixels, ``centre`` (N, 2) principal point. Points must have z > 0.
    """
    z = points_cam[..., 2:3]
    return focal[:, None, None] * points_cam[..., :2] / z + centre[:, None, :]

"""The virtual operator's body as MuJoCo geoms: torso, head, upper arm, forearm, palm and the
bones of the five fingers, posed like the synthetic hand so the head camera sees them.

Every scene carries :data:`N_GEOMS` capsules named ``operator_*`` on the world body
(:func:`body_mjcf`; no collisions, not in the map: ``contype = conaffinity = 0``), parked below
the floor where no camera sees them. :func:`pose_body` moves them (``model.geom_pos``,
``geom_quat``, ``geom_size``) so that the hand's bones join the 21 landmarks (map frame, metres)
and the arm runs from the shoulder through an elbow to the wrist; the head camera's RGB, depth
and segmentation then contain the person, who hides what is behind them. :func:`body_landmarks`
reads the 21 landmarks back from the geoms' poses (the ends of the finger bones), so what the
camera is given is what it sees. :func:`park_body` hides the body again.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import mujoco
import numpy as np

PREFIX = "operator_"
#: Bones of the hand between landmarks (MediaPipe order), then the palm's web.
FINGER_BONES = ((0, 1), (1, 2), (2, 3), (3, 4), (5, 6), (6, 7), (7, 8), (9, 10), (10, 11), (11, 12),
                (13, 14), (14, 15), (15, 16), (17, 18), (18, 19), (19, 20))
PALM_BONES = ((0, 5), (0, 9), (0, 13), (0, 17), (5, 9), (9, 13), (13, 17))
BODY_PARTS = ("upper_arm", "forearm", "torso", "head")
N_GEOMS = len(FINGER_BONES) + len(PALM_BONES) + len(BODY_PARTS)
FINGER_RADIUS = 0.0085      # m; the thumb's bones are a little thicker
THUMB_RADIUS = 0.010
PALM_RADIUS = 0.015
ARM_RADII = (0.045, 0.035)  # upper arm, forearm
ARM_LENGTHS = (0.30, 0.27)  # shoulder-elbow, elbow-wrist (m)
TORSO_RADIUS = 0.16
HEAD_RADIUS = 0.10
SHOULDER_OFFSET = 0.19      # m from the body's axis to the shoulder
PARKED = np.array([0.0, 0.0, -3.0])
SKIN = "0.86 0.67 0.55 1"
SHIRT = "0.24 0.33 0.52 1"


def _names() -> list[str]:
    return ([f"{PREFIX}bone_{a}_{b}" for a, b in FINGER_BONES] + [f"{PREFIX}palm_{a}_{b}" for a, b in PALM_BONES]
            + [PREFIX + p for p in BODY_PARTS])


def body_mjcf() -> str:
    """The body's capsules (children of ``<worldbody>``), parked. A non-identity initial
    orientation keeps MuJoCo from treating them as aligned with the world frame, so later pose
    changes take effect."""
    out = []
    for name in _names():
        rgba = SHIRT if name.endswith(("torso", "upper_arm")) else SKIN
        out.append(f'<geom name="{name}" type="capsule" size="0.005 0.005" pos="{PARKED[0]} {PARKED[1]} {PARKED[2]}" '
                   f'euler="90 0 0" contype="0" conaffinity="0" group="0" rgba="{rgba}"/>')
    return "".join(out)


@dataclass(frozen=True)
class BodyPose:
    """Where the operator is: the hand's 21 landmarks (21, 3), the shoulder (3,) and the foot of
    the body's axis (3,) on the floor, map frame, metres."""

    landmarks: np.ndarray
    shoulder: np.ndarray
    body_base: np.ndarray


def body_base(shoulder: np.ndarray, facing: np.ndarray, left_handed: bool) -> np.ndarray:
    """The foot (on the floor) of the body's axis for a pointing ``shoulder`` (3,) of a person
    facing ``facing`` (3,; its horizontal part counts): the shoulder is :data:`SHOULDER_OFFSET`
    to the side of the pointing hand."""
    f = np.array([facing[0], facing[1], 0.0])
    f /= np.linalg.norm(f) + 1e-12
    right = np.cross(f, [0.0, 0.0, 1.0])
    base = np.asarray(shoulder, float) - (-1.0 if left_handed else 1.0) * SHOULDER_OFFSET * right
    return np.array([base[0], base[1], 0.0])


def elbow(shoulder: np.ndarray, wrist: np.ndarray) -> np.ndarray:
    """The elbow (3,) of an arm of :data:`ARM_LENGTHS` from ``shoulder`` to ``wrist``, bent
    downwards (a straight arm when the wrist is out of reach)."""
    lu, lf = ARM_LENGTHS
    v = wrist - shoulder
    d = float(np.linalg.norm(v))
    u = v / (d + 1e-12)
    if d >= lu + lf - 1e-6:
        return shoulder + u * d * lu / (lu + lf)
    a = (lu * lu - lf * lf + d * d) / (2 * d)
    h = np.sqrt(max(lu * lu - a * a, 0.0))
    down = np.array([0.0, 0.0, -1.0]) - np.dot([0.0, 0.0, -1.0], u) * u
    if np.linalg.norm(down) < 1e-6:
        down = np.cross(u, [1.0, 0.0, 0.0])
    return shoulder + a * u + h * down / np.linalg.norm(down)


def _capsule(a: np.ndarray, b: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """pos (3,), quat (4,) with the capsule's z along a -> b, size (3,)."""
    v = b - a
    length = float(np.linalg.norm(v))
    z = v / length if length > 1e-9 else np.array([0.0, 0.0, 1.0])
    quat = np.zeros(4)
    mujoco.mju_quatZ2Vec(quat, z)
    return (a + b) / 2, quat, np.array([radius, max(length / 2, 1e-4), 0.0])


def _geom_ids(model: mujoco.MjModel) -> np.ndarray:
    ids = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in _names()])
    if np.any(ids < 0):
        raise LookupError("this world has no operator body (scene_mjcf adds it)")
    return ids


def has_body(model: mujoco.MjModel) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, _names()[0]) >= 0


def pose_body(world, pose: BodyPose) -> None:
    """Move the body's capsules to ``pose`` and update the geoms' world poses."""
    m, d = world.model, world.data
    ids = _geom_ids(m)
    p = np.asarray(pose.landmarks, float)
    shoulder = np.asarray(pose.shoulder, float)
    segs = [(p[a], p[b], THUMB_RADIUS if a < 5 and b < 5 else FINGER_RADIUS) for a, b in FINGER_BONES]
    segs += [(p[a], p[b], PALM_RADIUS) for a, b in PALM_BONES]
    el = elbow(shoulder, p[0])
    base = np.asarray(pose.body_base, float)
    top = np.array([base[0], base[1], shoulder[2] - 0.05])
    segs += [(shoulder, el, ARM_RADII[0]), (el, p[0], ARM_RADII[1]),
             (base + [0.0, 0.0, TORSO_RADIUS], top, TORSO_RADIUS),
             (top + [0.0, 0.0, 0.17], top + [0.0, 0.0, 0.23], HEAD_RADIUS)]
    for g, (a, b, r) in zip(ids, segs):
        m.geom_pos[g], m.geom_quat[g], m.geom_size[g] = _capsule(a, b, r)
        m.geom_rbound[g] = m.geom_size[g][0] + m.geom_size[g][1]
    mujoco.mj_kinematics(m, d)


def park_body(world) -> None:
    """Hide the body below the floor."""
    m = world.model
    for g in _geom_ids(m):
        m.geom_pos[g] = PARKED
        m.geom_size[g] = [0.005, 0.005, 0.0]
        m.geom_rbound[g] = 0.01
    mujoco.mj_kinematics(m, world.data)


@contextmanager
def posed(world, pose: BodyPose):
    """The body posed for the ``with`` block, parked afterwards."""
    pose_body(world, pose)
    try:
        yield
    finally:
        park_body(world)


def body_landmarks(world) -> np.ndarray:
    """The 21 hand landmarks (21, 3) map frame, read back from the finger bones' geom poses (each
    bone's two ends; a landmark shared by bones is their mean)."""
    m, d = world.model, world.data
    ids = _geom_ids(m)[: len(FINGER_BONES) + len(PALM_BONES)]
    acc, count = np.zeros((21, 3)), np.zeros(21)
    for g, (a, b) in zip(ids, FINGER_BONES + PALM_BONES):
        z = d.geom_xmat[g].reshape(3, 3)[:, 2]
        half = m.geom_size[g][1]
        for k, end in ((a, -1.0), (b, 1.0)):
            acc[k] += d.geom_xpos[g] + end * half * z
            count[k] += 1
    return acc / count[:, None]


def body_geom_ids(model: mujoco.MjModel) -> np.ndarray:
    """Geom ids of the whole body (hand first, then arm, torso, head)."""
    return _geom_ids(model)

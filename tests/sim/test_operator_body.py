"""The operator's body: parked out of sight, posed like the synthetic hand, seen by the head camera."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from base_placement.gesture.hand_model import HandShape
from base_placement.sim import camera as cam
from base_placement.sim.operator import CameraView, point_pose, pointing_hand
from base_placement.sim.operator_body import (
    ARM_LENGTHS,
    N_GEOMS,
    BodyPose,
    body_base,
    body_geom_ids,
    body_landmarks,
    elbow,
    posed,
)
from base_placement.sim.scene import default_scene
from base_placement.sim.world import build_world


@pytest.fixture(scope="module")
def world():
    w = build_world(default_scene(cell=(1, 1), seed=0), seed=0)
    cam.look_at(w, [0.0, 0.0, 0.74])
    return w


def _pose(world):
    shoulder = np.array([0.45, 0.75, 1.38])
    target = world.object_position("target")
    u = (target - shoulder) / np.linalg.norm(target - shoulder)
    lm = pointing_hand(HandShape.mean(1), point_pose(np.random.default_rng(0)), False, shoulder + 0.6 * u, u, 0.0)
    return BodyPose(lm, shoulder, body_base(shoulder, u, False))


def test_parked_body_is_out_of_sight_and_out_of_the_map(world):
    ids = body_geom_ids(world.model)
    assert len(ids) == N_GEOMS
    assert not np.isin(cam.capture(world).segmentation, ids).any()
    assert np.all(world.model.geom_contype[ids] == 0) and np.all(world.model.geom_conaffinity[ids] == 0)


def test_posed_body_carries_the_landmarks_and_is_seen(world):
    pose = _pose(world)
    ids = body_geom_ids(world.model)
    with posed(world, pose):
        np.testing.assert_allclose(body_landmarks(world), pose.landmarks, atol=1e-9)
        frame = cam.capture(world)
    assert np.isin(frame.segmentation, ids).sum() > 500
    # the index fingertip's pixel shows the finger, at the finger's depth
    uv, z = CameraView(frame.intrinsics, frame.T_map_camera).project(pose.landmarks)
    u, v = np.round(uv[7]).astype(int)
    assert frame.segmentation[v, u] in ids
    assert abs(frame.depth[v, u] - z[7]) < 0.02
    # parked again afterwards
    assert not np.isin(cam.capture(world).segmentation, ids).any()


def test_elbow_keeps_the_arm_lengths():
    s, w = np.array([0.0, 0.0, 1.4]), np.array([0.4, 0.1, 1.2])
    e = elbow(s, w)
    assert np.linalg.norm(e - s) == pytest.approx(ARM_LENGTHS[0])
    assert np.linalg.norm(w - e) == pytest.approx(ARM_LENGTHS[1])
    assert e[2] < (s[2] + w[2]) / 2  # bent downwards
    far = np.array([1.0, 0.0, 1.4])
    assert np.allclose(np.cross(elbow(s, far) - s, far - s), 0.0)  # out of reach: straight

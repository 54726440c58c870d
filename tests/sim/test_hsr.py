"""The HSR-like robot model alone: it compiles, its limits and heights are as documented, and
its base holds still and moves in world axes."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

from base_placement.core.errors import InvalidParameterError
from base_placement.core.pose import Pose2D
from base_placement.sim import hsr


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(hsr.standalone_robot_xml())


def _joint_range(model: mujoco.MjModel, name: str) -> tuple[float, float]:
    jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
    assert jid >= 0, name
    return tuple(model.jnt_range[jid])


def test_model_compiles_with_the_contract_physics(model: mujoco.MjModel) -> None:
    assert model.opt.timestep == pytest.approx(0.002)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio == pytest.approx(10.0)
    idx = hsr.robot_index(model)
    assert idx.base_qpos.shape == (3,) and idx.arm_qpos.shape == (5,)


def test_joint_ranges_are_the_documented_ones(model: mujoco.MjModel) -> None:
    spec = hsr.HSRSpec()
    expected = {
        "arm_lift_joint": (0.0, 0.69),
        "arm_flex_joint": spec.arm_flex_range,
        "arm_roll_joint": spec.arm_roll_range,
        "wrist_flex_joint": spec.wrist_flex_range,
        "wrist_roll_joint": spec.wrist_roll_range,
        "head_pan_joint": spec.head_pan_range,
        "head_tilt_joint": spec.head_tilt_range,
        "hand_l_finger_joint": (0.0, spec.finger_stroke),
    }
    for name, (lo, hi) in expected.items():
        assert _joint_range(model, name) == pytest.approx((lo, hi)), name
    # Real HSR figures the spec promises.
    assert spec.base_radius == pytest.approx(0.215, abs=0.006)
    assert spec.shoulder_to_grasp == pytest.approx(0.59, abs=0.005)
    assert spec.arm_offset_y == pytest.approx(0.078)
    assert spec.max_opening > 0.10


def test_head_camera_height_and_intrinsics(model: mujoco.MjModel) -> None:
    spec = hsr.HSRSpec()
    data = mujoco.MjData(model)
    hsr.reset_robot(model, data, Pose2D(0.3, -0.2, 1.0))
    idx = hsr.robot_index(model)
    data.qpos[idx.head_qpos] = 0.0
    mujoco.mj_forward(model, data)
    cam_z = data.cam_xpos[idx.camera][2]
    assert cam_z == pytest.approx(spec.camera_height_at_zero_tilt, abs=1e-6)
    assert 1.0 <= cam_z <= 1.1
    assert model.cam_fovy[idx.camera] == pytest.approx(45.0)
    assert tuple(model.cam_resolution[idx.camera]) == (640, 480)
    # At zero pan/tilt the optical z axis is the base's heading, optical y points down.
    r_optical = data.cam_xmat[idx.camera].reshape(3, 3) @ hsr.MUJOCO_CAMERA_TO_OPTICAL
    assert r_optical[:, 2] == pytest.approx([math.cos(1.0), math.sin(1.0), 0.0], abs=1e-9)
    assert r_optical[:, 1] == pytest.approx([0.0, 0.0, -1.0], abs=1e-9)


def test_base_holds_still_with_zero_command(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    hsr.reset_robot(model, data, Pose2D(0.5, -1.0, 0.7))
    start = data.qpos.copy()
    for _ in range(1000):  # 2 s
        mujoco.mj_step(model, data)
    idx = hsr.robot_index(model)
    assert np.abs(data.qpos[idx.base_qpos] - start[idx.base_qpos]).max() < 1e-3
    assert np.abs(data.qpos - start).max() < 1e-3  # the arm holds its stowed pose too
    assert hsr.base_pose(model, data).distance_to(Pose2D(0.5, -1.0)) < 1e-3
    assert data.ncon == 0  # hovering 5 mm above the floor, and no self-contacts


def test_base_velocity_commands_are_world_frame(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    hsr.reset_robot(model, data, Pose2D(0.0, 0.0, math.pi / 2))  # facing +y
    idx = hsr.robot_index(model)
    data.ctrl[idx.base_ctrl] = (0.2, 0.0, 0.0)
    for _ in range(500):  # 1 s
        mujoco.mj_step(model, data)
    pose = hsr.base_pose(model, data)
    assert pose.x == pytest.approx(0.2, abs=0.01)  # moved along world x although facing +y
    assert abs(pose.y) < 1e-3
    assert pose.yaw == pytest.approx(math.pi / 2, abs=1e-3)


def test_robot_geoms_are_told_from_world_geoms(model: mujoco.MjModel) -> None:
    mask = hsr.robot_geom_mask(model)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, i) for i in range(model.ngeom)]
    assert not mask[names.index("floor")]
    assert mask.sum() == model.ngeom - 1
    assert all(n.startswith("hsr_") for n, m in zip(names, mask) if m)
    # Robot geoms collide with default world geoms but never with each other.
    assert set(model.geom_contype[mask]) == {2} and set(model.geom_conaffinity[mask]) == {1}


def test_stowed_arm_stays_over_the_base_and_out_of_the_camera_view(model: mujoco.MjModel) -> None:
    spec = hsr.HSRSpec()
    data = mujoco.MjData(model)
    hsr.reset_robot(model, data, Pose2D(0.0, 0.0, 0.0))
    idx = hsr.robot_index(model)
    grasp = data.site_xpos[idx.grasp_site]
    assert math.hypot(grasp[0], grasp[1]) < spec.base_radius
    assert grasp[2] < 0.74  # below a dining table top, under the camera


def test_gripper_closes_with_the_documented_force() -> None:
    spec = hsr.HSRSpec()
    box = """<body name="object_probe" pos="0.44 0.078 0.6"><freejoint/>
      <geom name="object_probe" type="box" size="0.02 0.02 0.02" mass="0.1" condim="4"/></body>"""
    model = mujoco.MjModel.from_xml_string(hsr.standalone_robot_xml(spec, worldbody=box))
    model.opt.gravity[:] = 0.0  # keep the probe floating where the hand is
    data = mujoco.MjData(model)
    hsr.reset_robot(model, data, Pose2D(0.0, 0.0, 0.0))
    idx = hsr.robot_index(model)
    arm = np.array([0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0])  # hand pointing down
    data.qpos[idx.arm_qpos] = arm
    data.ctrl[idx.arm_ctrl] = arm
    data.qpos[idx.finger_qpos] = spec.finger_stroke
    data.ctrl[idx.gripper_ctrl] = spec.finger_stroke
    mujoco.mj_forward(model, data)
    probe = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "object_probe")
    data.qpos[model.jnt_qposadr[model.body_jntadr[probe]] : model.jnt_qposadr[model.body_jntadr[probe]] + 3] = (
        data.site_xpos[idx.grasp_site]
    )
    data.ctrl[idx.gripper_ctrl] = 0.0
    for _ in range(500):
        mujoco.mj_step(model, data)
    touch = [data.sensor(f"hsr_hand_{s}_pad_touch").data[0] for s in "lr"]
    assert touch == pytest.approx([spec.grip_force_n, spec.grip_force_n], rel=0.15)
    assert data.qpos[idx.finger_qpos] == pytest.approx([0.018, 0.018], abs=0.002)


def test_spec_rejects_nonsense() -> None:
    with pytest.raises(InvalidParameterError, match="base_radius"):
        hsr.HSRSpec(base_radius=0.0)

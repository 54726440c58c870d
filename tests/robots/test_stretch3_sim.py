"""The simulated Stretch 3 (robots/stretch3/sim_model.py) and its pickup (robots/stretch3/pickup.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("stretch_urdf")

from base_placement.core.pose import Pose2D  # noqa: E402
from base_placement.robots.stretch3 import sim_model  # noqa: E402
from base_placement.robots.stretch3.pickup import pickup  # noqa: E402
from base_placement.sim import camera  # noqa: E402
from base_placement.sim.robot_models import sim_robot  # noqa: E402
from base_placement.sim.scene import default_scene  # noqa: E402
from base_placement.sim.world import build_world  # noqa: E402

#: The default scene's target box (5 x 5 x 10 cm) stands at (0, -0.8) on the table top (0.74 m),
#: 10 cm from the table's end (y = -0.9). The robot stands beyond that end, facing -x, so its
#: right side (the arm) is to the box at ``D`` from the base centre.
TARGET_XY = (0.0, -0.8)


def _beside(distance: float, scene=None, yaw: float = math.pi, **kwargs):
    scene = scene if scene is not None else default_scene()
    pose = Pose2D(TARGET_XY[0], TARGET_XY[1] - distance, yaw)
    return build_world(scene, robot="stretch3", robot_start=pose, **kwargs)


@pytest.fixture(scope="module")
def world():
    return _beside(0.40)


def test_model_builds_in_world_with_the_conventions(world):
    m, d = world.model, world.data
    assert sim_robot("stretch3").name == "stretch3" and world.robot == "stretch3"
    assert world.robot_geom_ids.size >= 30
    base = m.body("stretch_base").id
    assert m.body_parentid[base] == 0
    for joint in ("base_x", "base_y", "base_yaw"):
        assert m.jnt_bodyid[m.joint(joint).id] == base
    assert [m.joint(j).id for j in ("base_x", "base_y", "base_yaw")] == sorted(
        m.joint(j).id for j in ("base_x", "base_y", "base_yaw"))
    assert d.xpos[base][2] == pytest.approx(0.005)  # held 5 mm above the floor
    assert all(m.geom_contype[g] == 2 and m.geom_conaffinity[g] == 1 for g in world.robot_geom_ids)
    assert world.robot_contacts(include_floor=True) == []
    assert m.opt.timestep == pytest.approx(0.002) and m.opt.impratio == pytest.approx(10.0)
    cam = m.camera("head_rgbd").id
    assert m.cam_fovy[cam] == pytest.approx(42.0) and tuple(m.cam_resolution[cam]) == (640, 480)
    assert np.allclose(d.cam_xpos[cam], d.xpos[m.body("camera_color_optical_frame").id])
    # stowed: lift 0.23, arm in, wrist folded over the base; every position actuator on its joint
    q = {a: d.qpos[world.qpos_adr[j]] for a, j in sim_model.POSITION_ACTUATORS.items()}
    assert q["lift"] == pytest.approx(0.23, abs=2e-3) and q["wrist_yaw"] == pytest.approx(3.4, abs=0.01)
    for name, value in q.items():
        assert d.ctrl[world.actuator_ids[name]] == pytest.approx(value, abs=0.01), name


def test_gripper_plane_is_measured_in_the_base_frame():
    w = _beside(0.40, yaw=0.0, settle_s=0.0)
    m, d = w.model, w.data
    base = m.body("stretch_base").id
    d.ctrl[w.actuator_ids["wrist_yaw"]] = 0.0  # unfold the wrist: the gripper straight along the arm
    w.settle(3.0)
    local = d.xmat[base].reshape(3, 3).T @ (d.xpos[m.body("link_grasp_center").id] - d.xpos[base])
    assert local[0] == pytest.approx(-0.0213, abs=2e-3)  # the gripper plane x = -0.0213 in base_link
    assert local[1] == pytest.approx(-0.415, abs=5e-3)  # arm retracted, wrist straight, along -y


def test_every_actuated_joint_reaches_its_command():
    w = _beside(0.40, yaw=0.0, settle_s=0.0)
    m, d = w.model, w.data
    goals = {}
    for name, joint in sim_model.POSITION_ACTUATORS.items():
        lo, hi = m.jnt_range[m.joint(joint).id]
        goals[name] = lo + 0.3 * (hi - lo) if name != "lift" else 0.9
        d.ctrl[w.actuator_ids[name]] = goals[name]
    w.settle(3.0)
    for name, joint in sim_model.POSITION_ACTUATORS.items():
        assert d.qpos[w.qpos_adr[joint]] == pytest.approx(goals[name], abs=0.01), name
    assert d.qpos[w.qpos_adr["joint_gripper_finger_left"]] == pytest.approx(goals["gripper"], abs=0.01)
    start = w.base_pose()
    w.set_base_velocity(0.2, 0.0, 0.0)  # world-frame x while the base faces +x
    w.settle(1.0)
    w.set_base_velocity(0.0, 0.0, 0.0)
    assert w.base_pose().x - start.x == pytest.approx(0.2, abs=0.02)
    assert abs(w.base_pose().y - start.y) < 0.005


def test_head_camera_sees_the_table():
    w = build_world(default_scene(), robot="stretch3", robot_start=Pose2D(0.0, -2.2, math.pi / 2))
    camera.look_at(w, w.object_position("target"))
    cap = camera.capture(w)
    on_table = np.isin(cap.segmentation, w.table_geom_ids)
    assert on_table.mean() > 0.05
    depth = cap.depth[on_table]
    assert (depth > 0.8).all() and (depth < 3.5).all()
    assert (cap.segmentation == w.object_geom_ids["target"]).sum() > 200


@pytest.mark.parametrize("distance, kind", [(0.40, "top"), (0.70, "side")])
def test_pick_succeeds_beside_the_table(distance, kind):
    w = _beside(distance)
    rest = w.object_position("target")
    result = pickup(w, rest)
    assert result.success, result.detail
    assert result.reason is None and result.grasp == kind
    assert result.lift_height_m > 0.08
    assert w.object_position("target")[2] - rest[2] == pytest.approx(result.lift_height_m)
    assert abs(result.turn_rad) < math.radians(5) and result.duration_s < 25.0


def test_pick_holds_a_heavier_object_and_is_deterministic():
    scene = default_scene()
    scene = dataclasses.replace(scene, target=dataclasses.replace(scene.target, mass=0.3))
    results = [pickup(w, w.object_position("target"), seed=3) for w in (_beside(0.40, scene), _beside(0.40, scene))]
    assert results[0].success, results[0].detail
    assert results[0] == results[1]


def test_out_of_reach_is_unreachable_without_moving():
    w = _beside(1.10)
    before = w.data.qpos.copy()
    result = pickup(w, w.object_position("target"))
    assert not result.success and result.reason == "unreachable" and result.grasp is None
    assert "extension" in result.detail and result.duration_s == 0.0
    assert np.array_equal(w.data.qpos, before)


def test_facing_away_is_unreachable():
    w = _beside(0.40, yaw=math.pi / 2)  # the arm points along the table's end, not at the box
    result = pickup(w, w.object_position("target"))
    assert result.reason == "unreachable" and "turn" in result.detail


def test_a_weak_grip_drops_the_object():
    w = _beside(0.70, spec=sim_model.StretchSimSpec(grip_force_n=0.3))
    result = pickup(w, w.object_position("target"))
    assert not result.success and result.reason == "dropped" and result.grasp == "side"


def test_the_static_check_sees_the_worlds_geoms():
    probe = '<geom name="probe_wall" type="box" size="0.1 0.01 0.1" pos="0 -0.86 0.84"/>'  # before the box
    w = _beside(0.70, extra_worldbody=probe)
    result = pickup(w, w.object_position("target"))
    assert result.reason == "unreachable" and "side: the arm meets" in result.detail


def test_a_penetrating_contact_is_a_collision():
    probe = '<geom name="probe_post" type="box" size="0.05 0.05 0.3" pos="0.1 -1.2 0.3"/>'  # inside the base
    w = _beside(0.40, extra_worldbody=probe, settle_s=0.0)
    result = pickup(w, w.object_position("target"))
    assert result.reason == "collision" and result.contact[1] == "probe_post"
    assert result.contact[0].startswith("stretch_")

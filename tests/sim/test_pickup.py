"""The pickup behaviour on a bench world (robot + the contract's table + one 5x5x10 cm box):
it succeeds from a good stand point, refuses what it cannot reach, detects collisions, and is
deterministic. Also the closed-form IK against the MuJoCo model it drives."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

from base_placement.core.errors import InvalidInputError, InvalidParameterError
from base_placement.core.pose import Pose2D
from base_placement.sim import hsr
from base_placement.sim.kinematics import (
    PlaneTarget,
    StaticChecker,
    arm_plane_yaw,
    plane_fk,
    plane_ik,
)
from base_placement.sim.pickup import PickupParams, PickupResult, pickup

SPEC = hsr.HSRSpec()
OBJECT_XY = (0.0, -0.8)  # paper cell (1, 0), 0.1 m from the table's short edge
OBJECT = np.array([OBJECT_XY[0], OBJECT_XY[1], 0.79])


@dataclass
class BenchWorld:
    model: mujoco.MjModel
    data: mujoco.MjData

    def object_position(self) -> np.ndarray:
        return self.data.body("object_box").xpos.copy()


def bench(distance: float, *, yaw_offset: float = 0.0, mass: float = 0.1, extra: str = "") -> BenchWorld:
    """The robot facing +y with its arm plane through the box, ``distance`` m from it."""
    model = mujoco.MjModel.from_xml_string(hsr.bench_world_xml(object_xy=OBJECT_XY, object_mass=mass, extra_worldbody=extra))
    data = mujoco.MjData(model)
    along = math.sqrt(distance**2 - SPEC.arm_offset_y**2)
    start = Pose2D(OBJECT_XY[0] + SPEC.arm_offset_y, OBJECT_XY[1] - along, math.pi / 2 + yaw_offset)
    hsr.reset_robot(model, data, start)
    return BenchWorld(model, data)


def test_top_grasp_from_a_good_stand_point() -> None:
    world = bench(0.55, yaw_offset=math.radians(8))
    start = world.object_position()
    result = pickup(world, OBJECT)
    assert result, result.detail
    assert isinstance(result, PickupResult) and result.reason is None and result.grasp == "top"
    assert result.lift_height_m >= 0.05
    assert world.object_position()[2] - start[2] == pytest.approx(result.lift_height_m)
    assert result.turn_rad == pytest.approx(math.radians(-8), abs=0.01)
    # The base turned in place to the arm-plane heading and never drove.
    pose = hsr.base_pose(world.model, world.data)
    assert pose.distance_to(Pose2D(SPEC.arm_offset_y, OBJECT_XY[1] - math.sqrt(0.55**2 - SPEC.arm_offset_y**2))) < 0.005
    assert pose.yaw == pytest.approx(arm_plane_yaw(pose.xy, OBJECT[:2], SPEC), abs=0.01)
    assert 0 < result.duration_s < PickupParams().time_budget_s
    # The head camera's optical axis points at where the object stood.
    idx = hsr.robot_index(world.model)
    axis = (world.data.cam_xmat[idx.camera].reshape(3, 3) @ hsr.MUJOCO_CAMERA_TO_OPTICAL)[:, 2]
    to_object = OBJECT - world.data.cam_xpos[idx.camera]
    assert math.degrees(math.acos(axis @ to_object / np.linalg.norm(to_object))) < 3.0


def test_side_grasp_beyond_top_reach() -> None:
    world = bench(0.70)
    result = pickup(world, OBJECT)
    assert result, result.detail
    assert result.grasp == "side"
    assert result.lift_height_m >= 0.05


def test_unreachable_from_too_far_moves_nothing() -> None:
    world = bench(1.1)
    before = world.data.qpos.copy()
    result = pickup(world, OBJECT)
    assert not result
    assert result.reason == "unreachable" and result.grasp is None
    assert result.duration_s == 0.0
    assert np.array_equal(world.data.qpos, before)


def test_unreachable_when_facing_it_needs_a_big_turn() -> None:
    result = pickup(bench(0.55, yaw_offset=math.radians(35)), OBJECT)
    assert result.reason == "unreachable"
    assert "turn" in result.detail


WALL = '<geom name="clutter_0" type="box" size="0.3 0.01 0.3" pos="0 -0.86 1.04"/>'


def test_collision_is_detected_when_the_static_check_is_off() -> None:
    world = bench(0.55, extra=WALL)
    result = pickup(world, OBJECT, check_collisions=False)
    assert result.reason == "collision", result.detail
    assert result.contact is not None and result.contact[1] == "clutter_0"
    assert result.contact[0].startswith("hsr_")
    # With the check on, the same plan is refused before anything moves.
    checked = pickup(bench(0.55, extra=WALL), OBJECT)
    assert checked.reason == "unreachable" and "clutter_0" in checked.detail


def test_same_seed_same_outcome() -> None:
    params = PickupParams(joint_noise_std=0.01)
    runs = []
    for seed in (7, 7, 8):
        world = bench(0.6)
        runs.append((pickup(world, OBJECT, seed=seed, params=params), world.data.qpos.copy()))
    (a, qa), (b, qb), (c, qc) = runs
    assert a == b and np.array_equal(qa, qb)
    assert not np.array_equal(qa, qc)  # the seed drives the calibration offsets


def test_heavy_object_is_dropped() -> None:
    result = pickup(bench(0.55, mass=6.0), OBJECT)  # 59 N > 2 pads x 15 N x friction 1.5
    assert result.reason == "dropped" and result.grasp is not None
    assert result.lift_height_m < 0.05


def test_time_budget_gives_timeout() -> None:
    result = pickup(bench(0.55), OBJECT, params=PickupParams(time_budget_s=1.0))
    assert result.reason == "timeout"
    assert result.duration_s == pytest.approx(1.0, abs=0.02)


def test_bad_input_is_rejected() -> None:
    world = bench(0.55)
    with pytest.raises(InvalidInputError, match="object_position"):
        pickup(world, np.array([0.0, np.nan, 0.8]))
    with pytest.raises(InvalidInputError, match="object_size"):
        pickup(world, OBJECT, object_size=(0.05, -0.1))
    with pytest.raises(InvalidParameterError, match="grasp"):
        pickup(world, OBJECT, grasp="under")
    with pytest.raises(InvalidParameterError, match="hold_s"):
        PickupParams(hold_s=0.0)


def test_closed_form_ik_matches_the_mujoco_model() -> None:
    model = mujoco.MjModel.from_xml_string(hsr.standalone_robot_xml())
    data = mujoco.MjData(model)
    hsr.reset_robot(model, data, Pose2D(0.0, 0.0, 0.0))
    idx = hsr.robot_index(model)
    s, z, beta = np.meshgrid(np.linspace(0.40, 0.72, 5), np.linspace(0.6, 1.0, 5), np.radians([0, 30, 60, 90]))
    solved = 0
    for target in (PlaneTarget(*t) for t in zip(s.ravel(), z.ravel(), beta.ravel())):
        for q in plane_ik(SPEC, target):
            back = plane_fk(SPEC, q)
            assert (back.s, back.z, back.beta) == pytest.approx((target.s, target.z, target.beta), abs=1e-9)
            data.qpos[idx.arm_qpos] = q
            mujoco.mj_kinematics(model, data)
            assert data.site_xpos[idx.grasp_site] == pytest.approx([target.s, SPEC.arm_offset_y, target.z], abs=1e-6)
            solved += 1
    assert solved > 40
    assert plane_ik(SPEC, PlaneTarget(1.0, 0.8, 0.0)) == []  # beyond shoulder-to-grasp


def test_static_check_flags_the_hand_in_the_table() -> None:
    world = bench(0.55)
    idx = hsr.robot_index(world.model)
    checker = StaticChecker(world.model, world.data, idx, clearance=0.005)
    ignore = np.zeros(world.model.ngeom, dtype=bool)
    pose = hsr.base_pose(world.model, world.data)
    before = world.data.qpos.copy()
    local_s = math.sqrt(0.55**2 - SPEC.arm_offset_y**2)
    through = plane_ik(SPEC, PlaneTarget(local_s, 0.70, math.radians(60)))[0]  # grasp site under the top
    bad = checker.check(pose.yaw, through, SPEC.finger_stroke, ignore)
    assert not bad.clear and bad.world_geom == "table_top" and bad.robot_geom.startswith("hsr_hand")
    above = plane_ik(SPEC, PlaneTarget(local_s, 0.95, math.radians(60)))[0]
    assert checker.check(pose.yaw, above, SPEC.finger_stroke, ignore).clear
    assert np.array_equal(world.data.qpos, before)  # the live state is untouched by the check


@pytest.mark.parametrize(
    ("grasp", "distance", "reachable"),
    [("top", 0.50, True), ("top", 0.56, True), ("top", 0.62, True), ("top", 0.70, False),
     ("side", 0.60, True), ("side", 0.72, True), ("side", 0.80, False)],
)
def test_reach_ranges_the_planner_relies_on(grasp: str, distance: float, reachable: bool) -> None:
    """Top grasps work 0.50-0.62 m from the box, side grasps out to 0.72 m (tests/sim/measure_reach.py
    prints the full ranges)."""
    result = pickup(bench(distance), OBJECT, grasp=grasp)
    assert bool(result) == reachable, result.detail
    assert reachable or result.reason == "unreachable"


def test_base_slack_reaches_what_turning_in_place_cannot() -> None:
    """0.82 m is beyond the arm from where the base stands; with 10 cm of base slack the pickup
    shuffles closer, watched for contacts, and lifts the box. Without slack: unreachable."""
    still = pickup(bench(0.82), OBJECT)
    assert not still and still.reason == "unreachable" and still.base_shift_m == 0.0
    world = bench(0.82)
    before = hsr.base_pose(world.model, world.data)
    moved = pickup(world, OBJECT, params=PickupParams(base_slack_m=0.10))
    after = hsr.base_pose(world.model, world.data)
    assert moved, moved.detail
    assert 0.0 < moved.base_shift_m <= 0.10 + 1e-9
    assert math.hypot(after.x - before.x, after.y - before.y) == pytest.approx(moved.base_shift_m, abs=0.01)
    assert math.hypot(OBJECT[0] - after.x, OBJECT[1] - after.y) < 0.82


def test_base_slack_is_bounded_and_validated() -> None:
    far = pickup(bench(1.10), OBJECT, params=PickupParams(base_slack_m=0.10))
    assert not far and far.reason == "unreachable" and "base slack" in far.detail
    with pytest.raises(InvalidParameterError, match="base slack"):
        PickupParams(base_slack_m=2.0)


def test_closing_is_across_the_footprint_narrow_side() -> None:
    from base_placement.sim.pickup import closing

    size = np.array([0.16, 0.05, 0.10])  # length along yaw 0 (map x)
    width, roll = closing("top", size, math.pi / 2, 0.0, SPEC)  # arm plane along +y
    assert width == pytest.approx(0.05) and abs(roll) == pytest.approx(math.pi / 2)  # the same, modulo pi
    assert closing("top", size, 0.0, 0.0, SPEC) == pytest.approx((0.05, 0.0))
    side, side_roll = closing("side", size, math.pi / 2, 0.0, SPEC)  # approached along +y: 16 cm across
    assert side == pytest.approx(0.16) and side_roll == 0.0
    assert closing("top", size, math.pi / 2, None, SPEC) == pytest.approx((0.05, 0.0))


def test_top_grasp_of_a_long_box_turns_the_wrist() -> None:
    """A 16 x 5 cm box lying across the arm plane: at wrist roll 0 the fingers would close on
    its 16 cm (the gripper opens 12.4 cm); told its footprint, the pickup turns the wrist 90 deg
    and closes across the 5 cm side."""
    size = (0.16, 0.05, 0.10)
    model = mujoco.MjModel.from_xml_string(hsr.bench_world_xml(object_xy=OBJECT_XY, object_size=size))
    data = mujoco.MjData(model)
    along = math.sqrt(0.55**2 - SPEC.arm_offset_y**2)
    hsr.reset_robot(model, data, Pose2D(OBJECT_XY[0] + SPEC.arm_offset_y, OBJECT_XY[1] - along, math.pi / 2))
    world = BenchWorld(model, data)
    result = pickup(world, OBJECT, object_size=size, object_yaw=0.0, grasp="top")
    assert result, result.detail
    assert result.lift_height_m >= 0.05
    roll = data.qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "wrist_roll_joint")]]
    assert abs(abs(roll) - math.pi / 2) < 0.1
    with pytest.raises(InvalidInputError, match="object_yaw"):
        pickup(world, OBJECT, object_size=size, object_yaw=float("nan"))

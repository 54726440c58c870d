"""Stretch 3's MuJoCo model (compiled from the installed URDF) and its shipped reachability model."""

import math
from importlib import resources

import numpy as np
import pytest

pytest.importorskip("stretch_urdf")
mujoco = pytest.importorskip("mujoco")

from base_placement.core.reachability import ReachabilityMap  # noqa: E402
from base_placement.core.box_counts import points_in_boxes  # noqa: E402
from base_placement.core.swept import SweptBoxes  # noqa: E402
from base_placement.core.telescoping import (  # noqa: E402
    TelescopingArm,
    approach_boxes,
    lift_retract_boxes,
    stowed_hand_box,
)
from base_placement.robots.stretch3 import model as stretch  # noqa: E402
from base_placement.robots.stretch3 import reach_model  # noqa: E402


@pytest.fixture(scope="module")
def robot():
    return reach_model.CheckRobot()


@pytest.fixture(scope="module")
def arm(robot):
    return reach_model.measure_arm(robot)


@pytest.fixture(scope="module")
def shipped():
    ref = resources.files("base_placement") / "robots" / "stretch3" / "reach.npz"
    with resources.as_file(ref) as path:
        return ReachabilityMap.load(path)


def test_the_compiled_model_has_stretchs_joints_and_limits():
    m = stretch.compile_model()
    joint = {m.joint(j).name: j for j in range(m.njnt)}
    for name in (stretch.LIFT, *stretch.ARM_SEGMENTS, stretch.WRIST_YAW, stretch.WRIST_PITCH, stretch.WRIST_ROLL,
                 *stretch.FINGERS, *stretch.HEAD, *stretch.WHEELS):
        assert name in joint
    np.testing.assert_allclose(m.jnt_range[joint[stretch.LIFT]], [0.0, 1.1])
    for name in stretch.ARM_SEGMENTS:
        np.testing.assert_allclose(m.jnt_range[joint[name]], [0.0, 0.13])
    np.testing.assert_allclose(m.jnt_range[joint[stretch.WRIST_PITCH]], [-1.57, 0.56])
    assert m.body(stretch.GRASP_CENTER).id > 0
    assert not np.any(m.body_dofnum[m.body(stretch.BASE).id])  # the base is fixed at the origin


def test_the_grasp_centre_is_where_the_docstrings_say(robot):
    robot.pose(0.0, 0.0)
    np.testing.assert_allclose(robot.data.xpos[robot.grasp], [-0.0213, -0.4148, 0.1097], atol=1e-3)
    robot.pose(0.3, 0.52)
    np.testing.assert_allclose(robot.data.xpos[robot.grasp], [-0.0213, -0.9348, 0.4097], atol=1e-3)
    robot.pose(0.0, 0.0, pitch=-1.57)  # negative pitch points the gripper down
    np.testing.assert_allclose(robot.grasp_sz(), [0.1212, -0.1361], atol=1e-3)
    lift, ext = robot.solve(0.6, 0.8, 0.0)
    robot.pose(lift, ext)
    np.testing.assert_allclose(robot.grasp_sz(), [0.6, 0.8], atol=1e-6)


def test_the_measured_arm_matches_its_kinematics(robot, arm):
    assert isinstance(arm, TelescopingArm) and arm.direction == pytest.approx(-math.pi / 2)
    assert arm.offset_y == pytest.approx(-0.021, abs=2e-3) and arm.max_extension == pytest.approx(0.52)
    for beta, joint in ((0.0, 0.0), (math.pi / 2, -1.57)):
        lift, ext = arm.joints(0.55, 0.9, beta)
        robot.pose(lift, ext, pitch=joint)
        np.testing.assert_allclose(robot.grasp_sz(), [0.55, 0.9], atol=2e-3)


def _boxes_hold_the_robot(robot, arm, kind, surface=0.74, height=0.10, distance=0.6):
    """Every vertex of the hand and the tube at the poses of the check lies in the swept boxes."""
    beta = reach_model.PITCH[kind]
    joint = max(-beta, robot.pitch_range[0])
    s = math.sqrt(distance ** 2 - arm.offset_y ** 2)
    z = float(arm.grasp_height(kind, surface, height))
    l_g, e_g = robot.solve(s, z, joint)
    us, uz = math.cos(beta), -math.sin(beta)
    l_p, e_p = robot.solve(s - arm.pregrasp_distance * us, z - arm.pregrasp_distance * uz, joint)
    obj = np.array([arm.offset_y, -s, surface + height / 2])
    args = (arm, np.zeros((1, 2)), obj, height, np.array([beta]), np.zeros(1), np.array([kind == "top"]))
    parts = (approach_boxes(*args), lift_retract_boxes(*args), stowed_hand_box(arm, np.zeros((1, 2)), [arm.direction]))
    boxes = SweptBoxes(*(np.concatenate([getattr(p, f) for p in parts], axis=1) for f in ("centre", "axes", "half")))
    m = robot.model
    bodies = reach_model.subtree(m, "link_wrist_yaw") + [m.body(n).id for n in (
        "link_arm_l4", "link_arm_l3", "link_arm_l2", "link_arm_l1", "link_arm_l0")]
    poses = reach_model.motion((arm.stow_lift, arm.stow_yaw), (l_p, e_p), (l_g, e_g), joint, arm.lift_distance)
    for q in poses:
        robot.pose(*q)
        pts = reach_model.hull_points(robot, bodies)
        assert points_in_boxes(pts, boxes)[0] == len(pts), q


@pytest.mark.parametrize("kind", ["top", "side"])
def test_the_swept_boxes_hold_the_model_through_the_whole_pickup(robot, arm, kind):
    _boxes_hold_the_robot(robot, arm, kind, distance=0.55 if kind == "top" else 0.75)


def test_the_shipped_model_is_stretchs(shipped, arm):
    assert shipped.robot == "stretch3" and isinstance(shipped.arm, TelescopingArm)
    assert shipped.arm == arm  # measured now as when it was computed
    assert (shipped.margin["top"] > 0).any() and (shipped.margin["side"] > 0).any()


def test_nothing_is_reachable_beyond_the_arms_strokes(shipped):
    a = shipped.arm
    s_axis, h_axis, _, d_axis = (np.asarray(x) for x in shipped.axes)
    reach = a.wrist_s + a.max_extension + a.hand_length + a.tip_beyond_site
    top_of_lift = a.lift_range[1] + a.lift_base_height
    for kind in ("top", "side"):
        ok = shipped.margin[kind] > 0
        i, j, _, n = np.nonzero(ok)
        assert d_axis[n].max() <= math.hypot(reach, a.offset_y) + 1e-9
        assert np.all(a.grasp_height(kind, s_axis[i], h_axis[j]) <= top_of_lift)
    # side grasps end at the full extension, top grasps where the hanging gripper does
    side = np.nonzero((shipped.margin["side"] > 0).any(axis=(0, 1, 2)))[0]
    top = np.nonzero((shipped.margin["top"] > 0).any(axis=(0, 1, 2)))[0]
    assert d_axis[side].max() == pytest.approx(a.wrist_s + a.max_extension + a.hand_length, abs=0.011)
    assert d_axis[top].max() == pytest.approx(a.wrist_s + a.max_extension - a.hand_drop, abs=0.011)
    # the lift's top ends top grasps on high counters, never side grasps
    assert not (shipped.margin["top"][s_axis >= 0.94] > 0).any()
    assert (shipped.margin["side"][s_axis >= 0.94] > 0).any()


def test_nothing_is_reachable_with_the_surface_inside_the_base(shipped, robot):
    side = reach_model.base_side(robot)
    assert side == pytest.approx(0.1805, abs=1e-3)
    assert shipped.axes[2][0] >= side
    assert shipped.best_margin(0.74, 0.10, side - 0.01, 0.6) == -np.inf
    tiny = reach_model.compute_map(axes=(np.array([0.74, 0.84]), np.array([0.10, 0.15]), np.array([0.17, 0.18]),
                                         np.array([0.55, 0.56, 0.75])))
    assert not (tiny.margin["top"] > 0).any() and not (tiny.margin["side"] > 0).any()


@pytest.mark.parametrize("gap", [-0.10, 0.0, 0.10, 0.19])
def test_a_table_edge_over_the_base_or_nearer_than_the_folded_hand_blocks_every_pickup(robot, arm, gap):
    """The check itself, the slab over the base (the model's axis starts at 0.19 m for this):
    the folded hand (out to s 0.194) rising to a grasp meets an edge nearer than it."""
    robot.place_slab(0.74, gap)
    for d in (0.35, 0.5, 0.65, 0.8, 0.9):
        for kind in ("top", "side"):
            ok, why = reach_model.cell_grasp(robot, arm, 0.74, 0.10, d, kind)
            assert not ok and (why == "the arm meets the surface" or "outside" in why), (d, kind, why)
    robot.place_slab(0.74, 0.22)
    assert reach_model.cell_grasp(robot, arm, 0.74, 0.10, 0.65, "side")[0]


def test_cells_recomputed_on_tiny_axes_agree_with_the_shipped_model(shipped):
    axes = (np.array([0.44, 0.74, 0.94]), np.array([0.05, 0.25]), np.array([0.20, 0.40, 0.80]),
            np.array([0.49, 0.50, 0.63, 0.64, 0.65, 0.73, 0.93, 0.94]))
    tiny = reach_model.compute_map(axes=axes)
    idx = [np.array([int(np.argmin(np.abs(np.asarray(full) - v))) for v in part])
           for full, part in zip(shipped.axes, axes)]
    for full, part, ix in zip(shipped.axes, axes, idx):
        np.testing.assert_allclose(np.asarray(full)[ix], part)
    for kind in ("top", "side"):
        expected = shipped.margin[kind][np.ix_(*idx)] > 0
        assert np.array_equal(tiny.margin[kind] > 0, expected), kind
        assert expected.any() and not expected.all()

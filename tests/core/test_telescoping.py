"""The telescoping arm (Stretch's) as data: its swept boxes and its storage in model files."""

import math

import numpy as np
import pytest

from base_placement.core.planar_arm import ArmGeometry
from base_placement.core.reachability import ReachabilityMap, shipped_map
from base_placement.core.box_counts import points_in_boxes
from base_placement.core.telescoping import (
    AFTER_BOXES,
    APPROACH_BOXES,
    TelescopingArm,
    approach_boxes,
    lift_retract_boxes,
    stowed_hand_box,
)

#: Stretch 3's arm as :func:`base_placement.robots.stretch3.reach_model.measure_arm` measures it.
STRETCH = TelescopingArm(
    direction=-math.pi / 2, offset_y=-0.0213, mast_s=-0.135, lift_base_height=0.1337, lift_range=(0.0, 1.1),
    max_extension=0.52, wrist_s=0.145, hand_length=0.2699, hand_drop=0.024, hand_back=0.0685,
    tip_beyond_site=0.0041, hand_half_width=0.0933, hand_half_thickness=0.0706, tube_y=-0.0708, tube_z=0.195,
    tube_front_s=0.1702, arm_radius=0.0713, tube_half_height=0.0377, stow_lift=0.23, stow_yaw=3.4,
    stow_box=(-0.1269, 0.1942, -0.1286, 0.0665, 0.0631, 0.2022),
    unfold_box=(-0.1329, 0.4228, -0.1286, 0.2565, 0.0631, 0.2022), finger_from=0.11, finger_normal=(-0.047, -0.0015))


def _stand(arm: TelescopingArm, s: float, yaw: float = 0.3, base=(1.0, -0.5)) -> tuple[np.ndarray, np.ndarray]:
    """A base at ``base`` whose arm plane meets the object ``s`` ahead along heading ``yaw``:
    (base_xy (1, 2), object xy (2,))."""
    f = np.array([math.cos(yaw), math.sin(yaw)])
    left = np.array([-math.sin(yaw), math.cos(yaw)])
    b = np.array(base, float)
    return b[None], b + s * f + arm.offset_y * left


def _frame(yaw: float):
    return (np.array([math.cos(yaw), math.sin(yaw), 0.0]), np.array([-math.sin(yaw), math.cos(yaw), 0.0]),
            np.array([0.0, 0.0, 1.0]))


def _arm_point(base, yaw, s, y, z):
    f, left, up = _frame(yaw)
    return np.array([base[0, 0], base[0, 1], 0.0]) + s * f + y * left + z * up


@pytest.mark.parametrize("top", [True, False])
def test_boxes_have_the_documented_shapes_and_orthonormal_axes(top):
    base = np.array([[0.0, 0.0], [0.1, -0.7], [-0.6, 0.2]])
    obj = np.array([0.0, -0.6, 0.79])
    args = (STRETCH, base, obj, 0.10, np.full(3, math.pi / 2 if top else 0.0), np.zeros(3), np.full(3, top))
    for boxes, n in ((approach_boxes(*args), APPROACH_BOXES), (lift_retract_boxes(*args), AFTER_BOXES),
                     (stowed_hand_box(STRETCH, base, np.array([0.0, 1.0, -2.0])), 1)):
        assert boxes.centre.shape == (3, n, 3) and boxes.axes.shape == (3, n, 3, 3) and boxes.half.shape == (3, n, 3)
        gram = np.einsum("tbij,tbkj->tbik", boxes.axes, boxes.axes)
        np.testing.assert_allclose(gram, np.broadcast_to(np.eye(3), gram.shape), atol=1e-9)
        assert np.all(boxes.half > 0)


@pytest.mark.parametrize("kind", ["top", "side"])
def test_boxes_hold_the_gripper_at_the_grasp_and_the_tube(kind):
    yaw, s_obj, h, support = 0.3, 0.62 if kind == "side" else 0.50, 0.10, 0.74
    base, obj_xy = _stand(STRETCH, s_obj, yaw)
    obj = np.array([*obj_xy, support + h / 2])
    beta = math.pi / 2 if kind == "top" else 0.0
    z = float(STRETCH.grasp_height(kind, support, h))
    boxes = approach_boxes(STRETCH, base, obj, h, np.array([beta]), np.zeros(1), np.array([kind == "top"]))
    off = STRETCH.offset_y
    us, uz = math.cos(beta), -math.sin(beta)
    a_s, a_z = STRETCH.wrist_at(s_obj, z, beta)
    lift, ext = STRETCH.joints(s_obj, z, beta)
    np.testing.assert_allclose((a_s, a_z), (STRETCH.wrist_s + ext, STRETCH.lift_base_height + lift))
    tip = STRETCH.hand_length + STRETCH.tip_beyond_site
    pts = [_arm_point(base, yaw, s_obj, off, z)]                       # the grasp centre: the object
    wrist = (-STRETCH.hand_half_thickness, STRETCH.hand_half_thickness)
    for t, normal in ((-STRETCH.hand_back, wrist), (STRETCH.finger_from, wrist),  # the hand's corners at the grasp
                      (STRETCH.finger_from, STRETCH.finger_normal), (tip, STRETCH.finger_normal)):
        for across in (-STRETCH.hand_half_width, STRETCH.hand_half_width):
            for w in normal:
                pts.append(_arm_point(base, yaw, a_s + t * us + w * math.sin(beta), off + across,
                                      a_z + t * uz + w * math.cos(beta)))
    tube_z = lift + STRETCH.tube_z
    for s in np.linspace(STRETCH.mast_s, STRETCH.tube_front_s + ext, 7):  # the tube, mast to wrist
        for dy in (-STRETCH.arm_radius, STRETCH.arm_radius):
            for dz in (-STRETCH.tube_half_height, STRETCH.tube_half_height):
                pts.append(_arm_point(base, yaw, s, STRETCH.tube_y + dy, tube_z + dz))
    pts = np.array(pts)
    assert points_in_boxes(pts, boxes)[0] == len(pts)
    # and nothing far from the arm: the object's far side beyond the fingertips, the floor below
    far = np.array([_arm_point(base, yaw, s_obj + 0.4, off, z), _arm_point(base, yaw, s_obj, off + 0.4, z)])
    assert points_in_boxes(far, boxes)[0] == 0


def test_beside_the_fingertips_is_free_but_beside_the_wrist_is_not():
    # a top grasp: the hand points down; 3 cm past the fingers' thin side, at their tips'
    # height, there is room (a cup's neighbour), where the wrist's thickness would have met it
    from dataclasses import replace

    yaw, s_obj, h, support = 0.3, 0.50, 0.10, 0.74
    base, obj_xy = _stand(STRETCH, s_obj, yaw)
    obj = np.array([*obj_xy, support + h / 2])
    z = float(STRETCH.grasp_height("top", support, h))
    a_s, a_z = STRETCH.wrist_at(s_obj, z, math.pi / 2)
    beside = lambda t, w: _arm_point(base, yaw, a_s + w, STRETCH.offset_y, a_z - t)  # noqa: E731 - (along, normal)
    tips = np.array([beside(STRETCH.hand_length, STRETCH.finger_normal[1] + 0.03)])
    wrist = np.array([beside(0.0, STRETCH.finger_normal[1] + 0.03)])
    args = (base, obj, h, np.array([math.pi / 2]), np.zeros(1), np.array([True]))
    split = [approach_boxes(STRETCH, *args), lift_retract_boxes(STRETCH, *args)]
    whole = [approach_boxes(replace(STRETCH, finger_from=0.0), *args)]
    assert all(points_in_boxes(tips, b)[0] == 0 for b in split)
    assert points_in_boxes(wrist, split[0])[0] == 1
    assert points_in_boxes(tips, whole[0])[0] == 1


def test_lift_and_retract_boxes_hold_the_lifted_hand_and_the_retracted_arm():
    yaw, s_obj, h, support = -1.0, 0.70, 0.15, 0.64
    base, obj_xy = _stand(STRETCH, s_obj, yaw, base=(0.0, 0.0))
    obj = np.array([*obj_xy, support + h / 2])
    boxes = lift_retract_boxes(STRETCH, base, obj, h, np.zeros(1), np.zeros(1), np.zeros(1, bool))
    z = float(STRETCH.grasp_height("side", support, h)) + STRETCH.lift_distance
    pts = np.array([_arm_point(base, yaw, s, STRETCH.offset_y, z) for s in np.linspace(0.42, s_obj, 5)])
    assert points_in_boxes(pts, boxes)[0] == len(pts)
    above = np.array([_arm_point(base, yaw, s_obj, STRETCH.offset_y, z + 0.2)])
    assert points_in_boxes(above, boxes)[0] == 0


def test_stowed_box_lies_over_the_base_along_the_arm_heading():
    base = np.array([[2.0, 1.0]])
    heading = np.array([0.7])
    box = stowed_hand_box(STRETCH, base, heading)
    np.testing.assert_allclose(box.axes[0, 0, 2], [0, 0, 1])
    s0, s1, y0, y1, z0, z1 = STRETCH.stow_box
    inside = _arm_point(base, 0.7, (s0 + s1) / 2, (y0 + y1) / 2, STRETCH.stow_lift + (z0 + z1) / 2)
    outside = _arm_point(base, 0.7, s1 + 0.05, (y0 + y1) / 2, STRETCH.stow_lift + (z0 + z1) / 2)
    assert points_in_boxes(np.array([inside, outside]), box)[0] == 1
    assert STRETCH.top_height() == pytest.approx(1.1 + 0.195 + 0.0377)


def test_grasp_height_follows_the_pickups_rules():
    assert STRETCH.grasp_height("top", 0.74, 0.10) == pytest.approx(0.74 + 0.10 - 0.035)
    assert STRETCH.grasp_height("top", 0.74, 0.04) == pytest.approx(0.74 + STRETCH.top_min_height)
    assert STRETCH.grasp_height("side", 0.74, 0.10) == pytest.approx(0.80)


def _tiny_map(arm, rng) -> ReachabilityMap:
    axes = (np.array([0.6, 0.7]), np.array([0.1, 0.2]), np.array([0.2, 0.4]), np.round(np.arange(0.3, 0.4, 0.01), 3))
    shape = tuple(len(a) for a in axes)
    feasible = {k: rng.random(shape) > 0.5 for k in ("top", "side")}
    from base_placement.core.reachability import signed_margin

    return ReachabilityMap(
        "test", axes, {k: signed_margin(v, 0.01).astype(np.float32) for k, v in feasible.items()},
        {k: np.where(v, 0.3, np.nan).astype(np.float32) for k, v in feasible.items()},
        {k: np.where(v, 0, -1).astype(np.int8) for k, v in feasible.items()}, arm, 0.05, "unit test")


def test_a_telescoping_model_survives_save_and_load(tmp_path, rng):
    model = _tiny_map(STRETCH, rng)
    path = tmp_path / "stretch.npz"
    model.save(path)
    with np.load(path) as z:
        assert str(z["arm_kind"]) == "telescoping"
    back = ReachabilityMap.load(path)
    assert isinstance(back.arm, TelescopingArm) and back.arm == STRETCH and back.arm.kind == "telescoping"
    for kind in ("top", "side"):
        np.testing.assert_array_equal(back.margin[kind], model.margin[kind])
        np.testing.assert_array_equal(back.branch[kind], model.branch[kind])
    assert back.arm_plane_yaw(np.zeros((1, 2)), np.array([0.0, -0.5]))[0] == pytest.approx(
        math.atan2(-0.5, 0.0) - math.asin(STRETCH.offset_y / 0.5) + math.pi / 2)


def test_the_hsr_model_still_loads_as_a_planar_arm(tmp_path, rng):
    hsr = shipped_map("hsr")
    assert isinstance(hsr.arm, ArmGeometry) and hsr.arm.kind == "planar" and hsr.arm.direction == 0.0
    path = tmp_path / "hsr.npz"
    hsr.save(path)
    back = ReachabilityMap.load(path)
    assert back.arm == hsr.arm
    # a file without ``arm_kind`` (written before other kinds existed) holds a planar arm
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files if k != "arm_kind"}
    old = tmp_path / "old.npz"
    np.savez_compressed(old, **arrays)
    assert ReachabilityMap.load(old).arm == hsr.arm


def test_the_lane_holds_every_box_corner():
    """The reach strategy tests obstacle points only inside the lane: it must hold every box of
    every phase (the unfolding wrist sweeps well to the side of the gripper's plane)."""
    from base_placement.core.telescoping import lane

    rng = np.random.default_rng(4)
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    for _ in range(40):
        s, yaw = rng.uniform(0.25, 0.9), rng.uniform(-math.pi, math.pi)
        base, obj_xy = _stand(STRETCH, s, yaw)
        obj = np.array([*obj_xy, rng.uniform(0.5, 1.0)])
        top = np.array([rng.random() < 0.5])
        grasp = (STRETCH, base, obj, 0.1, np.array([math.pi / 2 if top[0] else 0.0]), np.array([0]), top)
        boxes = [approach_boxes(*grasp), lift_retract_boxes(*grasp), stowed_hand_box(STRETCH, base, np.array([yaw]))]
        direction = (base[0] - obj_xy) / np.linalg.norm(base[0] - obj_xy)
        for b in boxes:
            s_lo, t_lo, t_hi = lane(STRETCH, b, obj, *direction)
            corners = (b.centre[..., None, :] + np.einsum("tbkc,tbk,nk->tbnc", b.axes, b.half, signs))[..., :2] - obj_xy
            along = corners @ direction
            across = corners @ np.array([-direction[1], direction[0]])
            assert along.min() >= s_lo and t_lo <= across.min() and across.max() <= t_hi

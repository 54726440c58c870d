"""The arm's swept volume through the whole pickup: stow, approach, lift, retract."""

import math

import numpy as np
import pytest

from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams
from base_placement.core.planner import plan_placements
from base_placement.core.reachability import shipped_map
from base_placement.core.box_counts import points_in_boxes
from base_placement.core.swept import AFTER_BOXES, BOXES, approach_boxes, carry_angle, lift_retract_boxes, stowed_hand_box
from tests.core.grids import lattice

TOP = 0.74
BOX = (0.05, 0.10)
ARM = shipped_map("hsr").arm


def _extent(box, k):
    """The (lo, hi) corners of box ``k`` of the first stand point (axis-aligned bounds)."""
    corners = box.centre[0, k] + np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]) \
        @ (box.axes[0, k] * box.half[0, k][:, None])
    return corners.min(axis=0), corners.max(axis=0)


def test_the_stowed_hand_lies_where_the_simulated_robot_holds_it():
    # the simulated HSR's stowed hand (base at the origin facing +x): the palm and wrist links
    # x 0.076..0.206, y -0.077..0.113, z 0.650..0.720; the closed fingers x 0.127..0.155,
    # y -0.192..-0.077, z 0.673..0.697 (MuJoCo's geoms at the "go" pose)
    box = stowed_hand_box(ARM, np.zeros((1, 2)), np.zeros(1))
    assert box.centre.shape[1] == 2
    (lo, hi), (flo, fhi) = _extent(box, 0), _extent(box, 1)
    assert lo[0] <= 0.076 and hi[0] >= 0.206 and hi[1] >= 0.113 - 1e-3 and lo[2] <= 0.650 and hi[2] >= 0.715
    assert lo[1] == pytest.approx(-0.077, abs=0.006)                        # the palm ends at its face
    assert flo[0] <= 0.127 and fhi[0] >= 0.155 and flo[1] <= -0.192 + 1e-3 and fhi[1] >= -0.077 - 1e-3
    assert flo[2] <= 0.673 and fhi[2] >= 0.697
    assert fhi[0] - flo[0] < 0.05 and fhi[2] - flo[2] < 0.04                # the fingers, not the palm's size


def test_the_stowed_hand_is_the_closed_hands_width_along_the_heading():
    # the gripper is closed when stowed: its palm (0.13 m) is the hand's width, not the open
    # fingers' (0.148 m); a model that does not know the closed width keeps the open one
    from dataclasses import replace

    from base_placement.core.swept import CLEARANCE

    assert ARM.closed_half_width == pytest.approx(0.065) and ARM.closed_half_width < ARM.hand_half_width
    closed = stowed_hand_box(ARM, np.zeros((1, 2)), np.zeros(1))
    unknown = stowed_hand_box(replace(ARM, closed_half_width=0.0), np.zeros((1, 2)), np.zeros(1))
    along = lambda box: float(np.abs(box.axes[0, 0][:, 0]) @ box.half[0, 0])  # noqa: E731 - x extent
    assert along(closed) == pytest.approx(0.065 + CLEARANCE)
    assert along(unknown) == pytest.approx(ARM.hand_half_width + CLEARANCE)


def test_the_descent_onto_a_tilted_pre_grasp_leaves_the_space_under_its_wrist():
    # a 45-degree top grasp from 0.65 m: the hand comes down onto its pre-grasp pose from the
    # top of the lift stroke; above the fingertips it sweeps everything, under its wrist (an item
    # on the table between the robot and the object) nothing
    from base_placement.core.swept import _arm_plane

    base = np.array([[0.65, 0.0]])
    obj = np.array([0.0, 0.0, TOP + BOX[1] / 2])
    beta = math.radians(45)
    boxes = approach_boxes(ARM, base, obj, BOX[1], np.array([beta]), np.zeros(1), np.array([True]))
    plane = _arm_plane(ARM, base, obj, BOX[1], np.array([True]))
    s_obj, z_site = float(plane.s_obj[0]), float(plane.z_site[0])
    back = ARM.pregrasp_distance + ARM.hand_length  # the wrist at pre-grasp, back along the hand
    wrist_s, wrist_z = s_obj - back * math.cos(beta), z_site + back * math.sin(beta)
    at = lambda s, z: plane.at(np.array([s]), np.array([z]))  # noqa: E731 - a point in the plane
    assert points_in_boxes(at(s_obj, z_site + 0.25), boxes)[0] == 1  # above the fingertips
    assert points_in_boxes(at(wrist_s, wrist_z - 0.15), boxes)[0] == 0  # under the wrist
    assert wrist_z - 0.15 > TOP  # (above the table: where an item on it would be)


def test_lift_and_retract_boxes_follow_the_hand_up_and_back():
    base = np.array([[0.55, 0.0]])
    obj = np.array([0.0, 0.0, TOP + BOX[1] / 2])
    for top, pitch, branch in ((True, math.radians(90), 1), (False, 0.0, 0)):
        grasp = (ARM, base, obj, BOX[1], np.array([pitch]), np.array([branch]), np.array([top]))
        after = lift_retract_boxes(*grasp)
        assert after.centre.shape == (1, AFTER_BOXES, 3)
        before = approach_boxes(*grasp)
        assert before.centre.shape == (1, BOXES, 3)
        # the lifted hand is lift_distance above the grasp's
        assert after.centre[0, 1, 2] - before.centre[0, 0, 2] > 0.0
        top_z = (after.centre[0, :, 2] + np.einsum("bk,bk->b", after.half[0], np.abs(after.axes[0][:, :, 2]))).max()
        assert top_z > obj[2] + ARM.lift_distance
    assert carry_angle(ARM, np.array([2.0]), np.array([0.0]))[0] == 0.0  # side grasps carry upright
    assert carry_angle(ARM, np.array([2.0]), np.array([math.pi / 2]))[0] == pytest.approx(
        math.pi + ARM.wrist_flex_min + 0.05)


def test_a_point_in_the_lifted_hands_way_is_counted():
    base = np.array([[0.55, 0.0]])
    obj = np.array([0.0, 0.0, TOP + BOX[1] / 2])
    grasp = (ARM, base, obj, BOX[1], np.array([math.radians(90)]), np.array([1]), np.array([True]))
    over = np.array([[0.0, 0.078 - 0.078, obj[2] + 0.25]])  # above the object, in the hand's path up
    # the hand at the grasp is over the object in the arm plane: straight above it, 20-25 cm up
    inside = points_in_boxes(over, lift_retract_boxes(*grasp))
    assert inside[0] == 1
    assert points_in_boxes(over + [0.0, 0.5, 0.0], lift_retract_boxes(*grasp))[0] == 0


def _l_table(arm_from: float) -> np.ndarray:
    """A table top ending at x = 0 (the robot stands at +x), with a wing along +x on the robot's
    right (y >= ``arm_from``) that the stowed hand may end up under."""
    main = lattice((-0.8, 0.0), (-0.5, 0.5), (TOP, TOP))
    wing = lattice((0.0, 0.9), (arm_from, 0.6), (TOP, TOP))
    return np.vstack([main, wing])


@pytest.mark.parametrize("wing, blocked", [(0.08, True), (0.17, True), (0.32, False)])
def test_the_stowed_hand_under_a_table_edge_rules_the_stand_point_out(wing, blocked):
    # the object 0.27 m in from the near edge; the stand point 0.52 m away along +x faces it
    # with the table's wing on its right: the stowed hand (0.69 m up, reaching 0.19 m right of
    # the base centre) is under the wing's top when the wing starts 17 cm right of the centre,
    # clear when it starts at 32 cm (the surface raster grows by a cell). A wing 8 cm right of
    # the centre lies in a lane about the approach but not in the arm's: the model's gap, measured
    # in the arm's lane, does not see it, so the stowed hand's check must. The body box is made
    # tolerant here (k_obs) so that only the swept volume decides.
    obj = np.array([-0.27, 0.0, TOP + BOX[1] / 2])
    params = PlannerParams(strategy="reach", angle_step=math.pi / 4, k_obs=5000)
    grid = OccupancyGrid(np.zeros((80, 80), np.int8), 0.05, (-2.0, -2.0))
    plan = plan_placements(object_position=obj, object_size=BOX, cloud=_l_table(wing), grid=grid,
                           params=params)
    direction = plan.directions[0]
    t = min(direction.tries, key=lambda t: abs(t.distance - 0.52))
    assert t.margin > 0  # the model says the arm reaches from there
    assert ("arm" in t.reasons) is blocked, t
    if not blocked:
        assert t.accepted


def test_the_boxes_third_axes_are_the_cross_products_of_the_first_two():
    # the component-wise cross product the boxes are built with, against NumPy's
    from base_placement.core.swept import _cross

    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(2, 7, 4, 3))
    assert np.array_equal(_cross(a, b), np.cross(a, b))
    boxes = approach_boxes(ARM, np.array([[0.6, 0.0], [0.0, 0.55]]), np.array([0.0, 0.0, 0.79]), 0.1,
                           np.array([1.2, 0.3]), np.array([0, 1]), np.array([True, False]))
    np.testing.assert_allclose(boxes.axes[..., 2, :], np.cross(boxes.axes[..., 0, :], boxes.axes[..., 1, :]),
                               atol=1e-12)

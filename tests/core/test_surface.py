"""The supporting surface: its rim, the arm lane's gap, and the stowed hand against its slab."""

import math

import numpy as np
import pytest

from base_placement.core.reachability import shipped_map
from base_placement.core.surface import lane_gaps, supporting_surface, under_surface
from base_placement.core.swept import stowed_hand_box
from tests.core.grids import lattice

TOP = 0.74
BOX = (0.05, 0.10)
ARM = shipped_map("hsr").arm


def test_under_surface_needs_the_surface_over_the_footprint_and_at_the_boxs_height():
    cloud = lattice((-0.8, 0.0), (-0.5, 0.5), (TOP, TOP))
    surface = supporting_surface(cloud, np.array([-0.3, 0.0, TOP + 0.05]), TOP, 0.9)
    # a base 0.15 m from the edge, facing it: its stowed hand reaches 0.22 m forward, under the top
    near = stowed_hand_box(ARM, np.array([[0.15, 0.0], [0.30, 0.0]]), np.array([math.pi, math.pi]))
    assert under_surface(near, surface, TOP, 0.05).tolist() == [True, False]
    # the same with the surface 20 cm higher (a bar counter): the hand passes under its slab
    assert not under_surface(near, surface, TOP + 0.2, 0.05).any()
    # the edge the model knows (0.3 m from the object along +x) is left to the model
    beyond = (np.array([-0.3, 0.0]), np.array([[1.0, 0.0], [1.0, 0.0]]), np.array([0.3, 0.3]))
    assert not under_surface(near, surface, TOP, 0.05, beyond=beyond).any()


def _gaps(cloud, obj, base, yaw):
    """The arm-lane gap of one stand point, and the old measure: ``d`` less the edge found in a
    20 cm lane about the ray."""
    support = TOP
    surface = supporting_surface(cloud, obj, support, 1.0, cell=0.02)
    rim = surface.rim_points(cloud, support)
    d = float(np.hypot(*(np.asarray(base) - obj[:2])))
    ahead = math.sqrt(d * d - ARM.offset_y ** 2)
    gap = lane_gaps(rim, np.array([base]), np.array([yaw]), ARM.offset_y, ARM.hand_half_width, np.array([ahead]))
    u = (np.asarray(base) - obj[:2]) / d
    edge = surface.edges(obj[:2], u[:1], u[1:], d, 0.10)
    return float(gap[0]), d - float(edge[0])


def test_the_gap_is_measured_to_the_surface_points_in_the_arms_lane():
    # a table top ending at x = 0.4 (points every 1 cm); the base 0.25 m beyond it faces -x
    # with its arm plane (0.078 m to its left, -y) through the object: the gap is the points',
    # 0.25 m, where the raster's grown cells put the edge 2-4 cm nearer
    obj = np.array([0.0, -ARM.offset_y, TOP + BOX[1] / 2])
    table = lattice((-0.4, 0.4), (-0.5, 0.5), (TOP, TOP))
    gap, lane_gap = _gaps(table, obj, (0.65, 0.0), math.pi)
    assert gap == pytest.approx(0.25, abs=0.002)
    assert lane_gap < 0.235
    # a wing of the table beside the base on its right (+y), outside the arm's lane: the old
    # lane about the ray meets it, the arm does not
    wing = lattice((0.4, 0.6), (0.06, 0.5), (TOP, TOP))
    gap, lane_gap = _gaps(np.vstack([table, wing]), obj, (0.65, 0.0), math.pi)
    assert gap == pytest.approx(0.25, abs=0.002)
    assert lane_gap < 0.1
    # the same wing on the arm's side (-y) is where the arm goes: the gap shrinks to it
    wing = lattice((0.4, 0.6), (-0.5, -0.06), (TOP, TOP))
    gap, _ = _gaps(np.vstack([table, wing]), obj, (0.65, 0.0), math.pi)
    assert gap == pytest.approx(0.05, abs=0.002)


def test_lane_gaps_shapes_and_no_rim():
    base = np.zeros((2, 3, 2))
    out = lane_gaps(np.zeros((0, 2)), base, np.zeros((2, 3)), 0.078, 0.07, np.full((2, 3), 0.5))
    assert out.shape == (2, 3) and np.isinf(out).all()
    rim = np.array([[0.3, 0.078], [0.3, -0.3], [-0.2, 0.078], [0.9, 0.078]])  # in, beside, behind, beyond
    out = lane_gaps(rim, base, np.zeros((2, 3)), 0.078, 0.07, np.full((2, 3), 0.5))
    assert np.allclose(out, 0.3)


def _under_surface_every_sample(boxes, surface, support, thickness, beyond=None):
    """:func:`under_surface` written straight: every sample of every box looked up."""
    t, b = boxes.centre.shape[:2]
    level = ((boxes.centre[..., 2] + boxes.half[..., 2] >= support - thickness)
             & (boxes.centre[..., 2] - boxes.half[..., 2] <= support))
    step = surface.cell / 2.0
    n0 = int(np.ceil(2.0 * boxes.half[..., 0].max() / step)) + 1
    n1 = int(np.ceil(2.0 * boxes.half[..., 1].max() / step)) + 1
    u, v = np.linspace(-1.0, 1.0, n0), np.linspace(-1.0, 1.0, n1)
    a0 = boxes.axes[..., 0, :2] * boxes.half[..., 0:1]
    a1 = boxes.axes[..., 1, :2] * boxes.half[..., 1:2]
    xy = (boxes.centre[..., None, None, :2] + u[:, None, None] * a0[..., None, None, :]
          + v[None, :, None] * a1[..., None, None, :])
    over = surface.contains(xy)
    if beyond is not None:
        origin, direction, edge = (np.asarray(x, float) for x in beyond)
        origin = np.broadcast_to(origin.reshape(-1, 2), (t, 2))[:, None, None, None, :]
        along = np.einsum("tbuvc,tc->tbuv", xy - origin, direction.reshape(t, 2))
        over &= along > edge.reshape(t, 1, 1, 1) + 2.0 * surface.cell
    return (level & over.reshape(t, b, -1).any(axis=-1)).any(axis=1)


def test_under_surface_samples_only_the_boxes_that_can_decide_and_agrees_with_every_sample():
    rng = np.random.default_rng(3)
    cloud = np.vstack([lattice((-0.8, 0.0), (-0.5, 0.5), (TOP, TOP)),
                       lattice((0.0, 0.3), (0.2, 0.5), (TOP, TOP))])  # a wing
    surface = supporting_surface(cloud, np.array([-0.3, 0.0, TOP + 0.05]), TOP, 0.9)
    met = 0
    for _ in range(5):
        base = rng.uniform([-0.2, -0.8], [0.8, 0.8], (60, 2))
        yaw = rng.uniform(-math.pi, math.pi, 60)
        boxes = stowed_hand_box(ARM, base, yaw)
        heading = np.stack([np.cos(yaw), np.sin(yaw)], axis=-1)
        beyond = (base, -heading, -rng.uniform(0.0, 0.6, 60))
        for support in (TOP, TOP + 0.2):
            for extra in ({}, {"beyond": beyond}):
                got = under_surface(boxes, surface, support, 0.05, **extra)
                want = _under_surface_every_sample(boxes, surface, support, 0.05, **extra)
                assert got.tolist() == want.tolist()
                met += int(want.sum()) if support == TOP else 0
    assert met > 0  # some boxes do meet the surface


def test_the_rasters_grow_shrink_and_fill_as_scipy_does():
    # the surface's morphology by shifted slices and one labelling, against ndimage's own
    from scipy import ndimage

    from base_placement.core.surface import fill_holes, grow, shrink

    rng = np.random.default_rng(5)
    square = np.ones((3, 3), bool)
    for _ in range(200):
        h, w = rng.integers(1, 30, 2)
        mask = rng.random((h, w)) < rng.uniform(0.1, 0.9)
        assert np.array_equal(grow(mask), ndimage.binary_dilation(mask, structure=square))
        assert np.array_equal(shrink(mask), ndimage.binary_erosion(mask, structure=square, border_value=0))
        assert np.array_equal(fill_holes(mask), ndimage.binary_fill_holes(mask))


def _notched_table():
    """A table top ending at x = 0 (points every 1 cm) without a piece x -0.2..0, y -0.2..0.3:
    a bay open to the edge, as a clutter item hides a piece of the top from the camera (or as a
    real notch)."""
    top = lattice((-0.8, 0.0), (-0.5, 0.5), (TOP, TOP))
    bay = (top[:, 0] > -0.2) & (top[:, 1] > -0.2) & (top[:, 1] < 0.3)
    return top[~bay]


def _view_from_above(occluder: bool):
    """A camera 1.5 m up looking straight down at the bay; its depth sees the floor there, or
    (``occluder``) a plate 0.5 m below the camera hiding it."""
    from base_placement.core.camera import CameraIntrinsics, look_at
    from base_placement.core.carving import DepthView
    from base_placement.synthetic import Box, SyntheticScene, raycast_depth

    # the top as the points have it (the notch cut out), so that the floor shows through the bay
    boxes = [Box("floor", (-3.0, -3.0, -0.05), (3.0, 3.0, 0.0)), Box("top", (-0.8, -0.5, TOP - 0.03), (-0.2, 0.5, TOP)),
             Box("top_left", (-0.2, -0.5, TOP - 0.03), (0.0, -0.2, TOP)), Box("top_right", (-0.2, 0.3, TOP - 0.03), (0.0, 0.5, TOP))]
    if occluder:
        boxes.append(Box("plate", (-0.3, -0.4, 0.99), (0.2, 0.5, 1.0)))
    intr = CameraIntrinsics.from_fovy(160, 120, np.radians(60.0))
    T = look_at(np.array([-0.05, 0.05, 1.5]), np.array([-0.05, 0.05, 0.0]), up=(1.0, 0.0, 0.0))
    depth = raycast_depth(SyntheticScene(tuple(boxes), (0.0, 0.0, 0.0), (0.1, 0.1), intr, T, (-3, 3, -3, 3)))
    return DepthView(depth, intr, T)


def test_the_stowed_hand_keeps_off_a_piece_of_the_surface_no_look_saw():
    # a base 0.15 m beyond the top's edge faces it: its stowed hand reaches over the bay, and the
    # raster (the points seen) does not reach under it
    surface = supporting_surface(_notched_table(), np.array([-0.4, 0.0, TOP + 0.05]), TOP, 0.9)
    hand = stowed_hand_box(ARM, np.array([[0.15, 0.0]]), np.array([math.pi]))
    assert not under_surface(hand, surface, TOP, 0.05).any()                       # the cloud alone
    # a look that did not see the bay (a plate over it): the top may go on there, unseen
    assert under_surface(hand, surface, TOP, 0.05, views=[_view_from_above(occluder=True)]).all()
    # a look that saw the floor through it: the notch is free space
    assert not under_surface(hand, surface, TOP, 0.05, views=[_view_from_above(occluder=False)]).any()
    # far from the surface's hull nothing unseen counts (the hand 0.6 m off the edge)
    away = stowed_hand_box(ARM, np.array([[0.6, 0.0]]), np.array([math.pi]))
    assert not under_surface(away, surface, TOP, 0.05, views=[_view_from_above(occluder=True)]).any()


def test_nearest_label_matches_the_full_distance_transform():
    """The object's cell off the surface takes the label of its nearest labelled cell: measured
    directly, the label the raster's full distance transform gives, ties between two labels
    included (a cell between two regions at the same distance)."""
    from scipy import ndimage

    from base_placement.core.surface import _nearest_label

    rng = np.random.default_rng(4)
    for _ in range(200):
        mask = rng.random((12, 15)) < rng.uniform(0.05, 0.4)
        labels, count = ndimage.label(mask)
        if count == 0:
            continue
        zero = np.argwhere(labels == 0)
        r, c = zero[rng.integers(len(zero))]
        _, (ri, ci) = ndimage.distance_transform_edt(labels == 0, return_indices=True)
        assert _nearest_label(labels, np.array([c, r])) == labels[ri[r, c], ci[r, c]]
    tie = np.zeros((5, 5), dtype=np.int32)
    tie[2, 0], tie[2, 4] = 1, 2  # the centre cell is 2 cells from each
    _, (ri, ci) = ndimage.distance_transform_edt(tie == 0, return_indices=True)
    assert _nearest_label(tie, np.array([2, 2])) == tie[ri[2, 2], ci[2, 2]]


def test_contains_reads_the_raster_and_is_false_off_it():
    """Points over set cells are on the surface, points over empty cells or off the raster's
    grid (any side, any shape of input) are not."""
    from base_placement.core.surface import SupportingSurface

    mask = np.zeros((4, 6), dtype=bool)
    mask[1:3, 2:5] = True
    surface = SupportingSurface(np.array([1.0, -1.0]), 0.5, mask)
    rng = np.random.default_rng(0)
    xy = rng.uniform([0.0, -2.0], [5.0, 2.0], size=(7, 30, 2))
    ij = np.floor((xy - surface.origin) / surface.cell).astype(int)
    on_grid = (ij[..., 0] >= 0) & (ij[..., 0] < 6) & (ij[..., 1] >= 0) & (ij[..., 1] < 4)
    expected = np.zeros(xy.shape[:-1], dtype=bool)
    expected[on_grid] = mask[ij[..., 1][on_grid], ij[..., 0][on_grid]]
    got = surface.contains(xy)
    assert got.shape == (7, 30) and np.array_equal(got, expected)
    assert expected.any() and (~on_grid).any()
    assert not surface.contains(np.array([[-100.0, 0.0], [2.2, 100.0]])).any()


def _top_with_hole():
    """A table top (a 1 cm lattice at TOP, x -0.8..0, y -0.5..0.5) missing its points over
    x -0.40..-0.30, y -0.05..0.05 (an item's shadow): the object stands at x -0.6."""
    cloud = lattice((-0.8, 0.0), (-0.5, 0.5), (TOP, TOP))
    hole = (cloud[:, 0] > -0.405) & (cloud[:, 0] < -0.295) & (np.abs(cloud[:, 1]) < 0.055)
    return cloud[~hole]


def _flat_box(x_lo, x_hi, y_lo, y_hi, z=TOP - 0.03, half_z=0.02):
    from base_placement.core.swept import SweptBoxes

    centre = np.array([[[(x_lo + x_hi) / 2, (y_lo + y_hi) / 2, z]]])
    half = np.array([[[(x_hi - x_lo) / 2, (y_hi - y_lo) / 2, half_z]]])
    return SweptBoxes(centre, np.eye(3)[None, None], half)


def _view_of_top():
    """A camera 1.5 m up over the top's edge (x = 0) looking straight down: it sees the top and,
    beyond its edge, the floor."""
    from base_placement.core.camera import CameraIntrinsics, look_at
    from base_placement.core.carving import DepthView
    from base_placement.synthetic import Box, SyntheticScene, raycast_depth

    boxes = [Box("floor", (-3.0, -3.0, -0.05), (3.0, 3.0, 0.0)), Box("top", (-0.8, -0.5, TOP - 0.03), (0.0, 0.5, TOP))]
    intr = CameraIntrinsics.from_fovy(160, 120, np.radians(60.0))
    T = look_at(np.array([0.05, 0.0, 1.5]), np.array([0.05, 0.0, 0.0]), up=(1.0, 0.0, 0.0))
    depth = raycast_depth(SyntheticScene(tuple(boxes), (0.0, 0.0, 0.0), (0.1, 0.1), intr, T, (-3, 3, -3, 3)))
    return DepthView(depth, intr, T)


def test_the_stowed_hand_meets_the_surface_at_its_points_where_a_look_saw_past_its_edge():
    """Given the looks, a box that ends 1 cm short of the top's edge points is clear where the
    camera saw the floor beyond the edge (the raster, grown by a cell, takes it as under the top,
    as it still does on a cloud alone); one that covers an edge point, or lies over the
    interior, or over a part the camera did not see (a hole in the points, inside the top)
    meets it."""
    cloud = _top_with_hole()
    surface = supporting_surface(cloud, np.array([-0.6, 0.0, TOP + 0.05]), TOP, 0.9, cell=0.02)
    rim = surface.rim_points(cloud, TOP)
    views = [_view_of_top()]
    assert len(rim) and np.all(rim[:, 0] <= 1e-9)
    short = _flat_box(0.01, 0.15, -0.05, 0.05)        # the edge's points are at x = 0
    assert under_surface(short, surface, TOP, 0.05).all()                           # a cloud alone
    assert under_surface(short, surface, TOP, 0.05, rim=rim).all()                  # no looks: the raster
    assert not under_surface(short, surface, TOP, 0.05, rim=rim, views=views).any()  # 1 cm clear
    for box in (_flat_box(-0.005, 0.15, -0.05, 0.05),   # over the edge's last column of points
                _flat_box(-0.25, -0.15, -0.05, 0.05),   # over the interior
                _flat_box(-0.38, -0.32, -0.02, 0.02)):  # over the hole: not seen, taken as top
        assert under_surface(box, surface, TOP, 0.05, rim=rim, views=views).all()
    high = _flat_box(-0.25, -0.15, -0.05, 0.05, z=TOP + 0.1)
    assert not under_surface(high, surface, TOP, 0.05, rim=rim, views=views).any()


def test_an_edge_no_look_saw_past_keeps_the_rasters_margin():
    """The same top, its last 4 cm of points missing along the edge (seen short of it): where no
    look saw past the border, the raster's grown cell still counts."""
    cloud = lattice((-0.8, 0.0), (-0.5, 0.5), (TOP, TOP))
    short_top = cloud[cloud[:, 0] < -0.035]
    surface = supporting_surface(short_top, np.array([-0.6, 0.0, TOP + 0.05]), TOP, 0.9, cell=0.02)
    rim = surface.rim_points(short_top, TOP)
    views = [_view_of_top()]  # it sees the top out to x = 0: nothing seen past there
    just_off = _flat_box(-0.025, 0.1, -0.05, 0.05)   # 1 cm off the last points, over the unseen strip
    assert under_surface(just_off, surface, TOP, 0.05, rim=rim, views=views).all()


def test_the_surfaces_solid_cells_are_its_interior_and_what_was_not_seen():
    cloud = _top_with_hole()
    surface = supporting_surface(cloud, np.array([-0.6, 0.0, TOP + 0.05]), TOP, 0.9, cell=0.02)
    solid = surface.solid
    assert solid.sum() < surface.mask.sum() and not (solid & ~surface.mask).any()
    assert surface.over_solid(np.array([[-0.35, 0.0], [-0.2, 0.3]])).all()   # the hole; the interior
    assert not surface.over_solid(np.array([[0.005, 0.0], [0.03, 0.0]])).any()  # the seen border cell, the ring

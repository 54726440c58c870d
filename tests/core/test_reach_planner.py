"""The reach strategy: model distances, the arm's swept volume against the paper's corridor,
and properties of its plans (reasons named, candidates feasible in the model)."""

import math

import numpy as np
import pytest

from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams
from base_placement.core.planner import REACH_REASONS, plan_placements
from base_placement.core.reachability import ReachabilityMap, shipped_map, signed_margin

TABLE_Z = 0.74
BOX = (0.05, 0.10)  # width, height


def _lattice(x, y, z, step=0.005):
    """Points filling the box [x0, x1] x [y0, y1] x [z0, z1] every ``step`` metres."""
    axes = [np.arange(lo, hi + 1e-9, step) if hi > lo else np.array([lo]) for lo, hi in (x, y, z)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def _table(edge_x=0.4, thick_to=TABLE_Z):
    """A table top ending at x = edge_x (towards +x), 1 m wide in y, sampled every 1 cm."""
    return _lattice((edge_x - 0.8, edge_x), (-0.5, 0.5), (TABLE_Z, thick_to), 0.01)


def _grid():
    return OccupancyGrid(np.zeros((80, 80), np.int8), 0.05, (-2.0, -2.0))


def _plan(cloud, obj, strategy, **extra):
    # one direction (+x) is enough here; 2 pi / 8 apart keeps the others out of the way
    params = PlannerParams(strategy=strategy, angle_step=math.pi / 4, **extra)
    return plan_placements(object_position=np.array(obj), object_size=BOX, cloud=cloud,
                           grid=_grid(), params=params)


def _try(plan, distance, direction=0):
    direction = plan.directions[direction]  # 0: towards +x; with angle_step pi / 4, 1: 45 degrees
    return min(direction.tries, key=lambda t: abs(t.distance - distance))


def test_swept_volume_rejects_a_corridor_blocked_under_the_table_top_that_the_cuboid_accepts():
    # object 0.36 m in from the table edge, the stand point 0.70 m away: the side grasp there
    # swings the arm link up from a shoulder about at table height, so its lower side dips
    # below the table top in front of the table; an item standing there, its top 3 cm below
    # the table top, is in its way.
    obj = (0.0, 0.0, TABLE_Z + BOX[1] / 2)
    table = _table(0.36)
    item = _lattice((0.40, 0.47), (-0.12, 0.04), (0.45, TABLE_Z - 0.03))
    paper = _try(_plan(np.vstack([table, item]), obj, "paper", d_min=0.70, d_max=0.75), 0.70)
    assert paper.distance == pytest.approx(0.70)
    assert paper.accepted  # its corridor lies in the object's height band, above the item
    clear = _try(_plan(table, obj, "reach"), 0.70)
    assert clear.accepted and clear.grasp == "side"
    blocked = _try(_plan(np.vstack([table, item]), obj, "reach"), 0.70)
    assert blocked.reasons == ("arm",) and blocked.arm_points > 10


def test_swept_volume_accepts_a_corridor_the_cuboid_rejects_only_because_of_the_surface():
    # object 0.1 m in from the edge, the stand point 0.5 m away: the supporting surface is seen
    # 3 cm thick (a tablecloth, or depth noise), above the corridor's 2 cm surface clearance.
    obj = (0.3, 0.0, TABLE_Z + BOX[1] / 2)
    cloud = _table(0.4, thick_to=TABLE_Z + 0.03)
    paper = _try(_plan(cloud, obj, "paper"), 0.50)
    assert paper.reasons == ("arm",)
    reach = _try(_plan(cloud, obj, "reach"), 0.50)
    assert reach.accepted and reach.grasp == "top"


def test_swept_volume_rejects_a_tall_item_beside_the_path_that_the_cuboid_misses():
    obj = (0.3, 0.0, TABLE_Z + BOX[1] / 2)
    beside = (0.37, 0.41), (-0.07, -0.035)  # just outside the corridor's half-width, in the arm's way
    for height, rejected in ((0.40, True), (0.10, False)):  # the arm passes over a short one
        item = _lattice(*beside, (TABLE_Z, TABLE_Z + height))
        cloud = np.vstack([_table(0.45), item])
        assert _try(_plan(cloud, obj, "paper"), 0.50).accepted
        reach = _try(_plan(cloud, obj, "reach"), 0.50)
        assert ("arm" in reach.reasons) is rejected, (height, reach)


def test_reach_plans_name_every_rejection_and_keep_only_feasible_candidates():
    model = shipped_map("hsr")
    rng = np.random.default_rng(3)
    obj = np.array([0.2, 0.1, TABLE_Z + BOX[1] / 2])
    clutter = [_lattice((x, x + 0.05), (y, y + 0.05), (TABLE_Z, TABLE_Z + h)) for x, y, h in
               zip(rng.uniform(-0.3, 0.3, 5), rng.uniform(-0.4, 0.4, 5), rng.uniform(0.05, 0.3, 5))]
    cloud = np.vstack([_table(0.4)] + clutter)
    params = PlannerParams(strategy="reach", reach_keep=2)
    plan = plan_placements(object_position=obj, object_size=BOX, cloud=cloud, grid=_grid(),
                           params=params)
    support = obj[2] - BOX[1] / 2
    assert plan.candidates
    for direction in plan.directions:
        assert len(direction.kept_tries) <= 2
        steps = np.diff([t.distance for t in direction.tries])
        np.testing.assert_allclose(steps, params.reach_step)
        for t in direction.tries:
            assert set(t.reasons) <= set(REACH_REASONS)
            # reach and arm are checked exactly where map and body passed
            assert (t.margin is None) == bool({"map", "body"} & set(t.reasons))
            if t.margin is None:
                assert t.gap is None and t.grasp is None and not {"reach", "arm"} & set(t.reasons)
                continue
            assert ("reach" in t.reasons) == (t.margin <= 0)
            if t.accepted:
                assert model.best_margin(support, BOX[1], t.gap, t.distance) > 0
        margins = [t.margin for t in direction.tries if t.accepted]
        assert [t.margin for t in direction.kept_tries] == sorted(margins, reverse=True)[:2]
    for pose, (_, t) in zip(plan.candidates, plan.candidate_directions):
        # the arm plane (0.078 m left of the base centre) passes through the object
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        lateral = -(obj[0] - pose.x) * s + (obj[1] - pose.y) * c
        assert lateral == pytest.approx(model.arm.offset_y, abs=1e-9)
        assert plan.candidate_margins[pose] == t.margin


def test_an_object_out_of_every_reach_is_rejected_with_reason_reach():
    obj = np.array([0.0, 0.0, 1.6])  # on a 1.55 m shelf: above the modelled surfaces
    cloud = _lattice((-0.4, 0.4), (-0.4, 0.4), (1.55, 1.55), 0.01)
    plan = plan_placements(object_position=obj, object_size=BOX, cloud=cloud, grid=_grid(),
                           params=PlannerParams(strategy="reach"))
    assert plan.candidates == []
    assert all("reach" in t.reasons for d in plan.directions for t in d.tries)


def test_strategy_parameters_are_checked():
    from base_placement.core.errors import InvalidParameterError

    assert PlannerParams().strategy == "reach"  # the better strategy is the default (README)
    with pytest.raises(InvalidParameterError, match="strategy"):
        PlannerParams(strategy="nearest")
    with pytest.raises(InvalidParameterError, match="reach_step"):
        PlannerParams(strategy="reach", reach_step=0.0001)
    with pytest.raises(InvalidParameterError, match="reach_keep"):
        PlannerParams(strategy="reach", reach_keep=0)
    for bad in (-0.1, 0.001, 4.0, float("nan"), "fine"):
        with pytest.raises(InvalidParameterError, match="reach_refine_step"):
            PlannerParams(reach_refine_step=bad)
    assert PlannerParams(reach_refine_step=0).reach_refine_step == 0.0  # never refine


def test_with_no_candidate_the_directions_are_refined():
    # obstacles all round beside the table but a pocket for the base at 12.7 degrees, 0.6 m out:
    # between two of the coarse directions (about 25 degrees apart), so only the refined pass
    # (10 degrees apart) stands the round base in it
    obj = np.array([0.0, 0.0, TABLE_Z + BOX[1] / 2])
    bearing = math.radians(12.7)
    pocket = 0.6 * np.array([math.cos(bearing), math.sin(bearing)])
    around = _lattice((0.32, 1.3), (-1.3, 1.3), (0.2, 0.5), 0.03)
    r = np.hypot(around[:, 0], around[:, 1])
    around = around[(r > 0.3) & (r < 1.3) & (np.hypot(*(around[:, :2] - pocket).T) > 0.27)]
    cloud = np.vstack([_table(0.3), around])
    plan = lambda params: plan_placements(object_position=obj, object_size=BOX, cloud=cloud,  # noqa: E731
                                          grid=_grid(), params=params)
    coarse = plan(PlannerParams(reach_refine_step=0.0))
    assert len(coarse.directions) == 14 and coarse.candidates == []
    refined = plan(PlannerParams())
    assert len(refined.directions) == 36 and refined.candidates
    for pose in refined.candidates:
        assert np.hypot(pose.x - pocket[0], pose.y - pocket[1]) < 0.06


def _pocket_scene(bearing_deg, radius):
    """The table and obstacles all round beside it, but a pocket ``radius`` m wide for the base
    0.6 m out at ``bearing_deg``."""
    bearing = math.radians(bearing_deg)
    pocket = 0.6 * np.array([math.cos(bearing), math.sin(bearing)])
    around = _lattice((0.32, 1.3), (-1.3, 1.3), (0.2, 0.5), 0.03)
    r = np.hypot(around[:, 0], around[:, 1])
    around = around[(r > 0.3) & (r < 1.3) & (np.hypot(*(around[:, :2] - pocket).T) > radius)]
    return np.vstack([_table(0.3), around])


def _best(plan):
    return max(plan.candidate_margins.values())


def test_candidates_short_of_the_sure_margin_are_weighed_against_the_refined_directions():
    # a pocket at 13 degrees: the coarse directions (about 25 degrees apart) stand the base at
    # its edge with 4.5 cm of margin, the refined ones (10 degrees) in it with 8 cm
    obj = np.array([0.0, 0.0, TABLE_Z + BOX[1] / 2])
    cloud = _pocket_scene(13.0, 0.345)
    plan = lambda **kw: plan_placements(object_position=obj, object_size=BOX, cloud=cloud,  # noqa: E731
                                        grid=_grid(), params=PlannerParams(**kw))
    coarse = plan(reach_refine_step=0.0)
    assert len(coarse.directions) == 14 and 0.0 < _best(coarse) < 0.05
    sure = plan()  # the default sure margin (2 cm): the coarse candidates stand
    assert len(sure.directions) == 14 and sure.candidates == coarse.candidates
    weighed = plan(reach_sure_margin=0.05)  # all short of it: the refined directions' better one
    assert len(weighed.directions) == 36 and _best(weighed) > _best(coarse) + 0.02


def test_the_coarse_plan_is_kept_when_the_refined_directions_do_no_better():
    # a floor obstacle in line with +x: the coarse directions beside it keep 4.5 cm of margin,
    # the refined ones, nearer the obstacle, less
    obj = np.array([0.0, 0.0, TABLE_Z + BOX[1] / 2])
    cloud = np.vstack([_table(0.3), _lattice((0.45, 1.3), (-0.05, 0.05), (0.2, 0.5), 0.02)])
    plan = lambda **kw: plan_placements(object_position=obj, object_size=BOX, cloud=cloud,  # noqa: E731
                                        grid=_grid(), params=PlannerParams(**kw))
    coarse = plan(reach_sure_margin=0.0)
    refined = plan(angle_step=PlannerParams().reach_refine_step, reach_refine_step=0.0)
    assert _best(refined) < _best(coarse)
    weighed = plan(reach_sure_margin=1.0)
    assert len(weighed.directions) == 14 and weighed.candidates == coarse.candidates


def test_a_negative_sure_margin_is_refused():
    from base_placement.core.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="reach_sure_margin"):
        PlannerParams(reach_sure_margin=-0.01)


def test_the_round_base_stands_where_the_papers_square_body_box_meets_a_tables_edge():
    # a stand point 0.6 m out at 45 degrees to the table's edge, its centre 0.27 m from it: the
    # round base (0.22 m) is clear of the table top; the paper's square body box, turned 45
    # degrees, puts a corner over it. (The stowed hand, reaching out towards the table at this
    # heading, ends 3 cm short of the top's edge points: on the cloud alone the raster, grown by
    # a cell, with the 2 cm parking allowance, rules the try out as ``arm``.)
    obj = (-0.15, 0.0, TABLE_Z + BOX[1] / 2)
    cloud = _lattice((-0.8, 0.0), (-0.6, 0.8), (TABLE_Z, TABLE_Z), 0.01)
    square = _try(_plan(cloud, obj, "paper", d_min=0.6, d_max=0.8), 0.6, direction=1)
    disc = _try(_plan(cloud, obj, "reach"), 0.6, direction=1)
    assert square.distance == pytest.approx(0.6) and square.body_points > 10 and "body" in square.reasons
    assert disc.body_points == 0 and disc.reasons == ("arm",) and disc.arm_points == 0


def test_body_discs_count_exactly_the_points_in_each_round_footprint():
    # the counts placed among the try distances against a point-by-point test of every disc,
    # with points on and about the discs' rims (directions around the whole circle)
    from base_placement.core.polar import relative_columns
    from base_placement.core.reach_strategy import count_body_discs

    rng = np.random.default_rng(7)
    params = PlannerParams(strategy="reach")
    pos = np.array([0.1, -0.2, 0.79])
    angles = np.array(params.direction_angles())
    cos_a, sin_a = np.cos(angles), np.sin(angles)
    dists = 0.46 + 0.02 * np.arange(14)
    ring = rng.uniform(0.0, 2.0 * math.pi, 3000)
    onto = rng.integers(0, len(angles), 3000), rng.integers(0, len(dists), 3000)
    centres = pos[:2] + dists[onto[1], None] * np.stack([cos_a[onto[0]], sin_a[onto[0]]], axis=-1)
    rim = centres + params.robot_radius * np.stack([np.cos(ring), np.sin(ring)], axis=-1)
    xy = np.vstack([rim, pos[:2] + rng.uniform(-1.2, 1.2, (6000, 2))])
    cloud = np.column_stack([xy, rng.uniform(0.0, 1.5, len(xy))])
    got = count_body_discs(cloud, pos, cos_a, sin_a, dists, params, relative_columns(cloud, pos))
    z, dx, dy, _ = relative_columns(cloud, pos)
    height = (z > params.floor_clearance) & (z <= params.robot_height)
    r = params.robot_radius
    for i in range(len(angles)):
        t = dy * cos_a[i] - dx * sin_a[i]
        s = dx * cos_a[i] + dy * sin_a[i]
        half = np.sqrt(np.maximum(r * r - t * t, 0.0))
        for k, d in enumerate(dists):
            inside = height & (np.abs(t) <= r) & (s - half <= d) & (d <= s + half)
            assert got[i, k] == np.count_nonzero(inside), (i, k)
    assert got.sum() > 0


def _window_model(window: float) -> ReachabilityMap:
    """A reachability model whose only feasible cell, where the surface is 0.3 m or more ahead,
    is a top grasp at ``window`` m (a 1 cm window between the 2 cm tries); nearer surfaces
    (a 0.22 m gap) are reachable at 0.50 and 0.62 m, which sets the band the tries step over."""
    hsr = shipped_map("hsr")
    axes = (np.array([0.64, 0.84]), np.array([0.05, 0.15]), np.array([0.22, 0.30, 0.60]),
            np.round(np.arange(0.38, 0.781, 0.01), 3))
    feasible = np.zeros(tuple(len(a) for a in axes), bool)
    d = axes[3]
    feasible[:, :, 0, np.isclose(d, 0.50) | np.isclose(d, 0.62)] = True
    feasible[:, :, 1:, np.isclose(d, window)] = True
    margin = signed_margin(feasible, 0.01)
    pitch = np.where(feasible, math.radians(70.0), np.nan)
    branch = np.where(feasible, 0, -1).astype(np.int8)
    none = np.full(feasible.shape, -0.5)
    return ReachabilityMap("window", axes, {"top": margin, "side": none},
                           {"top": pitch, "side": np.full(feasible.shape, np.nan)},
                           {"top": branch, "side": np.full(feasible.shape, -1, np.int8)}, hsr.arm, 0.066)


def test_a_feasible_window_narrower_than_the_tries_step_is_found():
    # a small table top under the object, so the surface is about 0.45 m ahead of every try:
    # the model reaches only from 0.55 m; the tries every 2 cm from 0.50 m are 0.54 and 0.56
    model = _window_model(0.55)
    obj = np.array([0.0, 0.0, TABLE_Z + BOX[1] / 2])
    cloud = _lattice((-0.1, 0.1), (-0.1, 0.1), (TABLE_Z, TABLE_Z), 0.01)
    plan = lambda **extra: plan_placements(object_position=obj, object_size=BOX, cloud=cloud,  # noqa: E731
                                           grid=_grid(), params=PlannerParams(**extra), reach_map=model)
    stepped = plan(reach_refine_step=0.0)   # the reach_step tries only: every one infeasible
    tried = {round(t.distance, 3) for d in stepped.directions for t in d.tries}
    assert stepped.candidates == [] and 0.55 not in tried and {0.54, 0.56} <= tried
    found = plan()
    assert found.candidates
    for _, t in found.candidate_directions:  # the exact reference: the model itself at the try
        assert t.distance == pytest.approx(0.55)
        assert model.best_margin(TABLE_Z, BOX[1], t.gap, t.distance) > 0 and t.margin > 0


def test_a_stand_point_off_a_table_corner_takes_the_stowed_hand_closed():
    # the campaign's table (0.8 x 1.8 m) near its corner (-0.4, -0.9): standing diagonally off
    # the corner, the stowed hand reaches across the arm plane towards the table's side; closed
    # (13 cm, the palm) it passes beside the corner, with the open fingers' width (15 cm) it
    # meets the top's slab there as the cloud alone gives it (the raster, grown by a cell)
    from dataclasses import replace

    model = shipped_map("hsr")
    table = _lattice((-0.4, 0.4), (-0.9, 0.2), (TABLE_Z, TABLE_Z), 0.01)
    obj = np.array([-0.25, -0.4, TABLE_Z + BOX[1] / 2])

    def corner_try(reach_map):
        plan = plan_placements(object_position=obj, object_size=BOX, cloud=table, grid=_grid(), reach_map=reach_map,
                               params=PlannerParams(reach_refine_step=0.0, reach_sure_margin=0.0))
        direction = min(plan.directions, key=lambda d: abs(math.degrees(d.angle) - 228.76))
        t = min(direction.tries, key=lambda t: abs(t.distance - 0.70))
        assert t.x < -0.4 and t.y < -0.9  # beyond the corner, both ways
        return t

    assert corner_try(model).accepted
    # a model that knows neither the closed hand nor its fingers: the hand open, one box
    opened = corner_try(replace(model, arm=replace(model.arm, closed_half_width=0.0, finger_length=0.0)))
    assert opened.reasons == ("arm",) and opened.arm_points == 0  # the stowed hand under the top


def test_the_stowed_hands_closed_fingers_pass_beside_a_table_corner():
    # diagonally off the corner (-0.4, -0.9) of the campaign's table, 0.70 m from the object: the
    # stowed hand's fingertips reach over the top's corner. The closed fingers are 2.8 cm wide and
    # 2.4 cm thick (the simulated HSR's), under the palm's 13 x 6 cm: as measured they pass beside
    # the corner; a hand taken as the palm's box to the tips would meet the top's slab there.
    # (With no allowance for where the base parks: the geometry alone.)
    from dataclasses import replace

    model = shipped_map("hsr")
    assert model.arm.fingers_known
    table = _lattice((-0.4, 0.4), (-0.9, 0.2), (TABLE_Z, TABLE_Z), 0.01)
    obj = np.array([-0.18, -0.41, TABLE_Z + BOX[1] / 2])

    def corner_try(reach_map, stow_margin=0.0):
        plan = plan_placements(object_position=obj, object_size=BOX, cloud=table, grid=_grid(), reach_map=reach_map,
                               params=PlannerParams(reach_refine_step=0.0, reach_sure_margin=0.0,
                                                    stow_margin=stow_margin))
        direction = min(plan.directions, key=lambda d: abs(math.degrees(d.angle) - 228.76))
        t = min(direction.tries, key=lambda t: abs(t.distance - 0.70))
        assert t.x < -0.4 and t.y < -0.9  # beyond the corner, both ways
        return t

    assert corner_try(model).accepted
    one_box = corner_try(replace(model, arm=replace(model.arm, finger_length=0.0)))
    assert one_box.reasons == ("arm",) and one_box.arm_points == 0  # the stowed hand under the top
    # the base may park 2 cm off (the default stow_margin): on the cloud alone the surface is its
    # raster, grown by a cell, and with that allowance the try is refused as the hand's (given
    # the looks, the corner's points decide: the next test)
    careful = corner_try(model, stow_margin=PlannerParams().stow_margin)
    assert PlannerParams().stow_margin == 0.02 and careful.reasons == ("arm",) and careful.arm_points == 0


def _corner_view():
    """A camera 1.6 m up over the campaign's table corner (-0.4, -0.9) looking straight down: it
    sees the top and the floor beyond both edges."""
    from base_placement.core.camera import CameraIntrinsics, look_at
    from base_placement.core.carving import DepthView
    from base_placement.synthetic import Box, SyntheticScene, raycast_depth

    boxes = (Box("floor", (-3.0, -3.0, -0.05), (3.0, 3.0, 0.0)),
             Box("top", (-0.4, -0.9, TABLE_Z - 0.03), (0.4, 0.2, TABLE_Z)))
    intr = CameraIntrinsics.from_fovy(320, 240, np.radians(70.0))
    T = look_at(np.array([-0.45, -0.85, 1.6]), np.array([-0.45, -0.85, 0.0]), up=(1.0, 0.0, 0.0))
    depth = raycast_depth(SyntheticScene(boxes, (0.0, 0.0, 0.0), (0.1, 0.1), intr, T, (-3, 3, -3, 3)))
    return DepthView(depth, intr, T)


def test_given_the_looks_the_stowed_hand_passes_a_table_corner_by_its_points():
    # the corner of the test above: the palm's box passes 3.4 cm beside the corner's points and
    # the closed fingers 4.3 cm. On the cloud alone the surface's raster, grown by a cell, takes
    # the 2 cm the base may park off (stow_margin) and more; given a look that saw the floor
    # beyond the corner, the points decide: clear with 2 cm, not with 4
    table = _lattice((-0.4, 0.4), (-0.9, 0.2), (TABLE_Z, TABLE_Z), 0.01)
    obj = np.array([-0.18, -0.41, TABLE_Z + BOX[1] / 2])

    def corner_try(stow_margin, views=()):
        plan = plan_placements(object_position=obj, object_size=BOX, cloud=table, grid=_grid(), views=views,
                               params=PlannerParams(reach_refine_step=0.0, reach_sure_margin=0.0,
                                                    stow_margin=stow_margin))
        direction = min(plan.directions, key=lambda d: abs(math.degrees(d.angle) - 228.76))
        t = min(direction.tries, key=lambda t: abs(t.distance - 0.70))
        assert t.x < -0.4 and t.y < -0.9
        return t

    views = [_corner_view()]
    assert corner_try(0.02).reasons == ("arm",)          # the cloud alone: the raster
    assert corner_try(0.02, views).accepted               # the points, 3.4 cm away
    assert corner_try(0.04, views).reasons == ("arm",)    # an allowance of 4 cm: under the top


def test_a_negative_stow_margin_is_refused():
    from base_placement.core.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="stow_margin"):
        PlannerParams(stow_margin=-0.01)


def _cluttered_table():
    """The table with five boxes and a bottle on it and the object among them, a chair-like block on the
    floor beside the table (the map check refuses some tries, the body check others)."""
    rng = np.random.default_rng(3)
    obj = np.array([0.2, 0.1, TABLE_Z + BOX[1] / 2])
    clutter = [_lattice((x, x + 0.05), (y, y + 0.05), (TABLE_Z, TABLE_Z + h)) for x, y, h in
               zip(rng.uniform(-0.3, 0.3, 5), rng.uniform(-0.4, 0.4, 5), rng.uniform(0.05, 0.3, 5))]
    chair = _lattice((0.75, 0.95), (-0.1, 0.1), (0.05, 0.45), step=0.02)
    bottle = _lattice((0.28, 0.31), (0.14, 0.17), (TABLE_Z, TABLE_Z + 0.3))  # beside the way to the edge
    return obj, np.vstack([_table(0.4), chair, bottle] + clutter)


def test_the_reach_checks_of_the_tries_asked_for_are_those_of_every_try_to_the_bit():
    from base_placement.core.reach_strategy import near_cloud, near_radius
    from base_placement.core.reach_planner import reach_checks, reach_distances

    model = shipped_map("hsr")
    obj, cloud = _cluttered_table()
    params = PlannerParams(strategy="reach")
    dists = reach_distances(model, obj[2] - BOX[1] / 2, BOX[1], params.reach_step)
    angles = params.direction_angles()
    cos_a, sin_a = np.cos(angles), np.sin(angles)
    near, columns = near_cloud(cloud, obj, near_radius(model, dists, params), params.floor_clearance)
    args = (near, obj, BOX[1], 0.06, params, model, cos_a, sin_a, dists, columns)
    every = reach_checks(*args)
    todo = np.random.default_rng(0).random((len(angles), len(dists))) < 0.3
    some = reach_checks(*args, todo=todo)
    # the scene exercises every verdict among the tries asked for
    assert (every.margin[todo] > 0).any() and (every.margin[todo] <= 0).any()
    assert every.arm_points[todo].any() and every.top[todo].any() and not every.top[todo].all()
    for name in ("margin", "gap", "top", "pitch", "branch", "arm_points", "stow_blocked"):
        a, b = getattr(every, name), getattr(some, name)
        np.testing.assert_array_equal(a[todo], b[todo], err_msg=name)  # exactly, not approximately
    assert np.isnan(some.margin[~todo]).all() and np.isnan(some.gap[~todo]).all()
    assert not some.arm_points[~todo].any() and not some.stow_blocked[~todo].any()
    np.testing.assert_array_equal(every.yaw, some.yaw)


def test_reach_plans_check_reach_and_arm_only_where_map_and_body_pass_and_ablations_plan_their_own():
    from base_placement.core.errors import InvalidInputError

    obj, cloud = _cluttered_table()
    params = PlannerParams(strategy="reach")
    kw = dict(object_position=obj, object_size=BOX, cloud=cloud, grid=_grid(), params=params)
    full = plan_placements(**kw)
    tries = [t for d in full.directions for t in d.tries]
    assert any("body" in t.reasons for t in tries)  # the scene has tries the body check refuses
    unchecked = [t for t in tries if t.margin is None]
    assert unchecked and all({"map", "body"} & set(t.reasons) for t in unchecked)
    # without the body check, its refused tries are checked and some of them become candidates
    no_body = plan_placements(**kw, checks=("map", "arm"))
    assert no_body.checks == ("map", "arm")
    by_place = {(t.x, t.y): t for d in no_body.directions for t in d.tries}
    freed = [t for t in tries if t.reasons == ("body",)]
    assert freed and all(by_place[(t.x, t.y)].margin is not None for t in freed)
    assert set(no_body.candidates) - set(full.candidates)
    # the full plan cannot pretend to be that ablation: its body-refused tries were never checked
    with pytest.raises(InvalidInputError, match="plan with checks"):
        full.with_checks(("map", "arm"))
    # dropping a check the plan did not skip on is exact: the arm check
    assert full.with_checks(("map", "body")).candidates == plan_placements(**kw, checks=("map", "body")).candidates
    with pytest.raises(InvalidInputError, match="unknown check"):
        plan_placements(**kw, checks=("map", "elbow"))


def test_a_pocket_narrower_than_the_refined_directions_is_found_between_them():
    # a pocket at 5 degrees, 6 cm wider than the round base: the refined directions (0 and 10
    # degrees) pass it 5 cm off its middle and meet the obstacles; the fine directions between
    # them (2.5 degrees apart) stand the base in it
    obj = np.array([0.0, 0.0, TABLE_Z + BOX[1] / 2])
    cloud = _pocket_scene(5.0, PlannerParams().robot_radius + 0.03)
    plan = lambda **kw: plan_placements(object_position=obj, object_size=BOX, cloud=cloud,  # noqa: E731
                                        grid=_grid(), params=PlannerParams(**kw))
    refined = plan(reach_fine_step=0.0)
    assert refined.candidates == [] and len(refined.directions) == 36
    fine = plan()
    assert fine.candidates and len(fine.directions) == 36 + 108  # both passes' directions, in order
    angles = [d.angle for d in fine.directions]
    assert angles == sorted(angles)
    pocket = 0.6 * np.array([math.cos(math.radians(5.0)), math.sin(math.radians(5.0))])
    for pose in fine.candidates:
        assert np.hypot(pose.x - pocket[0], pose.y - pocket[1]) < 0.035


def test_the_fine_step_is_checked():
    from base_placement.core.errors import InvalidParameterError

    for bad in (-0.1, math.radians(0.5), 4.0):
        with pytest.raises(InvalidParameterError, match="reach_fine_step"):
            PlannerParams(reach_fine_step=bad)
    assert PlannerParams(reach_fine_step=0).reach_fine_step == 0.0  # never

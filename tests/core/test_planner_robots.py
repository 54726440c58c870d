"""The planner for bases and arms other than the paper's: a box base and an arm reaching
sideways (Stretch-like) against brute-force checks of every stand point on random scenes."""

import math

import numpy as np
import pytest
from matplotlib.path import Path as MplPath

from base_placement import OccupancyGrid, PlannerParams, Pose2D, plan_placements
from base_placement.core.footprint import Footprint
from base_placement.core.ranking import candidate_costs, rank_candidates

BOX = ((0.048, 0.171), (0.048, -0.170), (-0.276, -0.170), (-0.276, 0.171))
SIDEWAYS = PlannerParams(footprint=BOX, footprint_padding=0.02, robot_height=1.4, d_min=0.45, d_max=0.9,
                         arm_direction=-math.pi / 2, strategy="paper", k_obs=3)


def random_scene(seed: int):
    """A 6 x 6 m room with a table (occupied in the map, its top in the cloud), boxes on the
    floor (in the map and the cloud) and an object on the table."""
    rng = np.random.default_rng(seed)
    res = 0.05
    n = 120
    data = np.zeros((n, n), np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    cx, cy = rng.uniform(-0.5, 0.5, 2)
    hx, hy = rng.uniform(0.3, 0.9), rng.uniform(0.3, 0.5)
    yaw = rng.uniform(-math.pi, math.pi)
    grid = OccupancyGrid(data, res, (-3.0, -3.0))
    xs, ys = np.meshgrid(np.arange(-hx, hx, 0.02), np.arange(-hy, hy, 0.02))
    c, s = math.cos(yaw), math.sin(yaw)
    top = np.column_stack([cx + c * xs.ravel() - s * ys.ravel(), cy + s * xs.ravel() + c * ys.ravel(),
                           np.full(xs.size, 0.74)])
    legs = np.array([[sx * (hx - 0.05), sy * (hy - 0.05)] for sx in (-1, 1) for sy in (-1, 1)])
    leg_xy = np.column_stack([cx + c * legs[:, 0] - s * legs[:, 1], cy + s * legs[:, 0] + c * legs[:, 1]])
    cells = grid.world_to_cell(leg_xy)
    for r, q in cells:
        data[r - 1:r + 2, q - 1:q + 2] = 100
    clutter = []
    for _ in range(rng.integers(2, 6)):  # boxes on the floor, in the map and seen by the camera
        bx, by = rng.uniform(-2.0, 2.0, 2)
        pts = rng.uniform([bx - 0.1, by - 0.1, 0.06], [bx + 0.1, by + 0.1, 0.5], size=(200, 3))
        clutter.append(pts)
        for r, q in grid.world_to_cell(pts[:, :2]):
            data[r, q] = 100
    grid = OccupancyGrid(data, res, (-3.0, -3.0))
    u, v = rng.uniform(-0.6, 0.6) * hx, rng.uniform(-0.6, 0.6) * hy
    obj = np.array([cx + c * u - s * v, cy + s * u + c * v, 0.79])
    return grid, np.vstack([top, *clutter]), obj


def brute_force_free(grid, pose: Pose2D, footprint: Footprint) -> bool:
    """No occupied cell centre in the padded, turned polygon (a per-cell test), inside the map."""
    outline = footprint.turned(np.array([pose.xy]), np.array([pose.yaw]))[0]
    rows, cols = np.nonzero(grid.blocked(False))
    centres = grid.cell_to_world(np.column_stack([rows, cols]))
    inside = MplPath(outline).contains_points(centres, radius=1e-9) | MplPath(outline).contains_points(
        centres, radius=-1e-9)
    x0, x1, y0, y1 = grid.extent
    within = (outline[:, 0].min() >= x0) & (outline[:, 0].max() <= x1) & (outline[:, 1].min() >= y0) & (
        outline[:, 1].max() <= y1)
    return bool(within) and not inside.any()


def brute_force_body(cloud, pose: Pose2D, params) -> int:
    """Cloud points in the body: the footprint up to the first upper tier (or robot_height), each
    upper tier's polygon from its bottom to the next one's (the last to robot_height)."""
    upper = params.upper_body or ()
    lows = [params.floor_clearance] + [bottom for bottom, _ in upper]
    highs = lows[1:] + [params.robot_height]
    count = 0
    for low, high, polygon in zip(lows, highs, [params.footprint] + [p for _, p in upper]):
        outline = Footprint(polygon=polygon).turned(np.array([pose.xy]), np.array([pose.yaw]))[0]
        band = cloud[(cloud[:, 2] > low) & (cloud[:, 2] <= high)]
        count += int(MplPath(outline).contains_points(band[:, :2]).sum())
    return count


@pytest.mark.parametrize("seed", range(12))
def test_box_base_stand_points_are_free_and_face_the_object_with_the_arm(seed):
    grid, cloud, obj = random_scene(seed)
    plan = plan_placements(object_position=obj, object_size=(0.05, 0.1), cloud=cloud, grid=grid, params=SIDEWAYS)
    padded = SIDEWAYS.base_footprint
    assert plan.candidates  # every one of these scenes has stand points
    for cand in plan.candidates:
        assert brute_force_free(grid, cand, padded)
        assert brute_force_body(cloud, cand, SIDEWAYS) <= SIDEWAYS.k_obs
        # the arm's reach direction (base yaw - 90 degrees) points at the object
        arm = cand.yaw + SIDEWAYS.arm_direction
        bearing = math.atan2(obj[1] - cand.y, obj[0] - cand.x)
        assert abs(math.remainder(arm - bearing, 2 * math.pi)) < 1e-9
        # so the object lies on the base's right (-y in base_link)
        local_y = -math.sin(cand.yaw) * (obj[0] - cand.x) + math.cos(cand.yaw) * (obj[1] - cand.y)
        assert local_y < 0
    # every rejected try says why, and the map reason agrees with the brute force
    for d in plan.directions:
        for t in d.tries:
            pose = Pose2D(t.x, t.y, t.yaw)
            assert ("map" in t.reasons) == (not brute_force_free(grid, pose, padded))
            assert t.body_points == brute_force_body(cloud, pose, SIDEWAYS)
    start = Pose2D(2.0, 2.0, 0.0)
    ranked = rank_candidates(plan.candidates, obj, start)
    costs = candidate_costs(ranked, obj, start)
    assert set(ranked) == set(plan.candidates) and costs == sorted(costs)


def test_forward_arm_with_a_box_base_faces_the_object_head_on():
    grid, cloud, obj = random_scene(3)
    params = PlannerParams(footprint=BOX, strategy="paper", d_min=0.45, d_max=0.9)
    plan = plan_placements(object_position=obj, object_size=(0.05, 0.1), cloud=cloud, grid=grid, params=params)
    assert plan.candidates
    for cand in plan.candidates:
        assert cand.yaw == pytest.approx(math.atan2(obj[1] - cand.y, obj[0] - cand.x))


def test_box_base_is_turned_not_a_disc():
    """Beside a wall, a box base parked along the wall fits where its circumscribed disc does not."""
    res = 0.02
    data = np.zeros((150, 150), np.int8)
    data[:, 64] = 100  # a wall along the cells of column 64
    grid = OccupancyGrid(data, res, (-1.5, -1.5))
    wall_x = grid.cell_to_world(np.array([[0, 64]]))[0, 0]
    # object 0.62 m right of the wall; with the arm reaching along -y, the base stands 0.40 m
    # from it with its right side towards the object and its length along the wall, its left
    # side 0.22 - 0.171 m from the wall
    obj = np.array([wall_x + 0.62, 0.0, 0.79])
    params = PlannerParams(footprint=BOX, footprint_padding=0.0, d_min=0.4, d_max=0.5, angle_step=math.pi / 2,
                           arm_direction=-math.pi / 2, strategy="paper")
    plan = plan_placements(object_position=obj, object_size=(0.05, 0.1), cloud=np.array([[1.0, 1.0, 0.01]]),
                           grid=grid, params=params)
    towards_wall = plan.directions[2]  # the try at -x: between the object and the wall
    assert towards_wall.angle == pytest.approx(math.pi)
    assert towards_wall.tries[0].accepted  # 0.40 m: the box reaches only 0.171 m towards the wall
    disc = grid.discs_free(np.array([[towards_wall.tries[0].x, towards_wall.tries[0].y]]),
                           params.base_footprint.circumscribed_radius())
    assert not disc[0]  # its circumscribed disc (0.32 m) would reach the wall


@pytest.mark.parametrize("seed", range(8))
def test_stretch_reach_strategy_on_random_scenes(seed):
    """The default strategy with Stretch's profile and shipped model: free turned footprints, no
    cloud point in the body, the object in the gripper's plane on the base's right, within the
    arm's reach, and the model's margin positive."""
    from base_placement.robots import load_reach_model, load_robot

    profile = load_robot("stretch3")
    model = load_reach_model(profile)
    params = profile.planner_params()
    grid, cloud, obj = random_scene(seed)
    plan = plan_placements(object_position=obj, object_size=(0.05, 0.1), cloud=cloud, grid=grid, params=params,
                           reach_map=model, start=Pose2D(2.0, 2.0, 0.0))
    assert plan.candidates  # every one of these scenes has stand points
    arm = model.arm
    reach = arm.wrist_s + arm.max_extension + arm.hand_length + arm.tip_beyond_site
    for (_, t), cand in zip(plan.candidate_directions, plan.candidates):
        assert brute_force_free(grid, cand, params.base_footprint)
        assert brute_force_body(cloud, cand, params) <= params.k_obs
        c, s = math.cos(cand.yaw), math.sin(cand.yaw)
        local = np.array([c * (obj[0] - cand.x) + s * (obj[1] - cand.y), -s * (obj[0] - cand.x) + c * (obj[1] - cand.y)])
        assert local[1] < -0.18  # beyond the base's right side
        assert local[0] == pytest.approx(arm.offset_y, abs=1e-9)  # in the gripper's plane
        assert -local[1] <= reach
        assert t.margin > 0 and t.grasp in ("top", "side")
    for d in plan.directions:
        for t in d.tries:
            pose = Pose2D(t.x, t.y, t.yaw)
            assert ("map" in t.reasons) >= (not brute_force_free(grid, pose, params.base_footprint))

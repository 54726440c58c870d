import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from base_placement import OccupancyGrid, PlannerParams, Pose2D, plan_placements
from base_placement.benchmark.reference import plan_as_records, reference_plan
from base_placement.core.errors import InvalidInputError, InvalidParameterError, MapError

OBJ = np.array([0.0, 0.0, 0.80])
SIZE = (0.05, 0.10)
PARAMS = PlannerParams(robot_radius=0.2, d_min=0.5, d_max=1.0, angle_step=math.pi / 2, k_obs=2, strategy="paper")


def empty_grid(size=6.0, res=0.05):
    n = int(size / res)
    return OccupancyGrid(np.zeros((n, n), np.int8), res, (-size / 2, -size / 2))


def far_point_cloud():
    """A cloud with one point far from everything (the planner refuses an empty cloud)."""
    return np.array([[2.5, 2.5, 0.5]])


def block(centre, half, n=50, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(np.array(centre) - half, np.array(centre) + half, size=(n, 3))


def plan(cloud, grid=None, params=PARAMS, obj=OBJ):
    return plan_placements(object_position=obj, object_size=SIZE, cloud=cloud,
                           grid=grid or empty_grid(), params=params)


def test_free_scene_accepts_d_min_in_every_direction_facing_the_object():
    p = plan(far_point_cloud())
    assert len(p.directions) == 4
    assert [len(d.tries) for d in p.directions] == [1, 1, 1, 1]
    for cand, angle in zip(p.candidates, (0, math.pi / 2, math.pi, 3 * math.pi / 2)):
        assert math.hypot(cand.x, cand.y) == pytest.approx(0.5)
        assert math.atan2(cand.y, cand.x) % (2 * math.pi) == pytest.approx(angle, abs=1e-9)
        # yaw is exactly the bearing from the candidate to the object
        assert cand.yaw == math.atan2(OBJ[1] - cand.y, OBJ[0] - cand.x)
    assert all(isinstance(c, Pose2D) for c in p.candidates)


def test_body_obstacle_pushes_the_stand_point_out_by_r_r():
    # an obstacle at +x, 0.5 m away, 0.3 m high: the try at 0.5 fails, 0.7 is clear of it
    cloud = np.vstack([far_point_cloud(), block((0.45, 0.0, 0.3), (0.04, 0.04, 0.1))])
    d0 = plan(cloud).directions[0]
    assert [t.distance for t in d0.tries] == pytest.approx([0.5, 0.7])
    assert d0.tries[0].reasons == ("body",) and d0.tries[0].body_points == 50
    assert d0.accepted is d0.tries[1]


def test_floor_points_are_not_obstacles():
    cloud = np.vstack([far_point_cloud(), block((0.5, 0.0, 0.02), (0.1, 0.1, 0.02))])
    assert plan(cloud).directions[0].tries[0].accepted


def test_arm_corridor_sees_clutter_at_object_height_but_not_the_object_or_table():
    obj_pts = block(OBJ, (0.02, 0.02, 0.05), seed=1)             # the target's own points
    table = block((0.3, 0.0, 0.745), (0.3, 0.3, 0.004), seed=2)  # supporting surface
    cloud = np.vstack([far_point_cloud(), obj_pts, table])
    d0 = plan(cloud).directions[0]
    assert d0.tries[0].arm_points == 0
    # clutter between object and robot, at the object's height and above the body box's reach
    clutter = block((0.2, 0.0, 0.80), (0.01, 0.01, 0.03), seed=3)
    d0 = plan(np.vstack([cloud, clutter])).directions[0]
    assert "arm" in d0.tries[0].reasons and d0.tries[0].arm_points == 50
    # clutter beside the corridor (outside its width) is ignored
    aside = block((0.2, 0.1, 0.80), (0.01, 0.01, 0.03), seed=3)
    assert plan(np.vstack([cloud, aside])).directions[0].tries[0].arm_points == 0


def test_k_obs_is_a_strict_threshold():
    cloud = np.vstack([far_point_cloud(), block((0.5, 0.0, 0.5), (0.01, 0.01, 0.01), n=2)])
    assert plan(cloud).directions[0].tries[0].accepted       # 2 points, k_obs = 2
    cloud = np.vstack([cloud, [[0.5, 0.0, 0.5]]])
    assert plan(cloud).directions[0].tries[0].reasons == ("body",)


def test_map_check_and_all_reasons_listed():
    data = np.zeros((120, 120), np.int8)
    g = OccupancyGrid(data, 0.05, (-3.0, -3.0))
    cell = g.world_to_cell(np.array([0.5, 0.0]))
    data[cell[0], cell[1]] = 100
    g = OccupancyGrid(data, 0.05, (-3.0, -3.0))
    cloud = np.vstack([far_point_cloud(), block((0.5, 0.0, 0.5), (0.05, 0.05, 0.05))])
    t0 = plan(cloud, grid=g).directions[0].tries[0]
    assert t0.reasons == ("map", "body")


@pytest.mark.parametrize("strategy", ["paper", "reach"])
def test_map_check_uses_the_navigation_radius(strategy):
    """One occupied cell 0.235 m beyond a try: free for the disc of r_r (0.22 m), not for the
    navigation's padded disc (0.25 m), the disc the navigation refuses goals with."""
    data = np.zeros((600, 600), np.int8)
    g = OccupancyGrid(data, 0.01, (-3.0, -3.0))
    data[tuple(g.world_to_cell(np.array([0.735, 0.005])))] = 100
    g = OccupancyGrid(data, 0.01, (-3.0, -3.0))
    tight = PlannerParams(strategy=strategy, angle_step=math.pi / 2)
    bare = PlannerParams(strategy=strategy, angle_step=math.pi / 2, footprint_padding=0.0)
    assert (bare.navigation_radius, tight.navigation_radius) == pytest.approx((0.22, 0.25))
    for params in (tight, bare):
        tries = [t for t in plan(far_point_cloud(), grid=g, params=params).directions[0].tries
                 if bare.navigation_radius < math.hypot(t.x - 0.735, t.y - 0.005) < tight.navigation_radius]
        assert tries, "the fixture puts a try between the two radii"
        assert all(("map" in t.reasons) == (params is tight) for t in tries)


def test_reach_map_check_asks_for_a_route_from_where_the_robot_stands():
    """A wall across the map at x = 1.2: from x = 2 no try around the object is reachable (all
    fail ``map``); from x = -2 the same tries as without a start; the paper's strategy and a start
    off the map ask for no route."""
    data = np.zeros((120, 120), np.int8)
    g = OccupancyGrid(data, 0.05, (-3.0, -3.0))
    data[:, g.world_to_cell(np.array([1.2, 0.0]))[1]] = 100
    g = OccupancyGrid(data, 0.05, (-3.0, -3.0))
    params = PlannerParams(strategy="reach")

    def reasons(start, p=params):
        got = plan_placements(object_position=OBJ, object_size=SIZE, cloud=far_point_cloud(), grid=g,
                              params=p, start=start)
        return [("map" in t.reasons) for d in got.directions for t in d.tries], got

    free, plan_free = reasons(None)
    assert plan_free.candidates and not all(free)
    behind, plan_behind = reasons(Pose2D(2.0, 0.0, 0.0))
    assert all(behind) and not plan_behind.candidates
    assert reasons(Pose2D(-2.0, 0.0, 0.0))[0] == free
    assert reasons(Pose2D(9.0, 0.0, 0.0))[0] == free  # off the map: no route asked
    paper = PlannerParams(strategy="paper")
    assert reasons(Pose2D(2.0, 0.0, 0.0), paper)[0] == reasons(None, paper)[0]


def test_no_free_try_gives_no_candidate_in_that_direction():
    wall = block((0.75, 0.0, 0.5), (0.3, 0.3, 0.4), n=4000)
    p = plan(np.vstack([far_point_cloud(), wall]))
    assert p.directions[0].accepted is None
    assert [t.distance for t in p.directions[0].tries] == pytest.approx([0.5, 0.7, 0.9])
    assert len(p.candidates) == 3


def test_non_finite_rows_are_dropped_and_counted():
    cloud = np.vstack([far_point_cloud(), [[np.nan, 0, 0], [0.5, np.inf, 0.5], [0.5, 0.0, np.nan]]])
    p = plan(cloud)
    assert p.dropped_points == 3 and p.cloud_points == 1
    assert len(p.candidates) == 4


@pytest.mark.parametrize("cloud, message", [
    (np.zeros((0, 3)), "cloud is empty"),
    (np.full((4, 3), np.nan), "cloud is empty .4 non-finite"),
    (np.zeros((5, 2)), "N x 3"),
])
def test_bad_clouds(cloud, message):
    with pytest.raises(InvalidInputError, match=message):
        plan(cloud)


def test_object_outside_the_map():
    with pytest.raises(MapError, match="outside the map"):
        plan(far_point_cloud(), obj=np.array([10.0, 0.0, 0.8]))


@pytest.mark.parametrize("obj, size, message", [
    ([0, 0], SIZE, "object_position"), ([0, np.nan, 0], SIZE, "object_position"),
    (OBJ, (0.0, 0.1), "object_size"), (OBJ, (0.1,), "object_size"),
])
def test_bad_object(obj, size, message):
    with pytest.raises(InvalidInputError, match=message):
        plan_placements(object_position=obj, object_size=size, cloud=far_point_cloud(),
                        grid=empty_grid(), params=PARAMS)


def test_synthetic_scene_matches_reference(small_scene):
    scene, cloud, grid = small_scene
    p = plan_placements(object_position=scene.object_position, object_size=scene.object_size,
                        cloud=cloud, grid=grid, params=PlannerParams(strategy="paper"))
    assert plan_as_records(p) == reference_plan(scene.object_position, scene.object_size, cloud,
                                                grid, p.params)
    assert p.candidates, "the synthetic scene has free space by the table's long side"


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), n_points=st.integers(1, 3000),
       radius=st.floats(0.1, 0.35), d_min=st.floats(0.3, 0.8), span=st.floats(0.05, 0.8),
       k_obs=st.integers(0, 20), unknown_is_free=st.booleans(),
       angle_step=st.one_of(st.none(), st.floats(0.2, 3.0)),
       distance_step=st.one_of(st.none(), st.floats(0.03, 0.4)),
       own_margin=st.floats(0.0, 0.1), n_own=st.integers(0, 200))
def test_random_scenes_equal_the_reference(seed, n_points, radius, d_min, span, k_obs,
                                           unknown_is_free, angle_step, distance_step,
                                           own_margin, n_own):
    rng = np.random.default_rng(seed)
    params = PlannerParams(robot_radius=radius, d_min=d_min, d_max=d_min + span, k_obs=k_obs,
                           angle_step=angle_step, unknown_is_free=unknown_is_free,
                           distance_step=distance_step, own_margin=own_margin, strategy="paper")
    obj = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(0.3, 1.2)])
    # clusters of points around the object (dense enough to trip k_obs), some NaN rows
    centres = obj + rng.uniform([-1.2, -1.2, -obj[2]], [1.2, 1.2, 0.6], size=(6, 3))
    cloud = centres[rng.integers(0, 6, n_points)] + rng.normal(0, 0.12, (n_points, 3))
    cloud[rng.random(n_points) < 0.02] = np.nan
    data = rng.choice(np.array([0] * 12 + [100, -1], np.int8), size=(60, 60))
    grid = OccupancyGrid(data, 0.05, (obj[0] - 1.5, obj[1] - 1.5))
    size = (rng.uniform(0.02, 0.2), rng.uniform(0.03, 0.3))
    if np.isfinite(cloud).all(axis=1).sum() == 0:
        cloud = np.vstack([cloud, obj + 5])
    own = obj + rng.normal(0, 0.06, (n_own, 3)) if n_own else None  # points "perception" assigned
    p = plan_placements(object_position=obj, object_size=size, cloud=cloud, grid=grid, params=params,
                        object_points=own)
    assert plan_as_records(p) == reference_plan(obj, size, cloud, grid, params, object_points=own)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1),
       checks=st.sampled_from([("map", "body", "arm"), ("map",), ("body", "arm"), ()]))
def test_with_checks_equals_planning_without_the_other_checks(seed, checks):
    """The ablation view of a plan equals planning where the dropped checks cannot fail: the
    cloud checks with no cloud points near, the map check on an empty map."""
    rng = np.random.default_rng(seed)
    cloud = np.vstack([far_point_cloud(),
                       rng.uniform([-1, -1, 0.0], [1, 1, 1.2], size=(int(rng.integers(1, 400)), 3))])
    grid = OccupancyGrid(rng.choice(np.array([0] * 6 + [100], np.int8), size=(120, 120)), 0.05,
                         (-3.0, -3.0))
    view = plan(cloud, grid).with_checks(checks)
    direct = plan(cloud if "body" in checks else far_point_cloud(),
                  grid if "map" in checks else empty_grid())
    assert [[t.reasons for t in d.tries] for d in view.directions] == [
        [t.reasons for t in d.tries] for d in direct.directions]
    assert view.candidates == direct.candidates


def test_reach_strategy_tries_are_bounded_too(small_scene):
    scene, cloud, grid = small_scene
    params = PlannerParams(strategy="reach", reach_step=0.005, angle_step=0.00175)
    with pytest.raises(InvalidParameterError, match="reach tries .* at most 50,000"):
        plan_placements(object_position=scene.object_position, object_size=scene.object_size,
                        cloud=cloud, grid=grid, params=params)


def test_views_that_are_not_looks_are_refused_by_name():
    from base_placement.core.camera import CameraIntrinsics
    from base_placement.core.carving import DepthView

    with pytest.raises(InvalidInputError, match="views must be DepthView looks"):
        plan_placements(object_position=OBJ, object_size=SIZE, cloud=far_point_cloud(), grid=empty_grid(),
                        params=PlannerParams(strategy="reach"), views=[np.zeros((4, 4))])
    with pytest.raises(InvalidInputError, match="intrinsics say"):
        DepthView(np.zeros((3, 3)), CameraIntrinsics(4, 4, 2.0, 2.0, 2.0, 2.0), np.eye(4))

"""What the nodes keep between requests (the map's grid, the cloud in the map frame), that a
changed map or cloud is picked up, the after-reply worker and the markers' shared parts."""

from __future__ import annotations

import copy
import threading
import time
from types import SimpleNamespace as NS

import numpy as np
import pytest

from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams
from base_placement.core.planner import plan_placements
from base_placement.core.pose import Pose2D
from base_placement.ros.convert import cloud_to_msg, grid_to_msg, pose2d_to_matrix
from base_placement.ros.node_core import planning
from base_placement.ros.node_core.after_reply import AfterReply
from base_placement.ros.node_core.markers import plan_markers
from base_placement.ros.node_core.planning import Planner, RequestFailed, same_grid
from base_placement.synthetic import dining_scene, scene_cloud, scene_grid
from tests.ros.test_node_core import Factory

PARAMS = PlannerParams(strategy="paper")
START = Pose2D(1.6, -1.9, 2.0)


class MovableTf:
    """``lookup``: map -> ``cam`` is ``T_map_cam`` (changeable), the base at :data:`START`."""

    def __init__(self, T_map_cam: np.ndarray) -> None:
        self.T_map_cam = T_map_cam

    def __call__(self, target, source, stamp_ns):
        if source == "base_link":
            return pose2d_to_matrix(START)
        if source == "cam":
            return self.T_map_cam
        if source == target or source == "map":
            return np.eye(4)
        raise RequestFailed(f"no transform {source} -> {target}")


@pytest.fixture(scope="module")
def kept():
    s = dining_scene(seed=3, width=160, height=120)
    f = Factory()
    grid, cloud = scene_grid(s), scene_cloud(s)
    T_cam_map = np.linalg.inv(s.T_map_camera)
    local = cloud @ T_cam_map[:3, :3].T + T_cam_map[:3, 3]
    obj = NS(header=f.header("map", 0), point=NS(**dict(zip("xyz", s.object_position))))
    return NS(scene=s, grid=grid, cloud=cloud, local=local, f=f, obj=obj)


def _planner(kept, tf=None):
    tf = tf or MovableTf(kept.scene.T_map_camera)
    planner = Planner(PARAMS, tf)
    planner.set_map(grid_to_msg(kept.grid, kept.f, stamp_ns=1))
    planner.set_cloud(cloud_to_msg(kept.local, kept.f, frame="cam", stamp_ns=10))
    return planner, tf


def _library(kept, cloud, grid):
    plan = plan_placements(object_position=np.array(kept.scene.object_position),
                           object_size=kept.scene.object_size, cloud=cloud, grid=grid, params=PARAMS, start=START)
    return [(c.x, c.y) for c in plan.candidates]


def _xy(reply):
    return sorted((c.x, c.y) for c in reply.candidates)


# -- the map --------------------------------------------------------------------------------------
def test_an_equal_map_republished_keeps_the_grid_and_what_is_cached_on_it(kept):
    planner, _ = _planner(kept)
    grid = planner.grid
    assert planner.request(kept.obj, *kept.scene.object_size).success
    assert grid._cache  # the planner cached rasters on the kept grid
    planner.set_map(grid_to_msg(kept.grid, kept.f, stamp_ns=2))  # a costmap republished: new stamp
    assert planner.grid is grid and grid._cache


def test_a_changed_map_replaces_the_grid_and_is_planned_on(kept):
    planner, _ = _planner(kept)
    before = planner.request(kept.obj, *kept.scene.object_size)
    first = before.candidates[0]
    data = kept.grid.data.copy()
    rows, cols = kept.grid.world_to_cell(np.array([[first.x, first.y]]))[0]
    data[rows - 2:rows + 3, cols - 2:cols + 3] = 100  # an obstacle where the first stand point was
    blocked = OccupancyGrid(data, kept.grid.resolution, kept.grid.origin)
    old = planner.grid
    planner.set_map(grid_to_msg(blocked, kept.f, stamp_ns=2))
    assert planner.grid is not old
    after = planner.request(kept.obj, *kept.scene.object_size)
    assert (first.x, first.y) not in _xy(after)
    assert _xy(after) == sorted(_library(kept, kept.cloud, blocked))


@pytest.mark.parametrize("change", ["data", "resolution", "origin", "yaw", "threshold"])
def test_same_grid_tells_every_difference(kept, change):
    g = kept.grid
    data = g.data.copy()
    if change == "data":
        data[0, 0] = 100 if data[0, 0] != 100 else 0
    other = OccupancyGrid(data, g.resolution * (2 if change == "resolution" else 1),
                          (g.origin[0] + (0.05 if change == "origin" else 0.0), g.origin[1]),
                          occupied_threshold=60 if change == "threshold" else g.occupied_threshold,
                          origin_yaw=0.1 if change == "yaw" else g.origin_yaw)
    assert same_grid(g, OccupancyGrid(g.data.copy(), g.resolution, g.origin))
    assert not same_grid(g, other) and not same_grid(None, g)


# -- the cloud ------------------------------------------------------------------------------------
def test_the_cloud_is_converted_once_per_message_and_transform(kept, monkeypatch):
    conversions = []
    real = planning.cloud_in_frame
    monkeypatch.setattr(planning, "cloud_in_frame", lambda msg, T: conversions.append(msg) or real(msg, T))
    planner, tf = _planner(kept)
    for _ in range(3):
        assert planner.request(kept.obj, *kept.scene.object_size).success
    assert len(conversions) == 1
    same_content = cloud_to_msg(kept.local, kept.f, frame="cam", stamp_ns=20)  # the camera's next frame
    planner.set_cloud(same_content)
    planner.request(kept.obj, *kept.scene.object_size)
    assert len(conversions) == 2
    same_content.header.stamp = kept.f.time(30)  # the same object, restamped
    planner.request(kept.obj, *kept.scene.object_size)
    assert len(conversions) == 3
    T = tf.T_map_cam.copy()
    T[0, 3] += 0.01  # tf moved the camera
    tf.T_map_cam = T
    points = planner.cloud_in_map(same_content, "map")
    assert len(conversions) == 4
    assert np.allclose(points, kept.cloud + [0.01, 0.0, 0.0], atol=1e-5)  # float32 on the wire
    assert not points.flags.writeable  # shared by the requests: nobody may change it


def test_a_changed_cloud_is_planned_on(kept):
    planner, _ = _planner(kept)
    before = planner.request(kept.obj, *kept.scene.object_size)
    first = before.candidates[0]
    rng = np.random.default_rng(0)  # a chair-sized block of points where the first stand point was
    block = np.column_stack([first.x + rng.uniform(-0.2, 0.2, 400), first.y + rng.uniform(-0.2, 0.2, 400),
                             rng.uniform(0.3, 0.6, 400)])
    cloud = np.vstack([kept.cloud, block])
    T_cam_map = np.linalg.inv(kept.scene.T_map_camera)
    planner.set_cloud(cloud_to_msg(cloud @ T_cam_map[:3, :3].T + T_cam_map[:3, 3], kept.f, frame="cam",
                                   stamp_ns=20))
    after = planner.request(kept.obj, *kept.scene.object_size)
    assert (first.x, first.y) not in _xy(after)
    expected = _library(kept, planner.cloud_in_map(planner._cloud_msg, "map"), kept.grid)
    assert _xy(after) == sorted(expected)


def test_one_robot_pose_lookup_a_request(kept):
    calls = []

    class Counting(MovableTf):
        def __call__(self, target, source, stamp_ns):
            calls.append(source)
            return super().__call__(target, source, stamp_ns)

    planner, _ = _planner(kept, Counting(kept.scene.T_map_camera))
    reply = planner.request(kept.obj, *kept.scene.object_size)
    assert reply.success and reply.costs and calls.count("base_link") == 1


# -- the cloud converted on arrival -----------------------------------------------------------------
class LateTf(MovableTf):
    """``lookup_now``: refuses (tf does not know the camera yet) until ``known`` is set."""

    def __init__(self, T_map_cam: np.ndarray, known: bool = True) -> None:
        super().__init__(T_map_cam)
        self.known, self.asked = known, 0

    def now(self, target, source, stamp_ns):
        self.asked += 1
        if source == "cam" and not self.known:
            raise RequestFailed("tf does not know cam yet")
        return self(target, source, stamp_ns)


def _arriving(kept, monkeypatch, known=True, arrival_timeout=0.0):
    conversions = []
    real = planning.cloud_in_frame
    monkeypatch.setattr(planning, "cloud_in_frame",
                        lambda msg, T: conversions.append((msg, np.array(T))) or real(msg, T))
    tf = LateTf(kept.scene.T_map_camera, known)
    planner = Planner(PARAMS, tf, lookup_now=tf.now, arrival_timeout=arrival_timeout)
    planner.set_map(grid_to_msg(kept.grid, kept.f, stamp_ns=1))
    return planner, tf, conversions


def _moved_cloud_msg(kept, stamp_ns):
    """The scene's cloud with a block of points added (in the camera frame, at ``stamp_ns``)."""
    rng = np.random.default_rng(1)
    x, y, _ = kept.scene.object_position
    block = np.column_stack([x + 0.6 + rng.uniform(-0.2, 0.2, 400), y + rng.uniform(-0.2, 0.2, 400),
                             rng.uniform(0.3, 0.6, 400)])
    T_cam_map = np.linalg.inv(kept.scene.T_map_camera)
    cloud = np.vstack([kept.cloud, block])
    return cloud_to_msg(cloud @ T_cam_map[:3, :3].T + T_cam_map[:3, 3], kept.f, frame="cam", stamp_ns=stamp_ns)


def test_a_streamed_cloud_is_converted_on_arrival_and_the_request_plans_on_it(kept, monkeypatch):
    planner, tf, conversions = _arriving(kept, monkeypatch)
    try:
        msg = _moved_cloud_msg(kept, stamp_ns=20)
        planner.set_cloud(msg)
        assert planner._arrivals.wait_idle(30)
        assert len(conversions) == 1 and conversions[0][0] is msg  # on arrival, before any request
        reply = planner.request(kept.obj, *kept.scene.object_size)
        assert reply.success and len(conversions) == 1  # the request planned on the points converted on arrival
        used = planner.kept_cloud()
        assert used.msg is msg and np.array_equal(used.T, kept.scene.T_map_camera)
        expected = planning.cloud_in_frame(msg, kept.scene.T_map_camera)
        assert np.array_equal(used.points, expected)  # bit for bit what the request would have made
        assert _xy(reply) == sorted(_library(kept, expected, kept.grid))
    finally:
        planner.close()


def test_a_request_at_another_transform_than_on_arrival_converts_at_its_own(kept, monkeypatch):
    planner, tf, conversions = _arriving(kept, monkeypatch)
    try:
        msg = _moved_cloud_msg(kept, stamp_ns=20)
        planner.set_cloud(msg)
        assert planner._arrivals.wait_idle(30) and len(conversions) == 1
        T = tf.T_map_cam.copy()
        T[0, 3] += 0.01  # tf now gives the cloud's stamp another transform
        tf.T_map_cam = T
        points = planner.cloud_in_map(msg, "map")
        assert len(conversions) == 2 and np.array_equal(conversions[1][1], T)
        assert np.array_equal(points, planning.cloud_in_frame(msg, T))
        assert planner.kept_cloud().msg is msg and np.array_equal(planner.kept_cloud().T, T)
    finally:
        planner.close()


def test_a_cloud_that_comes_before_tf_knows_its_frame_is_converted_by_the_request(kept, monkeypatch):
    planner, tf, conversions = _arriving(kept, monkeypatch, known=False)
    try:
        msg = _moved_cloud_msg(kept, stamp_ns=20)
        planner.set_cloud(msg)
        assert planner._arrivals.wait_idle(30)
        assert tf.asked >= 1 and conversions == []  # tf could not give the transform: not converted
        reply = planner.request(kept.obj, *kept.scene.object_size)  # its lookup gets it (tf came)
        assert reply.success and len(conversions) == 1
        expected = planning.cloud_in_frame(msg, kept.scene.T_map_camera)
        assert np.array_equal(planner.kept_cloud().points, expected)
        assert _xy(reply) == sorted(_library(kept, expected, kept.grid))
    finally:
        planner.close()


def test_the_arrival_waits_for_tf_and_a_newer_cloud_replaces_the_one_waiting(kept, monkeypatch):
    planner, tf, conversions = _arriving(kept, monkeypatch, known=False, arrival_timeout=60.0)
    try:
        first = _moved_cloud_msg(kept, stamp_ns=20)
        planner.set_cloud(first)
        deadline = time.monotonic() + 30
        while tf.asked < 2 and time.monotonic() < deadline:  # the arrival thread is asking tf again
            time.sleep(0.01)
        second = _moved_cloud_msg(kept, stamp_ns=30)
        planner.set_cloud(second)  # the first is given up
        tf.known = True
        assert planner._arrivals.wait_idle(30)
        assert [m for m, _ in conversions] == [second]
        assert planner.cloud_in_map(second, "map") is planner._arrived.points and len(conversions) == 1
    finally:
        planner.close()


def test_a_request_while_its_cloud_is_converted_on_arrival_waits_for_that_conversion(kept, monkeypatch):
    started, release, conversions = threading.Event(), threading.Event(), []
    real = planning.cloud_in_frame

    def blocking(msg, T):
        conversions.append(threading.current_thread().name)
        if threading.current_thread().name == "base_placement-cloud":
            started.set()
            assert release.wait(30)
        return real(msg, T)

    monkeypatch.setattr(planning, "cloud_in_frame", blocking)
    tf = LateTf(kept.scene.T_map_camera)
    planner = Planner(PARAMS, tf, lookup_now=tf.now)
    try:
        planner.set_map(grid_to_msg(kept.grid, kept.f, stamp_ns=1))
        msg = _moved_cloud_msg(kept, stamp_ns=20)
        planner.set_cloud(msg)
        assert started.wait(30)  # the arrival thread is converting it
        got = []
        request = threading.Thread(target=lambda: got.append(planner.cloud_in_map(msg, "map")))
        request.start()
        release.set()
        request.join(30)
        assert conversions == ["base_placement-cloud"]  # once, not again by the request
        assert got and got[0] is planner._arrived.points
    finally:
        release.set()
        planner.close()


def test_a_closed_planner_converts_on_request_only(kept, monkeypatch):
    planner, tf, conversions = _arriving(kept, monkeypatch)
    planner.close()
    msg = _moved_cloud_msg(kept, stamp_ns=20)
    planner.set_cloud(msg)
    assert conversions == []
    assert planner.request(kept.obj, *kept.scene.object_size).success and len(conversions) == 1


# -- the cloud's look (an organised cloud's depth image and intrinsics) ----------------------------
def _organised_msg(kept, stamp_ns):
    """The scene camera's cloud as a depth camera's driver publishes it (in ``cam``, its optical
    frame): ``height`` rows of ``width`` points, NaN where there was no return."""
    from base_placement.synthetic import raycast_depth

    k = kept.scene.intrinsics
    v, u = np.mgrid[0:k.height, 0:k.width]
    z = raycast_depth(kept.scene)
    z = np.where(z > 0, z, np.nan)
    points = np.stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z], axis=-1).reshape(-1, 3)
    msg = cloud_to_msg(points, kept.f, frame="cam", stamp_ns=stamp_ns)
    msg.height, msg.width = k.height, k.width
    msg.row_step = msg.point_step * msg.width
    return msg


def _spy(monkeypatch, module=planning):
    """Every ``plan_placements`` call's ``views`` (the real planner still runs)."""
    seen = []
    real = module.plan_placements
    monkeypatch.setattr(module, "plan_placements", lambda **kw: seen.append(kw.get("views")) or real(**kw))
    return seen


def _fits(monkeypatch):
    fits = []
    real = planning.cloud_view
    monkeypatch.setattr(planning, "cloud_view", lambda msg, T: fits.append(msg) or real(msg, T))
    return fits


@pytest.mark.parametrize("on_arrival", [False, True])
def test_an_organised_cloud_is_planned_on_with_its_look_fitted_once(kept, monkeypatch, on_arrival):
    views, fits = _spy(monkeypatch), _fits(monkeypatch)
    tf = LateTf(kept.scene.T_map_camera)
    planner = Planner(PlannerParams(strategy="reach"), tf, lookup_now=tf.now if on_arrival else None)
    try:
        planner.set_map(grid_to_msg(kept.grid, kept.f, stamp_ns=1))
        msg = _organised_msg(kept, stamp_ns=20)
        planner.set_cloud(msg)
        if on_arrival:
            assert planner._arrivals.wait_idle(30) and fits == [msg]  # fitted on arrival, off the request path
        for _ in range(3):
            assert planner.request(kept.obj, *kept.scene.object_size).success
        assert len(views) == 3 and fits == [msg]  # one fit for the message, whatever the requests
        (view,) = views[0]
        assert all(v == (view,) for v in views)
        assert np.array_equal(view.T_map_camera, kept.scene.T_map_camera)  # the cloud's transform, map <- cam
        k, got = kept.scene.intrinsics, view.intrinsics
        assert (got.width, got.height) == (k.width, k.height)
        assert got.fx == pytest.approx(k.fx, rel=1e-4) and got.cx == pytest.approx(k.cx, abs=0.01)
        assert planner.kept_cloud().view is view
        # tf gives the cloud's stamp another transform: converted again, the fit reused at the new pose
        T = kept.scene.T_map_camera.copy()
        T[0, 3] += 0.01
        tf.T_map_cam = T
        assert planner.request(kept.obj, *kept.scene.object_size).success
        (moved,) = views[-1]
        assert fits == [msg] and np.array_equal(moved.T_map_camera, T) and moved.depth is view.depth
    finally:
        planner.close()


@pytest.mark.parametrize("on_arrival", [False, True])
def test_an_unorganised_cloud_is_planned_on_without_a_look(kept, monkeypatch, on_arrival):
    views = _spy(monkeypatch)
    tf = LateTf(kept.scene.T_map_camera)
    planner = Planner(PlannerParams(strategy="reach"), tf, lookup_now=tf.now if on_arrival else None)
    try:
        planner.set_map(grid_to_msg(kept.grid, kept.f, stamp_ns=1))
        planner.set_cloud(cloud_to_msg(kept.local, kept.f, frame="cam", stamp_ns=20))  # one row
        if on_arrival:
            assert planner._arrivals.wait_idle(30)
        assert planner.request(kept.obj, *kept.scene.object_size).success
        organised = _organised_msg(kept, stamp_ns=30)
        shuffled = np.frombuffer(organised.data, dtype=np.uint8).reshape(-1, organised.point_step)
        organised.data = shuffled[np.random.default_rng(0).permutation(len(shuffled))].tobytes()
        planner.set_cloud(organised)  # rows and columns, but not a pinhole camera's pixels
        if on_arrival:
            assert planner._arrivals.wait_idle(30)
        assert planner.request(kept.obj, *kept.scene.object_size).success
        assert views == [(), ()] and planner.kept_cloud().view is None
    finally:
        planner.close()


# -- after the reply ------------------------------------------------------------------------------
def test_after_reply_works_on_every_item_in_order_in_batches():
    batches, gate = [], threading.Event()

    def work(items):
        gate.wait(5)
        batches.append(list(items))

    worker = AfterReply(work)
    worker.submit(1)
    time.sleep(0.05)  # the worker has taken 1 and waits at the gate
    for i in (2, 3, 4):
        worker.submit(i)
    gate.set()
    assert worker.wait_idle(5)
    assert [i for b in batches for i in b] == [1, 2, 3, 4] and len(batches) == 2  # 2..4: one batch
    worker.close()
    worker.submit(5)  # closed: ignored
    assert [i for b in batches for i in b] == [1, 2, 3, 4]


def test_after_reply_goes_on_after_a_failing_batch_and_close_drains():
    seen, errors = [], []

    def work(items):
        if items == ["bad"]:
            raise ValueError("bad item")
        seen.extend(items)

    worker = AfterReply(work, on_error=errors.append)
    worker.submit("bad")
    assert worker.wait_idle(5)
    worker.submit("good")
    worker.close()  # drains what is queued
    assert seen == ["good"] and [str(e) for e in errors] == ["bad item"]


# -- markers -----------------------------------------------------------------------------------------
def test_markers_share_header_and_styles_but_each_has_its_own_pose_and_id(kept):
    plan = plan_placements(object_position=np.array(kept.scene.object_position),
                           object_size=kept.scene.object_size, cloud=kept.cloud, grid=kept.grid, params=PARAMS)
    markers = plan_markers(plan, kept.f, frame="map", stamp_ns=5).markers
    rejected = [m for m in markers if m.ns == "rejected"]
    assert len(rejected) == sum(not t.accepted for d in plan.directions for t in d.tries) > 1
    assert [m.id for m in markers] == list(range(len(markers)))
    assert markers[0].action == 3 and all(m.action == 0 for m in markers[1:])
    assert len({id(m.header) for m in markers}) == 1 and markers[0].header.frame_id == "map"
    assert len({id(m.pose) for m in markers}) == len(markers)  # own poses, shared styles
    assert len({id(m.color) for m in rejected}) == 1
    tries = [t for d in plan.directions for t in d.tries if not t.accepted]
    assert [(m.pose.position.x, m.pose.position.y) for m in rejected] == [(t.x, t.y) for t in tries]
    stand = [m for m in markers if m.ns == "stand_points"]
    assert len(stand) == len(plan.candidates) and {m.type for m in stand} == {0}
    assert copy.copy(markers[1]).ns == markers[1].ns  # plain shallow copies


# -- BLAS -----------------------------------------------------------------------------------------------
def test_one_blas_thread_limits_every_blas_library_until_restored():
    from threadpoolctl import threadpool_info

    from base_placement.ros.node_core.blas import one_blas_thread

    before = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
    limiter = one_blas_thread()
    try:
        assert before and all(i["num_threads"] == 1 for i in threadpool_info() if i["user_api"] == "blas")
    finally:
        limiter.restore_original_limits()
    assert [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"] == before

"""The nodes' second look, without any ROS: a first cloud with depth specks around the object
leaves no stand point; the node drives to a viewpoint, a camera on the robot publishes what it
sees from there (ray-cast from the synthetic scene), and the node plans again and picks."""

from __future__ import annotations

import dataclasses
import math
import threading

import numpy as np
import pytest

from base_placement.core.camera import look_at
from base_placement.core.errors import BasePlacementError
from base_placement.core.params import PlannerParams
from base_placement.core.pose import Pose2D
from base_placement.ros.convert import cloud_to_msg, grid_to_msg, pose2d_to_matrix
from base_placement.ros.node_core import second_look
from base_placement.ros.node_core.organised import cloud_view, depth_view
from base_placement.ros.node_core.parameters import NodeSettings, configure
from base_placement.ros.node_core.pick import PickReply, pick_object, result_fields
from base_placement.ros.node_core.planning import KeptCloud, Planner, RequestFailed
from base_placement.ros.node_core.second_look import FUSED, NEW_LOOK, NO_CLOUD, NOT_FOUND, UNREACHED, planning_cloud
from base_placement.synthetic import dining_scene, scene_grid
from tests.ros.test_node_core import Factory, Goal

CAMERA = "head_camera"
EYE_HEIGHT = 1.1
START = Pose2D(1.6, -1.9, 2.0)


def render(scene, T_map_camera, with_object=True):
    """The organised cloud (H, W, 3; NaN where nothing is hit) a camera at ``T_map_camera`` sees,
    in its optical frame."""
    from base_placement.synthetic import raycast_depth

    boxes = scene.boxes if with_object else tuple(b for b in scene.boxes if b.name != "object")
    depth = raycast_depth(dataclasses.replace(scene, boxes=boxes, T_map_camera=T_map_camera))
    k = scene.intrinsics
    v, u = np.mgrid[0:k.height, 0:k.width]
    z = np.where(depth > 0, depth, np.nan)
    return np.stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z], axis=-1)


def to_map(points, T):
    return points.reshape(-1, 3) @ T[:3, :3].T + T[:3, 3]


def cloud_msg(points, f, stamp, organised):
    """A PointCloud2 of ``points`` (H, W, 3) in the camera's frame: one row, the invalid points
    out (``organised`` False), or H rows with NaN for no return (as a depth camera's driver)."""
    flat = points.reshape(-1, 3)
    if not organised:
        return cloud_to_msg(flat[np.isfinite(flat).all(axis=1)], f, frame=CAMERA, stamp_ns=stamp)
    msg = cloud_to_msg(flat, f, frame=CAMERA, stamp_ns=stamp)
    msg.height, msg.width = points.shape[0], points.shape[1]
    msg.row_step = msg.point_step * msg.width
    return msg


class World:
    """tf (the base, and the camera at each cloud's stamp) and a camera that publishes what it
    sees shortly after every arrival, from its own thread as a driver does."""

    def __init__(self, scene, organised=True, with_object=True, publish=True):
        self.scene, self.organised, self.with_object, self.publish = scene, organised, with_object, publish
        self.base = START
        self.cameras: dict[int, np.ndarray] = {}
        self.stamp = 0
        self.f = Factory()
        self.planner: Planner | None = None

    def __call__(self, target, source, stamp_ns):
        if source == "base_link":
            return pose2d_to_matrix(self.base)
        if source == target or source == "map":
            return np.eye(4)
        if source == CAMERA and stamp_ns in self.cameras:
            return self.cameras[stamp_ns]
        raise RequestFailed(f"no transform {source} -> {target}")

    def look(self, T_map_camera, specks=None):
        """Publish the camera's view (and ``specks``, map frame: the first look's) at a new stamp."""
        self.stamp += 1
        self.cameras[self.stamp] = T_map_camera
        points = render(self.scene, T_map_camera, self.with_object or specks is not None)
        if specks is not None:
            inv = np.linalg.inv(T_map_camera)
            local = specks @ inv[:3, :3].T + inv[:3, 3]
            points = np.concatenate([points.reshape(-1, 3), local])[:, None, :]
            organised = False
        else:
            organised = self.organised
        self.planner.set_cloud(cloud_msg(points, self.f, self.stamp, organised))

    def arrived(self, pose: Pose2D):
        obj = np.array(self.scene.object_position)
        if self.publish:
            T = look_at((pose.x, pose.y, EYE_HEIGHT), obj)
            threading.Timer(0.2, self.look, [T]).start()  # after the node has noted the arrival


def specks_around(obj, n=3000, seed=0):
    """Depth specks a far look puts just above the table around the object (map frame)."""
    rng = np.random.default_rng(seed)
    a, r = rng.uniform(0, 2 * math.pi, n), rng.uniform(0.12, 0.35, n)
    return np.column_stack([obj[0] + r * np.cos(a), obj[1] + r * np.sin(a), rng.uniform(0.76, 0.80, n)])


class Clients:
    """Navigation fails for the first ``fail`` goals and succeeds otherwise (the robot is then
    there, and the world's camera looks); the pickup succeeds."""

    def __init__(self, world: World, fail=0):
        self.world, self.fail = world, fail
        self.goals, self.pickups, self.feedbacks = [], [], []

    def wait_for_servers(self, timeout):
        return None

    def navigate(self, goal, frame):
        self.goals.append(goal)
        if len(self.goals) <= self.fail:
            return Goal(False)
        self.world.base = goal
        self.world.arrived(goal)
        return Goal(True)

    def pickup(self, position, frame, width, height):
        self.pickups.append(np.asarray(position))
        return Goal(True, dataclasses.make_dataclass("R", ["success", "reason"])(True, ""))

    def feedback(self, fb):
        self.feedbacks.append((fb.attempt, fb.state))

    def cancel_requested(self):
        return False


@pytest.fixture(scope="module")
def scene():
    return dining_scene(seed=3, width=160, height=120)


def far_world(scene, **kw):
    """The world after the first look: from the scene's camera 2 m away, with specks."""
    world = World(scene, **kw)
    world.planner = Planner(PlannerParams(strategy="paper"), world)
    world.planner.set_map(grid_to_msg(scene_grid(scene), world.f))
    world.look(scene.T_map_camera, specks_around(np.array(scene.object_position)))
    return world


def obj_msg(scene):
    from types import SimpleNamespace as NS

    return NS(header=NS(frame_id="map", stamp=NS(sec=0, nanosec=0)),
              point=NS(**dict(zip("xyz", scene.object_position))))


def pick(world, clients, **settings):
    return pick_object(world.planner, clients, NodeSettings(**{"look_timeout": 5.0, **settings}),
                       obj_msg(world.scene), *world.scene.object_size)


def test_the_premise_specks_leave_no_stand_point(scene):
    world = far_world(scene)
    plan, _ = world.planner.plan(obj_msg(scene), *scene.object_size)
    assert not plan.candidates


@pytest.mark.parametrize("organised, how", [(True, FUSED), (False, NEW_LOOK)])
def test_no_stand_point_from_afar_drives_to_a_viewpoint_looks_again_and_picks(scene, organised, how, monkeypatch):
    views = []
    real = second_look.plan_placements
    monkeypatch.setattr(second_look, "plan_placements", lambda **kw: views.append(kw["views"]) or real(**kw))
    world = far_world(scene, organised=organised)
    clients = Clients(world)
    reply = pick(world, clients)
    # the re-plan's looks: the new one (the first, with specks added, is no camera's image), or none
    assert len(views) == 1 and len(views[0]) == (1 if organised else 0)
    if organised:
        assert np.array_equal(views[0][0].T_map_camera, world.cameras[2])  # the viewpoint's (the first look: 1)
    look = reply.second_look
    assert (reply.status, reply.failure_reason, look.outcome) == ("succeeded", "", how)
    assert look.planned >= 1 and look.driven == 1 and clients.goals[0] == look.viewpoint
    assert look.range_before > 1.3 > look.range_after  # seen nearer
    assert clients.feedbacks[0] == (1, "searching") and clients.feedbacks[-1] == (1, "picking")
    assert reply.attempts == 1 and reply.stand_point == clients.goals[1]
    obj = np.array(scene.object_position)
    assert np.linalg.norm(clients.pickups[0][:2] - obj[:2]) < 0.02
    assert f"second look: seen again from {look.range_after:.2f} m" in reply.message


def test_an_unreachable_viewpoint_ends_no_candidates_after_searching(scene):
    world = far_world(scene)
    clients = Clients(world, fail=100)
    reply = pick(world, clients)
    look = reply.second_look
    assert (reply.status, reply.failure_reason, look.outcome) == ("aborted", "no_candidates", UNREACHED)
    assert look.planned == look.driven == len(clients.goals) == 3 and look.viewpoint is None
    assert clients.feedbacks == [(k, s) for k in (1, 2, 3) for s in ("searching", "searching_failed")]
    assert reply.attempts == 0 and clients.pickups == []
    assert "none of the 3 viewpoint(s) was reached" in reply.message
    # the result: how the look went, viewpoints counted, no viewpoint pose
    fields = result_fields(reply, lambda pose, frame: (pose, frame))
    assert fields["second_look"] == UNREACHED and fields["viewpoints_driven"] == 3
    assert "viewpoint" not in fields and "stand_point" not in fields and math.isnan(fields["range_after"])


def test_max_views_bounds_the_drives(scene):
    world = far_world(scene)
    clients = Clients(world, fail=100)
    reply = pick(world, clients, second_look_max_views=1)
    assert reply.second_look.driven == len(clients.goals) == 1


@pytest.mark.parametrize("kw, timeout, outcome, needle", [
    ({"publish": False}, 0.3, NO_CLOUD, "no cloud"),
    ({"with_object": False}, 5.0, NOT_FOUND, "not found again"),
])
def test_a_look_that_sees_nothing_of_use_says_why(scene, kw, timeout, outcome, needle):
    world = far_world(scene, **kw)
    clients = Clients(world)
    reply = pick(world, clients, look_timeout=timeout)
    assert (reply.failure_reason, reply.second_look.outcome) == ("no_candidates", outcome)
    assert needle in reply.message and reply.second_look.driven == 1 and clients.pickups == []


def test_no_second_look_when_seen_from_near_switched_off_or_seen_from_nowhere(scene):
    world = far_world(scene)
    clients = Clients(world)
    reply = pick(world, clients, second_look_closer_than=5.0)
    assert reply.failure_reason == "no_candidates" and reply.second_look.outcome == ""
    assert "not farther than second_look_closer_than (5 m)" in reply.message and clients.goals == []
    reply = pick(world, clients, second_look=False)
    assert reply.failure_reason == "no_candidates" and reply.second_look is None and clients.goals == []
    # a cloud published in the map frame: where it was seen from is unknown, unless camera_frame says
    T = scene.T_map_camera
    pts = to_map(render(scene, T), T)
    world.planner.set_cloud(cloud_to_msg(np.vstack([pts[np.isfinite(pts).all(axis=1)],
                                                    specks_around(np.array(scene.object_position))]), world.f))
    reply = pick(world, clients)
    assert reply.second_look.outcome == "" and "camera's pose is unknown" in reply.message
    world.cameras[0] = T  # the cloud's stamp
    reply = pick(world, Clients(world, fail=100), camera_frame=CAMERA)
    assert reply.second_look.outcome == UNREACHED and reply.second_look.range_before > 1.3


def test_the_settings_are_checked():
    _, s = configure({"second_look": False, "second_look_closer_than": 2.0, "second_look_max_views": 5})
    assert (s.second_look, s.second_look_closer_than, s.second_look_max_views) == (False, 2.0, 5)
    for values, needle in (({"second_look_max_views": 0}, "second_look_max_views"),
                           ({"second_look_closer_than": -1.0}, "second_look_closer_than"),
                           ({"second_look": "maybe"}, "second_look")):
        with pytest.raises(BasePlacementError, match=needle):
            configure(values)


def test_a_pick_without_a_second_look_fills_the_new_result_fields_empty():
    fields = result_fields(PickReply("succeeded", True, "", 1, "picked", "map", Pose2D(1.0, 2.0, 0.5)),
                           lambda pose, frame: (pose, frame))
    assert fields["stand_point"] == (Pose2D(1.0, 2.0, 0.5), "map") and fields["second_look"] == ""
    assert fields["viewpoints_planned"] == fields["viewpoints_driven"] == 0 and math.isnan(fields["range_before"])


# -- the depth image of an organised cloud ------------------------------------------------------------
def test_an_organised_camera_cloud_gives_its_depth_and_intrinsics(scene):
    points = render(scene, scene.T_map_camera)
    view = depth_view(points.astype(np.float32), scene.T_map_camera)
    k = scene.intrinsics
    assert view is not None and (view.intrinsics.width, view.intrinsics.height) == (k.width, k.height)
    assert np.array_equal(view.T_map_camera, scene.T_map_camera)
    assert view.intrinsics.fx == pytest.approx(k.fx, rel=1e-4) and view.intrinsics.cy == pytest.approx(k.cy, abs=0.01)
    assert np.array_equal(view.depth > 0, np.isfinite(points[..., 2]))
    # not a pinhole camera's: one row, shuffled pixels, another frame (x forward), too few points
    assert depth_view(points.reshape(1, -1, 3), np.eye(4)) is None
    shuffled = points.reshape(-1, 3)[np.random.default_rng(0).permutation(points.shape[0] * points.shape[1])]
    assert depth_view(shuffled.reshape(points.shape), np.eye(4)) is None
    assert depth_view(points[..., [2, 0, 1]] * [1, -1, -1], np.eye(4)) is None
    sparse = np.full_like(points, np.nan)
    sparse[:5, :5] = points[:5, :5]
    assert depth_view(sparse, np.eye(4)) is None


def test_an_organised_cloud_message_gives_its_look_and_a_row_none(scene):
    f = Factory()
    points = render(scene, scene.T_map_camera)
    T = scene.T_map_camera
    view = cloud_view(cloud_msg(points, f, 1, organised=True), T)
    assert view is not None and np.array_equal(view.T_map_camera, T)
    assert view.intrinsics.fy == pytest.approx(scene.intrinsics.fy, rel=1e-4)
    assert cloud_view(cloud_msg(points, f, 1, organised=False), T) is None


def test_the_fused_looks_are_planned_on_with_both_looks_and_the_new_one_alone_with_none(scene):
    f = Factory()

    def kept(T, organised):
        points = render(scene, T)
        msg = cloud_msg(points, f, 1, organised)
        return KeptCloud(msg, 1, CAMERA, "map", T, to_map(points, T), cloud_view(msg, T))

    near = look_at((START.x, START.y, EYE_HEIGHT), np.array(scene.object_position))
    old, new = kept(scene.T_map_camera, True), kept(near, True)
    cloud, how, views = planning_cloud(old, new, 0.03)
    assert how == FUSED and views == (old.view, new.view) and len(cloud) > 0
    assert planning_cloud(kept(scene.T_map_camera, False), new, 0.03)[1:] == (FUSED, (new.view,))
    assert planning_cloud(old, kept(near, False), 0.03)[1:] == (NEW_LOOK, ())

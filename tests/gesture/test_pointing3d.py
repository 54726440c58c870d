import numpy as np
import pytest

from base_placement.core.camera import CameraIntrinsics
from base_placement.core.errors import InvalidInputError
from base_placement.gesture.hand_model import HandShape, hand_points
from base_placement.gesture.pointing3d import (
    Pointer3D,
    Ray3D,
    lift_hand,
    object_angles,
    plane_height,
    pointing_ray_3d,
    select_target_3d,
)
from base_placement.gesture.poses import point
from base_placement.gesture.selection import ClassifiedHand

K = CameraIntrinsics(640, 480, 525.0, 525.0, 319.5, 239.5)


def _hand_in_camera(rng, centre=(0.1, 0.05, 1.2)):
    """A pointing hand's landmarks (21, 3) in the optical frame, index finger along +x and a bit away."""
    pose = point(1, rng)
    pose.flex[0, 0] = 0.0  # a straight index finger
    local = hand_points(HandShape.mean(1), pose)[0]
    # hand frame: +y along the fingers -> optical (0.8, 0, 0.6); +z (palm normal) -> +y (down)
    ax = np.array([0.8, 0.0, 0.6])
    R = np.stack([np.cross(np.array([0.0, 1.0, 0.0]), ax), ax, np.array([0.0, 1.0, 0.0])], axis=1)
    return local @ R.T + np.asarray(centre)


def _project(p):
    return np.stack([K.fx * p[:, 0] / p[:, 2] + K.cx, K.fy * p[:, 1] / p[:, 2] + K.cy], axis=1)


def _depth_with(points, wall=3.0, radius=3):
    depth = np.full((K.height, K.width), wall, np.float32)
    for (u, v), z in zip(np.round(_project(points)).astype(int), points[:, 2]):
        depth[v - radius:v + radius + 1, u - radius:u + radius + 1] = z
    return depth


def test_world_landmarks_placed_by_depth_give_the_true_ray():
    rng = np.random.default_rng(0)
    pts = _hand_in_camera(rng)
    uv = _project(pts)
    world = pts - pts[[0, 5, 9, 13, 17]].mean(axis=0) + rng.normal(0, 0.002, pts.shape)
    lifted = lift_hand(uv, _depth_with(pts), K, world)
    assert lifted is not None and lifted.source == "world+depth"
    np.testing.assert_allclose(lifted.points, pts, atol=0.01)
    ray = pointing_ray_3d(lifted.points)
    true = pointing_ray_3d(pts)
    assert np.degrees(np.arccos(np.clip(ray.direction @ true.direction, -1, 1))) < 2.0


def test_depth_alone_and_no_depth():
    rng = np.random.default_rng(1)
    pts = _hand_in_camera(rng)
    uv = _project(pts)
    lifted = lift_hand(uv, _depth_with(pts), K)
    assert lifted is not None and lifted.source == "depth"
    np.testing.assert_allclose(lifted.points[[5, 6, 7, 8]], pts[[5, 6, 7, 8]], atol=0.01)
    assert lift_hand(uv, None, K) is None
    assert lift_hand(uv, np.zeros((K.height, K.width), np.float32), K) is None
    with pytest.raises(InvalidInputError):
        lift_hand(uv[:5], None, K)


def _cube(centre, half=0.04, n=6):
    g = np.linspace(-half, half, n)
    x, y, z = np.meshgrid(g, g, g)
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1) + np.asarray(centre)


def test_closest_object_by_angle_with_a_margin():
    ray = Ray3D(np.array([0.0, 0.0, 1.5]), np.array([1.0, 0.0, -1.0]) / np.sqrt(2))
    on_line, beside, far_off = _cube([0.8, 0.0, 0.7]), _cube([0.8, 0.3, 0.7]), _cube([-1.0, 0.0, 0.7])
    a = select_target_3d(ray, [beside, on_line, far_off], plane_z=0.66)
    assert a.index == 1 and a.angles_deg[1] < 1.0
    assert a.index == 1 and np.isinf(a.angles_deg[2])  # behind the hand
    # two objects nearly on the line: no clear winner
    close = _cube([0.8, 0.05, 0.7])
    assert select_target_3d(ray, [on_line, close], margin_deg=3.0).index is None
    # beyond where the ray meets the table nothing counts
    under = _cube([1.6, 0.0, -0.1])
    assert np.isinf(object_angles(ray, [under], plane_z=0.66)[0])
    assert select_target_3d(ray, []).index is None


class _Det:
    def __init__(self, pts):
        self.points = pts
        self.position = pts.mean(axis=0)
        self.height = 2 * (pts[:, 2].max() - self.position[2])


def test_pointer_aims_in_map_and_reports_no_depth():
    rng = np.random.default_rng(2)
    pts = _hand_in_camera(rng)
    uv = _project(pts)
    T = np.eye(4)
    true = pointing_ray_3d(pts)
    target = _Det(_cube(true.origin + 0.8 * true.direction))
    other = _Det(_cube(true.origin + 0.8 * true.direction + np.array([0.0, 0.25, 0.0])))
    assert plane_height([target]) == pytest.approx(target.position[2] - 0.04)
    hand = ClassifiedHand("point", 0.9, uv, pts - pts.mean(axis=0))
    p = Pointer3D(K, T)
    aim = p.aim([(_depth_with(pts), hand)] * 3, [other, target])
    assert aim is not None and aim.index == 1 and aim.lifted_by == "world+depth"
    assert p.aim([(None, hand)], [other, target]) is None


def test_first_hit_follows_the_ray_into_the_scene_depth():
    from base_placement.gesture.pointing3d import first_hit

    wall = np.full((K.height, K.width), 2.0, np.float32)  # a wall 2 m ahead of the camera
    ray = Ray3D(np.array([0.0, 0.0, 0.5]), np.array([0.0, 0.0, 1.0]))
    hit = first_hit(ray, wall, K, np.eye(4))
    assert hit is not None and abs(hit[2] - 2.03) < 0.02
    assert first_hit(ray, np.zeros_like(wall), K, np.eye(4)) is None  # no depth: no hit


def test_an_undetected_surface_in_the_way_vetoes_the_selection():
    # a camera 1.2 m up looking along map +x (optical z -> map x, x -> -y, y -> -z)
    T = np.eye(4)
    T[:3, :3] = [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]
    T[:3, 3] = [0.0, 0.0, 1.2]

    def to_map(p):
        return p @ T[:3, :3].T + T[:3, 3]

    rng = np.random.default_rng(3)
    pts = _hand_in_camera(rng)
    uv = _project(pts)
    true = pointing_ray_3d(pts)
    near = true.origin + 0.5 * true.direction
    target = _Det(to_map(_cube(near)))
    hand = ClassifiedHand("point", 0.9, uv, pts - pts.mean(axis=0))
    # the scene's depth: the target's cube where it is ...
    scene = np.zeros((K.height, K.width), np.float32)
    c = _project(near[None])[0].round().astype(int)
    scene[c[1] - 15:c[1] + 16, c[0] - 15:c[0] + 16] = near[2] - 0.04
    p = Pointer3D(K, T, scene_depth=scene)
    assert p.aim([(_depth_with(pts), hand)], [target]).index == 0
    # ... and an object nobody detected 20 cm in front of it along the finger
    blocker = true.origin + 0.3 * true.direction
    b = _project(blocker[None])[0].round().astype(int)
    scene[b[1] - 10:b[1] + 11, b[0] - 10:b[0] + 11] = blocker[2] - 0.02
    aim = p.aim([(_depth_with(pts), hand)], [target])
    assert aim.index is None and "undetected" in aim.note

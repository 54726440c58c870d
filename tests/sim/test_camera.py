"""The head camera: intrinsics and T_map_camera against a rendered known point, renderer depth
against ray casting, the GL-free fallback, point clouds, pointing the head, and the start view."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from base_placement.core.camera import depth_to_points
from base_placement.core.errors import InvalidParameterError
from base_placement.core.pose import Pose2D
from base_placement.sim import camera as cam
from base_placement.sim.scene import default_scene, start_pose
from base_placement.sim.world import World, build_world

PROBE = np.array([0.30, -0.70, 1.00])
PROBE_R = 0.03


def _project(T_map_camera: np.ndarray, intr, p: np.ndarray) -> tuple[float, float, float]:
    q = np.linalg.inv(T_map_camera) @ np.append(p, 1.0)
    return intr.fx * q[0] / q[2] + intr.cx, intr.fy * q[1] / q[2] + intr.cy, q[2]


@pytest.fixture(scope="module")
def world() -> World:
    probe = (f'<geom name="probe" type="sphere" size="{PROBE_R}" pos="{PROBE[0]} {PROBE[1]} {PROBE[2]}" '
             'contype="0" conaffinity="0" rgba="1 0 1 1"/>')
    w = build_world(default_scene(clutter=2, seed=4), robot_start=Pose2D(0.1, -2.0, math.pi / 2),
                    extra_worldbody=probe)
    cam.look_at(w, [0.0, 0.0, 0.74])
    return w


@pytest.fixture(scope="module")
def frame(world: World) -> cam.Capture:
    return cam.capture(world)


def test_capture_shapes_and_conventions(world: World, frame: cam.Capture) -> None:
    assert frame.rgb.shape == (480, 640, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (480, 640) and frame.depth.dtype == np.float32
    assert frame.segmentation.shape == (480, 640) and frame.segmentation.dtype == np.int32
    assert not frame.raycast
    intr = frame.intrinsics
    assert (intr.width, intr.height) == (640, 480)
    assert intr.fy == pytest.approx(240 / math.tan(math.radians(22.5)))
    R = frame.T_map_camera[:3, :3]
    assert R.T @ R == pytest.approx(np.eye(3), abs=1e-9) and np.linalg.det(R) == pytest.approx(1.0)
    # Optical z looks forward (+y, towards the table) and down; optical y points down.
    assert R[1, 2] > 0.8 and R[2, 2] < 0 and R[2, 1] < -0.8
    assert np.all(frame.depth[frame.segmentation < 0] == 0)
    assert np.all(np.isfinite(frame.depth)) and frame.depth.max() <= 10.0


def test_intrinsics_and_pose_match_a_rendered_known_point(world: World, frame: cam.Capture) -> None:
    probe = world.model.geom("probe").id
    u, v, _ = _project(frame.T_map_camera, frame.intrinsics, PROBE)
    assert 20 < u < 620 and 20 < v < 460 and abs(u - 319.5) > 30  # in view, off the optical axis
    mask = frame.segmentation == probe
    rows, cols = np.nonzero(mask)
    assert len(rows) > 50
    assert np.mean(cols) == pytest.approx(u, abs=1.0) and np.mean(rows) == pytest.approx(v, abs=1.0)
    # The pixel the sphere centre projects to sees the sphere's front surface at the expected depth.
    pu, pv = int(round(u)), int(round(v))
    assert frame.segmentation[pv, pu] == probe
    intr = frame.intrinsics
    ray = frame.T_map_camera[:3, :3] @ np.array([(pu - intr.cx) / intr.fx, (pv - intr.cy) / intr.fy, 1.0])
    o = frame.T_map_camera[:3, 3]
    # Solve |o + t ray - c| = r for the nearer t (ray has optical-z component 1, so t is depth).
    b = ray @ (o - PROBE)
    a = ray @ ray
    c = (o - PROBE) @ (o - PROBE) - PROBE_R ** 2
    expected = (-b - math.sqrt(b * b - a * c)) / a
    assert frame.depth[pv, pu] == pytest.approx(expected, abs=0.01)
    one = np.zeros_like(frame.depth)
    one[pv, pu] = frame.depth[pv, pu]
    point, _ = depth_to_points(one, intr, frame.T_map_camera)
    assert abs(np.linalg.norm(point[0] - PROBE) - PROBE_R) < 0.01
    # Every probe pixel back-projects onto the sphere's surface.
    pts, _ = depth_to_points(np.where(mask, frame.depth, 0.0), intr, frame.T_map_camera)
    assert np.abs(np.linalg.norm(pts - PROBE, axis=1) - PROBE_R).max() < 0.015


def test_point_cloud_of_the_table_top_lies_on_it(world: World, frame: cam.Capture) -> None:
    top = world.model.geom("table_top").id
    pts, _ = depth_to_points(np.where(frame.segmentation == top, frame.depth, 0.0),
                             frame.intrinsics, frame.T_map_camera)
    assert len(pts) > 5000
    assert np.median(pts[:, 2]) == pytest.approx(0.74, abs=0.003)
    assert np.all(np.abs(pts[:, 0]) <= 0.41) and np.all(np.abs(pts[:, 1]) <= 0.91)
    allpts, dropped = frame.point_cloud()
    assert len(allpts) + dropped == 640 * 480 and dropped == int((frame.depth == 0).sum())


def test_ray_casting_gives_the_renderers_depth(world: World, frame: cam.Capture) -> None:
    ray = cam.capture(world, raycast=True)
    assert ray.raycast and ray.rgb.shape == (480, 640, 3)
    assert np.array_equal(ray.T_map_camera, frame.T_map_camera)
    both = (ray.depth > 0) & (frame.depth > 0)
    assert ((ray.depth > 0) == (frame.depth > 0)).mean() > 0.99
    close = np.abs(ray.depth - frame.depth)[both] < 0.01
    assert close.mean() > 0.99
    assert (ray.segmentation == frame.segmentation).mean() > 0.98


def test_fallback_when_gl_is_unavailable(monkeypatch) -> None:
    w = build_world(default_scene(), robot_start=Pose2D(0.0, -2.0, math.pi / 2), settle_s=0.0)

    def broken(*args, **kwargs):
        raise RuntimeError("no GL here")

    monkeypatch.setattr(cam.mujoco, "Renderer", broken)
    monkeypatch.setitem(cam._gl_state, "failed", False)
    monkeypatch.setitem(cam._gl_state, "warned", False)
    with pytest.warns(RuntimeWarning, match="ray casting"):
        frame = cam.capture(w)
    assert frame.raycast
    assert (frame.depth > 0).mean() > 0.5
    assert cam.render_overview(w, 160, 120).shape == (120, 160, 3)
    monkeypatch.undo()
    # MUJOCO_GL=disable asks for the GL-free path directly.
    monkeypatch.setenv("MUJOCO_GL", "disable")
    monkeypatch.setitem(cam._gl_state, "failed", False)
    monkeypatch.setitem(cam._gl_state, "warned", True)
    assert cam.capture(w).raycast


def test_look_at_centres_the_point_and_settles(world: World) -> None:
    target = np.array([-0.2, -0.4, 0.80])
    cam.look_at(world, target)
    frame = cam.capture(world)
    u, v, z = _project(frame.T_map_camera, frame.intrinsics, target)
    assert z > 0 and u == pytest.approx(319.5, abs=4) and v == pytest.approx(239.5, abs=4)
    assert np.abs(world.data.qvel[[world.dof_adr[j] for j in cam.HEAD_JOINTS]]).max() < 0.05
    cam.look_at(world, [0.0, 0.0, 0.74])


@pytest.mark.parametrize("seed", [0, 1, 4])
def test_start_pose_sees_the_whole_table_top(seed: int) -> None:
    scene = default_scene(chairs=2, seed=seed)
    w = build_world(scene, seed=seed, settle_s=0.0)
    cam.look_at(w, [0.0, 0.0, 0.74])
    frame = cam.capture(w)
    top = w.model.geom("table_top").id
    x0, x1, y0, y1 = scene.table.bounds
    inset = 0.03  # points just inside each corner must be visible and be the table top
    for x, y in [(x0 + inset, y0 + inset), (x0 + inset, y1 - inset), (x1 - inset, y0 + inset), (x1 - inset, y1 - inset)]:
        u, v, _ = _project(frame.T_map_camera, frame.intrinsics, np.array([x, y, 0.74]))
        assert 0 <= u < 640 and 0 <= v < 480, (seed, x, y, u, v)
        assert frame.segmentation[int(round(v)), int(round(u))] == top, (seed, x, y)
    target = w.model.geom("object_target").id
    assert (frame.segmentation == target).sum() > 30
    assert start_pose(seed, scene).distance_to(w.base_pose()) < 1e-3


def test_overview_and_bad_camera(world: World) -> None:
    img = cam.render_overview(world, 320, 240)
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8 and img.std() > 10
    with pytest.raises(InvalidParameterError, match="no camera"):
        cam.capture(world, "tail_cam")
    with pytest.raises(InvalidParameterError, match="offscreen buffer"):
        cam.render_overview(world, 4000, 3000)


def test_capture_with_the_sensor_model_is_seeded_and_keeps_the_exact_depth(world):
    from base_placement.depth_noise import DepthNoise

    a = cam.capture(world, noise=DepthNoise(), rng=np.random.default_rng(5))
    b = cam.capture(world, noise=DepthNoise(), rng=np.random.default_rng(5))
    exact = cam.capture(world)
    assert np.array_equal(a.depth, b.depth)
    assert np.array_equal(a.depth_clean, exact.depth) and exact.depth_clean is None
    both = (a.depth > 0) & (exact.depth > 0)
    err = np.abs(a.depth - exact.depth)[both]
    assert 0.001 < np.median(err) < 0.02                # millimetres, not centimetres of noise
    assert (a.depth > 0).sum() < (exact.depth > 0).sum()  # holes, dropouts
    with pytest.raises(InvalidParameterError, match="rng"):
        cam.capture(world, noise=DepthNoise())

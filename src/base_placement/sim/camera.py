"""RGB-D capture from the simulated head camera (and an overview render of the scene).

Frames and conventions:
- ``T_map_camera`` (4x4) maps points from the camera's *optical* frame (x right, y down,
  z forward; REP 103 ``*_optical_frame``) into ``map``. MuJoCo cameras look along their -z with +y
  up, so ``R_optical = R_mujoco @ diag(1, -1, -1)``.
- ``depth`` is float32 metres along the optical z axis (not along the ray); 0 where nothing is
  hit or beyond ``max_depth`` (what a 16UC1 RGB-D driver would publish as 0).
- ``segmentation`` is int32 MuJoCo *geom* ids, -1 where nothing is hit.
- Intrinsics follow MuJoCo's projection exactly: f = (H/2) / tan(fovy/2), square pixels,
  principal point at the image centre, pixel (u, v) = (column, row) centres at integer indices,
  row 0 at the top (:meth:`CameraIntrinsics.from_fovy`).

Rendering uses :class:`mujoco.Renderer` (``MUJOCO_GL=egl`` by default, set before mujoco is
imported). When GL is unavailable (``MUJOCO_GL=disable``, or the renderer cannot be created) depth
and segmentation come from ray casting with :func:`mujoco.mj_multiRay` (one ray per pixel, same
geom groups as the renderer) and rgb is flat-shaded from the hit geom's colour and the surface
normal; a warning is issued once.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import dataclasses
import math
import warnings
import weakref
from dataclasses import dataclass

import mujoco
import numpy as np

from base_placement.core.camera import CameraIntrinsics, depth_to_points
from base_placement.core.errors import InvalidParameterError
from base_placement.depth_noise import DepthNoise
from base_placement.sim.world import World

HEAD_CAMERA = "head_rgbd"
OVERVIEW_CAMERA = "overview"
MUJOCO_TO_OPTICAL = np.diag([1.0, -1.0, -1.0])
#: The renderer's default visible geom groups (mjvOption: groups 0, 1, 2), used by ray casting too.
VISIBLE_GROUPS = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)

_renderers: weakref.WeakKeyDictionary[World, dict] = weakref.WeakKeyDictionary()
_gl_state = {"failed": False, "warned": False}


@dataclass(frozen=True, eq=False)
class Capture:
    """One RGB-D frame: ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) float32 metres (0 = no return),
    ``segmentation`` (H, W) int32 geom ids (-1 = nothing), the intrinsics, ``T_map_camera``
    (optical frame -> map), the camera name, the simulated time, whether it was ray-cast, and,
    when a sensor model was applied, the exact depth it started from (``depth_clean``) and the
    model (``noise``)."""

    rgb: np.ndarray
    depth: np.ndarray
    segmentation: np.ndarray
    intrinsics: CameraIntrinsics
    T_map_camera: np.ndarray
    camera: str = HEAD_CAMERA
    time: float = 0.0
    raycast: bool = False
    depth_clean: np.ndarray | None = None
    noise: DepthNoise | None = None

    def replace(self, **changes) -> Capture:
        """A copy with some fields changed (e.g. ``T_map_camera`` in another frame)."""
        return dataclasses.replace(self, **changes)

    def point_cloud(self) -> tuple[np.ndarray, int]:
        """``(points (N, 3) in map, dropped)``: the depth image back-projected, invalid pixels dropped."""
        return depth_to_points(self.depth, self.intrinsics, self.T_map_camera)


# -- camera geometry ----------------------------------------------------------------------------
def _camera_id(world: World, camera: str) -> int:
    cam = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if cam < 0:
        names = [world.model.camera(i).name for i in range(world.model.ncam)]
        raise InvalidParameterError(f"no camera named {camera!r}; cameras are {', '.join(names)}")
    return int(cam)


def camera_intrinsics(world: World, camera: str = HEAD_CAMERA,
                      width: int | None = None, height: int | None = None) -> CameraIntrinsics:
    """Pinhole intrinsics of a MuJoCo camera at its model resolution (or ``width`` x ``height``)."""
    cam = _camera_id(world, camera)
    m = world.model
    if np.any(m.cam_sensorsize[cam] > 0):
        raise InvalidParameterError(f"camera {camera!r} uses sensorsize/focal; only fovy cameras are supported")
    res = m.cam_resolution[cam]
    w = int(width or (res[0] if res[0] > 1 else 640))
    h = int(height or (res[1] if res[1] > 1 else 480))
    return CameraIntrinsics.from_fovy(w, h, math.radians(float(m.cam_fovy[cam])))


def camera_pose(world: World, camera: str = HEAD_CAMERA) -> np.ndarray:
    """``T_map_camera`` (4, 4): the camera's optical frame (x right, y down, z forward) in ``map``.

    Uses the current kinematics (``data.cam_xpos/cam_xmat``); call after :func:`_sync`.
    """
    cam = _camera_id(world, camera)
    T = np.eye(4)
    T[:3, :3] = world.data.cam_xmat[cam].reshape(3, 3) @ MUJOCO_TO_OPTICAL
    T[:3, 3] = world.data.cam_xpos[cam]
    return T


def _sync(world: World) -> None:
    """Bring positions (bodies, geoms, cameras, lights) up to date with qpos (mj_step leaves them
    one step behind)."""
    mujoco.mj_kinematics(world.model, world.data)
    mujoco.mj_camlight(world.model, world.data)


# -- rendering ----------------------------------------------------------------------------------
def _warn_fallback(reason: str) -> None:
    if not _gl_state["warned"]:
        _gl_state["warned"] = True
        warnings.warn(f"MuJoCo rendering unavailable ({reason}); falling back to ray casting "
                      "(depth/segmentation exact, rgb flat-shaded)", RuntimeWarning, stacklevel=3)


def _renderer(world: World, width: int, height: int):
    """A cached :class:`mujoco.Renderer` for this world and size, or None when GL is unavailable."""
    if _gl_state["failed"]:
        return None
    if os.environ.get("MUJOCO_GL", "").lower() in ("disable", "disabled", "off", "false", "0"):
        _gl_state["failed"] = True
        _warn_fallback("MUJOCO_GL=disable")
        return None
    vis = world.model.vis.global_
    if width > vis.offwidth or height > vis.offheight:
        raise InvalidParameterError(
            f"image {width} x {height} exceeds the offscreen buffer {vis.offwidth} x {vis.offheight}")
    cache = _renderers.setdefault(world, {})
    key = (width, height)
    if key not in cache:
        try:
            cache[key] = mujoco.Renderer(world.model, height=height, width=width)
        except Exception as exc:  # noqa: BLE001 - any GL failure means: ray cast instead
            _gl_state["failed"] = True
            _warn_fallback(f"{type(exc).__name__}: {exc}")
            return None
    return cache[key]


def _render(renderer, world: World, camera: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    renderer.update_scene(world.data, camera=camera)
    rgb = renderer.render().copy()
    renderer.enable_depth_rendering()
    depth = renderer.render().astype(np.float32)
    renderer.disable_depth_rendering()
    renderer.enable_segmentation_rendering()
    seg_raw = renderer.render()
    renderer.disable_segmentation_rendering()
    is_geom = seg_raw[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
    seg = np.where(is_geom, seg_raw[..., 0], -1).astype(np.int32)
    return rgb, depth, seg


def _ray_directions(intr: CameraIntrinsics, R_mujoco: np.ndarray) -> np.ndarray:
    """World-frame ray directions (H*W, 3) whose optical-z component is 1 (so ray distance = depth)."""
    v, u = np.mgrid[0:intr.height, 0:intr.width]
    d_opt = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones(u.shape)], axis=-1)
    return (d_opt.reshape(-1, 3) @ MUJOCO_TO_OPTICAL.T) @ R_mujoco.T


def _raycast(world: World, camera: str, intr: CameraIntrinsics, cutoff: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Depth, segmentation and flat-shaded rgb by one :func:`mujoco.mj_multiRay` per image."""
    cam = _camera_id(world, camera)
    m, d = world.model, world.data
    R = d.cam_xmat[cam].reshape(3, 3)
    vec = _ray_directions(intr, R)
    n = len(vec)
    geomid = np.full(n, -1, dtype=np.int32)
    dist = np.full(n, -1.0)
    normal = np.zeros(3 * n)
    mujoco.mj_multiRay(m, d, d.cam_xpos[cam].copy(), vec.ravel(), VISIBLE_GROUPS, 1, -1,
                       geomid, dist, normal, n, cutoff)
    hit = (geomid >= 0) & (dist >= 0)
    shape = (intr.height, intr.width)
    depth = np.where(hit, dist, 0.0).astype(np.float32).reshape(shape)
    seg = np.where(hit, geomid, -1).astype(np.int32).reshape(shape)
    colour = np.where((m.geom_matid >= 0)[:, None], m.mat_rgba[np.maximum(m.geom_matid, 0)],
                      m.geom_rgba)[:, :3]
    unit = vec / np.linalg.norm(vec, axis=1, keepdims=True)
    lambert = np.abs(np.sum(normal.reshape(-1, 3) * unit, axis=1))
    shade = np.where(hit, 0.35 + 0.65 * lambert, 0.0)[:, None]
    sky = np.array([0.8, 0.82, 0.87])
    rgb = np.where(hit[:, None], colour[np.maximum(geomid, 0)] * shade, sky)
    return (np.clip(rgb * 255.0, 0, 255).astype(np.uint8).reshape(*shape, 3), depth, seg)


def capture(world: World, camera: str = HEAD_CAMERA, *, max_depth: float = 10.0,
            width: int | None = None, height: int | None = None, raycast: bool = False,
            noise: DepthNoise | None = None, rng: np.random.Generator | None = None) -> Capture:
    """Render an RGB-D frame from ``camera`` at the current physics state.

    Depth beyond ``max_depth`` metres (or where nothing is hit) is 0. ``raycast=True`` forces the
    GL-free ray-cast path (also used automatically when GL is unavailable). With ``noise`` the
    exact depth goes through that sensor model (seeded by ``rng``, required then) and is kept as
    ``depth_clean``.
    """
    if noise is not None and rng is None:
        raise InvalidParameterError("capture: a depth noise model needs a seeded rng")
    if not (math.isfinite(max_depth) and max_depth > 0):
        raise InvalidParameterError(f"max_depth must be a positive distance in metres, got {max_depth!r}")
    intr = camera_intrinsics(world, camera, width, height)
    _sync(world)
    renderer = None if raycast else _renderer(world, intr.width, intr.height)
    if renderer is None:
        rgb, depth, seg = _raycast(world, camera, intr, cutoff=max_depth * 2.0)
    else:
        rgb, depth, seg = _render(renderer, world, camera)
    invalid = (seg < 0) | ~np.isfinite(depth) | (depth > max_depth) | (depth <= 0)
    depth = np.where(invalid, 0.0, depth).astype(np.float32)
    clean = None
    if noise is not None:
        clean, depth = depth, noise.apply(depth, intr, rng, rgb=rgb)
    return Capture(rgb, depth, seg, intr, camera_pose(world, camera), camera, world.time,
                   raycast=renderer is None, depth_clean=clean, noise=noise)


def render_overview(world: World, width: int = 960, height: int = 720,
                    camera: str = OVERVIEW_CAMERA) -> np.ndarray:
    """An rgb image (height, width, 3) uint8 of the scene from the fixed ``overview`` camera."""
    _sync(world)
    renderer = _renderer(world, width, height)
    if renderer is None:
        intr = camera_intrinsics(world, camera, width, height)
        return _raycast(world, camera, intr, cutoff=50.0)[0]
    renderer.update_scene(world.data, camera=camera)
    return renderer.render().copy()


# -- pointing the head --------------------------------------------------------------------------
HEAD_JOINTS = ("head_pan_joint", "head_tilt_joint")


def _view_error(world: World, camera: str, point: np.ndarray) -> np.ndarray:
    """Angles (2,) of ``point`` off the optical axis: (atan2(x, z), atan2(y, z)) in the optical frame."""
    _sync(world)
    T = camera_pose(world, camera)
    p = T[:3, :3].T @ (point - T[:3, 3])
    return np.array([math.atan2(p[0], p[2]), math.atan2(p[1], p[2])])


#: Pan and tilt samples of the coarse search that starts the head's Newton steps afresh when
#: they do not converge from where the head is (a point far to the side or behind).
COARSE_PAN, COARSE_TILT = 24, 7


def head_angles_for(world: World, point: np.ndarray, camera: str = HEAD_CAMERA,
                    iterations: int = 12) -> np.ndarray:
    """Head (pan, tilt) joint angles (radians, clipped to the joint ranges) that put the map-frame
    ``point`` on the camera's optical axis, by Newton steps with a finite-difference Jacobian on
    the model's kinematics, from the head's current angles; when those do not converge (the
    point far off the axis, e.g. beside a robot whose arm works to its side), once more from
    the best of a coarse grid over the joints' ranges. The physics state is left unchanged."""
    m, d = world.model, world.data
    adr = [world.qpos_adr[j] for j in HEAD_JOINTS]
    ranges = np.array([m.jnt_range[m.joint(j).id] for j in HEAD_JOINTS])
    limited = np.array([bool(m.jnt_limited[m.joint(j).id]) for j in HEAD_JOINTS])
    saved = d.qpos.copy()
    try:
        q, err = _newton(world, camera, point, adr, d.qpos[adr].copy(), ranges, limited, iterations)
        if err > 1e-3:
            q, err = _newton(world, camera, point, adr, _coarse_start(world, camera, point, adr, ranges, limited),
                             ranges, limited, iterations)
    finally:
        d.qpos[:] = saved
        _sync(world)
    return q


def _newton(world: World, camera: str, point: np.ndarray, adr: list[int], q: np.ndarray,
            ranges: np.ndarray, limited: np.ndarray, iterations: int) -> tuple[np.ndarray, float]:
    """Newton steps on the view error from head angles ``q``: (angles, the error left, rad)."""
    d = world.data
    e = np.full(2, np.inf)
    for _ in range(iterations):
        d.qpos[adr] = q
        e = _view_error(world, camera, point)
        if np.max(np.abs(e)) < 1e-5:
            break
        J = np.empty((2, 2))
        for k in range(2):
            dq = np.zeros(2)
            dq[k] = 1e-4
            d.qpos[adr] = q + dq
            J[:, k] = (_view_error(world, camera, point) - e) / 1e-4
        q = q - np.linalg.lstsq(J, e, rcond=None)[0]
        q = np.where(limited, np.clip(q, ranges[:, 0], ranges[:, 1]), q)
    d.qpos[adr] = q
    return q, float(np.max(np.abs(_view_error(world, camera, point))))


def _coarse_start(world: World, camera: str, point: np.ndarray, adr: list[int], ranges: np.ndarray,
                  limited: np.ndarray) -> np.ndarray:
    """The head angles of a coarse grid (:data:`COARSE_PAN` x :data:`COARSE_TILT` over the
    joints' ranges, a full turn where unlimited) that put ``point`` nearest the optical axis."""
    spans = [np.linspace(lo, hi, n) if lim else np.linspace(-math.pi, math.pi, n, endpoint=False)
             for (lo, hi), lim, n in zip(ranges, limited, (COARSE_PAN, COARSE_TILT))]
    best, best_err = None, np.inf
    for pan in spans[0]:
        for tilt in spans[1]:
            world.data.qpos[adr] = (pan, tilt)
            err = float(np.max(np.abs(_view_error(world, camera, point))))
            if err < best_err:
                best, best_err = np.array([pan, tilt]), err
    return best


def _joint_actuator(world: World, joint: str) -> int:
    m = world.model
    jid = m.joint(joint).id
    ids = np.nonzero((m.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT) & (m.actuator_trnid[:, 0] == jid))[0]
    if len(ids) == 0:
        raise InvalidParameterError(f"no actuator drives joint {joint!r}")
    return int(ids[0])


def look_at(world: World, point, camera: str = HEAD_CAMERA, settle_s: float = 1.5,
            tolerance: float = 2e-3) -> np.ndarray:
    """Point ``camera`` at the map-frame ``point`` (3,): set the head pan/tilt actuator targets and
    step the physics until the head joints are within ``tolerance`` rad of them and at rest (at
    most ``settle_s`` seconds). Returns the (pan, tilt) targets."""
    point = np.asarray(point, dtype=float).reshape(3)
    target = head_angles_for(world, point, camera)
    acts = [_joint_actuator(world, j) for j in HEAD_JOINTS]
    world.data.ctrl[acts] = target
    adr = [world.qpos_adr[j] for j in HEAD_JOINTS]
    dof = [world.dof_adr[j] for j in HEAD_JOINTS]
    chunk = max(1, int(round(0.05 / world.timestep)))
    for _ in range(max(1, int(math.ceil(settle_s / (chunk * world.timestep))))):
        world.step(chunk)
        err = np.abs(world.data.qpos[adr] - target)
        if np.all(err < tolerance) and np.all(np.abs(world.data.qvel[dof]) < 0.02):
            break
    return target

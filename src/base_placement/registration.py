"""A later look registered onto the earlier ones: the base's localisation error between looks.

A look taken after the robot has driven (a second look from a viewpoint) is placed in the map by
the robot's pose estimate, which is off by the localisation error of that drive (centimetres, a
degree). Fused with the first look as it is, the scene is seen twice, a few centimetres apart (two
table edges, the target found where it is not), and a target localised in it is off by the same
error. :func:`register_look` measures the error by registering the new look's points onto the
earlier cloud around the place both looked at (Open3D's point-to-plane ICP on 2 cm cubes, coarse
to fine), keeps the base's own degrees of freedom (a turn about the vertical and a shift along
the floor) and accepts the correction only when enough of the new look fits the old closely
and the correction is within what a drive can be off; :func:`registered_frame` is the frame with
its camera pose corrected. Map frame, metres, radians.

The first look is the reference: the map and that look agree (the robot was localised where it
started). The look from the stand point measures the target in the robot's own estimate, where
the arm will reach, and the pickup is given that; it is registered only when the pipeline plans
again from there (the plan is made in the map).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, is_dataclass, replace

import numpy as np

from base_placement.core.camera import CameraIntrinsics

#: Cube size (m) both clouds are reduced to before the registration.
VOXEL = 0.02
#: Correspondence distances (m) of the ICP passes, coarse to fine.
PASSES = (0.12, 0.06, 0.03)
#: Only points within this distance (m, horizontally) of the place both looks saw take part.
RADIUS = 1.5
#: Points at or below this height (m) are floor: they fix no shift along it and are left out.
FLOOR = 0.05
#: The largest correction (m, rad) a drive's localisation error is taken to be.
MAX_SHIFT = 0.15
MAX_TURN = math.radians(8.0)
#: The least share of the new look's cubes that must end within the finest distance of the old
#: cloud's surface for the correction to count.
MIN_FITNESS = 0.25
#: The fewest cubes each cloud must keep for a registration to be tried.
MIN_POINTS = 200
#: A correction that moves the place less than this (m) and turns less than :data:`MIN_TURN`
#: (rad) is within the fit's own spread on 2 cm cubes (up to a centimetre on the tests' scenes
#: with no error at all): the look is left as it was.
MIN_MOVE = 0.015
MIN_TURN = math.radians(0.5)


@dataclass(frozen=True)
class Registration:
    """What :func:`register_look` measured: ``T`` (4x4) maps the new look's map coordinates onto
    the reference's (a turn ``yaw`` rad about the vertical through the map's origin, then a
    shift ``shift`` (2,) m; identity when not ``accepted``), the ICP's ``fitness`` (share of the
    new look's cubes matched) and ``rmse`` (m) of those matches, and why it was not accepted."""

    T: np.ndarray
    yaw: float
    shift: np.ndarray
    fitness: float
    rmse: float
    accepted: bool
    why: str = ""

    def as_dict(self) -> dict:
        return {"accepted": self.accepted, "shift_m": [round(float(v), 4) for v in self.shift],
                "yaw_rad": round(self.yaw, 5), "fitness": round(self.fitness, 3),
                "rmse_m": round(self.rmse, 4), "why": self.why}


def _planar(yaw: float, shift: np.ndarray) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = shift
    return T


def _refused(why: str, fitness: float = 0.0, rmse: float = 0.0, yaw: float = 0.0,
             shift: np.ndarray | None = None) -> Registration:
    return Registration(np.eye(4), yaw, np.zeros(2) if shift is None else shift, fitness, rmse, False, why)


def _cubes(points: np.ndarray, around: np.ndarray, radius: float):
    """The finite points above the floor within ``radius`` of ``around`` (horizontally), as an
    Open3D cloud of :data:`VOXEL` cubes."""
    import open3d as o3d

    from base_placement.io.quiet import open3d_quiet

    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    p = p[np.isfinite(p).all(axis=1)]
    d = p[:, :2] - np.asarray(around, dtype=np.float64)[:2]
    p = p[(p[:, 2] > FLOOR) & (d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= radius * radius)]
    with open3d_quiet():
        return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(p)).voxel_down_sample(VOXEL)


def register_look(reference: np.ndarray, points: np.ndarray, around: np.ndarray, *,
                  radius: float = RADIUS, max_shift: float = MAX_SHIFT, max_turn: float = MAX_TURN,
                  min_fitness: float = MIN_FITNESS) -> Registration:
    """The correction of a new look's ``points`` (M, 3, map as the look placed them) onto the
    ``reference`` cloud (N, 3, map) around the place ``around`` (3,) both saw (see the module).
    Refused (identity, with the reason) when either cloud is too thin there, the fit is poor, the
    correction exceeds ``max_shift`` (m) or ``max_turn`` (rad), or it is within the fit's own
    spread (:data:`MIN_MOVE`, :data:`MIN_TURN`: a look already in place is left exactly so)."""
    import open3d as o3d
    from open3d.pipelines import registration as reg

    from base_placement.io.quiet import open3d_quiet

    new, old = _cubes(points, around, radius), _cubes(reference, around, radius)
    if len(new.points) < MIN_POINTS or len(old.points) < MIN_POINTS:
        return _refused(f"too few points near the place ({len(new.points)} new, {len(old.points)} old cubes)")
    with open3d_quiet():
        old.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=3.0 * VOXEL, max_nn=30))
        T, result = np.eye(4), None
        for distance in PASSES:
            result = reg.registration_icp(new, old, distance, T, reg.TransformationEstimationPointToPlane())
            T = np.asarray(result.transformation)
    yaw = math.atan2(T[1, 0], T[0, 0])
    shift = np.array(T[:2, 3], dtype=np.float64)
    fitness, rmse = float(result.fitness), float(result.inlier_rmse)
    if fitness < min_fitness:
        return _refused(f"a poor fit ({fitness:.0%} of the new look matched)", fitness, rmse, yaw, shift)
    if float(np.hypot(*shift)) > max_shift or abs(yaw) > max_turn:
        return _refused(f"a correction beyond a drive's error ({np.hypot(*shift):.3f} m, "
                        f"{math.degrees(yaw):.1f} deg)", fitness, rmse, yaw, shift)
    T = _planar(yaw, shift)
    place = np.append(np.asarray(around, dtype=np.float64)[:3], 1.0)
    moved = float(np.linalg.norm((T @ place - place)[:2]))
    if moved < MIN_MOVE and abs(yaw) < MIN_TURN:
        return _refused(f"within the fit's own spread ({moved * 1e3:.1f} mm at the place): left as it was",
                        fitness, rmse, yaw, shift)
    return Registration(T, yaw, shift, fitness, rmse, True)


@dataclass(frozen=True, eq=False)
class RegisteredFrame:
    """A frame (the :class:`~base_placement.observation.Frame` protocol) whose camera pose was
    corrected by a :class:`Registration`."""

    rgb: np.ndarray | None
    depth: np.ndarray
    intrinsics: CameraIntrinsics
    T_map_camera: np.ndarray


def registered_frame(frame, registration: Registration):
    """``frame`` with its camera pose corrected by ``registration`` (``frame`` itself when the
    registration was not accepted)."""
    if not registration.accepted:
        return frame
    T = registration.T @ np.asarray(frame.T_map_camera, dtype=np.float64)
    if is_dataclass(frame) and any(f.name == "T_map_camera" for f in fields(frame)):
        return replace(frame, T_map_camera=T)  # the frame's own kind, whatever else it carries
    return RegisteredFrame(frame.rgb, frame.depth, frame.intrinsics, T)

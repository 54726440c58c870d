"""Pinhole camera intrinsics and depth back-projection into the ``map`` frame.

Frames: the camera's optical frame is x right, y down, z forward (REP 103 ``*_optical_frame``).
``T_map_camera`` is the 4x4 homogeneous transform that maps optical-frame points into ``map``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from base_placement.core.errors import InvalidInputError


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels for an image of ``width`` x ``height``."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fovy(cls, width: int, height: int, fovy_rad: float) -> CameraIntrinsics:
        """Square-pixel intrinsics for a vertical field of view (radians), centred principal point."""
        f = 0.5 * height / math.tan(0.5 * fovy_rad)
        return cls(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)

    def as_dict(self) -> dict[str, float]:
        return {"width": self.width, "height": self.height, "fx": self.fx, "fy": self.fy,
                "cx": self.cx, "cy": self.cy}


@dataclass(frozen=True, eq=False)
class PinholeCamera:
    """A camera for one frame: pinhole ``intrinsics`` and its pose ``T_map_camera`` (4x4,
    optical frame -> ``map``)."""

    intrinsics: CameraIntrinsics
    T_map_camera: np.ndarray

    def __post_init__(self) -> None:
        T = np.array(self.T_map_camera, dtype=np.float64)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise InvalidInputError("T_map_camera must be a finite 4x4 matrix")
        R = T[:3, :3]
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-4) or np.linalg.det(R) < 0:
            raise InvalidInputError("T_map_camera's rotation is not a proper rotation matrix")
        if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0]):
            raise InvalidInputError("T_map_camera's last row must be (0, 0, 0, 1)")
        T.setflags(write=False)
        object.__setattr__(self, "T_map_camera", T)

    @property
    def position(self) -> np.ndarray:
        """The optical centre (3,) in ``map``, metres."""
        return self.T_map_camera[:3, 3].copy()

    @property
    def shape(self) -> tuple[int, int]:
        """Image shape (height, width) in pixels."""
        return (self.intrinsics.height, self.intrinsics.width)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates (N, 2) as (u, v) of map-frame ``points`` (N, 3); NaN behind the camera."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        T = self.T_map_camera
        cam = (p - T[:3, 3]) @ T[:3, :3]
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(cam[:, 2] > 0, cam[:, 2], np.nan)
            k = self.intrinsics
            return np.stack([k.fx * cam[:, 0] / z + k.cx, k.fy * cam[:, 1] / z + k.cy], axis=1)


def depth_to_points(
    depth: np.ndarray, intrinsics: CameraIntrinsics, T_map_camera: np.ndarray
) -> tuple[np.ndarray, int]:
    """Back-project a depth image (metres, shape (height, width)) into ``map``.

    Pixels with depth 0, NaN or inf are invalid and dropped. Returns ``(points, dropped)`` where
    ``points`` has shape (N, 3) in the ``map`` frame and ``dropped`` counts the invalid pixels.
    """
    depth = np.asarray(depth, dtype=np.float64)
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise InvalidInputError(
            f"depth image is {depth.shape[::-1]} (w x h) but intrinsics say "
            f"{intrinsics.width} x {intrinsics.height}"
        )
    T = np.asarray(T_map_camera, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise InvalidInputError("T_map_camera must be a finite 4x4 matrix")
    valid = np.isfinite(depth) & (depth > 0.0)
    v, u = np.nonzero(valid)
    z = depth[v, u]
    x = (u - intrinsics.cx) * z / intrinsics.fx
    y = (v - intrinsics.cy) * z / intrinsics.fy
    points_cam = np.stack([x, y, z], axis=1)
    points_map = points_cam @ T[:3, :3].T
    points_map += T[:3, 3]  # in place: no second (N, 3) temporary
    return points_map, int(depth.size - valid.sum())


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = (0.0, 0.0, 1.0)) -> np.ndarray:
    """``T_map_camera`` (4x4) for an optical frame at ``eye`` whose z axis points at ``target``.

    x points right in the image and y down, so the image's "up" is as close to ``up`` as possible.
    """
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    z = target - eye
    if np.linalg.norm(z) < 1e-12:
        raise InvalidInputError("look_at: eye and target coincide")
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise InvalidInputError("look_at: viewing direction is parallel to up")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


def pixel_rays(intrinsics: CameraIntrinsics, T_map_camera: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit ray directions (H*W, 3) in ``map`` through every pixel (row-major), and their
    optical-axis components (H*W,) (so that depth = range * axis component)."""
    v, u = np.mgrid[0:intrinsics.height, 0:intrinsics.width]
    d = np.stack([(u.ravel() - intrinsics.cx) / intrinsics.fx,
                  (v.ravel() - intrinsics.cy) / intrinsics.fy,
                  np.ones(u.size)], axis=1)
    norm = np.linalg.norm(d, axis=1)
    d /= norm[:, None]
    R = np.asarray(T_map_camera, dtype=np.float64)[:3, :3]
    return d @ R.T, 1.0 / norm

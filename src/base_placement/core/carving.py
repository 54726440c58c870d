"""Carving: a new depth image overrides what an older look put where the camera now sees through.

Two looks at one place are fused by keeping every point of the new look and those points of the
older looks that the new one does not contradict. An old point is contradicted (carved) when it
projects into the new image onto a pixel with a valid depth and lies nearer the camera than
that depth by more than ``margin``: the new camera sees past where it was, so it is not there
(a speck of depth noise above a table seen from across the room, a thing since moved). Points
outside the new image, behind what it sees, or on pixels without depth stay (the new look says
nothing about them). This is the free-space rule of occupancy mapping (OctoMap's ray casting,
here one ray per old point). Frames: map and camera (x right, y down, z forward), metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from base_placement.core.camera import CameraIntrinsics
from base_placement.core.errors import InvalidInputError

#: Default margin (m): an old point this much or less in front of the new depth stays (the new
#: look's own noise at a metre's range, and a surface seen at a glancing angle).
CARVE_MARGIN = 0.03


def seen_through(points: np.ndarray, depth: np.ndarray, intrinsics: CameraIntrinsics,
                 T_map_camera: np.ndarray, margin: float = CARVE_MARGIN) -> np.ndarray:
    """(N,) bool: which ``points`` (N, 3, map) the camera of ``depth`` (H, W, metres along the
    optical axis; 0 or NaN where unknown) at ``T_map_camera`` (4x4, camera to map) sees past by
    more than ``margin``."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    T = np.linalg.inv(np.asarray(T_map_camera, dtype=float))
    cam = pts @ T[:3, :3].T + T[:3, 3]
    z = cam[:, 2]
    h, w = depth.shape
    ahead = z > 1e-6
    u = np.full(len(pts), -1, dtype=np.int64)
    v = np.full(len(pts), -1, dtype=np.int64)
    u[ahead] = np.floor(intrinsics.fx * cam[ahead, 0] / z[ahead] + intrinsics.cx + 0.5).astype(np.int64)
    v[ahead] = np.floor(intrinsics.fy * cam[ahead, 1] / z[ahead] + intrinsics.cy + 0.5).astype(np.int64)
    inside = ahead & (u >= 0) & (u < w) & (v >= 0) & (v < h)
    measured = np.zeros(len(pts))
    measured[inside] = depth[v[inside], u[inside]]
    valid = inside & np.isfinite(measured) & (measured > 0.0)
    return valid & (z < measured - margin)


@dataclass(frozen=True, eq=False)
class DepthView:
    """One look: its ``depth`` image (H, W, metres along the optical axis; 0 or NaN where
    unknown), the camera's ``intrinsics`` and its pose ``T_map_camera`` (4x4, optical frame ->
    ``map``). What a look says about free space: where its camera saw past a point."""

    depth: np.ndarray
    intrinsics: CameraIntrinsics
    T_map_camera: np.ndarray

    def __post_init__(self) -> None:
        depth = np.asarray(self.depth)
        k = self.intrinsics
        if depth.ndim != 2 or depth.shape != (k.height, k.width) or not np.issubdtype(depth.dtype, np.number):
            raise InvalidInputError(f"a depth view's image is {depth.shape}, its intrinsics say "
                                    f"{(k.height, k.width)} (height, width)")
        T = np.asarray(self.T_map_camera, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise InvalidInputError("a depth view's T_map_camera must be a finite 4x4 matrix")
        object.__setattr__(self, "depth", depth)
        object.__setattr__(self, "T_map_camera", T)


def seen_past(points: np.ndarray, views: Sequence[DepthView], margin: float = CARVE_MARGIN) -> np.ndarray:
    """(N,) bool: which ``points`` (N, 3, map) some camera of ``views`` saw past by more than
    ``margin`` (:func:`seen_through`): free space, as far as the looks know."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    seen = np.zeros(len(pts), dtype=bool)
    for view in views:
        todo = ~seen
        if not todo.any():
            break
        seen[todo] = seen_through(pts[todo], view.depth, view.intrinsics, view.T_map_camera, margin)
    return seen


def fuse_looks(old: np.ndarray, new: np.ndarray, depth: np.ndarray, intrinsics: CameraIntrinsics,
               T_map_camera: np.ndarray, margin: float = CARVE_MARGIN) -> tuple[np.ndarray, int]:
    """The new look's points ``new`` (M, 3) with the points of ``old`` (N, 3) it does not see
    past (see the module); map frame. Returns the fused cloud and how many old points went."""
    old = np.asarray(old, dtype=float).reshape(-1, 3)
    gone = seen_through(old, depth, intrinsics, T_map_camera, margin)
    return np.concatenate([old[~gone], np.asarray(new, dtype=float).reshape(-1, 3)]), int(gone.sum())

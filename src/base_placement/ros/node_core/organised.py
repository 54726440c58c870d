"""A look (:class:`~base_placement.core.carving.DepthView`) from an organised point cloud: its
depth image, and the pinhole intrinsics its pixels were made with.

A depth camera's driver publishes its cloud organised (``height`` rows of ``width`` points, one a
pixel, NaN where there was no return) in the camera's optical frame (x right, y down, z forward):
point (v, u) lies on pixel (u, v)'s ray, ``u = fx x / z + cx`` and ``v = fy y / z + cy``. Those
two lines are fitted to the valid points by least squares; when they hold to within
``max_residual`` pixels the cloud is a pinhole camera's, and its depth image (z, 0 where invalid)
and intrinsics, with the cloud's frame's pose in the map, are the look the carving rule and the
planner's free-space evidence need (:mod:`base_placement.core.carving`). A cloud that is not
organised, not in an optical frame, or resampled (registered to another camera, filtered into an
unorganised cloud) gives None. No camera_info topic is needed.

The fit is made from sums over the image's rows and columns (no per-point index arrays, no
general least-squares solver): a few milliseconds for a 640 x 480 cloud, once per cloud message
(the nodes keep it with the converted cloud, :class:`~base_placement.ros.node_core.planning.KeptCloud`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from base_placement.core.camera import CameraIntrinsics
from base_placement.core.carving import DepthView
from base_placement.core.errors import BasePlacementError

#: A cloud's pixels are a pinhole camera's when the fitted rays miss them by less than this (px).
MAX_RESIDUAL_PX = 0.25
#: Fewest valid points a fit is made from.
MIN_POINTS = 100


def _fit_axis(ratio_sums: np.ndarray, ratio_sq: float, counts: np.ndarray, n: int
              ) -> tuple[float, float, float] | None:
    """``(f, c, rms)`` of ``pixel = f ratio + c`` by least squares over ``n`` valid points, from
    the sums of the ratios per pixel index (``ratio_sums``, one per row or column), of their
    squares (``ratio_sq``) and the valid points per index (``counts``); None if degenerate (all
    the ratios alike)."""
    p = np.arange(len(counts), dtype=np.float64)
    s_r, s_p = float(ratio_sums.sum()), float(counts @ p)
    s_rr = ratio_sq - s_r * s_r / n  # the centred sums of squares and products
    s_rp = float(ratio_sums @ p) - s_r * s_p / n
    s_pp = float(counts @ (p * p)) - s_p * s_p / n
    if not (np.isfinite(s_rr) and np.isfinite(s_rp)) or s_rr <= 1e-12 * n:
        return None
    f = s_rp / s_rr
    c = (s_p - f * s_r) / n
    sse = max(s_pp - f * s_rp, 0.0)
    return f, c, float(np.sqrt(sse / n))


def depth_view(points: np.ndarray, T_map_camera: np.ndarray, max_residual: float = MAX_RESIDUAL_PX,
               min_points: int = MIN_POINTS) -> DepthView | None:
    """The look (:class:`~base_placement.core.carving.DepthView`) of an organised cloud ``points``
    (H, W, 3) in its own frame, whose pose in the map is ``T_map_camera`` (4x4, cloud frame ->
    map; see the module), or None when it is not a pinhole camera's (one row, too few valid
    points, rays that do not fit)."""
    pts = np.asarray(points)
    if pts.ndim != 3 or pts.shape[2] != 3 or pts.shape[0] < 2 or pts.shape[1] < 2:
        return None
    if not np.issubdtype(pts.dtype, np.floating):
        pts = pts.astype(np.float64)
    x, y, z = pts[..., 0], pts[..., 1], pts[..., 2]
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        ok = (z > 1e-6) & np.isfinite(z) & np.isfinite(x) & np.isfinite(y)
        n = int(np.count_nonzero(ok))
        if n < min_points:
            return None
        zs = np.where(ok, z, 1.0)
        rx = np.where(ok, x / zs, 0.0).astype(np.float64, copy=False)
        ry = np.where(ok, y / zs, 0.0).astype(np.float64, copy=False)
        fit_u = _fit_axis(rx.sum(axis=0), float(np.vdot(rx, rx)), ok.sum(axis=0).astype(np.float64), n)
        fit_v = _fit_axis(ry.sum(axis=1), float(np.vdot(ry, ry)), ok.sum(axis=1).astype(np.float64), n)
    if fit_u is None or fit_v is None:
        return None
    (fx, cx, rms_u), (fy, cy, rms_v) = fit_u, fit_v
    if not (fx > 0.0 and fy > 0.0 and max(rms_u, rms_v) <= max_residual):
        return None
    h, w = z.shape
    return DepthView(np.where(ok, z, 0.0).astype(np.float64, copy=False), CameraIntrinsics(w, h, fx, fy, cx, cy),
                     T_map_camera)


def cloud_view(msg: Any, T_map_cloud: np.ndarray) -> DepthView | None:
    """The look of a ``sensor_msgs/PointCloud2`` ``msg`` whose frame is at ``T_map_cloud`` (4x4)
    in the map (:func:`depth_view` on its points as ``height`` x ``width``), or None when it is
    not organised (one row), not a pinhole camera's or cannot be read."""
    from base_placement.ros.convert import cloud_xyz_view

    height, width = int(getattr(msg, "height", 1) or 1), int(getattr(msg, "width", 0) or 0)
    if height < 2 or width < 2:
        return None
    try:
        points = cloud_xyz_view(msg)
        if len(points) != height * width:
            return None
        return depth_view(points.reshape(height, width, 3), T_map_cloud)
    except (BasePlacementError, ValueError):
        return None

"""A depth image from an organised point cloud, and the pinhole intrinsics its pixels were made with.

A depth camera's driver publishes its cloud organised (``height`` rows of ``width`` points, one a
pixel, NaN where there was no return) in the camera's optical frame (x right, y down, z forward):
point (v, u) lies on pixel (u, v)'s ray, ``u = fx x / z + cx`` and ``v = fy y / z + cy``. Those
two lines are fitted to the valid points by least squares; when they hold to within
``max_residual`` pixels the cloud is a pinhole camera's, and its depth image (z, 0 where invalid)
and intrinsics are what the carving rule (:mod:`base_placement.core.carving`) needs. A cloud
that is not organised, not in an optical frame, or resampled (registered to another camera,
filtered into an unorganised cloud) gives None. No camera_info topic is needed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from base_placement.core.camera import CameraIntrinsics

#: A cloud's pixels are a pinhole camera's when the fitted rays miss them by less than this (px).
MAX_RESIDUAL_PX = 0.25
#: Fewest valid points a fit is made from.
MIN_POINTS = 100


@dataclass(frozen=True)
class DepthView:
    """A depth image (H, W; metres along the optical axis, 0 where unknown) and its intrinsics."""

    depth: np.ndarray
    intrinsics: CameraIntrinsics


def _fit_axis(ratio: np.ndarray, pixel: np.ndarray) -> tuple[float, float, float] | None:
    """``(f, c, rms)`` of ``pixel = f ratio + c`` by least squares; None if degenerate."""
    A = np.column_stack([ratio, np.ones_like(ratio)])
    sol, _, rank, _ = np.linalg.lstsq(A, pixel, rcond=None)
    if rank < 2:
        return None
    rms = float(np.sqrt(np.mean((A @ sol - pixel) ** 2)))
    return float(sol[0]), float(sol[1]), rms


def depth_view(points: np.ndarray, max_residual: float = MAX_RESIDUAL_PX,
               min_points: int = MIN_POINTS) -> DepthView | None:
    """The :class:`DepthView` of an organised cloud ``points`` (H, W, 3) in its own frame (see the
    module), or None when it is not a pinhole camera's (one row, too few valid points, rays that
    do not fit)."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 3 or pts.shape[2] != 3 or pts.shape[0] < 2 or pts.shape[1] < 2:
        return None
    z = pts[..., 2]
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(pts).all(axis=-1) & (z > 1e-6)
    if int(ok.sum()) < min_points:
        return None
    v, u = np.nonzero(ok)
    zs = z[ok]
    fit_u = _fit_axis(pts[..., 0][ok] / zs, u.astype(np.float64))
    fit_v = _fit_axis(pts[..., 1][ok] / zs, v.astype(np.float64))
    if fit_u is None or fit_v is None:
        return None
    (fx, cx, rms_u), (fy, cy, rms_v) = fit_u, fit_v
    if fx <= 0.0 or fy <= 0.0 or max(rms_u, rms_v) > max_residual:
        return None
    h, w = z.shape
    return DepthView(np.where(ok, z, 0.0), CameraIntrinsics(w, h, fx, fy, cx, cy))

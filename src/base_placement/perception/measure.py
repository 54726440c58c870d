"""Measuring one object from its pixels: footprint centre, width across the line of sight, height.

A camera sees only the front of an object, so the centroid of its visible points lies in front of
its centre. Working in a horizontal frame aligned with the line of sight (``s`` along it from the
camera, ``t`` across it):

* width: the object's extent in ``t``, measured on every image row (left-most to right-most
  pixel, plus one pixel's footprint) and taken as a high quantile over rows, so noisy rows and
  the narrower chords of a round top do not decide it;
* height: the highest pixel above the plane in every image column, the median over columns;
* footprint centre: ``t`` at the middle of the row extents; along the line of sight, the near
  side of the object (the median ``s`` of each column's side-wall pixels, a low quantile over
  columns, which is the front face of a box, the nearest line of a cylinder, the front edge of a
  rotated box) plus half the width: exact for round and square footprints at any yaw. When the
  camera looks down steeply enough to see the top face (line of sight more than
  ``TOP_VIEW_DEG`` below horizontal), the top face's far edge closes the footprint instead.

Map frame, metres. Vectorised over pixels (grouped by image row or column).
"""

from __future__ import annotations

import math

import numpy as np

from base_placement.core.camera import PinholeCamera
from base_placement.perception.types import SupportPlane

TOP_VIEW_DEG = 25.0


def _group_reduce(keys: np.ndarray, values: np.ndarray, min_count: int
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per distinct key (with at least ``min_count`` members): (min, max, count) of values."""
    order = np.argsort(keys, kind="stable")
    k, v = keys[order], values[order]
    _, start, count = np.unique(k, return_index=True, return_counts=True)
    lo = np.minimum.reduceat(v, start)
    hi = np.maximum.reduceat(v, start)
    keep = count >= min_count
    return lo[keep], hi[keep], count[keep]


def _group_median(keys: np.ndarray, values: np.ndarray, min_count: int) -> np.ndarray:
    """Median of ``values`` per distinct key with at least ``min_count`` members."""
    order = np.lexsort((values, keys))
    k, v = keys[order], values[order]
    _, start, count = np.unique(k, return_index=True, return_counts=True)
    keep = count >= min_count
    start, count = start[keep], count[keep]
    lo = v[start + (count - 1) // 2]
    hi = v[start + count // 2]
    return 0.5 * (lo + hi)


def measure_object(points: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                   camera: PinholeCamera, plane: SupportPlane) -> tuple[np.ndarray, float, float]:
    """``(position (3,), width, height)`` of an object from its map-frame ``points`` (N, 3) and
    their pixel ``rows``/``cols`` (N,), standing on ``plane`` (see the module docstring)."""
    h = plane.heights(points)
    eye = camera.position
    xy = points[:, :2]
    view = np.median(xy, axis=0) - eye[:2]
    dist = float(np.linalg.norm(view))
    view = view / dist if dist > 1e-9 else np.array([1.0, 0.0])
    lateral = np.array([-view[1], view[0]])
    s = (xy - eye[:2]) @ view
    t = (xy - eye[:2]) @ lateral
    pixel = float(np.median(s)) / camera.intrinsics.fx  # one pixel's footprint at the object

    # height: the top of every column, median over columns
    _, col_top, _ = _group_reduce(cols, h, 1)
    height = float(np.median(col_top))

    # width and lateral centre from the extent of every row
    t_lo, t_hi, _ = _group_reduce(rows, t, 2)
    if len(t_lo) == 0:
        t_lo, t_hi = np.array([t.min()]), np.array([t.max()])
    width = float(np.quantile(t_hi - t_lo, 0.75)) + pixel
    t_centre = float(np.median(0.5 * (t_lo + t_hi)))

    # along the line of sight: the near side (side-wall pixels), plus half the width
    side = (h >= 0.15 * height) & (h <= 0.85 * height)
    if side.sum() < 3:
        side = np.ones(len(h), dtype=bool)
    near_cols = _group_median(cols[side], s[side], 1)
    near = float(np.quantile(near_cols, 0.1))
    s_centre = near + 0.5 * width
    top = h >= height - max(0.01, 3.0 * plane.sigma)
    elevation = math.degrees(math.atan2(eye[2] - (plane.height + height), max(near, 1e-6)))
    if elevation > TOP_VIEW_DEG and top.sum() >= 10:
        far = float(np.quantile(s[top], 0.95))
        if far - near > 0.5 * width:
            s_centre = 0.5 * (near + far)
    centre_xy = eye[:2] + s_centre * view + t_centre * lateral
    n = plane.normal
    z_plane = -(plane.offset + centre_xy @ n[:2]) / n[2]
    return np.array([centre_xy[0], centre_xy[1], z_plane + 0.5 * height]), width, height

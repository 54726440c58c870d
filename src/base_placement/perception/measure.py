"""Measuring one object from its pixels: footprint centre, width across the line of sight, height.

A camera sees only the front of an object, so the centroid of its visible points lies in front of
its centre. Working in a horizontal frame aligned with the line of sight (``s`` along it from the
camera, ``t`` across it):

* width: the object's extent in ``t``, measured on every image row (left-most to right-most
  pixel, plus one pixel's footprint, plus half of any hole of missing depth just beyond either
  end, as sensors lose pixels at depth edges) and taken as a high quantile over rows, so noisy rows and
  the narrower chords of a round top do not decide it;
* height: the highest pixel above the plane in every image column, the median over columns;
* footprint centre: ``t`` at the middle of the row extents; along the line of sight, the near
  side of the object (the nearest point of the profile of per-column median ``s`` of the
  side-wall pixels, averaged over ``NEAR_BAND`` of the columns: the front face of a box, the
  nearest line of a cylinder, the front edge of a rotated box) plus half the width: within a few
  millimetres for round and square footprints at any yaw. When the
  camera looks down steeply enough to see the whole top face (line of sight more than
  ``TOP_VIEW_DEG`` below horizontal), the median of the top face's pixels is the centre instead
  (unbiased under depth noise, unlike the face's far edge).

Map frame, metres. Vectorised over pixels (grouped by image row or column).
"""

from __future__ import annotations

import math

import numpy as np

from base_placement.core.camera import PinholeCamera
from base_placement.perception.types import SupportPlane

TOP_VIEW_DEG = 25.0
NEAR_BAND = 0.2
#: Holes at a silhouette longer than this (pixels) are not taken as hiding the edge.
MAX_EDGE_HOLE = 2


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


def _row_ends(rows: np.ndarray, cols: np.ndarray, min_count: int = 2
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per image row with at least ``min_count`` pixels: (row, first column, last column), in the
    order of :func:`_group_reduce` over rows."""
    c_lo, c_hi, _ = _group_reduce(rows, cols, min_count)
    uniq, count = np.unique(rows, return_counts=True)
    return uniq[count >= min_count], c_lo, c_hi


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


def _hole_run(valid: np.ndarray, rows: np.ndarray, cols: np.ndarray, step: int) -> np.ndarray:
    """Per (row, col): how many pixels (0..MAX_EDGE_HOLE) next to it, going ``step`` (+1 or -1)
    along the row, have no depth (a hole at the silhouette, which hides where the edge is)."""
    h, w = valid.shape
    run = np.zeros(len(rows))
    open_ = np.ones(len(rows), dtype=bool)
    for k in range(1, MAX_EDGE_HOLE + 1):  # a loop over a few pixels, vectorised over rows
        c = cols + step * k
        inside = (c >= 0) & (c < w)
        hole = inside & ~valid[rows, np.clip(c, 0, w - 1)]
        open_ &= hole
        run += open_
    return run


def _near_side(cols: np.ndarray, s: np.ndarray, t: np.ndarray) -> float:
    """The near side's distance along the line of sight: the per-column median ``s`` (robust to
    depth noise), averaged over neighbouring columns spanning ``NEAR_BAND`` of the object (so
    the minimum is not a noise extreme), and the minimum of that profile."""
    med_s = _group_median(cols, s, 1)
    med_t = _group_median(cols, t, 1)
    order = np.argsort(med_t)
    profile = med_s[order]
    k = max(1, int(round(NEAR_BAND * len(profile))))
    if k > 1:
        profile = np.convolve(profile, np.ones(k) / k, mode="valid")
    return float(profile.min())


def measure_object(points: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                   camera: PinholeCamera, plane: SupportPlane,
                   valid: np.ndarray | None = None) -> tuple[np.ndarray, float, float]:
    """``(position (3,), width, height)`` of an object from its map-frame ``points`` (N, 3) and
    their pixel ``rows``/``cols`` (N,), standing on ``plane`` (see the module docstring).
    ``valid`` (H, W) marks the pixels with depth: where a row's end borders a hole, the true
    edge lies somewhere in the hole, and half of it is added."""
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
    extra = np.ones(len(t_lo))  # the two half pixels beyond the end pixels' centres
    if len(t_lo) == 0:
        t_lo, t_hi, extra = np.array([t.min()]), np.array([t.max()]), np.ones(1)
    elif valid is not None:
        r, c_lo, c_hi = _row_ends(rows, cols)
        extra = 1.0 + 0.5 * (_hole_run(valid, r, c_lo, -1) + _hole_run(valid, r, c_hi, +1))
    width = float(np.quantile(t_hi - t_lo + extra * pixel, 0.75))
    t_centre = float(np.median(0.5 * (t_lo + t_hi)))

    # along the line of sight: the near side (side-wall pixels), plus half the width
    side = (h >= 0.15 * height) & (h <= 0.85 * height)
    if side.sum() < 3:
        side = np.ones(len(h), dtype=bool)
    near = _near_side(cols[side], s[side], t[side])
    s_centre = near + 0.5 * width
    top = h >= height - max(0.01, 3.0 * plane.sigma)
    elevation = math.degrees(math.atan2(eye[2] - (plane.height + height), max(near, 1e-6)))
    if elevation > TOP_VIEW_DEG and top.sum() >= 10:
        s_centre = float(np.median(s[top]))  # the top face, seen whole, is centred on the footprint
    centre_xy = eye[:2] + s_centre * view + t_centre * lateral
    n = plane.normal
    z_plane = -(plane.offset + centre_xy @ n[:2]) / n[2]
    return np.array([centre_xy[0], centre_xy[1], z_plane + 0.5 * height]), width, height

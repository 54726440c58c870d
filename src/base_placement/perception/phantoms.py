"""Telling an object from a phantom: the rules a part standing above the plane must pass.

Real depth sensors put things on a table that are not there: flying pixels mixed from an edge and
the surface behind it, curtains of such pixels a pixel or two wide at silhouettes, patches of the
table itself lifted a centimetre or two by the sensor's own distortion (a Kinect's depth bends at
the image corners), specks of noise. A part is an object only when it passes all of these:

1. **Not flying** (:func:`flying_pixels`): a pixel that has, within ``FLY_WINDOW`` x ``FLY_WINDOW``
   pixels, both a nearer and a farther neighbour by more than ``max(FLY_ABS_M, FLY_REL x range)``
   and does not continue the surface on either side of it belongs to neither surface; such
   pixels are not measured, and a part made mostly of them is not an object (less than
   ``SOLID_SHARE`` of it, or fewer than 10 pixels, remain).
2. **Not a sliver** (:func:`is_sliver`): a part no wider than ``SLIVER_PX`` pixels anywhere (a
   3 x 3 erosion of its mask leaves less than ``SLIVER_CORE`` of it) is a curtain of bad depth
   at an edge, not a thing (a 2 cm marker is 5 px wide even 2 m from a 525 px camera).
3. **Not seen edge-on** (:func:`edge_on_share`): most of its pixels (``EDGE_ON_SHARE``) lie
   on a surface seen more edge-on than ``EDGE_ON_DEG`` (the angle between the surface's normal,
   from the depth of each pixel's neighbours, and the line of sight). No sensor returns depth
   from a surface that turned away (structured light loses its pattern, stereo its match), but
   the mixed and mismatched pixels at a depth edge lie along the lines of sight between the two
   surfaces, in a ramp that changes depth evenly enough to pass the flying test: a curtain, not
   a thing (``edgeon``).
4. **Tall enough**: its measured height (the same one it is reported with) is at least
   ``min_object_height`` and at least ``clearance_sigmas`` times the *local* noise of the
   surface around it (the robust spread of the plane's pixels within ``RING_M`` of it).
5. **Not a smear**: at least half of its pixels stand ``min_object_height / 2`` above the plane
   (a smear of the surface beside a depth hole rises to a few pixels at the hole's rim).
6. **A real vertical extent** (:func:`vertical_extent`): somewhere it rises from the surface
   steeply: a top-view cell of the part (``CELL_M``) stands higher above the surface pixels
   nearest it than ``STEEP`` times its distance to them (steeper than 63 degrees), and that
   rise reaches ``min_object_height / 2``. A side face, or a top face's silhouette beside the table,
   does this; a patch of the surface bent up by the sensor rises over a distance many times its
   height and, however large, is not an object. The rule applies to parts lower than
   ``FLAT_MAX_M`` (a sensor bends a surface by a few centimetres, not by a hand's breadth) with
   the surface around them (at least ``OPEN_SHARE`` of their image border, :func:`bordered_by`):
   of a part hidden behind a nearer object, the surface it stands on may not be seen at all.
7. **On the surface** (:func:`on_surface`): its footprint's centre lies within half its narrow
   side plus ``ON_SURFACE_M`` of the plane's footprint (the convex hull of the surface seen: an
   object at the table's edge hides the table behind it): a thing beyond the table's far edge
   (a plant beside the desk) does not stand on it.

The rules run in this order and ``Detections.rejected`` counts the parts each one dropped
(``small``: under ``min_pixels`` before any; ``flying``, ``sliver``, ``edgeon``, ``cut`` (reaching the top of
the height window: a wall, a person), ``low``, ``noise``, ``smear``, ``flat``, ``off``).

Pixels as flat indices into a row-major (H, W) image; map frame, metres.
"""

from __future__ import annotations

import numpy as np

from base_placement.perception.columns import col_max, col_min, row_norms
from base_placement.perception.robust import mad_sigma

FLY_WINDOW = 5
FLY_ABS_M = 0.01
FLY_REL = 0.02
SOLID_SHARE = 0.5
SLIVER_PX = 2
SLIVER_CORE = 0.1
RING_M = 0.05
CELL_M = 0.01
ON_SURFACE_M = 0.02
OPEN_SHARE = 0.5
FLAT_MAX_M = 0.06
STEEP = 2.0
EDGE_ON_DEG = 82.0
EDGE_ON_SHARE = 0.5
EDGE_ON_SAMPLE = 500


def flying_pixels(depth: np.ndarray) -> np.ndarray:
    """(H, W) bool: valid pixels (depth > 0, metres) with both a nearer and a farther valid
    neighbour, within the ``FLY_WINDOW`` window, by more than ``jump = max(FLY_ABS_M, FLY_REL x
    depth)``, unless the pixel continues the surface on one side of it (in a row or a column,
    within jump / 2 of the linear extrapolation of its two neighbours on that side, along the
    image axis in which depth changes most): a surface seen at a grazing angle changes depth
    steeply but evenly, a mixed pixel does not."""
    import cv2

    valid = depth > 0
    kernel = np.ones((FLY_WINDOW, FLY_WINDOW), np.uint8)
    z32 = depth.astype(np.float32)
    near = cv2.erode(np.where(valid, z32, np.float32(np.inf)), kernel, borderType=cv2.BORDER_REPLICATE)
    far = cv2.dilate(np.where(valid, z32, np.float32(-np.inf)), kernel, borderType=cv2.BORDER_REPLICATE)
    jump = np.maximum(FLY_ABS_M, FLY_REL * depth)
    flying = valid & (depth - near > jump) & (far - depth > jump)
    if not flying.any():
        return flying
    # the continuation test, only at the (few) candidates: their neighbours up to two pixels away
    v, u = np.nonzero(flying)
    z = np.where(valid, depth, np.nan)
    zc = z[v, u]
    half_jump = 0.5 * jump[v, u]
    smooth, steep = [], []
    with np.errstate(invalid="ignore"):
        for axis in (0, 1):
            step = ((1, 0), (0, 1))[axis]
            at = {k: _at(z, v + k * step[0], u + k * step[1]) for k in (-2, -1, 1, 2)}
            steep.append(np.fmax(np.abs(zc - at[1]), np.abs(zc - at[-1])))
            smooth.append((np.abs(zc - (2.0 * at[1] - at[2])) < half_jump)
                          | (np.abs(zc - (2.0 * at[-1] - at[-2])) < half_jump))
    # judged along the image axis in which the depth changes most (across an edge, not along it)
    along_rows = np.nan_to_num(steep[0]) >= np.nan_to_num(steep[1])
    flying[v, u] = ~np.where(along_rows, smooth[0], smooth[1])
    return flying


def _at(z: np.ndarray, v: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``z[v, u]`` (NaN where (v, u) lies off the image)."""
    h, w = z.shape
    inside = (v >= 0) & (v < h) & (u >= 0) & (u < w)
    return np.where(inside, z[np.clip(v, 0, h - 1), np.clip(u, 0, w - 1)], np.nan)


def is_sliver(rows: np.ndarray, cols: np.ndarray) -> bool:
    """Whether the part with pixels (``rows``, ``cols``) is nowhere wider than ``SLIVER_PX``
    pixels: once its one-pixel holes (dropouts) are closed, a 3 x 3 erosion of its mask keeps
    less than ``SLIVER_CORE`` of it."""
    import cv2

    r0, c0 = rows.min(), cols.min()
    mask = np.zeros((rows.max() - r0 + 5, cols.max() - c0 + 5), dtype=np.uint8)
    mask[rows - r0 + 2, cols - c0 + 2] = 1
    square = np.ones((3, 3), np.uint8)
    mask |= cv2.morphologyEx(mask, cv2.MORPH_CLOSE, square)
    core = cv2.erode(mask, square, iterations=SLIVER_PX // 2, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    return bool(np.count_nonzero(core) < SLIVER_CORE * len(rows))


def edge_on_share(depth: np.ndarray, rows: np.ndarray, cols: np.ndarray, intrinsics) -> float:
    """Share of the part's pixels (``rows``, ``cols``) of the depth image ``depth`` (H, W, metres,
    0 = invalid) whose surface is seen more edge-on than ``EDGE_ON_DEG``, among those with a valid
    neighbour in a row and in a column. The normal at a pixel is the cross product of the steps
    to its neighbours in the camera frame (``intrinsics``: ``fx fy cx cy``), taken on each image
    axis to the side where depth changes less (at a silhouette, the object's side, not the
    background's); the angle is the normal's to the pixel's line of sight. Of a large part,
    every k-th pixel (at most ``EDGE_ON_SAMPLE``) is looked at."""
    h, w = depth.shape
    step = max(1, -(-len(rows) // EDGE_ON_SAMPLE))
    rows, cols = rows[::step], cols[::step]
    z = depth[rows, cols]
    fx, fy, cx, cy = intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy
    p = np.stack([(cols - cx) * z / fx, (rows - cy) * z / fy, z], axis=1)
    steps = []
    for dv, du in ((0, 1), (1, 0)):  # along a row, then along a column
        best, step_z, sign = np.full(len(z), np.inf), np.zeros(len(z)), np.zeros(len(z))
        for s in (1, -1):
            v, u = rows + s * dv, cols + s * du
            inside = (v >= 0) & (v < h) & (u >= 0) & (u < w)
            zn = np.where(inside, depth[np.clip(v, 0, h - 1), np.clip(u, 0, w - 1)], 0.0)
            gap = np.where(zn > 0, np.abs(zn - z), np.inf)
            better = gap < best
            best = np.where(better, gap, best)
            step_z = np.where(better, zn, step_z)
            sign = np.where(better, s, sign)
        q = np.stack([(cols + sign * du - cx) * step_z / fx, (rows + sign * dv - cy) * step_z / fy, step_z], axis=1)
        steps.append(((q - p) * sign[:, None], np.isfinite(best)))
    (a, ok_a), (b, ok_b) = steps
    ok = ok_a & ok_b
    if not ok.any():
        return 0.0
    n = np.cross(a[ok], b[ok])
    cos = np.abs(np.einsum("ij,ij->i", n, p[ok])) / np.maximum(row_norms(n) * row_norms(p[ok]), 1e-12)
    return float(np.count_nonzero(cos < np.cos(np.radians(EDGE_ON_DEG))) / len(cos))


def local_sigma(surface_h: np.ndarray) -> float:
    """Robust spread (m) of the surface pixels' heights about the plane (1.4826 x MAD); 0 for
    fewer than 10."""
    if len(surface_h) < 10:
        return 0.0
    return mad_sigma(surface_h)


def bordered_by(rows: np.ndarray, cols: np.ndarray, surface: np.ndarray) -> float:
    """Share of the part's one-pixel outer border (inside the image) that is ``surface`` (H, W)
    bool: 1 for a part with the surface all round it, less where a nearer object hides it or
    depth is missing."""
    h, w = surface.shape
    r0, r1 = max(0, rows.min() - 1), min(h, rows.max() + 2)
    c0, c1 = max(0, cols.min() - 1), min(w, cols.max() + 2)
    import cv2

    mask = np.zeros((r1 - r0, c1 - c0), dtype=np.uint8)
    mask[rows - r0, cols - c0] = 1
    border = cv2.dilate(mask, np.ones((3, 3), np.uint8)).astype(bool) & ~mask.astype(bool)
    n = int(border.sum())
    return float((border & surface[r0:r1, c0:c1]).sum() / n) if n else 0.0


def on_surface(footprint, plane) -> bool:
    """Whether an object's ``footprint`` (:class:`~.footprint.Footprint`) stands on ``plane``:
    its centre within half its narrow side plus ``ON_SURFACE_M`` of the plane's footprint."""
    margin = ON_SURFACE_M + 0.5 * footprint.width
    return bool(plane.contains_xy(footprint.centre, margin=margin)[0])


def _rise_and_distance(centre: np.ndarray, height: np.ndarray, surface_xy: np.ndarray,
                       surface_h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each top-view cell (``centre`` (N, 2), median ``height`` (N,)): its rise above the
    surface pixel nearest it and its distance (m) to that pixel. The surface pixels are binned
    into a raster of ``CELL_M / 2`` (median height per bin), and OpenCV's distance transform with
    labels gives every raster cell its nearest surface bin."""
    import cv2

    res = 0.5 * CELL_M
    lo = np.minimum(col_min(surface_xy), col_min(centre)) - res
    hi = np.maximum(col_max(surface_xy), col_max(centre)) + res
    shape = tuple(int(v) for v in np.ceil((hi - lo) / res)[::-1] + 1)  # (rows = y, cols = x)
    sij = np.floor((surface_xy - lo) / res).astype(np.int64)
    key = sij[:, 1] * shape[1] + sij[:, 0]
    order = np.lexsort((surface_h, key))
    k = key[order]
    start = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    count = np.diff(np.r_[start, len(k)])
    bin_h = surface_h[order][start + (count - 1) // 2]
    free = np.ones(shape, dtype=np.uint8)
    free.flat[k[start]] = 0
    dist, labels = cv2.distanceTransformWithLabels(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE,
                                                   labelType=cv2.DIST_LABEL_PIXEL)
    # label of each surface bin (the distance transform numbers the zero pixels in raster order)
    label_h = np.zeros(int(labels.max()) + 1)
    label_h[labels.flat[k[start]]] = bin_h
    cij = np.floor((centre - lo) / res).astype(np.int64)
    flat = cij[:, 1] * shape[1] + cij[:, 0]
    return height - label_h[labels.flat[flat]], dist.flat[flat].astype(np.float64) * res


def vertical_extent(xy: np.ndarray, h: np.ndarray, surface_xy: np.ndarray, surface_h: np.ndarray) -> float:
    """How high (m) the part rises steeply from the surface: the greatest rise of its top-view
    cells (``CELL_M``, at least 3 points; the median height of each cell's points, over the
    surface nearest it: the ``surface_xy`` (M, 2) pixels around it, at heights ``surface_h``,
    binned to ``CELL_M / 2``) that exceeds ``STEEP`` times the cell's distance to that surface.
    With no surface pixels around, its height."""
    if len(surface_xy) == 0:
        return float(h.max())
    key = np.floor(xy / CELL_M).astype(np.int64)
    key = (key[:, 0] - key[:, 0].min()) * (int(key[:, 1].max() - key[:, 1].min()) + 1) + key[:, 1] - key[:, 1].min()
    _, cell, count = np.unique(key, return_inverse=True, return_counts=True)
    cell = cell.reshape(-1)
    order = np.lexsort((h, cell))
    start = np.r_[0, np.cumsum(count)[:-1]]
    med = h[order][start + (count - 1) // 2]
    centre = np.column_stack([np.bincount(cell, xy[:, 0]) / count, np.bincount(cell, xy[:, 1]) / count])
    rise, dist = _rise_and_distance(centre, med, surface_xy, surface_h)
    steep = (rise > STEEP * dist) & (count >= 3)
    return float(rise[steep].max()) if steep.any() else 0.0

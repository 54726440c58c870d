"""Telling an object from a phantom: the rules a part standing above the plane must pass.

Real depth sensors put things on a table that are not there: flying pixels mixed from an edge and
the surface behind it, curtains of such pixels a pixel or two wide at silhouettes, patches of the
table itself lifted a centimetre or two by the sensor's own distortion (a Kinect's depth bends at
the image corners), specks of noise. A part is an object only when it passes all of these:

1. **Not flying** (:func:`flying_pixels`): a pixel that has, within ``FLY_WINDOW`` x ``FLY_WINDOW``
   pixels, both a nearer and a farther neighbour by more than ``max(FLY_ABS_M, FLY_REL x range)``
   belongs to neither surface; such pixels are not measured, and a part made mostly of them is
   not an object (fewer than ``min_pixels`` remain).
2. **Not a sliver** (:func:`is_sliver`): a part no wider than ``SLIVER_PX`` pixels anywhere (a
   3 x 3 erosion of its mask leaves less than ``SLIVER_CORE`` of it) is a curtain of bad depth
   at an edge, not a thing (a 2 cm marker is 5 px wide even 2 m from a 525 px camera).
3. **Tall enough**: its measured height (the same one it is reported with) is at least
   ``min_object_height`` and at least ``clearance_sigmas`` times the *local* noise of the
   surface around it (the robust spread of the plane's pixels within ``RING_M`` of it).
4. **A real vertical extent** (:func:`vertical_extent`): somewhere it rises from the surface
   steeply: a top-view cell of the part (``CELL_M``) stands higher above the plane than its
   distance to the nearest surface pixel around it (steeper than 45 degrees), and that height
   reaches ``min_object_height``. A side face, or a top face's silhouette beside the table, does
   this; a patch of the surface bent up by the sensor rises over a distance many times its
   height and, however large, is not an object.

Pixels as flat indices into a row-major (H, W) image; map frame, metres.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

FLY_WINDOW = 5
FLY_ABS_M = 0.01
FLY_REL = 0.02
SLIVER_PX = 2
SLIVER_CORE = 0.1
RING_M = 0.05
CELL_M = 0.01


def flying_pixels(depth: np.ndarray) -> np.ndarray:
    """(H, W) bool: valid pixels (depth > 0, metres) with both a nearer and a farther valid
    neighbour, within the ``FLY_WINDOW`` window, by more than ``max(FLY_ABS_M, FLY_REL x depth)``."""
    valid = depth > 0
    near = ndimage.minimum_filter(np.where(valid, depth, np.inf), size=FLY_WINDOW, mode="nearest")
    far = ndimage.maximum_filter(np.where(valid, depth, -np.inf), size=FLY_WINDOW, mode="nearest")
    jump = np.maximum(FLY_ABS_M, FLY_REL * depth)
    return valid & (depth - near > jump) & (far - depth > jump)


def is_sliver(rows: np.ndarray, cols: np.ndarray) -> bool:
    """Whether the part with pixels (``rows``, ``cols``) is nowhere wider than ``SLIVER_PX``
    pixels (a 3 x 3 erosion of its mask keeps less than ``SLIVER_CORE`` of it)."""
    r0, c0 = rows.min(), cols.min()
    mask = np.zeros((rows.max() - r0 + 3, cols.max() - c0 + 3), dtype=bool)
    mask[rows - r0 + 1, cols - c0 + 1] = True
    core = ndimage.binary_erosion(mask, structure=np.ones((3, 3), bool), iterations=SLIVER_PX // 2)
    return bool(core.sum() < SLIVER_CORE * len(rows))


def surface_around(xy: np.ndarray, surface_xy: np.ndarray, surface_tree: cKDTree | None,
                   surface_h: np.ndarray) -> np.ndarray:
    """Indices into the surface pixels (``surface_xy`` (M, 2), heights ``surface_h``) that lie
    within ``RING_M`` of the part's top view ``xy`` (N, 2) (its bounding box grown by ``RING_M``)."""
    if surface_tree is None or len(surface_xy) == 0:
        return np.zeros(0, dtype=np.int64)
    lo, hi = xy.min(axis=0) - RING_M, xy.max(axis=0) + RING_M
    centre, radius = 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))
    idx = np.asarray(surface_tree.query_ball_point(centre, radius), dtype=np.int64)
    if len(idx) == 0:
        return idx
    p = surface_xy[idx]
    return idx[np.all((p >= lo) & (p <= hi), axis=1)]


def local_sigma(surface_h: np.ndarray) -> float:
    """Robust spread (m) of the surface pixels' heights about the plane (1.4826 x MAD); 0 for
    fewer than 10."""
    if len(surface_h) < 10:
        return 0.0
    return 1.4826 * float(np.median(np.abs(surface_h - np.median(surface_h))))


def vertical_extent(xy: np.ndarray, h: np.ndarray, surface_xy: np.ndarray) -> float:
    """How high (m) the part rises steeply from the surface: the greatest height of its
    top-view cells (``CELL_M``; the median height of each cell's points) that exceeds the cell's
    distance to the nearest of the ``surface_xy`` (M, 2) pixels around it. With no surface
    pixels around (the part fills the view), its height."""
    if len(surface_xy) == 0:
        return float(h.max())
    key = np.floor(xy / CELL_M).astype(np.int64)
    _, cell, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    cell = cell.reshape(-1)
    order = np.lexsort((h, cell))
    start = np.r_[0, np.cumsum(count)[:-1]]
    med = h[order][start + (count - 1) // 2]
    centre = np.column_stack([np.bincount(cell, xy[:, 0]) / count, np.bincount(cell, xy[:, 1]) / count])
    dist, _ = cKDTree(surface_xy).query(centre)
    steep = med > dist
    return float(med[steep].max()) if steep.any() else 0.0

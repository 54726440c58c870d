"""Measuring one object from its seen points: footprint, centre, width across the line of sight,
depth along it, and height.

* **Footprint** (:mod:`.footprint`): an oriented rectangle or a circle fitted to the top view of
  the points (top face and side faces projected onto the plane) that stand at least
  ``FOOT_FLOOR_M`` (or ``FOOT_FLOOR_SHARE`` of the height) above the plane. Its centre is the object's
  centre; the camera's line of sight is the horizontal direction from the camera to it.
  When the top spans fewer than ``TOP_ROWS`` image rows (a low, far view: the far side of the
  outline is a few noisy pixels, or not seen at all), the footprint is taken as deep as it is
  wide, behind its near side (the side wall facing the camera, always seen), unless a fitted
  rectangle shows its depth (:func:`_from_near_side`), and the width is the silhouette's alone.
* **Width**: the extent across the line of sight of the footprint together with the seen points
  (their :func:`~.footprint.trimmed_range` across it, plus one pixel's footprint, plus half the
  holes of missing depth at the silhouette's ends: :func:`edge_holes`), so a handle sticking
  out of a round body counts, as it does for a gripper.
* **Depth**: the footprint's extent along the line of sight.
* **Height**: the top of the object above the plane: the median height of the points within
  ``max(TOP_BAND_M, TOP_BAND_SIGMAS x noise)`` of their ``TOP_QUANTILE`` height quantile (the
  band spans the top face's own spread under the depth noise, so its median is the face). A high quantile of the object's own
  points is not blind to a cap or a handle that covers few image columns, and the median of the
  band just below it is not moved by a few noisy pixels. (Flying pixels, mixed from an edge and
  the surface behind it, lie below that edge when the camera looks down, and are dropped before
  measuring anyway: :func:`~base_placement.perception.phantoms.flying_pixels`.)

Map frame, metres. Vectorised over points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from base_placement.core.camera import PinholeCamera
from base_placement.perception.columns import row_norms
from base_placement.perception.footprint import Footprint, fit_footprint, trimmed_range
from base_placement.perception.robust import median, quantile
from base_placement.perception.types import SupportPlane

TOP_QUANTILE = 0.995
TOP_BAND_M = 0.01
TOP_BAND_SIGMAS = 2.5
#: The footprint is fitted to the points at least this high (m), or this share of the height
#: when lower: the lowest centimetres hold the sensor's smear of the surface around the object.
FOOT_FLOOR_M = 0.02
FOOT_FLOOR_SHARE = 0.3
#: A top seen across fewer image rows than this is too thin to show the footprint's far side.
TOP_ROWS = 6.0
ASSUMED_DEPTH_M = 0.1
NEAR_BAND = 0.2
MAX_EDGE_HOLE = 2


@dataclass(frozen=True, eq=False)
class Measurement:
    """What :func:`measure_object` returns: ``position`` (3,) the footprint centre at mid-height,
    ``width`` across and ``depth`` along the line of sight, ``height`` of the top above the plane
    (metres) and the ``footprint``."""

    position: np.ndarray
    width: float
    depth: float
    height: float
    footprint: Footprint


def edge_holes(valid: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> float:
    """Pixels of missing depth (0..2 per side) just beyond the left and right ends of the
    object's image rows, the median over rows of their sum: sensors lose the pixels at a depth
    edge, so the silhouette is that much narrower than the object (``valid`` (H, W) marks the
    pixels with depth; ``rows``/``cols`` (N,) are the object's pixels)."""
    order = np.argsort(rows * valid.shape[1] + cols, kind="stable")  # by row, then column; often sorted already
    r, c = rows[order], cols[order]
    start = np.flatnonzero(np.r_[True, r[1:] != r[:-1]])
    end = np.r_[start[1:], len(r)] - 1
    rr, lo, hi = r[start], c[start], c[end]
    h, w = valid.shape
    total = np.zeros(len(rr))
    for step, edge in ((-1, lo), (1, hi)):
        open_ = np.ones(len(rr), dtype=bool)
        for k in range(1, MAX_EDGE_HOLE + 1):  # a few pixels, vectorised over rows
            cc = edge + step * k
            open_ &= (cc >= 0) & (cc < w) & ~valid[rr, np.clip(cc, 0, w - 1)]
            total += open_
    return median(total) if len(total) else 0.0


def object_height(h: np.ndarray, noise: float = 0.0) -> float:
    """The top (m) of an object from its points' heights ``h`` (N,) above the plane, where the
    depth noise spreads heights by ``noise`` (m, 1 sigma) (see the module docstring)."""
    h = np.asarray(h, dtype=np.float64).reshape(-1)
    top = quantile(h, TOP_QUANTILE)
    return median(h[h >= top - max(TOP_BAND_M, TOP_BAND_SIGMAS * noise)])  # the points at least that high


def _on_plane(points: np.ndarray, plane: SupportPlane) -> np.ndarray:
    """The map-frame points (N, 3) moved along the plane's normal onto it; their xy (N, 2)."""
    h = plane.heights(points)
    return points[:, :2] - h[:, None] * plane.normal[None, :2]


def _near_side(s: np.ndarray, t: np.ndarray, bin_m: float) -> float:
    """The near side's distance along the line of sight from side-wall points at (``s`` along,
    ``t`` across it): the median ``s`` in every ``bin_m`` wide strip across (robust to depth
    noise, which blurs the points along the line of sight), averaged over neighbouring strips
    spanning ``NEAR_BAND`` of the object, and the minimum of that profile."""
    key = np.floor(t / bin_m).astype(np.int64)
    order = np.lexsort((s, key))
    k, v = key[order], s[order]
    start = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    count = np.diff(np.r_[start, len(k)])
    profile = 0.5 * (v[start + (count - 1) // 2] + v[start + count // 2])
    n = max(1, int(round(NEAR_BAND * len(profile))))
    if n > 1:
        profile = np.convolve(profile, np.ones(n) / n, mode="valid")
    return float(profile.min())


def _top_rows(extent: float, centre: np.ndarray, camera: PinholeCamera, plane: SupportPlane,
              height: float) -> float:
    """How many image rows a top ``extent`` (m) long at ``centre`` (2,) spans, seen from
    ``camera``: foreshortened by the sine of the viewing elevation, over one pixel's footprint
    at that range."""
    eye = camera.position
    top = -(plane.offset + centre @ plane.normal[:2]) / plane.normal[2] + height
    ray = np.array([centre[0] - eye[0], centre[1] - eye[1], top - eye[2]])
    rng = float(np.linalg.norm(ray))
    sin_elev = max(0.0, -ray[2] / max(rng, 1e-9))
    return extent * sin_elev / (rng / camera.intrinsics.fy)


def _from_near_side(footprint: Footprint, xy: np.ndarray, h: np.ndarray, height: float, eye: np.ndarray,
                    view: np.ndarray, t_range: tuple[float, float], pixel: float) -> Footprint:
    """The footprint of an object whose top is too thin in the image to show its far side: as
    deep as it is wide (``t_range``: the seen points' extent across the line of sight ``view``,
    from the camera at ``eye``), behind its near side (:func:`_near_side` of the side-wall
    points, ``xy`` (N, 2) at heights ``h`` between 15 and 85 % of ``height``). A circle stays a
    circle; a rectangle keeps its fitted shape when it is seen at least ``0.75`` as deep as wide
    (a rotated box shows two faces, hence both sides) and is moved behind the near side, else
    becomes a rectangle facing the camera, ``w`` wide and as deep as wide up to ``ASSUMED_DEPTH_M``
    (no less than it is seen deep): a wide thing seen face-on (a monitor, a cereal box) is not
    taken as deep as it is wide."""
    wall = (h >= 0.15 * height) & (h <= 0.85 * height)
    if wall.sum() < 10:
        wall = np.ones(len(h), dtype=bool)
    lateral = np.array([-view[1], view[0]])
    d = xy[wall] - eye
    near = _near_side(d @ view, d @ lateral, 2.0 * pixel) - 0.5 * pixel
    t_lo, t_hi = t_range
    w = t_hi - t_lo + pixel
    deep = footprint.extent_along(view)
    if footprint.kind == "rectangle" and deep >= 0.75 * w:
        shift = near + 0.5 * deep - (footprint.centre - eye) @ view
        return Footprint(footprint.kind, footprint.centre + shift * view, footprint.length, footprint.width,
                         footprint.yaw, footprint.seen, footprint.residual)
    if footprint.kind == "circle":
        centre = eye + (near + 0.5 * w) * view + 0.5 * (t_lo + t_hi) * lateral
        return Footprint("circle", centre, w, w, 0.0, footprint.seen, footprint.residual)
    depth = max(deep, min(w, ASSUMED_DEPTH_M))
    centre = eye + (near + 0.5 * depth) * view + 0.5 * (t_lo + t_hi) * lateral
    yaw = math.atan2(view[1], view[0]) if depth >= w else math.atan2(lateral[1], lateral[0])
    yaw = (yaw + math.pi / 2) % math.pi - math.pi / 2
    return Footprint("rectangle", centre, max(w, depth), min(w, depth), yaw, footprint.seen, footprint.residual)


def measure_object(points: np.ndarray, camera: PinholeCamera, plane: SupportPlane,
                   noise: float = 0.0, holes: float = 0.0, height: float | None = None) -> Measurement:
    """Measure an object from its map-frame ``points`` (N >= 3, 3) standing on ``plane``, seen by
    ``camera``, with depth noise spreading heights by ``noise`` (m, 1 sigma; the surface's around
    it) and ``holes`` pixels of missing depth at its silhouette's two ends (:func:`edge_holes`;
    half of them are counted as the object's) (see the module docstring). ``height``, when
    given, is :func:`object_height` of these points with this ``noise``, already measured."""
    points = np.asarray(points, dtype=np.float64)
    h = plane.heights(points)
    height = object_height(h, noise) if height is None else height
    xy = _on_plane(points, plane)
    eye = camera.position[:2]
    pixel = median(row_norms(points - camera.position)) / camera.intrinsics.fx
    raised = h >= min(FOOT_FLOOR_M, FOOT_FLOOR_SHARE * height)
    footprint = fit_footprint(xy[raised], pixel)
    view = footprint.centre - eye
    dist = float(np.linalg.norm(view))
    view = view / dist if dist > 1e-9 else np.array([1.0, 0.0])
    lateral = np.array([-view[1], view[0]])
    seen_lo, seen_hi = trimmed_range((xy[raised] - eye) @ lateral) + np.array([-0.25, 0.25]) * holes * pixel
    thin = _top_rows(seen_hi - seen_lo, footprint.centre, camera, plane, height) < TOP_ROWS
    if thin:
        footprint = _from_near_side(footprint, xy, h, height, eye, view, (seen_lo, seen_hi), pixel)
    offset = (footprint.centre - eye) @ lateral
    t_lo, t_hi = seen_lo - offset, seen_hi - offset
    # a top too thin to show the footprint leaves its yaw unsure: the silhouette is the width then
    half = 0.0 if thin else 0.5 * footprint.extent_across(view)
    width = float(max(half, t_hi + 0.5 * pixel) + max(half, -t_lo + 0.5 * pixel))
    depth = footprint.extent_along(view)
    n = plane.normal
    c = footprint.centre
    z_plane = -(plane.offset + c @ n[:2]) / n[2]
    position = np.array([c[0], c[1], z_plane + 0.5 * height])
    return Measurement(position, width, depth, height, footprint)

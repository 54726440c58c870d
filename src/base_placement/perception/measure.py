"""Measuring one object from its seen points: footprint, centre, width across the line of sight,
depth along it, and height.

* **Footprint** (:mod:`.footprint`): an oriented rectangle or a circle fitted to the top view of
  the points (top face and side faces projected onto the plane) that stand at least
  ``FOOT_FLOOR_M`` (or ``FOOT_FLOOR_SHARE`` of the height) above the plane. Its centre is the object's
  centre; the camera's line of sight is the horizontal direction from the camera to it.
* **Width**: the extent across the line of sight of the footprint together with the seen points
  (their ``TRIM`` .. ``1 - TRIM`` quantiles across it, plus one pixel's footprint), so a handle
  sticking out of a round body counts, as it does for a gripper.
* **Depth**: the footprint's extent along the line of sight.
* **Height**: the top of the object above the plane: the median height of the points within
  ``TOP_BAND_M`` of their ``TOP_QUANTILE`` height quantile. A high quantile of the object's own
  points is not blind to a cap or a handle that covers few image columns, and the median of the
  band just below it is not moved by a few noisy pixels. (Flying pixels, mixed from an edge and
  the surface behind it, lie below that edge when the camera looks down, and are dropped before
  measuring anyway: :func:`~base_placement.perception.phantoms.flying_pixels`.)

Map frame, metres. Vectorised over points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from base_placement.core.camera import PinholeCamera
from base_placement.perception.footprint import TRIM, Footprint, fit_footprint
from base_placement.perception.types import SupportPlane

TOP_QUANTILE = 0.995
TOP_BAND_M = 0.01
#: The footprint is fitted to the points at least this high (m), or this share of the height
#: when lower: the lowest centimetres hold the sensor's smear of the surface around the object.
FOOT_FLOOR_M = 0.02
FOOT_FLOOR_SHARE = 0.3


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


def object_height(h: np.ndarray) -> float:
    """The top (m) of an object from its points' heights ``h`` (N,) above the plane (see the
    module docstring)."""
    top = float(np.quantile(h, TOP_QUANTILE))
    return float(np.median(h[h >= top - TOP_BAND_M]))


def _on_plane(points: np.ndarray, plane: SupportPlane) -> np.ndarray:
    """The map-frame points (N, 3) moved along the plane's normal onto it; their xy (N, 2)."""
    h = plane.heights(points)
    return (points - h[:, None] * plane.normal[None, :])[:, :2]


def measure_object(points: np.ndarray, camera: PinholeCamera, plane: SupportPlane) -> Measurement:
    """Measure an object from its map-frame ``points`` (N >= 3, 3) standing on ``plane``, seen by
    ``camera`` (see the module docstring)."""
    points = np.asarray(points, dtype=np.float64)
    h = plane.heights(points)
    height = object_height(h)
    xy = _on_plane(points, plane)[h >= min(FOOT_FLOOR_M, FOOT_FLOOR_SHARE * height)]
    eye = camera.position[:2]
    pixel = float(np.median(np.linalg.norm(points - camera.position, axis=1))) / camera.intrinsics.fx
    footprint = fit_footprint(xy, pixel)
    view = footprint.centre - eye
    dist = float(np.linalg.norm(view))
    view = view / dist if dist > 1e-9 else np.array([1.0, 0.0])
    lateral = np.array([-view[1], view[0]])
    t = (xy - footprint.centre) @ lateral
    t_lo, t_hi = np.quantile(t, [TRIM, 1.0 - TRIM])
    half = 0.5 * footprint.extent_across(view)
    width = float(max(half, t_hi + 0.5 * pixel) + max(half, -t_lo + 0.5 * pixel))
    depth = footprint.extent_along(view)
    n = plane.normal
    c = footprint.centre
    z_plane = -(plane.offset + c @ n[:2]) / n[2]
    position = np.array([c[0], c[1], z_plane + 0.5 * height])
    return Measurement(position, width, depth, height, footprint)

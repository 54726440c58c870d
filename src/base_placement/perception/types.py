"""What perception returns: the supporting plane and the objects standing on it (map frame)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from base_placement.perception.footprint import Footprint


@dataclass(frozen=True, eq=False)
class SupportPlane:
    """A horizontal supporting surface: ``normal`` (3,) unit, pointing up, and ``offset`` so that
    a map point p is on the plane when ``normal @ p + offset == 0``. ``height`` is the plane's z
    at the middle of its inliers; ``inliers`` counts its pixels; ``sigma`` is the robust spread
    (m) of those pixels about it; ``hull`` (K, 2) the map-frame xy corners of its footprint
    (convex hull of the inliers, counter-clockwise)."""

    normal: np.ndarray
    offset: float
    height: float
    inliers: int
    sigma: float
    hull: np.ndarray

    def heights(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (N,) of map-frame points above the plane, metres."""
        return np.asarray(points, dtype=np.float64) @ self.normal + self.offset

    def contains_xy(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Whether map-frame xy points (N, 2) lie within the footprint grown by ``margin`` m."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])
        inside = np.ones(len(xy), dtype=bool)
        corners, following = self.hull, np.roll(self.hull, -1, axis=0)
        for a, b in zip(corners, following):  # a loop over the hull's few edges, not over points
            edge = b - a
            outward = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)
            # whole columns, no gathers: cheaper than narrowing to the points still inside
            inside &= (x - a[0]) * outward[0] + (y - a[1]) * outward[1] <= margin
        return inside

    def as_dict(self) -> dict:
        return {"normal": [float(v) for v in self.normal], "height": float(self.height)}


@dataclass(frozen=True, eq=False)
class DetectedObject:
    """An object standing on the supporting plane, measured from one RGB-D frame.

    ``position`` (3,) map frame: the centre of its footprint on the plane, at mid-height.
    ``width``: its horizontal extent across the camera's line of sight; ``depth``: along it;
    ``height``: its top above the plane (metres). ``bbox`` = (u0, v0, u1, v1) pixels, inclusive;
    ``mask`` (H, W) bool its pixels; ``points`` (N, 3) its map-frame points; ``footprint`` its
    oriented rectangle or circle on the plane (None when not measured; then depth = width).
    """

    id: int
    position: np.ndarray
    width: float
    height: float
    bbox: tuple[int, int, int, int]
    mask: np.ndarray
    points: np.ndarray
    depth: float | None = None
    footprint: Footprint | None = None

    @property
    def size(self) -> tuple[float, float]:
        """(width, height) in metres, as the planner takes it."""
        return (self.width, self.height)

    @property
    def extent(self) -> tuple[float, float, float]:
        """(width across, depth along the line of sight, height) in metres."""
        return (self.width, self.width if self.depth is None else self.depth, self.height)

    def as_dict(self) -> dict:
        """The ``detect --json`` entry (``points`` is the count)."""
        return {"id": self.id, "position": [float(v) for v in self.position],
                "width": float(self.width), "depth": float(self.extent[1]), "height": float(self.height),
                "footprint": None if self.footprint is None else self.footprint.as_dict(),
                "bbox": [int(v) for v in self.bbox], "points": int(len(self.points))}


@dataclass(frozen=True, eq=False)
class Detections:
    """The objects found in a frame, the plane they stand on, the invalid pixels dropped and the
    parts rejected as phantoms (count per rule of :mod:`.phantoms`)."""

    objects: tuple[DetectedObject, ...]
    plane: SupportPlane
    dropped_pixels: int
    rejected: dict[str, int] = field(default_factory=dict)

    def as_dict(self) -> dict:
        """The ``detect --json`` document (``rejected``: parts dropped, per phantom rule)."""
        return {"objects": [o.as_dict() for o in self.objects], "plane": self.plane.as_dict(),
                "dropped_pixels": int(self.dropped_pixels), "rejected": dict(self.rejected)}

    def nearest(self, point: np.ndarray) -> DetectedObject | None:
        """The object whose position is horizontally nearest ``point`` (map frame), if any."""
        if not self.objects:
            return None
        p = np.asarray(point, dtype=np.float64).reshape(-1)[:2]
        d = [float(np.hypot(*(o.position[:2] - p))) for o in self.objects]
        return self.objects[int(np.argmin(d))]

"""Tunable constants of object detection, validated once (metres, degrees, pixels)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from base_placement.core.errors import InvalidParameterError


@dataclass(frozen=True)
class DetectionParams:
    """Parameters of :func:`~base_placement.perception.detect.detect_objects`.

    Plane search: RANSAC's inlier band is ``plane_distance`` (m); at most ``max_planes``
    height-histogram peaks are searched. A supporting plane is horizontal within
    ``max_tilt_deg``, at least ``min_plane_height`` above the map's floor (z = 0) and covers at
    least ``min_plane_area`` m^2. ``seed`` seeds the RANSAC.

    Objects: a pixel belongs to an object when it stands more than ``max(min_clearance,
    clearance_sigmas x the plane's noise)`` and at most ``max_object_height`` above the plane,
    inside its footprint grown by ``footprint_margin`` (the part of a surface hidden behind the
    objects on it is not in the footprint of what is seen); a part that reaches the top of that
    height window (a wall, a person) is not an object. Neighbouring pixels join when their
    depths differ by less than ``join_abs + join_rel x depth^2`` (m, depth in m); parts that come within ``merge_gap`` (m)
    of each other in 3D are one object. An object has at least ``min_pixels`` pixels and reaches
    ``min_object_height`` above the plane.
    """

    plane_distance: float = 0.015
    max_planes: int = 6
    max_tilt_deg: float = 10.0
    min_plane_height: float = 0.15
    min_plane_area: float = 0.05
    min_clearance: float = 0.006
    clearance_sigmas: float = 3.0
    max_object_height: float = 0.6
    footprint_margin: float = 0.08
    join_abs: float = 0.01
    join_rel: float = 0.005
    merge_gap: float = 0.01
    min_pixels: int = 30
    min_object_height: float = 0.02
    seed: int = 0

    def __post_init__(self) -> None:
        positive = ("plane_distance", "max_tilt_deg", "min_plane_area", "min_clearance",
                    "clearance_sigmas", "max_object_height", "footprint_margin", "join_abs",
                    "merge_gap", "min_object_height")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidParameterError(
                    f"detection parameter {name} must be positive, got {value!r}")
        if not (math.isfinite(self.join_rel) and self.join_rel >= 0):
            raise InvalidParameterError(
                f"detection parameter join_rel must be >= 0, got {self.join_rel!r}")
        if not math.isfinite(self.min_plane_height):
            raise InvalidParameterError("detection parameter min_plane_height must be finite")
        if self.max_tilt_deg >= 90:
            raise InvalidParameterError(
                f"detection parameter max_tilt_deg must be below 90, got {self.max_tilt_deg}")
        for name in ("max_planes", "min_pixels"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InvalidParameterError(
                    f"detection parameter {name} must be a positive integer, got {value!r}")

    def as_dict(self) -> dict:
        return asdict(self)

"""Planar poses in the ``map`` frame (REP 103: x forward, y left, yaw counter-clockwise)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def wrap_angle(angle: float) -> float:
    """Wrap an angle in radians to ``[-pi, pi)``."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose2D:
    """A 2D pose: position ``(x, y)`` in metres and heading ``yaw`` in radians, in ``map``."""

    x: float
    y: float
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw"):
            value = getattr(self, name)
            if not math.isfinite(value):
                from base_placement.core.errors import InvalidInputError

                raise InvalidInputError(f"Pose2D.{name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))

    @property
    def xy(self) -> np.ndarray:
        """Position as a float array of shape (2,), metres."""
        return np.array([self.x, self.y])

    def distance_to(self, other: Pose2D | np.ndarray | tuple[float, ...]) -> float:
        """Horizontal Euclidean distance (metres) to another pose or a point (only x, y are used)."""
        ox, oy = (other.x, other.y) if isinstance(other, Pose2D) else (other[0], other[1])
        return math.hypot(self.x - ox, self.y - oy)

    def bearing_to(self, point: np.ndarray | tuple[float, ...]) -> float:
        """Yaw (radians, map frame) of the direction from this pose's position to ``point``."""
        return math.atan2(point[1] - self.y, point[0] - self.x)

    def as_dict(self) -> dict[str, float]:
        """``{"x", "y", "yaw"}`` for JSON output."""
        return {"x": self.x, "y": self.y, "yaw": self.yaw}

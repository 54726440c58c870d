"""Planner parameters (Algorithm 1), validated on construction."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from base_placement.core.errors import InvalidParameterError

#: HSR-like defaults. ``d_min``/``d_max`` match the simulated robot's reach for a 5 x 5 x 10 cm box
#: on a 0.74 m table: top grasps work with the base centre 0.49-0.66 m from the object, side grasps
#: 0.46-0.73 m (``tests/sim/measure_reach.py``); the tries are then 0.50 m and 0.72 m.
HSR_ROBOT_RADIUS = 0.22
HSR_ROBOT_HEIGHT = 1.35
HSR_D_MIN = 0.50
HSR_D_MAX = 0.75


@dataclass(frozen=True)
class PlannerParams:
    """Parameters of the placement planner. Lengths in metres, angles in radians.

    Attributes:
        robot_radius: r_r, radius of the robot's footprint (the map disc and half the body box).
        robot_height: h_r, height of the body box above the floor.
        d_min, d_max: reach range; tries lie at d_min + k * distance_step while below d_max.
        k_obs: a body box or arm corridor holding more than this many points is an obstacle.
        angle_step: spacing of the radial directions; ``None`` means ``2 asin(r_r / (2 d_min))``
            (neighbouring footprints at d_min just touch, as in the paper).
        floor_clearance: cloud points at or below this height (map z) are floor, not obstacles.
        surface_clearance: the arm corridor starts this far above the object's bottom, so the
            supporting surface is not an obstacle.
        unknown_is_free: treat unknown grid cells as free (default: as occupied).
        distance_step: spacing of the tries along a direction; ``None`` means ``r_r`` (the
            paper's Algorithm 1). A finer step finds stand points nearer the object when the
            first try is blocked, at the cost of more tries.
        own_margin: cloud points within this distance (m) beyond the target's own extent are
            its own, not obstacles in the arm corridor: sensor noise smears an object's surface
            by a few millimetres (2-10 mm for a structured-light camera at 1-2.5 m, more for
            flying pixels at its edges), so the bare footprint would count its own points. The
            own extent is the circumcircle ``w / sqrt(2)`` of the footprint, or the farthest
            point perception assigned to the target when those points are given.
    """

    robot_radius: float = HSR_ROBOT_RADIUS
    robot_height: float = HSR_ROBOT_HEIGHT
    d_min: float = HSR_D_MIN
    d_max: float = HSR_D_MAX
    k_obs: int = 10
    angle_step: float | None = None
    floor_clearance: float = 0.05
    surface_clearance: float = 0.02
    unknown_is_free: bool = False
    distance_step: float | None = None
    own_margin: float = 0.03

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("unknown_is_free",) or value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InvalidParameterError(f"{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise InvalidParameterError(f"{f.name} must be finite, got {value!r}")
        _positive(self, "robot_radius", "robot_height", "d_min", "d_max")
        if self.d_min >= self.d_max:
            raise InvalidParameterError(
                f"d_min ({self.d_min}) must be smaller than d_max ({self.d_max})"
            )
        if self.k_obs < 0 or int(self.k_obs) != self.k_obs:
            raise InvalidParameterError(f"k_obs must be a non-negative integer, got {self.k_obs!r}")
        object.__setattr__(self, "k_obs", int(self.k_obs))
        if self.floor_clearance < 0:
            raise InvalidParameterError(f"floor_clearance must be >= 0, got {self.floor_clearance}")
        if self.surface_clearance < 0:
            raise InvalidParameterError(
                f"surface_clearance must be >= 0, got {self.surface_clearance}"
            )
        if self.own_margin < 0:
            raise InvalidParameterError(f"own_margin must be >= 0, got {self.own_margin}")
        if self.floor_clearance >= self.robot_height:
            raise InvalidParameterError(
                f"floor_clearance ({self.floor_clearance}) must be below robot_height "
                f"({self.robot_height})"
            )
        if self.angle_step is None:
            if self.robot_radius > 2 * self.d_min:
                raise InvalidParameterError(
                    "cannot derive angle_step: robot_radius must be at most 2 * d_min "
                    f"(got r_r={self.robot_radius}, d_min={self.d_min}); give angle_step"
                )
            step = 2.0 * math.asin(self.robot_radius / (2.0 * self.d_min))
            object.__setattr__(self, "angle_step", step)
        elif not 0 < self.angle_step <= 2 * math.pi:
            raise InvalidParameterError(f"angle_step must be in (0, 2*pi], got {self.angle_step}")
        object.__setattr__(self, "unknown_is_free", bool(self.unknown_is_free))
        if self.distance_step is None:
            object.__setattr__(self, "distance_step", float(self.robot_radius))
        elif self.distance_step <= 0:
            raise InvalidParameterError(f"distance_step must be positive, got {self.distance_step}")

    @classmethod
    def from_dict(cls, values: dict) -> PlannerParams:
        """Build from a mapping (e.g. a YAML config); unknown keys are an error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise InvalidParameterError(
                f"unknown parameter(s): {', '.join(unknown)} (known: {', '.join(sorted(known))})"
            )
        return cls(**values)

    def as_dict(self) -> dict:
        """All parameters, with the derived ``angle_step``, for JSON/YAML output."""
        return asdict(self)

    def try_distances(self) -> list[float]:
        """Distances tried along each direction: ``d_min + k distance_step`` while below ``d_max``."""
        out, k = [], 0
        while (d := self.d_min + k * self.distance_step) < self.d_max:
            out.append(d)
            k += 1
        return out

    def direction_angles(self) -> list[float]:
        """Direction angles (radians, map frame): ``i * angle_step`` for ``i < floor(2 pi / step)``."""
        n = max(1, int(math.floor(2.0 * math.pi / self.angle_step + 1e-9)))
        return [i * self.angle_step for i in range(n)]


def _positive(params: PlannerParams, *names: str) -> None:
    for name in names:
        value = getattr(params, name)
        if value <= 0:
            raise InvalidParameterError(f"{name} must be positive, got {value}")

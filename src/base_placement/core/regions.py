"""The regions Algorithm 1 checks for obstacles, in a direction's frame.

For a direction at angle ``phi`` from the object's floor projection ``o`` (map frame), a point
``p`` has along-ray coordinate ``s = dx cos(phi) + dy sin(phi)`` and lateral coordinate
``t = -dx sin(phi) + dy cos(phi)`` with ``(dx, dy) = p - o``. For a try at distance ``d``:

* body box: ``|s - d| <= r_r``, ``|t| <= r_r`` and ``floor_clearance < z <= robot_height``
  (the 2 r_r x 2 r_r x h_r cuboid, aligned with the robot that faces the object);
* arm corridor: ``0 <= s <= d``, ``|t| <= w_o / 2`` and
  ``z_o - h_o/2 + surface_clearance <= z <= z_o + h_o/2``, excluding the object's own points:
  those within :func:`own_radius` of ``o`` horizontally, the larger of the circumcircle of its
  footprint (``w_o / sqrt(2)``) and the farthest point perception assigned to it, plus
  ``own_margin`` for sensor noise.

The planner and the reference implementation both use exactly these expressions, so their
results agree bit for bit; the figure draws the same rectangles.
"""

from __future__ import annotations

import math

import numpy as np

from base_placement.core.params import PlannerParams


def arm_z_band(object_z: float, object_height: float, params: PlannerParams) -> tuple[float, float]:
    """Vertical extent ``(z_low, z_high)`` (map frame, metres) of the arm corridor."""
    return (object_z - object_height / 2.0 + params.surface_clearance, object_z + object_height / 2.0)


def own_radius(object_width: float, own_margin: float = 0.0, points_reach: float = 0.0) -> float:
    """Horizontal radius (metres) around the object's centre within which cloud points are its own.

    ``max(w / sqrt(2), points_reach) + own_margin``: the circumcircle of the footprint, or the
    reach of the points assigned to the target (:func:`points_reach`) if larger, widened by the
    noise margin.
    """
    return max(object_width / math.sqrt(2.0), points_reach) + own_margin


def points_reach(object_points: np.ndarray | None, object_xy: np.ndarray) -> float:
    """Largest horizontal distance (metres) of the finite ``object_points`` (N, 3), map frame,
    from ``object_xy``; 0 when there are none."""
    if object_points is None:
        return 0.0
    pts = np.asarray(object_points, dtype=np.float64).reshape(-1, 3)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if len(pts) == 0:
        return 0.0
    d = pts[:, :2] - np.asarray(object_xy, dtype=np.float64)[:2]
    return float(np.sqrt(np.max(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])))


def _rectangle(o: np.ndarray, phi: float, s0: float, s1: float, half_t: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    along, lateral = np.array([c, s]), np.array([-s, c])
    return np.array([o + a * along + b * lateral for a, b in
                     ((s0, -half_t), (s1, -half_t), (s1, half_t), (s0, half_t))])


def body_rectangle(object_xy: np.ndarray, phi: float, d: float, params: PlannerParams) -> np.ndarray:
    """Corners (4, 2) of the body box's footprint for a try at distance ``d`` along ``phi``."""
    r = params.robot_radius
    return _rectangle(np.asarray(object_xy, float), phi, d - r, d + r, r)


def arm_rectangle(object_xy: np.ndarray, phi: float, d: float, object_width: float) -> np.ndarray:
    """Corners (4, 2) of the arm corridor's footprint for a try at distance ``d`` along ``phi``."""
    return _rectangle(np.asarray(object_xy, float), phi, 0.0, d, object_width / 2.0)


def influence_radius(params: PlannerParams) -> float:
    """Horizontal distance (metres) from the object beyond which no cloud point can fall in any
    try's body box or arm corridor: the far corner of the farthest body box. For a polygon
    base, the farthest try (at least ``d_max``) plus the polygon's circumscribed radius, the
    most its footprint reaches from the stand point at any heading."""
    d_far = params.try_distances()[-1]
    if params.footprint is not None:
        return max(d_far, params.d_max) + params.base_footprint.circumscribed_radius(padded=False)
    r = params.robot_radius
    return math.hypot(d_far + r, r)

"""A straightforward per-try reference implementation of Algorithm 1.

Written for clarity, not speed: for every try it builds full-cloud masks for the body box and the
arm corridor and checks the grid disc cell by cell. The vectorised planner must return exactly
the same tries, counts and reasons (the test suite and the benchmark assert it). The region
formulas are those documented in :mod:`base_placement.core.regions`.
"""

from __future__ import annotations

import math

import numpy as np

from base_placement.core.grid import OccupancyGrid
from base_placement.core.params import PlannerParams
from base_placement.core.regions import own_radius, points_reach


def reference_disc_free(grid: OccupancyGrid, x: float, y: float, radius: float,
                        unknown_is_free: bool) -> bool:
    """Is the disc free? Checks every cell of the map: inside the map, no blocked centre within r."""
    x_min, x_max, y_min, y_max = grid.extent
    if x - radius < x_min or x + radius > x_max or y - radius < y_min or y + radius > y_max:
        return False
    for row in range(grid.height):
        cy = grid.origin[1] + (row + 0.5) * grid.resolution
        if abs(cy - y) > radius + grid.resolution:
            continue
        for col in range(grid.width):
            v = int(grid.data[row, col])
            blocked = v >= grid.occupied_threshold or (v == -1 and not unknown_is_free)
            if not blocked:
                continue
            cx = grid.origin[0] + (col + 0.5) * grid.resolution
            if math.hypot(cx - x, cy - y) <= radius:
                return False
    return True


def reference_plan(object_position, object_size, cloud, grid: OccupancyGrid,
                   params: PlannerParams, object_points=None) -> list[dict]:
    """Algorithm 1 per try. Returns ``[{"angle", "tries": [{"x","y","distance","reasons",
    "body_points","arm_points"}]}]`` with NaN/inf cloud rows dropped first."""
    ox, oy, oz = (float(v) for v in object_position)
    width, height = (float(v) for v in object_size)
    pts = np.asarray(cloud, dtype=np.float64)
    pts = pts[np.isfinite(pts).all(axis=1)]
    r = params.robot_radius
    own_r = own_radius(width, params.own_margin, points_reach(object_points, np.array([ox, oy])))
    z = pts[:, 2]
    dx = pts[:, 0] - ox
    dy = pts[:, 1] - oy
    out = []
    for angle in params.direction_angles():
        c, s_ = math.cos(angle), math.sin(angle)
        tries = []
        for d in params.try_distances():
            x, y = ox + d * c, oy + d * s_
            s = dx * c + dy * s_
            t = -dx * s_ + dy * c
            body = (np.abs(s - d) <= r) & (np.abs(t) <= r) & (z > params.floor_clearance) & (
                z <= params.robot_height)
            z_low = oz - height / 2.0 + params.surface_clearance
            z_high = oz + height / 2.0
            own = dx * dx + dy * dy <= own_r ** 2
            arm = (s >= 0.0) & (s <= d) & (np.abs(t) <= width / 2.0) & (z >= z_low) & (
                z <= z_high) & ~own
            n_body, n_arm = int(body.sum()), int(arm.sum())
            reasons = []
            if not reference_disc_free(grid, x, y, params.navigation_radius, params.unknown_is_free):
                reasons.append("map")
            if n_body > params.k_obs:
                reasons.append("body")
            if n_arm > params.k_obs:
                reasons.append("arm")
            tries.append({"x": x, "y": y, "distance": d, "reasons": reasons,
                          "body_points": n_body, "arm_points": n_arm})
            if not reasons:
                break
        out.append({"angle": angle, "tries": tries})
    return out


def plan_as_records(plan) -> list[dict]:
    """A :class:`~base_placement.core.planner.PlacementPlan` in :func:`reference_plan`'s shape."""
    return [
        {"angle": d.angle, "tries": [
            {"x": t.x, "y": t.y, "distance": t.distance, "reasons": list(t.reasons),
             "body_points": t.body_points, "arm_points": t.arm_points} for t in d.tries]}
        for d in plan.directions
    ]

"""Straight-in approaches: can a differential-drive base park at a pose?

A differential drive cannot move sideways, and a base whose origin is off its middle sweeps its
circumscribed disc when it turns in place. So it parks straight: it turns where that disc is
free, on the goal's heading line, behind or ahead of the goal, and drives the rest of the way
along the heading with its footprint free all the way. :func:`straight_in` finds, for every
pose, the nearest such place to turn: from the goal, march along the heading (backwards first,
then forwards) every ``step`` metres while the padded footprint at the goal's heading stays free,
to the first pose whose circumscribed disc is free. Beside a table the base stands side-on, so
this runs along the table's edge to beyond its end. A pose with none cannot be parked at, however
free its own footprint. Frames: ``map``, metres, radians.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from base_placement.core.footprint import Footprint, polygons_free
from base_placement.core.grid import OccupancyGrid

#: Step (m) and farthest run (m) of the march from the goal to the place to turn.
APPROACH_STEP = 0.05
APPROACH_MAX = 3.0


@dataclass(frozen=True)
class Approaches:
    """Per pose (N,): ``found`` whether it has a place to turn, ``run`` how far (m) along the
    heading line that place lies (NaN if none), ``reverse`` True where it lies ahead (the base
    backs into the goal)."""

    found: np.ndarray
    run: np.ndarray
    reverse: np.ndarray


def straight_in(grid: OccupancyGrid, xy: np.ndarray, yaw: np.ndarray, footprint: Footprint,
                unknown_is_free: bool = False,
                turn_ok: Callable[[np.ndarray], np.ndarray] | None = None) -> Approaches:
    """The nearest place to turn for each goal pose (``xy`` (N, 2), ``yaw`` (N,); see the
    module). ``turn_ok`` (optional) further restricts where the base may turn: (M, 2) positions
    to (M,) bool (e.g. an overhead map's check)."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    yaw = np.asarray(yaw, dtype=float).reshape(-1)
    n = len(xy)
    runs = np.arange(0.0, APPROACH_MAX + 1e-9, APPROACH_STEP)
    heading = np.stack([np.cos(yaw), np.sin(yaw)], axis=-1)
    turn_radius = footprint.circumscribed_radius()
    best = np.full(n, np.inf)
    reverse = np.zeros(n, dtype=bool)
    for sign in (-1.0, 1.0):  # behind the goal (drive in forwards) first, then ahead of it
        poses = xy[:, None, :] + sign * runs[None, :, None] * heading[:, None, :]  # (N, R, 2)
        flat = poses.reshape(-1, 2)
        free = polygons_free(grid, flat, np.repeat(yaw, len(runs)), footprint, unknown_is_free).reshape(n, -1)
        turn = grid.discs_free(flat, turn_radius, unknown_is_free)
        if turn_ok is not None:
            turn &= np.asarray(turn_ok(flat), dtype=bool)
        turn = turn.reshape(n, -1)
        blocked_before = np.cumsum(~free, axis=1) > 0  # the straight drive meets an obstacle by here
        usable = turn & ~blocked_before
        has = usable.any(axis=1)
        first = np.where(has, runs[np.argmax(usable, axis=1)], np.inf)
        better = first < best
        best = np.where(better, first, best)
        reverse = np.where(better, sign > 0, reverse)
    found = np.isfinite(best)
    return Approaches(found, np.where(found, best, np.nan), reverse & found)

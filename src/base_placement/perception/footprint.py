"""An object's footprint on its supporting plane: an oriented rectangle or a circle, fitted to the
top view of what the camera sees of it.

A camera above the object sees its top face and the side faces turned towards it; projected
straight down onto the plane, the top face covers the whole footprint and the side faces fall on
its near edges, so the top view of the seen points *is* the footprint, seen whole whenever the
top face is. Two shapes are fitted to that top view and the better one is kept:

* **rectangle**: the orientation whose trimmed extents (:func:`trimmed_range` of the points along
  each axis, grown by one pixel's footprint) enclose the least area, searched
  every ``COARSE_DEG`` over 90 degrees (on ``COARSE_POINTS`` of the points) and refined every
  ``FINE_DEG``;
* **circle**: a least-squares circle (algebraic fit, then geometric refinement) to the top-view
  *outline* (:func:`_outlines`: one point per angular sector, at its ``RIM_QUANTILE`` distance), with
  outline points off the circle by more than ``OUTLIER_M`` dropped (a mug's handle, a spout).

The shape whose outline residual (the median distance of the points of the ``OUTLINE_QUANTILE``
outline from its boundary) is smaller wins: a box's outline runs along straight sides, a can's or a mug's around a circle.
``seen`` is the share of the footprint's ``SEEN_CELL_M`` cells that hold a point.
Map frame on the plane: xy in metres, yaw in radians (counter-clockwise from map x).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from base_placement.perception.robust import median

TRIM = 0.02
COARSE_DEG = 5.0
FINE_DEG = 0.5
SECTORS = 36
OUTLIER_M = 0.008
OUTLINE_QUANTILE = 0.9
RIM_QUANTILE = 0.98
SEEN_CELL_M = 0.005
MAX_POINTS = 2500
COARSE_POINTS = 800


@dataclass(frozen=True, eq=False)
class Footprint:
    """An object's footprint on the plane (map frame, metres).

    ``kind`` is ``rectangle`` or ``circle``; ``centre`` (2,) its middle in map xy; ``length`` >=
    ``width`` its sides (a circle's are both its diameter); ``yaw`` (rad, in [-pi/2, pi/2)) the
    direction of the length side from map x (0 for a circle); ``seen`` (0..1) the share of its
    area covered by seen points; ``residual`` (m) the median distance of the top-view outline
    from its boundary (the smaller of the two shapes' decided the kind).
    """

    kind: str
    centre: np.ndarray
    length: float
    width: float
    yaw: float
    seen: float
    residual: float

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit vectors (2,) along the length and the width sides."""
        u = np.array([math.cos(self.yaw), math.sin(self.yaw)])
        return u, np.array([-u[1], u[0]])

    def extent_along(self, direction: np.ndarray) -> float:
        """The footprint's extent (m) along the horizontal unit ``direction`` (2,)."""
        d = np.asarray(direction, dtype=np.float64)[:2]
        d = d / max(float(np.linalg.norm(d)), 1e-12)
        if self.kind == "circle":
            return float(self.length)
        u, v = self.axes
        return float(self.length * abs(u @ d) + self.width * abs(v @ d))

    def extent_across(self, direction: np.ndarray) -> float:
        """The footprint's extent (m) across the horizontal unit ``direction`` (2,), e.g. the
        width across a line of sight."""
        d = np.asarray(direction, dtype=np.float64)[:2]
        return self.extent_along(np.array([-d[1], d[0]]))

    def corners(self) -> np.ndarray:
        """(4, 2) corners of the rectangle (counter-clockwise); for a circle, of its bounding square."""
        u, v = self.axes
        hl, hw = 0.5 * self.length, 0.5 * self.width
        c = np.asarray(self.centre, dtype=np.float64)
        return np.array([c + hl * u + hw * v, c - hl * u + hw * v, c - hl * u - hw * v, c + hl * u - hw * v])

    def as_dict(self) -> dict:
        return {"kind": self.kind, "centre": [float(v) for v in self.centre], "length": float(self.length),
                "width": float(self.width), "yaw": float(self.yaw), "seen": float(self.seen),
                "residual": float(self.residual)}


def trimmed_range(values: np.ndarray, axis: int = -1) -> np.ndarray:
    """Robust (lo, hi) of ``values`` along ``axis`` (a new last axis of 2): the ``TRIM`` and
    ``1 - TRIM`` quantiles, spread about their middle by ``1 / (1 - 2 TRIM)``, which is exact for
    points spread evenly over a face, and moves the ends by a fraction of the depth noise (not by
    its extreme tails, as the minimum and maximum would)."""
    values = np.moveaxis(np.asarray(values, dtype=np.float64), axis, -1)
    n = values.shape[-1]
    k = (int(TRIM * (n - 1)), int(round((1.0 - TRIM) * (n - 1))))
    part = np.partition(values, k, axis=-1)  # the two order statistics, selected in linear time
    q = (part[..., k[0]], part[..., k[1]])
    mid, half = 0.5 * (q[0] + q[1]), 0.5 * (q[1] - q[0]) / (1.0 - 2.0 * TRIM)
    return np.stack([mid - half, mid + half], axis=-1)


def _rotations(deg: np.ndarray) -> np.ndarray:
    """(K, 2, 2) rows = (length axis, width axis) for each angle in degrees."""
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    return np.stack([np.stack([c, s], axis=1), np.stack([-s, c], axis=1)], axis=1)


def _extents(xy: np.ndarray, deg: np.ndarray, pad: float) -> tuple[np.ndarray, np.ndarray]:
    """Trimmed extents (K, 2, 2: angle, axis, lo/hi) of ``xy`` in the frames at angles ``deg``,
    each end grown by ``pad`` / 2, and the enclosed areas (K,)."""
    rot = _rotations(deg)
    proj = (rot.reshape(-1, 2) @ xy.T).reshape(len(deg), 2, len(xy))  # one matrix product
    ext = trimmed_range(proj, axis=2) + np.array([-0.5 * pad, 0.5 * pad])
    size = ext[..., 1] - ext[..., 0]
    return ext, size[:, 0] * size[:, 1]


def _rectangle(xy: np.ndarray, pad: float) -> tuple[np.ndarray, float, float, float]:
    """(centre, length, width, yaw) of the least-area trimmed rectangle around ``xy``."""
    coarse = np.arange(0.0, 90.0, COARSE_DEG)
    _, area = _extents(xy[:: max(1, len(xy) // COARSE_POINTS)], coarse, pad)
    best = coarse[int(np.argmin(area))]
    fine = best + np.arange(-COARSE_DEG, COARSE_DEG + 1e-9, FINE_DEG)
    ext, area = _extents(xy, fine, pad)
    k = int(np.argmin(area))
    rot = _rotations(fine[k:k + 1])[0]
    mid = ext[k].mean(axis=1)
    size = ext[k, :, 1] - ext[k, :, 0]
    centre = rot.T @ mid
    yaw = math.radians(float(fine[k]))
    if size[1] > size[0]:
        size = size[::-1]
        yaw += math.pi / 2
    yaw = (yaw + math.pi / 2) % math.pi - math.pi / 2
    return centre, float(size[0]), float(size[1]), yaw


def _outlines(xy: np.ndarray, quantiles: tuple[float, ...]) -> list[np.ndarray]:
    """The top-view outline at each of ``quantiles``: in each of ``SECTORS`` sectors around the
    median point that holds at least 3 points, the point at the sector's quantile of distance
    from the middle (for choosing the shape not the farthest: depth noise and strays would make
    every outline ragged and round). The points are sorted once for all the quantiles. With no
    sector holding 3 points (a handful of points), every outline is all the points."""
    mid = np.array([median(xy[:, 0]), median(xy[:, 1])])
    d = xy - mid
    r = np.hypot(d[:, 0], d[:, 1])
    sector = (np.floor((np.arctan2(d[:, 1], d[:, 0]) + math.pi) / (2 * math.pi) * SECTORS)).astype(int) % SECTORS
    # by sector, then by distance (np.lexsort((r, sector))): two stable sorts, the second a radix sort
    by_r = np.argsort(r, kind="stable")
    order = by_r[np.argsort(sector[by_r].astype(np.int16), kind="stable")]
    s_sorted = sector[order]
    start = np.flatnonzero(np.r_[True, s_sorted[1:] != s_sorted[:-1]])
    count = np.diff(np.r_[start, len(order)])
    keep = count >= 3
    if not keep.any():  # too few points for any sector to choose from: every point is the outline
        return [xy for _ in quantiles]
    return [xy[order[start[keep] + np.floor(q * (count[keep] - 1)).astype(int)]] for q in quantiles]


def _fit_circle(pts: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares circle (centre (2,), radius): the algebraic (Kasa) fit, then a few
    Gauss-Newton steps on the geometric distances."""
    A = np.column_stack([2 * pts, np.ones(len(pts))])
    b = (pts ** 2).sum(axis=1)
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    c = sol[:2]
    r = math.sqrt(max(sol[2] + c @ c, 1e-12))
    for _ in range(5):
        d = pts - c
        dist = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)
        J = np.column_stack([-d / dist[:, None], -np.ones(len(pts))])
        res = dist - r
        step, *_ = np.linalg.lstsq(J, -res, rcond=None)
        c, r = c + step[:2], r + step[2]
        if np.abs(step).max() < 1e-6:
            break
    return c, abs(float(r))


def _circle(outline: np.ndarray) -> tuple[np.ndarray, float, float]:
    """(centre, radius, residual) of the circle through the outline, points off it by more than
    ``OUTLIER_M`` (after a first fit) dropped."""
    c, r = _fit_circle(outline)
    res = np.abs(np.hypot(*(outline - c).T) - r)
    keep = res <= max(OUTLIER_M, 2.0 * median(res))
    if 5 <= keep.sum() < len(outline):
        c, r = _fit_circle(outline[keep])
        res = np.abs(np.hypot(*(outline - c).T) - r)
    return c, r, median(res)


def _rect_residual(outline: np.ndarray, centre: np.ndarray, length: float, width: float, yaw: float) -> float:
    """Median distance of the outline points from the rectangle's boundary."""
    u = np.array([math.cos(yaw), math.sin(yaw)])
    v = np.array([-u[1], u[0]])
    d = outline - centre
    a, b = np.abs(d @ u) - 0.5 * length, np.abs(d @ v) - 0.5 * width
    outside = np.hypot(np.maximum(a, 0), np.maximum(b, 0))
    inside = np.minimum(np.maximum(a, b), 0.0)
    return median(np.abs(outside + inside))


def _seen(xy: np.ndarray, fp: Footprint) -> float:
    """Share of the footprint's ``SEEN_CELL_M`` cells that hold at least one point."""
    cell = SEEN_CELL_M
    u, v = fp.axes
    d = xy - fp.centre
    if fp.kind == "circle":
        r = 0.5 * fp.length
        gx = np.arange(-r + cell / 2, r, cell)
        gx, gy = np.meshgrid(gx, gx)
        inside = gx ** 2 + gy ** 2 <= r * r
        local = np.column_stack([d[:, 0], d[:, 1]])
        half = np.array([r, r])
    else:
        half = np.array([0.5 * fp.length, 0.5 * fp.width])
        gx, gy = np.meshgrid(np.arange(-half[0] + cell / 2, half[0], cell),
                             np.arange(-half[1] + cell / 2, half[1], cell))
        inside = np.ones(gx.shape, dtype=bool)
        local = np.column_stack([d @ u, d @ v])
    total = int(inside.sum())
    if total == 0:
        return 1.0
    idx = np.floor((local + half) / cell).astype(int)
    ok = (idx[:, 0] >= 0) & (idx[:, 1] >= 0) & (idx[:, 0] < gx.shape[1]) & (idx[:, 1] < gx.shape[0])
    hit = np.zeros(gx.shape, dtype=bool)
    hit[idx[ok, 1], idx[ok, 0]] = True
    return float((hit & inside).sum() / total)


def fit_footprint(xy: np.ndarray, pixel: float) -> Footprint:
    """The footprint of an object from the top view ``xy`` (N, 2) of its seen points (map frame,
    on the plane; N >= 3); ``pixel`` (m) is one pixel's footprint at the object, by which the
    trimmed extents are grown (the points are pixel centres). See the module docstring."""
    every = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    xy = every[:: int(math.ceil(len(every) / MAX_POINTS))] if len(every) > MAX_POINTS else every
    centre, length, width, yaw = _rectangle(xy, pixel)
    outline, rim = _outlines(xy, (OUTLINE_QUANTILE, RIM_QUANTILE))
    residual = _rect_residual(outline, centre, length - pixel, width - pixel, yaw)
    fp = Footprint("rectangle", centre, length, width, yaw, 0.0, residual)
    if len(outline) >= 8:
        _, _, circle_residual = _circle(outline)
        # the circle itself through the outermost points (less the strays): the top face's points
        # spread evenly over a disc lie inside its rim, at 0.95 of the radius for the 90 % one
        c, r, _ = _circle(rim)
        # a circle must not stray far outside the points: its diameter is at most the rectangle's diagonal
        if circle_residual < residual and 2 * r <= math.hypot(length, width):
            d = 2 * r + pixel
            fp = Footprint("circle", c, d, d, 0.0, 0.0, circle_residual)
    return Footprint(fp.kind, fp.centre, fp.length, fp.width, fp.yaw, _seen(every, fp), fp.residual)

"""Polar geometry about the object, shared by both strategies: the tries' places along the
directions (:func:`try_places`), the cloud's points relative to the object
(:func:`relative_columns`) and the points bucketed by bearing (:class:`BearingSectors`), so
that each direction looks only at the points that can lie in its lane. Map frame, metres,
radians."""

from __future__ import annotations

import math

import numpy as np


def try_places(pos: np.ndarray, angles: np.ndarray, dists: np.ndarray) -> tuple[np.ndarray, ...]:
    """Every try's place: ``(cos, sin, x, y)`` with ``cos``/``sin`` (directions,) and ``x``/``y``
    (directions, tries); map frame, metres.

    ``math.cos``/``sin`` (libm), not NumPy's SIMD versions, so results match the reference to the bit.
    """
    cos_a = np.array([math.cos(a) for a in angles])
    sin_a = np.array([math.sin(a) for a in angles])
    xs = pos[0] + dists[None, :] * cos_a[:, None]
    ys = pos[1] + dists[None, :] * sin_a[:, None]
    return cos_a, sin_a, xs, ys


def relative_columns(points: np.ndarray, pos: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(z, dx, dy, rho2)`` of the points (N, 3) relative to ``pos``: heights (contiguous, so
    comparisons on them run ~3x faster), horizontal offsets and their squared length (m, m^2)."""
    z = points[:, 2].copy()
    dx = points[:, 0] - pos[0]
    dy = points[:, 1] - pos[1]
    return z, dx, dy, dx * dx + dy * dy


class BearingSectors:
    """Points bucketed by bearing around the object, to hand each direction only the points
    that can lie in its body lane.

    A point in a body box of direction phi has ``|t| <= r`` and ``s >= s_min > 0``, so its bearing
    is within ``asin(r / s_min)`` of phi. Points are sorted into bearing buckets once (an integer
    counting sort); :meth:`around` returns the buckets covering that window plus one bucket of
    slack on each side, a superset that the exact lane test then filters. With ``s_min <= r`` the
    window is the whole circle.
    """

    BUCKETS = 64

    def __init__(self, dx: np.ndarray, dy: np.ndarray, r: float, s_min: float) -> None:
        self.half = math.asin(r / s_min) if s_min > r else math.pi
        self.scale = self.BUCKETS / (2.0 * math.pi)
        key = np.minimum(((np.arctan2(dy, dx) + math.pi) * self.scale).astype(np.int16),
                         self.BUCKETS - 1)
        order = np.argsort(key, kind="stable")
        self.dx, self.dy = dx[order], dy[order]
        self.bounds = np.searchsorted(key[order], np.arange(self.BUCKETS + 1))

    def around(self, bearing: float) -> tuple[np.ndarray, np.ndarray]:
        """``(dx, dy)`` of the points whose bearing may lie within the window around ``bearing``."""
        if self.half >= math.pi / 2:
            return self.dx, self.dy
        lo = math.floor((bearing - self.half + math.pi) * self.scale) - 1
        hi = math.floor((bearing + self.half + math.pi) * self.scale) + 1
        n = self.BUCKETS
        if lo >= 0 and hi < n:
            a, b = self.bounds[lo], self.bounds[hi + 1]
            return self.dx[a:b], self.dy[a:b]
        # the window wraps around +-pi: two slices
        lo, hi = lo % n, hi % n
        first = slice(self.bounds[lo], self.bounds[n])
        second = slice(self.bounds[0], self.bounds[hi + 1])
        return (np.concatenate([self.dx[first], self.dx[second]]),
                np.concatenate([self.dy[first], self.dy[second]]))

"""The pointing ray in the image and the first 2D box it hits.

Pixels: u right, v down. Boxes are (u0, v0, u1, v1) with u0 <= u1, v0 <= v1 (pixel coordinates
of the box's edges). The ray is the index finger's line (landmarks 5-8, MCP to tip) fitted by PCA,
oriented knuckle to tip, starting at the tip's projection onto that line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from base_placement.core.errors import InvalidInputError

INDEX_FINGER = (5, 6, 7, 8)


@dataclass(frozen=True, eq=False)
class Ray2D:
    """A ray in the image: ``origin`` (2,) pixels, ``direction`` (2,) unit vector (u right, v down)."""

    origin: np.ndarray
    direction: np.ndarray

    def at(self, t: np.ndarray | float) -> np.ndarray:
        """Points ``origin + t * direction`` (t in pixels along the ray)."""
        return self.origin + np.multiply.outer(np.asarray(t, float), self.direction)

    def as_dict(self) -> dict:
        return {"origin": [float(x) for x in self.origin], "direction": [float(x) for x in self.direction]}


def pointing_ray(landmarks: np.ndarray) -> Ray2D:
    """The index finger's ray from 21 landmarks (21, 2): PCA line through landmarks 5-8,
    pointing from the knuckle (5) towards the tip (8), starting at the tip."""
    pts = np.asarray(landmarks, dtype=np.float64)
    if pts.shape != (21, 2) or not np.all(np.isfinite(pts)):
        raise InvalidInputError(f"landmarks must be a finite (21, 2) array, got shape {np.shape(landmarks)}")
    finger = pts[list(INDEX_FINGER)]
    centre = finger.mean(axis=0)
    _, s, vt = np.linalg.svd(finger - centre, full_matrices=False)
    if s[0] < 1e-9:
        raise InvalidInputError("the index finger's landmarks coincide: no pointing direction")
    d = vt[0]
    if np.dot(finger[-1] - finger[0], d) < 0.0:
        d = -d
    origin = centre + np.dot(finger[-1] - centre, d) * d
    return Ray2D(origin, d / np.linalg.norm(d))


def _as_boxes(boxes) -> np.ndarray:
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4) if len(boxes) else np.zeros((0, 4))
    if not np.all(np.isfinite(b)) or np.any(b[:, 2] < b[:, 0]) or np.any(b[:, 3] < b[:, 1]):
        raise InvalidInputError("boxes must be finite (u0, v0, u1, v1) with u0 <= u1 and v0 <= v1")
    return b


def _slab(origin: np.ndarray, direction: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """Ray parameters (t_near, t_far) of axis-aligned boxes [lo, hi] (K, 2); empty -> near > far."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / direction
        t1, t2 = (lo - origin) * inv, (hi - origin) * inv
    near, far = np.minimum(t1, t2), np.maximum(t1, t2)
    parallel = direction == 0.0  # the ray never crosses this slab: inside it always, or never
    inside = (origin >= lo) & (origin <= hi)
    near = np.where(parallel, np.where(inside, -np.inf, np.inf), near)
    far = np.where(parallel, np.where(inside, np.inf, -np.inf), far)
    return near.max(axis=-1), far.min(axis=-1)


def box_entry(ray: Ray2D, boxes) -> np.ndarray:
    """Where the ray enters each box (K,) in pixels along it (0 if it starts inside), inf if it
    misses the box or the box lies behind the ray's origin."""
    b = _as_boxes(boxes)
    near, far = _slab(ray.origin, ray.direction, b[:, :2], b[:, 2:])
    hit = (near <= far) & (far >= 0.0)
    return np.where(hit, np.maximum(near, 0.0), np.inf)


def select_target(ray: Ray2D, boxes, image_size: tuple[int, int]) -> int | None:
    """Index of the first box (u0, v0, u1, v1) the ray enters before it leaves the image
    (``image_size`` = (width, height)), or None. Ties go to the lower index."""
    w, h = image_size
    if w <= 0 or h <= 0:
        raise InvalidInputError(f"image_size must be positive (width, height), got {image_size}")
    entry = box_entry(ray, boxes)
    if entry.size == 0:
        return None
    _, leave = _slab(ray.origin, ray.direction, np.zeros((1, 2)), np.array([[w, h]], float))
    k = int(np.argmin(entry))
    return k if np.isfinite(entry[k]) and entry[k] <= max(float(leave[0]), 0.0) else None

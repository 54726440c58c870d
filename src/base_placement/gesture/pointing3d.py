"""Pointing in 3D: the index finger lifted to 3D with the depth image at the hand, its ray, and the
detected object it passes closest to.

Frames: pixels (u right, v down); the camera's optical frame (x right, y down, z forward, metres);
``T_map_camera`` (4, 4) maps optical-frame points into ``map``; objects' points are in ``map``.

:func:`lift_hand` places the 21 landmarks in the optical frame. The hand's *distance* comes from
the depth image: the depth around each landmark's pixel (the nearest surface in a small window,
so a landmark on a finger's edge does not read the wall behind it), back-projected. The hand's
*shape* comes from MediaPipe's world landmarks when given (metres about the hand's centre, axes
along the camera's): each landmark stays on its pixel's line of sight (pixels are precise where
depth is not), at the hand's depth (a robust median over the landmarks that agree) plus its world
landmark's depth offset (the depth samples around a landmark are biased towards the nearest
surface, too much for the finger's shape; fitting MediaPipe's depth scale to them made the ray
worse). Without world landmarks each landmark keeps its own measured depth. The ray (:class:`Ray3D`) is the PCA line of the index finger (5-8), knuckle
to tip, from the tip. :func:`select_target_3d` picks the object whose points the ray passes
closest to by angle, and only with a margin against the second closest; the ray stops where it
meets the supporting plane (a finger pointing at the table does not point at what is under it).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from base_placement.core.camera import CameraIntrinsics
from base_placement.core.errors import InvalidInputError
from base_placement.gesture.pointing import INDEX_FINGER

#: Landmarks whose depth is sampled: wrist, the knuckles and the index finger.
DEPTH_LANDMARKS = (0, 1, 5, 6, 7, 8, 9, 13, 17)
WINDOW_PX = 2            # half-size of the depth window around a landmark
AGREE_M = 0.04           # back-projected landmarks within this of the robust fit agree
MIN_AGREEING = 4         # fewer agreeing landmarks: no depth at the hand
MAX_SAMPLES = 400        # object points used per object (evenly subsampled)
HIT_RANGE_M, HIT_STEP_M, HIT_TOLERANCE_M = 3.0, 0.01, 0.03  # following the ray into the scene's depth
HIT_ABOVE_PLANE_M = 0.02  # a hit this far above the supporting plane is on an object
HIT_MATCH_M = 0.05        # ... and must lie this close to the selected detection's points


@dataclass(frozen=True, eq=False)
class Ray3D:
    """A 3D ray: ``origin`` (3,) and unit ``direction`` (3,) in one frame (metres)."""

    origin: np.ndarray
    direction: np.ndarray

    def transformed(self, T: np.ndarray) -> Ray3D:
        """The ray in another frame: ``T`` (4, 4) maps this frame's points into it."""
        T = np.asarray(T, float)
        return Ray3D(T[:3, :3] @ self.origin + T[:3, 3], T[:3, :3] @ self.direction)

    def as_dict(self) -> dict:
        return {"origin": [float(x) for x in self.origin], "direction": [float(x) for x in self.direction]}


@dataclass(frozen=True, eq=False)
class LiftedHand:
    """21 landmarks in the optical frame (21, 3) metres, and how: ``"world+depth"`` (MediaPipe's
    world landmarks placed by depth) or ``"depth"`` (each landmark's own depth)."""

    points: np.ndarray
    source: str


def _depth_at(depth: np.ndarray, uv: np.ndarray, window: int = WINDOW_PX) -> np.ndarray:
    """Nearest valid depth (metres) in a (2w+1)^2 window around each pixel (K,); NaN if none."""
    h, w = depth.shape
    out = np.full(len(uv), np.nan)
    for k, (u, v) in enumerate(np.round(uv).astype(int)):  # a handful of landmarks
        if not (0 <= u < w and 0 <= v < h):
            continue
        patch = depth[max(0, v - window):v + window + 1, max(0, u - window):u + window + 1]
        valid = patch[np.isfinite(patch) & (patch > 0)]
        if valid.size:
            out[k] = float(valid.min())
    return out


def back_project(uv: np.ndarray, z: np.ndarray, K: CameraIntrinsics) -> np.ndarray:
    """Pixels (K, 2) at optical depths z (K,) -> optical-frame points (K, 3)."""
    return np.stack([(uv[:, 0] - K.cx) * z / K.fx, (uv[:, 1] - K.cy) * z / K.fy, z], axis=-1)


def lift_hand(landmarks: np.ndarray, depth: np.ndarray | None, K: CameraIntrinsics,
              world: np.ndarray | None = None) -> LiftedHand | None:
    """The hand's landmarks in 3D (see the module docstring), or None when the depth image has
    too little at the hand (no depth, a hand outside the image, or landmarks that disagree)."""
    uv = np.asarray(landmarks, float)
    if uv.shape != (21, 2) or not np.all(np.isfinite(uv)):
        raise InvalidInputError(f"landmarks must be a finite (21, 2) array, got shape {np.shape(landmarks)}")
    if depth is None:
        return None
    depth = np.asarray(depth)
    if depth.ndim != 2:
        raise InvalidInputError(f"depth must be an (H, W) image, got shape {depth.shape}")
    idx = np.array(DEPTH_LANDMARKS)
    z = _depth_at(depth, uv[idx])
    ok = np.isfinite(z)
    if ok.sum() < MIN_AGREEING:
        return None
    if world is None:
        # each landmark at its own depth; those off the hand (background) are dropped
        zc = np.median(z[ok])
        near = np.abs(z - zc) < 3 * AGREE_M
        if near.sum() < MIN_AGREEING or not near[[2, 3, 4, 5]].sum() >= 2:
            return None
        pts = back_project(uv, np.full(21, zc), K)
        pts[idx[near]] = back_project(uv[idx[near]], z[near], K)
        return LiftedHand(pts, "depth")
    w = np.asarray(world, float)
    if w.shape != (21, 3) or not np.all(np.isfinite(w)):
        raise InvalidInputError(f"world landmarks must be a finite (21, 3) array, got shape {np.shape(world)}")
    # pixels are exact where depth is not: each landmark stays on its pixel's line of sight at
    # the hand's depth plus its world landmark's depth offset
    offsets = z[ok] - w[idx][ok, 2]
    anchor = float(np.median(offsets))
    agree = np.abs(offsets - anchor) < AGREE_M
    if agree.sum() < MIN_AGREEING:
        return None
    # the depth image gives the hand's distance only: its samples are biased towards whatever
    # surface is nearest around a landmark, so the shape (depth offsets) stays MediaPipe's
    zs = float(np.mean(offsets[agree])) + w[:, 2]
    if np.any(zs <= 0.0):
        return None
    return LiftedHand(back_project(uv, zs, K), "world+depth")


def pointing_ray_3d(points: np.ndarray) -> Ray3D:
    """The index finger's 3D ray from landmarks (21, 3): PCA line through 5-8, knuckle to tip,
    starting at the tip's projection onto the line."""
    p = np.asarray(points, float)
    finger = p[list(INDEX_FINGER)]
    c = finger.mean(axis=0)
    _, s, vt = np.linalg.svd(finger - c, full_matrices=False)
    if s[0] < 1e-9:
        raise InvalidInputError("the index finger's landmarks coincide: no pointing direction")
    d = vt[0] if np.dot(finger[-1] - finger[0], vt[0]) > 0 else -vt[0]
    return Ray3D(c + np.dot(finger[-1] - c, d) * d, d / np.linalg.norm(d))


@dataclass(frozen=True)
class Aim3D:
    """Which object the ray selects (``index``, None when none is clear), every object's angle
    from the ray (degrees, inf for objects behind it or beyond where it meets the plane) and the
    margin (degrees) of the best over the second."""

    index: int | None
    angles_deg: np.ndarray
    margin_deg: float


def _subsample(points: np.ndarray) -> np.ndarray:
    p = np.asarray(points, float).reshape(-1, 3)
    if len(p) > MAX_SAMPLES:
        p = p[np.linspace(0, len(p) - 1, MAX_SAMPLES).astype(int)]
    return p


def object_angles(ray: Ray3D, objects: Sequence[np.ndarray], plane_z: float | None = None) -> np.ndarray:
    """Angle (degrees) between the ray and the direction to each object's nearest-by-angle point
    (objects' points (N_k, 3) in the ray's frame, ``map`` when ``plane_z`` is given). With
    ``plane_z`` (the supporting plane's height) points beyond where the ray meets the plane, by
    more than the object's own extent, do not count."""
    t_plane = np.inf
    if plane_z is not None and ray.direction[2] < -1e-6:
        t_plane = (plane_z - ray.origin[2]) / ray.direction[2]
    out = np.full(len(objects), np.inf)
    for k, pts in enumerate(objects):  # a few detections, each vectorised over its points
        p = _subsample(pts)
        if not len(p):
            continue
        v = p - ray.origin
        t = v @ ray.direction
        extent = float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))
        keep = (t > 0) & (t <= t_plane + extent)
        if not keep.any():
            continue
        cos = t[keep] / (np.linalg.norm(v[keep], axis=1) + 1e-12)
        out[k] = float(np.degrees(np.arccos(np.clip(cos.max(), -1.0, 1.0))))
    return out


def select_target_3d(ray: Ray3D, objects: Sequence[np.ndarray], *, plane_z: float | None = None,
                     margin_deg: float = 2.0, max_angle_deg: float = 4.0) -> Aim3D:
    """The object the 3D ray passes closest to by angle (:func:`object_angles`), if it is within
    ``max_angle_deg`` and beats the second closest by ``margin_deg``."""
    angles = object_angles(ray, objects, plane_z)
    if not len(angles) or not np.isfinite(angles).any():
        return Aim3D(None, angles, 0.0)
    order = np.argsort(angles)
    best = float(angles[order[0]])
    second = float(angles[order[1]]) if len(angles) > 1 else np.inf
    margin = second - best
    ok = best <= max_angle_deg and margin >= margin_deg
    return Aim3D(int(order[0]) if ok else None, angles, float(min(margin, 180.0)))


def first_hit(ray: Ray3D, depth: np.ndarray, K: CameraIntrinsics, T_map_camera: np.ndarray, *,
              max_range: float = HIT_RANGE_M, step: float = HIT_STEP_M, tolerance: float = HIT_TOLERANCE_M
              ) -> np.ndarray | None:
    """Where a ``map`` ray first passes behind the surface a depth image (H, W) of the scene saw
    (the first sample more than ``tolerance`` beyond the measured depth, after one in front of
    it), as a map point (3,); None when it never does within ``max_range`` metres of the image."""
    T = np.asarray(T_map_camera, float)
    t = np.arange(step, max_range, step)
    pts = ray.origin + t[:, None] * ray.direction
    q = (pts - T[:3, 3]) @ T[:3, :3]
    ahead = q[:, 2] > 0.05  # in front of the camera
    pts, q = pts[ahead], q[ahead]
    z = q[:, 2]
    u = np.round(K.fx * q[:, 0] / z + K.cx).astype(int)
    v = np.round(K.fy * q[:, 1] / z + K.cy).astype(int)
    h, w = depth.shape
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    d = np.zeros(len(z))
    d[inside] = depth[v[inside], u[inside]]
    seen = inside & (d > 0)
    front = seen & (z < d + tolerance)
    behind = seen & (z > d + tolerance)
    started = np.cumsum(front) > 0
    k = np.flatnonzero(behind & started)
    return None if not k.size else pts[k[0]]


@dataclass(frozen=True, eq=False)
class PointerAim:
    """A 3D aim over a window of pointing frames: the selected detection ``index`` (or None), the
    mean ray in ``map``, the margin, every detection's angle, how the hand was lifted, where the
    ray first meets the scene (``hit``, map, None without a scene depth image or a hit) and why
    nothing was selected (``note``)."""

    index: int | None
    ray: Ray3D
    margin_deg: float
    angles_deg: np.ndarray
    lifted_by: str
    hit: np.ndarray | None = None
    note: str = ""


def _points(detection: Any) -> np.ndarray:
    """A detection's map points (N, 3); none for a detection without ``points`` (a bare box)."""
    return np.asarray(getattr(detection, "points", np.zeros((0, 3))), float).reshape(-1, 3)


def plane_height(detections: Sequence[Any]) -> float | None:
    """The supporting plane's height (map z) from perception's detections (``position`` at
    mid-height, ``height`` above the plane), or None when they do not say."""
    z = [float(d.position[2]) - 0.5 * float(d.height) for d in detections
         if hasattr(d, "position") and hasattr(d, "height")]
    return float(np.median(z)) if z else None


@dataclass(frozen=True, eq=False)
class Pointer3D:
    """Aims a pointing hand in 3D for the selection loop: the camera's ``intrinsics`` and
    ``T_map_camera`` (optical -> map) of the frames, the margin (degrees) the closest object
    must have over the second, the largest angle that still counts, and ``points_of`` (a
    detection's map-frame points (N, 3); default its ``points``). With ``scene_depth`` (the
    depth image the detections came from, same camera) the ray is also followed into the scene
    (:func:`first_hit`): when it first meets a surface above the supporting plane that is not the
    selected detection's (an object the detector missed, in front of or being the target),
    nothing is selected."""

    intrinsics: CameraIntrinsics
    T_map_camera: np.ndarray
    margin_deg: float = 2.0
    max_angle_deg: float = 4.0
    points_of: Callable[[Any], np.ndarray] = field(default=_points)
    scene_depth: np.ndarray | None = None

    def aim(self, hands: Sequence[tuple[np.ndarray | None, Any]], detections: Sequence[Any]) -> PointerAim | None:
        """The mean 3D ray of the hands that lift (``(depth, hand)`` pairs; a hand has
        ``landmarks`` and optionally ``world``) and what it selects; None when no hand has
        depth (the caller falls back to the image ray)."""
        rays, how = [], set()
        for depth, hand in hands:
            lifted = lift_hand(hand.landmarks, depth, self.intrinsics, getattr(hand, "world", None))
            if lifted is not None:
                rays.append(pointing_ray_3d(lifted.points))
                how.add(lifted.source)
        if not rays:
            return None
        d = np.mean([r.direction for r in rays], axis=0)
        ray = Ray3D(np.mean([r.origin for r in rays], axis=0), d / np.linalg.norm(d)).transformed(self.T_map_camera)
        objects = [self.points_of(x) for x in detections]
        plane = plane_height(detections)
        a = select_target_3d(ray, objects, plane_z=plane, margin_deg=self.margin_deg,
                             max_angle_deg=self.max_angle_deg)
        hit, index, note = None, a.index, ""
        if self.scene_depth is not None:
            hit = first_hit(ray, np.asarray(self.scene_depth), self.intrinsics, self.T_map_camera)
        if index is not None and hit is not None and (plane is None or hit[2] > plane + HIT_ABOVE_PLANE_M):
            gap = float(np.min(np.linalg.norm(_subsample(objects[index]) - hit, axis=1)))
            if gap > HIT_MATCH_M:
                index, note = None, (f"the ray meets a surface {100 * gap:.0f} cm from the closest "
                                     f"detection (something undetected in the way)")
        return PointerAim(index, ray, a.margin_deg, a.angles_deg, "+".join(sorted(how)), hit, note)

"""The synthetic training set: posed 3D hands seen by random pinhole cameras, with landmark noise.

Each sample draws a hand shape (:class:`HandShape.sample`), a pose from a family of its label
(:mod:`base_placement.gesture.poses`), joint-angle noise (6 degrees), a left or right hand, a view
(in-plane roll anywhere in 360 degrees, the hand turned about its long axis anywhere in 360
degrees, so palm, edge or back towards the camera, and tipped towards or away from the camera up
to 70 degrees, 80 for pointing, whose views show at least :data:`POINT_INDEX_VISIBLE` of the
index finger's length), a camera 0.3-2.5 m away with a focal length of 350-1400 px, and
MediaPipe-like landmark errors: Gaussian pixel noise of 0.5-3 % of the palm's size and, for a
random finger now and then, a chain stretched or shrunk by up to 25 % about its knuckle (the
depth ambiguity of a finger seen end-on or hidden behind the palm). Deterministic for a seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from base_placement.gesture.hand_model import (
    FINGERS,
    HandPose,
    HandShape,
    camera_rotation,
    hand_points,
    project,
)
from base_placement.gesture.poses import FAMILIES, LABELS

_CHUNK = 64  # families draw some choices per call, so they are called in small chunks
POINT_INDEX_VISIBLE = 0.45  # a pointing hand is seen with at least this share of its index's length


@dataclass(frozen=True)
class LandmarkSet:
    """``landmarks`` (N, 21, 2) pixels (u right, v down), ``labels`` (N,) indices into ``names``,
    ``families`` (N,) the pose family each sample came from."""

    landmarks: np.ndarray
    labels: np.ndarray
    names: tuple[str, ...]
    families: np.ndarray


def _concat(poses: list[HandPose]) -> HandPose:
    return HandPose(*(np.concatenate([getattr(p, f) for p in poses]) for f in
                      ("spread", "flex", "thumb_yaw", "thumb_lift", "thumb_flex")))


def add_angle_noise(pose: HandPose, rng: np.random.Generator, sigma_deg: float = 6.0) -> HandPose:
    """Every joint angle perturbed by N(0, sigma) degrees."""
    s = np.radians(sigma_deg)
    return HandPose(pose.spread + rng.normal(0, s / 2, pose.spread.shape),
                    pose.flex + rng.normal(0, s, pose.flex.shape),
                    pose.thumb_yaw + rng.normal(0, s, len(pose)),
                    pose.thumb_lift + rng.normal(0, s, len(pose)),
                    pose.thumb_flex + rng.normal(0, s, pose.thumb_flex.shape))


def sample_poses(label: str, n: int, rng: np.random.Generator) -> tuple[HandPose, np.ndarray]:
    """``n`` poses of a label's families (weighted) and the family name of each."""
    fams = FAMILIES[label]
    w = np.array([f[1] for f in fams])
    counts = rng.multinomial(n, w / w.sum())
    poses, names = [], []
    for (family, _), c in zip(fams, counts):
        for start in range(0, c, _CHUNK):
            k = min(_CHUNK, c - start)
            poses.append(family(k, rng))
            names.extend([family.__name__] * k)
    return _concat(poses), np.array(names)


def _views(n: int, rng: np.random.Generator, max_pitch_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random views: rotations (N, 3, 3) hand -> optical frame, translations (N, 3) m, focal (N,) px."""
    R = camera_rotation(rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n),
                        np.radians(rng.uniform(-max_pitch_deg, max_pitch_deg, n)))
    dist = np.exp(rng.uniform(np.log(0.3), np.log(2.5), n))
    focal = rng.uniform(350.0, 1400.0, n)
    t = np.stack([dist * rng.uniform(-0.35, 0.35, n), dist * rng.uniform(-0.3, 0.3, n), dist], -1)
    return R, t, focal


def _index_in_view(cam: np.ndarray) -> np.ndarray:
    """Share (N,) of the index finger's knuckle-to-tip length that lies across the line of sight."""
    d = cam[:, 8] - cam[:, 5]
    return np.linalg.norm(d[:, :2], axis=-1) / (np.linalg.norm(d, axis=-1) + 1e-12)


def render_views(points: np.ndarray, rng: np.random.Generator, *, max_pitch_deg: float = 70.0,
                 index_visible: float = 0.0) -> np.ndarray:
    """Hand-frame landmarks (N, 21, 3) seen by random cameras -> pixels (N, 21, 2), with noise.
    With ``index_visible`` > 0, a view that shows less than that share of the index finger's
    length (the finger aimed at the camera, which no 2D shape can tell from a fist) is drawn
    again (up to 50 times)."""
    n = points.shape[0]
    pts = points.copy()
    pts[rng.random(n) < 0.5, :, 0] *= -1.0  # left hands
    R, t, focal = _views(n, rng, max_pitch_deg)
    cam = np.einsum("nij,nkj->nki", R, pts) + t[:, None, :]
    for _ in range(50):
        bad = np.flatnonzero(_index_in_view(cam - t[:, None, :]) < index_visible)
        if not len(bad):
            break
        R2, t2, f2 = _views(len(bad), rng, max_pitch_deg)
        t[bad], focal[bad] = t2, f2
        cam[bad] = np.einsum("nij,nkj->nki", R2, pts[bad]) + t2[:, None, :]
    cam[..., 2] = np.maximum(cam[..., 2], 0.05)
    uv = project(cam, focal, np.tile([320.0, 240.0], (n, 1)))
    return add_pixel_noise(uv, rng)


def add_pixel_noise(uv: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """MediaPipe-like landmark errors on pixel landmarks (N, 21, 2); see the module docstring."""
    n = uv.shape[0]
    out = uv.copy()
    palm = np.linalg.norm(uv[:, 9] - uv[:, 0], axis=-1) + np.linalg.norm(uv[:, 5] - uv[:, 17], axis=-1)
    chains = np.array(FINGERS[1:])  # (4, 4): MCP, PIP, DIP, tip of index..pinky
    stretch = np.where(rng.random((n, 4)) < 0.15, rng.uniform(0.75, 1.25, (n, 4)), 1.0)
    base = out[:, chains[:, 0]][:, :, None, :]
    out[:, chains[:, 1:]] = base + (out[:, chains[:, 1:]] - base) * stretch[:, :, None, None]
    sigma = rng.uniform(0.005, 0.03, n) * palm
    return out + rng.normal(0.0, 1.0, out.shape) * sigma[:, None, None]


def generate(n_per_label: int, seed: int = 0, labels: tuple[str, ...] = LABELS) -> LandmarkSet:
    """A balanced synthetic set: ``n_per_label`` hands of each label, shuffled, for a seed."""
    rng = np.random.default_rng(seed)
    uvs, ys, fams = [], [], []
    for k, label in enumerate(labels):
        pose, names = sample_poses(label, n_per_label, rng)
        pose = add_angle_noise(pose, rng)
        pts = hand_points(HandShape.sample(n_per_label, rng), pose)
        uvs.append(render_views(pts, rng, max_pitch_deg=80.0 if label == "point" else 70.0,
                                index_visible=POINT_INDEX_VISIBLE if label == "point" else 0.0))
        ys.append(np.full(n_per_label, k))
        fams.append(names)
    order = rng.permutation(n_per_label * len(labels))
    return LandmarkSet(np.concatenate(uvs)[order], np.concatenate(ys)[order], tuple(labels),
                       np.concatenate(fams)[order])

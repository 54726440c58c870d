"""Hand-shape features from 2D landmarks, invariant to translation, scale, mirroring and rotation.

Input: landmarks (N, 21, 2) or (21, 2) in any 2D frame with u right, v down (pixels or the
wrist-relative, max-normalised coordinates of a keypoint CSV: the features are the same).

1. Canonical coordinates (42): wrist-relative, rotated so the palm axis (wrist -> mean of the four
   finger knuckles) points up, mirrored so the index knuckle lies right of the pinky's and the thumb's knuckle right
   of the middle finger's (their sum decides; the thumb's when the palm is seen edge-on and its
   knuckles fall in one line), so that a left hand, a right hand and a selfie-mirrored frame all
   look alike, divided by the largest
   magnitude (Kazuhito00's normalisation, after canonicalisation).
2. Joint bend cosines (15): for each finger, the cosine of the angle between consecutive bones at
   its three joints (the first "bone" of each finger is wrist -> base).
3. Straightness (5): tip-to-base distance over the finger's polyline length; a straight finger
   stays straight in projection, however foreshortened, so this survives a hand tipped towards
   the camera.
4. Reach (5): log of wrist-to-tip over wrist-to-base distance.
5. Direction (5): cosine between each finger's base-to-tip direction and the palm axis.
6. Pair geometry (5): thumb-tip to index-tip, index-tip to middle-tip and thumb-tip to index-PIP
   distances over the palm size (the larger of palm length and width), and the cosines between
   thumb and index, and index and middle directions.

Version :data:`FEATURE_VERSION` is saved with every model; a model with another version is refused.
"""

from __future__ import annotations

import numpy as np

from base_placement.core.errors import InvalidInputError

FEATURE_VERSION = 2
N_FEATURES = 42 + 15 + 5 + 5 + 5 + 5
_CHAINS = np.array([[0, 1, 2, 3, 4], [0, 5, 6, 7, 8], [0, 9, 10, 11, 12], [0, 13, 14, 15, 16],
                    [0, 17, 18, 19, 20]])
_EPS = 1e-9


def as_landmark_batch(landmarks: np.ndarray) -> np.ndarray:
    """(21, 2) or (N, 21, 2) finite landmarks -> float64 (N, 21, 2); raises InvalidInputError."""
    a = np.asarray(landmarks, dtype=np.float64)
    if a.ndim == 2:
        a = a[None]
    if a.ndim != 3 or a.shape[1:] != (21, 2):
        raise InvalidInputError(f"landmarks must have shape (21, 2) or (N, 21, 2), got {np.shape(landmarks)}")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError("landmarks contain NaN or inf")
    return a


def _unit(v: np.ndarray) -> np.ndarray:
    return v / (np.linalg.norm(v, axis=-1, keepdims=True) + _EPS)


def canonical(landmarks: np.ndarray) -> np.ndarray:
    """Wrist at the origin, palm axis up (-v), index and thumb to the right, largest magnitude 1."""
    p = as_landmark_batch(landmarks)
    p = p - p[:, :1]
    axis = _unit(p[:, [5, 9, 13, 17]].mean(axis=1))  # (N, 2), the palm's long axis
    # Rotate so that axis -> (0, -1): new_v = -(p . axis), new_u = p x-component along axis rotated.
    right = np.stack([-axis[:, 1], axis[:, 0]], axis=-1)  # axis rotated +90 degrees (u right, v down)
    u = np.einsum("nkd,nd->nk", p, right)
    v = -np.einsum("nkd,nd->nk", p, axis)
    # The index knuckle to the right of the pinky's, and the thumb's knuckle right of the middle
    # finger's: the second decides when the palm is seen edge-on (knuckles in one line).
    side = (u[:, 5] - u[:, 17]) + (u[:, 2] - u[:, 9])
    flip = np.where(side < 0.0, -1.0, 1.0)
    q = np.stack([u * flip[:, None], v], axis=-1)
    scale = np.abs(q).reshape(len(q), -1).max(axis=1)
    return q / (scale[:, None, None] + _EPS)


def features(landmarks: np.ndarray) -> np.ndarray:
    """Feature matrix (N, :data:`N_FEATURES`) of landmarks (N, 21, 2) or (21, 2)."""
    q = canonical(landmarks)
    n = len(q)
    chain = q[:, _CHAINS]  # (N, 5, 5, 2)
    bones = np.diff(chain, axis=2)  # (N, 5, 4, 2)
    ub = _unit(bones)
    bend = np.sum(ub[:, :, :-1] * ub[:, :, 1:], axis=-1)  # (N, 5, 3)
    length = np.linalg.norm(bones[:, :, 1:], axis=-1).sum(axis=-1)  # finger polyline from its base
    base, tip = chain[:, :, 1], chain[:, :, 4]
    straight = np.linalg.norm(tip - base, axis=-1) / (length + _EPS)
    reach = np.log((np.linalg.norm(tip, axis=-1) + 1e-3) / (np.linalg.norm(base, axis=-1) + 1e-3))
    palm_axis = _unit(q[:, [5, 9, 13, 17]].mean(axis=1))
    fdir = _unit(tip - base)  # (N, 5, 2)
    direction = np.einsum("nfd,nd->nf", fdir, palm_axis)
    palm = np.maximum(np.linalg.norm(q[:, 9], axis=-1), np.linalg.norm(q[:, 5] - q[:, 17], axis=-1)) + _EPS
    pair = np.stack([np.linalg.norm(q[:, 4] - q[:, 8], axis=-1) / palm,
                     np.linalg.norm(q[:, 8] - q[:, 12], axis=-1) / palm,
                     np.linalg.norm(q[:, 4] - q[:, 6], axis=-1) / palm,
                     np.sum(fdir[:, 0] * fdir[:, 1], axis=-1),
                     np.sum(fdir[:, 1] * fdir[:, 2], axis=-1)], axis=-1)
    return np.concatenate([q.reshape(n, 42), bend.reshape(n, 15), straight, reach, direction, pair], axis=1)

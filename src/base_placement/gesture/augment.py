"""Augmenting recorded 2D hand landmarks: in-plane rotation, scale, mirroring, foreshortening and
landmark jitter.

A recorded hand (21, 2) seen again by another camera would be turned in the image plane, larger
or smaller, mirrored (a left hand, a selfie view), squashed along some image direction (the hand
tipped towards or away from the camera: an orthographic tilt by ``acos(f)`` shortens everything
along one direction by ``f``) and its landmarks would land a little elsewhere (MediaPipe's error).
:func:`augment` draws all of these per copy. The hand-shape features are invariant to the first
three by construction; the copies still teach the classifier their interplay with the noise.
Pixels or wrist-relative coordinates alike (u right, v down); the result is in the same frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from base_placement.core.errors import InvalidParameterError
from base_placement.gesture.features import as_landmark_batch


@dataclass(frozen=True)
class Augmentation:
    """Ranges of :func:`augment`: ``rotation_deg`` (in-plane, +-), ``scale`` (factor range),
    ``mirror`` (probability of x -> -x), ``foreshorten`` (smallest squash factor along a random
    direction, 1 = none; 0.55 is a tilt of about 57 degrees), ``jitter`` (landmark noise range,
    standard deviation as a fraction of the palm's size)."""

    rotation_deg: float = 180.0
    scale: tuple[float, float] = (0.7, 1.4)
    mirror: float = 0.5
    foreshorten: float = 0.55
    jitter: tuple[float, float] = (0.0, 0.035)

    def __post_init__(self) -> None:
        if not (0.0 <= self.mirror <= 1.0 and 0.0 < self.foreshorten <= 1.0
                and 0.0 < self.scale[0] <= self.scale[1] and 0.0 <= self.jitter[0] <= self.jitter[1]):
            raise InvalidParameterError(f"invalid augmentation ranges {self}")


def augment(landmarks: np.ndarray, copies: int, rng: np.random.Generator,
            params: Augmentation = Augmentation()) -> np.ndarray:
    """``copies`` augmented versions of each hand: (N, 21, 2) -> (N * copies, 21, 2), copy-major
    (rows ``k * N .. (k + 1) * N`` are the k-th copy of every hand). Deterministic for ``rng``."""
    p = as_landmark_batch(landmarks)
    if copies < 1:
        raise InvalidParameterError(f"copies must be >= 1, got {copies}")
    x = np.tile(p - p[:, :1], (copies, 1, 1))
    m = len(x)
    # foreshortening: squash by f along a random direction phi (R(phi) diag(f, 1) R(-phi))
    phi = rng.uniform(0.0, np.pi, m)
    f = rng.uniform(params.foreshorten, 1.0, m)
    c, s = np.cos(phi), np.sin(phi)
    a = np.stack([np.stack([c * c * f + s * s, c * s * (f - 1.0)], -1),
                  np.stack([c * s * (f - 1.0), s * s * f + c * c], -1)], -2)
    # rotation and scale
    th = np.radians(rng.uniform(-params.rotation_deg, params.rotation_deg, m))
    k = np.exp(rng.uniform(np.log(params.scale[0]), np.log(params.scale[1]), m))
    ct, st = np.cos(th) * k, np.sin(th) * k
    r = np.stack([np.stack([ct, -st], -1), np.stack([st, ct], -1)], -2)
    x = np.einsum("nij,nkj->nki", r @ a, x)
    x[rng.random(m) < params.mirror, :, 0] *= -1.0
    palm = (np.linalg.norm(x[:, 9] - x[:, 0], axis=-1) + np.linalg.norm(x[:, 5] - x[:, 17], axis=-1))
    sigma = rng.uniform(*params.jitter, m) * palm
    return x + rng.normal(0.0, 1.0, x.shape) * sigma[:, None, None]
